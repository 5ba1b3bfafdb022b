//! Batch throughput: trials per second of `linkfit::batch::fit_batch` on the whole C3D corpus
//! under `../shared/data` (skipped when absent), on 1 and on 2 worker threads.
//!
//! Every C3D file of the corpus goes through the batch as `linkfit fit` would send it: read,
//! relabel, fit with the built-in `paper-right-leg` (its names and the IOR names of the
//! Qualisys sample are recognised without a map), write the output folder. A file whose labels
//! do not include the model's markers is read but not fitted (it fails with "needs markers
//! absent from the trial", as it would on the command line); a file the reader refuses counts
//! as unreadable. All of them count as trials processed: this is the speed at which an archive
//! is worked through, and the fitted ones are reported separately. Each configuration runs
//! twice (the first warms the page cache) and the faster run is reported.
//!
//! A second part fits every corpus file that one of the project's models fits where its markers
//! exist: for each file, the first of [`CANDIDATES`] (a model and its label map) whose markers are
//! all present is chosen, and the matched trials are read, fitted (Steps 1–3) and written in
//! parallel, on 1 and on 2 threads — the fitting throughput of an archive.
//!
//! Run with `cargo bench --bench batch`.

#[path = "../tests/common/need.rs"]
mod need;

use std::path::{Path, PathBuf};
use std::time::Instant;

use linkfit::batch::{self, BatchOptions};
use linkfit::model::labels::LabelMap;
use linkfit::pipeline::FitRequest;
use rayon::prelude::*;

/// Models (name or file, relative to the crate) and label maps tried, in order, on every file.
const CANDIDATES: &[(&str, Option<&str>)] = &[
    (
        "paper-lower-body",
        Some("examples/maps/ior-lower-body.toml"),
    ),
    ("paper-right-leg", None),
    ("examples/models/sample26-clusters-right-leg.toml", None),
    ("examples/models/ist-lower-body.toml", None),
];

fn main() {
    let data = need::data_root();
    if !data.is_dir() {
        println!(
            "{} not found (set LINKFIT_DATA): skipping the batch benchmark",
            data.display()
        );
        return;
    }
    let all = batch::collect_inputs(&[data]).expect("corpus");
    let inputs: Vec<PathBuf> = all
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("c3d")))
        .collect();
    let bytes: u64 = inputs
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    let model = linkfit::model::load("paper-right-leg").expect("model");
    println!(
        "{} C3D files, {:.1} MB, model {}",
        inputs.len(),
        bytes as f64 / 1e6,
        model.name
    );
    let out_root = std::env::temp_dir().join(format!("linkfit-bench-batch-{}", std::process::id()));
    let mut rates = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut best: Option<(f64, batch::BatchSummary)> = None;
        for run in 0..2 {
            let out = out_root.join(format!("t{threads}-{run}"));
            let t0 = Instant::now();
            let s = pool
                .install(|| {
                    batch::fit_batch(&inputs, &model, &BatchOptions::default(), &out, |_| {})
                })
                .expect("batch");
            let dt = t0.elapsed().as_secs_f64();
            let _ = std::fs::remove_dir_all(&out);
            if best.as_ref().is_none_or(|(b, _)| dt < *b) {
                best = Some((dt, s));
            }
        }
        let (dt, s) = best.expect("two runs");
        let not_fitted = s
            .trials
            .iter()
            .filter(|t| {
                t.error
                    .as_deref()
                    .is_some_and(|e| e.contains("needs markers absent"))
            })
            .count();
        let fitted_frames: usize = s
            .trials
            .iter()
            .filter(|t| t.is_ok())
            .map(|t| t.frames)
            .sum();
        println!(
            "{threads} thread(s): {:.2} s, {:.1} trials/s; {} fitted ({} frames), {} read but not \
             fitted, {} unreadable",
            dt,
            s.trials.len() as f64 / dt,
            s.ok,
            fitted_frames,
            not_fitted,
            s.failed - not_fitted
        );
        rates.push(s.trials.len() as f64 / dt);
    }
    println!("speed-up 1 → 2 threads: {:.2}×", rates[1] / rates[0]);
    let _ = std::fs::remove_dir_all(&out_root);
    matched_fits(&inputs);
}

/// The second part (see the module documentation).
fn matched_fits(inputs: &[PathBuf]) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let models: Vec<(String, linkfit::Model, Option<LabelMap>)> = CANDIDATES
        .iter()
        .map(|(m, map)| {
            let name = if m.contains('/') {
                root.join(m).display().to_string()
            } else {
                m.to_string()
            };
            let model = linkfit::model::load(&name).expect("candidate model");
            let map = map.map(|p| LabelMap::load(&root.join(p)).expect("candidate map"));
            (name, model, map)
        })
        .collect();
    // Which model fits which file (not timed).
    let matched: Vec<(PathBuf, usize)> = inputs
        .iter()
        .filter_map(|p| {
            let trial = linkfit::io::read_trial(p).ok()?;
            models
                .iter()
                .position(|(_, model, map)| {
                    let mut t = trial.clone();
                    linkfit::model::labels::apply(&mut t, model, map.as_ref())
                        .is_ok_and(|r| r.missing.is_empty())
                })
                .map(|k| (p.clone(), k))
        })
        .collect();
    let frames: usize = matched
        .iter()
        .filter_map(|(p, _)| linkfit::io::read_trial(p).ok())
        .map(|t| t.n_frames())
        .sum();
    println!(
        "\nfiles that a model fits where its markers exist: {} of {} ({} frames)",
        matched.len(),
        inputs.len(),
        frames
    );
    for (k, (name, _, _)) in models.iter().enumerate() {
        let n = matched.iter().filter(|(_, j)| *j == k).count();
        println!(
            "  {n:>3} with {}",
            Path::new(name)
                .file_name()
                .map_or(name.as_str(), |f| f.to_str().unwrap_or(""))
        );
    }
    let out_root =
        std::env::temp_dir().join(format!("linkfit-bench-matched-{}", std::process::id()));
    let mut rates = Vec::new();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut best = f64::INFINITY;
        let mut failed = 0;
        for run in 0..2 {
            let t0 = Instant::now();
            failed = pool.install(|| {
                matched
                    .par_iter()
                    .enumerate()
                    .filter(|(i, (p, k))| {
                        let (name, model, map) = &models[*k];
                        let out = out_root.join(format!("t{threads}-{run}-{i}"));
                        let r = linkfit::io::read_trial(p)
                            .map_err(|e| e.to_string())
                            .and_then(|trial| {
                                let req = FitRequest::new(p.display().to_string(), name.clone());
                                linkfit::pipeline::run_trial(
                                    &req,
                                    model.clone(),
                                    map.as_ref(),
                                    trial,
                                    None,
                                )
                                .map_err(|e| e.to_string())
                            });
                        let ok =
                            r.is_ok_and(|f| linkfit::pipeline::write_outputs(&out, &f).is_ok());
                        !ok
                    })
                    .count()
            });
            best = best.min(t0.elapsed().as_secs_f64());
            let _ = std::fs::remove_dir_all(&out_root);
        }
        println!(
            "{threads} thread(s): {best:.2} s, {:.1} trials/s, {:.0} frames/s (read, fit with Step 3, write); {failed} failed",
            matched.len() as f64 / best,
            frames as f64 / best
        );
        rates.push(best);
    }
    println!("speed-up 1 → 2 threads: {:.2}×", rates[0] / rates[1]);
}
