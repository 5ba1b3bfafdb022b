//! OpenSim's Gait2354 walk (opensim-models `Pipelines/Gait2354_Simbody`) through linkfit's
//! inverse dynamics, run exactly as a user would:
//!
//! ```text
//! linkfit fit subject01_walk1.trc --model examples/models/gait2354-lower-body.toml \
//!     --static subject01_static.trc --dynamics --grf subject01_walk1_grf.mot \
//!     --grf-setup subject01_walk1_grf.xml --mass 72.6 --lowpass 6 --out DIR
//! ```
//!
//! and compared with OpenSim's own result, `OutputReference/ResultsInverseDynamics/
//! inverse_dynamics.sto` (0.4–1.6 s): right and left hip flexion, knee and ankle moments —
//! correlation and RMS difference (N·m and N·m/kg). OpenSim's `knee_angle_*_moment` is positive
//! in extension, linkfit's `*_knee_flexion_moment` in flexion: one is compared with minus the
//! other. Also run with OpenSim's own segment masses and centres of mass (the scaled model's),
//! to show how much of the difference the inertial parameters make. The README explains the rest
//! (hip and knee centres, joint axes).

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The Gait2354 folder of the shared recordings, or `None` after a visible skip.
fn folder() -> Option<PathBuf> {
    common::need::data_file("opensim-models/Pipelines/Gait2354_Simbody")
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-g2354-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Columns of a CSV with a header, as numbers by time step (1/60 s); empty cells skipped.
fn csv_by_step(path: &Path, cols: &[&str]) -> HashMap<i64, Vec<Option<f64>>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let t = head.iter().position(|h| *h == "time_s").unwrap();
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| {
            head.iter()
                .position(|h| h == c)
                .unwrap_or_else(|| panic!("no {c}"))
        })
        .collect();
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            let step = (cells[t].parse::<f64>().unwrap() * 60.0).round() as i64;
            (step, idx.iter().map(|&i| cells[i].parse().ok()).collect())
        })
        .collect()
}

/// OpenSim's `.sto`: column → values by time step.
fn sto(path: &Path) -> (Vec<String>, Vec<(i64, Vec<f64>)>) {
    let text = std::fs::read_to_string(path).unwrap();
    let body = text.split("endheader").nth(1).unwrap();
    let mut lines = body.lines().filter(|l| !l.trim().is_empty());
    let head: Vec<String> = lines
        .next()
        .unwrap()
        .split('\t')
        .map(|s| s.trim().to_string())
        .collect();
    let rows = lines
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            ((v[0] * 60.0).round() as i64, v)
        })
        .collect();
    (head, rows)
}

/// (correlation, RMS difference N·m, frames) of linkfit's column (× `sign`) against OpenSim's.
fn compare(
    ours: &HashMap<i64, Vec<Option<f64>>>,
    k: usize,
    sign: f64,
    head: &[String],
    rows: &[(i64, Vec<f64>)],
    osim: &str,
) -> (f64, f64, usize) {
    let c = head.iter().position(|h| h == osim).unwrap();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (step, v) in rows {
        if let Some(Some(x)) = ours.get(step).map(|r| r[k]) {
            a.push(v[c]);
            b.push(sign * x);
        }
    }
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    let rms = (a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / n).sqrt();
    (cov / (va * vb).sqrt(), rms, a.len())
}

const PAIRS: [(&str, &str, f64); 6] = [
    ("hip_flexion_r_moment", "r_hip_flexion_moment", 1.0),
    ("knee_angle_r_moment", "r_knee_flexion_moment", -1.0),
    ("ankle_angle_r_moment", "r_ankle_dorsiflexion_moment", 1.0),
    ("hip_flexion_l_moment", "l_hip_flexion_moment", 1.0),
    ("knee_angle_l_moment", "l_knee_flexion_moment", -1.0),
    ("ankle_angle_l_moment", "l_ankle_dorsiflexion_moment", 1.0),
];

fn table(dir: &Path, d: &Path, what: &str) -> Vec<(f64, f64)> {
    let cols: Vec<&str> = PAIRS.iter().map(|p| p.1).collect();
    let ours = csv_by_step(&dir.join("dynamics.csv"), &cols);
    let (head, rows) = sto(&d.join("OutputReference/ResultsInverseDynamics/inverse_dynamics.sto"));
    eprintln!("{what}: linkfit against OpenSim's inverse_dynamics.sto, 0.4-1.6 s");
    PAIRS
        .iter()
        .enumerate()
        .map(|(k, (osim, ours_col, sign))| {
            let (r, rms, n) = compare(&ours, k, *sign, &head, &rows, osim);
            eprintln!(
                "  {ours_col:28} r = {r:.3}, RMS {rms:5.1} N·m ({:.3} N·m/kg), {n} frames",
                rms / 72.6
            );
            assert_eq!(n, 73, "{ours_col}");
            (r, rms)
        })
        .collect()
}

fn run(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "linkfit {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_issue_command_line_against_opensim() {
    let Some(d) = folder() else { return };
    let model =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/gait2354-lower-body.toml");
    let s = |p: &Path| p.display().to_string();
    let dir = temp_dir("cli");
    run(&[
        "fit",
        &s(&d.join("subject01_walk1.trc")),
        "--model",
        &s(&model),
        "--static",
        &s(&d.join("subject01_static.trc")),
        "--dynamics",
        "--grf",
        &s(&d.join("subject01_walk1_grf.mot")),
        "--grf-setup",
        &s(&d.join("subject01_walk1_grf.xml")),
        "--mass",
        "72.6",
        "--lowpass",
        "6",
        "--out",
        &s(&dir),
    ]);
    let t = table(&dir, &d, "de Leva inertial parameters, x-y-z joint axes");
    // The ankle follows OpenSim closely; the hip and knee differ by their centres (see the
    // README): OpenSim's hip centre is 4 cm posterior of the Harrington regression's, its knee
    // centre 2 cm posterior of Step 2's.
    let floor = [
        (0.75, 25.0),
        (0.88, 20.0),
        (0.99, 10.0),
        (0.6, 32.0),
        (0.7, 28.0),
        (0.98, 15.0),
    ];
    for ((r, rms), (rmin, rmax)) in t.iter().zip(floor) {
        assert!(*r > rmin && *rms < rmax, "r {r} RMS {rms}");
    }
    // The summary names the mass, the reactions, and the contacts on each foot.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let dy = &summary["dynamics"];
    assert_eq!(dy["body_mass_kg"], 72.6);
    let feet: Vec<&str> = dy["contacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["segment"].as_str().unwrap())
        .collect();
    assert_eq!(
        feet,
        ["r_foot", "r_foot", "r_foot", "l_foot", "l_foot", "l_foot"]
    );
    // The body weighed over a complete step (right strike to left strike): 72.6 kg within 10 %.
    let w = dy["weighed"]["mass_kg"].as_f64().unwrap();
    eprintln!("weighed over a step: {w:.1} kg");
    assert!((w - 72.6).abs() < 7.26, "{w}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn opensim_s_own_segment_masses_and_centres_of_mass() {
    let Some(d) = folder() else { return };
    // The scaled model's femur, tibia and foot (talus + calcaneus + toes), expressed in this
    // model's anatomical frames: thigh origin at the hip centre, shank origin between the
    // malleoli (OpenSim's tibia centre of mass is 0.1846 m below the knee, the shank here
    // ~0.445 m long), foot origin at the heel marker (OpenSim's calcaneus centre of mass is
    // 0.123 m ahead of R.Heel).
    let model_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/gait2354-lower-body.toml");
    let text = std::fs::read_to_string(&model_path).unwrap();
    let mut out = String::new();
    let mut seg = String::new();
    for line in text.lines() {
        if let Some(n) = line.strip_prefix("name = \"") {
            seg = n.trim_end_matches('"').to_string();
        }
        let explicit = |m: f64, com: [f64; 3], i: [f64; 3]| {
            format!(
                "mass_kg = {m}\ncom = [{}, {}, {}]\ninertia = [{}, {}, {}]",
                com[0], com[1], com[2], i[0], i[1], i[2]
            )
        };
        if line.starts_with("table = ") {
            let v = if seg.ends_with("thigh") {
                explicit(
                    8.98404,
                    [0.0, -0.195031, 0.0],
                    [0.129331, 0.0339024, 0.136382],
                )
            } else if seg.ends_with("shank") {
                explicit(
                    3.581,
                    [0.0, 0.445 - 0.184557, 0.0],
                    [0.0486804, 0.00492599, 0.0493565],
                )
            } else {
                explicit(1.51315, [0.12, 0.013, 0.0], [0.0017, 0.0042, 0.0045])
            };
            out.push_str(&v);
            out.push('\n');
            continue;
        }
        if line.starts_with("from = \"joint(") || line.starts_with("to = \"joint(") {
            continue;
        }
        if line.starts_with("from = \"") && line.contains("Heel")
            || line.starts_with("to = \"") && line.contains("Toe.Tip\"")
        {
            continue;
        }
        out.push_str(line);
        out.push('\n');
    }
    let dir = temp_dir("osim-bsip");
    std::fs::create_dir_all(&dir).unwrap();
    let m = dir.join("gait2354-opensim-bsip.toml");
    std::fs::write(&m, out).unwrap();
    let s = |p: &Path| p.display().to_string();
    let fitdir = dir.join("fit");
    run(&[
        "fit",
        &s(&d.join("subject01_walk1.trc")),
        "--model",
        &s(&m),
        "--static",
        &s(&d.join("subject01_static.trc")),
        "--dynamics",
        "--grf",
        &s(&d.join("subject01_walk1_grf.mot")),
        "--grf-setup",
        &s(&d.join("subject01_walk1_grf.xml")),
        "--mass",
        "72.6",
        "--lowpass",
        "6",
        "--out",
        &s(&fitdir),
    ]);
    let t = table(&fitdir, &d, "OpenSim's segment masses and centres of mass");
    assert!(t[2].0 > 0.99);
    let _ = std::fs::remove_dir_all(&dir);
}
