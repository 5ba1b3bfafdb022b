//! Reading speed of the C3D reader: MB/s and frames/s of `linkfit::io::c3d::read` (the whole
//! call: `std::fs::read` of a file in the page cache, then decoding) on the three largest C3D
//! files of the corpus (skipped when `../shared/data` is absent) and on files this benchmark
//! writes to a temporary folder: 60 markers × 200,000 frames in float storage, and the same
//! in integer storage. Each file is read several times; best and median are printed.
//!
//! Run with `cargo bench --bench c3d_read`.

#[path = "../tests/common/need.rs"]
mod need;

use std::path::{Path, PathBuf};
use std::time::Instant;

use linkfit::io::c3d::{self, Header, ParamData, Parameter, Parameters};
use linkfit::trial::{Markers, Trial};

fn c3d_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            c3d_files(&p, out);
        } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("c3d")) {
            out.push(p);
        }
    }
}

/// Decoding alone, from bytes already in memory.
fn bench_decode(label: &str, path: &Path, runs: usize) {
    let bytes = std::fs::read(path).unwrap();
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t0 = Instant::now();
        let t = c3d::read_bytes(&bytes, path).unwrap();
        times.push(t0.elapsed().as_secs_f64());
        std::hint::black_box(&t);
    }
    times.sort_by(f64::total_cmp);
    let mb = bytes.len() as f64 / 1e6;
    println!(
        "{label:<48} decode only (bytes in memory): best {:>7.1} MB/s, median {:>7.1} MB/s",
        mb / times[0],
        mb / times[times.len() / 2]
    );
}

fn bench(label: &str, path: &Path, runs: usize) {
    let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0) as f64;
    let mut times = Vec::with_capacity(runs);
    let mut frames = 0;
    for _ in 0..runs {
        let t0 = Instant::now();
        let t = match c3d::read(path) {
            Ok(t) => t,
            Err(e) => {
                println!("{label}: {e}");
                return;
            }
        };
        times.push(t0.elapsed().as_secs_f64());
        frames = t.n_frames();
        std::hint::black_box(&t);
    }
    times.sort_by(f64::total_cmp);
    let best = times[0];
    let median = times[times.len() / 2];
    println!(
        "{label:<48} {:>8.1} MB {:>8} frames | best {:>7.1} MB/s {:>10.0} frames/s | median {:>7.1} MB/s {:>10.0} frames/s",
        bytes / 1e6,
        frames,
        bytes / best / 1e6,
        frames as f64 / best,
        bytes / median / 1e6,
        frames as f64 / median,
    );
}

/// 60 markers × `n_frames` frames of smooth motion with a few gaps.
fn synthetic(n_frames: usize) -> Trial {
    let n = 60;
    let labels = (0..n).map(|i| format!("M{i:02}")).collect();
    let mut xyz = Vec::with_capacity(n * n_frames);
    for f in 0..n_frames {
        let t = f as f64 / 200.0;
        for m in 0..n {
            if (f + 13 * m) % 97 == 0 {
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

/// The same trial as an Intel integer-storage file (scale 0.1 mm).
fn write_integer(path: &Path, t: &Trial) {
    let n = t.markers.n_markers();
    let frames = t.n_frames();
    let scale = 0.1f32;
    let mut ps = Parameters::default();
    let g = ps.group_mut("POINT");
    g.set(Parameter::int("USED", n as i16));
    g.set(Parameter::float("FRAMES", frames as f32));
    g.set(Parameter::float("SCALE", scale));
    g.set(Parameter::float("RATE", t.point_rate_hz as f32));
    g.set(Parameter::strings("LABELS", t.markers.labels()));
    g.set(Parameter::string("UNITS", "mm"));
    g.set(Parameter::new(
        "DATA_START",
        vec![],
        ParamData::Int(vec![0]),
    ));
    let blocks = ps.to_intel_bytes().unwrap().len() / 512;
    let data_block = 2 + blocks;
    ps.group_mut("POINT")
        .set(Parameter::int("DATA_START", data_block as i16));
    let header = Header {
        parameter_block: 2,
        points: n as u16,
        analog_values_per_frame: 0,
        first_frame: 1,
        last_frame: 65535,
        max_gap: 0,
        scale,
        data_start_block: data_block as u16,
        analog_samples_per_frame: 0,
        rate: t.point_rate_hz as f32,
        events: Vec::new(),
    };
    let mut out = header.to_intel_bytes().to_vec();
    out.extend(ps.to_intel_bytes().unwrap());
    out.reserve(frames * n * 8);
    for p in t.markers.raw_metres() {
        if p[0].is_nan() {
            out.extend([0, 0, 0, 0, 0, 0, 0xff, 0xff]);
        } else {
            for v in p {
                out.extend(((v * 1000.0 / scale as f64).round() as i16).to_le_bytes());
            }
            out.extend(0x0102u16.to_le_bytes());
        }
    }
    std::fs::write(path, out).unwrap();
}

fn main() {
    let data = need::data_root();
    if data.is_dir() {
        let mut files = Vec::new();
        c3d_files(&data, &mut files);
        files
            .sort_by_key(|p| std::cmp::Reverse(std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)));
        for p in files.iter().take(3) {
            let name = p.strip_prefix(&data).unwrap_or(p).display().to_string();
            bench(&name, p, 30);
        }
    } else {
        println!(
            "skipping the corpus files: {} is absent (set LINKFIT_DATA)",
            data.display()
        );
    }

    let dir = std::env::temp_dir().join(format!("linkfit-c3d-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let t = synthetic(200_000);
    let float_path = dir.join("float_60x200000.c3d");
    c3d::write(&float_path, &t).unwrap();
    bench(
        "synthetic float, 60 markers x 200,000 frames",
        &float_path,
        7,
    );
    bench_decode("synthetic float", &float_path, 7);
    let int_path = dir.join("int_60x200000.c3d");
    write_integer(&int_path, &t);
    bench(
        "synthetic integer, 60 markers x 200,000 frames",
        &int_path,
        7,
    );
    bench_decode("synthetic integer", &int_path, 7);
    // The files must read back as written.
    let back = c3d::read(&int_path).unwrap();
    assert_eq!(back.n_frames(), 200_000);
    assert_eq!(back.markers.valid_frames(0), t.markers.valid_frames(0));
    std::fs::remove_dir_all(&dir).unwrap();
}
