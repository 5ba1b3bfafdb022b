//! Throughput of the fit, stage by stage, from 1k to 10M frames (10M only with
//! `LINKFIT_BENCH_10M=1`: it needs about 9 GB of memory).
//!
//! The trial is synthesised here: a rigid 4-segment chain (the paper's right leg, its 14
//! markers) with 3-axis rotations at every joint. Stages are timed single-threaded
//! (`parallel: false`, the requirement's figure: at least 1,000,000 frames/s for Step 1 +
//! Step 2 + chain) and with rayon across segments and joints. Run with
//! `cargo bench --bench fit`.

use std::time::Instant;

use linkfit::estimate::chain::{joint_centres, link_poses_in_place, ChainJoint};
use linkfit::estimate::vmarkers::compute_vmarkers;
use linkfit::estimate::{fit, FitOptions, FrameChoice};
use linkfit::estimate::{joint_geometry, tentative_frames};
use linkfit::model::builtin;
use linkfit::trial::{Markers, Trial};
use nalgebra::{Matrix3, Rotation3, Vector3};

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
const JOINTS: [[f64; 3]; 3] = [[-0.05, -0.08, 0.08], [0.0, -0.42, 0.0], [0.0, -0.39, 0.0]];

fn rot(x: f64, y: f64, z: f64) -> Matrix3<f64> {
    (Rotation3::from_axis_angle(&Vector3::x_axis(), x)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), y)
        * Rotation3::from_axis_angle(&Vector3::z_axis(), z))
    .into_inner()
}

fn synthesise(frames: usize) -> Trial {
    let labels: Vec<String> = MARKERS.iter().map(|m| m.0.to_string()).collect();
    let mut xyz = Vec::with_capacity(frames * MARKERS.len());
    for t in 0..frames {
        let w = 2.0 * std::f64::consts::PI * t as f64 / 200.0;
        let r0 = rot(0.08 * w.sin(), 0.25 * (0.5 * w).sin(), 0.1 * w.cos());
        let r1 = r0 * rot(0.2 * (1.3 * w).sin(), 0.3 * (0.7 * w).sin(), 0.5 * w.sin());
        let r2 = r1
            * rot(
                0.15 * (1.7 * w).sin(),
                0.25 * (0.9 * w).sin(),
                -0.6 * (1.0 - w.cos()),
            );
        let r3 = r2 * rot(0.2 * (1.1 * w).cos(), 0.2 * (0.6 * w).sin(), 0.3 * w.sin());
        let r = [r0, r1, r2, r3];
        let mut o = [Vector3::new(0.004 * t as f64, 0.95, 0.0); 4];
        for k in 0..3 {
            o[k + 1] = o[k] + r[k] * Vector3::from(JOINTS[k]);
        }
        for (_, s, l) in MARKERS {
            let p = o[s] + r[s] * Vector3::from(l);
            xyz.push([p.x, p.y, p.z]);
        }
    }
    Trial::from_raw_metres_trial(labels, frames, xyz)
}

trait FromRaw {
    fn from_raw_metres_trial(labels: Vec<String>, frames: usize, xyz: Vec<[f64; 3]>) -> Trial;
}
impl FromRaw for Trial {
    fn from_raw_metres_trial(labels: Vec<String>, frames: usize, xyz: Vec<[f64; 3]>) -> Trial {
        Trial::from_markers(
            Markers::from_raw_metres(labels, frames, xyz).unwrap(),
            200.0,
        )
    }
}

fn rate(frames: usize, secs: f64) -> String {
    format!("{:>12.0}", frames as f64 / secs)
}

fn main() {
    let big = std::env::var("LINKFIT_BENCH_10M").is_ok_and(|v| v == "1");
    let mut sizes = vec![1_000usize, 10_000, 100_000, 1_000_000];
    if big {
        sizes.push(10_000_000);
    }
    let model = builtin::paper_right_leg();
    println!("frames/s, single thread unless marked 'par' (rayon over segments/joints)");
    println!(
        "{:>10} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12} {:>12}",
        "frames",
        "step1",
        "step2",
        "chain",
        "1+2+chain",
        "vmarkers",
        "fit",
        "fit par",
        "fit cluster"
    );
    for &n in &sizes {
        let trial = synthesise(n);
        let serial = FitOptions {
            parallel: false,
            vmarkers: false,
            ..FitOptions::default()
        };
        // Repeat small sizes so that each measurement lasts long enough.
        let reps = (2_000_000 / n).clamp(1, 200);
        let mut best = [f64::INFINITY; 4];
        let mut last = None;
        for _ in 0..reps {
            let t0 = Instant::now();
            let tent = tentative_frames(&trial, &model, &serial).expect("step 1");
            let t1 = Instant::now();
            let (sol, _) = joint_geometry(&trial, &model, &tent, &serial).expect("step 2");
            let t2 = Instant::now();
            let joints = ChainJoint::of_model(&model, &sol);
            let mut links = tent.segments;
            link_poses_in_place(&mut links, &joints);
            let centres: Vec<_> = joints
                .iter()
                .map(|j| joint_centres(&links[j.parent], &links[j.child], &j.r_parent))
                .collect();
            let t3 = Instant::now();
            std::hint::black_box(&centres);
            let d = [
                (t1 - t0).as_secs_f64(),
                (t2 - t1).as_secs_f64(),
                (t3 - t2).as_secs_f64(),
                (t3 - t0).as_secs_f64(),
            ];
            for k in 0..4 {
                best[k] = best[k].min(d[k]);
            }
            last = Some(links);
            drop(centres);
        }
        drop(last);
        let time = |opts: &FitOptions, reps: usize| {
            let mut b = f64::INFINITY;
            for _ in 0..reps {
                let t = Instant::now();
                let f = fit(&trial, &model, opts).expect("fit");
                b = b.min(t.elapsed().as_secs_f64());
                std::hint::black_box(&f);
            }
            b
        };
        let reps_fit = reps.min(20);
        let full_serial = FitOptions {
            parallel: false,
            vmarkers: !big || n < 10_000_000,
            ..FitOptions::default()
        };
        let fit_s = time(&full_serial, reps_fit);
        let fit_p = time(
            &FitOptions {
                parallel: true,
                ..full_serial.clone()
            },
            reps_fit,
        );
        let fit_c = time(
            &FitOptions {
                frames: Some(FrameChoice::Cluster),
                ..full_serial.clone()
            },
            reps_fit.min(3),
        );
        // v-markers alone, from a finished fit's links.
        let vm = if full_serial.vmarkers {
            let f = fit(&trial, &model, &serial).expect("fit");
            let t = Instant::now();
            let v = compute_vmarkers(&trial, &model, &f.segments, false);
            let d = t.elapsed().as_secs_f64();
            std::hint::black_box(&v);
            rate(n, d)
        } else {
            format!("{:>12}", "-")
        };
        println!(
            "{:>10} {} {} {} {} {} {} {} {}",
            n,
            rate(n, best[0]),
            rate(n, best[1]),
            rate(n, best[2]),
            rate(n, best[3]),
            vm,
            rate(n, fit_s),
            rate(n, fit_p),
            rate(n, fit_c)
        );
    }
}
