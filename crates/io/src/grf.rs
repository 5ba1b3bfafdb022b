//! OpenSim external loads: a Storage data file (`.mot`/`.sto`) of ground reactions and the
//! `ExternalLoads` setup (`.xml`) that says which of its columns make each force.
//!
//! The setup lists `ExternalForce` objects, each with the body it is `applied_to_body`, and the
//! identifiers of its force, point and torque columns in the data file (`ground_force_v` names
//! the columns `ground_force_vx`, `…vy`, `…vz`). The data file is OpenSim's Storage: header
//! lines up to `endheader`, a line of column labels (the first `time`), then one row per sample,
//! tab- or space-separated. Values are in OpenSim's units: N, m, N·m, in the ground frame (forces
//! and points `expressed_in` another body are not supported: export them in ground). Disabled
//! forces are skipped.
//!
//! Errors name the file, and the line, column or force concerned.

use std::path::Path;

use crate::{Error, ErrorKind};
use linkfit_data::loads::{ExternalForce, ExternalLoads};

/// One `ExternalForce` of a setup.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceSetup {
    /// Its name.
    pub name: String,
    /// The body it is applied to.
    pub body: String,
    /// Column prefix of the force (`ground_force_v`).
    pub force: String,
    /// Column prefix of the point (`ground_force_p`).
    pub point: String,
    /// Column prefix of the torque, if any.
    pub torque: Option<String>,
}

fn malformed(path: &Path, msg: impl Into<String>) -> Error {
    Error::new(path, ErrorKind::Malformed(msg.into()))
}

/// Reads an `ExternalLoads` setup: its enabled forces.
pub fn read_setup(path: &Path) -> Result<Vec<ForceSetup>, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::new(path, ErrorKind::Os(e)))?;
    parse_setup(&text, path)
}

/// [`read_setup`] on text; `path` names it in errors.
pub fn parse_setup(text: &str, path: &Path) -> Result<Vec<ForceSetup>, Error> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| malformed(path, format!("not valid XML: {e}")))?;
    let loads = doc
        .descendants()
        .find(|n| n.has_tag_name("ExternalLoads"))
        .ok_or_else(|| {
            malformed(
                path,
                "no <ExternalLoads> element (an OpenSim external-loads setup is expected)",
            )
        })?;
    let child_text = |n: roxmltree::Node, tag: &str| -> Option<String> {
        n.children()
            .find(|c| c.has_tag_name(tag))
            .and_then(|c| c.text())
            .map(|t| t.trim().to_string())
            .filter(|t| !t.is_empty())
    };
    let mut out = Vec::new();
    for f in loads
        .descendants()
        .filter(|n| n.has_tag_name("ExternalForce"))
    {
        let name = f.attribute("name").unwrap_or("").trim().to_string();
        let line = doc.text_pos_at(f.range().start).row;
        let what = |m: String| malformed(path, format!("line {line}: ExternalForce {name:?}: {m}"));
        if child_text(f, "isDisabled").is_some_and(|d| d.eq_ignore_ascii_case("true")) {
            continue;
        }
        if let Some(a) = child_text(f, "appliesForce") {
            if a.eq_ignore_ascii_case("false") {
                continue;
            }
        }
        let body =
            child_text(f, "applied_to_body").ok_or_else(|| what("no <applied_to_body>".into()))?;
        for tag in ["force_expressed_in_body", "point_expressed_in_body"] {
            if let Some(b) = child_text(f, tag) {
                if !b.eq_ignore_ascii_case("ground") {
                    return Err(Error::new(
                        path,
                        ErrorKind::Unsupported(format!(
                            "line {line}: ExternalForce {name:?}: <{tag}> is {b}; linkfit reads forces and points expressed in ground (export them so)"
                        )),
                    ));
                }
            }
        }
        let force = child_text(f, "force_identifier")
            .ok_or_else(|| what("no <force_identifier>".into()))?;
        let point = child_text(f, "point_identifier").ok_or_else(|| {
            what("no <point_identifier> (linkfit needs the point of application)".into())
        })?;
        out.push(ForceSetup {
            name,
            body,
            force,
            point,
            torque: child_text(f, "torque_identifier"),
        });
    }
    if out.is_empty() {
        return Err(malformed(path, "no enabled ExternalForce"));
    }
    Ok(out)
}

/// A Storage file: column labels and rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Storage {
    /// Column labels (the first is `time`).
    pub labels: Vec<String>,
    /// Rows of values, one per sample.
    pub rows: Vec<Vec<f64>>,
}

/// Reads an OpenSim Storage file (`.mot`, `.sto`).
pub fn read_storage(path: &Path) -> Result<Storage, Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::new(path, ErrorKind::Os(e)))?;
    parse_storage(&text, path)
}

/// [`read_storage`] on text; `path` names it in errors.
pub fn parse_storage(text: &str, path: &Path) -> Result<Storage, Error> {
    let mut lines = text.lines().enumerate();
    let mut found = false;
    for (_, l) in lines.by_ref() {
        if l.trim().eq_ignore_ascii_case("endheader") {
            found = true;
            break;
        }
    }
    if !found {
        return Err(malformed(
            path,
            "no `endheader` line (an OpenSim Storage file, .mot or .sto, is expected)",
        ));
    }
    let (_, header) = lines
        .by_ref()
        .find(|(_, l)| !l.trim().is_empty())
        .ok_or_else(|| malformed(path, "no column labels after `endheader`"))?;
    let split = |l: &str| -> Vec<String> {
        if l.contains('\t') {
            l.split('\t').map(|s| s.trim().to_string()).collect()
        } else {
            l.split_whitespace().map(|s| s.to_string()).collect()
        }
    };
    let mut labels = split(header);
    while labels.last().is_some_and(|s| s.is_empty()) {
        labels.pop();
    }
    if !labels
        .first()
        .is_some_and(|l| l.eq_ignore_ascii_case("time"))
    {
        return Err(malformed(
            path,
            format!("the first column is {:?}, not time", labels.first()),
        ));
    }
    let mut rows = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for (i, l) in lines {
        if l.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = l.split_whitespace().collect();
        if cells.len() < labels.len() {
            return Err(malformed(
                path,
                format!(
                    "line {}: {} values for {} columns",
                    i + 1,
                    cells.len(),
                    labels.len()
                ),
            ));
        }
        let mut row = Vec::with_capacity(labels.len());
        for (k, c) in cells.iter().take(labels.len()).enumerate() {
            let v: f64 = c.parse().map_err(|_| {
                malformed(
                    path,
                    format!(
                        "line {}: column {} ({}): {c:?} is not a number",
                        i + 1,
                        k + 1,
                        labels[k]
                    ),
                )
            })?;
            row.push(v);
        }
        if row[0].partial_cmp(&last_t) != Some(std::cmp::Ordering::Greater) {
            return Err(malformed(
                path,
                format!("line {}: time {} does not increase", i + 1, row[0]),
            ));
        }
        last_t = row[0];
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(malformed(path, "no rows of data"));
    }
    Ok(Storage { labels, rows })
}

/// Reads an external-loads pair: the data file `data` and its setup `setup`. The setup's
/// `<datafile>` is not followed: `data` is the file given.
pub fn read_external_loads(data: &Path, setup: &Path) -> Result<ExternalLoads, Error> {
    let forces = read_setup(setup)?;
    let st = read_storage(data)?;
    let col = |prefix: &str, axis: &str, what: &str, force: &str| -> Result<usize, Error> {
        let name = format!("{prefix}{axis}");
        st.labels.iter().position(|l| l == &name).ok_or_else(|| {
            malformed(
                data,
                format!(
                    "no column {name} (the {what} of force {force:?} in {}); columns: {}",
                    setup.display(),
                    st.labels.join(", ")
                ),
            )
        })
    };
    let mut out = Vec::with_capacity(forces.len());
    for f in &forces {
        let cols = |prefix: &str, what: &str| -> Result<[usize; 3], Error> {
            Ok([
                col(prefix, "x", what, &f.name)?,
                col(prefix, "y", what, &f.name)?,
                col(prefix, "z", what, &f.name)?,
            ])
        };
        let fc = cols(&f.force, "force")?;
        let pc = cols(&f.point, "point")?;
        let tc = f.torque.as_deref().map(|t| cols(t, "torque")).transpose()?;
        let pick = |c: &[usize; 3], r: &Vec<f64>| [r[c[0]], r[c[1]], r[c[2]]];
        out.push(ExternalForce {
            name: f.name.clone(),
            body: f.body.clone(),
            time_s: st.rows.iter().map(|r| r[0]).collect(),
            force: st.rows.iter().map(|r| pick(&fc, r)).collect(),
            point: st.rows.iter().map(|r| pick(&pc, r)).collect(),
            torque: match &tc {
                Some(tc) => st.rows.iter().map(|r| pick(tc, r)).collect(),
                None => vec![[0.0; 3]; st.rows.len()],
            },
        });
    }
    Ok(ExternalLoads {
        source: data.display().to_string(),
        forces: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SETUP: &str = r#"<?xml version="1.0"?>
<OpenSimDocument Version="20302"><ExternalLoads name="x"><objects>
<ExternalForce name="right"><isDisabled> false </isDisabled>
<applied_to_body> calcn_r </applied_to_body>
<force_expressed_in_body> ground </force_expressed_in_body>
<point_expressed_in_body> ground </point_expressed_in_body>
<force_identifier> f_v </force_identifier><point_identifier> f_p </point_identifier>
<torque_identifier> t_ </torque_identifier></ExternalForce>
<ExternalForce name="off"><isDisabled>true</isDisabled></ExternalForce>
</objects></ExternalLoads></OpenSimDocument>"#;

    #[test]
    fn setup_and_storage_make_forces() {
        let s = parse_setup(SETUP, Path::new("s.xml")).unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(
            (s[0].body.as_str(), s[0].force.as_str()),
            ("calcn_r", "f_v")
        );
        let st = parse_storage(
            "x\nversion=1\nendheader\ntime\tf_vx\tf_vy\n0\t1\t2\n0.1\t3\t4\n",
            Path::new("d.mot"),
        )
        .unwrap();
        assert_eq!(st.labels, ["time", "f_vx", "f_vy"]);
        assert_eq!(st.rows[1], [0.1, 3.0, 4.0]);
        for bad in [
            "time\n0 1\n",
            "endheader\ntime a\n0 x\n",
            "endheader\ntime a\n1 1\n0 1\n",
        ] {
            assert!(parse_storage(bad, Path::new("d.mot")).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn a_force_in_another_body_is_refused_by_name() {
        let t = SETUP.replace(
            "<force_expressed_in_body> ground",
            "<force_expressed_in_body> calcn_r",
        );
        let e = parse_setup(&t, Path::new("s.xml")).unwrap_err().to_string();
        assert!(
            e.contains("s.xml") && e.contains("right") && e.contains("ground"),
            "{e}"
        );
    }
}
