//! The simulated calibration visit: a static trial, a hip star arc, knee flexion and a walk of
//! the simulated subject (`linkfit::simulate`, whose truth is built by its own code), with
//! `paper-right-leg-cluster`.
//!
//! - Rigid markers: the calibrated hip centre is the true one (1e-6 m) in every walk frame; the
//!   knee's SARA axis is the true hinge axis (1e-6 rad) and its centre lies on it (1e-6 m), the
//!   position along the axis coming from the model's prior.
//! - With 1 mm noise and with a 1 cm skin artefact, the walk fitted with the subject file has a
//!   smaller hip-centre error than the walk fitted alone, on every seed; with the artefact, the
//!   walk alone with the regression as the prior of its weak direction does too.
//! - The subject file survives its TOML round trip exactly, and bad subjects are named errors.

use linkfit::model::{builtin, Model};
use linkfit::simulate::{simulate, Motion, SimOptions, Simulation};
use linkfit::subject::{
    calibrate, fit_with_subject, CalibrateError, CalibrateOptions, FunctionalTrial, Subject,
    SubjectFitOptions,
};
use nalgebra::Vector3;
use std::path::Path;

fn model() -> Model {
    builtin::get("paper-right-leg-cluster").unwrap()
}

fn sim(motion: Motion, seed: u64, noise_m: f64, artefact_m: f64, frames: usize) -> Simulation {
    simulate(&SimOptions {
        motion,
        seed,
        noise_sd_m: noise_m,
        artefact_m,
        frames,
        ..SimOptions::default()
    })
    .unwrap()
}

struct Visit {
    stat: Simulation,
    star: Simulation,
    knee: Simulation,
    walk: Simulation,
}

fn visit(seed: u64, noise_m: f64, artefact_m: f64) -> Visit {
    Visit {
        stat: sim(Motion::Static, seed, noise_m, artefact_m, 300),
        star: sim(Motion::HipStar, seed + 100, noise_m, artefact_m, 3000),
        knee: sim(Motion::KneeFlexion, seed + 200, noise_m, artefact_m, 1500),
        walk: sim(Motion::Walk, seed + 300, noise_m, artefact_m, 1200),
    }
}

fn subject_of(v: &Visit, m: &Model) -> Subject {
    let hip = ["hip".to_string()];
    let knee = ["knee".to_string()];
    let f = [
        FunctionalTrial {
            trial: &v.star.trial,
            joints: &hip,
        },
        FunctionalTrial {
            trial: &v.knee.trial,
            joints: &knee,
        },
    ];
    calibrate(Some(&v.stat.trial), &f, m, &CalibrateOptions::default())
        .unwrap_or_else(|e| panic!("{e}"))
        .subject
}

/// RMS over the walk's frames of the fitted hip centre's distance from the true one (m).
fn hip_error(fit: &linkfit::estimate::Fit, walk: &Simulation) -> f64 {
    let j = &fit.joints[0];
    let mut ss = 0.0;
    let mut n = 0usize;
    for (t, c) in j.centres.iter().enumerate() {
        if let Some(c) = c {
            let truth = Vector3::from(walk.truth.joints[0].centre_m[t]);
            ss += (c - truth).norm_squared();
            n += 1;
        }
    }
    (ss / n as f64).sqrt()
}

#[test]
fn rigid_visit_recovers_the_hip_centre_and_the_knee_axis() {
    let m = model();
    let v = visit(1, 0.0, 0.0);
    let subject = subject_of(&v, &m);
    // TOML round trip: exactly the same numbers.
    let text = subject.to_toml_string().unwrap();
    let back = Subject::from_toml_str(&text, Path::new("subject.toml")).unwrap();
    assert_eq!(back, subject);
    assert!(text.contains("format = \"linkfit-subject\""), "{text}");

    let hip = subject.joint("hip").unwrap();
    assert!(hip.weak.is_empty(), "{:?}", hip.weak);
    assert!(hip.residual_rms_m < 1e-8, "{}", hip.residual_rms_m);
    assert_eq!(hip.range_of_motion.frames, "anatomical");
    assert!(hip.range_of_motion.flexion_deg > 45.0 && hip.range_of_motion.abduction_deg > 40.0);
    // The Harrington regression beside it: the simulated hip is Harrington's in the bone frame,
    // whose x is not the regression's (the PSIS sit 2 cm higher), so about a centimetre away.
    let reg = &hip.regressions[0];
    assert!(
        reg.method == "harrington" && reg.distance_m < 0.02,
        "{reg:?}"
    );

    let fitted = fit_with_subject(&v.walk.trial, &m, &back, &SubjectFitOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let err = hip_error(&fitted.fit, &v.walk);
    assert!(err < 1e-6, "hip centre error {err} m");
    assert!(fitted.usage.joints[0].source.starts_with("subject file"));
    assert_eq!(fitted.usage.joints[2].source, "this trial's Step 2");

    // Knee: a pure hinge about the thigh's (and shank's) bone z axis.
    let knee = subject.joint("knee").unwrap();
    assert_eq!(knee.weak.len(), 1, "{:?}", knee.weak);
    let axis = knee.axis.as_ref().expect("a SARA axis for the knee");
    assert!(axis.residual_rad < 1e-6, "{axis:?}");
    // Cross-talk: the simulated epicondyles and malleoli are not on the hinge axis (LE−ME is
    // tilted 3.8°, LM−MM 14°), so flexion leaks into ab/adduction with the anatomical axes;
    // about the functional axis there is none.
    let (ca, cf) = (
        axis.crosstalk_anatomical.unwrap(),
        axis.crosstalk_functional.unwrap(),
    );
    let (ra, rf) = (
        axis.abduction_range_anatomical_deg.unwrap(),
        axis.abduction_range_functional_deg.unwrap(),
    );
    assert!(ca > 0.9 && ra > 10.0, "{axis:?}");
    assert!(cf.abs() < 1e-6 && rf < 1e-6, "{axis:?}");
    let thigh = &fitted.fit.segments[1].link;
    let kc = &fitted.fit.joints[1];
    for t in (0..v.walk.trial.n_frames()).step_by(97) {
        let (_, a_thigh) = v.walk.truth.pose(1, t).unwrap();
        let true_axis = a_thigh * Vector3::z();
        let a_u = thigh.pose(t).unwrap().rotation;
        let fitted_axis: Vector3<f64> = a_u * Vector3::from(axis.axis_parent);
        let ang = fitted_axis.dot(&true_axis).abs().clamp(-1.0, 1.0).acos();
        assert!(ang < 1e-6, "frame {t}: knee axis {ang} rad off");
        // The knee centre lies on the true axis through the true centre.
        let c = kc.centres[t].unwrap();
        let truth = Vector3::from(v.walk.truth.joints[1].centre_m[t]);
        let off = (c - truth) - true_axis * true_axis.dot(&(c - truth));
        assert!(
            off.norm() < 1e-6,
            "frame {t}: knee centre {} m off the axis",
            off.norm()
        );
    }
}

#[test]
fn with_noise_or_skin_artefact_the_subject_file_beats_the_walk_alone() {
    let m = model();
    for (noise, artefact) in [(0.001, 0.0), (0.0, 0.01)] {
        for seed in 1..=4 {
            let v = visit(seed, noise, artefact);
            let subject = subject_of(&v, &m);
            let with = fit_with_subject(&v.walk.trial, &m, &subject, &SubjectFitOptions::default())
                .unwrap();
            let alone = linkfit::estimate::fit(&v.walk.trial, &m, &Default::default()).unwrap();
            let (e_with, e_alone) = (hip_error(&with.fit, &v.walk), hip_error(&alone, &v.walk));
            // The walk alone with the Harrington regression as the prior of its weak directions.
            let empty = Subject {
                segments: Vec::new(),
                joints: Vec::new(),
                functional: Vec::new(),
                static_trial: None,
                ..subject.clone()
            };
            let prior = fit_with_subject(
                &v.walk.trial,
                &m,
                &empty,
                &SubjectFitOptions {
                    regression_prior: true,
                    ..SubjectFitOptions::default()
                },
            )
            .unwrap();
            let e_prior = hip_error(&prior.fit, &v.walk);
            eprintln!(
                "noise {:.0} mm, artefact {:.0} mm, seed {seed}: hip-centre RMS error {:.2} mm with the subject file, {:.2} mm walk alone, {:.2} mm walk alone with the regression prior ({})",
                noise * 1e3,
                artefact * 1e3,
                e_with * 1e3,
                e_alone * 1e3,
                e_prior * 1e3,
                prior.usage.joints[0].source
            );
            assert!(e_with < e_alone, "seed {seed}: {e_with} vs {e_alone}");
            if artefact > 0.0 {
                // The artefact leaves the walk's hip weak: the regression prior then helps (the
                // simulated hip is Harrington's in the bone frame, about 1 cm from the
                // regression's own frame).
                assert!(e_prior < e_alone, "seed {seed}: {e_prior} vs {e_alone}");
            }
        }
    }
}

#[test]
fn bad_subjects_and_trials_are_named_errors() {
    let m = model();
    let v = visit(1, 0.0, 0.0);
    let subject = subject_of(&v, &m);
    // Another model.
    let other = builtin::get("paper-right-leg").unwrap();
    let e = fit_with_subject(
        &v.walk.trial,
        &other,
        &subject,
        &SubjectFitOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, CalibrateError::Subject(_))
            && e.to_string().contains("paper-right-leg-cluster"),
        "{e}"
    );
    // Nonsense by hand: a centre of NaN, a joint's axis not a unit vector.
    let text = subject.to_toml_string().unwrap();
    let bad = text.replacen("centre_parent_m = [", "centre_parent_m = [nan, ", 1);
    let parsed = Subject::from_toml_str(&bad, Path::new("bad.toml"));
    let msg = match parsed {
        Ok(s) => s.check(&m, Path::new("bad.toml")).unwrap_err().to_string(),
        Err(e) => e.to_string(),
    };
    assert!(
        msg.contains("bad.toml") && msg.contains("joint hip"),
        "{msg}"
    );
    let damaged = &text[..text.len() / 2];
    let e = Subject::from_toml_str(damaged, Path::new("cut.toml")).unwrap_err();
    assert!(e.to_string().contains("cut.toml"), "{e}");
    // A functional trial with too little motion: the static trial as the hip's.
    let hip = ["hip".to_string()];
    let f = [FunctionalTrial {
        trial: &v.stat.trial,
        joints: &hip,
    }];
    let e = calibrate(Some(&v.stat.trial), &f, &m, &CalibrateOptions::default()).unwrap_err();
    let s = e.to_string();
    assert!(
        matches!(e, CalibrateError::TooLittleMotion { .. }) && s.contains("joint hip"),
        "{s}"
    );
    // A walk whose thigh cluster is not the calibrated one: GT moved 2 cm.
    let mut walk = v.walk.trial.clone();
    let gt = walk.markers.index_of("GT").unwrap();
    for t in 0..walk.n_frames() {
        if let Some(p) = walk.markers.get(t, gt) {
            walk.markers
                .set(t, gt, Some(p + Vector3::new(0.0, 0.0, 0.02)));
        }
    }
    let e = fit_with_subject(&walk, &m, &subject, &SubjectFitOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("thigh") && e.to_string().contains("GT"),
        "{e}"
    );
}
