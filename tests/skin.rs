//! Skin-motion sensitivity (paper Sec. III-B, Fig. 4) and the marker-placement ranking: exact
//! zero at zero amplitude, linearity in the amplitude, agreement of the CSV with the JSON grid
//! and of the linearisation with small amplitudes, the paper's geometric pattern on a simulated
//! thigh, cluster frames, errors, the ranking, and the paper's subject vs `Qualisys.c3d`.

mod common;

use linkfit::estimate::{anatomical_kinematics, fit, AnatomyOptions, FitOptions};
use linkfit::model::{builtin, labels, Model};
use linkfit::simulate::{simulate, SimOptions, Simulation};
use linkfit::skin::{
    analyse, constant_rotation, local_frames, output, rank_segment, Axis, FrameDef, LocalFrame,
    LocalFrameKind, RankOptions, SkinAnalysis, SkinError, SkinOptions,
};
use linkfit::Trial;
use nalgebra::{Matrix3, Vector3};

/// Two simulated gait cycles at 300 Hz, no noise, no artefact.
fn sim() -> Simulation {
    simulate(&SimOptions {
        frames: 660,
        ..SimOptions::default()
    })
    .unwrap()
}

fn model() -> Model {
    builtin::paper_right_leg()
}

/// The local frame whose postures best match `target` (per frame), relative to `def`.
fn local_matching(trial: &Trial, def: &FrameDef, target: &[Option<Matrix3<f64>>]) -> LocalFrame {
    let tentative: Vec<Option<Matrix3<f64>>> = def
        .poses(trial)
        .iter()
        .map(|p| p.map(|p| p.rotation))
        .collect();
    LocalFrame::anatomical(constant_rotation(&tentative, target).unwrap())
}

/// The simulated thigh's anatomical frame (its bone frame: x anterior, y proximal, z right),
/// relative to the tentative frame of `def`.
fn sim_thigh_local(sim: &Simulation, def: &FrameDef) -> LocalFrame {
    let thigh = model().segment_index("thigh").unwrap();
    let bone: Vec<Option<Matrix3<f64>>> = (0..sim.trial.n_frames())
        .map(|t| sim.truth.pose(thigh, t).map(|(_, a)| a))
        .collect();
    local_matching(&sim.trial, def, &bone)
}

fn thigh(sim: &Simulation, amplitude_m: f64) -> SkinAnalysis {
    let m = model();
    let def =
        FrameDef::of_segment(&sim.trial, &m, m.segment_index("thigh").unwrap(), None).unwrap();
    let local = sim_thigh_local(sim, &def);
    let opts = SkinOptions {
        amplitude_m,
        ..SkinOptions::default()
    };
    analyse(&sim.trial, "thigh", &def, &local, &opts).unwrap()
}

#[test]
fn zero_amplitude_gives_exactly_zero() {
    let s = sim();
    let a = thigh(&s, 0.0);
    assert_eq!(a.cells.len(), 9);
    for c in &a.cells {
        let mut n = 0;
        for e in c.errors_deg.iter().flatten() {
            assert_eq!(*e, [0.0; 3], "{} {:?}", c.marker, c.axis);
            n += 1;
        }
        assert_eq!(n, 660);
        assert_eq!(c.max_abs_deg.to_array(), [0.0; 3]);
        // The linearised sensitivity does not depend on the amplitude.
        assert!(c.deg_per_cm.max_component().1 > 0.0);
    }
}

#[test]
fn halving_the_amplitude_about_halves_the_error() {
    let s = sim();
    let full = thigh(&s, 0.01);
    let half = thigh(&s, 0.005);
    let quarter = thigh(&s, 0.0025);
    let mut ratios = Vec::new();
    for ((f, h), q) in full.cells.iter().zip(&half.cells).zip(&quarter.cells) {
        for k in 0..3 {
            let [vf, vh, vq] = [f, h, q].map(|c| c.max_abs_deg.to_array()[k]);
            if vf < 0.1 {
                continue;
            }
            let (r1, r2) = (vh / vf, vq / vh);
            println!(
                "{} along {} component {k}: {vf:.3}° -> {vh:.3}° -> {vq:.3}°: ratios {r1:.4}, {r2:.4}",
                f.marker,
                f.axis.as_str()
            );
            // About a half; what is left is of second order: halving again halves the deviation.
            assert!(
                (r1 - 0.5).abs() < 0.035,
                "{} {:?} {k}: ratio {r1}",
                f.marker,
                f.axis
            );
            assert!(
                (r2 - 0.5).abs() <= 0.6 * (r1 - 0.5).abs() + 0.002,
                "{} {:?} {k}: ratios {r1} then {r2}",
                f.marker,
                f.axis
            );
            ratios.push(r1);
        }
    }
    assert!(ratios.len() >= 8);
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    println!(
        "mean ratio 0.5 cm / 1 cm over {} cells×components: {mean:.4}",
        ratios.len()
    );
    assert!((mean - 0.5).abs() < 0.015);
}

#[test]
fn the_csv_series_and_the_json_grid_agree() {
    let s = sim();
    let a = thigh(&s, 0.01);
    let mut csv = Vec::new();
    output::write_csv(&mut csv, &a).unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 2 + 27);
    assert_eq!(
        &header[..5],
        &[
            "frame",
            "time_s",
            "GT_x_phi_deg",
            "GT_x_theta_deg",
            "GT_x_psi_deg"
        ]
    );
    let mut max = vec![0.0f64; 27];
    let mut rows = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 29);
        // The file's frame numbers: the simulated trial starts at frame 1.
        assert_eq!(f[0].parse::<usize>().unwrap(), rows + 1);
        for (m, v) in max.iter_mut().zip(&f[2..]) {
            *m = m.max(v.parse::<f64>().unwrap().abs());
        }
        rows += 1;
    }
    assert_eq!(rows, 660);
    // The HTML report's grid carries the same series and maxima.
    let g = output::report_grid(&a);
    assert_eq!((g.cells.len(), g.time_s.len()), (9, 660));
    for (gc, c) in g.cells.iter().zip(&a.cells) {
        assert_eq!(
            (gc.axis.as_str(), gc.max_abs_deg),
            (c.axis.as_str(), c.max_abs_deg.to_array())
        );
        assert_eq!(gc.errors_deg, c.errors_deg);
    }
    let json: serde_json::Value =
        serde_json::from_str(&output::summary_json(&a, &[]).to_string()).unwrap();
    assert_eq!(json["segment"], "thigh");
    assert_eq!(json["amplitude_m"], 0.01);
    assert_eq!(json["markers"], serde_json::json!(["GT", "LE", "ME"]));
    let grid = json["grid"].as_array().unwrap();
    assert_eq!(grid.len(), 9);
    for (i, g) in grid.iter().enumerate() {
        let (marker, axis) = (["GT", "LE", "ME"][i / 3], ["x", "y", "z"][i % 3]);
        assert_eq!(g["marker"], marker);
        assert_eq!(g["axis"], axis);
        for (k, name) in ["phi", "theta", "psi"].iter().enumerate() {
            // Both files hold shortest round-trip decimals; serde_json's default (fast) parser
            // may read one an ulp off.
            let j = g["max_abs_deg"][name].as_f64().unwrap();
            let c = max[i * 3 + k];
            assert!(
                (j - c).abs() <= 1e-14 * c.abs(),
                "{marker} {axis} {name}: {j} vs {c}"
            );
            assert!(g["deg_per_cm"][name].as_f64().unwrap() >= 0.0);
        }
    }
}

#[test]
fn the_linearisation_agrees_with_small_amplitudes() {
    let s = sim();
    let small = thigh(&s, 0.001);
    let double = thigh(&s, 0.002);
    for (c, d) in small.cells.iter().zip(&double.cells) {
        for k in 0..3 {
            let m = c.max_abs_deg.to_array()[k];
            let gap = c.linearisation_gap_deg.to_array()[k];
            // At 1 mm the linear prediction is within 1 % of the cell's error.
            let size = c.max_abs_deg.max_component().1;
            assert!(
                gap <= 0.01 * size + 1e-9,
                "{} {:?} {k}: gap {gap} of {m}",
                c.marker,
                c.axis
            );
            // The prediction's own size: a |J| bounds the error to first order.
            assert!(m <= 0.1 * c.deg_per_cm.to_array()[k] * 1.01 + 1e-9);
            // The remainder is of second order: doubling the amplitude quadruples it.
            let g2 = d.linearisation_gap_deg.to_array()[k];
            if gap > 1e-4 {
                let r = g2 / gap;
                assert!(
                    (3.5..4.5).contains(&r),
                    "{} {:?} {k}: remainder ratio {r}",
                    c.marker,
                    c.axis
                );
            }
        }
    }
    let le = small.cell("LE", Axis::X).unwrap();
    println!(
        "LE along x at 1 mm: max theta_e {:.4}°, linearised {:.4}°/cm, gap {:.2e}°",
        le.max_abs_deg.theta, le.deg_per_cm.theta, le.linearisation_gap_deg.theta
    );
}

#[test]
fn the_simulated_thigh_shows_the_paper_pattern() {
    let s = sim();
    let a = thigh(&s, 0.01);
    print!("{}", output::grid_table(&a));
    let get = |m: &str, ax: Axis| a.cell(m, ax).unwrap().max_abs_deg;
    let largest = |m: &str, ax: Axis| get(m, ax).max_component().1;
    // 1. x displacements matter most: the largest cell is along x, and for the epicondyles
    //    x beats y and z. (An epicondyle moving along x, out of the thigh triangle's roughly
    //    frontal plane, turns the plane about the line through the other two markers, which runs
    //    along the thigh: internal/external rotation with the lever of the knee's half width.)
    let best = a
        .cells
        .iter()
        .max_by(|p, q| {
            p.max_abs_deg
                .max_component()
                .1
                .total_cmp(&q.max_abs_deg.max_component().1)
        })
        .unwrap();
    assert_eq!(best.axis, Axis::X);
    for m in ["LE", "ME"] {
        assert!(
            largest(m, Axis::X) > 2.0 * largest(m, Axis::Y).max(largest(m, Axis::Z)),
            "{m}"
        );
        // 2. LE or ME along x move theta by several degrees, and theta most.
        let x = get(m, Axis::X);
        assert!(x.theta > 3.0, "{m}: theta {}", x.theta);
        assert_eq!(x.max_component().0, 1, "{m}");
    }
    // 3. GT along x leaves phi and theta almost unchanged. Geometry: GT displaced by d normal to
    //    the triangle is, to first order, the triangle turned by d / h about the line LE–ME
    //    (h: GT's distance from it), and the triad is rigid-equivariant — centroid and incenter
    //    turn with it — so the frame turns about LE–ME: in the anatomical frame, z = orth(LE − ME),
    //    a pure rotation about z that moves psi alone (`Rz(psi) Rz(δ) = Rz(psi + δ)`). What is left
    //    comes from LE − ME leaning out of the local z axis and from GT's x not being exactly
    //    normal to the triangle: bounded by those angles.
    let t0 = 0;
    let (o, r) = s.truth.pose(1, t0).unwrap();
    let le = s.truth.landmark("LE", t0).unwrap();
    let me = s.truth.landmark("ME", t0).unwrap();
    let gt = s.truth.landmark("GT", t0).unwrap();
    let u = r.tr_mul(&(le - me)).normalize(); // LE − ME in the bone frame
    let n = r.tr_mul(&(le - gt).cross(&(me - gt))).normalize(); // triangle normal, bone frame
    let lean = u.x.abs().max(u.y.abs()) / u.z.abs();
    let tilt = (1.0 - n.x.abs()).max(0.0).sqrt() * 2f64.sqrt(); // ≈ angle between x and the normal
    let g = get("GT", Axis::X);
    let bound = (lean + tilt) * g.psi * 1.5 + 0.02;
    println!(
        "GT along x: phi {:.3}°, theta {:.3}°, psi {:.3}° (bound on phi, theta {bound:.3}°; LE-ME leans {:.1}°, normal {:.1}° off x); h = {:.1} cm gives d/h = {:.2}°",
        g.phi,
        g.theta,
        g.psi,
        lean.atan().to_degrees(),
        tilt.to_degrees(),
        dist_to_line(&gt, &le, &me) * 100.0,
        (0.01 / dist_to_line(&gt, &le, &me)).to_degrees()
    );
    let _ = o;
    assert!(g.phi < bound && g.theta < bound);
    assert!(g.phi < 0.1 * g.psi && g.theta < 0.1 * g.psi);
    // psi is the turn d / h about LE–ME, within the sine's sampling and the lever's change.
    let dh = (0.01 / dist_to_line(&gt, &le, &me)).to_degrees();
    assert!((g.psi / dh - 1.0).abs() < 0.1, "psi {} vs d/h {dh}", g.psi);
}

fn dist_to_line(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let u = (b - a).normalize();
    let v = p - a;
    (v - u * u.dot(&v)).norm()
}

#[test]
fn cluster_frames_take_the_displaced_marker_into_the_fit() {
    let s = sim();
    let m = model();
    let shank = m.segment_index("shank").unwrap();
    let names: Vec<String> = ["TT", "HF", "LM", "MM"]
        .iter()
        .map(|x| x.to_string())
        .collect();
    let def = FrameDef::of_segment(&s.trial, &m, shank, Some(&names)).unwrap();
    assert_eq!(def.method(), "cluster");
    // The shank's bone frame of the simulation as the local frame, for both the cluster and the
    // model's triad(TT, LM, MM).
    let bone: Vec<Option<Matrix3<f64>>> = (0..s.trial.n_frames())
        .map(|t| s.truth.pose(shank, t).map(|(_, a)| a))
        .collect();
    let local = local_matching(&s.trial, &def, &bone);
    let a = analyse(&s.trial, "shank", &def, &local, &SkinOptions::default()).unwrap();
    assert_eq!(a.cells.len(), 12);
    assert_eq!(a.markers, names);
    print!("{}", output::grid_table(&a));
    for c in &a.cells {
        // Every marker enters the fit: its slip moves the posture.
        assert!(
            c.max_abs_deg.max_component().1 > 0.01,
            "{} {:?}",
            c.marker,
            c.axis
        );
        assert!(c
            .errors_deg
            .iter()
            .flatten()
            .all(|e| e.iter().all(|x| x.is_finite())));
    }
    // The fit spreads one marker's slip over four: its worst cell is milder than the triad's.
    let triad = FrameDef::of_segment(&s.trial, &m, shank, None).unwrap();
    let triad_local = local_matching(&s.trial, &triad, &bone);
    let t = analyse(
        &s.trial,
        "shank",
        &triad,
        &triad_local,
        &SkinOptions::default(),
    )
    .unwrap();
    let worst = |x: &SkinAnalysis| {
        x.cells
            .iter()
            .map(|c| c.max_abs_deg.max_component().1)
            .fold(0.0, f64::max)
    };
    println!(
        "shank worst cell: cluster {:.2}°, triad {:.2}°",
        worst(&a),
        worst(&t)
    );
    assert!(worst(&a) < worst(&t));
    let zero = analyse(
        &s.trial,
        "shank",
        &def,
        &local,
        &SkinOptions {
            amplitude_m: 0.0,
            ..SkinOptions::default()
        },
    )
    .unwrap();
    assert!(zero
        .cells
        .iter()
        .all(|c| c.max_abs_deg.to_array() == [0.0; 3]));
}

#[test]
fn errors_name_the_segment_and_the_marker() {
    let s = sim();
    let m = model();
    let thigh = m.segment_index("thigh").unwrap();
    let strings = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let e =
        FrameDef::of_segment(&s.trial, &m, thigh, Some(&strings(&["GT", "LE", "TT"]))).unwrap_err();
    assert!(matches!(e, SkinError::MarkerNotOnSegment { .. }));
    assert!(
        e.to_string().contains("TT") && e.to_string().contains("thigh"),
        "{e}"
    );
    let e = FrameDef::of_segment(&s.trial, &m, thigh, Some(&strings(&["GT", "LE"]))).unwrap_err();
    assert!(matches!(e, SkinError::TooFewMarkers { .. }), "{e}");
    assert!(e.to_string().contains("3 or more"), "{e}");
    let e =
        FrameDef::of_segment(&s.trial, &m, thigh, Some(&strings(&["GT", "LE", "LE"]))).unwrap_err();
    assert!(matches!(e, SkinError::DuplicateMarker { .. }), "{e}");
    let mut renamed = s.trial.clone();
    let i = renamed.markers.index_of("ME").unwrap();
    renamed.markers.rename(i, "R_XYZ".into());
    let e = FrameDef::of_segment(&renamed, &m, thigh, None).unwrap_err();
    assert!(
        e.to_string().contains("ME") && e.to_string().contains("thigh"),
        "{e}"
    );
    let def = FrameDef::of_segment(&s.trial, &m, thigh, None).unwrap();
    for (a, f) in [
        (-0.01, None),
        (f64::NAN, None),
        (0.01, Some(0.0)),
        (0.01, Some(150.0)),
        (0.01, Some(f64::INFINITY)),
    ] {
        let opts = SkinOptions {
            amplitude_m: a,
            frequency_hz: f,
            ..SkinOptions::default()
        };
        let r = analyse(&s.trial, "thigh", &def, &LocalFrame::tentative(), &opts);
        assert!(
            matches!(
                r,
                Err(SkinError::BadAmplitude(_) | SkinError::BadFrequency { .. })
            ),
            "{a} {f:?}"
        );
    }
}

#[test]
fn the_ranking_scores_every_valid_choice_of_three_and_the_cluster() {
    let s = sim();
    let m = model();
    let pelvis = m.segment_index("pelvis").unwrap();
    let r = rank_segment(
        &s.trial,
        &m,
        pelvis,
        &LocalFrame::tentative(),
        &RankOptions::default(),
    )
    .unwrap();
    print!("{}", output::ranking_table(std::slice::from_ref(&r)));
    // The model's triad (with mid(PSIS)), the 4 triads of three markers and the cluster, less the
    // fragile ones, which are listed as excluded.
    assert_eq!(r.candidates.len() + r.excluded.len(), 6);
    assert!(r.candidates.iter().filter(|c| c.model_frame).count() == 1);
    assert!(r.candidates.iter().any(|c| c.method == "cluster"));
    for w in r.candidates.windows(2) {
        assert!(w[0].worst_deg_per_cm <= w[1].worst_deg_per_cm + 1e-3);
    }
    for c in &r.candidates {
        let cells_max = c
            .cells
            .iter()
            .flat_map(|x| x.deg_per_cm)
            .fold(0.0f64, f64::max);
        assert_eq!(c.worst_deg_per_cm, cells_max);
        assert!(c.rms_deg_per_cm <= c.worst_deg_per_cm && c.rms_deg_per_cm > 0.0);
        assert_eq!(c.cells.len(), 3 * c.markers.len());
    }
    // The paper's pelvis triad is fragile (incenter 7.7 mm from the centroid): flagged, and the
    // cluster of all four markers is less sensitive than it.
    let model_frame = r.model_frame().unwrap();
    assert!(model_frame
        .note
        .as_deref()
        .unwrap_or("")
        .contains("fragile"));
    let cluster = r.candidates.iter().find(|c| c.method == "cluster").unwrap();
    assert!(cluster.worst_deg_per_cm < model_frame.worst_deg_per_cm);
    // The rotation measure is never singular: a local frame turned anywhere still gives finite
    // scores of the same order (the worst case is over fixed local axes, so it may change).
    let turned = LocalFrame::anatomical(
        linkfit::estimate::euler::rx(0.7)
            * linkfit::estimate::euler::ry(std::f64::consts::FRAC_PI_2),
    );
    let r2 = rank_segment(&s.trial, &m, pelvis, &turned, &RankOptions::default()).unwrap();
    for c in &r.candidates {
        let c2 = r2.candidates.iter().find(|x| x.frame == c.frame).unwrap();
        assert!(c2.worst_deg_per_cm.is_finite());
        let ratio = c2.rms_deg_per_cm / c.rms_deg_per_cm;
        assert!((0.5..2.0).contains(&ratio), "{}: {ratio}", c.frame);
    }
}

/// The paper's Fig. 4 figures (Sec. IV-B) at 1 cm: (marker, axis, component, degrees).
const PAPER: &[(&str, Axis, usize, f64)] = &[
    ("LE", Axis::X, 1, 5.2),
    ("ME", Axis::X, 1, 5.2),
    ("GT", Axis::X, 2, 0.5),
    ("ME", Axis::Y, 0, 0.5),
];

fn qualisys() -> Option<(Trial, Model)> {
    let path = qualisys_path()?;
    let mut trial = linkfit::io::read_trial(&path).unwrap();
    let m = model();
    labels::apply(&mut trial, &m, None).unwrap();
    Some((trial, m))
}

/// The thigh's anatomical frame of docs/method.md (Step 3) per frame: origin HJC, y = unit(HJC −
/// mid(LE, ME)), z = orth(LE − ME), x = y × z, with the hip centre of the fit.
fn thigh_anatomical_postures(trial: &Trial, m: &Model) -> Vec<Option<Matrix3<f64>>> {
    let f = fit(trial, m, &FitOptions::default()).unwrap();
    let hip = &f.joints[m.joint_index("hip").unwrap()];
    (0..trial.n_frames())
        .map(|t| {
            let p = |n: &str| linkfit::estimate::fit::marker_position(trial, n, t);
            let (h, le, me) = (hip.centres[t]?, p("LE")?, p("ME")?);
            let y = (h - (le + me) / 2.0).normalize();
            let d = le - me;
            let z = (d - y * y.dot(&d)).normalize();
            let x = y.cross(&z);
            Some(Matrix3::from_columns(&[x, y, z]))
        })
        .collect()
}

#[test]
fn qualisys_thigh_beside_the_paper() {
    let Some((trial, m)) = qualisys() else {
        return;
    };
    let thigh = m.segment_index("thigh").unwrap();
    let def = FrameDef::of_segment(&trial, &m, thigh, None).unwrap();
    // The pipeline's anatomical frames (Step 3)...
    let f = fit(&trial, &m, &FitOptions::default()).unwrap();
    let kin = anatomical_kinematics(&trial, &m, &f, &AnatomyOptions::default()).unwrap();
    let locals = local_frames(&m, Some(&kin));
    let local = locals[thigh];
    assert_eq!(local.kind, LocalFrameKind::Anatomical);
    let a = analyse(&trial, "thigh", &def, &local, &SkinOptions::default()).unwrap();
    // ...agree with the thigh frame of docs/method.md built here from HJC, LE and ME per frame.
    let own = local_matching(&trial, &def, &thigh_anatomical_postures(&trial, &m));
    let b = analyse(&trial, "thigh", &def, &own, &SkinOptions::default()).unwrap();
    for (ca, cb) in a.cells.iter().zip(&b.cells) {
        for (x, y) in ca
            .max_abs_deg
            .to_array()
            .iter()
            .zip(cb.max_abs_deg.to_array())
        {
            assert!(
                (x - y).abs() < 0.01,
                "{} {:?}: {x} vs {y}",
                ca.marker,
                ca.axis
            );
        }
    }
    print!("{}", output::grid_table(&a));
    for &(marker, axis, k, paper) in PAPER {
        let v = a.cell(marker, axis).unwrap().max_abs_deg.to_array()[k];
        println!(
            "{marker} along {}: {} = {v:.2}° (paper {paper}°)",
            axis.as_str(),
            ["phi", "theta", "psi"][k]
        );
    }
    assert_eq!(a.near_singular_frames, 0);
    // The levers of the geometry (mean over the trial): a marker slipping 1 cm normal to the
    // triangle turns it about the line through the other two by 1 cm / (its distance to it).
    let n = trial.n_frames() as f64;
    let mean_lever = |p: &str, a: &str, b: &str| {
        (0..trial.n_frames())
            .map(|t| {
                let q = |x: &str| linkfit::estimate::fit::marker_position(&trial, x, t).unwrap();
                dist_to_line(&q(p), &q(a), &q(b))
            })
            .sum::<f64>()
            / n
    };
    for (p, a, b) in [("GT", "LE", "ME"), ("LE", "GT", "ME"), ("ME", "GT", "LE")] {
        let h = mean_lever(p, a, b);
        println!(
            "{p}: {:.1} cm from the line {a}-{b}: 1 cm normal to the triangle turns it {:.2}°",
            h * 100.0,
            (0.01 / h).to_degrees()
        );
    }
    // Fig. 4 for the lead and the README, in the anatomical frame.
    let dir = std::env::temp_dir().join("linkfit-skin-qualisys");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("skin.svg"), linkfit::skin::svg::skin_svg(&a)).unwrap();
    println!("wrote {}", dir.join("skin.svg").display());
    let ranking = linkfit::skin::rank_model(&trial, &m, &locals, &RankOptions::default()).unwrap();
    print!("{}", output::ranking_table(&ranking));
    let get = |mk: &str, ax: Axis| a.cell(mk, ax).unwrap().max_abs_deg;
    for mk in ["LE", "ME"] {
        let x = get(mk, Axis::X);
        assert!(x.theta > 3.0 && x.max_component().0 == 1, "{mk}: {x:?}");
    }
    let g = get("GT", Axis::X);
    assert!(g.phi < 0.15 * g.psi && g.theta < 0.15 * g.psi, "{g:?}");
    let best = a
        .cells
        .iter()
        .max_by(|p, q| {
            p.max_abs_deg
                .max_component()
                .1
                .total_cmp(&q.max_abs_deg.max_component().1)
        })
        .unwrap();
    assert_eq!(best.axis, Axis::X);
}

fn qualisys_path() -> Option<std::path::PathBuf> {
    common::need::data_file("ezc3d-testFiles/Qualisys.c3d")
}

fn linkfit_skin(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .arg("skin")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_command_writes_csv_json_and_svg() {
    let Some(path) = qualisys_path() else {
        return;
    };
    let out = std::env::temp_dir().join(format!("linkfit-skin-cli-{}", std::process::id()));
    let o = linkfit_skin(&[
        path.to_str().unwrap(),
        "--model",
        "paper-right-leg",
        "--segment",
        "thigh",
        "--markers",
        "GT,LE,ME",
        "--rank",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("shank (") && stdout.contains("(model)"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("skin.json")).unwrap()).unwrap();
    assert_eq!(json["segment"], "thigh");
    assert_eq!(json["amplitude_m"], 0.01);
    assert!((json["frequency_hz"].as_f64().unwrap() - 3.0 / 1.7).abs() < 1e-9);
    assert_eq!(json["grid"].as_array().unwrap().len(), 9);
    for g in json["grid"].as_array().unwrap() {
        for key in ["max_abs_deg", "deg_per_cm"] {
            for c in ["phi", "theta", "psi"] {
                assert!(g[key][c].as_f64().unwrap().is_finite());
            }
        }
    }
    let ranking = json["ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), 4);
    assert_eq!(ranking[0]["segment"], "pelvis");
    let csv = std::fs::read_to_string(out.join("skin.csv")).unwrap();
    assert_eq!(csv.lines().count(), 341);
    assert_eq!(csv.lines().next().unwrap().split(',').count(), 29);
    let svg = std::fs::read_to_string(out.join("skin.svg")).unwrap();
    assert!(svg.starts_with("<svg xmlns") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<svg x=").count(), 9);
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_command_names_what_is_wrong() {
    let Some(path) = qualisys_path() else {
        return;
    };
    let out = std::env::temp_dir().join(format!("linkfit-skin-err-{}", std::process::id()));
    let p = path.to_str().unwrap();
    let o = out.to_str().unwrap();
    let base = ["--model", "paper-right-leg", "--out", o];
    for (extra, expect) in [
        (vec!["--segment", "knee"], "no segment \"knee\""),
        (
            vec!["--segment", "thigh", "--markers", "GT,LE"],
            "3 or more",
        ),
        (
            vec!["--segment", "thigh", "--markers", "GT,LE,TT"],
            "\"TT\" is not on segment thigh",
        ),
        (
            vec!["--segment", "thigh", "--amplitude-mm", "-10"],
            "amplitude",
        ),
        (
            vec!["--segment", "thigh", "--frequency", "500"],
            "frequency",
        ),
    ] {
        let mut args = vec![p];
        args.extend(base);
        args.extend(extra.iter().copied());
        let r = linkfit_skin(&args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{extra:?}: {err}");
        assert!(err.contains(expect), "{extra:?}: {err}");
    }
    let r = linkfit_skin(&[
        "no-such-trial.c3d",
        "--model",
        "paper-right-leg",
        "--segment",
        "thigh",
        "--out",
        o,
    ]);
    assert_eq!(r.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&r.stderr).contains("no-such-trial.c3d"));
    assert!(!out.join("skin.json").exists());
}
