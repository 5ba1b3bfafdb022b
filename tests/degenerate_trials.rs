//! The whole pipeline on degenerate and corrupted trials: every command ends in a clear error
//! or in outputs without NaN, never in a panic or a hang.
//!
//! Each trial is written to a TRC file by this test's own writer (shortest round-trip numbers,
//! so 1e9 m and subnormal coordinates reach the pipeline exactly), then run through the
//! `linkfit` binary as a user would:
//! - `fit` with the model's triads and with `--frames cluster`,
//! - `fit --static` (a model with landmarks, the trial as its own static trial — or the other
//!   way round),
//! - `skin --rank`,
//! - `export --to all` and `report --skin` on the first output folder that a fit made;
//! - `inspect --json`, and `convert` to C3D, TRC and CSV.
//!
//! A run passes when it exits 0 and every file it wrote is free of NaN and infinities (text
//! files scanned token by token, JSON parsed, `fit.c3d` read back float by float), or exits 1
//! with a message naming the file or the segment, marker or joint concerned. A panic (exit 101,
//! or "panicked" on stderr), a signal, or more than two minutes fails the suite. The count of
//! trials × commands is printed.
//!
//! Generated trials: coincident markers, collinear triads, an equilateral triad, symmetric
//! still clusters (six markers on the vertices of an octahedron at binary-exact coordinates; a
//! regular-tetrahedron pelvis), a mirrored cluster, one frame, two frames, no frames, a
//! constant trial, coordinates of 1e9 m and of 1e30 m, subnormal coordinates, a marker missing
//! in every frame, a segment missing in every frame, every marker missing, a static trial with
//! other labels, extreme rates, duplicate labels. Corrupted corpus trials (Qualisys.c3d, when
//! the shared recordings are there): outliers, swapped labels, collapsed and frozen markers,
//! shuffled frames, heavy noise, a far offset, and random bytes in the C3D's data section.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use linkfit::simulate::{simulate, SimOptions, MARKERS};
use nalgebra::Vector3;

/// A trial as this test writes it: labels, rate and per-frame samples in metres.
#[derive(Clone)]
struct Raw {
    labels: Vec<String>,
    rate: f64,
    /// `frames[t][m]`, `None` = missing.
    frames: Vec<Vec<Option<Vector3<f64>>>>,
}

impl Raw {
    fn from_trial(t: &linkfit::Trial) -> Raw {
        let n = t.markers.n_markers();
        Raw {
            labels: t.markers.labels().to_vec(),
            rate: t.point_rate_hz,
            frames: (0..t.n_frames())
                .map(|f| (0..n).map(|m| t.markers.get(f, m)).collect())
                .collect(),
        }
    }

    fn idx(&self, label: &str) -> usize {
        self.labels.iter().position(|l| l == label).unwrap()
    }

    fn map(mut self, f: impl Fn(usize, usize, Vector3<f64>) -> Option<Vector3<f64>>) -> Raw {
        for (t, row) in self.frames.iter_mut().enumerate() {
            for (m, s) in row.iter_mut().enumerate() {
                *s = s.and_then(|p| f(t, m, p));
            }
        }
        self
    }

    fn set_marker(mut self, label: &str, f: impl Fn(usize) -> Option<Vector3<f64>>) -> Raw {
        let m = self.idx(label);
        for (t, row) in self.frames.iter_mut().enumerate() {
            row[m] = f(t);
        }
        self
    }

    fn keep_frames(mut self, n: usize) -> Raw {
        self.frames.truncate(n);
        self
    }

    /// The TRC text, in metres, numbers in Rust's shortest round-trip exponent form.
    fn trc(&self, name: &str) -> String {
        let n = self.frames.len();
        let mut s = format!(
            "PathFileType\t4\t(X/Y/Z)\t{name}\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n{r}\t{r}\t{n}\t{m}\tm\t{r}\t1\t{n}\nFrame#\tTime",
            r = self.rate,
            m = self.labels.len()
        );
        for l in &self.labels {
            s += &format!("\t{l}\t\t");
        }
        s += "\n\t";
        for k in 1..=self.labels.len() {
            s += &format!("\tX{k}\tY{k}\tZ{k}");
        }
        s += "\n\n";
        for (t, row) in self.frames.iter().enumerate() {
            s += &format!("{}\t{:e}", t + 1, t as f64 / self.rate);
            for p in row {
                match p {
                    Some(p) => s += &format!("\t{:e}\t{:e}\t{:e}", p.x, p.y, p.z),
                    None => s += "\t\t\t",
                }
            }
            s += "\n";
        }
        s
    }
}

/// One degenerate trial and the models its commands use.
struct Case {
    name: String,
    /// The trial file.
    trial: PathBuf,
    /// The static trial of `fit --static` (default: the trial itself).
    static_trial: PathBuf,
    /// The walking trial of `fit --static` (default: the trial itself).
    static_walk: PathBuf,
    /// Model of the triad and cluster fits and of `skin`.
    model: String,
    /// Segment of `skin` and `report --skin`.
    segment: &'static str,
    /// Words one of which a failing command's message must contain (besides the file name).
    names: Vec<String>,
}

/// paper-right-leg with static landmarks: l-PSIS on the pelvis cluster (r-ASIS, l-ASIS,
/// r-PSIS), MM on the shank cluster (TT, HF, LM).
fn landmark_model_text() -> String {
    linkfit::model::builtin::source("paper-right-leg")
        .unwrap()
        .replace(
            r#"markers = ["r-ASIS", "l-ASIS", "r-PSIS", "l-PSIS"]
frame = { triad = ["r-ASIS", "l-ASIS", "mid(r-PSIS, l-PSIS)"] }"#,
            r#"markers = ["r-ASIS", "l-ASIS", "r-PSIS"]
landmarks = ["l-PSIS"]
frame = "cluster""#,
        )
        .replace(
            r#"markers = ["TT", "HF", "LM", "MM"]
frame = { triad = ["TT", "LM", "MM"] }"#,
            r#"markers = ["TT", "HF", "LM"]
landmarks = ["MM"]
frame = "cluster""#,
        )
}

/// Two segments, each a cluster of six markers on the vertices of an octahedron.
const OCTAHEDRON_MODEL: &str = r#"name = "octahedra"
description = "Two six-marker clusters"

[[segment]]
name = "upper"
markers = ["A1", "A2", "A3", "A4", "A5", "A6"]
frame = "cluster"

[[segment]]
name = "lower"
parent = "upper"
markers = ["B1", "B2", "B3", "B4", "B5", "B6"]
frame = "cluster"
"#;

/// The octahedron trial: vertices ±0.0625 m on each axis about (0, 0, 1) and (0, 0, 0.5),
/// every coordinate binary-exact, the same in every frame.
fn octahedron_trial(frames: usize) -> Raw {
    let r = 0.0625;
    let vertices = [
        Vector3::new(r, 0.0, 0.0),
        Vector3::new(-r, 0.0, 0.0),
        Vector3::new(0.0, r, 0.0),
        Vector3::new(0.0, -r, 0.0),
        Vector3::new(0.0, 0.0, r),
        Vector3::new(0.0, 0.0, -r),
    ];
    let mut labels = Vec::new();
    let mut row = Vec::new();
    for (prefix, z) in [("A", 1.0), ("B", 0.5)] {
        for (k, v) in vertices.iter().enumerate() {
            labels.push(format!("{prefix}{}", k + 1));
            row.push(Some(v + Vector3::new(0.0, 0.0, z)));
        }
    }
    Raw {
        labels,
        rate: 100.0,
        frames: vec![row; frames],
    }
}

fn walk(frames: usize, noise: f64) -> Raw {
    let s = simulate(&SimOptions {
        frames,
        rate_hz: 100.0,
        noise_sd_m: noise,
        seed: 3,
        ..Default::default()
    })
    .unwrap();
    Raw::from_trial(&s.trial)
}

/// Degenerate trials made from a simulated walk (100 Hz) or from scratch.
fn generated() -> Vec<(String, Raw)> {
    let base = walk(240, 0.0005);
    let idx = |l: &str| base.idx(l);
    let (gt, le, me) = (idx("GT"), idx("LE"), idx("ME"));
    let pelvis = ["r-ASIS", "l-ASIS", "r-PSIS", "l-PSIS"].map(idx);
    let shank = ["TT", "HF", "LM", "MM"].map(idx);
    let first = base.frames[0].clone();
    let mut v: Vec<(String, Raw)> = Vec::new();
    let mut add = |name: &str, raw: Raw| v.push((name.to_string(), raw));

    add("walk", base.clone());
    // Thigh markers all at GT.
    add(
        "coincident-thigh",
        base.clone().map(|t, m, p| {
            Some(if m == le || m == me {
                base.frames[t][gt].unwrap_or(p)
            } else {
                p
            })
        }),
    );
    // ME on the line GT-LE (its midpoint), every frame.
    add(
        "collinear-thigh",
        base.clone().map(|t, m, p| {
            Some(if m == me {
                match (base.frames[t][gt], base.frames[t][le]) {
                    (Some(a), Some(b)) => (a + b) / 2.0,
                    _ => p,
                }
            } else {
                p
            })
        }),
    );
    // GT, LE, ME an equilateral triangle: the incenter is the centroid.
    add(
        "equilateral-thigh",
        base.clone().map(|t, m, p| {
            let (Some(a), Some(b)) = (base.frames[t][le], base.frames[t][me]) else {
                return Some(p);
            };
            Some(if m == gt {
                let mid = (a + b) / 2.0;
                let side = (b - a).norm();
                let up = Vector3::z().cross(&(b - a)).normalize();
                mid + up * side * 3f64.sqrt() / 2.0
            } else {
                p
            })
        }),
    );
    // The pelvis as a still regular tetrahedron (binary-exact): its covariance is isotropic.
    let tetra = [
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(1.0, -1.0, -1.0),
        Vector3::new(-1.0, 1.0, -1.0),
        Vector3::new(-1.0, -1.0, 1.0),
    ];
    add(
        "symmetric-still-pelvis",
        base.clone().map(|_, m, p| {
            Some(match pelvis.iter().position(|&k| k == m) {
                Some(k) => tetra[k] * 0.0625 + Vector3::new(0.0, 0.0, 1.0),
                None => p,
            })
        }),
    );
    // The same tetrahedron with two labels swapped in the second half: a mirror image of the
    // first half's shape, so the rotation is ambiguous there.
    add(
        "mirrored-pelvis",
        base.clone().map(|t, m, p| {
            let k = pelvis.iter().position(|&k| k == m);
            Some(match k {
                Some(mut k) => {
                    if t >= 120 && k < 2 {
                        k = 1 - k;
                    }
                    tetra[k] * 0.0625 + Vector3::new(0.0, 0.0, 1.0)
                }
                None => p,
            })
        }),
    );
    add("one-frame", base.clone().keep_frames(1));
    add("two-frames", base.clone().keep_frames(2));
    add("no-frames", base.clone().keep_frames(0));
    add("constant", {
        let mut r = base.clone();
        for row in &mut r.frames {
            row.clone_from(&first);
        }
        r
    });
    add(
        "offset-1e9-m",
        base.clone()
            .map(|_, _, p| Some(p + Vector3::new(1e9, -1e9, 1e9))),
    );
    add("scaled-1e30", base.clone().map(|_, _, p| Some(p * 1e30)));
    add("scaled-1e200", base.clone().map(|_, _, p| Some(p * 1e200)));
    add("scaled-1e300", base.clone().map(|_, _, p| Some(p * 1e300)));
    add("subnormal", base.clone().map(|_, _, p| Some(p * 1e-310)));
    add("tiny-1e-150", base.clone().map(|_, _, p| Some(p * 1e-150)));
    add("marker-never-seen", base.clone().set_marker("LE", |_| None));
    add(
        "segment-never-seen",
        base.clone()
            .map(|_, m, p| (!shank.contains(&m)).then_some(p)),
    );
    add("all-missing", base.clone().map(|_, _, _| None));
    add("every-other-frame-missing", {
        base.clone().map(|t, _, p| (t % 2 == 0).then_some(p))
    });
    add(
        "rate-1e-3-hz",
        Raw {
            rate: 1e-3,
            ..base.clone()
        },
    );
    add(
        "rate-1e9-hz",
        Raw {
            rate: 1e9,
            ..base.clone()
        },
    );
    add("duplicate-labels", {
        let mut r = base.clone();
        r.labels[le] = "GT".into();
        r
    });
    add("octahedra-still", octahedron_trial(50));
    add("octahedra-one-frame", octahedron_trial(1));
    v
}

/// Semantically corrupted variants of a real trial (`Qualisys.c3d`, labels renamed to the
/// paper's by linkfit's own recognition when it fits).
fn corrupted(real: &Raw) -> Vec<(String, Raw)> {
    let mut rng = linkfit::simulate::Rng::new(11, 0);
    let n_frames = real.frames.len();
    let n_markers = real.labels.len();
    let mut v = Vec::new();
    let outliers: Vec<(usize, usize)> = (0..200)
        .map(|_| {
            (
                (rng.uniform() * n_frames as f64) as usize,
                (rng.uniform() * n_markers as f64) as usize,
            )
        })
        .collect();
    v.push((
        "real-outliers-1e6-m".to_string(),
        real.clone().map(|t, m, p| {
            Some(if outliers.contains(&(t, m)) {
                p * 1e6
            } else {
                p
            })
        }),
    ));
    // Every pair of neighbouring labels swapped in the second half.
    v.push(("real-swapped-labels".to_string(), {
        let mut r = real.clone();
        for row in r.frames.iter_mut().skip(n_frames / 2) {
            for pair in row.chunks_exact_mut(2) {
                pair.swap(0, 1);
            }
        }
        r
    }));
    v.push((
        "real-collapsed-every-10th-frame".to_string(),
        real.clone().map(|t, _, p| {
            Some(if t % 10 == 0 {
                Vector3::new(0.5, 0.5, 0.5)
            } else {
                p
            })
        }),
    ));
    v.push(("real-frozen".to_string(), {
        let mut r = real.clone();
        let first = r.frames[0].clone();
        for row in &mut r.frames {
            row.clone_from(&first);
        }
        r
    }));
    v.push(("real-shuffled-frames".to_string(), {
        let mut r = real.clone();
        for i in (1..r.frames.len()).rev() {
            let j = (rng.uniform() * (i + 1) as f64) as usize;
            r.frames.swap(i, j.min(i));
        }
        r
    }));
    let noise: Vec<Vector3<f64>> = (0..n_frames * n_markers)
        .map(|_| Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.05)
        .collect();
    v.push((
        "real-noise-5cm".to_string(),
        real.clone()
            .map(|t, m, p| Some(p + noise[t * n_markers + m])),
    ));
    let keep: Vec<bool> = (0..n_frames * n_markers)
        .map(|_| rng.uniform() > 0.7)
        .collect();
    v.push((
        "real-70pc-missing".to_string(),
        real.clone()
            .map(|t, m, p| keep[t * n_markers + m].then_some(p)),
    ));
    v.push((
        "real-offset-1e9-m".to_string(),
        real.clone()
            .map(|_, _, p| Some(p + Vector3::new(1e9, 1e9, 1e9))),
    ));
    v
}

/// Copies of a C3D file with random bytes of its data section replaced (header and parameters
/// intact, so that most still read and reach the fit).
fn corrupted_c3d_bytes(bytes: &[u8], variants: usize) -> Vec<(String, Vec<u8>)> {
    let mut rng = linkfit::simulate::Rng::new(5, 0);
    let data_start = (u16::from_le_bytes([bytes[16], bytes[17]]) as usize).saturating_sub(1) * 512;
    let span = bytes.len().saturating_sub(data_start).max(1);
    (0..variants)
        .map(|k| {
            let mut b = bytes.to_vec();
            let hits = 1 + (k * k * 7) % 400;
            for _ in 0..hits {
                let i = data_start + (rng.uniform() * span as f64) as usize;
                if i < b.len() {
                    b[i] = (rng.uniform() * 256.0) as u8;
                }
            }
            (format!("real-c3d-data-bytes-{k}"), b)
        })
        .collect()
}

/// What one command did.
#[derive(Debug)]
enum Outcome {
    /// Exit 0 and NaN-free outputs.
    Ok,
    /// Exit 1 with a message that names what is wrong.
    NamedError,
    /// Anything else: a panic, a signal, a hang, an unnamed error, NaN in an output.
    Bad(String),
}

fn run(args: &[String]) -> (Option<i32>, String, String, Duration) {
    let t0 = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drain the pipes on their own threads so that a chatty child never blocks.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let so = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let se = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).ok();
        s
    });
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t0.elapsed() > Duration::from_secs(120) {
            child.kill().ok();
            child.wait().ok();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let (stdout, stderr) = (so.join().unwrap(), se.join().unwrap());
    let code = match status {
        None => Some(-1),
        Some(s) => s.code(),
    };
    (code, stdout, stderr, t0.elapsed())
}

/// Non-finite tokens in a text file (CSV, TRC, MOT, BVH, SVG): "NaN", "nan", "inf", "Infinity".
fn non_finite_tokens(text: &str) -> Option<String> {
    let bad = ["nan", "inf", "infinity", "-inf", "-infinity", "+inf"];
    text.lines().enumerate().find_map(|(i, line)| {
        line.split([',', '\t', ' ', '"', '='])
            .find(|tok| bad.contains(&tok.to_ascii_lowercase().as_str()))
            .map(|tok| format!("line {}: {tok:?}", i + 1))
    })
}

/// `null` in summary.json where a number belongs: serde_json writes NaN and infinities as
/// `null`. Keys documented as nullable are allowed, and so is anything in the recorded request
/// (`input`: options not given are `null`).
fn json_nulls(v: &serde_json::Value, path: &str, out: &mut Vec<String>) {
    const NULLABLE: &[&str] = &[
        "condition",
        "first_valid",
        "last_valid",
        "map",
        "static_trial",
        "fill_gaps",
        "lowpass_hz",
        "cluster_tolerance_m",
        "prior",
        "regression",
        "transform",
        "lowpass",
        "fill",
        "frames",
        "centre_m",
        "fill_gaps_max_frames",
        "static",
        "segment",
        "length_m",
        "note",
        "analog",
        // cycles.json: what a cycle or a side does not measure is null (documented).
        "step_time_s",
        "cadence_steps_per_min",
        "stride_time_s",
        "stance_percent",
        "swing_percent",
        "double_support_percent",
        "stride_length_m",
        "step_length_m",
        "step_width_m",
        "speed_m_s",
        "foot_off_frame",
        "foot_off_time_s",
        "side",
        "up",
        "direction",
        "strike_frame",
        "off_frame",
        "strike_time_s",
        "off_time_s",
    ];
    match v {
        serde_json::Value::Null => {
            let key = path.rsplit('.').next().unwrap_or("");
            if !NULLABLE.contains(&key) && !path.starts_with(".input.") {
                out.push(path.to_string());
            }
        }
        serde_json::Value::Object(m) => {
            // Error statistics over no frame are null (missing, never zero).
            let no_frames = m.get("frames") == Some(&serde_json::json!(0));
            for (k, x) in m {
                let stat =
                    ["mean_m", "variance_m2", "sd_m", "rms_m", "max_m"].contains(&k.as_str());
                if !(no_frames && stat && x.is_null()) {
                    json_nulls(x, &format!("{path}.{k}"), out);
                }
            }
        }
        serde_json::Value::Array(a) => {
            for x in a {
                json_nulls(x, &format!("{path}[]"), out);
            }
        }
        serde_json::Value::Number(n) if !n.as_f64().is_some_and(f64::is_finite) => {
            out.push(path.to_string());
        }
        _ => {}
    }
}

/// The report page: its replay data (the `application/json` script) must parse as JSON (a NaN
/// would not), and the markup and inline SVG plots outside scripts must hold no `NaN` or
/// `Infinity` token.
fn report_non_finite(html: &str) -> Option<String> {
    let open = "<script type=\"application/json\" id=\"replay-data\">";
    let Some(i) = html.find(open) else {
        return Some("no replay data".into());
    };
    let body = &html[i + open.len()..];
    let Some(j) = body.find("</script>") else {
        return Some("replay data not closed".into());
    };
    if let Err(e) = serde_json::from_str::<serde_json::Value>(&body[..j]) {
        return Some(format!("replay data is not JSON ({e})"));
    }
    // Markup outside every <script> element.
    let mut rest = String::new();
    let mut tail = html;
    while let Some(a) = tail.find("<script") {
        rest.push_str(&tail[..a]);
        match tail[a..].find("</script>") {
            Some(b) => tail = &tail[a + b + "</script>".len()..],
            None => {
                tail = "";
                break;
            }
        }
    }
    rest.push_str(tail);
    for word in ["NaN", "Infinity"] {
        for (k, _) in rest.match_indices(word) {
            let before = rest[..k].chars().next_back();
            let after = rest[k + word.len()..].chars().next();
            let ident = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
            if !ident(before) && !ident(after) {
                let ctx = &rest[k.saturating_sub(40)..(k + 40).min(rest.len())];
                return Some(format!("{word} in the markup: {ctx:?}"));
            }
        }
    }
    None
}

/// `angles.mot` writes a missing angle as `NaN` (OpenSim's missing value): allowed only where
/// `angles.csv` has an empty cell in the same row and column.
fn mot_non_finite(mot: &str, csv: Option<&str>) -> Option<String> {
    let mut lines = mot.lines().skip_while(|l| l.trim() != "endheader").skip(1);
    let header: Vec<&str> = lines.next()?.split('\t').collect();
    let csv_rows: Vec<Vec<&str>> = csv
        .map(|c| c.lines().map(|l| l.split(',').collect()).collect())
        .unwrap_or_default();
    let csv_col = |name: &str| csv_rows.first()?.iter().position(|h| *h == name);
    for (row, line) in lines.enumerate() {
        for (c, cell) in line.split('\t').enumerate() {
            let v: f64 = match cell.trim().parse() {
                Ok(v) => v,
                Err(_) => return Some(format!("row {}: {cell:?} is not a number", row + 1)),
            };
            if v.is_finite() {
                continue;
            }
            let name = header.get(c).copied().unwrap_or("?");
            let missing_in_csv = csv_col(name)
                .and_then(|k| csv_rows.get(row + 1)?.get(k).map(|s| s.is_empty()))
                .unwrap_or(false);
            if !(v.is_nan() && missing_in_csv) {
                return Some(format!(
                    "row {}, column {name}: {cell} where angles.csv has a value",
                    row + 1
                ));
            }
        }
    }
    None
}

/// `fit.c3d` (float storage): every word of the point section finite (missing points are
/// written with residual −1 and finite coordinates), and an analog sample non-finite only where
/// the input trial's is (analog channels are copied unchanged; a corrupted input may hold NaN).
fn c3d_non_finite(path: &Path, input: Option<&Path>) -> Option<String> {
    let bytes = &std::fs::read(path).unwrap()[..];
    if bytes.len() < 512 {
        return Some("shorter than a header".into());
    }
    let word = |i: usize| u16::from_le_bytes([bytes[2 * i], bytes[2 * i + 1]]) as usize;
    let (n_points, analog_per_frame) = (word(1), word(2));
    let data_start = word(8).saturating_sub(1) * 512;
    let frame_words = n_points * 4 + analog_per_frame;
    let data = bytes.get(data_start..)?;
    for (f, frame) in data.chunks_exact(4 * frame_words.max(1)).enumerate() {
        let bad = frame[..16 * n_points]
            .chunks_exact(4)
            .position(|c| !f32::from_le_bytes([c[0], c[1], c[2], c[3]]).is_finite());
        if let Some(k) = bad {
            return Some(format!("frame {f}, point word {k} is not finite"));
        }
    }
    let written = match linkfit::io::read_trial(path) {
        Ok(t) => t,
        Err(e) => return Some(format!("does not read back: {e}")),
    };
    // Without analog channels there is nothing more to compare.
    let a = written.analog.as_ref()?;
    let original = input
        .and_then(|p| linkfit::io::read_trial(p).ok())
        .and_then(|t| t.analog);
    for (c, ch) in a.channels.iter().enumerate() {
        for (i, v) in ch.values.iter().enumerate() {
            if !v.is_finite() {
                let was = original
                    .as_ref()
                    .and_then(|o| o.channels.get(c)?.values.get(i).copied());
                if was.is_none_or(f64::is_finite) {
                    return Some(format!(
                        "analog {} sample {i} is {v} where the input has {was:?}",
                        ch.label
                    ));
                }
            }
        }
    }
    None
}

/// Checks every file in `dir` (what the command wrote); `input` is the trial it came from.
fn outputs_non_finite(dir: &Path, input: Option<&Path>) -> Option<String> {
    let entries = std::fs::read_dir(dir).ok()?;
    for e in entries.flatten() {
        let p = e.path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let ext = p.extension().map(|e| e.to_string_lossy().into_owned());
        let bad = match ext.as_deref() {
            Some("json") => {
                let text = std::fs::read_to_string(&p).unwrap();
                match serde_json::from_str::<serde_json::Value>(&text) {
                    Ok(v) => {
                        let mut nulls = Vec::new();
                        json_nulls(&v, "", &mut nulls);
                        (!nulls.is_empty()).then(|| format!("null numbers at {nulls:?}"))
                    }
                    Err(e) => Some(format!("not JSON: {e}")),
                }
            }
            Some("html") => report_non_finite(&std::fs::read_to_string(&p).unwrap()),
            Some("c3d") => c3d_non_finite(&p, input),
            Some("mot") => mot_non_finite(
                &std::fs::read_to_string(&p).unwrap(),
                std::fs::read_to_string(dir.join("angles.csv"))
                    .ok()
                    .as_deref(),
            ),
            Some("csv" | "trc" | "bvh" | "svg") => {
                non_finite_tokens(&std::fs::read_to_string(&p).unwrap())
            }
            _ => None,
        };
        if let Some(b) = bad {
            return Some(format!("{name}: {b}"));
        }
    }
    None
}

fn judge(
    (code, stdout, stderr, took): &(Option<i32>, String, String, Duration),
    out_dir: Option<&Path>,
    input: Option<&Path>,
    names: &[String],
) -> Outcome {
    if stderr.contains("panicked") || *code == Some(101) {
        return Outcome::Bad(format!("panic: {stderr}"));
    }
    // A JSON answer on standard output (inspect --json) must be whole and finite too.
    if *code == Some(0) && stdout.trim_start().starts_with('{') {
        match serde_json::from_str::<serde_json::Value>(stdout) {
            Ok(v) => {
                let mut nulls = Vec::new();
                json_nulls(&v, "", &mut nulls);
                if !nulls.is_empty() {
                    return Outcome::Bad(format!("stdout JSON: null numbers at {nulls:?}"));
                }
            }
            Err(e) => return Outcome::Bad(format!("stdout is not JSON: {e}")),
        }
    }
    match code {
        Some(0) => match out_dir.and_then(|d| outputs_non_finite(d, input)) {
            Some(b) => Outcome::Bad(format!("non-finite output: {b}")),
            None => Outcome::Ok,
        },
        Some(1) => {
            // Warnings may come first; the error is the line that starts with "error:".
            let Some(msg) = stderr.lines().find(|l| l.starts_with("error:")) else {
                return Outcome::Bad(format!("exit 1 without an error message: {stderr}"));
            };
            if names.iter().any(|n| msg.contains(n.as_str())) {
                Outcome::NamedError
            } else {
                Outcome::Bad(format!("error names nothing of {names:?}: {msg}"))
            }
        }
        Some(-1) => Outcome::Bad(format!("still running after {took:?}")),
        other => Outcome::Bad(format!("exit {other:?}: {stderr}")),
    }
}

struct Tally {
    runs: AtomicUsize,
    ok: AtomicUsize,
    errors: AtomicUsize,
    bad: Mutex<Vec<String>>,
}

/// Runs the six commands on `case`, in `dir`.
fn run_case(case: &Case, dir: &Path, landmarks: &Path, tally: &Tally) {
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let out = |k: &str| dir.join(format!("{}-{k}", case.name));
    let mut names = case.names.clone();
    names.push(
        case.trial
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned(),
    );
    names.push(
        case.static_trial
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned(),
    );
    for k in ["triad", "cluster", "static"] {
        names.push(out(k).file_name().unwrap().to_string_lossy().into_owned());
    }
    let record = |what: &str, args: Vec<String>, out_dir: Option<PathBuf>| {
        let r = run(&args);
        let outcome = judge(&r, out_dir.as_deref(), Some(&case.trial), &names);
        if std::env::var_os("LINKFIT_DEGENERATE_VERBOSE").is_some() {
            let first = r.2.lines().next().unwrap_or("").to_string();
            println!("{} / {what}: {outcome:?} {first}", case.name);
        }
        tally.runs.fetch_add(1, Ordering::Relaxed);
        match outcome {
            Outcome::Ok => tally.ok.fetch_add(1, Ordering::Relaxed),
            Outcome::NamedError => tally.errors.fetch_add(1, Ordering::Relaxed),
            Outcome::Bad(why) => {
                tally
                    .bad
                    .lock()
                    .unwrap()
                    .push(format!("{} / {what}: {why}", case.name));
                0
            }
        };
        r.0 == Some(0)
    };
    let fits = [
        (
            "fit triad",
            out("triad"),
            vec![
                "fit".into(),
                s(&case.trial),
                "--model".into(),
                case.model.clone(),
                "--out".into(),
                s(&out("triad")),
            ],
        ),
        (
            "fit cluster",
            out("cluster"),
            vec![
                "fit".into(),
                s(&case.trial),
                "--model".into(),
                case.model.clone(),
                "--frames".into(),
                "cluster".into(),
                "--out".into(),
                s(&out("cluster")),
            ],
        ),
        (
            "fit --static",
            out("static"),
            vec![
                "fit".into(),
                s(&case.static_walk),
                "--model".into(),
                s(landmarks),
                "--static".into(),
                s(&case.static_trial),
                "--out".into(),
                s(&out("static")),
            ],
        ),
    ];
    let mut fitted = None;
    for (what, dir, args) in fits {
        if record(what, args, Some(dir.clone())) && fitted.is_none() {
            fitted = Some(dir);
        }
    }
    record(
        "skin",
        vec![
            "skin".into(),
            s(&case.trial),
            "--model".into(),
            case.model.clone(),
            "--segment".into(),
            case.segment.into(),
            "--rank".into(),
            "--out".into(),
            s(&out("skin")),
        ],
        Some(out("skin")),
    );
    // Reading alone: inspect, and convert to each format (checked like any output).
    record(
        "inspect",
        vec!["inspect".into(), s(&case.trial), "--json".into()],
        None,
    );
    for ext in ["c3d", "trc", "csv"] {
        let converted = out(&format!("convert-{ext}"));
        std::fs::create_dir_all(&converted).unwrap();
        record(
            "convert",
            vec![
                "convert".into(),
                s(&case.trial),
                s(&converted.join(format!("converted.{ext}"))),
            ],
            Some(converted.clone()),
        );
    }
    // Export and report work on an output folder: the first that a fit made, else the triad
    // fit's (which then does not exist: a named error).
    let folder = fitted.unwrap_or_else(|| out("triad"));
    record(
        "export",
        vec!["export".into(), s(&folder), "--to".into(), "all".into()],
        Some(folder.clone()),
    );
    record(
        "report",
        vec![
            "report".into(),
            s(&folder),
            "--skin".into(),
            case.segment.into(),
        ],
        Some(folder),
    );
}

#[test]
fn every_command_on_every_degenerate_trial_ends_in_a_named_error_or_finite_outputs() {
    let dir = std::env::temp_dir().join(format!("linkfit-degenerate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let landmarks = dir.join("landmarks.toml");
    std::fs::write(&landmarks, landmark_model_text()).unwrap();
    let octa = dir.join("octahedra.toml");
    std::fs::write(&octa, OCTAHEDRON_MODEL).unwrap();
    let s = |p: &Path| p.to_string_lossy().into_owned();

    let walk_file = dir.join("walk.trc");
    let mut cases = Vec::new();
    let paper_names: Vec<String> = MARKERS
        .iter()
        .map(|m| m.to_string())
        .chain(["pelvis", "thigh", "shank", "foot", "hip", "knee", "ankle"].map(String::from))
        .collect();
    for (name, raw) in generated() {
        let file = dir.join(format!("{name}.trc"));
        std::fs::write(&file, raw.trc(&format!("{name}.trc"))).unwrap();
        let octahedra = name.starts_with("octahedra");
        cases.push(Case {
            name: name.clone(),
            trial: file.clone(),
            static_trial: file.clone(),
            static_walk: file.clone(),
            model: if octahedra {
                s(&octa)
            } else {
                "paper-right-leg".into()
            },
            segment: if octahedra { "upper" } else { "thigh" },
            names: if octahedra {
                ["upper", "lower", "A1", "B1", "upper-lower"]
                    .map(String::from)
                    .to_vec()
            } else {
                paper_names.clone()
            },
        });
    }
    // A static trial whose labels are not the model's, for a good walk.
    let other = generated()
        .into_iter()
        .find(|(n, _)| n == "walk")
        .map(|(_, mut r)| {
            for l in &mut r.labels {
                *l = format!("X_{l}");
            }
            r
        })
        .unwrap();
    let other_file = dir.join("static-other-labels.trc");
    std::fs::write(&other_file, other.trc("static-other-labels.trc")).unwrap();
    cases.push(Case {
        name: "static-other-labels".into(),
        trial: other_file.clone(),
        static_trial: other_file.clone(),
        static_walk: walk_file.clone(),
        model: "paper-right-leg".into(),
        segment: "thigh",
        names: paper_names.clone(),
    });
    // A degenerate static trial for a good walk: a constant, collinear standing trial.
    let collinear_static = cases
        .iter()
        .find(|c| c.name == "collinear-thigh")
        .map(|c| c.trial.clone())
        .unwrap();
    cases.push(Case {
        name: "walk-with-collinear-static".into(),
        trial: walk_file.clone(),
        static_trial: collinear_static,
        static_walk: walk_file.clone(),
        model: "paper-right-leg".into(),
        segment: "thigh",
        names: paper_names.clone(),
    });

    // Corrupted corpus trials, when the recordings are there.
    let mut corpus_cases = 0;
    if let Some(data) = common::need::data_dir_for_part("the corrupted corpus trials") {
        let q = data.join("ezc3d-testFiles/Qualisys.c3d");
        let mut trial = linkfit::io::read_trial(&q).unwrap();
        let model = linkfit::model::load("paper-right-leg").unwrap();
        linkfit::model::labels::apply(&mut trial, &model, None).unwrap();
        let real = Raw::from_trial(&trial);
        for (name, raw) in corrupted(&real) {
            let file = dir.join(format!("{name}.trc"));
            std::fs::write(&file, raw.trc(&format!("{name}.trc"))).unwrap();
            cases.push(Case {
                name,
                trial: file.clone(),
                static_trial: file.clone(),
                static_walk: file,
                model: "paper-right-leg".into(),
                segment: "thigh",
                names: paper_names.clone(),
            });
            corpus_cases += 1;
        }
        let bytes = std::fs::read(&q).unwrap();
        for (name, b) in corrupted_c3d_bytes(&bytes, 12) {
            let file = dir.join(format!("{name}.c3d"));
            std::fs::write(&file, b).unwrap();
            cases.push(Case {
                name,
                trial: file.clone(),
                static_trial: file.clone(),
                static_walk: file,
                model: "paper-right-leg".into(),
                segment: "thigh",
                names: paper_names.clone(),
            });
            corpus_cases += 1;
        }
    }

    let tally = Tally {
        runs: AtomicUsize::new(0),
        ok: AtomicUsize::new(0),
        errors: AtomicUsize::new(0),
        bad: Mutex::new(Vec::new()),
    };
    let next = AtomicUsize::new(0);
    let workers = std::thread::available_parallelism().map_or(2, |n| n.get().min(4));
    std::thread::scope(|sc| {
        for _ in 0..workers {
            sc.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(case) = cases.get(k) else { break };
                run_case(case, &dir, &landmarks, &tally);
            });
        }
    });
    let bad = tally.bad.into_inner().unwrap();
    let runs = tally.runs.load(Ordering::Relaxed);
    let panics = bad.iter().filter(|b| b.contains(": panic:")).count();
    common::need::tell(&format!(
        "degenerate trials: {} trials ({} generated, {corpus_cases} corrupted corpus) × 10 commands = {runs} runs: \
         {} finished with NaN-free outputs, {} with a named error, {} bad ({panics} panics)",
        cases.len(),
        cases.len() - corpus_cases,
        tally.ok.load(Ordering::Relaxed),
        tally.errors.load(Ordering::Relaxed),
        bad.len()
    ));
    assert!(
        bad.is_empty(),
        "{} bad runs:\n{}",
        bad.len(),
        bad.join("\n")
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn extreme_options_end_in_a_named_error_or_finite_outputs() {
    let dir = std::env::temp_dir().join(format!("linkfit-options-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let landmarks = dir.join("landmarks.toml");
    std::fs::write(&landmarks, landmark_model_text()).unwrap();
    let walk_file = dir.join("walk.trc");
    std::fs::write(&walk_file, walk(240, 0.0005).trc("walk.trc")).unwrap();
    let s = |p: &Path| p.to_string_lossy().into_owned();
    let (walk_s, lm) = (s(&walk_file), s(&landmarks));
    let mut runs: Vec<Vec<String>> = Vec::new();
    let fit = |extra: &[&str]| -> Vec<String> {
        ["fit", &walk_s, "--model", "paper-right-leg"]
            .iter()
            .chain(extra)
            .map(|a| a.to_string())
            .collect()
    };
    for v in ["0", "-5", "NaN", "inf", "1e-300", "49.9999", "50", "1e300"] {
        runs.push(fit(&[&format!("--lowpass={v}")]));
    }
    for v in ["0", "1", "18446744073709551615"] {
        runs.push(fit(&["--fill-gaps", v]));
    }
    for v in ["NaN", "-1", "0", "1e300"] {
        let tolerance = format!("--cluster-tolerance-mm={v}");
        let mut r = fit(&["--static", &walk_s, &tolerance]);
        r[3].clone_from(&lm);
        runs.push(r);
    }
    runs.push(fit(&[
        "--angles",
        "isb",
        "--tentative",
        "--frames",
        "cluster",
    ]));
    let skin = |extra: &[&str]| -> Vec<String> {
        [
            "skin",
            &walk_s,
            "--model",
            "paper-right-leg",
            "--segment",
            "thigh",
        ]
        .iter()
        .chain(extra)
        .map(|a| a.to_string())
        .collect()
    };
    for v in ["NaN", "-1", "0", "1e300", "inf", "50", "51"] {
        runs.push(skin(&["--amplitude-mm", v]));
    }
    for v in ["0", "-1", "NaN", "49.99", "50", "1e9"] {
        runs.push(skin(&["--frequency", v]));
    }
    for m in [
        "GT,GT,LE",
        "GT,LE",
        "LE,ME,GT,TT",
        "NOPE,LE,ME",
        "GT,LE,ME,GT",
    ] {
        runs.push(skin(&["--markers", m, "--rank"]));
    }
    let mut nope = skin(&[]);
    nope[5] = "nope".into();
    runs.push(nope);
    let names: Vec<String> = [
        "walk.trc",
        "cut-off",
        "Nyquist",
        "amplitude",
        "frequency",
        "tolerance",
        "marker",
        "segment",
        "nope",
        "NOPE",
        "GT",
    ]
    .map(String::from)
    .to_vec();
    let (mut ok, mut errors, mut bad) = (0, 0, Vec::new());
    for (k, mut args) in runs.into_iter().enumerate() {
        let out = dir.join(format!("out-{k}"));
        args.extend(["--out".to_string(), s(&out)]);
        let r = run(&args);
        match judge(&r, Some(&out), Some(&walk_file), &names) {
            Outcome::Ok => ok += 1,
            Outcome::NamedError => errors += 1,
            Outcome::Bad(why) => bad.push(format!("{}: {why}", args[2..].join(" "))),
        }
    }
    common::need::tell(&format!(
        "extreme options: {} runs: {ok} finished with NaN-free outputs, {errors} with a named error, {} bad",
        ok + errors + bad.len(),
        bad.len()
    ));
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    std::fs::remove_dir_all(&dir).ok();
}
