//! Times the fit of one trial by the library, for comparison with the Python bindings
//! (`python/bench/overhead.py` runs it beside `linkfit.fit`):
//!
//!     cargo run --release --example fit_time -- TRIAL [MODEL] [REPS] [--frames cluster]
//!
//! Prints the median and the fastest of REPS runs (default 7) of (1) `pipeline::run`, from the
//! file (read, fit, Step 3, as `linkfit.fit(path)`), and (2) `pipeline::run_trial` on a trial
//! already in memory, cloned for each run (as `linkfit.fit(trial)`, which copies the points
//! into the trial it conditions), in seconds.

use std::time::Instant;

use linkfit::estimate::FrameChoice;
use linkfit::pipeline::{self, FitRequest};

fn stats(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    (t[t.len() / 2], t[0])
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cluster = args.iter().any(|a| a == "cluster");
    let pos: Vec<&String> = args
        .iter()
        .filter(|a| !a.starts_with("--") && *a != "cluster")
        .collect();
    let trial = pos
        .first()
        .ok_or("usage: fit_time TRIAL [MODEL] [REPS] [--frames cluster]")?;
    let model = pos.get(1).map_or("paper-right-leg", |s| s.as_str());
    let reps: usize = pos.get(2).map_or(Ok(7), |s| s.parse())?;
    let req = FitRequest {
        frames: cluster.then_some(FrameChoice::Cluster),
        ..FitRequest::new(trial.as_str(), model)
    };
    let mut from_file = Vec::new();
    let mut frames = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let f = pipeline::run(&req)?;
        from_file.push(t.elapsed().as_secs_f64());
        frames = f.fit.n_frames;
    }
    let rec = pipeline::read_recording(std::path::Path::new(trial.as_str()))?;
    let m = linkfit::model::load(model)?;
    let mut in_memory = Vec::new();
    for _ in 0..reps {
        let t = Instant::now();
        let trial = rec.trial.clone();
        let f = pipeline::run_trial_with(&req, m.clone(), None, trial, None, rec.c3d.as_ref())?;
        in_memory.push(t.elapsed().as_secs_f64());
        assert_eq!(f.fit.n_frames, frames);
    }
    let (a, a0) = stats(from_file);
    let (b, b0) = stats(in_memory);
    println!("frames {frames}");
    println!("from_file median {a:.6} min {a0:.6}");
    println!("in_memory median {b:.6} min {b0:.6}");
    Ok(())
}
