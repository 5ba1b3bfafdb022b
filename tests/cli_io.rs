//! The `linkfit inspect` and `linkfit convert` commands, run as the built binary, on TRC and
//! C3D files of the shared corpus (`../shared/data`, skipped with a message when absent) and
//! on files the tests write. Expected values come from an independent parse of the files' text
//! (TRC) or from the peer reference (`reference/c3d-peer-reference.json`, C3D).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn linkfit(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(args)
        .output()
        .expect("run linkfit");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn data_dir() -> Option<PathBuf> {
    common::need::data_dir()
}

/// A fresh temporary folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Independent view of a tab-separated TRC: header fields, labels, data rows as cells.
struct RawTrc {
    rate: f64,
    units: String,
    labels: Vec<String>,
    frames: Vec<String>,
    /// Per row, per marker: the three coordinates in the file's unit, or None.
    samples: Vec<Vec<Option<[f64; 3]>>>,
}

fn raw_trc(path: &Path) -> RawTrc {
    let text = std::fs::read_to_string(path).unwrap().replace("\r\n", "\n");
    let lines: Vec<&str> = text.lines().collect();
    let nonempty = |l: &str| -> Vec<String> {
        l.split('\t')
            .map(|c| c.trim().to_string())
            .filter(|c| !c.is_empty())
            .collect()
    };
    let names = nonempty(lines[1]);
    let values = nonempty(lines[2]);
    let get = |n: &str| values[names.iter().position(|x| x == n).unwrap()].clone();
    let labels: Vec<String> = nonempty(lines[3]).into_iter().skip(2).collect();
    let mut frames = Vec::new();
    let mut samples = Vec::new();
    for l in &lines[5..] {
        let cells: Vec<&str> = l.split('\t').collect();
        if cells[0].trim().parse::<f64>().is_err() {
            continue;
        }
        frames.push(cells[0].trim().to_string());
        let num = |i: usize| -> Option<f64> {
            let c = cells.get(i)?.trim();
            if c.is_empty() || c.eq_ignore_ascii_case("nan") {
                None
            } else {
                Some(c.parse().unwrap())
            }
        };
        samples.push(
            (0..labels.len())
                .map(|k| Some([num(2 + 3 * k)?, num(3 + 3 * k)?, num(4 + 3 * k)?]))
                .collect(),
        );
    }
    RawTrc {
        rate: get("DataRate").parse().unwrap(),
        units: get("Units"),
        labels,
        frames,
        samples,
    }
}

/// Valid frames, gap count and longest gap (interior missing runs) of a presence sequence.
fn presence_stats(present: &[bool]) -> (usize, usize, usize) {
    let valid = present.iter().filter(|&&p| p).count();
    let (mut gaps, mut longest) = (0, 0);
    let (Some(first), Some(last)) = (
        present.iter().position(|&p| p),
        present.iter().rposition(|&p| p),
    ) else {
        return (0, 0, 0);
    };
    let mut run = 0;
    for &p in &present[first..=last] {
        if p {
            if run > 0 {
                gaps += 1;
                longest = longest.max(run);
            }
            run = 0;
        } else {
            run += 1;
        }
    }
    (valid, gaps, longest)
}

fn inspect_json(path: &Path) -> Value {
    let (code, out, err) = linkfit(&["inspect", "--json", s(path)]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out}"))
}

const TRC_FILES: &[&str] = &[
    "opensim-core/OpenSim/Common/Test/dataWithBlanksForMissingMarkers.trc",
    "opensim-core/OpenSim/Common/Test/dataWithNaNsOfDifferentCases.trc",
    "opensim-core/OpenSim/Common/Test/exampleFormat.trc",
    "opensim-models/Pipelines/Gait2354_Simbody/subject01_walk1.trc",
    "opensim-models/Pipelines/Rajagopal/ExpData/motion_capture_run.trc",
    "BTKData/Input/TRCSamples/Knee.trc",
    "nimblephysics/data/grf/Subject4/MarkerData/walking1.trc",
];

#[test]
fn inspect_json_matches_the_text_of_the_file() {
    let Some(d) = data_dir() else {
        return;
    };
    for f in TRC_FILES {
        let path = d.join(f);
        let raw = raw_trc(&path);
        let v = inspect_json(&path);
        assert_eq!(v["format"], "trc", "{f}");
        assert_eq!(v["point_rate_hz"].as_f64(), Some(raw.rate), "{f}");
        assert_eq!(v["units"], raw.units.as_str(), "{f}");
        assert_eq!(v["frames"].as_u64(), Some(raw.frames.len() as u64), "{f}");
        assert_eq!(
            v["first_frame"].as_u64().map(|x| x.to_string()),
            Some(raw.frames[0].clone()),
            "{f}"
        );
        let dur = v["duration_s"].as_f64().unwrap();
        assert!(
            (dur - raw.frames.len() as f64 / raw.rate).abs() < 1e-12,
            "{f}"
        );
        assert_eq!(v["analog"], Value::Null);
        assert_eq!(v["force_platforms"].as_array().map(Vec::len), Some(0));
        assert_eq!(v["events"].as_array().map(Vec::len), Some(0));
        let markers = v["markers"].as_array().unwrap();
        assert_eq!(markers.len(), raw.labels.len(), "{f}");
        for (k, m) in markers.iter().enumerate() {
            assert_eq!(m["label"], raw.labels[k].as_str(), "{f}");
            let present: Vec<bool> = raw.samples.iter().map(|r| r[k].is_some()).collect();
            let (valid, gaps, longest) = presence_stats(&present);
            assert_eq!(m["valid_frames"].as_u64(), Some(valid as u64), "{f} {k}");
            assert_eq!(m["gaps"].as_u64(), Some(gaps as u64), "{f} {k}");
            assert_eq!(m["longest_gap"].as_u64(), Some(longest as u64), "{f} {k}");
        }
    }
}

#[test]
fn inspect_text_and_gaps_of_a_written_file() {
    let dir = temp_dir("gaps");
    let path = dir.join("gaps.trc");
    // A: frames 1-2 missing (leading: no gap), 4-6 missing (gap of 3), 8 missing (gap of 1).
    // B: never present. C: complete.
    let present_a = [
        false, false, true, false, false, false, true, false, true, true,
    ];
    let mut text = String::from(
        "PathFileType\t4\t(X/Y/Z)\tgaps.trc\n\
         DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
         50\t50\t10\t3\tmm\t50\t101\t10\n\
         Frame#\tTime\tA\t\t\tB\t\t\tC\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n\n",
    );
    for (i, &p) in present_a.iter().enumerate() {
        let a = if p { "1\t2\t3" } else { "\t\t" };
        text.push_str(&format!(
            "{}\t{}\t{a}\t\t\t\t4\t5\t6\n",
            101 + i,
            i as f64 / 50.0
        ));
    }
    std::fs::write(&path, text).unwrap();
    let v = inspect_json(&path);
    let m = &v["markers"];
    assert_eq!(v["first_frame"], 101);
    assert_eq!(
        (&m[0]["valid_frames"], &m[0]["gaps"], &m[0]["longest_gap"]),
        (&Value::from(4), &Value::from(2), &Value::from(3))
    );
    assert_eq!(
        (&m[0]["first_valid"], &m[0]["last_valid"]),
        (&Value::from(103), &Value::from(110))
    );
    assert_eq!(m[1]["valid_frames"], 0);
    assert_eq!(m[1]["first_valid"], Value::Null);
    assert_eq!(m[2]["valid_frames"], 10);
    assert_eq!(v["warnings"].as_array().map(Vec::len), Some(0));

    let (code, out, err) = linkfit(&["inspect", s(&path)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("format       TRC\n"), "{out}");
    assert!(out.contains("point rate   50 Hz\n"), "{out}");
    assert!(
        out.contains("frames       10 (numbered 101 to 110, 0.200 s)\n"),
        "{out}"
    );
    assert!(out.contains("units        mm"), "{out}");
    assert!(
        out.contains("markers      3 (1 complete, 1 never present)"),
        "{out}"
    );
    let row_a = out.lines().find(|l| l.contains(" A ")).unwrap();
    let cols: Vec<&str> = row_a.split_whitespace().collect();
    assert_eq!(
        cols,
        ["1", "A", "4", "40.0", "2", "3", "103", "110"],
        "{row_a}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_reports_header_disagreements_as_warnings() {
    let Some(d) = data_dir() else {
        return;
    };
    let f = d.join("opensim-core/Applications/IK/tests/resources/abdbonepin.trc");
    let (code, _, err) = linkfit(&["inspect", s(&f)]);
    assert_eq!(code, 0);
    assert!(
        err.contains("warning: ") && err.contains("NumFrames says 3514"),
        "{err}"
    );
    let v = inspect_json(&f);
    assert_eq!(v["frames"], 1991);
    assert!(v["warnings"][0]
        .as_str()
        .unwrap()
        .contains("NumFrames says 3514"));
}

#[test]
fn convert_trc_to_csv_in_metres() {
    let Some(d) = data_dir() else {
        return;
    };
    let dir = temp_dir("csv");
    for f in TRC_FILES {
        let input = d.join(f);
        let out = dir.join("out.csv");
        let (code, stdout, err) = linkfit(&["convert", s(&input), s(&out)]);
        assert_eq!(code, 0, "{f}: {err}");
        assert!(stdout.starts_with("wrote "), "{stdout}");
        let raw = raw_trc(&input);
        let per_metre = if raw.units == "mm" { 1000.0 } else { 1.0 };
        let csv = std::fs::read_to_string(&out).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header[..2], ["frame", "time_s"]);
        assert_eq!(header.len(), 2 + 3 * raw.labels.len(), "{f}");
        for (k, l) in raw.labels.iter().enumerate() {
            assert_eq!(header[2 + 3 * k], format!("{l}_x"), "{f}");
            assert_eq!(header[4 + 3 * k], format!("{l}_z"), "{f}");
        }
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), raw.frames.len(), "{f}");
        for (i, row) in rows.iter().enumerate() {
            let cells: Vec<&str> = row.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{f} row {i}");
            assert_eq!(cells[0], raw.frames[i], "{f} row {i}");
            let t: f64 = cells[1].parse().unwrap();
            assert!((t - i as f64 / raw.rate).abs() < 1e-9, "{f} row {i}");
            for k in 0..raw.labels.len() {
                let c = &cells[2 + 3 * k..5 + 3 * k];
                match raw.samples[i][k] {
                    None => assert_eq!(c, ["", "", ""], "{f} row {i} marker {k}"),
                    Some(p) => {
                        for a in 0..3 {
                            let got: f64 = c[a].parse().unwrap();
                            let want = p[a] / per_metre;
                            assert!(
                                (got - want).abs() <= 1e-9 * want.abs().max(1e-3),
                                "{f} row {i} marker {k}: {got} vs {want}"
                            );
                        }
                    }
                }
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn convert_trc_to_trc_round_trip() {
    let Some(d) = data_dir() else {
        return;
    };
    let dir = temp_dir("trc");
    for f in TRC_FILES {
        let input = d.join(f);
        let out = dir.join("out.trc");
        let (code, _, err) = linkfit(&["convert", s(&input), s(&out)]);
        assert_eq!(code, 0, "{f}: {err}");
        let (a, b) = (raw_trc(&input), raw_trc(&out));
        assert_eq!(
            (a.rate, &a.units, &a.labels),
            (b.rate, &b.units, &b.labels),
            "{f}"
        );
        assert_eq!(a.frames, b.frames, "{f}");
        for (ra, rb) in a.samples.iter().zip(&b.samples) {
            for (sa, sb) in ra.iter().zip(rb) {
                match (sa, sb) {
                    (None, None) => {}
                    (Some(x), Some(y)) => {
                        for c in 0..3 {
                            assert!((x[c] - y[c]).abs() <= 1e-9 * x[c].abs().max(1.0), "{f}");
                        }
                    }
                    _ => panic!("{f}: missing pattern changed"),
                }
            }
        }
        // The written file inspects the same as the original.
        let (ja, jb) = (inspect_json(&input), inspect_json(&out));
        assert_eq!(ja["markers"], jb["markers"], "{f}");
        assert_eq!(ja["first_frame"], jb["first_frame"], "{f}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn errors_are_clear_and_exit_1_or_2() {
    let dir = temp_dir("errors");
    // Missing input.
    let missing = dir.join("no-such-file.trc");
    let (code, _, err) = linkfit(&["inspect", s(&missing)]);
    assert_eq!(code, 1);
    assert!(
        err.starts_with("error: ") && err.contains("no-such-file.trc"),
        "{err}"
    );
    assert!(err.contains("no such file"), "{err}");
    let (code, _, err) = linkfit(&["convert", s(&missing), s(&dir.join("x.csv"))]);
    assert_eq!(code, 1);
    assert!(err.contains("no-such-file.trc: no such file"), "{err}");
    // A directory.
    let (code, _, err) = linkfit(&["inspect", s(&dir)]);
    assert_eq!(code, 1);
    assert!(err.contains("is a directory"), "{err}");
    // Unknown extensions, in and out.
    let txt = dir.join("notes.txt");
    std::fs::write(&txt, "hello").unwrap();
    let (code, _, err) = linkfit(&["inspect", s(&txt)]);
    assert_eq!(code, 1);
    assert!(err.contains("notes.txt: not a trial file"), "{err}");
    let trc = dir.join("a.trc");
    std::fs::write(
        &trc,
        "PathFileType\t4\t(X/Y/Z)\ta.trc\n\
         DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
         100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tM\t\t\n\t\tX1\tY1\tZ1\n\n1\t0\t1\t2\t3\n",
    )
    .unwrap();
    let (code, _, err) = linkfit(&["convert", s(&trc), s(&dir.join("out.xyz"))]);
    assert_eq!(code, 1);
    assert!(err.contains("out.xyz: unknown file type \"xyz\""), "{err}");
    assert!(!dir.join("out.xyz").exists());
    // Output = input, by the same or another spelling of the path: refused, input untouched.
    let before = std::fs::read(&trc).unwrap();
    let (code, _, err) = linkfit(&["convert", s(&trc), s(&trc)]);
    assert_eq!(code, 1);
    assert!(err.contains("the output is the input"), "{err}");
    let other_spelling = dir.join(".").join("a.trc");
    let (code, _, _) = linkfit(&["convert", s(&trc), s(&other_spelling)]);
    assert_eq!(code, 1);
    assert_eq!(std::fs::read(&trc).unwrap(), before);
    // An output that is a directory.
    let sub = dir.join("sub.csv");
    std::fs::create_dir_all(&sub).unwrap();
    let (code, _, err) = linkfit(&["convert", s(&trc), s(&sub)]);
    assert_eq!(code, 1);
    assert!(err.contains("is a directory"), "{err}");
    // CSV is not an input.
    let csv = dir.join("a.csv");
    let (code, _, _) = linkfit(&["convert", s(&trc), s(&csv)]);
    assert_eq!(code, 0);
    let (code, _, err) = linkfit(&["convert", s(&csv), s(&dir.join("b.trc"))]);
    assert_eq!(code, 1);
    assert!(err.contains("CSV is an output format"), "{err}");
    // Malformed content: exit 1 with file and line, not a panic (101).
    let bad = dir.join("bad.trc");
    std::fs::write(&bad, "PathFileType\t4\nDataRate\tUnits\n").unwrap();
    let (code, _, err) = linkfit(&["inspect", s(&bad)]);
    assert_eq!(code, 1);
    assert!(err.contains("bad.trc: line 3:"), "{err}");
    // Usage errors: exit 2.
    assert_eq!(linkfit(&[]).0, 2);
    assert_eq!(linkfit(&["inspect"]).0, 2);
    assert_eq!(linkfit(&["convert", s(&trc)]).0, 2);
    assert_eq!(linkfit(&["inspect", s(&trc), "--bogus"]).0, 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn corpus_truncated_trc_is_a_clear_error() {
    let Some(d) = data_dir() else {
        return;
    };
    let f = d.join("BTKData/Input/TRCSamples/Truncated.trc");
    let (code, out, err) = linkfit(&["inspect", "--json", s(&f)]);
    assert_eq!(code, 1);
    assert!(out.is_empty());
    assert!(
        err.contains("Truncated.trc: line 3: file ends after line 2"),
        "{err}"
    );
}

fn reference(d: &Path, key: &str) -> Value {
    let text = std::fs::read_to_string(d.join("reference/c3d-peer-reference.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    v[key].clone()
}

#[test]
fn inspect_qualisys_c3d_against_the_peer_reference() {
    let Some(d) = data_dir() else {
        return;
    };
    let r = reference(&d, "ezc3d-testFiles/Qualisys.c3d");
    let v = inspect_json(&d.join("ezc3d-testFiles/Qualisys.c3d"));
    assert_eq!(v["format"], "c3d");
    assert_eq!(v["point_rate_hz"], r["point_rate_hz"]);
    assert_eq!(v["frames"], r["frames"]);
    // ezc3d counts frames from 0; the file's header (and linkfit) from 1.
    assert_eq!(
        v["first_frame"].as_u64(),
        r["first_frame"].as_u64().map(|f| f + 1)
    );
    assert_eq!(v["units"], r["units"]);
    let labels: Vec<&Value> = v["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| &m["label"])
        .collect();
    let ref_labels: Vec<&Value> = r["labels"].as_array().unwrap().iter().collect();
    assert_eq!(labels, ref_labels);
    let valid: Vec<&Value> = v["markers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| &m["valid_frames"])
        .collect();
    let ref_valid: Vec<&Value> = r["valid_frames_per_marker"]
        .as_array()
        .unwrap()
        .iter()
        .collect();
    assert_eq!(valid, ref_valid);
    let a = &v["analog"];
    assert_eq!(a["rate_hz"], r["analog_rate_hz"]);
    assert_eq!(a["samples_per_channel"], r["analog_samples_per_channel"]);
    let chans: Vec<&Value> = a["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| &c["label"])
        .collect();
    let ref_chans: Vec<&Value> = r["analog_labels"].as_array().unwrap().iter().collect();
    assert_eq!(chans, ref_chans);
    let types: Vec<&Value> = v["force_platforms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| &p["type"])
        .collect();
    let ref_types: Vec<&Value> = r["force_platform_types"]
        .as_array()
        .unwrap()
        .iter()
        .collect();
    assert_eq!(types, ref_types);
    let mut ev: Vec<String> = v["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["label"].as_str().unwrap().to_string())
        .collect();
    let mut ref_ev: Vec<String> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap().to_string())
        .collect();
    ev.sort();
    ref_ev.sort();
    assert_eq!(ev, ref_ev);
    let (code, out, _) = linkfit(&["inspect", s(&d.join("ezc3d-testFiles/Qualisys.c3d"))]);
    assert_eq!(code, 0);
    assert!(out.contains("format       C3D\n"), "{out}");
    assert!(out.contains("platforms    2\n"), "{out}");
}

#[test]
fn convert_c3d_to_trc_to_c3d() {
    let Some(d) = data_dir() else {
        return;
    };
    let dir = temp_dir("c3d");
    let input = d.join("ezc3d-testFiles/Qualisys.c3d");
    let r = reference(&d, "ezc3d-testFiles/Qualisys.c3d");
    let trc = dir.join("q.trc");
    let back = dir.join("q.c3d");
    let (code, _, err) = linkfit(&["convert", s(&input), s(&trc)]);
    assert_eq!(code, 0, "{err}");
    // The TRC carries the reference's sampled points, in mm, at the file's frame numbers.
    let raw = raw_trc(&trc);
    assert_eq!(raw.units, "mm");
    assert_eq!(
        raw.frames[0],
        (r["first_frame"].as_u64().unwrap() + 1).to_string()
    );
    for p in r["point_samples"].as_array().unwrap() {
        let (f, k) = (
            p["frame"].as_u64().unwrap() as usize,
            p["marker"].as_u64().unwrap() as usize,
        );
        let got = raw.samples[f][k].unwrap();
        for a in 0..3 {
            let want = p["xyz"][a].as_f64().unwrap();
            assert!(
                (got[a] - want).abs() < 1e-3,
                "frame {f} marker {k}: {got:?}"
            );
        }
    }
    let (code, _, err) = linkfit(&["convert", s(&trc), s(&back)]);
    assert_eq!(code, 0, "{err}");
    let a = linkfit::io::read_trial(&input).unwrap();
    let b = linkfit::io::read_trial(&back).unwrap();
    assert_eq!(a.markers.labels(), b.markers.labels());
    assert_eq!(
        (a.first_frame, a.point_rate_hz, a.n_frames()),
        (b.first_frame, b.point_rate_hz, b.n_frames())
    );
    for f in 0..a.n_frames() {
        for k in 0..a.markers.n_markers() {
            match (a.markers.get(f, k), b.markers.get(f, k)) {
                (None, None) => {}
                // C3D stores 32-bit floats: 1e-6 m is far above their resolution at 2 m.
                (Some(x), Some(y)) => assert!((x - y).norm() < 1e-6, "frame {f} marker {k}"),
                (x, y) => panic!("frame {f} marker {k}: {x:?} vs {y:?}"),
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn inspect_counts_zero_occlusions_as_missing() {
    // c3d.org sample 26 stores occlusions as (0, 0, 0) with a valid residual: the reader keeps
    // them (as ezc3d does), and inspect, like the fit, counts them as missing, with a warning.
    let Some(d) = data_dir() else { return };
    let f = d.join("c3dio/tests/c3d_org_samples/sample_26/Walking_Hybrid_1_1.c3d");
    let trial = linkfit::io::read_trial(&f).unwrap();
    let sacrum = trial.markers.index_of("SACRUM").unwrap();
    let zeros = trial
        .markers
        .trajectory(sacrum)
        .filter(|p| p.is_some_and(|p| p == nalgebra::Vector3::zeros()))
        .count();
    assert!(zeros > 0, "the file has zero samples for SACRUM");
    let v = inspect_json(&f);
    let m = v["markers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["label"] == "SACRUM")
        .unwrap();
    assert_eq!(
        m["valid_frames"].as_u64().unwrap() as usize,
        trial.markers.valid_frames(sacrum) - zeros
    );
    assert!(v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("(0, 0, 0)")));
}
