//! Functional axes in Step 3: a model whose thigh and shank medio-lateral axes are the knee's
//! SARA axis from a subject file (`examples/models/paper-right-leg-functional-knee.toml`),
//! checked against the simulation's ground truth. The simulated knee turns about z of both
//! bone frames in the knee-flexion trial (a pure hinge), and the lateral epicondyle marker is
//! misplaced 2 cm anteriorly (in the thigh's bone frame, by this test's own code), so that the
//! epicondylar axis ME -> LE is off the true axis by about 12°: the functional axis must
//! recover the true flexion, and its cross-talk must be smaller.

mod common;

use common::cli::{linkfit, succeed, temp};

use std::path::{Path, PathBuf};

use linkfit::estimate::{anatomical_kinematics, anatomical_kinematics_with_axes, AnatomyOptions};
use linkfit::model::Model;
use linkfit::simulate::{simulate, Motion, SimOptions, Simulation};
use linkfit::subject::{calibrate, fit_crosstalk, fit_with_subject, FunctionalTrial};
use nalgebra::Vector3;

fn model_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/models/paper-right-leg-functional-knee.toml")
}

fn model() -> Model {
    linkfit::model::load_file(&model_path()).unwrap()
}

/// A simulated trial with marker `name` moved by `offset` (m) in its bone's frame (segment
/// `seg` of the truth) in every frame.
fn misplaced(motion: Motion, name: &str, seg: usize, offset: Vector3<f64>) -> Simulation {
    misplaced_with(motion, name, seg, offset, 0.0, 0.0)
}

/// [`misplaced`] with white noise and skin artefact (m) on every marker.
fn misplaced_with(
    motion: Motion,
    name: &str,
    seg: usize,
    offset: Vector3<f64>,
    noise_sd_m: f64,
    artefact_m: f64,
) -> Simulation {
    let mut sim = simulate(&SimOptions {
        motion,
        frames: 1200,
        noise_sd_m,
        artefact_m,
        ..SimOptions::default()
    })
    .unwrap();
    let i = sim.trial.markers.index_of(name).unwrap();
    for t in 0..sim.trial.n_frames() {
        let (_, a) = sim.truth.pose(seg, t).unwrap();
        let p = sim.trial.markers.get(t, i).unwrap();
        sim.trial.markers.set(t, i, Some(p + a * offset));
    }
    sim
}

fn rms(x: impl Iterator<Item = f64>) -> f64 {
    let v: Vec<f64> = x.collect();
    (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
}

/// Pearson's correlation, computed here (not by the code under test).
fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        ab += (x - ma) * (y - mb);
        aa += (x - ma).powi(2);
        bb += (y - mb).powi(2);
    }
    ab / (aa * bb).sqrt()
}

const LE_ANTERIOR: [f64; 3] = [0.02, 0.0, 0.0];

#[test]
fn the_functional_axis_recovers_the_true_flexion_and_lowers_cross_talk() {
    let model = model();
    let off = Vector3::from(LE_ANTERIOR);
    let knee = misplaced(Motion::KneeFlexion, "LE", 1, off);
    let walk = misplaced(Motion::Walk, "LE", 1, off);
    let joints = ["knee".to_string()];
    let cal = calibrate(
        None,
        &[FunctionalTrial {
            trial: &knee.trial,
            joints: &joints,
        }],
        &model,
        &Default::default(),
    )
    .unwrap();
    let sj = cal.subject.joint("knee").unwrap();
    let axis = sj.axis.as_ref().expect("a SARA axis for the hinge");
    // The axis is the bone's z in space, in every frame (rigid markers: to 1e-6 rad).
    let fitted = fit_with_subject(&knee.trial, &model, &cal.subject, &Default::default()).unwrap();
    let mut worst = 0.0f64;
    for t in 0..knee.trial.n_frames() {
        let (_, bone) = knee.truth.pose(1, t).unwrap();
        let link = fitted.fit.segments[1].link.pose(t).unwrap();
        let a = link.rotation * Vector3::from(axis.axis_parent);
        worst = worst.max(a.cross(&bone.column(2)).norm());
    }
    assert!(
        worst < 1e-6,
        "SARA axis off the true hinge axis by {worst} rad"
    );

    for (name, sim) in [("knee-flexion", &knee), ("walk", &walk)] {
        let sf = fit_with_subject(&sim.trial, &model, &cal.subject, &Default::default()).unwrap();
        assert!(sf.axes[1].is_some());
        let opts = AnatomyOptions::default();
        let functional =
            anatomical_kinematics_with_axes(&sim.trial, &model, &sf.fit, &sf.axes, &opts).unwrap();
        let epicondylar =
            anatomical_kinematics(&sim.trial, &model.without_functional_axes(), &sf.fit, &opts)
                .unwrap();
        let truth = &sim.truth.joints[1].angles_rad;
        // Flexion against the truth's, up to a constant offset (the anatomical frames differ
        // from the bone frames by a constant rotation about the axis: in the knee-flexion
        // trial the hip centre, from that trial's little hip motion, tilts the thigh's y).
        let err = |k: &linkfit::estimate::Kinematics| {
            let d: Vec<f64> = k.joints[1]
                .euler
                .iter()
                .zip(truth)
                .map(|(e, t)| (e.unwrap().psi - t[2]).to_degrees())
                .collect();
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            (rms(d.iter().map(|x| x - mean)), mean)
        };
        let ((ef, of), (ee, oe)) = (err(&functional), err(&epicondylar));
        // Cross-talk by this test's own Pearson over the kinematics, and the truth's own.
        let ct = |k: &linkfit::estimate::Kinematics| {
            let (f, a): (Vec<f64>, Vec<f64>) = k.joints[1]
                .euler
                .iter()
                .map(|e| (e.unwrap().psi, e.unwrap().phi))
                .unzip();
            pearson(&f, &a)
        };
        let tf: Vec<f64> = truth.iter().map(|t| t[2]).collect();
        let ta: Vec<f64> = truth.iter().map(|t| t[0]).collect();
        let true_ct = if ta.iter().all(|a| a.abs() < 1e-12) {
            0.0
        } else {
            pearson(&tf, &ta)
        };
        let reported = fit_crosstalk(&sim.trial, &model, &sf.fit, &sf.axes).unwrap();
        assert_eq!(reported.len(), 1);
        let r = &reported[0];
        eprintln!(
            "{name}: knee flexion RMS error vs truth (about a constant offset): functional axis {ef:.3}° (offset {of:.2}°), epicondylar {ee:.3}° (offset {oe:.2}°); cross-talk r: epicondylar {:.3} (ab/adduction range {:.2}°), functional {:.3} ({:.2}°), truth {true_ct:.3}",
            r.anatomical_axis.correlation,
            r.anatomical_axis.abduction_range_deg,
            r.functional_axis.correlation,
            r.functional_axis.abduction_range_deg
        );
        assert_eq!(r.functional_frames, "model's anatomical frames");
        assert_eq!(
            r.anatomical_axes,
            ["ME -> LE".to_string(), "MM -> LM".to_string()]
        );
        // The reported figures are those of the kinematics (the test's own correlation).
        assert!((r.anatomical_axis.correlation - ct(&epicondylar)).abs() < 1e-9);
        assert!(ef < 0.5, "{name}: functional flexion {ef}° off the truth");
        assert!(
            ee > 3.0 * ef,
            "{name}: epicondylar {ee}° vs functional {ef}°"
        );
        assert!(
            r.functional_axis.correlation.abs() < r.anatomical_axis.correlation.abs(),
            "{name}: {r:?}"
        );
        if name == "knee-flexion" {
            // A pure hinge about its own axis: no ab/adduction at all.
            assert!(r.functional_axis.abduction_range_deg < 0.05, "{r:?}");
            assert_eq!(r.functional_axis.correlation, 0.0);
            assert!(r.anatomical_axis.correlation.abs() > 0.9, "{r:?}");
        } else {
            // The walk's knee also ab/adducts (±3°): the functional axis's cross-talk is the
            // truth's, the epicondylar one far from it.
            assert!(
                (r.functional_axis.correlation - true_ct).abs() < 0.1,
                "{r:?} vs truth {true_ct}"
            );
            assert!(
                (r.anatomical_axis.correlation - true_ct).abs() > 0.3,
                "{r:?}"
            );
        }
    }
}

/// From the command line: `calibrate` with the functional-knee model file, `fit --subject`
/// with `summary.json` carrying the cross-talk side by side and every centre's uncertainty,
/// the HTML report showing both; the fit without a subject file (or with one that has no knee
/// axis) stops with an error naming the joint and what to do.
#[test]
fn functional_axes_from_the_command_line() {
    let d = temp("functional", "cli");
    let off = Vector3::from(LE_ANTERIOR);
    let knee = misplaced(Motion::KneeFlexion, "LE", 1, off);
    let walk = misplaced(Motion::Walk, "LE", 1, off);
    let star = simulate(&SimOptions {
        motion: Motion::HipStar,
        frames: 1200,
        ..SimOptions::default()
    })
    .unwrap();
    let (kf, wf, sf) = (d.join("knee.c3d"), d.join("walk.c3d"), d.join("star.c3d"));
    linkfit::io::write_trial(&kf, &knee.trial).unwrap();
    linkfit::io::write_trial(&wf, &walk.trial).unwrap();
    linkfit::io::write_trial(&sf, &star.trial).unwrap();
    let m = model_path();
    let m = m.to_str().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let subject = d.join("subject.toml");
    succeed(&[
        "calibrate",
        "--model",
        m,
        "--functional",
        &format!("knee={}", s(&kf)),
        "--out",
        &s(&subject),
    ]);
    let out = d.join("out");
    let report = out.join("report.html");
    succeed(&[
        "fit",
        &s(&wf),
        "--model",
        m,
        "--subject",
        &s(&subject),
        "--out",
        &s(&out),
        "--report",
    ]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let ct = &json["calibration"]["crosstalk"][0];
    assert_eq!(ct["joint"], "knee");
    let (ra, rf) = (
        ct["anatomical_axis"]["correlation"].as_f64().unwrap(),
        ct["functional_axis"]["correlation"].as_f64().unwrap(),
    );
    assert!(rf.abs() < ra.abs(), "{ct}");
    let centres = json["centres"].as_array().unwrap();
    assert_eq!(centres.len(), 3);
    assert!(centres[1]["source"]
        .as_str()
        .unwrap()
        .starts_with("subject file"));
    for c in centres {
        assert_eq!(c["uncertainty_sd_mm"].as_array().unwrap().len(), 3, "{c}");
    }
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(html.contains("id=\"crosstalk\"") && html.contains("id=\"centres\""));
    assert!(html.contains("ME -&gt; LE") || html.contains("ME -> LE"));

    // The global solver: the knee declared a hinge with a functional axis turns about the
    // subject file's SARA axis (not the walk's own), so its flexion is all its motion.
    let sub = linkfit::subject::Subject::load(&subject).unwrap();
    let sara = sub.joint("knee").unwrap().axis.clone().unwrap();
    let global = d.join("global");
    succeed(&[
        "fit",
        &s(&wf),
        "--model",
        m,
        "--subject",
        &s(&subject),
        "--solver",
        "global",
        "--out",
        &s(&global),
    ]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(global.join("summary.json")).unwrap()).unwrap();
    let knee = &json["solver"]["joints"][1];
    assert_eq!(knee["joint_type"], "hinge");
    assert_eq!(knee["axis_source"][0], "functional (calibrated)");
    for k in 0..3 {
        let a = knee["axis_parent"][k].as_f64().unwrap();
        assert!((a - sara.axis_parent[k]).abs() < 1e-12, "{knee}");
    }
    let ct = &json["calibration"]["crosstalk"][0];
    assert!(
        ct["functional_axis"]["abduction_range_deg"]
            .as_f64()
            .unwrap()
            < 1e-6,
        "{ct}"
    );

    // A model without functional axes (the built-in paper-right-leg): a fit with a subject
    // file holding the knee's SARA axis still reports the cross-talk, with the anatomical
    // frames' z turned onto the axis; fitting the calibration's own trial gives the
    // calibration's figures.
    let plain_subject = d.join("plain.toml");
    succeed(&[
        "calibrate",
        "--model",
        "paper-right-leg",
        "--functional",
        &format!("knee={}", s(&kf)),
        "--out",
        &s(&plain_subject),
    ]);
    let plain_out = d.join("plain");
    succeed(&[
        "fit",
        &s(&kf),
        "--model",
        "paper-right-leg",
        "--subject",
        &s(&plain_subject),
        "--out",
        &s(&plain_out),
    ]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(plain_out.join("summary.json")).unwrap()).unwrap();
    let ct = &json["calibration"]["crosstalk"][0];
    assert_eq!(
        ct["functional_frames"],
        "anatomical frames with z along the functional axis"
    );
    let cal = linkfit::subject::Subject::load(&plain_subject).unwrap();
    let a = cal.joint("knee").unwrap().axis.clone().unwrap();
    let near =
        |x: &serde_json::Value, y: Option<f64>| (x.as_f64().unwrap() - y.unwrap()).abs() < 1e-9;
    assert!(
        near(
            &ct["anatomical_axis"]["correlation"],
            a.crosstalk_anatomical
        ),
        "{ct} {a:?}"
    );
    assert!(
        near(
            &ct["functional_axis"]["correlation"],
            a.crosstalk_functional
        ),
        "{ct} {a:?}"
    );
    assert!(
        near(
            &ct["anatomical_axis"]["abduction_range_deg"],
            a.abduction_range_anatomical_deg
        ),
        "{ct} {a:?}"
    );

    // Without a subject file, and with one that calibrated only the hip.
    let o = linkfit(&["fit", &s(&wf), "--model", m, "--out", &s(&d.join("o2"))]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("joint knee's functional axis")
            && err.contains("segment thigh")
            && err.contains("calibrate joint knee with a functional trial"),
        "{err}"
    );
    let hip_only = d.join("hip.toml");
    succeed(&[
        "calibrate",
        "--model",
        m,
        "--functional",
        &format!("hip={}", s(&sf)),
        "--out",
        &s(&hip_only),
    ]);
    let o = linkfit(&[
        "fit",
        &s(&wf),
        "--model",
        m,
        "--subject",
        &s(&hip_only),
        "--out",
        &s(&d.join("o3")),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("joint knee's functional axis"), "{err}");
}

/// The model language: a functional axis must name a joint of the segment, and survives the
/// round trip through `Model::to_toml`.
#[test]
fn functional_axis_in_the_model_language() {
    let m = model();
    let text = m.to_toml();
    assert!(text.contains("functional = \"knee\""), "{text}");
    let back = linkfit::model::from_toml_str(&text, Path::new("round-trip")).unwrap();
    assert_eq!(back, m);
    assert!(m.uses_functional_axes());
    let bad = std::fs::read_to_string(model_path()).unwrap().replace(
        "first = { axis = \"z\", functional = \"knee\", from = \"MM\", to = \"LM\" }",
        "first = { axis = \"z\", functional = \"hip\", from = \"MM\", to = \"LM\" }",
    );
    let e = linkfit::model::from_toml_str(&bad, Path::new("bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("segment shank") && e.contains("joint hip is not a joint of shank"),
        "{e}"
    );
    let bad = bad.replace("functional = \"hip\"", "functional = \"elbow\"");
    let e = linkfit::model::from_toml_str(&bad, Path::new("bad.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("joint \"elbow\" is not in the model"), "{e}");
}

/// With 1 mm of noise and with a 1 cm skin artefact on every marker (both trials of the
/// visit), the functional axis still beats the misplaced epicondylar axis: on the knee-flexion
/// trial smaller cross-talk; on the walk a flexion closer to the truth (up to a constant).
#[test]
fn the_functional_axis_with_noise_and_skin_artefact() {
    let model = model();
    let off = Vector3::from(LE_ANTERIOR);
    let joints = ["knee".to_string()];
    for (what, noise, artefact) in [("1 mm noise", 0.001, 0.0), ("1 cm artefact", 0.0, 0.01)] {
        let knee = misplaced_with(Motion::KneeFlexion, "LE", 1, off, noise, artefact);
        let walk = misplaced_with(Motion::Walk, "LE", 1, off, noise, artefact);
        let cal = calibrate(
            None,
            &[FunctionalTrial {
                trial: &knee.trial,
                joints: &joints,
            }],
            &model,
            &Default::default(),
        )
        .unwrap();
        let opts = AnatomyOptions::default();
        for (name, sim) in [("knee-flexion", &knee), ("walk", &walk)] {
            let sf =
                fit_with_subject(&sim.trial, &model, &cal.subject, &Default::default()).unwrap();
            let functional =
                anatomical_kinematics_with_axes(&sim.trial, &model, &sf.fit, &sf.axes, &opts)
                    .unwrap();
            let epicondylar =
                anatomical_kinematics(&sim.trial, &model.without_functional_axes(), &sf.fit, &opts)
                    .unwrap();
            let truth = &sim.truth.joints[1].angles_rad;
            let err = |k: &linkfit::estimate::Kinematics| {
                let d: Vec<f64> = k.joints[1]
                    .euler
                    .iter()
                    .zip(truth)
                    .map(|(e, t)| (e.unwrap().psi - t[2]).to_degrees())
                    .collect();
                let mean = d.iter().sum::<f64>() / d.len() as f64;
                rms(d.iter().map(|x| x - mean))
            };
            let (ef, ee) = (err(&functional), err(&epicondylar));
            let r = &fit_crosstalk(&sim.trial, &model, &sf.fit, &sf.axes).unwrap()[0];
            eprintln!(
                "{what}, {name}: knee flexion RMS error vs truth: functional {ef:.2}°, epicondylar {ee:.2}°; cross-talk r: epicondylar {:.3} ({:.1}°), functional {:.3} ({:.1}°)",
                r.anatomical_axis.correlation,
                r.anatomical_axis.abduction_range_deg,
                r.functional_axis.correlation,
                r.functional_axis.abduction_range_deg
            );
            assert!(ef < ee, "{what}, {name}: {ef} vs {ee}");
            if name == "knee-flexion" {
                assert!(
                    r.functional_axis.correlation.abs() < r.anatomical_axis.correlation.abs(),
                    "{what}: {r:?}"
                );
                assert!(
                    r.functional_axis.abduction_range_deg < r.anatomical_axis.abduction_range_deg,
                    "{what}: {r:?}"
                );
            }
        }
    }
}

/// On a real walk (ezc3d's `Qualisys.c3d`, the paper's markers under IOR names), with the knee's
/// axis calibrated from the walk itself (as labs do when no knee functional trial was recorded):
/// `summary.json`'s functional cross-talk is recomputed here from `angles.csv` (this test's own
/// Pearson over the `knee_psi` and `knee_phi` columns), and it is smaller than the epicondylar
/// one. The SARA axis lies within 25° of the epicondylar line ME -> LE in the thigh.
#[test]
fn functional_knee_on_a_real_walk() {
    let Some(q) = common::need::data_file("ezc3d-testFiles/Qualisys.c3d") else {
        return;
    };
    let d = temp("functional", "qualisys");
    let m = model_path();
    let m = m.to_str().unwrap();
    let q = q.to_str().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let subject = d.join("subject.toml");
    succeed(&[
        "calibrate",
        "--model",
        m,
        "--functional",
        &format!("knee={q}"),
        "--out",
        &s(&subject),
    ]);
    let out = d.join("out");
    succeed(&[
        "fit",
        q,
        "--model",
        m,
        "--subject",
        &s(&subject),
        "--out",
        &s(&out),
    ]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let ct = &json["calibration"]["crosstalk"][0];
    let get = |side: &str, key: &str| ct[side][key].as_f64().unwrap();
    // This test's own correlation over the angles the fit wrote.
    let text = std::fs::read_to_string(out.join("angles.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (cf, ca) = (col("knee_psi"), col("knee_phi"));
    let (mut flex, mut abd) = (Vec::new(), Vec::new());
    for l in lines {
        let v: Vec<&str> = l.split(',').collect();
        if let (Ok(f), Ok(a)) = (v[cf].parse::<f64>(), v[ca].parse::<f64>()) {
            flex.push(f);
            abd.push(a);
        }
    }
    let own = pearson(&flex, &abd);
    eprintln!(
        "Qualisys.c3d, knee axis from the walk: cross-talk r epicondylar {:.3} (ab/adduction range {:.1}°), functional {:.3} ({:.1}°); from angles.csv: {own:.3} over {} frames",
        get("anatomical_axis", "correlation"),
        get("anatomical_axis", "abduction_range_deg"),
        get("functional_axis", "correlation"),
        get("functional_axis", "abduction_range_deg"),
        flex.len()
    );
    assert_eq!(ct["functional_frames"], "model's anatomical frames");
    assert!(
        (own - get("functional_axis", "correlation")).abs() < 1e-3,
        "{own} vs {ct}"
    );
    assert!(
        get("functional_axis", "correlation").abs() < get("anatomical_axis", "correlation").abs()
    );
    assert!(
        get("functional_axis", "abduction_range_deg")
            < get("anatomical_axis", "abduction_range_deg")
    );
    // The axis against the epicondyles, in the thigh's technical frame, by this test's code.
    let sub = linkfit::subject::Subject::load(&subject).unwrap();
    let axis = Vector3::from(
        sub.joint("knee")
            .unwrap()
            .axis
            .as_ref()
            .unwrap()
            .axis_parent,
    );
    let thigh = sub.segment("thigh").unwrap();
    let at = |n: &str| {
        Vector3::from(
            thigh
                .markers
                .iter()
                .find(|p| p.name == n)
                .unwrap()
                .position_m,
        )
    };
    let epi = (at("LE") - at("ME")).normalize();
    let angle = axis.dot(&epi).abs().acos().to_degrees();
    eprintln!("Qualisys.c3d: SARA knee axis {angle:.1}° from ME -> LE");
    assert!(angle < 25.0, "{angle}");
}
