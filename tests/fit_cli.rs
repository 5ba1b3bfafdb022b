//! `linkfit fit` end to end on the real Qualisys walk: the output folder and its contents.

mod common;

use std::process::Command;

#[test]
fn fit_writes_the_output_folder() {
    let Some(data) = common::need::data_file("ezc3d-testFiles/Qualisys.c3d") else {
        return;
    };
    let out = std::env::temp_dir().join(format!("linkfit-fit-cli-{}", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args([
            "fit",
            data.to_str().unwrap(),
            "--model",
            "paper-right-leg",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    assert!(
        stdout.contains("hip") && stdout.contains("mean ± SD"),
        "{stdout}"
    );
    for f in ["joint_centres.trc", "vmarkers.trc"] {
        let text = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(text.starts_with("PathFileType"), "{f}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["model"], "paper-right-leg");
    assert_eq!(summary["frames"], 340);
    assert_eq!(summary["joints"]["knee"]["parent"], "thigh");
    assert_eq!(summary["joints"]["knee"]["frames_used"], 340);
    let r = summary["joints"]["hip"]["r_parent_m"].as_array().unwrap();
    assert_eq!(r.len(), 3);
    let gt = summary["vmarkers"]["GT"]["mean_m"].as_f64().unwrap();
    assert!(gt > 0.0 && gt < 0.03);
    let thigh = summary["segments"]["thigh"]["length_m"].as_f64().unwrap();
    assert!((0.3..0.5).contains(&thigh));
    let poses = std::fs::read_to_string(out.join("poses.csv")).unwrap();
    let mut lines = poses.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(head.len(), 2 + 4 * 12);
    assert_eq!(
        &head[..5],
        &["frame", "time_s", "pelvis_ox", "pelvis_oy", "pelvis_oz"]
    );
    assert_eq!(lines.clone().count(), 340);
    // Every posture row is a rotation: columns of unit length.
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let r = &v[5..14];
        for c in 0..3 {
            let n = (r[c] * r[c] + r[3 + c] * r[3 + c] + r[6 + c] * r[6 + c]).sqrt();
            assert!((n - 1.0).abs() < 1e-8);
        }
    }
    let angles = std::fs::read_to_string(out.join("angles.csv")).unwrap();
    let head = angles.lines().next().unwrap();
    // paper-right-leg has anatomical frames: the Euler columns, then the clinical ones.
    assert!(
        head.contains("ankle_phi,ankle_theta,ankle_psi,hip_flexion,hip_adduction"),
        "{head}"
    );
    assert!(
        head.ends_with("ankle_inversion,ankle_internal_rotation"),
        "{head}"
    );
    assert_eq!(angles.lines().count(), 341);
    // Errors name what is wrong.
    let bad = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args([
            "fit",
            data.to_str().unwrap(),
            "--model",
            "no-such-model",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("no-such-model"));
    std::fs::remove_dir_all(&out).ok();
}
