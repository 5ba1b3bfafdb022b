//! The fit on rigid synthetic trials built here: a 4-segment chain (pelvis, thigh, shank, foot)
//! with known joint centres, 3-axis rotations at every joint, markers rigidly attached under the
//! paper's names. Exact data must be recovered to 1e-6 m / 1e-6 rad in every frame, by several
//! triad choices and by the cluster method, under several global orientations.

use linkfit::estimate::{fit, FitError, FitOptions, FrameChoice, MissingReason, Warning};
use linkfit::model::{builtin, FrameMethod, Model, Point};
use linkfit::trial::{Markers, Trial};
use nalgebra::{Matrix3, Rotation3, Vector3};

fn rx(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a).into_inner()
}
fn ry(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), a).into_inner()
}
fn rz(a: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), a).into_inner()
}

/// Marker positions in each true link frame (m; x anterior, y up, z right). Pelvis origin at
/// mid-ASIS; thigh origin at the hip; shank at the knee; foot at the ankle.
const MARKERS: [(&str, usize, [f64; 3]); 14] = [
    ("r-ASIS", 0, [0.0, 0.0, 0.12]),
    ("l-ASIS", 0, [0.0, 0.0, -0.12]),
    ("r-PSIS", 0, [-0.16, 0.02, 0.045]),
    ("l-PSIS", 0, [-0.16, 0.02, -0.045]),
    ("GT", 1, [-0.01, -0.03, 0.08]),
    ("LE", 1, [0.0, -0.42, 0.05]),
    ("ME", 1, [0.0, -0.42, -0.05]),
    ("TT", 2, [0.04, -0.06, 0.0]),
    ("HF", 2, [-0.01, -0.05, 0.045]),
    ("LM", 2, [-0.01, -0.39, 0.035]),
    ("MM", 2, [0.0, -0.38, -0.035]),
    ("CT", 3, [-0.06, -0.04, 0.0]),
    ("MTP2", 3, [0.14, -0.06, -0.01]),
    ("MTP5", 3, [0.12, -0.06, 0.035]),
];

/// Joint centres in the parent's true frame: hip in pelvis, knee in thigh, ankle in shank.
const JOINTS: [[f64; 3]; 3] = [[-0.05, -0.08, 0.08], [0.0, -0.42, 0.0], [0.0, -0.39, 0.0]];

#[derive(Clone, Copy)]
struct Setup {
    frames: usize,
    global: [f64; 3],
    hinge_knee: bool,
    noise_m: f64,
    artefact_m: f64,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            frames: 400,
            global: [0.0, 0.0, 0.0],
            hinge_knee: false,
            noise_m: 0.0,
            artefact_m: 0.0,
        }
    }
}

/// Ground truth: per frame, the true pose (origin, rotation) of every link and joint centres.
struct Truth {
    links: Vec<[(Vector3<f64>, Matrix3<f64>); 4]>,
    centres: Vec<[Vector3<f64>; 3]>,
}

/// A small deterministic generator (xorshift) with Box–Muller normals.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn simulate(s: Setup) -> (Trial, Truth) {
    let g = rz(s.global[2]) * ry(s.global[1]) * rx(s.global[0]);
    let g_off = Vector3::new(0.3, -0.1, 0.2);
    let labels: Vec<String> = MARKERS.iter().map(|m| m.0.to_string()).collect();
    let mut samples = Vec::with_capacity(s.frames * MARKERS.len());
    let mut truth = Truth {
        links: Vec::new(),
        centres: Vec::new(),
    };
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for t in 0..s.frames {
        let w = 2.0 * std::f64::consts::PI * t as f64 / 200.0;
        let pel_r = rx(0.08 * (w + 0.3).sin()) * ry(0.25 * (0.5 * w).sin()) * rz(0.1 * w.cos());
        let pel_o = Vector3::new(0.8 * t as f64 / 200.0, 0.95 + 0.02 * (2.0 * w).sin(), 0.01);
        let hip = rz(0.5 * w.sin()) * rx(0.2 * (1.3 * w + 1.0).sin()) * ry(0.3 * (0.7 * w).sin());
        let knee = if s.hinge_knee {
            rz(-0.6 * (1.0 - w.cos()))
        } else {
            rz(-0.6 * (1.0 - w.cos()))
                * rx(0.15 * (1.7 * w).sin())
                * ry(0.25 * (0.9 * w + 0.5).sin())
        };
        let ankle =
            rz(0.3 * (w + 0.7).sin()) * rx(0.2 * (1.1 * w).cos()) * ry(0.2 * (0.6 * w + 2.0).sin());
        let r = [
            pel_r,
            pel_r * hip,
            pel_r * hip * knee,
            pel_r * hip * knee * ankle,
        ];
        let mut o = [pel_o; 4];
        let mut c = [Vector3::zeros(); 3];
        for k in 0..3 {
            c[k] = o[k] + r[k] * Vector3::from(JOINTS[k]);
            o[k + 1] = c[k];
        }
        let links: [(Vector3<f64>, Matrix3<f64>); 4] =
            std::array::from_fn(|k| (g * o[k] + g_off, g * r[k]));
        truth.links.push(links);
        truth.centres.push(c.map(|c| g * c + g_off));
        for (i, (_, seg, local)) in MARKERS.iter().enumerate() {
            let mut l = Vector3::from(*local);
            if s.artefact_m > 0.0 && *seg > 0 {
                // Skin motion: each marker slides 1 cm (amplitude) relative to the bone,
                // differently for each marker, correlated with the motion.
                let ph = i as f64;
                l += Vector3::new((w + ph).sin(), 0.5 * (2.0 * w + ph).sin(), (w - ph).cos())
                    * (s.artefact_m / 1.5f64.sqrt());
            }
            let mut p = links[*seg].0 + links[*seg].1 * l;
            if s.noise_m > 0.0 {
                p += Vector3::new(rng.normal(), rng.normal(), rng.normal()) * s.noise_m;
            }
            samples.push(Some(p));
        }
    }
    let markers = Markers::from_samples(labels, s.frames, samples).unwrap();
    let mut trial = Trial::from_markers(markers, 200.0);
    trial.source = "synthetic".into();
    (trial, truth)
}

fn angle_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let c = ((a.transpose() * b).trace() - 1.0) / 2.0;
    // acos is ill-conditioned near 1; use the skew part for small angles.
    let d = a.transpose() * b;
    let s = Vector3::new(
        d[(2, 1)] - d[(1, 2)],
        d[(0, 2)] - d[(2, 0)],
        d[(1, 0)] - d[(0, 1)],
    )
    .norm()
        / 2.0;
    s.atan2(c)
}

/// Checks a fit of exact data against the truth in every frame; returns the worst errors
/// (m, rad).
fn check_exact(trial: &Trial, truth: &Truth, model: &Model, opts: &FitOptions) -> (f64, f64) {
    let f = fit(trial, model, opts).unwrap();
    assert_eq!(f.n_frames, trial.n_frames());
    let mut worst_m: f64 = 0.0;
    let mut worst_rad: f64 = 0.0;
    for (j, jf) in f.joints.iter().enumerate() {
        assert_eq!(
            jf.solution.frames_used as usize,
            trial.n_frames(),
            "{}",
            jf.name
        );
        assert!(
            jf.solution.residual_rms_m < 1e-7,
            "{} {}",
            jf.name,
            jf.solution.residual_rms_m
        );
        for (t, c) in jf.centres.iter().enumerate() {
            worst_m = worst_m.max((c.unwrap() - truth.centres[t][j]).norm());
        }
    }
    // Link poses: the tentative posture differs from the true link frame by a constant
    // rotation C, the link origin from the true one by a constant local offset d.
    for (k, seg) in f.segments.iter().enumerate() {
        let p0 = *seg.link.pose(0).unwrap();
        let (o0, r0) = truth.links[0][k];
        let c = r0.transpose() * p0.rotation;
        let d = r0.transpose() * (p0.origin - o0);
        for (t, p) in seg.link.iter().enumerate() {
            let p = p.unwrap();
            let (o, r) = truth.links[t][k];
            worst_rad = worst_rad.max(angle_between(&(r * c), &p.rotation));
            worst_m = worst_m.max((p.origin - (o + r * d)).norm());
        }
    }
    assert!((f.segments[1].length_m.unwrap() - 0.42).abs() < 1e-6);
    assert!((f.segments[2].length_m.unwrap() - 0.39).abs() < 1e-6);
    assert_eq!(f.segments[0].length_m, None);
    assert_eq!(f.segments[3].length_m, None);
    // Rigid markers: every v-marker coincides with its marker.
    for v in &f.vmarkers {
        assert!(v.stats.max_m < 1e-6, "{} {}", v.label, v.stats.max_m);
        assert_eq!(v.stats.frames, trial.n_frames());
    }
    assert!(worst_m < 1e-6 && worst_rad < 1e-6, "{worst_m} {worst_rad}");
    (worst_m, worst_rad)
}

fn with_triads(mut model: Model, triads: [[&str; 3]; 4]) -> Model {
    for (s, t) in model.segments.iter_mut().zip(triads) {
        s.frame = FrameMethod::Triad(t.map(|m| {
            if let Some(inner) = m.strip_prefix("mid:") {
                Point::Mid(inner.split('+').map(String::from).collect())
            } else {
                Point::Marker(m.to_string())
            }
        }));
    }
    model
}

#[test]
fn exact_data_recovered_by_any_triad_and_the_cluster_under_any_orientation() {
    let paper = builtin::paper_right_leg();
    let models = [
        paper.clone(),
        with_triads(
            paper.clone(),
            [
                ["r-ASIS", "r-PSIS", "l-PSIS"],
                ["LE", "GT", "ME"],
                ["TT", "HF", "LM"],
                ["MTP5", "CT", "MTP2"],
            ],
        ),
        with_triads(
            paper.clone(),
            [
                ["mid:r-ASIS+l-ASIS", "r-PSIS", "l-PSIS"],
                ["GT", "mid:LE+ME", "LE"],
                ["HF", "MM", "TT"],
                ["CT", "MTP2", "MTP5"],
            ],
        ),
    ];
    for global in [
        [0.0, 0.0, 0.0],
        [1.2, -0.4, 2.5],
        [std::f64::consts::FRAC_PI_2, 0.3, -3.0],
    ] {
        let (trial, truth) = simulate(Setup {
            global,
            ..Setup::default()
        });
        for m in &models {
            check_exact(&trial, &truth, m, &FitOptions::default());
        }
        let cluster = FitOptions {
            frames: Some(FrameChoice::Cluster),
            ..FitOptions::default()
        };
        check_exact(&trial, &truth, &paper, &cluster);
        let serial = FitOptions {
            parallel: false,
            ..FitOptions::default()
        };
        check_exact(&trial, &truth, &paper, &serial);
    }
}

#[test]
fn the_paper_pelvis_triad_is_flagged_fragile() {
    // Rigid, noise-free markers: the triangle never changes shape, so even the paper's pelvis
    // triad turns exactly with its markers — not fragile on this trial.
    let (rigid, _) = simulate(Setup::default());
    let f = fit(&rigid, &builtin::paper_right_leg(), &FitOptions::default()).unwrap();
    assert!(
        !f.warnings
            .iter()
            .any(|w| matches!(w, Warning::FragileTriad { .. })),
        "{:?}",
        f.warnings
    );
    // 1 mm of marker noise, as on a real recording: the pelvis triad's frame turns by several
    // degrees more than its markers do; every other triad stays sound.
    let (trial, _) = simulate(Setup {
        noise_m: 0.001,
        ..Setup::default()
    });
    let f = fit(&trial, &builtin::paper_right_leg(), &FitOptions::default()).unwrap();
    // r-ASIS, l-ASIS, mid-PSIS is isosceles here: incenter 6.6 mm from the centroid.
    let fragile: Vec<_> = f
        .warnings
        .iter()
        .filter_map(|w| match w {
            Warning::FragileTriad {
                segment,
                incenter_centroid_m,
                orientation_error_deg,
                ..
            } => Some((
                segment.clone(),
                *incenter_centroid_m,
                *orientation_error_deg,
            )),
            _ => None,
        })
        .collect();
    assert_eq!(fragile.len(), 1, "{fragile:?}");
    assert_eq!(fragile[0].0, "pelvis");
    // Isosceles, base 0.24, height 0.16125 (PSIS 2 cm higher: sqrt(0.16^2 + 0.02^2)).
    let h: f64 = (0.16f64 * 0.16 + 0.02 * 0.02).sqrt();
    let leg = (0.12f64 * 0.12 + h * h).sqrt();
    let inradius = 0.5 * 0.24 * h / ((0.24 + 2.0 * leg) / 2.0);
    // The mean triangle of noisy markers: its sides' noise bias is micrometres.
    assert!((fragile[0].1 - (inradius - h / 3.0)).abs() < 1e-4);
    // About atan(0.8 mm / 6.6 mm) ≈ 7° of x' noise from 1 mm on each marker.
    assert!(
        fragile[0].2 > 3.0 && fragile[0].2 < 15.0,
        "{}",
        fragile[0].2
    );
    assert!(f.warnings.iter().any(|w| w.to_string().contains("cluster")));
}

fn rms(v: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    (s / n.max(1) as f64).sqrt()
}

fn centre_errors(trial: &Trial, truth: &Truth, model: &Model, opts: &FitOptions) -> [f64; 3] {
    let f = fit(trial, model, opts).unwrap();
    std::array::from_fn(|j| {
        rms(f.joints[j]
            .centres
            .iter()
            .enumerate()
            .map(|(t, c)| (c.unwrap() - truth.centres[t][j]).norm()))
    })
}

#[test]
fn noise_and_artefact_errors_are_reported_and_bounded() {
    let paper = builtin::paper_right_leg();
    let cluster = FitOptions {
        frames: Some(FrameChoice::Cluster),
        ..FitOptions::default()
    };
    let (trial, truth) = simulate(Setup {
        frames: 2000,
        noise_m: 0.001,
        ..Setup::default()
    });
    let triad_err = centre_errors(&trial, &truth, &paper, &FitOptions::default());
    let cluster_err = centre_errors(&trial, &truth, &paper, &cluster);
    println!(
        "1 mm noise, centre RMS error (mm) hip/knee/ankle: triad {:.2?} cluster {:.2?}",
        triad_err.map(|e| e * 1e3),
        cluster_err.map(|e| e * 1e3)
    );
    // The fragile pelvis triad makes the hip worse than the cluster fit does.
    assert!(triad_err[0] > cluster_err[0]);
    for e in triad_err.iter().chain(&cluster_err) {
        assert!(*e < 0.03, "{e}");
    }
    let f = fit(&trial, &paper, &FitOptions::default()).unwrap();
    for j in &f.joints {
        assert!(j.solution.residual_rms_m > 1e-4 && j.solution.residual_rms_m < 0.02);
    }
    for v in &f.vmarkers {
        // 1 mm per axis: the error of a v-marker is of the order of sqrt(3) mm.
        assert!(
            v.stats.mean_m > 3e-4 && v.stats.mean_m < 0.01,
            "{} {}",
            v.label,
            v.stats.mean_m
        );
    }

    let (trial, truth) = simulate(Setup {
        frames: 2000,
        artefact_m: 0.01,
        ..Setup::default()
    });
    let triad_err = centre_errors(&trial, &truth, &paper, &FitOptions::default());
    let cluster_err = centre_errors(&trial, &truth, &paper, &cluster);
    println!(
        "1 cm artefact, centre RMS error (mm) hip/knee/ankle: triad {:.2?} cluster {:.2?}",
        triad_err.map(|e| e * 1e3),
        cluster_err.map(|e| e * 1e3)
    );
    for e in triad_err.iter().chain(&cluster_err) {
        assert!(*e < 0.05, "{e}");
    }
    let f = fit(&trial, &paper, &FitOptions::default()).unwrap();
    for (s, st) in f.segments.iter().zip(&f.segment_vmarker_stats).skip(1) {
        println!(
            "1 cm artefact, v-marker error {}: {:.2} ± {:.2} cm (mean ± SD)",
            s.name,
            st.mean_m * 100.0,
            st.sd_m * 100.0
        );
        assert!(st.mean_m > 1e-3 && st.mean_m < 0.02);
    }
    for j in &f.joints {
        println!(
            "1 cm artefact, {} residual RMS {:.2} mm",
            j.name,
            j.solution.residual_rms_m * 1e3
        );
        assert!(j.solution.residual_rms_m > 1e-3);
    }
}

#[test]
fn a_hinge_knee_is_detected_warned_and_fixed_by_the_prior() {
    let (trial, truth) = simulate(Setup {
        hinge_knee: true,
        ..Setup::default()
    });
    let f = fit(&trial, &builtin::paper_right_leg(), &FitOptions::default()).unwrap();
    let knee = &f.joints[1];
    let und = knee
        .solution
        .undetermined
        .as_ref()
        .expect("knee undetermined");
    assert_eq!(und.axes_parent.len(), 1);
    assert!(f.warnings.iter().any(
        |w| matches!(w, Warning::Undetermined { joint, fixed_by, .. }
        if joint == "knee" && fixed_by == "prior mid(LE, ME)")
    ));
    // The true knee centre is mid(LE, ME) in this geometry, so the prior fixes it exactly.
    for (t, c) in knee.centres.iter().enumerate() {
        assert!((c.unwrap() - truth.centres[t][1]).norm() < 1e-6);
    }
    // Hip and ankle stay determined.
    assert!(f.joints[0].solution.undetermined.is_none());
    assert!(f.joints[2].solution.undetermined.is_none());
    // Without a prior, the midpoint of the origins is used: still warned, still near the
    // segments (never metres away).
    let mut model = builtin::paper_right_leg();
    model.joints[1].prior = None;
    let f = fit(&trial, &model, &FitOptions::default()).unwrap();
    assert!(f.warnings.iter().any(
        |w| matches!(w, Warning::Undetermined { joint, fixed_by, .. }
        if joint == "knee" && fixed_by.contains("midpoint"))
    ));
    assert!(f.joints[1].solution.r_parent.norm() < 0.5);
    assert!(f.joints[1].solution.r_child.norm() < 0.5);
}

#[test]
fn frames_without_a_segment_are_missing_with_reasons_and_step2_uses_common_frames() {
    let (mut trial, truth) = simulate(Setup::default());
    let shank = ["TT", "HF", "LM", "MM"].map(|m| trial.markers.index_of(m).unwrap());
    for t in 100..121 {
        for &m in &shank {
            trial.markers.set(t, m, None);
        }
    }
    let lm = trial.markers.index_of("LM").unwrap();
    trial.markers.set(200, lm, None);
    let f = fit(&trial, &builtin::paper_right_leg(), &FitOptions::default()).unwrap();
    let n = trial.n_frames() as u64;
    assert_eq!(f.joints[0].solution.frames_used, n);
    assert_eq!(f.joints[1].solution.frames_used, n - 22);
    assert_eq!(f.joints[2].solution.frames_used, n - 22);
    let tt = trial.markers.index_of("TT").unwrap();
    let shank_missing: Vec<_> = f.segments[2].link.missing().collect();
    assert_eq!(shank_missing.len(), 22);
    assert_eq!(shank_missing[0], (100, MissingReason::MarkerMissing(tt)));
    assert_eq!(shank_missing[21], (200, MissingReason::MarkerMissing(lm)));
    assert!(f.segments[3]
        .link
        .missing()
        .all(|(_, r)| r == MissingReason::ParentLinkMissing));
    assert_eq!(f.segments[3].link.n_missing(), 22);
    assert_eq!(f.joints[1].centres[110], None);
    let runs = f.missing_runs();
    assert!(runs
        .iter()
        .any(|r| r.segment == 2 && r.first == 100 && r.last == 120));
    // The exact geometry is still recovered from the common frames.
    for (t, c) in f.joints[2].centres.iter().enumerate() {
        if let Some(c) = c {
            assert!((c - truth.centres[t][2]).norm() < 1e-6);
        }
    }
    assert!(f.warnings.iter().any(
        |w| matches!(w, Warning::FramesMissing { segment, frames: 22, .. } if segment == "shank")
    ));
}

#[test]
fn absent_model_markers_are_an_error_naming_them() {
    let (trial, _) = simulate(Setup::default());
    let keep: Vec<usize> = (0..trial.markers.n_markers())
        .filter(|&i| !["LE", "MTP5"].contains(&trial.markers.labels()[i].as_str()))
        .collect();
    let labels = keep
        .iter()
        .map(|&i| trial.markers.labels()[i].clone())
        .collect();
    let samples = (0..trial.n_frames()).flat_map(|t| {
        let trial = &trial;
        keep.iter().map(move |&i| trial.markers.get(t, i))
    });
    let mut cut = Trial::from_markers(
        Markers::from_samples(labels, trial.n_frames(), samples.collect::<Vec<_>>()).unwrap(),
        200.0,
    );
    cut.source = "cut.c3d".into();
    let e = fit(&cut, &builtin::paper_right_leg(), &FitOptions::default()).unwrap_err();
    match &e {
        FitError::MarkersAbsent { markers, .. } => assert_eq!(markers, &["LE", "MTP5"]),
        other => panic!("{other}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("cut.c3d") && msg.contains("LE") && msg.contains("MTP5"),
        "{msg}"
    );
}

#[test]
fn a_segment_missing_in_every_frame_is_an_error_naming_it() {
    let (mut trial, _) = simulate(Setup::default());
    let ct = trial.markers.index_of("CT").unwrap();
    for t in 0..trial.n_frames() {
        trial.markers.set(t, ct, None);
    }
    let e = fit(&trial, &builtin::paper_right_leg(), &FitOptions::default()).unwrap_err();
    assert!(
        matches!(&e, FitError::SegmentNeverEstimated { segment, .. } if segment == "foot"),
        "{e}"
    );
    let msg = e.to_string();
    assert!(msg.contains("foot") && msg.contains("CT missing"), "{msg}");
    // The cluster method fits the two remaining foot markers? No: it needs three.
    let e = fit(
        &trial,
        &builtin::paper_right_leg(),
        &FitOptions {
            frames: Some(FrameChoice::Cluster),
            ..FitOptions::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("foot"), "{e}");
    // An empty trial is an error too.
    let empty = Trial::from_markers(Markers::new(vec!["r-ASIS".into()], 0).unwrap(), 100.0);
    assert!(matches!(
        fit(&empty, &builtin::paper_right_leg(), &FitOptions::default()),
        Err(FitError::EmptyTrial { .. })
    ));
}

#[test]
fn the_cluster_fits_the_markers_present_when_one_is_missing() {
    let (mut trial, truth) = simulate(Setup::default());
    let hf = trial.markers.index_of("HF").unwrap();
    let tt = trial.markers.index_of("TT").unwrap();
    for t in 50..80 {
        trial.markers.set(t, hf, None);
    }
    for t in 60..70 {
        trial.markers.set(t, tt, None);
    }
    let opts = FitOptions {
        frames: Some(FrameChoice::Cluster),
        ..FitOptions::default()
    };
    let f = fit(&trial, &builtin::paper_right_leg(), &opts).unwrap();
    // Shank: 4 markers, never fewer than 3 present... except 60..70 where only LM, MM remain.
    assert_eq!(f.segments[2].link.n_missing(), 10);
    assert_eq!(
        f.segments[2].link.missing().next().unwrap().1,
        MissingReason::TooFewClusterMarkers(2)
    );
    for (t, c) in f.joints[1].centres.iter().enumerate() {
        if let Some(c) = c {
            assert!((c - truth.centres[t][1]).norm() < 1e-6, "frame {t}");
        }
    }
}

// ---- On the simulator's gait-like walks (crate::simulate), with ground truth. ----

use linkfit::simulate::{simulate as simulate_walk, SimOptions};

fn walk_centre_errors(opts: &SimOptions, fit_opts: &FitOptions) -> [f64; 3] {
    let sim = simulate_walk(opts).unwrap();
    let f = fit(&sim.trial, &builtin::paper_right_leg(), fit_opts).unwrap();
    std::array::from_fn(|j| {
        let truth = &sim.truth.joints[j];
        assert_eq!(truth.name, f.joints[j].name);
        rms(f.joints[j]
            .centres
            .iter()
            .zip(&truth.centre_m)
            .filter_map(|(c, t)| c.map(|c| (c - Vector3::from(*t)).norm())))
    })
}

#[test]
fn a_clean_simulated_walk_is_recovered_exactly() {
    for yaw_deg in [0.0, 130.0] {
        let opts = SimOptions {
            yaw_deg,
            ..SimOptions::default()
        };
        let sim = simulate_walk(&opts).unwrap();
        for fo in [
            FitOptions::default(),
            FitOptions {
                frames: Some(FrameChoice::Cluster),
                ..FitOptions::default()
            },
        ] {
            let f = fit(&sim.trial, &builtin::paper_right_leg(), &fo).unwrap();
            for (j, jf) in f.joints.iter().enumerate() {
                assert!(jf.solution.undetermined.is_none(), "{}", jf.name);
                for (c, t) in jf.centres.iter().zip(&sim.truth.joints[j].centre_m) {
                    assert!(
                        (c.unwrap() - Vector3::from(*t)).norm() < 1e-6,
                        "{}",
                        jf.name
                    );
                }
            }
            for l in &sim.truth.segment_lengths {
                let s = f.segments.iter().find(|s| s.name == l.segment).unwrap();
                assert!(
                    (s.length_m.unwrap() - l.length_m).abs() < 1e-6,
                    "{}",
                    l.segment
                );
            }
        }
    }
}

#[test]
fn noise_study_on_simulated_walks_triad_versus_cluster() {
    let cluster = FitOptions {
        frames: Some(FrameChoice::Cluster),
        ..FitOptions::default()
    };
    let mut triad_sum = [0.0; 3];
    let mut cluster_sum = [0.0; 3];
    let seeds = [1u64, 2, 3, 4];
    for &seed in &seeds {
        let opts = SimOptions {
            seed,
            frames: 3000,
            noise_sd_m: 0.001,
            ..SimOptions::default()
        };
        let t = walk_centre_errors(&opts, &FitOptions::default());
        let c = walk_centre_errors(&opts, &cluster);
        for j in 0..3 {
            triad_sum[j] += t[j] * t[j];
            cluster_sum[j] += c[j] * c[j];
        }
    }
    let k = seeds.len() as f64;
    let triad = triad_sum.map(|s| (s / k).sqrt() * 1e3);
    let clus = cluster_sum.map(|s| (s / k).sqrt() * 1e3);
    println!("simulated walks, 1 mm white noise, joint-centre RMS error (mm) hip/knee/ankle:");
    println!("  triad   {triad:.2?}");
    println!("  cluster {clus:.2?}");
    // The paper's pelvis triad is the weak point: the hip is much worse with it.
    assert!(triad[0] > 2.0 * clus[0], "{triad:?} {clus:?}");
    assert!(clus.iter().all(|e| *e < 10.0), "{clus:?}");
    assert!(triad.iter().all(|e| *e < 40.0), "{triad:?}");

    let opts = SimOptions {
        frames: 3000,
        artefact_m: 0.01,
        ..SimOptions::default()
    };
    let t = walk_centre_errors(&opts, &FitOptions::default()).map(|e| e * 1e3);
    let c = walk_centre_errors(&opts, &cluster).map(|e| e * 1e3);
    println!("simulated walk, 1 cm skin-motion artefact, centre RMS error (mm): triad {t:.2?} cluster {c:.2?}");
    assert!(t.iter().chain(&c).all(|e| *e < 60.0));
}
