//! C3D conformance: every C3D file of the corpus (`../shared/data`) read by linkfit and
//! compared with what the peer readers (ezc3d 1.7.2, py-c3d 0.6.0 where ezc3d fails) saw in it,
//! as recorded in `reference/c3d-peer-reference.json`: labels, point rate, first frame, frames,
//! point count, units, valid frames per marker, sampled point values (within 1e-3 in the
//! file's units), analog rate, channels, labels, samples and sampled values, force platform
//! count and types, event labels and times. Files no peer can read must give an error naming
//! the file. Skips, saying so, when the corpus is absent.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use linkfit::io::c3d;
use linkfit::trial::{LengthUnit, Trial};
use serde_json::Value;

/// Files where linkfit and the reference legitimately differ, with the reason. Each entry
/// names the fields allowed to differ; any other disagreement in that file still fails.
const ALLOWED: &[(&str, &[&str], &str)] = &[
    // ANALOG:RATE is absent. ezc3d takes it as 0, hence 0 analog samples per frame, and reads
    // the analog words of every frame as points: its frames drift (values such as
    // [0, -1, 2713]) and its valid counts are wrong. The header's 1 sample per frame makes
    // the data section exactly frames × (points + channels) long, and linkfit reads that.
    (
        "BTKData/Input/C3DSamples/c3d.org/sample28/dynamic.C3D",
        &["valid_frames", "point_values", "analog_channels"],
        "no ANALOG:RATE",
    ),
    (
        "BTKData/Input/C3DSamples/c3d.org/sample28/standing.C3D",
        &["valid_frames", "point_values", "analog_channels"],
        "no ANALOG:RATE",
    ),
    (
        "BTKData/Input/C3DSamples/c3d.org/sample28/type1.C3D",
        &["valid_frames", "point_values", "analog_channels"],
        "no ANALOG:RATE",
    ),
    (
        "BTKData/Input/C3DSamples/others/561xxa01_anonym.C3D",
        &["valid_frames", "point_values", "analog_channels"],
        "no ANALOG:RATE",
    ),
    // No ANALOG:RATE either; ezc3d reports 1 Hz. One sample per frame at 100 Hz is 100 Hz.
    (
        "kineticstoolkit/data/c3d_test_suite/others/many_analogs.c3d",
        &["analog_rate"],
        "no ANALOG:RATE",
    ),
    // ANALOG:RATE 1000 Hz at 120 Hz points: 8.33 samples per frame, of which the file stores
    // 8 (the reference agrees on the samples). 8 × 120 = 960 Hz is the rate of the samples.
    (
        "c3dio/tests/c3d_org_samples/sample_11/evart.c3d",
        &["analog_rate"],
        "non-integer ratio",
    ),
    // No points and POINT:RATE 0: ezc3d reports 0 Hz. The header's 60 Hz is what makes its
    // 600 Hz analog 10 samples per frame.
    ("ezc3d-testFiles/Kistler.c3d", &["rate"], "POINT:RATE 0"),
    // No POINT group at all: ezc3d sees 0 points and 0 frames. The header says 40 points,
    // 701 frames at 30 Hz, float storage from block 3, and the file is exactly
    // 1024 + 701 × 40 × 16 bytes long.
    (
        "BTKData/Input/C3DSamples/c3d.org/sample20/phasespace_sample.c3d",
        &["rate", "frames", "points"],
        "no POINT group",
    ),
];

/// The corpus (with its peer reference), or `None` after saying that the test skips.
fn data_dir() -> Option<PathBuf> {
    common::need::data_file("reference/c3d-peer-reference.json")?;
    Some(common::need::data_root())
}

fn reference(dir: &Path) -> BTreeMap<String, Value> {
    let text = std::fs::read_to_string(dir.join("reference/c3d-peer-reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The file-unit length a reference entry states (missing = mm, 4-character truncations).
fn ref_units(v: &Value) -> LengthUnit {
    match v["units"].as_str() {
        None | Some("") => LengthUnit::Mm,
        Some(s) => LengthUnit::parse(s).unwrap_or_else(|| match s.to_ascii_lowercase().as_str() {
            "mete" | "metr" => LengthUnit::M,
            "mill" => LengthUnit::Mm,
            "cent" => LengthUnit::Cm,
            other => panic!("reference unit {other:?}"),
        }),
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol + 1e-6 * b.abs()
}

/// Every disagreement between `t` and the reference entry `r`, as (field, message).
fn compare(t: &Trial, params: &c3d::Parameters, r: &Value) -> Vec<(&'static str, String)> {
    let mut d: Vec<(&'static str, String)> = Vec::new();
    let ref_labels: Vec<&str> = r["labels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    let labels = t.markers.labels();
    if labels.len() < ref_labels.len()
        || labels[..ref_labels.len()]
            .iter()
            .zip(&ref_labels)
            .any(|(a, b)| a != b)
    {
        let first = labels
            .iter()
            .zip(&ref_labels)
            .position(|(a, b)| a != b)
            .unwrap_or(labels.len().min(ref_labels.len()));
        d.push((
            "labels",
            format!(
                "label {first}: {:?} vs ref {:?}",
                labels.get(first),
                ref_labels.get(first)
            ),
        ));
    }
    let rate = r["point_rate_hz"].as_f64().unwrap();
    if !close(t.point_rate_hz, rate, 1e-3) {
        d.push(("rate", format!("{} vs ref {rate}", t.point_rate_hz)));
    }
    // ezc3d counts frames from 0: its first frame is the header's minus one (0 for a header
    // that says 0). py-c3d gives the header's.
    let ref_first = r["first_frame"].as_u64().unwrap();
    let offset = if r["reader"] == "ezc3d" { 1 } else { 0 };
    let expected = if offset == 1 && ref_first == 0 && t.first_frame == 0 {
        0
    } else {
        ref_first + offset
    };
    if t.first_frame as u64 != expected {
        d.push((
            "first_frame",
            format!("{} vs ref {} (+{offset})", t.first_frame, ref_first),
        ));
    }
    let frames = r["frames"].as_u64().unwrap() as usize;
    if t.n_frames() != frames {
        d.push(("frames", format!("{} vs ref {frames}", t.n_frames())));
    }
    let points = r["points"].as_u64().unwrap() as usize;
    if t.markers.n_markers() != points {
        d.push((
            "points",
            format!("{} vs ref {points}", t.markers.n_markers()),
        ));
    }
    let units = ref_units(r);
    if t.units != units {
        d.push(("units", format!("{} vs ref {units}", t.units)));
    }
    if let Some(valid) = r["valid_frames_per_marker"].as_array() {
        let bad: Vec<String> = valid
            .iter()
            .enumerate()
            .filter_map(|(m, v)| {
                let v = v.as_u64().unwrap() as usize;
                let ours = (m < t.markers.n_markers()).then(|| t.markers.valid_frames(m));
                (ours != Some(v)).then(|| format!("#{m} {ours:?}/{v}"))
            })
            .collect();
        if !bad.is_empty() {
            d.push((
                "valid_frames",
                format!(
                    "{} markers differ: {}",
                    bad.len(),
                    bad[..bad.len().min(4)].join(" ")
                ),
            ));
        }
    }
    let to_m = t.units.to_metres();
    for s in r["point_samples"].as_array().unwrap() {
        let f = s["frame"].as_u64().unwrap() as usize;
        let m = s["marker"].as_u64().unwrap() as usize;
        if f >= t.n_frames() || m >= t.markers.n_markers() {
            d.push(("point_values", format!("sample f{f} m{m} out of range")));
            continue;
        }
        let ours = t.markers.get(f, m);
        match (ours, s["xyz"].as_array()) {
            (None, None) => {}
            (Some(p), Some(x)) => {
                let x: Vec<f64> = x.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect();
                let q = p / to_m;
                if (0..3).any(|i| !close(q[i], x[i], 1e-3)) {
                    d.push((
                        "point_values",
                        format!(
                            "f{f} m{m}: [{:.4} {:.4} {:.4}] vs ref {x:?}",
                            q[0], q[1], q[2]
                        ),
                    ));
                }
            }
            (o, x) => d.push((
                "point_values",
                format!("f{f} m{m}: present {} vs ref {}", o.is_some(), x.is_some()),
            )),
        }
    }
    if r.get("analog_channels").is_none() {
        return d; // py-c3d entries record points only.
    }
    let (arate, nch, spc) = t.analog.as_ref().map_or((0.0, 0, 0), |a| {
        (a.rate_hz, a.channels.len(), a.samples_per_channel())
    });
    let ref_rate = r["analog_rate_hz"].as_f64().unwrap();
    let ref_nch = r["analog_channels"].as_u64().unwrap() as usize;
    if nch != ref_nch {
        d.push(("analog_channels", format!("{nch} vs ref {ref_nch}")));
    }
    if ref_nch > 0 && !close(arate, ref_rate, 1e-3) {
        d.push(("analog_rate", format!("{arate} vs ref {ref_rate}")));
    }
    let ref_spc = r["analog_samples_per_channel"].as_u64().unwrap() as usize;
    if ref_nch > 0 && spc != ref_spc {
        d.push(("analog_samples", format!("{spc} vs ref {ref_spc}")));
    }
    if let Some(a) = &t.analog {
        let ref_al: Vec<&str> = r["analog_labels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l.as_str().unwrap())
            .collect();
        if let Some(i) = ref_al
            .iter()
            .enumerate()
            .position(|(i, l)| a.channels.get(i).map(|c| c.label.as_str()) != Some(*l))
        {
            d.push((
                "analog_labels",
                format!(
                    "#{i} {:?} vs ref {:?}",
                    a.channels.get(i).map(|c| &c.label),
                    ref_al[i]
                ),
            ));
        }
        for s in r["analog_samples"].as_array().unwrap() {
            let c = s["channel"].as_u64().unwrap() as usize;
            let i = s["sample"].as_u64().unwrap() as usize;
            let v = s["value"].as_f64().unwrap_or(f64::NAN);
            match a.channels.get(c).and_then(|ch| ch.values.get(i)) {
                Some(&ours) if close(ours, v, 1e-3) || (ours.is_nan() && v.is_nan()) => {}
                ours => d.push(("analog_values", format!("ch{c} s{i}: {ours:?} vs ref {v}"))),
            }
        }
    }
    let ref_fp = r["force_platforms"].as_u64().unwrap() as usize;
    let ref_types: Vec<i64> = r["force_platform_types"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    let types: Vec<i64> = t.force_platforms.iter().map(|p| p.kind as i64).collect();
    if t.force_platforms.len() != ref_fp || types != ref_types {
        d.push((
            "force_platforms",
            format!(
                "{} {types:?} vs ref {ref_fp} {ref_types:?}",
                t.force_platforms.len()
            ),
        ));
    }
    compare_events(t, params, r, &mut d);
    d
}

/// Events. The reference's `event_times_s` is not the events' times: the script that made it
/// took EVENT:TIMES as ezc3d returns it (a `(2, n)` array, minutes then seconds; `(2n)` for a
/// one-dimensional parameter), laid it out row-major, cut it into `(n, 2)` pairs and kept the
/// second column. For 2-D TIMES that mixes events (Qualisys.c3d: [0, 0, 0, 3.59, 4.05, ...]).
/// So the test applies the same mapping to linkfit's decoding of EVENT:TIMES and compares that
/// with the reference (which checks the decoding), then checks that linkfit's events are the
/// reference's labels with times `60 × minutes + seconds` of that same decoding.
fn compare_events(
    t: &Trial,
    params: &c3d::Parameters,
    r: &Value,
    d: &mut Vec<(&'static str, String)>,
) {
    let ref_labels: Vec<String> = r["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    let ref_times: Vec<f64> = r["event_times_s"]
        .as_array()
        .map(|a| a.iter().map(|v| v.as_f64().unwrap()).collect())
        .unwrap_or_default();
    if params.group("EVENT").is_none() {
        // Without an EVENT group the events come from the header, which the reference does
        // not record (it lists none); the unit tests check header events.
        if !ref_labels.is_empty() {
            d.push(("events", format!("no EVENT group, ref {ref_labels:?}")));
        }
        return;
    }
    let times = params.get("EVENT", "TIMES");
    let (rows, flat) = match times {
        Some(p) if p.dimensions.len() >= 2 => (p.dimensions[0], p.floats_value().unwrap()),
        Some(p) => (1, p.floats_value().unwrap()),
        None => (1, Vec::new()),
    };
    let cols = flat.len().checked_div(rows).unwrap_or(0);
    let mut row_major = Vec::with_capacity(flat.len());
    for rr in 0..rows {
        for c in 0..cols {
            row_major.push(flat[c * rows + rr]);
        }
    }
    let garbled: Vec<f64> = row_major.chunks_exact(2).map(|p| p[1]).collect();
    if ref_times.len() > garbled.len()
        || ref_times
            .iter()
            .zip(&garbled)
            .any(|(a, b)| !close(*a, *b, 1e-4))
    {
        d.push((
            "events",
            format!("EVENT:TIMES decoded {garbled:?} vs ref {ref_times:?}"),
        ));
    }
    // linkfit's events: the reference's labels, times 60 × minutes + seconds, in time order.
    let pairs = if rows >= 2 { rows } else { 2 };
    let mut expected: Vec<(String, f64)> = ref_labels
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let m = flat.get(i * pairs).copied().unwrap_or(f64::NAN);
            let s = flat.get(i * pairs + 1).copied().unwrap_or(f64::NAN);
            (l.clone(), 60.0 * m + s)
        })
        .collect();
    expected.sort_by(|a, b| a.1.total_cmp(&b.1));
    let ours: Vec<(String, f64)> = t
        .events
        .iter()
        .map(|e| (e.label.clone(), e.time_s))
        .collect();
    if ours.len() != expected.len()
        || ours
            .iter()
            .zip(&expected)
            .any(|(a, b)| a.0 != b.0 || !close(a.1, b.1, 1e-4))
    {
        d.push(("events", format!("{ours:?} vs ref labels at {expected:?}")));
    }
}

#[test]
fn corpus_agrees_with_the_peer_reference() {
    let Some(dir) = data_dir() else {
        return;
    };
    let refs = reference(&dir);
    let mut failures = Vec::new();
    let mut agree = 0;
    let mut readable = 0;
    let mut errors_ok = 0;
    let mut used_allowances = Vec::new();
    println!("{:<80} result", "file");
    for (rel, r) in &refs {
        let path = dir.join(rel);
        let result = c3d::read_with_parameters(&path);
        if r.get("reader").is_none_or(Value::is_null) {
            match result {
                Err(e) => {
                    let msg = e.to_string();
                    assert!(
                        msg.contains(path.file_name().unwrap().to_str().unwrap()),
                        "{rel}: the error does not name the file: {msg}"
                    );
                    println!("{rel:<80} error as expected: {}", e.kind);
                    errors_ok += 1;
                }
                Ok((t, _)) => {
                    println!("{rel:<80} READ ({} frames) but no peer can", t.n_frames());
                    failures.push(format!("{rel}: read, but no peer can read it"));
                }
            }
            continue;
        }
        readable += 1;
        let (t, params) = match result {
            Ok(tp) => tp,
            Err(e) => {
                println!("{rel:<80} ERROR {e}");
                failures.push(format!("{rel}: {e}"));
                continue;
            }
        };
        let diffs = compare(&t, &params, r);
        let allowed = ALLOWED.iter().find(|(f, _, _)| f == rel);
        let (ok, not_ok): (Vec<_>, Vec<_>) = diffs
            .iter()
            .partition(|(field, _)| allowed.is_some_and(|(_, fields, _)| fields.contains(field)));
        if diffs.is_empty() {
            agree += 1;
            println!("{rel:<80} agrees");
        } else {
            for (field, msg) in &diffs {
                println!("{rel:<80} {field}: {msg}");
            }
        }
        if !ok.is_empty() {
            used_allowances.push(rel.clone());
        }
        if !not_ok.is_empty() {
            failures.push(format!("{rel}: {} disagreements", not_ok.len()));
        }
    }
    println!(
        "\n{agree} of {readable} readable files agree in every field; {} allowed differences; \
         {errors_ok} unreadable files give errors",
        used_allowances.len()
    );
    for (f, _, _) in ALLOWED {
        assert!(
            used_allowances.iter().any(|u| u == f),
            "allow-list entry {f} is not needed any more: remove it"
        );
    }
    assert!(
        failures.is_empty(),
        "disagreements:\n{}",
        failures.join("\n")
    );
}

#[test]
fn no_corpus_file_panics() {
    let Some(dir) = data_dir() else {
        return;
    };
    let mut files = Vec::new();
    let mut stack = vec![dir.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("c3d")) {
                files.push(p);
            }
        }
    }
    assert!(files.len() >= 150, "only {} C3D files found", files.len());
    let panicked: Vec<String> = files
        .iter()
        .filter(|p| std::panic::catch_unwind(|| c3d::read(p)).is_err())
        .map(|p| p.display().to_string())
        .collect();
    assert!(panicked.is_empty(), "panicked on: {panicked:?}");
}
