//! Speed of inverse dynamics.
//!
//! 1. In memory, one core: `dynamics::inverse_dynamics` on a fitted simulated walk of
//!    `paper-right-leg` stepping on two platforms (the ground reactions already decoded), i.e.
//!    inertial parameters, differentiation of the poses, contacts, Newton–Euler, resolution,
//!    clinical moments and power; and, apart, the decoding of the platforms
//!    (`dynamics::plate_reactions`, 4 analog samples per frame). 10k, 100k and 1M frames
//!    (`LINKFIT_DYN_FRAMES=n` for one size).
//! 2. End to end (read C3D, condition, fit, Step 3, [dynamics], write the output folder) with
//!    and without `--dynamics`, on the same 100k-frame trial: the ratio of the two
//!    (`LINKFIT_DYN_E2E=0` skips it).
//!
//! Run with `cargo bench --bench dynamics`; the load average is printed, the machine being
//! shared.

use std::time::Instant;

use linkfit::dynamics::{self, plates::PlateOptions, DynamicsOptions};
use linkfit::estimate::{anatomical_kinematics, fit, AnatomyOptions, FitOptions};
use linkfit::simulate::contact::{simulate_contact, ContactOptions, PlateSpec};
use linkfit::simulate::SimOptions;

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// This process's CPU time (user + system, s) from `/proc/self/stat`, 10 ms resolution: on a
/// shared machine the wall time includes waiting for a core, the CPU time does not.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = s.rsplit(')').next().unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|x| x.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}

fn trial(n: usize) -> linkfit::Trial {
    simulate_contact(&ContactOptions {
        walk: SimOptions {
            frames: n,
            noise_sd_m: 0.0005,
            truth_per_frame: false,
            ..SimOptions::default()
        },
        plates: vec![
            PlateSpec { kind: 2, stance: 1 },
            PlateSpec { kind: 4, stance: 2 },
        ],
        ..ContactOptions::default()
    })
    .expect("simulate")
    .trial
}

fn main() {
    let sizes: Vec<usize> = match std::env::var("LINKFIT_DYN_FRAMES") {
        Ok(v) => vec![v.parse().expect("LINKFIT_DYN_FRAMES: a number of frames")],
        Err(_) => vec![10_000, 100_000, 1_000_000],
    };
    let model = linkfit::model::load("paper-right-leg").expect("model");
    println!("load average before: {}", load_average());
    println!(
        "{:>9} {:>12} {:>12} {:>16} {:>12}",
        "frames", "dynamics s", "frames/s", "frames/CPU-s", "plates fr/s"
    );
    for &n in &sizes {
        let t = trial(n);
        let f = fit(
            &t,
            &model,
            &FitOptions {
                vmarkers: false,
                ..FitOptions::default()
            },
        )
        .expect("fit");
        let k = anatomical_kinematics(&t, &model, &f, &AnatomyOptions::default()).expect("kin");
        let p0 = Instant::now();
        let reactions =
            dynamics::plate_reactions(&t, &PlateOptions::default(), &[]).expect("plates");
        let plates_s = p0.elapsed().as_secs_f64();
        let opts = DynamicsOptions {
            body_mass_kg: 75.0,
            mass_source: "bench".into(),
            ..DynamicsOptions::default()
        };
        let reps = std::env::var("LINKFIT_DYN_REPS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or((2_000_000 / n).clamp(1, 20));
        let mut best = f64::INFINITY;
        let mut cpu = 0.0;
        for _ in 0..reps {
            let r = reactions.clone();
            let c0 = cpu_seconds();
            let t0 = Instant::now();
            let d = dynamics::inverse_dynamics(&t, &model, &f, &k, r, &opts).expect("dynamics");
            best = best.min(t0.elapsed().as_secs_f64());
            cpu += cpu_seconds() - c0;
            assert_eq!(d.contacts.len(), 2);
            std::hint::black_box(d);
        }
        println!(
            "{n:>9} {best:>12.4} {:>12.0} {:>16.0} {:>12.0}",
            n as f64 / best,
            (n * reps) as f64 / cpu.max(0.01),
            n as f64 / plates_s
        );
    }
    // End to end, with and without dynamics (LINKFIT_DYN_E2E=0 skips it).
    if std::env::var("LINKFIT_DYN_E2E").is_ok_and(|v| v == "0") {
        return;
    }
    let n = 100_000;
    let tmp = std::env::temp_dir().join(format!("linkfit-dyn-bench-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("temp dir");
    let c3d = tmp.join("walk.c3d");
    linkfit::io::write_trial(&c3d, &trial(n)).expect("write");
    let mut req = linkfit::FitRequest::new(c3d.display().to_string(), "paper-right-leg");
    req.lowpass_hz = Some(10.0);
    let mut times = [f64::INFINITY; 2];
    for rep in 0..3 {
        for (k, dynamics_on) in [false, true].into_iter().enumerate() {
            req.dynamics = dynamics_on.then(|| linkfit::request::DynamicsRequest {
                mass_kg: Some(75.0),
                ..Default::default()
            });
            let out = tmp.join(format!("out-{rep}-{k}"));
            let t0 = Instant::now();
            let fitted = linkfit::pipeline::run(&req).expect("run");
            linkfit::pipeline::write_outputs(&out, &fitted).expect("write");
            times[k] = times[k].min(t0.elapsed().as_secs_f64());
            let _ = std::fs::remove_dir_all(&out);
        }
    }
    println!(
        "end to end, {n} frames (read, condition at 10 Hz, fit, Step 3, write): {:.3} s without dynamics, {:.3} s with ({:.2}x)",
        times[0],
        times[1],
        times[1] / times[0]
    );
    println!("load average after: {}", load_average());
    let _ = std::fs::remove_dir_all(&tmp);
}
