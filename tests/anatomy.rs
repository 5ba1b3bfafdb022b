//! Step 3 on simulated trials: the anatomical frames and joint angles of `paper-right-leg`
//! equal those computed directly from the true landmarks and joint centres by docs/method.md's
//! table, within 1e-6 rad, under several lab orientations; the Harrington regression finds the
//! simulator's (Harrington-placed) hip; degenerate and invalid definitions are named errors.

mod common;

use common::{angles, rotation_angle, table_frames};
use linkfit::estimate::euler::Sequence;
use linkfit::estimate::{
    anatomical_kinematics, fit, AnatomyError, AnatomyOptions, FitOptions, FrameKind,
};
use linkfit::model::{builtin, from_toml_str, JointKind, Side};
use linkfit::simulate::{simulate, SimOptions};
use nalgebra::Vector3;
use std::path::Path;

fn check_against_truth(yaw: f64, seq: Sequence) {
    let sim = simulate(&SimOptions {
        frames: 500,
        yaw_deg: yaw,
        ..Default::default()
    })
    .unwrap();
    let model = builtin::paper_right_leg();
    let f = fit(&sim.trial, &model, &FitOptions::default()).unwrap();
    let opts = AnatomyOptions {
        sequence: seq,
        ..Default::default()
    };
    let k = anatomical_kinematics(&sim.trial, &model, &f, &opts).unwrap();
    assert_eq!(k.frames, FrameKind::Anatomical);
    let truth = &sim.truth;
    let (mut worst_rad, mut worst_m, mut worst_angle) = (0.0f64, 0.0f64, 0.0f64);
    for t in 0..500 {
        let p = |n: &str| truth.landmark(n, t).unwrap();
        let hjc = Vector3::from(truth.joints[0].centre_m[t]);
        let kjc = Vector3::from(truth.joints[1].centre_m[t]);
        let expected = table_frames(&p, hjc, kjc);
        for (s, (o, a)) in expected.iter().enumerate() {
            let got = *k.segments[s].poses.pose(t).unwrap();
            worst_rad = worst_rad.max(rotation_angle(a, &got.rotation));
            worst_m = worst_m.max((o - got.origin).norm());
        }
        let kinds = [JointKind::Hip, JointKind::Knee, JointKind::Ankle];
        for (j, kind) in kinds.iter().enumerate() {
            // The angles by the test's own closed forms and sign table (common::angles).
            let rel = expected[j].1.transpose() * expected[j + 1].1;
            let isb = seq == Sequence::Zxy;
            let e = if isb {
                angles::zxy(&rel)
            } else {
                angles::xyz(&rel)
            };
            let g = k.joints[j].euler[t].unwrap();
            for (x, y) in e.iter().zip([g.phi, g.theta, g.psi]) {
                worst_angle = worst_angle.max((x - y).abs());
            }
            let c = k.joints[j].clinical(t, seq).unwrap();
            let ce = angles::clinical(&rel, isb, *kind == JointKind::Knee, false);
            for (x, y) in c.iter().zip(ce) {
                worst_angle = worst_angle.max((x - y).abs());
            }
        }
    }
    assert!(
        worst_rad < 1e-6,
        "yaw {yaw}: frame posture off by {worst_rad} rad"
    );
    assert!(worst_m < 1e-6, "yaw {yaw}: frame origin off by {worst_m} m");
    assert!(
        worst_angle < 1e-6,
        "yaw {yaw}: joint angle off by {worst_angle} rad"
    );
    // Harrington's hip, placed by the published equations (mm) in the table's pelvis frame
    // built from the true landmarks, against the regression's, and Step 2's distance to it.
    let r = &k.regressions[0];
    assert_eq!(r.joint, "hip");
    let p0 = |n: &str| truth.landmark(n, 0).unwrap();
    let (o, a) = table_frames(&p0, Vector3::zeros(), Vector3::zeros())[0];
    let pw = (p0("r-ASIS") - p0("l-ASIS")).norm() * 1e3;
    let pd =
        ((p0("r-ASIS") + p0("l-ASIS")) / 2.0 - (p0("r-PSIS") + p0("l-PSIS")) / 2.0).norm() * 1e3;
    let want = o + a * Vector3::new(-0.24 * pd - 9.9, -0.30 * pw - 10.9, 0.33 * pw + 7.3) * 1e-3;
    let link = *f.segments[0].link.pose(0).unwrap();
    let got = link.transform(&Vector3::from(r.centre_parent_m));
    assert!(
        (got - want).norm() < 1e-9,
        "regression centre off by {} m",
        (got - want).norm()
    );
    let true_hip = Vector3::from(truth.joints[0].centre_m[0]);
    assert!(
        ((want - true_hip).norm() - r.distance_m).abs() < 1e-6,
        "{}",
        r.distance_m
    );
    assert!((r.pelvic_width_m - 0.24).abs() < 1e-9);
    // The simulated knee flexes 2-60 deg: the clinical knee flexion is positive and peaks there.
    let peak = (0..500)
        .filter_map(|t| k.joints[1].clinical(t, seq))
        .map(|c| c[0].to_degrees())
        .fold(f64::MIN, f64::max);
    assert!((45.0..75.0).contains(&peak), "knee flexion peak {peak}");
}

#[test]
fn anatomical_frames_and_angles_equal_the_table_from_the_truth() {
    for yaw in [0.0, 37.0, 145.0, -100.0] {
        check_against_truth(yaw, Sequence::Xyz);
    }
    check_against_truth(60.0, Sequence::Zxy);
}

#[test]
fn tentative_option_keeps_link_frames() {
    let sim = simulate(&SimOptions {
        frames: 200,
        ..Default::default()
    })
    .unwrap();
    let model = builtin::paper_right_leg();
    let f = fit(&sim.trial, &model, &FitOptions::default()).unwrap();
    let opts = AnatomyOptions {
        tentative: true,
        ..Default::default()
    };
    let k = anatomical_kinematics(&sim.trial, &model, &f, &opts).unwrap();
    assert_eq!(k.frames, FrameKind::Tentative);
    for (s, seg) in k.segments.iter().enumerate() {
        assert!(seg.transform.is_none());
        assert_eq!(seg.poses, f.segments[s].link);
    }
}

fn right_leg_text() -> &'static str {
    builtin::source("paper-right-leg").unwrap()
}

#[test]
fn degenerate_definition_is_a_named_error() {
    // The pelvis's second direction parallel to its first axis.
    let text = right_leg_text().replace(
        r#"second = { axis = "x", from = "mid(r-PSIS, l-PSIS)", to = "mid(r-ASIS, l-ASIS)" }"#,
        r#"second = { axis = "x", from = "l-ASIS", to = "mid(r-ASIS, l-ASIS)" }"#,
    );
    let model = from_toml_str(&text, Path::new("degenerate.toml")).unwrap();
    let sim = simulate(&SimOptions {
        frames: 100,
        ..Default::default()
    })
    .unwrap();
    let f = fit(&sim.trial, &model, &FitOptions::default()).unwrap();
    let e = anatomical_kinematics(&sim.trial, &model, &f, &AnatomyOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, AnatomyError::Degenerate { ref segment, .. } if segment == "pelvis"),
        "{msg}"
    );
    assert!(
        msg.contains("second axis x") && msg.contains("deg from the first axis z"),
        "{msg}"
    );
    // A landmark absent from the trial names the marker and the remedy.
    let text = right_leg_text()
        .replace(
            r#"markers = ["GT", "LE", "ME"]"#,
            r#"markers = ["GT", "LE", "ME"]
landmarks = ["FH"]"#,
        )
        .replace(r#"origin = "joint(hip)""#, r#"origin = "FH""#);
    let model = from_toml_str(&text, Path::new("landmark.toml")).unwrap();
    let f = fit(&sim.trial, &model, &FitOptions::default()).unwrap();
    let e = anatomical_kinematics(&sim.trial, &model, &f, &AnatomyOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, linkfit::estimate::AnatomyError::MarkerAbsent { .. })
            && msg.contains("segment thigh")
            && msg.contains("marker FH is not in the trial")
            && msg.contains("static calibration"),
        "{msg}"
    );
}

#[test]
fn invalid_definitions_are_load_errors() {
    let cases = [
        (
            r#"origin = "joint(hip)""#,
            r#"origin = "joint(ankle)""#,
            "joint(ankle) is not a joint of thigh",
        ),
        (
            r#"second = { axis = "z", from = "ME", to = "LE" }"#,
            r#"second = { axis = "y", from = "ME", to = "LE" }"#,
            "both give axis y",
        ),
        (
            r#"second = { axis = "z", from = "ME", to = "LE" }"#,
            r#"second = { axis = "z", from = "ME", to = "TT" }"#,
            "\"TT\" is not a marker or landmark of thigh",
        ),
        (
            r#"first = { axis = "x", from = "CT", to = "mid(MTP2, MTP5)" }"#,
            r#"first = { axis = "x", from = "mid(MTP5, MTP2)", to = "mid(MTP2, MTP5)" }"#,
            "from and to are the same point",
        ),
        (r#"kind = "knee""#, r#"kind = "elbow""#, "kind \"elbow\""),
    ];
    for (from, to, expect) in cases {
        let text = right_leg_text().replacen(from, to, 1);
        assert_ne!(text, right_leg_text(), "{from}");
        let msg = from_toml_str(&text, Path::new("bad.toml"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains(expect), "{expect:?} not in: {msg}");
        assert!(msg.contains("bad.toml:"), "{msg}");
    }
}

#[test]
fn lower_body_model_is_mirrored_on_the_left() {
    let m = builtin::get("paper-lower-body").unwrap();
    assert_eq!(m.segments.len(), 7);
    assert_eq!(m.joints.len(), 6);
    for j in &m.joints {
        let left = j.name.starts_with("l_");
        assert_eq!(
            j.side,
            if left { Side::Left } else { Side::Right },
            "{}",
            j.name
        );
        assert!(j.kind.is_some());
    }
    assert!(m.segments.iter().all(|s| s.anatomical.is_some()));
}

#[test]
fn output_folder_holds_anatomical_poses_angles_and_step3() {
    let sim = simulate(&SimOptions {
        frames: 120,
        ..Default::default()
    })
    .unwrap();
    let model = builtin::paper_right_leg();
    let f = fit(&sim.trial, &model, &FitOptions::default()).unwrap();
    let k = anatomical_kinematics(&sim.trial, &model, &f, &AnatomyOptions::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("linkfit-anatomy-out-{}", std::process::id()));
    linkfit::output::write_fit_kinematics(&dir, &f, &k).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["step3"]["frames"], "anatomical");
    assert_eq!(summary["step3"]["angles"], "xyz");
    assert!(summary["step3"]["anatomical_transforms"]["thigh"]["origin_m"].is_array());
    assert_eq!(summary["step3"]["hip_regressions"][0]["joint"], "hip");
    let angles = std::fs::read_to_string(dir.join("angles.csv")).unwrap();
    let mut lines = angles.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let row: Vec<&str> = lines.nth(50).unwrap().split(',').collect();
    let col = |n: &str| {
        head.iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let want = k.joints[1].clinical(50, Sequence::Xyz).unwrap()[0].to_degrees();
    let got: f64 = row[col("knee_flexion")].parse().unwrap();
    assert!((got - want).abs() < 1e-5, "{got} {want}");
    for c in [
        "hip_adduction",
        "hip_internal_rotation",
        "ankle_dorsiflexion",
        "ankle_inversion",
    ] {
        col(c);
    }
    let poses = std::fs::read_to_string(dir.join("poses.csv")).unwrap();
    let prow: Vec<&str> = poses.lines().nth(1).unwrap().split(',').collect();
    let ox: f64 = prow[2].parse().unwrap();
    assert!((ox - k.segments[0].poses.pose(0).unwrap().origin.x).abs() < 1e-6);
    std::fs::remove_dir_all(&dir).ok();
}
