//! OpenSim itself reads linkfit's exports: `angles.mot` through `opensim.Storage` and the
//! `joint_centres.trc` / `vmarkers.trc` through `opensim.TimeSeriesTableVec3`, by the Python
//! bindings of OpenSim 4.x (`pip install opensim`), run by `LINKFIT_PYTHON` (default
//! `python3`). Skipped, with a line saying so, where that Python cannot import `opensim`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn linkfit(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "linkfit {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn temp_dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-opensim-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `column` of linkfit's own angles.csv, as numbers (empty cells skipped).
fn csv_column(path: &Path, column: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == column).unwrap();
    lines
        .filter_map(|l| l.split(',').nth(k).and_then(|c| c.parse().ok()))
        .collect()
}

#[test]
fn opensim_reads_the_mot_and_trc_exports() {
    let Some(python) = common::need::python_with_opensim() else {
        return;
    };
    let dir = temp_dir();
    let trial = dir.join("walk.c3d");
    let out = dir.join("fit");
    let (trial_s, out_s) = (trial.to_str().unwrap(), out.to_str().unwrap());
    linkfit(&[
        "simulate",
        "--out",
        trial_s,
        "--frames",
        "600",
        "--noise-mm",
        "0.5",
    ]);
    linkfit(&[
        "fit",
        trial_s,
        "--model",
        "paper-right-leg",
        "--export",
        "mot",
        "--out",
        out_s,
    ]);

    let script = r#"
import json, sys
import opensim as osim
d = sys.argv[1]
s = osim.Storage(d + '/angles.mot')
labels = s.getColumnLabels()
col = osim.ArrayDouble()
s.getDataColumn('knee_flexion', col)
res = {'rows': s.getSize(), 'in_degrees': bool(s.isInDegrees()),
       'labels': [labels.get(i) for i in range(labels.getSize())],
       'knee_flexion': [col.get(i) for i in range(col.getSize())]}
for f in ['joint_centres', 'vmarkers']:
    t = osim.TimeSeriesTableVec3(d + '/' + f + '.trc')
    res[f] = {'rows': t.getNumRows(), 'labels': list(t.getColumnLabels()),
              'units': t.getTableMetaDataAsString('Units')}
print(json.dumps(res))
"#;
    // OpenSim writes opensim.log into its working folder: keep it in the temp folder.
    let run = Command::new(&python)
        .args(["-c", script, out_s])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "OpenSim failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    let json_line = stdout.lines().rev().find(|l| l.starts_with('{')).unwrap();
    let v: serde_json::Value = serde_json::from_str(json_line).unwrap();

    assert_eq!(v["rows"], 600);
    assert_eq!(v["in_degrees"], true);
    let labels: Vec<&str> = v["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    assert_eq!(labels[0], "time");
    for c in ["hip_flexion", "knee_flexion", "ankle_dorsiflexion"] {
        assert!(labels.contains(&c), "{c} missing from {labels:?}");
    }
    // OpenSim's reading of the knee flexion equals linkfit's angles.csv.
    let ours = csv_column(&out.join("angles.csv"), "knee_flexion");
    let theirs: Vec<f64> = v["knee_flexion"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(ours.len(), theirs.len());
    let worst = ours
        .iter()
        .zip(&theirs)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-5, "knee flexion differs by {worst} deg");
    assert!(
        ours.iter().cloned().fold(f64::MIN, f64::max) > 40.0,
        "a walk flexes the knee"
    );

    assert_eq!(v["joint_centres"]["rows"], 600);
    assert_eq!(
        v["joint_centres"]["labels"],
        serde_json::json!(["hip", "knee", "ankle"])
    );
    assert_eq!(v["joint_centres"]["units"], "mm");
    assert_eq!(v["vmarkers"]["rows"], 600);
    assert_eq!(v["vmarkers"]["labels"].as_array().unwrap().len(), 14);
    std::fs::remove_dir_all(&dir).unwrap();
}
