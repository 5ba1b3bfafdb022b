//! Long trials read whole. A C3D's POINT:FRAMES has 16 bits, so a trial of more than 65535
//! frames states its count elsewhere: Vicon in TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (two
//! 16-bit words each), C3Dserver in POINT:LONG_FRAMES. The files here are built byte by byte
//! by this test (its own header and parameter encoder, not linkfit's writer), the way those
//! programs write them, with known values in every frame: linkfit reads all 200,000 frames,
//! equal to the values written, and so does py-c3d (the `c3d` package on PyPI, run by
//! `LINKFIT_PYTHON` when it imports it; the test says so and skips that part without it, and
//! fails under `LINKFIT_REQUIRE_ALL=1`). Disagreeing counts are read as the data section allows, with a
//! warning naming both numbers (in `inspect`, `fit` and `summary.json`); linkfit's own writer
//! stores a long trial so that py-c3d reads it whole too.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

const FRAMES: usize = 200_000;
const RATE: f32 = 200.0;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-long-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

// ---------------------------------------------------------------------------------------------
// A C3D encoder of its own (Intel byte order), as Vicon Nexus and C3Dserver lay files out.

/// A parameter's values as stored.
#[derive(Clone)]
enum Value {
    Int(Vec<i16>),
    Float(Vec<f32>),
    /// Strings of one length (the first dimension).
    Text(Vec<String>, usize),
}

#[derive(Clone)]
struct Param {
    name: &'static str,
    value: Value,
}

fn int(name: &'static str, v: i16) -> Param {
    Param {
        name,
        value: Value::Int(vec![v]),
    }
}

fn float(name: &'static str, v: f32) -> Param {
    Param {
        name,
        value: Value::Float(vec![v]),
    }
}

/// A 32-bit number as two 16-bit words, low first (as Vicon stores frame numbers).
fn words(v: u32) -> Param {
    Param {
        name: "",
        value: Value::Int(vec![(v & 0xffff) as u16 as i16, (v >> 16) as u16 as i16]),
    }
}

/// The bytes of one parameter record of group `id`; `last` ends the section.
fn param_record(id: u8, p: &Param, last: bool) -> Vec<u8> {
    let (kind, dims, data): (i8, Vec<u8>, Vec<u8>) = match &p.value {
        Value::Int(v) if v.len() == 1 => (2, vec![], v[0].to_le_bytes().to_vec()),
        Value::Int(v) => (
            2,
            vec![v.len() as u8],
            v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        ),
        Value::Float(v) if v.len() == 1 => (4, vec![], v[0].to_le_bytes().to_vec()),
        Value::Float(v) => (
            4,
            vec![v.len() as u8],
            v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        ),
        Value::Text(v, len) => {
            let mut d = Vec::new();
            for s in v {
                let mut b = s.as_bytes().to_vec();
                b.resize(*len, b' ');
                d.extend(b);
            }
            (-1, vec![*len as u8, v.len() as u8], d)
        }
    };
    let mut r = vec![p.name.len() as u8, id];
    r.extend(p.name.as_bytes());
    // From the offset word to the next record: offset, type, dimension count, dimensions,
    // data, description length (no description).
    let next = 2 + 1 + 1 + dims.len() + data.len() + 1;
    r.extend((if last { 0 } else { next as u16 }).to_le_bytes());
    r.push(kind as u8);
    r.push(dims.len() as u8);
    r.extend(dims);
    r.extend(data);
    r.push(0);
    r
}

fn group_record(id: u8, name: &str) -> Vec<u8> {
    let mut r = vec![name.len() as u8, (-(id as i8)) as u8];
    r.extend(name.as_bytes());
    r.extend(3u16.to_le_bytes()); // offset, description length 0
    r.push(0);
    r
}

/// How the points of a frame are stored.
#[derive(Clone, Copy, PartialEq)]
enum Storage {
    /// 32-bit floats, millimetres (POINT:SCALE −0.1).
    Float,
    /// 16-bit integers of 0.1 mm (POINT:SCALE 0.1).
    Int,
}

/// Marker `m` in frame `f` in stored units (mm for floats, 0.1 mm for integers), or `None`
/// where it is missing: every value differs from frame to frame, so a shifted or cut frame
/// cannot pass.
fn stored(f: usize, m: usize, storage: Storage) -> Option<[f32; 3]> {
    if m == 1 && f % 1000 == 999 {
        return None;
    }
    match storage {
        // Exact in f32: integers and quarters below 2^24.
        Storage::Float => Some(match m {
            0 => [f as f32, -(f as f32) / 4.0, 7.25],
            _ => [(f % 977) as f32, 1000.0 + (f % 13) as f32, -0.5],
        }),
        Storage::Int => Some(match m {
            0 => [(f % 30_000) as f32, -((f % 20_000) as f32), 72.0],
            _ => [(f % 977) as f32, (10_000 + f % 13) as f32, -5.0],
        }),
    }
}

/// A two-marker C3D of `data_frames` frames whose parameters are `point` (beyond USED, SCALE,
/// RATE, DATA_START, LABELS, UNITS) and the groups in `extra`. The header's frame range is
/// 1..`header_last`.
fn c3d_bytes(
    storage: Storage,
    data_frames: usize,
    header_last: u16,
    point: Vec<Param>,
    extra: Vec<(&str, Vec<Param>)>,
) -> Vec<u8> {
    let scale: f32 = match storage {
        Storage::Float => -0.1,
        Storage::Int => 0.1,
    };
    let build = |data_block: u16| {
        let mut groups: Vec<(u8, &str, Vec<Param>)> = Vec::new();
        let mut p = vec![
            int("USED", 2),
            float("SCALE", scale),
            float("RATE", RATE),
            int("DATA_START", data_block as i16),
            Param {
                name: "UNITS",
                value: Value::Text(vec!["mm".into()], 2),
            },
            Param {
                name: "LABELS",
                value: Value::Text(vec!["LASI".into(), "RASI".into()], 4),
            },
        ];
        p.extend(point.iter().cloned());
        groups.push((1, "POINT", p));
        groups.push((2, "ANALOG", vec![int("USED", 0), float("RATE", 0.0)]));
        for (k, (name, ps)) in extra.iter().enumerate() {
            groups.push((3 + k as u8, name, ps.clone()));
        }
        let mut section = Vec::new();
        for (id, name, _) in &groups {
            section.extend(group_record(*id, name));
        }
        let n_params: usize = groups.iter().map(|g| g.2.len()).sum();
        let mut i = 0;
        for (id, _, ps) in &groups {
            for q in ps {
                i += 1;
                section.extend(param_record(*id, q, i == n_params));
            }
        }
        section
    };
    // The section's size decides where the data start: build it once to know.
    let blocks = (4 + build(0).len()).div_ceil(512);
    let data_block = 2 + blocks as u16;
    let section = build(data_block);

    let mut out = vec![0u8; 512];
    out[0] = 2;
    out[1] = 0x50;
    let word = |out: &mut Vec<u8>, w: usize, v: u16| {
        out[2 * (w - 1)..2 * w].copy_from_slice(&v.to_le_bytes());
    };
    word(&mut out, 2, 2); // points
    word(&mut out, 3, 0); // analog values per frame
    word(&mut out, 4, 1); // first frame
    word(&mut out, 5, header_last);
    word(&mut out, 6, 10); // max interpolation gap
    out[12..16].copy_from_slice(&scale.to_le_bytes());
    word(&mut out, 9, data_block);
    word(&mut out, 10, 0); // analog samples per frame
    out[20..24].copy_from_slice(&RATE.to_le_bytes());
    let mut params = vec![1, 0x50, blocks as u8, 84];
    params.extend(section);
    params.resize(blocks * 512, 0);
    out.extend(params);
    for f in 0..data_frames {
        for m in 0..2 {
            match (stored(f, m, storage), storage) {
                (Some(p), Storage::Float) => {
                    for v in p {
                        out.extend(v.to_le_bytes());
                    }
                    out.extend(0.25f32.to_le_bytes()); // residual, cameras 0
                }
                (None, Storage::Float) => {
                    out.extend([0u8; 12]);
                    out.extend((-1.0f32).to_le_bytes());
                }
                (Some(p), Storage::Int) => {
                    for v in p {
                        out.extend((v as i16).to_le_bytes());
                    }
                    out.extend([3u8, 0x0f]); // residual 3, cameras 0-3
                }
                (None, Storage::Int) => {
                    out.extend([0u8; 6]);
                    out.extend((-1i16).to_le_bytes());
                }
            }
        }
    }
    out.resize(out.len().div_ceil(512) * 512, 0);
    out
}

/// As Vicon Nexus writes a long trial: POINT:FRAMES 65535 and the frame range, 1 to
/// `last`, in TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD.
fn vicon(data_frames: usize, last: u32) -> Vec<u8> {
    let mut start = words(1);
    start.name = "ACTUAL_START_FIELD";
    let mut end = words(last);
    end.name = "ACTUAL_END_FIELD";
    c3d_bytes(
        Storage::Float,
        data_frames,
        65535,
        vec![int("FRAMES", -1)],
        vec![("TRIAL", vec![start, end])],
    )
}

/// As C3Dserver writes a long trial: POINT:FRAMES 65535 and the count in POINT:LONG_FRAMES (a
/// float); integer storage.
fn c3dserver(data_frames: usize, count: f32) -> Vec<u8> {
    c3d_bytes(
        Storage::Int,
        data_frames,
        65535,
        vec![int("FRAMES", -1), float("LONG_FRAMES", count)],
        vec![],
    )
}

/// Every frame of `trial` equals the values `stored` gives (in metres).
fn assert_values(trial: &linkfit::Trial, storage: Storage, what: &str) {
    // The file's unit: mm, or POINT:SCALE (0.1 as a 32-bit float) mm.
    let unit_m = match storage {
        Storage::Float => 1e-3,
        Storage::Int => f64::from(0.1f32) * 1e-3,
    };
    for f in 0..trial.n_frames() {
        for m in 0..2 {
            let got = trial.markers.get(f, m);
            match (stored(f, m, storage), got) {
                (None, None) => {}
                (Some(p), Some(q)) => {
                    for i in 0..3 {
                        let want = f64::from(p[i]) * unit_m;
                        assert!(
                            (q[i] - want).abs() <= 1e-12 * want.abs().max(1e-3),
                            "{what}: frame {f} marker {m}: {q:?} vs {p:?} × {unit_m} m"
                        );
                    }
                }
                (p, q) => panic!("{what}: frame {f} marker {m}: wrote {p:?}, read {q:?}"),
            }
        }
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

// ---------------------------------------------------------------------------------------------
// py-c3d, the independent reader.

/// What py-c3d reads in `path`: its frame count, the frames it yields, and how many samples
/// differ from the values written (its own copy of `stored`, in the file's stored units).
fn py_c3d(python: &Path, path: &Path, storage: Storage) -> serde_json::Value {
    let script = r#"
import json, sys, warnings
import c3d
warnings.simplefilter("ignore")
path, storage = sys.argv[1], sys.argv[2]

def stored(f, m):
    if m == 1 and f % 1000 == 999:
        return None
    if storage == "float":
        return [f, -f / 4.0, 7.25] if m == 0 else [f % 977, 1000 + f % 13, -0.5]
    return [f % 30000, -(f % 20000), 72] if m == 0 else [f % 977, 10000 + f % 13, -5]

# py-c3d scales integers by POINT:SCALE: compare in millimetres.
unit = 1.0 if storage == "float" else 0.1
with open(path, "rb") as h:
    r = c3d.Reader(h)
    count, frames, bad = r.frame_count, 0, 0
    first = last = None
    for k, (i, points, analog) in enumerate(r.read_frames()):
        for m in range(2):
            want = stored(k, m)
            missing = points[m, 3] < 0
            if want is None:
                bad += not missing
            elif missing or any(abs(points[m, a] - want[a] * unit) > 1e-3 for a in range(3)):
                bad += 1
        if first is None:
            first = i
        last = i
        frames += 1
print(json.dumps({"frame_count": count, "frames": frames, "first": first, "last": last,
                  "mismatches": bad}))
"#;
    let kind = match storage {
        Storage::Float => "float",
        Storage::Int => "int",
    };
    let out = Command::new(python)
        .arg("-c")
        .arg(script)
        .arg(path)
        .arg(kind)
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "py-c3d on {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn assert_py_c3d_reads_all(path: &Path, storage: Storage) {
    let Some(python) = common::need::python_with("c3d", "c3d", Some("the py-c3d check")) else {
        return;
    };
    let v = py_c3d(&python, path, storage);
    assert_eq!(
        v["frame_count"],
        FRAMES,
        "py-c3d on {}: {v}",
        path.display()
    );
    assert_eq!(v["frames"], FRAMES, "py-c3d on {}: {v}", path.display());
    assert_eq!(v["mismatches"], 0, "py-c3d on {}: {v}", path.display());
    assert_eq!(v["first"], 1, "{v}");
    assert_eq!(v["last"], FRAMES, "{v}");
}

// ---------------------------------------------------------------------------------------------

#[test]
fn a_vicon_long_trial_reads_whole() {
    let dir = temp_dir("vicon");
    let path = write(&dir, "vicon.c3d", &vicon(FRAMES, FRAMES as u32));
    let rec = linkfit::io::c3d::read_recording(&path).unwrap();
    assert_eq!(rec.trial.n_frames(), FRAMES);
    assert_eq!(rec.trial.first_frame, 1);
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    assert_values(&rec.trial, Storage::Float, "Vicon");
    assert_py_c3d_reads_all(&path, Storage::Float);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_c3dserver_long_trial_reads_whole() {
    let dir = temp_dir("c3dserver");
    let path = write(&dir, "c3dserver.c3d", &c3dserver(FRAMES, FRAMES as f32));
    let rec = linkfit::io::c3d::read_recording(&path).unwrap();
    assert_eq!(rec.trial.n_frames(), FRAMES);
    assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
    assert_values(&rec.trial, Storage::Int, "C3Dserver");
    assert_py_c3d_reads_all(&path, Storage::Int);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn counts_the_data_contradict_are_warnings_naming_both_numbers() {
    let dir = temp_dir("disagree");
    // TRIAL says 200,000 frames, the data section holds 150,000.
    let cut = linkfit::io::c3d::read_bytes_recording(&vicon(150_000, FRAMES as u32), &dir).unwrap();
    assert_eq!(cut.trial.n_frames(), 150_000);
    assert_values(&cut.trial, Storage::Float, "cut");
    assert_eq!(cut.warnings.len(), 1, "{:?}", cut.warnings);
    assert!(
        cut.warnings[0].contains("TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD (frames 1 to 200000)")
            && cut.warnings[0].contains("200000 frames")
            && cut.warnings[0].contains("150000 complete frames"),
        "{}",
        cut.warnings[0]
    );
    // LONG_FRAMES and the TRIAL range disagree; the data hold the TRIAL range's count.
    let mut start = words(1);
    start.name = "ACTUAL_START_FIELD";
    let mut end = words(FRAMES as u32);
    end.name = "ACTUAL_END_FIELD";
    let both = c3d_bytes(
        Storage::Float,
        FRAMES,
        65535,
        vec![int("FRAMES", -1), float("LONG_FRAMES", 199_000.0)],
        vec![("TRIAL", vec![start, end])],
    );
    let r = linkfit::io::c3d::read_bytes_recording(&both, &dir).unwrap();
    assert_eq!(r.trial.n_frames(), FRAMES);
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(
        r.warnings[0].contains("POINT:LONG_FRAMES says 199000 frames")
            && r.warnings[0].contains("200000"),
        "{}",
        r.warnings[0]
    );
    // POINT:FRAMES at 65535 and nothing else, over 70,000 frames of data.
    let bare = c3d_bytes(
        Storage::Float,
        70_000,
        65535,
        vec![int("FRAMES", -1)],
        vec![],
    );
    let r = linkfit::io::c3d::read_bytes_recording(&bare, &dir).unwrap();
    assert_eq!(r.trial.n_frames(), 65535);
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(
        r.warnings[0].contains("POINT:FRAMES is 65535") && r.warnings[0].contains("70000"),
        "{}",
        r.warnings[0]
    );
    // A float POINT:FRAMES (linkfit's writer did so) is a count like the others.
    let f = c3d_bytes(
        Storage::Float,
        70_000,
        65535,
        vec![float("FRAMES", 70_000.0)],
        vec![],
    );
    let r = linkfit::io::c3d::read_bytes_recording(&f, &dir).unwrap();
    assert_eq!((r.trial.n_frames(), r.warnings.len()), (70_000, 0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn inspect_shows_the_count_and_the_warnings() {
    let dir = temp_dir("inspect");
    let whole = write(&dir, "whole.c3d", &vicon(FRAMES, FRAMES as u32));
    let cut = write(&dir, "cut.c3d", &vicon(150_000, FRAMES as u32));
    let run = |p: &Path, json: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_linkfit"));
        c.arg("inspect").arg(p);
        if json {
            c.arg("--json");
        }
        let out = c.output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out
    };
    let v: serde_json::Value = serde_json::from_slice(&run(&whole, true).stdout).unwrap();
    assert_eq!(v["frames"], FRAMES);
    assert_eq!(v["markers"][0]["valid_frames"], FRAMES);
    assert_eq!(v["markers"][1]["valid_frames"], FRAMES - FRAMES / 1000);
    assert_eq!(v["warnings"].as_array().unwrap().len(), 0);
    let v: serde_json::Value = serde_json::from_slice(&run(&cut, true).stdout).unwrap();
    assert_eq!(v["frames"], 150_000);
    let w = v["warnings"][0].as_str().unwrap();
    assert!(w.contains("200000") && w.contains("150000"), "{w}");
    let text = run(&cut, false);
    let stderr = String::from_utf8_lossy(&text.stderr);
    assert!(
        stderr.starts_with("warning: ") && stderr.contains("150000 complete frames"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fit_and_its_summary_carry_the_warning() {
    let dir = temp_dir("fit");
    let walk = dir.join("walk.c3d");
    let out = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(["simulate", "--frames", "600", "--out"])
        .arg(&walk)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Cut the data section to 500 of its 600 frames (float storage, 16 bytes a point; the
    // header's word 9 is the data section's first block).
    let bytes = std::fs::read(&walk).unwrap();
    let n_points = u16::from_le_bytes([bytes[2], bytes[3]]) as usize;
    let frame_bytes = 16 * n_points;
    let data_start = (u16::from_le_bytes([bytes[16], bytes[17]]) as usize - 1) * 512;
    let cut = dir.join("cut.c3d");
    std::fs::write(&cut, &bytes[..data_start + 500 * frame_bytes]).unwrap();
    let fit_dir = dir.join("fit");
    let out = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .arg("fit")
        .arg(&cut)
        .args(["--model", "paper-right-leg", "-q", "--out"])
        .arg(&fit_dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("POINT:FRAMES says 600 frames")
            && stderr.contains("only 500 complete frames"),
        "{stderr}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fit_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["frames"], 500);
    let w = summary["warnings"][0].as_str().unwrap();
    assert!(w.contains("600") && w.contains("500"), "{w}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn linkfits_writer_stores_a_long_trial_for_every_reader() {
    let dir = temp_dir("writer");
    let src = write(&dir, "vicon.c3d", &vicon(FRAMES, FRAMES as u32));
    let trial = linkfit::io::read_trial(&src).unwrap();
    let out = dir.join("written.c3d");
    linkfit::io::write_trial(&out, &trial).unwrap();
    let (back, params) = linkfit::io::c3d::read_with_parameters(&out).unwrap();
    assert_eq!(back.n_frames(), FRAMES);
    assert_values(&back, Storage::Float, "written");
    // The three places a reader may look.
    assert_eq!(params.get_count("POINT", "FRAMES"), Some(65535));
    assert_eq!(
        params.get_float("POINT", "LONG_FRAMES"),
        Some(FRAMES as f64)
    );
    assert_eq!(
        params.get_ints("TRIAL", "ACTUAL_END_FIELD"),
        Some(vec![(FRAMES & 0xffff) as i32, (FRAMES >> 16) as i32])
    );
    assert_eq!(
        params.get_ints("TRIAL", "ACTUAL_START_FIELD"),
        Some(vec![1, 0])
    );
    assert_py_c3d_reads_all(&out, Storage::Float);
    let _ = std::fs::remove_dir_all(&dir);
}
