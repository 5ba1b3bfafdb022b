//! End-to-end speed of `linkfit fit` as the library runs it: read a C3D, relabel, condition
//! (gap detection only, as `linkfit fit` without options), fit, write the output folder
//! (summary.json, poses.csv, angles.csv, joint_centres.trc, vmarkers.trc; every file fsynced
//! and renamed into place).
//!
//! The trial is simulated by the bench itself (`paper-right-leg`, 300 Hz, 1 cm skin artefact,
//! 1 mm noise, `truth_per_frame = false`) and written as C3D into a temporary folder. Sizes:
//! 1k, 10k, 100k and 1M frames (`LINKFIT_E2E_FRAMES=n` for one size); each size is run three
//! times and the fastest run is printed. `RAYON_NUM_THREADS=1` runs everything on one core.
//! Run with `cargo bench --bench e2e`. The load average is printed, the machine being shared.

use std::time::Instant;

use linkfit::condition::{condition, ConditionOptions};
use linkfit::estimate::{fit, FitOptions};
use linkfit::model::{builtin, labels};
use linkfit::simulate::{simulate, SimOptions};

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn dir_bytes(dir: &std::path::Path) -> u64 {
    std::fs::read_dir(dir)
        .map(|d| {
            d.flatten()
                .filter_map(|e| e.metadata().ok())
                .map(|m| m.len())
                .sum()
        })
        .unwrap_or(0)
}

fn main() {
    let sizes: Vec<usize> = match std::env::var("LINKFIT_E2E_FRAMES") {
        Ok(v) => vec![v.parse().expect("LINKFIT_E2E_FRAMES: a number of frames")],
        Err(_) => vec![1_000, 10_000, 100_000, 1_000_000],
    };
    let tmp = std::env::temp_dir().join(format!("linkfit-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("temp dir");
    let model = builtin::paper_right_leg();
    println!(
        "load average before: {} ({} rayon threads)",
        load_average(),
        rayon::current_num_threads()
    );
    println!(
        "{:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>12} {:>10}",
        "frames",
        "read s",
        "relabel",
        "cond s",
        "fit s",
        "write s",
        "total s",
        "frames/s",
        "out MB"
    );
    for &n in &sizes {
        let sim = simulate(&SimOptions {
            frames: n,
            artefact_m: 0.01,
            noise_sd_m: 0.001,
            truth_per_frame: false,
            ..SimOptions::default()
        })
        .expect("simulate");
        let c3d = tmp.join(format!("sim-{n}.c3d"));
        linkfit::io::write_trial(&c3d, &sim.trial).expect("write C3D");
        drop(sim);
        let out = tmp.join(format!("out-{n}"));
        let s = |a: Instant, b: Instant| (b - a).as_secs_f64();
        let mut best: Option<[f64; 6]> = None;
        let mut bytes = 0;
        let mut last = None;
        for _ in 0..3 {
            let t0 = Instant::now();
            let mut trial = linkfit::io::read_trial(&c3d).expect("read");
            let t1 = Instant::now();
            labels::apply(&mut trial, &model, None).expect("labels");
            let t2 = Instant::now();
            let report = condition(&mut trial, &ConditionOptions::default()).expect("condition");
            let t3 = Instant::now();
            let f = fit(&trial, &model, &FitOptions::default()).expect("fit");
            let t4 = Instant::now();
            linkfit::output::write_fit_conditioned(&out, &f, &model, &report).expect("write");
            let t5 = Instant::now();
            let run = [
                s(t0, t1),
                s(t1, t2),
                s(t2, t3),
                s(t3, t4),
                s(t4, t5),
                s(t0, t5),
            ];
            if best.is_none_or(|b| run[5] < b[5]) {
                best = Some(run);
            }
            bytes = dir_bytes(&out);
            std::fs::remove_dir_all(&out).ok();
            drop(trial);
            last = Some(f);
        }
        let (Some(b), Some(f)) = (best, last) else {
            continue;
        };
        println!(
            "{:>9} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>12.0} {:>10.1}",
            n,
            b[0],
            b[1],
            b[2],
            b[3],
            b[4],
            b[5],
            n as f64 / b[5],
            bytes as f64 / 1e6
        );
        // Where the writing goes: each output on its own, one after the other (summary.json
        // in memory, the CSV tables into a sink, the TRC files to disk).
        std::fs::create_dir_all(&out).ok();
        let w0 = Instant::now();
        let _ = serde_json::to_vec_pretty(&linkfit::output::summary_json(&f));
        let w1 = Instant::now();
        linkfit::output::poses_csv(&f, &mut std::io::sink()).expect("poses");
        let w2 = Instant::now();
        linkfit::output::angles_csv(&f, &mut std::io::sink()).expect("angles");
        let w3 = Instant::now();
        linkfit::output::write_joint_centres_trc(&out.join("jc.trc"), &f).expect("trc");
        let w4 = Instant::now();
        linkfit::output::write_vmarkers_trc(&out.join("vm.trc"), &f).expect("trc");
        let w5 = Instant::now();
        println!(
            "{:>9} write split: summary {:.3} s, poses.csv {:.3} s, angles.csv {:.3} s, joint_centres.trc {:.3} s, vmarkers.trc {:.3} s",
            "",
            s(w0, w1),
            s(w1, w2),
            s(w2, w3),
            s(w3, w4),
            s(w4, w5)
        );
        std::fs::remove_dir_all(&out).ok();
        std::fs::remove_file(&c3d).ok();
    }
    println!("load average after: {}", load_average());
    std::fs::remove_dir_all(&tmp).ok();
}
