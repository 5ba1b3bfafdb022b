//! Speed of the gait cycles, one core: on a fitted simulated walk of `paper-lower-body` (both
//! legs, 200 Hz, 1.1 s strides, 1 mm marker noise) of 10 s, 100 s and 1000 s (about 9, 90 and
//! 900 cycles a side), the time of
//!
//! 1. `GaitInput::from_fit` (the pelvis, the feet, 57 angle series from the kinematics);
//! 2. `gait_cycles` with the kinematic events (Zeni): direction, events, cycles, 101-point
//!    spline resampling of every variable over every cycle, means and SDs, parameters;
//! 3. writing `cycles.csv` and `cycles.json` (to memory).
//!
//! The fit itself is not timed (see the `fit` bench). `LINKFIT_CYCLES_SECONDS=n` for one size.
//! Run with `cargo bench --bench cycles`; the load average is printed, the machine being shared.

use std::time::Instant;

use linkfit::cycles::{gait_cycles, CycleOptions, GaitInput};
use linkfit::request::EventChoice;
use linkfit::simulate::walk::{simulate_walk, WalkOptions};
use linkfit::FitRequest;

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// The best of `runs` timings of `f` (s).
fn best<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let mut best = f64::INFINITY;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("one run"))
}

fn main() {
    let sizes: Vec<f64> = match std::env::var("LINKFIT_CYCLES_SECONDS") {
        Ok(s) => vec![s.parse().expect("LINKFIT_CYCLES_SECONDS: seconds")],
        Err(_) => vec![10.0, 100.0, 1000.0],
    };
    println!("load average before: {}", load_average());
    let model = linkfit::model::load("paper-lower-body").expect("built-in model");
    for secs in sizes {
        let frames = (secs * 200.0) as usize;
        let sim = simulate_walk(&WalkOptions {
            frames,
            noise_sd_m: 0.001,
            ..WalkOptions::default()
        })
        .expect("simulate");
        let mut req = FitRequest::new("", "paper-lower-body");
        req.events = EventChoice::None;
        let f =
            linkfit::pipeline::run_trial(&req, model.clone(), None, sim.trial, None).expect("fit");
        let runs = if frames > 100_000 { 2 } else { 5 };
        let (t_input, input) = best(runs, || {
            GaitInput::from_fit(&f.trial, &f.model, &f.fit, f.kinematics.as_ref(), None)
        });
        let opts = CycleOptions {
            events: EventChoice::Kinematics,
            ..CycleOptions::default()
        };
        let (t_cycles, c) = best(runs, || {
            gait_cycles(&f.trial, &input, &opts).expect("cycles")
        });
        let (t_write, bytes) = best(runs, || {
            let mut csv = Vec::new();
            linkfit::output::cycles::cycles_csv(&c, &mut csv).expect("csv");
            let js =
                serde_json::to_vec_pretty(&linkfit::output::cycles::cycles_json(&c)).expect("json");
            csv.len() + js.len()
        });
        let n_cycles = c.all_cycles().count();
        println!(
            "{secs:>6} s ({frames} frames, {n_cycles} cycles, {} variables): input {:.1} ms, \
             cycles {:.1} ms ({:.1} µs a cycle), write {:.1} ms ({:.1} MB)",
            c.variables.len(),
            t_input * 1e3,
            t_cycles * 1e3,
            t_cycles * 1e6 / n_cycles.max(1) as f64,
            t_write * 1e3,
            bytes as f64 / 1e6
        );
    }
    println!("load average after: {}", load_average());
}
