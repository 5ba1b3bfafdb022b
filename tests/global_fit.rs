//! The global solver on simulated walks (`linkfit::simulate`, whose generator knows nothing of
//! either solver):
//!
//! - rigid markers: the global solution equals the truth (joint centres, anatomical frames,
//!   joint angles) within 1e-6 m / 1e-6 rad and equals the per-segment chain, for the paper's
//!   triads and for cluster frames, under two lab orientations;
//! - skin artefact (5 and 10 mm) with 1 mm noise, several seeds: the joint-centre and
//!   joint-angle errors of both solvers against the truth (the README's table).

mod common;

use common::{rotation_angle, table_frames};
use linkfit::estimate::euler::{EulerAngles, Sequence};
use linkfit::estimate::{anatomical_kinematics, fit, AnatomyOptions, Fit, FitOptions, FrameChoice};
use linkfit::model::builtin;
use linkfit::simulate::{simulate, SimOptions, Simulation};
use linkfit::solver::{solve_global, solve_global_with, GlobalOptions, MarkerPositions};
use nalgebra::Vector3;

#[test]
fn rigid_markers_global_equals_truth_and_chain() {
    for (frames, yaw) in [
        (FrameChoice::Triad, 0.0),
        (FrameChoice::Cluster, 30.0),
        (FrameChoice::Triad, -75.0),
    ] {
        let sim = simulate(&SimOptions {
            frames: 600,
            yaw_deg: yaw,
            ..Default::default()
        })
        .unwrap();
        let model = builtin::paper_right_leg();
        let opts = FitOptions {
            frames: Some(frames),
            ..FitOptions::default()
        };
        let chain = fit(&sim.trial, &model, &opts).unwrap();
        let g = solve_global(&sim.trial, &model, &chain, &GlobalOptions::default()).unwrap();
        assert_eq!(g.report.converged(), 600);
        let (mut d_pose_m, mut d_pose_rad, mut d_centre_m) = (0.0f64, 0.0f64, 0.0f64);
        for t in 0..600 {
            for s in 0..4 {
                let a = chain.segments[s].link.poses[t].unwrap();
                let b = g.fit.segments[s].link.poses[t].unwrap();
                d_pose_m = d_pose_m.max((a.origin - b.origin).norm());
                d_pose_rad = d_pose_rad.max(rotation_angle(&a.rotation, &b.rotation));
            }
            for j in 0..3 {
                let want = Vector3::from(sim.truth.joints[j].centre_m[t]);
                d_centre_m = d_centre_m.max((g.fit.joints[j].centres[t].unwrap() - want).norm());
            }
        }
        let (d_frame_rad, d_angle_rad) = anatomical_errors(&sim, &g.fit);
        let (mean_it, max_it) = g.report.iterations();
        println!(
            "rigid, {} frames, yaw {yaw}: global vs chain {d_pose_m:.1e} m / {d_pose_rad:.1e} rad; centres vs truth {d_centre_m:.1e} m; anatomical frames {d_frame_rad:.1e} rad, joint angles {d_angle_rad:.1e} rad; residual RMS max {:.1e} m; iterations mean {mean_it:.2}, max {max_it}",
            frames.as_str(),
            g.report.frame_rms_stats.max_m
        );
        assert!(d_pose_m < 1e-6 && d_pose_rad < 1e-6);
        assert!(d_centre_m < 1e-6);
        assert!(d_frame_rad < 1e-6 && d_angle_rad < 1e-6);
        assert!(g.report.frame_rms_stats.max_m < 1e-6);
    }
}

/// Worst posture error (rad) of the fit's anatomical frames and worst joint-angle error (rad,
/// x-y-z) against docs/method.md's table built from the true landmarks and centres.
fn anatomical_errors(sim: &Simulation, f: &Fit) -> (f64, f64) {
    let model = builtin::paper_right_leg();
    let k = anatomical_kinematics(&sim.trial, &model, f, &AnatomyOptions::default()).unwrap();
    let (mut wf, mut wa) = (0.0f64, 0.0f64);
    for t in 0..f.n_frames {
        let (expected, _) = truth_frames(sim, t);
        for (s, (_, a)) in expected.iter().enumerate() {
            wf = wf.max(rotation_angle(
                a,
                &k.segments[s].poses.poses[t].unwrap().rotation,
            ));
        }
        for j in 0..3 {
            let e = EulerAngles::of(
                &(expected[j].1.transpose() * expected[j + 1].1),
                Sequence::Xyz,
            );
            let g = k.joints[j].euler[t].unwrap();
            for (x, y) in [(e.phi, g.phi), (e.theta, g.theta), (e.psi, g.psi)] {
                wa = wa.max((x - y).abs());
            }
        }
    }
    (wf, wa)
}

/// docs/method.md's anatomical frames from the true landmarks and joint centres in frame t, and the
/// true centres.
fn truth_frames(sim: &Simulation, t: usize) -> ([common::Frame; 4], [Vector3<f64>; 3]) {
    let truth = &sim.truth;
    let p = |n: &str| truth.landmark(n, t).unwrap();
    let c = [0, 1, 2].map(|j| Vector3::from(truth.joints[j].centre_m[t]));
    (table_frames(&p, c[0], c[1]), c)
}

/// RMS over frames and seeds of the joint-centre error (m) per joint and of the joint-angle
/// error (rad) per joint and angle (x-y-z: phi ab/adduction, theta rotation, psi flexion).
#[derive(Default, Clone, Copy)]
struct Errors {
    centre: [f64; 3],
    angle: [[f64; 3]; 3],
    n: usize,
}

impl Errors {
    fn add(&mut self, sim: &Simulation, f: &Fit) {
        let model = builtin::paper_right_leg();
        let k = anatomical_kinematics(&sim.trial, &model, f, &AnatomyOptions::default()).unwrap();
        for t in 0..f.n_frames {
            let (expected, centres) = truth_frames(sim, t);
            let mut all = true;
            for j in 0..3 {
                all &= f.joints[j].centres[t].is_some() && k.joints[j].euler[t].is_some();
            }
            if !all {
                continue;
            }
            for j in 0..3 {
                self.centre[j] += (f.joints[j].centres[t].unwrap() - centres[j]).norm_squared();
                let e = EulerAngles::of(
                    &(expected[j].1.transpose() * expected[j + 1].1),
                    Sequence::Xyz,
                );
                let g = k.joints[j].euler[t].unwrap();
                for (a, (x, y)) in [(e.phi, g.phi), (e.theta, g.theta), (e.psi, g.psi)]
                    .into_iter()
                    .enumerate()
                {
                    self.angle[j][a] += (x - y).powi(2);
                }
            }
            self.n += 1;
        }
    }

    fn rms(&self) -> ([f64; 3], [[f64; 3]; 3]) {
        let n = self.n.max(1) as f64;
        (
            self.centre.map(|s| (s / n).sqrt()),
            self.angle.map(|a| a.map(|s| (s / n).sqrt())),
        )
    }
}

#[test]
fn skin_artefact_and_noise_global_against_chain() {
    let seeds = [1u64, 2, 3, 4];
    println!("| frames | artefact | solver | hip / knee / ankle centre (mm) | hip flex / add / rot (deg) | knee flex / add / rot (deg) | ankle flex / inv / rot (deg) |");
    println!("|---|---|---|---|---|---|---|");
    let mut table = Vec::new();
    for frames in [FrameChoice::Triad, FrameChoice::Cluster] {
        for artefact_mm in [5.0, 10.0] {
            let (mut chain_e, mut global_e) = (Errors::default(), Errors::default());
            let mut static_e = Errors::default();
            for &seed in &seeds {
                let sim = simulate(&SimOptions {
                    frames: 1200,
                    seed,
                    noise_sd_m: 0.001,
                    artefact_m: artefact_mm * 1e-3,
                    ..Default::default()
                })
                .unwrap();
                let model = builtin::paper_right_leg();
                let opts = FitOptions {
                    frames: Some(frames),
                    ..FitOptions::default()
                };
                let chain = fit(&sim.trial, &model, &opts).unwrap();
                let g =
                    solve_global(&sim.trial, &model, &chain, &GlobalOptions::default()).unwrap();
                assert_eq!(g.report.converged(), 1200, "seed {seed}");
                chain_e.add(&sim, &chain);
                global_e.add(&sim, &g.fit);
                // The markers' shapes from a "static" trial: the same subject without artefact
                // or noise (the markers where the landmarks are).
                let stat = simulate(&SimOptions {
                    frames: 300,
                    seed,
                    ..Default::default()
                })
                .unwrap();
                let gs = solve_global_with(
                    &sim.trial,
                    &model,
                    &chain,
                    MarkerPositions::Static(&stat.trial),
                    &GlobalOptions::default(),
                )
                .unwrap();
                assert_eq!(gs.report.markers_from_static.len(), 4);
                static_e.add(&sim, &gs.fit);
            }
            for (name, e) in [
                ("per-segment chain", chain_e),
                ("global", global_e),
                ("global, static shapes", static_e),
            ] {
                let (c, a) = e.rms();
                let d = |x: f64| x.to_degrees();
                println!(
                    "| {} | {artefact_mm} mm | {name} | {:.1} / {:.1} / {:.1} | {:.2} / {:.2} / {:.2} | {:.2} / {:.2} / {:.2} | {:.2} / {:.2} / {:.2} |",
                    frames.as_str(),
                    c[0] * 1e3, c[1] * 1e3, c[2] * 1e3,
                    d(a[0][2]), d(a[0][0]), d(a[0][1]),
                    d(a[1][2]), d(a[1][0]), d(a[1][1]),
                    d(a[2][2]), d(a[2][0]), d(a[2][1]),
                );
                table.push((frames, artefact_mm, name, c, a));
            }
        }
    }
    // Every error is a measured, finite, plausible number (centimetres, degrees).
    for (_, _, _, c, a) in &table {
        assert!(c.iter().all(|x| x.is_finite() && *x < 0.1));
        assert!(a
            .iter()
            .flatten()
            .all(|x| x.is_finite() && x.to_degrees() < 30.0));
    }
}
