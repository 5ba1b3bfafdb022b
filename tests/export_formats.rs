//! The exports read back: the `.mot` as OpenSim Storage, the BVH by forward kinematics, the C3D
//! with linkfit's own reader. Each is parsed here by a small parser of its own, independent of
//! the writers, on a simulated walk (noise, artefact and gaps, so that frames go missing); the
//! `.mot` of Step 3's clinical angles also on a noise-free walk against the truth.

mod common;

use std::collections::HashMap;
use std::path::PathBuf;

use common::{angles, table_frames};
use linkfit::estimate::{fit, Fit, FitOptions};
use linkfit::export::bvh::{self, BvhOptions, Up};
use linkfit::export::{mot, write_exports, ExportFormat};
use linkfit::pipeline::{run_trial, FitRequest, Fitted};
use linkfit::simulate::{simulate, SimOptions};
use linkfit::trial::{LengthUnit, Trial};
use nalgebra::{Matrix3, Vector3};

fn walk(frames: usize) -> (Trial, Fit) {
    let sim = simulate(&SimOptions {
        frames,
        noise_sd_m: 0.0005,
        artefact_m: 0.004,
        gaps: 6,
        gap_frames: 25,
        yaw_deg: 30.0,
        ..SimOptions::default()
    })
    .unwrap();
    let model = linkfit::model::builtin::get("paper-right-leg").unwrap();
    let fit = fit(&sim.trial, &model, &FitOptions::default()).unwrap();
    (sim.trial, fit)
}

/// The pipeline's fit of `trial` to `paper-right-leg` (Steps 1–3).
fn fitted(trial: &Trial) -> Fitted {
    let model = linkfit::model::builtin::get("paper-right-leg").unwrap();
    let req = FitRequest::new(trial.source.clone(), "paper-right-leg");
    run_trial(&req, model, None, trial.clone(), None).unwrap()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("linkfit-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}
fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}
fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// An OpenSim Storage file as `Storage` reads it: the name line, `key=value` lines up to
/// `endheader`, the labels line, then rows of numbers.
struct Storage {
    name: String,
    keys: HashMap<String, String>,
    labels: Vec<String>,
    rows: Vec<Vec<f64>>,
}

fn parse_storage(text: &str) -> Storage {
    let mut lines = text.lines();
    let name = lines.next().unwrap().to_string();
    let mut keys = HashMap::new();
    for l in lines.by_ref() {
        if l.trim() == "endheader" {
            break;
        }
        if let Some((k, v)) = l.split_once('=') {
            assert!(
                keys.insert(k.trim().to_string(), v.trim().to_string())
                    .is_none(),
                "key {k} twice"
            );
        }
    }
    let labels: Vec<String> = lines
        .next()
        .unwrap()
        .split('\t')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split('\t')
                .map(|c| match c {
                    "NaN" => f64::NAN,
                    c => c.parse::<f64>().unwrap_or_else(|e| panic!("{c:?}: {e}")),
                })
                .collect()
        })
        .collect();
    Storage {
        name,
        keys,
        labels,
        rows,
    }
}

#[test]
fn mot_parses_as_opensim_storage_with_the_fit_angles() {
    let (_, fit) = walk(900);
    let dir = temp_dir("export-mot");
    let path = dir.join("angles.mot");
    mot::write(&path, &fit, None).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(!text.contains('\r'));
    let s = parse_storage(&text);
    assert_eq!(s.name, "Coordinates");
    assert_eq!(s.keys["version"], "1");
    assert_eq!(s.keys["inDegrees"], "yes");
    assert_eq!(s.keys.len(), 4, "only the Storage keys: {:?}", s.keys);
    let n_rows: usize = s.keys["nRows"].parse().unwrap();
    let n_cols: usize = s.keys["nColumns"].parse().unwrap();
    assert_eq!(n_rows, fit.n_frames);
    assert_eq!(s.rows.len(), n_rows);
    assert_eq!(n_cols, 1 + 3 * fit.joints.len());
    assert_eq!(s.labels.len(), n_cols);
    assert_eq!(s.labels[0], "time");
    assert_eq!(s.labels[1..4], ["hip_phi", "hip_theta", "hip_psi"]);
    let (mut checked, mut missing) = (0usize, 0usize);
    let mut worst = 0.0f64;
    for (t, row) in s.rows.iter().enumerate() {
        assert_eq!(row.len(), n_cols, "row {t}");
        assert!((row[0] - t as f64 / fit.point_rate_hz).abs() < 1e-9);
        for (k, j) in fit.joints.iter().enumerate() {
            let a = &row[1 + 3 * k..4 + 3 * k];
            let (u, l) = (
                fit.segments[j.parent].link.pose(t),
                fit.segments[j.child].link.pose(t),
            );
            match (u, l) {
                (Some(u), Some(l)) => {
                    // Rebuild the relative posture from the written angles.
                    let r = rx(a[0].to_radians()) * ry(a[1].to_radians()) * rz(a[2].to_radians());
                    worst = worst.max((r - u.rotation.tr_mul(&l.rotation)).abs().max());
                    checked += 1;
                }
                _ => {
                    assert!(a.iter().all(|v| v.is_nan()), "row {t} {}", j.name);
                    missing += 1;
                }
            }
        }
    }
    println!("mot: {checked} joint-frames checked, {missing} missing (NaN), worst posture entry error {worst:.2e}");
    assert!(worst < 1e-9, "{worst}");
    assert!(
        missing > 0,
        "the gaps should leave some joint without posture"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn mot_of_step3_has_the_clinical_angles_of_the_kinematics_and_the_truth() {
    // Rigid markers without noise, the lab turned: the anatomical frames of Step 3 are those of
    // docs/method.md's table over the true landmarks and joint centres.
    let sim = simulate(&SimOptions {
        frames: 600,
        yaw_deg: 40.0,
        ..SimOptions::default()
    })
    .unwrap();
    let f = fitted(&sim.trial);
    let kin = f
        .kinematics
        .as_ref()
        .expect("paper-right-leg has anatomical frames");
    let dir = temp_dir("export-mot-step3");
    let written = write_exports(&dir, &f, None, &[ExportFormat::Mot]).unwrap();
    let s = parse_storage(&std::fs::read_to_string(&written[0]).unwrap());
    assert_eq!(s.keys["inDegrees"], "yes");
    assert_eq!(
        s.labels,
        [
            "time",
            "hip_flexion",
            "hip_adduction",
            "hip_internal_rotation",
            "knee_flexion",
            "knee_adduction",
            "knee_internal_rotation",
            "ankle_dorsiflexion",
            "ankle_inversion",
            "ankle_internal_rotation",
        ]
    );
    assert_eq!(s.rows.len(), 600);
    let col = |name: &str| s.labels.iter().position(|l| l == name).unwrap();
    let knee = col("knee_flexion");
    let truth = &sim.truth;
    let (mut vs_kin, mut vs_table, mut vs_driven) = (0.0f64, 0.0f64, 0.0f64);
    let mut peak = f64::MIN;
    for (t, row) in s.rows.iter().enumerate() {
        let written = row[knee];
        // The kinematics' own clinical knee flexion, which the .mot carries unchanged.
        let c = kin.joints[1].clinical(t, kin.sequence).unwrap();
        vs_kin = vs_kin.max((written - c[0].to_degrees()).abs());
        // The table's frames over the true landmarks: knee flexion = -psi of thigh→shank.
        let p = |n: &str| truth.landmark(n, t).unwrap();
        let hjc = nalgebra::Vector3::from(truth.joints[0].centre_m[t]);
        let kjc = nalgebra::Vector3::from(truth.joints[1].centre_m[t]);
        let fr = table_frames(&p, hjc, kjc);
        let psi = angles::xyz(&(fr[1].1.transpose() * fr[2].1))[2];
        vs_table = vs_table.max((written + psi.to_degrees()).abs());
        // The simulator's driven knee angle is that of its bone frames (knee flexion is -psi
        // there), which the table's frames do not reproduce exactly: the thigh's y axis points
        // to mid(LE, ME), 5 mm off the knee centre, and LE-ME, LM-MM are not exactly along the
        // bones' z. So the two agree to within a constant-frame offset of a fraction of a
        // degree, not to rounding.
        let driven = -truth.joints[1].angles_rad[t][2].to_degrees();
        vs_driven = vs_driven.max((written - driven).abs());
        peak = peak.max(written);
    }
    println!(
        "mot (Step 3): knee_flexion vs Kinematics {vs_kin:.1e}°, vs the table over the true landmarks {vs_table:.1e}°, vs the simulator's driven angle {vs_driven:.3}°; peak {peak:.1}°"
    );
    assert!(vs_kin < 1e-9, "{vs_kin}");
    assert!(vs_table < 1e-6, "{vs_table}");
    assert!(vs_driven < 1.0, "{vs_driven}");
    assert!((45.0..75.0).contains(&peak), "knee flexion peak {peak}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A BVH joint as read back.
struct BvhJoint {
    name: String,
    parent: Option<usize>,
    offset: Vector3<f64>,
    channels: Vec<String>,
}

fn parse_bvh(text: &str) -> (Vec<BvhJoint>, f64, Vec<Vec<f64>>) {
    let mut tok = text.split_whitespace().peekable();
    assert_eq!(tok.next(), Some("HIERARCHY"));
    let mut joints: Vec<BvhJoint> = Vec::new();
    let mut stack: Vec<Option<usize>> = Vec::new(); // None = an End Site block
    let num = |s: Option<&str>| -> f64 { s.unwrap().parse().unwrap() };
    loop {
        match tok.next().unwrap() {
            kw @ ("ROOT" | "JOINT") => {
                let name = tok.next().unwrap().to_string();
                assert_eq!(kw == "ROOT", joints.is_empty());
                assert_eq!(tok.next(), Some("{"));
                let parent = stack.iter().rev().flatten().next().copied();
                joints.push(BvhJoint {
                    name,
                    parent,
                    offset: Vector3::zeros(),
                    channels: vec![],
                });
                stack.push(Some(joints.len() - 1));
            }
            "End" => {
                assert_eq!(tok.next(), Some("Site"));
                assert_eq!(tok.next(), Some("{"));
                stack.push(None);
            }
            "OFFSET" => {
                let v = Vector3::new(num(tok.next()), num(tok.next()), num(tok.next()));
                if let Some(Some(j)) = stack.last() {
                    joints[*j].offset = v;
                }
            }
            "CHANNELS" => {
                let n: usize = tok.next().unwrap().parse().unwrap();
                let j = stack.last().unwrap().unwrap();
                joints[j].channels = (0..n).map(|_| tok.next().unwrap().to_string()).collect();
            }
            "}" => {
                stack.pop();
            }
            "MOTION" => break,
            other => panic!("unexpected BVH token {other:?}"),
        }
    }
    assert!(stack.is_empty());
    assert_eq!(tok.next(), Some("Frames:"));
    let frames: usize = tok.next().unwrap().parse().unwrap();
    assert_eq!((tok.next(), tok.next()), (Some("Frame"), Some("Time:")));
    let dt = num(tok.next());
    let n_ch: usize = joints.iter().map(|j| j.channels.len()).sum();
    let values: Vec<f64> = tok.map(|s| s.parse().unwrap()).collect();
    assert_eq!(values.len(), frames * n_ch);
    let rows = values.chunks(n_ch).map(<[f64]>::to_vec).collect();
    (joints, dt, rows)
}

/// Global rotation and position of every BVH joint in one frame.
fn forward_kinematics(joints: &[BvhJoint], row: &[f64]) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
    let mut out: Vec<(Matrix3<f64>, Vector3<f64>)> = Vec::new();
    let mut k = 0;
    for j in joints {
        let mut r = Matrix3::identity();
        let mut p = j.offset;
        for ch in &j.channels {
            let v = row[k];
            k += 1;
            match ch.as_str() {
                "Xposition" => p.x += v,
                "Yposition" => p.y += v,
                "Zposition" => p.z += v,
                "Xrotation" => r *= rx(v.to_radians()),
                "Yrotation" => r *= ry(v.to_radians()),
                "Zrotation" => r *= rz(v.to_radians()),
                other => panic!("channel {other}"),
            }
        }
        out.push(match j.parent {
            None => (r, p),
            Some(pi) => {
                let (pr, pp) = out[pi];
                (pr * r, pp + pr * p)
            }
        });
    }
    out
}

#[test]
fn bvh_reproduces_the_link_poses() {
    let (_, fit) = walk(900);
    let dir = temp_dir("export-bvh");
    let path = dir.join("fit.bvh");
    // The simulated lab is Z up; detection must agree.
    assert_eq!(bvh::detect_up(&fit), Up::Z);
    bvh::write(&path, &fit, &BvhOptions::default()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let (joints, dt, rows) = parse_bvh(&text);
    assert!((dt - 1.0 / fit.point_rate_hz).abs() < 1e-12);
    assert_eq!(rows.len(), fit.n_frames);
    let names: Vec<&str> = joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["pelvis", "thigh", "shank", "foot"]);
    // Lab (Z up) to BVH world (Y up): (x, y, z) -> (x, z, -y). Centimetres.
    let c = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0);
    let cm = 0.01;
    let seg = |name: &str| fit.segments.iter().position(|s| s.name == name).unwrap();
    let (mut worst_r, mut worst_p, mut frames) = (0.0f64, 0.0f64, 0usize);
    for (t, row) in rows.iter().enumerate() {
        let g = forward_kinematics(&joints, row);
        let poses: Vec<_> = joints
            .iter()
            .map(|j| fit.segments[seg(&j.name)].link.pose(t).copied())
            .collect();
        if poses.iter().any(Option::is_none) {
            continue;
        }
        frames += 1;
        for (k, j) in joints.iter().enumerate() {
            let s = seg(&j.name);
            let pose = poses[k].unwrap();
            let a = c.transpose() * g[k].0;
            let at_joint = c.transpose() * g[k].1 * cm;
            // The BVH joint is at the link origin (root) or its proximal joint centre.
            let local = fit
                .joints
                .iter()
                .find(|jn| jn.child == s)
                .map_or(Vector3::zeros(), |jn| jn.solution.r_child);
            let origin = at_joint - a * local;
            worst_r = worst_r.max((a - pose.rotation).abs().max());
            worst_p = worst_p.max((origin - pose.origin).norm());
        }
    }
    println!(
        "bvh: {frames} complete frames of {}; worst posture entry error {worst_r:.2e}, worst origin error {worst_p:.2e} m",
        fit.n_frames
    );
    assert!(frames > fit.n_frames / 2);
    assert!(worst_r < 1e-6 && worst_p < 1e-6, "{worst_r} {worst_p}");
    // The rest pose's offsets are the joint vectors: the thigh sits at r_hip in the pelvis.
    let hip = &fit.joints[0];
    assert!((joints[1].offset * cm - hip.solution.r_parent).norm() < 1e-9);
    let knee = &fit.joints[1];
    assert!(
        (joints[2].offset * cm - (knee.solution.r_parent - hip.solution.r_child)).norm() < 1e-9
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn c3d_reads_back_with_the_added_points() {
    let (trial, _) = walk(600);
    let f = fitted(&trial);
    let fit = &f.fit;
    let dir = temp_dir("export-c3d");
    let written = write_exports(&dir, &f, None, &[ExportFormat::C3d]).unwrap();
    let back = linkfit::io::read_trial(&written[0]).unwrap();
    assert_eq!(back.n_frames(), trial.n_frames());
    assert_eq!(back.units, LengthUnit::Mm);
    let n0 = trial.markers.n_markers();
    assert_eq!(
        back.markers.n_markers(),
        n0 + fit.joints.len() + fit.vmarkers.len()
    );
    assert_eq!(back.markers.labels()[..n0], trial.markers.labels()[..]);
    assert_eq!(back.markers.labels()[n0], "hip");
    assert_eq!(back.markers.labels()[n0 + fit.joints.len()], "v-r-ASIS");
    // f32 storage in mm: relative 6e-8 of positions up to a few metres, plus rounding.
    let tol = |p: &Vector3<f64>| 1e-6 + p.norm() * 1.2e-7;
    let mut worst = 0.0f64;
    let mut compare = |t: usize, i: usize, want: Option<Vector3<f64>>| {
        let got = back.markers.get(t, i);
        match (want, got) {
            (Some(w), Some(g)) => {
                let e = (w - g).norm();
                assert!(e < tol(&w), "frame {t} point {i}: {e}");
                worst = worst.max(e);
            }
            (None, None) => {}
            _ => panic!("frame {t} point {i}: presence differs"),
        }
    };
    for t in 0..trial.n_frames() {
        for i in 0..n0 {
            compare(t, i, trial.markers.get(t, i));
        }
        for (k, j) in fit.joints.iter().enumerate() {
            compare(t, n0 + k, j.centres[t]);
        }
        for (k, v) in fit.vmarkers.iter().enumerate() {
            let want = v.position(&fit.segments[v.segment].link, t);
            compare(t, n0 + fit.joints.len() + k, want);
        }
    }
    println!("c3d: worst position difference after the round trip {worst:.2e} m");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn exports_refuse_a_fit_of_another_trial() {
    let (trial, _) = walk(300);
    let mut f = fitted(&trial);
    f.trial.markers.truncate_frames(0, 100);
    let dir = temp_dir("export-mismatch");
    let e = write_exports(&dir, &f, None, &[ExportFormat::C3d]).unwrap_err();
    assert!(e.to_string().contains("fit.c3d"), "{e}");
    assert!(!dir.join("fit.c3d").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn c3d_export_of_a_real_trial_keeps_analog_and_force_plates() {
    let Some(path) = common::need::data_file("ezc3d-testFiles/Qualisys.c3d") else {
        return;
    };
    let f = linkfit::pipeline::run(&FitRequest::new(
        path.display().to_string(),
        "paper-right-leg",
    ))
    .unwrap();
    let (trial, fit) = (&f.trial, &f.fit);
    let dir = temp_dir("export-c3d-qualisys");
    let written = write_exports(&dir, &f, f.c3d_parameters.as_ref(), &[ExportFormat::C3d]).unwrap();
    let back = linkfit::io::read_trial(&written[0]).unwrap();
    let n0 = trial.markers.n_markers();
    assert_eq!(back.markers.labels()[..n0], trial.markers.labels()[..]);
    assert_eq!(
        back.markers.labels()[n0..n0 + 3],
        ["hip".to_string(), "knee".into(), "ankle".into()]
    );
    assert_eq!(back.markers.labels()[n0 + 3 + 4], "v-GT");
    let (a, b) = (
        trial.analog.as_ref().unwrap(),
        back.analog.as_ref().unwrap(),
    );
    assert_eq!(a.rate_hz, b.rate_hz);
    assert_eq!(a.channels.len(), b.channels.len());
    for (ca, cb) in a.channels.iter().zip(&b.channels) {
        assert_eq!(ca.label, cb.label);
        assert_eq!(ca.values.len(), cb.values.len());
        for (x, y) in ca.values.iter().zip(&cb.values) {
            assert!(
                (x - y).abs() <= 1e-6 * x.abs().max(1.0),
                "{}: {x} {y}",
                ca.label
            );
        }
    }
    assert_eq!(trial.force_platforms.len(), 2);
    assert_eq!(back.force_platforms.len(), trial.force_platforms.len());
    for (p, q) in trial.force_platforms.iter().zip(&back.force_platforms) {
        assert_eq!(p.kind, q.kind);
        assert_eq!(p.channels, q.channels);
        for (c, d) in p.corners.iter().flatten().zip(q.corners.iter().flatten()) {
            assert!((c - d).abs() < 1e-6);
        }
    }
    assert_eq!(back.events.len(), trial.events.len());
    let mut worst = 0.0f64;
    for t in 0..trial.n_frames() {
        for i in 0..n0 {
            match (trial.markers.get(t, i), back.markers.get(t, i)) {
                (Some(p), Some(q)) => worst = worst.max((p - q).norm()),
                (None, None) => {}
                _ => panic!("frame {t} marker {i}: presence differs"),
            }
        }
        for (k, j) in fit.joints.iter().enumerate() {
            let (p, q) = (j.centres[t].unwrap(), back.markers.get(t, n0 + k).unwrap());
            worst = worst.max((p - q).norm());
        }
    }
    println!(
        "c3d (Qualisys): {} analog channels and {} force plates kept; worst point difference {worst:.2e} m",
        b.channels.len(),
        back.force_platforms.len()
    );
    assert!(worst < 1e-6, "{worst}");
    let _ = std::fs::remove_dir_all(&dir);
}
