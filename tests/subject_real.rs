//! Subject calibration on real visits.
//!
//! - BTKData's functional visit (`Input/C3DSamples/others`): `FunctionalStatic.c3d` as the
//!   static trial, `FunctionalLHip.c3d` (a left-hip star arc) calibrating the left hip,
//!   `FunctionalWalk.c3d` fitted with the subject file: no weak-direction warning for that hip,
//!   and its centre is compared with the walk-alone centre and with the lab's own SCoRE centre
//!   stored in the walk (`LeftHipCenterScore`, computed by the lab's software, not by linkfit).
//! - c3dio's sample_26 as one visit: a subject file made from `Standing_Hybrid_1.c3d` alone gives
//!   the walks exactly the angles of today's `--static` path.
//! - A functional trial whose clusters are not the static trial's is a named error.

mod common;

use common::need::data_dir;
use linkfit::pipeline::{run, FitRequest};
use linkfit::visit::{run_calibrate, write_subject, CalibrateRequest, FunctionalSpec};
use std::path::{Path, PathBuf};

fn model_file(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/models")
        .join(name)
        .display()
        .to_string()
}

/// Whether `w` says joint `joint`'s centre is weakly determined or undetermined.
fn weak_warning(w: &linkfit::estimate::Warning, joint: &str) -> bool {
    use linkfit::estimate::Warning;
    matches!(
        w,
        Warning::WeaklyDetermined { .. } | Warning::Undetermined { .. }
    ) && w.joint() == Some(joint)
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-subject-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn btk_functional_visit_calibrates_the_left_hip_for_the_walk() {
    let Some(data) = data_dir() else {
        return;
    };
    let dir = data.join("BTKData/Input/C3DSamples/others");
    let model = model_file("btk-functional-lower-body.toml");
    let path = |f: &str| dir.join(f).display().to_string();
    let cal = run_calibrate(&CalibrateRequest {
        model: model.clone(),
        static_trial: Some(path("FunctionalStatic.c3d")),
        functional: vec![FunctionalSpec {
            joints: vec!["l_hip".into()],
            trial: path("FunctionalLHip.c3d"),
        }],
        ..CalibrateRequest::default()
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let hip = cal.subject.joint("l_hip").unwrap();
    let r = &hip.range_of_motion;
    eprintln!(
        "FunctionalLHip: residual {:.2} mm, condition {:.1}, range flexion {:.1}°, abduction {:.1}°, rotation {:.1}° ({}), SD {:.2}/{:.2}/{:.2} mm, Harrington {:.1} mm away",
        hip.residual_rms_m * 1e3,
        hip.condition.unwrap_or(f64::INFINITY),
        r.flexion_deg,
        r.abduction_deg,
        r.rotation_deg,
        r.frames,
        hip.uncertainty.sd_m[0] * 1e3,
        hip.uncertainty.sd_m[1] * 1e3,
        hip.uncertainty.sd_m[2] * 1e3,
        hip.regressions[0].distance_m * 1e3
    );
    assert!(hip.weak.is_empty(), "{:?}", hip.weak);
    assert_eq!(r.frames, "anatomical");
    assert!(r.flexion_deg > 30.0 && r.abduction_deg > 20.0, "{r:?}");
    assert!(cal.warnings.is_empty(), "{:?}", cal.warnings);
    let out = temp("btk");
    let subject_path = out.join("subject.toml");
    write_subject(&subject_path, &cal.subject).unwrap();

    let walk = path("FunctionalWalk.c3d");
    let with = run(&FitRequest {
        subject: Some(subject_path.display().to_string()),
        ..FitRequest::new(walk.clone(), model.clone())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let alone = run(&FitRequest::new(walk.clone(), model.clone())).unwrap();
    // The walk alone warns about the left hip; with the subject file it does not.
    assert!(alone
        .fit
        .warnings
        .iter()
        .any(|w| w.joint() == Some("l_hip")));
    assert!(
        !with.fit.warnings.iter().any(|w| w.joint() == Some("l_hip")),
        "{:?}",
        with.fit.warnings
    );
    let usage = with.calibration.as_ref().unwrap();
    let j = usage.joints.iter().find(|j| j.joint == "l_hip").unwrap();
    assert!(j.source.starts_with("subject file"), "{}", j.source);
    let a = j.this_trial_alone.as_ref().unwrap();
    eprintln!(
        "FunctionalWalk: the walk-alone left hip centre is {:.1} mm from the calibrated one ({} weak direction(s))",
        a.distance_m * 1e3,
        a.weak_directions
    );
    assert!(a.weak_directions >= 1 && a.distance_m > 0.01, "{a:?}");
    // Against the lab's SCoRE centre of the same walk (stored as a point).
    let lab = linkfit::pipeline::read_named(Path::new(&walk)).unwrap();
    let score = lab.markers.index_of("LeftHipCenterScore").unwrap();
    let dist = |f: &linkfit::estimate::Fit| {
        let ji = f.joints.iter().position(|j| j.name == "l_hip").unwrap();
        let mut s = 0.0;
        let mut n = 0;
        for (t, c) in f.joints[ji].centres.iter().enumerate() {
            if let (Some(c), Some(p)) = (c, lab.markers.get(t, score)) {
                s += (c - p).norm();
                n += 1;
            }
        }
        s / n as f64
    };
    let (d_with, d_alone) = (dist(&with.fit), dist(&alone.fit));
    eprintln!(
        "FunctionalWalk: mean distance to the lab's LeftHipCenterScore: {:.1} mm with the subject file, {:.1} mm walk alone",
        d_with * 1e3,
        d_alone * 1e3
    );
    assert!(d_with < d_alone, "{d_with} vs {d_alone}");
    // summary.json says where it came from.
    let dir_out = out.join("walk");
    linkfit::pipeline::write_outputs(&dir_out, &with).unwrap();
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir_out.join("summary.json")).unwrap()).unwrap();
    let joints = summary["calibration"]["joints"].as_array().unwrap();
    assert!(joints.iter().any(|j| j["joint"] == "l_hip"
        && j["source"].as_str().unwrap().starts_with("subject file")
        && j["uncertainty_sd_mm"].as_array().unwrap().len() == 3));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn btk_functional_trial_with_other_clusters_is_a_named_error() {
    let Some(data) = data_dir() else {
        return;
    };
    let dir = data.join("BTKData/Input/C3DSamples/others");
    let model = linkfit::model::load(&model_file("btk-functional-lower-body.toml")).unwrap();
    // The right thigh's plate labelled as the left's (and back) in the star arc.
    let swap = linkfit::model::LabelMap::from_toml_str(
        "[labels]\nLF01 = \"RF01\"\nLF02 = \"RF02\"\nLF03 = \"RF03\"\nLF04 = \"RF04\"\nLF05 = \"RF05\"\nRF01 = \"LF01\"\nRF02 = \"LF02\"\nRF03 = \"LF03\"\nRF04 = \"LF04\"\nRF05 = \"LF05\"\n",
        Path::new("swap.toml"),
    )
    .unwrap();
    let read = |f: &str, map: Option<&linkfit::model::LabelMap>| {
        let mut t = linkfit::pipeline::read_named(&dir.join(f)).unwrap();
        linkfit::model::labels::apply(&mut t, &model, map).unwrap();
        let zeros = linkfit::condition::ConditionOptions {
            zeros_as_missing: true,
            ..Default::default()
        };
        linkfit::condition::condition(&mut t, &zeros).unwrap();
        t
    };
    let stat = read("FunctionalStatic.c3d", None);
    let star = read("FunctionalLHip.c3d", Some(&swap));
    let hip = ["l_hip".to_string()];
    let f = [linkfit::subject::FunctionalTrial {
        trial: &star,
        joints: &hip,
    }];
    let e = linkfit::subject::calibrate(Some(&stat), &f, &model, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("FunctionalLHip.c3d") && e.contains("l_thigh") && e.contains("does not match"),
        "{e}"
    );
    // And a walk with the swapped plates, fitted with a good subject file.
    let good = read("FunctionalLHip.c3d", None);
    let f = [linkfit::subject::FunctionalTrial {
        trial: &good,
        joints: &hip,
    }];
    let cal = linkfit::subject::calibrate(Some(&stat), &f, &model, &Default::default()).unwrap();
    let walk = read("FunctionalWalk.c3d", Some(&swap));
    let e = linkfit::subject::fit_with_subject(&walk, &model, &cal.subject, &Default::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("FunctionalWalk.c3d") && e.contains("l_thigh"),
        "{e}"
    );
}

#[test]
fn sample_26_static_only_subject_gives_the_static_paths_angles() {
    let Some(data) = data_dir() else {
        return;
    };
    let dir = data.join("c3dio/tests/c3d_org_samples/sample_26");
    let model = model_file("sample26-lower-body.toml");
    let stat = dir.join("Standing_Hybrid_1.c3d").display().to_string();
    let cal = run_calibrate(&CalibrateRequest {
        model: model.clone(),
        static_trial: Some(stat.clone()),
        ..CalibrateRequest::default()
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let out = temp("s26");
    let subject_path = out.join("subject.toml");
    write_subject(&subject_path, &cal.subject).unwrap();
    let mut compared = 0;
    for walk in ["Walking_Hybrid_1_1.c3d", "Walking_Hybrid_1_3.c3d"] {
        let trial = dir.join(walk).display().to_string();
        let base = FitRequest {
            cluster_tolerance_m: Some(0.02),
            ..FitRequest::new(trial, model.clone())
        };
        let with_static = run(&FitRequest {
            static_trial: Some(stat.clone()),
            ..base.clone()
        })
        .unwrap_or_else(|e| panic!("{walk}: {e}"));
        let with_subject = run(&FitRequest {
            subject: Some(subject_path.display().to_string()),
            ..base.clone()
        })
        .unwrap_or_else(|e| panic!("{walk}: {e}"));
        let (ka, kb) = (
            with_static.kinematics.as_ref().unwrap(),
            with_subject.kinematics.as_ref().unwrap(),
        );
        let mut worst = 0.0f64;
        for (ja, jb) in ka.joints.iter().zip(&kb.joints) {
            assert_eq!(ja.euler.len(), jb.euler.len());
            for (a, b) in ja.euler.iter().zip(&jb.euler) {
                match (a, b) {
                    (Some(a), Some(b)) => {
                        for (x, y) in [(a.phi, b.phi), (a.theta, b.theta), (a.psi, b.psi)] {
                            worst = worst.max((x - y).abs().to_degrees());
                            compared += 1;
                        }
                    }
                    (None, None) => {}
                    _ => panic!("{walk}: {}: an angle in one path only", ja.name),
                }
            }
        }
        eprintln!("sample_26 {walk}: largest angle difference --subject vs --static: {worst:e}°");
        assert!(worst <= 1e-9, "{walk}: {worst}°");
        let usage = with_subject.calibration.as_ref().unwrap();
        assert!(usage
            .landmarks
            .iter()
            .any(|l| l.landmark == "R_KNEE_LAT" && l.source.starts_with("subject file")));
    }
    assert!(compared > 1000);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn qualisys_walk_hip_follows_the_regression_along_its_weak_direction() {
    let Some(q) = common::need::data_file("ezc3d-testFiles/Qualisys.c3d") else {
        return;
    };
    let req = FitRequest::new(q.display().to_string(), "paper-right-leg-cluster");
    let alone = run(&req).unwrap();
    let prior = run(&FitRequest {
        regression_prior: true,
        ..req.clone()
    })
    .unwrap();
    let reg = |f: &linkfit::pipeline::FittedTrial| {
        f.kinematics.as_ref().unwrap().regressions[0].distance_m
    };
    let (d_alone, d_prior) = (reg(&alone), reg(&prior));
    eprintln!(
        "Qualisys: hip centre {:.1} mm from Harrington alone, {:.1} mm with the regression prior",
        d_alone * 1e3,
        d_prior * 1e3
    );
    assert!(alone.fit.warnings.iter().any(|w| weak_warning(w, "hip")));
    assert!(!prior.fit.warnings.iter().any(|w| weak_warning(w, "hip")));
    assert!(d_prior < d_alone - 0.02, "{d_prior} vs {d_alone}");
    let j = &prior.calibration.as_ref().unwrap().joints[0];
    assert!(j.source.contains("harrington"), "{}", j.source);
}
