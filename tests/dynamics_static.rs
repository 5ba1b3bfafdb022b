//! Inverse dynamics from first principles.
//!
//! - A subject standing still on two plates (`simulate::contact::simulate_standing`, noise on
//!   the plate channels, written to C3D and read back): the vertical forces sum to m·g within
//!   the plates' noise, each centre of pressure lies under its foot, and the joint moments are
//!   those of gravity alone — checked against the static balance computed here by hand for the
//!   ankle (ground reaction and foot weight about the ankle centre), and against the
//!   simulation's static solution for every joint.
//! - A hand-computed two-segment pendulum: two uniform rods, horizontal, at an instant with given
//!   angular velocities and accelerations; the shoulder moment is
//!   `(11/6) m L² α₁ + (5/6) m L² α₂ + 2 m g L` and the elbow's `(1/2) m L² α₁ + (1/3) m L² α₂ +
//!   m g L / 2` (planar, derived in the test).
//! - A real standing trial with its mass (BTKData `FunctionalStatic.c3d`, Vicon, 60 kg in
//!   `PROCESSING:Bodymass`): its two plates weigh the subject.

mod common;

use std::path::{Path, PathBuf};

use linkfit::dynamics::{
    self, newton_euler, plates::PlateOptions, BodyState, Chain, DynamicsOptions, Motion,
    SegmentInertia,
};
use linkfit::simulate::contact::{simulate_standing, StandingOptions};
use nalgebra::{Matrix3, Vector3};

#[test]
fn a_still_subject_on_two_plates() {
    let sim = simulate_standing(&StandingOptions::default()).unwrap();
    let bytes = linkfit::io::c3d::to_bytes(&sim.trial, None).unwrap();
    let trial = linkfit::io::c3d::read_bytes(&bytes, Path::new("standing.c3d")).unwrap();
    let reactions = dynamics::plate_reactions(&trial, &PlateOptions::default(), &[]).unwrap();
    let m = sim.truth.body_mass_kg;
    let g = dynamics::G;
    // Σ vertical = m g, frame by frame, within the noise (1 N per channel, 10 samples a frame).
    let mut worst = 0.0f64;
    for t in 0..trial.n_frames() {
        let sum: f64 = reactions.iter().map(|r| r.vertical(t)).sum();
        worst = worst.max((sum - m * g).abs());
    }
    eprintln!(
        "standing: |Σ vertical − m g| ≤ {worst:.2} N (m g = {:.1} N)",
        m * g
    );
    assert!(worst < 3.0, "{worst}");

    let model = linkfit::model::load("paper-lower-body").unwrap();
    let n = trial.n_frames();
    let t = &sim.truth;
    let chain = Chain {
        inertia: t
            .inertia
            .iter()
            .enumerate()
            .map(|(s, i)| {
                (s > 0).then(|| SegmentInertia {
                    segment: i.segment.clone(),
                    mass_kg: i.mass_kg,
                    com_m: i.com_m,
                    inertia_kg_m2: i.inertia_kg_m2,
                    length_m: None,
                    source: "truth".into(),
                })
            })
            .collect(),
        // The still poses through the differentiator.
        motion: Motion::States(
            (0..7)
                .map(|s| {
                    let (o, a) = sim.poses[s];
                    let poses = vec![
                        Some(linkfit::estimate::Pose {
                            origin: o,
                            rotation: a
                        });
                        n
                    ];
                    let com = Vector3::from(t.inertia[s].com_m);
                    dynamics::segment_states(&poses, &com, trial.point_rate_hz)
                })
                .collect(),
        ),
        centres: t
            .joint_centres_m
            .iter()
            .map(|c| {
                c.iter()
                    .map(|p| Some(Vector3::from(*p)))
                    .collect::<Vec<_>>()
                    .into()
            })
            .collect(),
        leg_lengths: vec![None; 6],
    };
    let opts = DynamicsOptions {
        body_mass_kg: m,
        mass_source: "test".into(),
        ..DynamicsOptions::default()
    };
    let d = dynamics::solve(&trial, &model, chain, reactions, &opts).unwrap();
    // Each plate to its foot, the centre of pressure under it.
    let feet: Vec<&str> = d
        .contacts
        .iter()
        .map(|c| model.segments[c.segment.unwrap()].name.as_str())
        .collect();
    assert_eq!(feet, ["r_foot", "l_foot"]);
    for c in &d.contacts {
        match c.decision {
            dynamics::Decision::Automatic {
                median_distance_m, ..
            } => assert!(median_distance_m < 0.01, "{median_distance_m}"),
            ref other => panic!("{other:?}"),
        }
    }
    // The weighing over the still stance.
    let (_, _, weighed) = d.weighed.unwrap();
    assert!((weighed - m).abs() < 0.05, "{weighed}");
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);

    // Moments from gravity alone: every joint against the static solution; the ankle also by
    // hand, from the plate's centre of pressure and the foot's weight.
    for (j, tj) in d.joints.iter().zip(&t.joints) {
        let peak = Vector3::from(tj.moment_nm[0]).norm();
        let mut worst = 0.0f64;
        let mut mean = Vector3::zeros();
        for f in 0..n {
            let e = j.lab[f].unwrap().moment - Vector3::from(tj.moment_nm[f]);
            worst = worst.max(e.norm());
            mean += e / n as f64;
        }
        eprintln!(
            "standing {}: |M| = {peak:.2} N·m; the noise moves it by at most {worst:.3} N·m, {:.3} N·m on average",
            j.name,
            mean.norm()
        );
        // 1 N of noise per force channel, 10 samples a frame: 0.3 N on a horizontal force,
        // times the hip's 0.9 m height, about 0.3 N·m (1 N·m at most over 400 frames).
        assert!(worst < 2.0 && mean.norm() < 0.1, "{}: {worst}", j.name);
    }
    for (k, (ankle, foot)) in [(2usize, 3usize), (5, 6)].into_iter().enumerate() {
        let rj = Vector3::from(t.joint_centres_m[ankle][0]);
        let r = &d.reactions[k];
        let (f, p, tz) = (r.force[50], r.cop[50].unwrap(), r.free_moment[50].unwrap());
        let c = sim.poses[foot].0 + sim.poses[foot].1 * Vector3::from(t.inertia[foot].com_m);
        let weight = Vector3::new(0.0, 0.0, -t.inertia[foot].mass_kg * dynamics::G);
        // Balance of the foot about the ankle: M + (p − r) × F + T n + (c − r) × W = 0 (the
        // free moment T is the noise's).
        let by_hand = -((p - rj).cross(&f) + r.up * tz + (c - rj).cross(&weight));
        let got = d.joints[ankle].lab[50].unwrap().moment;
        assert!((got - by_hand).norm() < 1e-9, "{got} vs {by_hand}");
    }
}

#[test]
fn a_hand_computed_two_segment_pendulum() {
    // Two uniform rods of mass m and length L, along +x from a pivot at the origin, moving in
    // the x-y plane (gravity −y) with absolute angular velocities ω1, ω2 and accelerations α1,
    // α2 about z. Centres: c1 = (L/2, 0), elbow at (L, 0), c2 = (3L/2, 0). Accelerations:
    // a_c1 = (−ω1² L/2, α1 L/2), a_elbow = (−ω1² L, α1 L), a_c2 = a_elbow + (−ω2² L/2, α2 L/2).
    let (m, l, g) = (1.5, 0.4, 9.81);
    let (w1, w2, a1, a2) = (1.0, 2.0, 2.0, -3.0);
    let i_rod = Matrix3::from_diagonal(&Vector3::new(1e-6, m * l * l / 12.0, m * l * l / 12.0));
    let state = |c: Vector3<f64>, acc: Vector3<f64>, w: f64, a: f64| BodyState {
        rotation: Matrix3::identity(),
        com: c,
        com_acc: acc,
        omega: Vector3::new(0.0, 0.0, w),
        alpha: Vector3::new(0.0, 0.0, a),
    };
    let s1 = state(
        Vector3::new(l / 2.0, 0.0, 0.0),
        Vector3::new(-w1 * w1 * l / 2.0, a1 * l / 2.0, 0.0),
        w1,
        a1,
    );
    let s2 = state(
        Vector3::new(1.5 * l, 0.0, 0.0),
        Vector3::new(-w1 * w1 * l - w2 * w2 * l / 2.0, a1 * l + a2 * l / 2.0, 0.0),
        w2,
        a2,
    );
    let body = |j: Option<usize>, mass: f64| newton_euler::Body {
        proximal_joint: j,
        mass_kg: mass,
        inertia_local: if mass > 0.0 { i_rod } else { Matrix3::zeros() },
    };
    let bodies = [body(None, 0.0), body(Some(0), m), body(Some(1), m)];
    let states = vec![vec![None], vec![Some(s1)], vec![Some(s2)]];
    let centres = vec![
        vec![Some(Vector3::zeros())],
        vec![Some(Vector3::new(l, 0.0, 0.0))],
    ];
    let zero = Some(newton_euler::Wrench::zero());
    let external = vec![vec![zero], vec![zero], vec![zero]];
    let loads = newton_euler::joint_loads(
        &newton_euler::Inputs {
            bodies: &bodies,
            joint_parent: &[0, 1],
            states: &states,
            centres: &centres,
            external: &external,
            gravity: Vector3::new(0.0, -g, 0.0),
        },
        1,
    );
    // Elbow: F2 = m (a_c2 − g); M2 = I α2 + (L/2) F2y.
    let f2y = m * (a1 * l + a2 * l / 2.0 + g);
    let f2x = -m * (w1 * w1 * l + w2 * w2 * l / 2.0);
    let m2 = m * l * l * a2 / 3.0 + m * l * l * a1 / 2.0 + m * g * l / 2.0;
    // Shoulder: F1 = m (a_c1 − g) + F2; M1 = I α1 + (L/2) F1y + M2 + (L/2) F2y.
    let f1y = m * (a1 * l / 2.0 + g) + f2y;
    let f1x = -m * w1 * w1 * l / 2.0 + f2x;
    let m1 = 11.0 / 6.0 * m * l * l * a1 + 5.0 / 6.0 * m * l * l * a2 + 2.0 * m * g * l;
    let (shoulder, elbow) = (loads[0][0].unwrap(), loads[1][0].unwrap());
    eprintln!(
        "pendulum: shoulder {:.6} N·m (hand {m1:.6}), elbow {:.6} N·m (hand {m2:.6})",
        shoulder.moment.z, elbow.moment.z
    );
    assert!((elbow.force - Vector3::new(f2x, f2y, 0.0)).norm() < 1e-12);
    assert!((elbow.moment - Vector3::new(0.0, 0.0, m2)).norm() < 1e-12);
    assert!((shoulder.force - Vector3::new(f1x, f1y, 0.0)).norm() < 1e-12);
    assert!((shoulder.moment - Vector3::new(0.0, 0.0, m1)).norm() < 1e-12);
    // Holding both rods still takes m g L/2 + m g 3L/2 = 2 m g L at the shoulder.
    assert!((m1 - 2.0 * m * g * l - (11.0 / 6.0 * a1 + 5.0 / 6.0 * a2) * m * l * l).abs() < 1e-12);
}

fn data(rel: &str) -> Option<PathBuf> {
    common::need::data_file(rel)
}

#[test]
fn a_real_standing_trial_weighs_its_subject() {
    let Some(p) = data("BTKData/Input/C3DSamples/others/FunctionalStatic.c3d") else {
        return;
    };
    let rec = linkfit::io::read(&p).unwrap();
    let mass = rec
        .c3d
        .as_ref()
        .unwrap()
        .get_float("PROCESSING", "Bodymass")
        .unwrap();
    let r = dynamics::plate_reactions(&rec.trial, &PlateOptions::default(), &[]).unwrap();
    let n = rec.trial.n_frames();
    let sums: Vec<f64> = (0..n)
        .map(|t| r.iter().map(|x| x.vertical(t)).sum())
        .collect();
    let mean = sums.iter().sum::<f64>() / n as f64;
    let sd = (sums.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
    eprintln!(
        "FunctionalStatic.c3d: plates weigh {:.1} kg (SD {:.1} N over {n} frames), PROCESSING:Bodymass {mass} kg",
        mean / dynamics::G,
        sd
    );
    assert!((mean / dynamics::G - mass).abs() / mass < 0.05);
}
