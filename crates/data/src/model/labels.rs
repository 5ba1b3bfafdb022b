//! Label maps: renaming a file's marker labels to the model's names.
//!
//! Labs name markers differently (`RASI`, `R_IAS`, `R.ASIS`...). A model uses its own names
//! (the paper's: `r-ASIS`, `GT`, `LE`...). A [`LabelMap`] says which file label is which model
//! marker; [`apply`] renames a trial's labels in place before fitting. The Cappozzo/IOR names with
//! side prefixes (as in the Qualisys sample) are recognised without a map ([`ior_right_leg`]).
//!
//! # Map files
//!
//! A map file (given to `linkfit fit --map FILE`) is TOML with one table, `labels`, of
//! `"file label" = "model marker"` pairs, and an optional one-line `description`:
//!
//! ```toml
//! description = "Plug-in-Gait-like names of a lab's right leg"
//! [labels]
//! "RASI" = "r-ASIS"
//! "LASI" = "l-ASIS"
//! "RGT"  = "GT"
//! ```
//!
//! Labels are compared after trimming white space, exactly otherwise (case matters). Several file
//! labels may map to the same model marker (one map can serve several labs' spellings); only two
//! such labels present in the same trial are an error, reported by [`apply`]. A map may name
//! markers that a given model does not have (a map can be shared between models): [`apply`]
//! reports the entries it used whose target the model lacks, in [`Relabel::unknown_targets`].

use std::collections::BTreeMap;
use std::path::Path;

use crate::model::file::{describe_toml_error, valid_marker_name};
use crate::model::{Model, ModelError};
use crate::trial::Trial;

/// Pairs `(file label, model marker name)`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct LabelMap {
    /// `(from, to)`: the file's label and the model's marker name.
    pub pairs: Vec<(String, String)>,
}

/// A map file as written.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    #[serde(default)]
    #[allow(dead_code)]
    description: String,
    labels: BTreeMap<String, String>,
}

impl LabelMap {
    /// Reads a map file (format in the module documentation).
    pub fn load(path: &Path) -> Result<LabelMap, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|error| ModelError::Read {
            path: path.to_path_buf(),
            role: super::error::FileRole::LabelMap,
            error,
        })?;
        LabelMap::from_toml_str(&text, path)
    }

    /// Parses a map from TOML text; `origin` names it in errors. Pairs come out sorted by file
    /// label. An empty label, or a target that is not a valid marker name, is an error.
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<LabelMap, ModelError> {
        let parse_err = |msg: String| ModelError::Parse {
            path: origin.to_path_buf(),
            msg,
        };
        let file: MapFile =
            toml::from_str(text).map_err(|e| parse_err(describe_toml_error(text, &e)))?;
        let mut pairs = Vec::with_capacity(file.labels.len());
        for (from, to) in file.labels {
            let f = from.trim();
            if f.is_empty() {
                return Err(parse_err("[labels]: an empty file label".into()));
            }
            if !valid_marker_name(to.trim()) {
                return Err(parse_err(format!(
                    "[labels]: {from:?} maps to {to:?}, which is not a marker name (empty, or contains `(`, `)` or `,`)"
                )));
            }
            if pairs.iter().any(|(p, _): &(String, String)| p == f) {
                return Err(parse_err(format!(
                    "[labels]: label {f:?} is given twice (once with surrounding spaces)"
                )));
            }
            pairs.push((f.to_string(), to.trim().to_string()));
        }
        Ok(LabelMap { pairs })
    }

    /// The model name for a file label, if the map has one.
    pub fn target(&self, label: &str) -> Option<&str> {
        self.pairs
            .iter()
            .find(|(f, _)| f == label)
            .map(|(_, t)| t.as_str())
    }
}

/// The Cappozzo/IOR labels of the right leg, as in `Qualisys.c3d`, mapped to the paper's names.
pub fn ior_right_leg() -> LabelMap {
    let pairs = [
        ("R_IAS", "r-ASIS"),
        ("L_IAS", "l-ASIS"),
        ("R_IPS", "r-PSIS"),
        ("L_IPS", "l-PSIS"),
        ("R_FTC", "GT"),
        ("R_FLE", "LE"),
        ("R_FME", "ME"),
        ("R_TTC", "TT"),
        ("R_FAX", "HF"),
        ("R_FAL", "LM"),
        ("R_TAM", "MM"),
        ("R_FCC", "CT"),
        ("R_FM1", "MTP2"),
        ("R_FM5", "MTP5"),
    ];
    LabelMap {
        pairs: pairs
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
    }
}

/// What [`apply`] did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Relabel {
    /// `(old, new)` for every label renamed.
    pub renamed: Vec<(String, String)>,
    /// Model markers found in the trial (after renaming).
    pub found: Vec<String>,
    /// Model markers not found in the trial.
    pub missing: Vec<String>,
    /// `(label, target)` for every trial label that the user's map renames to a marker the model
    /// does not have (the label is left as it was).
    pub unknown_targets: Vec<(String, String)>,
}

/// `label` without a `Subject:` prefix (Vicon Nexus writes `Daphnee:ASISr`), when that is
/// unambiguous: one colon, a non-empty name after it, and no other label of the trial that is
/// that name already. Otherwise `label` itself.
fn without_subject<'a>(label: &'a str, labels: &[String]) -> &'a str {
    let Some((prefix, name)) = label.split_once(':') else {
        return label;
    };
    let name = name.trim();
    if prefix.trim().is_empty() || name.is_empty() || name.contains(':') {
        return label;
    }
    let same_name = |l: &String| {
        l.trim() == name
            || l.split_once(':')
                .is_some_and(|(_, n)| n.trim() == name && l.trim() != label)
    };
    if labels.iter().any(same_name) {
        return label;
    }
    name
}

/// Renames `trial`'s labels to `model`'s marker names: first by `user` (when given), then by the
/// built-in IOR names, for labels that are not already model names. A `Subject:` prefix is
/// ignored where that is unambiguous (one subject's labels). A label the model does not
/// know is left as it is. Two labels mapping to one model marker is an error. A label the user's
/// map sends to a marker the model lacks is reported in [`Relabel::unknown_targets`].
pub fn apply(
    trial: &mut Trial,
    model: &Model,
    user: Option<&LabelMap>,
) -> Result<Relabel, ModelError> {
    let known: Vec<&str> = model
        .segments
        .iter()
        .flat_map(|s| s.markers.iter().map(|m| m.as_str()))
        .collect();
    let ior = ior_right_leg();
    let mut report = Relabel::default();
    let labels: Vec<String> = trial.markers.labels().to_vec();
    let mut new_labels = labels.clone();
    for (i, label) in labels.iter().enumerate() {
        let clean = without_subject(label.trim(), &labels);
        let user_target = user
            .and_then(|m| m.target(label.trim()))
            .or_else(|| user.and_then(|m| m.target(clean)));
        if let Some(t) = user_target {
            if !known.contains(&t) {
                report.unknown_targets.push((label.clone(), t.to_string()));
            }
        }
        let target = user_target
            .filter(|t| known.contains(t))
            .or_else(|| {
                if known.contains(&clean) {
                    Some(clean)
                } else {
                    None
                }
            })
            .or_else(|| ior.target(clean));
        if let Some(t) = target {
            if known.contains(&t) && t != label {
                new_labels[i] = t.to_string();
            }
        }
    }
    for (i, t) in new_labels.iter().enumerate() {
        if let Some(j) = new_labels[..i].iter().position(|o| o == t) {
            if known.contains(&t.as_str()) {
                return Err(ModelError::LabelClash {
                    source_name: trial.source.clone(),
                    a: labels[j].clone(),
                    b: labels[i].clone(),
                    target: t.clone(),
                });
            }
        }
    }
    for (i, (old, new)) in labels.iter().zip(&new_labels).enumerate() {
        if old != new {
            trial.markers.rename(i, new.clone());
            report.renamed.push((old.clone(), new.clone()));
        }
    }
    for m in known {
        if trial.markers.index_of(m).is_some() {
            report.found.push(m.to_string());
        } else {
            report.missing.push(m.to_string());
        }
    }
    Ok(report)
}
