//! Static calibration (CAST): landmarks calibrated in one trial and reconstructed in another
//! from the segment's markers. On simulated trials the reconstructed landmarks are the true
//! ones and the angles equal docs/method.md's table from the truth; gaps leave frames missing with a
//! reason; bad input is a named error. On sample_26 (Standing_Hybrid -> Walking_Hybrid) and the
//! Innovative Sports Training pair, landmarks are reconstructed and angles produced.

mod common;

use common::need::data_dir;
use common::{angles, rotation_angle, table_frames};
use linkfit::estimate::calibration::LandmarkGap;
use linkfit::estimate::euler::Sequence;
use linkfit::estimate::{
    anatomical_kinematics, calibrate, fit, AnatomyOptions, CalibrationError, CalibrationOptions,
    FitOptions,
};
use linkfit::model::{from_toml_str, labels, load, Model};
use linkfit::simulate::{simulate, SimOptions};
use linkfit::trial::{Markers, Trial};
use nalgebra::Vector3;
use std::path::Path;

/// paper-right-leg with MM a landmark of the shank (cluster TT, HF, LM) and l-PSIS a landmark
/// of the pelvis (cluster r-ASIS, l-ASIS, r-PSIS).
fn landmark_model() -> Model {
    let text = linkfit::model::builtin::source("paper-right-leg")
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
optional = ["HF"]                 # validation only (its v-marker): a trial may lack it
frame = { triad = ["TT", "LM", "MM"] }"#,
            r#"markers = ["TT", "HF", "LM"]
landmarks = ["MM"]
frame = "cluster""#,
        );
    let m = from_toml_str(&text, Path::new("landmarks.toml")).unwrap();
    assert_eq!(m.segments[2].landmarks, vec!["MM".to_string()]);
    m
}

/// The trial without the markers `drop`.
fn without(trial: &Trial, drop: &[&str]) -> Trial {
    let keep: Vec<usize> = (0..trial.markers.n_markers())
        .filter(|&i| !drop.contains(&trial.markers.labels()[i].as_str()))
        .collect();
    let labels = keep
        .iter()
        .map(|&i| trial.markers.labels()[i].clone())
        .collect();
    let n = trial.n_frames();
    let samples = (0..n).flat_map(|t| keep.iter().map(move |&i| (t, i)).collect::<Vec<_>>());
    let m =
        Markers::from_samples(labels, n, samples.map(|(t, i)| trial.markers.get(t, i))).unwrap();
    let mut out = Trial::from_markers(m, trial.point_rate_hz);
    out.source = format!("{} without {}", trial.source, drop.join(", "));
    out
}

fn sim(frames: usize, yaw: f64, gaps: usize) -> linkfit::simulate::Simulation {
    simulate(&SimOptions {
        frames,
        yaw_deg: yaw,
        gaps,
        gap_frames: 40,
        seed: 7,
        ..Default::default()
    })
    .unwrap()
}

#[test]
fn reconstructed_landmarks_are_the_true_ones_and_angles_match_the_table() {
    let model = landmark_model();
    let stat = sim(240, 20.0, 0);
    let cal = calibrate(&stat.trial, &model).unwrap();
    assert_eq!(cal.segments.len(), 2);
    let walk = sim(600, -70.0, 0);
    let mut trial = without(&walk.trial, &["MM", "l-PSIS"]);
    let rec = cal
        .reconstruct(&mut trial, &CalibrationOptions::default())
        .unwrap();
    assert_eq!(rec.landmarks.len(), 2);
    for t in 0..600 {
        for name in ["MM", "l-PSIS"] {
            let i = trial.markers.index_of(name).unwrap();
            let got = trial.markers.get(t, i).unwrap();
            let want = walk.truth.landmark(name, t).unwrap();
            assert!(
                (got - want).norm() < 1e-9,
                "{name} frame {t}: {}",
                (got - want).norm()
            );
        }
    }
    let f = fit(&trial, &model, &FitOptions::default()).unwrap();
    let k = anatomical_kinematics(&trial, &model, &f, &AnatomyOptions::default()).unwrap();
    let mut worst = 0.0f64;
    for t in 0..600 {
        let p = |n: &str| walk.truth.landmark(n, t).unwrap();
        let e = table_frames(
            &p,
            Vector3::from(walk.truth.joints[0].centre_m[t]),
            Vector3::from(walk.truth.joints[1].centre_m[t]),
        );
        for (s, (_, a)) in e.iter().enumerate() {
            let got = *k.segments[s].poses.pose(t).unwrap();
            worst = worst.max(rotation_angle(a, &got.rotation));
        }
        for j in 0..3 {
            let want = angles::xyz(&(e[j].1.transpose() * e[j + 1].1));
            let got = k.joints[j].euler[t].unwrap();
            worst = worst
                .max((want[0] - got.phi).abs())
                .max((want[1] - got.theta).abs())
                .max((want[2] - got.psi).abs());
        }
    }
    assert!(worst < 1e-6, "{worst} rad");
}

#[test]
fn gaps_leave_frames_missing_with_reasons_never_garbage() {
    let model = landmark_model();
    let cal = calibrate(&sim(200, 0.0, 0).trial, &model).unwrap();
    let walk = sim(900, 10.0, 12);
    let mut trial = without(&walk.trial, &["MM", "l-PSIS"]);
    let rec = cal
        .reconstruct(&mut trial, &CalibrationOptions::default())
        .unwrap();
    let mm = rec.landmarks.iter().find(|l| l.name == "MM").unwrap();
    assert!(!mm.missing.is_empty() && mm.frames + mm.missing.len() == 900);
    let i = trial.markers.index_of("MM").unwrap();
    for t in 0..900 {
        let shank_present = ["TT", "HF", "LM"]
            .iter()
            .filter(|m| !walk.truth.in_gap(m, t))
            .count();
        match trial.markers.get(t, i) {
            Some(p) => {
                assert!(shank_present >= 3);
                assert!((p - walk.truth.landmark("MM", t).unwrap()).norm() < 1e-9);
            }
            None => {
                assert!(shank_present < 3, "frame {t}");
                assert!(mm
                    .missing
                    .iter()
                    .any(|(f, r)| *f == t && matches!(r, LandmarkGap::TooFewMarkers(n) if *n < 3)));
            }
        }
    }
    let f = fit(&trial, &model, &FitOptions::default()).unwrap();
    let k = anatomical_kinematics(&trial, &model, &f, &AnatomyOptions::default()).unwrap();
    let mut present = 0;
    for (t, e) in k.joints[2].euler.iter().enumerate() {
        match e {
            Some(e) => {
                present += 1;
                assert!(e.phi.is_finite() && e.theta.is_finite() && e.psi.is_finite());
            }
            None => assert!(
                k.segments[2].poses.pose(t).is_none() || k.segments[3].poses.pose(t).is_none(),
                "frame {t} missing without a reason"
            ),
        }
    }
    assert!(present > 300 && present < 900, "{present}");
}

#[test]
fn static_trial_missing_a_landmark_is_an_error() {
    let model = landmark_model();
    let stat = without(&sim(100, 0.0, 0).trial, &["MM"]);
    let e = calibrate(&stat, &model).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, CalibrationError::StaticPointMissing { .. }),
        "{msg}"
    );
    assert!(
        msg.contains("segment shank") && msg.contains("landmark MM is absent"),
        "{msg}"
    );
}

#[test]
fn walk_whose_cluster_differs_from_the_static_trial_is_an_error() {
    let model = landmark_model();
    let cal = calibrate(&sim(100, 0.0, 0).trial, &model).unwrap();
    let walk = sim(300, 0.0, 0);
    let mut trial = without(&walk.trial, &["MM", "l-PSIS"]);
    // HF stuck 3 cm lower on the shank than in the static trial.
    let hf = trial.markers.index_of("HF").unwrap();
    for t in 0..300 {
        let p = trial.markers.get(t, hf).unwrap();
        trial
            .markers
            .set(t, hf, Some(p - Vector3::new(0.0, 0.0, 0.03)));
    }
    let e = cal
        .reconstruct(&mut trial, &CalibrationOptions::default())
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(&e, CalibrationError::ClusterMismatch(m) if m.marker == "HF" && m.segment == "shank"),
        "{msg}"
    );
    assert!(msg.contains("marker HF") && msg.contains("mm"), "{msg}");
}

/// Reads a C3D file and clears the samples stored exactly at the lab origin: the sample_26
/// walks store their gaps as (0, 0, 0) with a valid residual (ezc3d, like our reader, keeps
/// them as measured), and a marker exactly at the origin is no measurement.
fn read(path: &Path) -> Option<Trial> {
    match linkfit::io::read_trial(path) {
        Ok(mut t) => {
            for f in 0..t.n_frames() {
                for i in 0..t.markers.n_markers() {
                    if t.markers.get(f, i).is_some_and(|p| p == Vector3::zeros()) {
                        t.markers.set(f, i, None);
                    }
                }
            }
            Some(t)
        }
        Err(e) => {
            println!("cannot read {}: {e}", path.display());
            None
        }
    }
}

/// Calibrates on `stat`, reconstructs and fits `walk`; returns the knee flexion peak (deg) and
/// the frames with angles of the right knee.
fn calibrated_walk(
    model: &Model,
    stat: &Path,
    walk: &Path,
    opts: &CalibrationOptions,
) -> (f64, usize, usize) {
    let mut s = read(stat).unwrap();
    labels::apply(&mut s, model, None).unwrap();
    let cal = calibrate(&s, model).unwrap_or_else(|e| panic!("{e}"));
    let mut w = read(walk).unwrap();
    labels::apply(&mut w, model, None).unwrap();
    let rec = cal
        .reconstruct(&mut w, opts)
        .unwrap_or_else(|e| panic!("{e}"));
    for (seg, m, n) in &rec.outliers {
        println!("  {seg}: {m} dropped from the fit in {n} frames");
    }
    for l in &rec.landmarks {
        println!(
            "  {}: {} landmark {} placed in {} frames, missing in {}",
            walk.file_name().unwrap().to_string_lossy(),
            l.segment,
            l.name,
            l.frames,
            l.missing.len()
        );
        assert!(l.frames > 0);
    }
    let f = fit(&w, model, &FitOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let k = anatomical_kinematics(&w, model, &f, &AnatomyOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let knee = model.joint_index("r_knee").unwrap();
    let mut peak = f64::MIN;
    let mut with = 0;
    for t in 0..w.n_frames() {
        match k.joints[knee].clinical(t, Sequence::Xyz) {
            Some(c) => {
                assert!(c.iter().all(|v| v.is_finite()));
                peak = peak.max(c[0].to_degrees());
                with += 1;
            }
            None => {
                let seg = &k.segments[model.joints[knee].child].poses;
                let par = &k.segments[model.joints[knee].parent].poses;
                assert!(
                    seg.pose(t).is_none() || par.pose(t).is_none(),
                    "frame {t} has no angle and no reason"
                );
            }
        }
    }
    for r in &k.regressions {
        println!(
            "  {}: Harrington vs Step 2 hip {:.1} mm",
            r.joint,
            r.distance_m * 1e3
        );
    }
    (peak, with, w.n_frames())
}

#[test]
fn sample_26_walks_with_static_calibration() {
    let Some(data) = data_dir() else {
        return;
    };
    let dir = data.join("c3dio/tests/c3d_org_samples/sample_26");
    let model_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/sample26-lower-body.toml");
    let model = load(model_path.to_str().unwrap()).unwrap();
    // The shank markers of this set are separate skin markers, not a rigid plate: between the
    // standing and the walking trials their distances change by up to 15 mm (R_SHANK_2 to
    // R_SHANK_4: 91.6 mm standing, 106 mm walking), which the default 10 mm tolerance rejects.
    let opts = CalibrationOptions {
        max_distance_change_m: 0.02,
        max_marker_residual_m: 0.015,
    };
    let strict = CalibrationOptions::default();
    let mut s1 = read(&dir.join("Standing_Hybrid_1.c3d")).unwrap();
    labels::apply(&mut s1, &model, None).unwrap();
    let mut w1 = read(&dir.join("Walking_Hybrid_1_1.c3d")).unwrap();
    let e = calibrate(&s1, &model)
        .unwrap()
        .reconstruct(&mut w1, &strict)
        .unwrap_err();
    assert!(
        e.to_string().contains("segment r_shank") && e.to_string().contains("R_SHANK_"),
        "{e}"
    );
    for walk in [
        "Walking_Hybrid_1_1",
        "Walking_Hybrid_1_2",
        "Walking_Hybrid_1_3",
        "Walking_Hybrid_1_4",
        "Walking_Hybrid_1_5",
    ] {
        let (peak, with, of) = calibrated_walk(
            &model,
            &dir.join("Standing_Hybrid_1.c3d"),
            &dir.join(format!("{walk}.c3d")),
            &opts,
        );
        println!("{walk}: right knee flexion peak {peak:.1} deg, angles in {with} of {of} frames");
        assert!(with > of / 3, "{walk}: {with} of {of}");
        assert!(
            (40.0..80.0).contains(&peak),
            "{walk}: knee flexion peak {peak}"
        );
    }
    // The other session's standing trial does not fit these clusters: a named error.
    let mut s = read(&dir.join("Standing_Hybrid_2.c3d")).unwrap();
    labels::apply(&mut s, &model, None).unwrap();
    let cal = calibrate(&s, &model).unwrap();
    let mut w = read(&dir.join("Walking_Hybrid_1_1.c3d")).unwrap();
    let e = cal.reconstruct(&mut w, &opts).unwrap_err();
    println!("Standing_Hybrid_2 -> Walking_Hybrid_1_1: {e}");
    assert!(matches!(e, CalibrationError::ClusterMismatch(_)), "{e}");
}

#[test]
fn innovative_sports_training_pair_with_static_calibration() {
    let Some(data) = data_dir() else {
        return;
    };
    let dir = data.join("c3dio/tests/c3d_org_samples/sample_00/Innovative Sports Training");
    let model_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/ist-lower-body.toml");
    let model = load(model_path.to_str().unwrap()).unwrap();
    let (peak, with, of) = calibrated_walk(
        &model,
        &dir.join("Static Pose.c3d"),
        &dir.join("Gait with EMG.c3d"),
        &CalibrationOptions::default(),
    );
    println!("IST gait: right knee flexion peak {peak:.1} deg, angles in {with} of {of} frames");
    assert!(with > of / 2);
    assert!((40.0..80.0).contains(&peak), "knee flexion peak {peak}");
}
