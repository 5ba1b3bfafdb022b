//! Speed of `linkfit inspect --json` on a 48 MB C3D file: 60 markers × 50,000 frames in float
//! storage (with gaps), written by the benchmark into a temporary folder. Timed, in MB/s of
//! the file: the C3D reader alone (`io::c3d::read`), and the whole command as the CLI runs it
//! (`io::read`, `inspect::inspect_recording`, the JSON text), best and median of 15 runs; and,
//! when the release binary has been built beside this benchmark (`cargo build --release`), the
//! command itself as a process.
//!
//! Run with `cargo bench --bench inspect`. The load average is printed, the machine being
//! shared.

use std::path::Path;
use std::time::Instant;

use linkfit::trial::{Markers, Trial};

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// 60 markers × `n_frames` frames of smooth motion with scattered and long gaps.
fn synthetic(n_frames: usize) -> Trial {
    let n = 60;
    let labels = (0..n).map(|i| format!("M{i:02}")).collect();
    let mut xyz = Vec::with_capacity(n * n_frames);
    for f in 0..n_frames {
        let t = f as f64 / 200.0;
        for m in 0..n {
            if (f + 13 * m) % 97 == 0 || (m == 5 && f % 1000 < 30) {
                xyz.push([f64::NAN; 3]);
            } else {
                let a = t + m as f64;
                xyz.push([a.sin(), a.cos(), 0.5 + 0.1 * (2.0 * a).sin()]);
            }
        }
    }
    Trial::from_markers(
        Markers::from_raw_metres(labels, n_frames, xyz).unwrap(),
        200.0,
    )
}

fn time(label: &str, mb: f64, runs: usize, mut f: impl FnMut()) {
    let mut t = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t0 = Instant::now();
        f();
        t.push(t0.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    println!(
        "{label:<44} best {:>6.1} ms {:>7.0} MB/s | median {:>6.1} ms {:>7.0} MB/s",
        t[0] * 1e3,
        mb / t[0],
        t[runs / 2] * 1e3,
        mb / t[runs / 2]
    );
}

fn main() {
    let dir = std::env::temp_dir().join(format!("linkfit-inspect-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("m60x50000.c3d");
    linkfit::io::c3d::write(&path, &synthetic(50_000)).unwrap();
    let mb = std::fs::metadata(&path).unwrap().len() as f64 / 1e6;
    println!(
        "load average before: {} ({} rayon threads); file {mb:.1} MB",
        load_average(),
        rayon::current_num_threads()
    );
    time("C3D reader alone (io::c3d::read)", mb, 15, || {
        std::hint::black_box(linkfit::io::c3d::read(&path).unwrap());
    });
    time("inspect --json in the library", mb, 15, || {
        let rec = linkfit::io::read(&path).unwrap();
        let i = linkfit::inspect::inspect_recording(&rec);
        std::hint::black_box(serde_json::to_string_pretty(&i).unwrap());
    });
    let exe = std::env::current_exe().ok();
    let bin = exe
        .as_deref()
        .and_then(Path::parent)
        .and_then(Path::parent)
        .map(|d| d.join("linkfit"))
        .filter(|b| b.is_file());
    match bin {
        Some(bin) => time("linkfit inspect --json (the process)", mb, 15, || {
            let out = std::process::Command::new(&bin)
                .arg("inspect")
                .arg(&path)
                .arg("--json")
                .output()
                .unwrap();
            assert!(out.status.success());
        }),
        None => println!(
            "(no release binary beside the benchmark: cargo build --release to time the process)"
        ),
    }
    println!("load average after: {}", load_average());
    std::fs::remove_dir_all(&dir).unwrap();
}
