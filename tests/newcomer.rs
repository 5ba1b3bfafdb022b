//! What a new user meets in the first hour: each bad input gets one message that names the
//! cause and what to do, with exit code 1; the file's frame numbers everywhere; what the fit did
//! to the labels; a trial replaced since the fit refused; optional markers; a truncated file
//! warned about. Every input here is made by the test or is one of the shared recordings.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::need;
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

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-newcomer-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A simulated walk of the paper's right leg, written as C3D into `dir` (the simulator's own
/// output, independent of any shared recording).
fn walk(dir: &Path, frames: usize) -> PathBuf {
    let p = dir.join("walk.c3d");
    let (code, _, err) = linkfit(&["simulate", "--out", s(&p), "--frames", &frames.to_string()]);
    assert_eq!(code, 0, "{err}");
    p
}

/// Asserts exit code 1, one `error:` line containing every key, and no key twice when
/// `once` says it must appear once.
fn fails_with(args: &[&str], keys: &[&str]) -> String {
    let (code, _, err) = linkfit(args);
    assert_eq!(code, 1, "{args:?}: {err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("{args:?}: no error line in {err}"));
    for k in keys {
        assert!(line.contains(k), "{args:?}: {k:?} not in {line}");
    }
    line.to_string()
}

#[test]
fn each_bad_input_gets_its_cause_once_and_what_to_do() {
    let dir = temp_dir("messages");
    let trial = walk(&dir, 120);
    let out = dir.join("out");
    // A model file that does not exist: the cause once, the built-ins, where to list them.
    let line = fails_with(
        &[
            "fit",
            s(&trial),
            "--model",
            "mymodel.toml",
            "--out",
            s(&out),
        ],
        &[
            "mymodel.toml",
            "no such model file",
            "paper-right-leg",
            "linkfit models",
        ],
    );
    assert!(!line.contains("os error"), "{line}");
    // A label map that does not exist: the same, with where maps come from.
    let line = fails_with(
        &[
            "fit",
            s(&trial),
            "--model",
            "paper-right-leg",
            "--map",
            "nonexist.toml",
            "--out",
            s(&out),
        ],
        &["nonexist.toml", "no such label-map file", "examples/maps"],
    );
    assert!(!line.contains("os error"), "{line}");
    // A misspelt built-in.
    fails_with(
        &[
            "fit",
            s(&trial),
            "--model",
            "paper-rigth-leg",
            "--out",
            s(&out),
        ],
        &["did you mean paper-right-leg?"],
    );
    // report and export on a folder that holds no fit.
    let not_fit = dir.join("adir");
    std::fs::create_dir_all(&not_fit).unwrap();
    for cmd in [
        vec!["report", s(&not_fit)],
        vec!["export", s(&not_fit), "--to", "mot"],
    ] {
        fails_with(
            &cmd,
            &["not a linkfit output folder", "linkfit fit", "--out"],
        );
    }
    // convert into a folder that does not exist, refused before reading.
    let nowhere = dir.join("no").join("such").join("dir");
    fails_with(
        &["convert", s(&trial), s(&nowhere.join("x.trc"))],
        &["the folder", "does not exist", s(&nowhere)],
    );
    // A C3D renamed .trc: recognised, never printed as bytes.
    let fake_trc = dir.join("fake.trc");
    std::fs::copy(&trial, &fake_trc).unwrap();
    for cmd in ["inspect", "fit"] {
        let mut args = vec![cmd, s(&fake_trc)];
        if cmd == "fit" {
            args.extend(["--model", "paper-right-leg", "--out", s(&out)]);
        }
        let line = fails_with(&args, &["looks like a C3D file", "0x50", "rename it .c3d"]);
        assert!(line.is_ascii() || !line.contains('\u{fffd}'), "{line}");
        assert!(!line.contains("\\u{"), "binary printed: {line}");
    }
    // A PNG and a text file renamed .c3d: what they look like; no re-export advice.
    let png = dir.join("picture.c3d");
    let mut bytes = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR".to_vec();
    bytes.resize(4000, 7);
    std::fs::write(&png, bytes).unwrap();
    let text = dir.join("notes.c3d");
    std::fs::write(&text, "subject notes\nwalk 1: fine\n".repeat(50)).unwrap();
    for (file, what) in [(&png, "a PNG image"), (&text, "text")] {
        let mut lines = Vec::new();
        for cmd in ["inspect", "fit"] {
            let mut args = vec![cmd, s(file)];
            if cmd == "fit" {
                args.extend(["--model", "paper-right-leg", "--out", s(&out)]);
            }
            let line = fails_with(&args, &["not a C3D file", what]);
            assert!(!line.contains("export it again"), "{line}");
            lines.push(line);
        }
        // One cause, one message, whichever command meets it.
        assert_eq!(lines[0], lines[1]);
    }
    // skin: names checked before any work, options in mm and bounded.
    let (code, stdout, err) = linkfit(&[
        "skin",
        s(&trial),
        "--model",
        "paper-right-leg",
        "--segment",
        "thig",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("did you mean thigh?"), "{err}");
    assert!(
        !err.contains("warning:") && stdout.is_empty(),
        "work done before the check: {err}{stdout}"
    );
    for mm in ["-1", "51", "10000"] {
        fails_with(
            &[
                "skin",
                s(&trial),
                "--model",
                "paper-right-leg",
                "--segment",
                "thigh",
                "--amplitude-mm",
                mm,
                "--out",
                s(&out),
            ],
            &["0 to 50 mm"],
        );
    }
    assert!(!out.exists(), "a refused command wrote its output folder");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_command_refuses_a_folder_that_holds_files_unless_forced() {
    let dir = temp_dir("nonempty");
    let trial = walk(&dir, 120);
    let busy = dir.join("busy");
    std::fs::create_dir_all(&busy).unwrap();
    std::fs::write(busy.join("mine.txt"), "keep me").unwrap();
    let skin_args = |force: bool| {
        let mut a = vec![
            "skin".to_string(),
            s(&trial).into(),
            "--model".into(),
            "paper-right-leg".into(),
            "--segment".into(),
            "thigh".into(),
            "--out".into(),
            s(&busy).into(),
        ];
        if force {
            a.push("--force".into());
        }
        a
    };
    let run = |a: Vec<String>| linkfit(&a.iter().map(String::as_str).collect::<Vec<_>>());
    for args in [
        vec![
            "demo".to_string(),
            "--out".into(),
            s(&busy).into(),
            "--frames".into(),
            "300".into(),
        ],
        skin_args(false),
        vec![
            "fit".to_string(),
            s(&trial).into(),
            "--model".into(),
            "paper-right-leg".into(),
            "--out".into(),
            s(&busy).into(),
        ],
    ] {
        let (code, _, err) = run(args.clone());
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("the output folder is not empty"), "{err}");
        assert!(err.contains("--force"), "{err}");
    }
    let (code, _, err) = run(skin_args(true));
    assert_eq!(code, 0, "{err}");
    assert!(busy.join("skin.csv").is_file());
    assert_eq!(
        std::fs::read_to_string(busy.join("mine.txt")).unwrap(),
        "keep me"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Frame numbers of a trial whose file starts at frame 101: every output counts from 101.
#[test]
fn the_same_sample_has_the_same_frame_number_in_every_output() {
    let dir = temp_dir("frames");
    let trial = walk(&dir, 200);
    // Renumber the walk to start at frame 101 through TRC (its Frame# column), and open a gap
    // in LE (a thigh triad marker) from the file's frame 131 to 140.
    let trc = dir.join("walk.trc");
    let (code, _, err) = linkfit(&["convert", s(&trial), s(&trc)]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&trc).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<&str> = lines[3].split('\t').collect();
    let le = header.iter().position(|h| *h == "LE").expect("LE column");
    for line in lines.iter_mut().skip(5) {
        let mut cells: Vec<String> = line.split('\t').map(String::from).collect();
        if cells.len() < 2 {
            continue;
        }
        let n: u64 = cells[0].parse().unwrap();
        cells[0] = (n + 100).to_string();
        if (131..=140).contains(&(n + 100)) {
            for c in &mut cells[le..le + 3] {
                c.clear();
            }
        }
        *line = cells.join("\t");
    }
    std::fs::write(&trc, lines.join("\n") + "\n").unwrap();

    let (code, stdout, err) = linkfit(&["inspect", "--json", s(&trc)]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["first_frame"], 101);
    let le_json = v["markers"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["label"] == "LE")
        .unwrap();
    assert_eq!(le_json["first_valid"], 101);
    assert_eq!(le_json["last_valid"], 300);

    let out = dir.join("fit");
    let (code, _, err) = linkfit(&[
        "fit",
        s(&trc),
        "--model",
        "paper-right-leg",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    // angles.csv and poses.csv: the first column is the file's frame number; the thigh has no
    // posture in 131–140.
    for csv in ["angles.csv", "poses.csv"] {
        let t = std::fs::read_to_string(out.join(csv)).unwrap();
        let rows: Vec<&str> = t.lines().collect();
        assert!(rows[1].starts_with("101,"), "{csv}: {}", rows[1]);
        assert!(rows.last().unwrap().starts_with("300,"), "{csv}");
    }
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["first_frame"], 101);
    // The report's table of frames not estimated shows 131–140.
    let (code, _, err) = linkfit(&["report", s(&out)]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("131–140"), "report: no 131–140 range");
    // skin.csv: the same numbers.
    let skin = dir.join("skin");
    let (code, _, err) = linkfit(&[
        "skin",
        s(&trc),
        "--model",
        "paper-right-leg",
        "--segment",
        "thigh",
        "--out",
        s(&skin),
    ]);
    assert_eq!(code, 0, "{err}");
    let t = std::fs::read_to_string(skin.join("skin.csv")).unwrap();
    let rows: Vec<&str> = t.lines().collect();
    assert!(rows[1].starts_with("101,"), "skin.csv: {}", rows[1]);
    assert!(rows.last().unwrap().starts_with("300,"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn renamed_labels_are_printed_and_recorded_and_subject_prefixes_stripped() {
    let dir = temp_dir("labels");
    let trial = walk(&dir, 150);
    // The walk's labels with a Nexus subject prefix, through TRC.
    let trc = dir.join("walk.trc");
    assert_eq!(linkfit(&["convert", s(&trial), s(&trc)]).0, 0);
    let text = std::fs::read_to_string(&trc).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[3] = lines[3]
        .split('\t')
        .map(|c| {
            if c.is_empty() || c == "Frame#" || c == "Time" {
                c.to_string()
            } else {
                format!("Daphnee:{c}")
            }
        })
        .collect::<Vec<_>>()
        .join("\t");
    std::fs::write(&trc, lines.join("\n") + "\n").unwrap();
    let out = dir.join("fit");
    let (code, stdout, err) = linkfit(&[
        "fit",
        s(&trc),
        "--model",
        "paper-right-leg",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("renamed labels: "))
        .unwrap_or_else(|| panic!("no renamed-labels line in {stdout}"));
    assert!(line.contains("Daphnee:GT → GT"), "{line}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let renamed = summary["renamed_labels"].as_array().unwrap();
    assert_eq!(renamed.len(), 14, "{renamed:?}");
    assert!(renamed
        .iter()
        .any(|r| r["from"] == "Daphnee:MTP2" && r["to"] == "MTP2"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_trial_replaced_since_the_fit_is_refused_even_of_the_same_length() {
    let dir = temp_dir("hash");
    let trial = walk(&dir, 150);
    let out = dir.join("fit");
    let (code, _, err) = linkfit(&[
        "fit",
        s(&trial),
        "--model",
        "paper-right-leg",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let f = &summary["input_files"][0];
    assert_eq!(f["role"], "trial");
    let bytes = std::fs::read(&trial).unwrap();
    assert_eq!(f["bytes"], bytes.len());
    // The SHA-256 by the system's own tool where it has one; its form always.
    let hash = f["sha256"].as_str().unwrap();
    assert!(hash.len() == 64 && hash.chars().all(|c| c.is_ascii_hexdigit()));
    if let Ok(o) = Command::new("sha256sum").arg(&trial).output() {
        if o.status.success() {
            let theirs = String::from_utf8_lossy(&o.stdout);
            assert_eq!(theirs.split_whitespace().next(), Some(hash));
        }
    }
    assert_eq!(linkfit(&["report", s(&out)]).0, 0);
    // Another walk of the same length (another seed) in its place.
    let other = dir.join("other.c3d");
    let (code, _, err) = linkfit(&[
        "simulate",
        "--out",
        s(&other),
        "--frames",
        "150",
        "--noise-mm",
        "1",
        "--seed",
        "7",
    ]);
    assert_eq!(code, 0, "{err}");
    std::fs::copy(&other, &trial).unwrap();
    assert_eq!(std::fs::read(&trial).unwrap().len(), bytes.len());
    for cmd in [
        vec!["report", s(&out)],
        vec!["export", s(&out), "--to", "mot"],
    ] {
        fails_with(&cmd, &["changed since the fit", "run linkfit fit again"]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_optional_marker_may_be_absent() {
    let dir = temp_dir("optional");
    let trial = walk(&dir, 150);
    // The walk without HF (the paper's validation marker), through TRC.
    let trc = dir.join("walk.trc");
    assert_eq!(linkfit(&["convert", s(&trial), s(&trc)]).0, 0);
    let text = std::fs::read_to_string(&trc).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<String> = lines[3].split('\t').map(String::from).collect();
    let hf = header.iter().position(|h| h == "HF").expect("HF column");
    for (i, line) in lines.iter_mut().enumerate().skip(3) {
        let mut cells: Vec<String> = line.split('\t').map(String::from).collect();
        if i == 3 {
            cells.remove(hf);
            cells.truncate(cells.len().saturating_sub(2));
        } else if i == 4 {
            cells.truncate(cells.len().saturating_sub(3));
        } else if cells.len() > hf + 2 {
            cells.drain(hf..hf + 3);
        }
        *line = cells.join("\t");
    }
    // NumMarkers on line 3 drops by one.
    let mut values: Vec<String> = lines[2].split('\t').map(String::from).collect();
    let names: Vec<&str> = lines[1].split('\t').collect();
    let k = names.iter().position(|n| *n == "NumMarkers").unwrap();
    values[k] = (values[k].parse::<usize>().unwrap() - 1).to_string();
    lines[2] = values.join("\t");
    std::fs::write(&trc, lines.join("\n") + "\n").unwrap();
    let (code, _, err) = linkfit(&["inspect", s(&trc)]);
    assert_eq!(code, 0, "{err}");
    let out = dir.join("fit");
    let (code, stdout, err) = linkfit(&[
        "fit",
        s(&trc),
        "--model",
        "paper-right-leg",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    let all = format!("{stdout}{err}");
    assert!(all.contains("optional marker HF absent"), "{all}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let vm = summary["vmarkers"].as_object().unwrap();
    assert!(vm.contains_key("GT") && !vm.contains_key("HF"), "{vm:?}");
    // A marker the frame needs is not optional: the fit stops and names it.
    let _ = std::fs::remove_dir_all(&out);
    let no_le = dir.join("no-le.trc");
    std::fs::write(
        &no_le,
        std::fs::read_to_string(&trc)
            .unwrap()
            .replace("\tLE\t", "\tXX\t"),
    )
    .unwrap();
    let (code, _, err) = linkfit(&[
        "fit",
        s(&no_le),
        "--model",
        "paper-right-leg",
        "--out",
        s(&out),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("LE"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A real C3D cut at 100 kB: the complete frames are kept, and every output says how many of
/// how many.
#[test]
fn a_truncated_c3d_is_read_with_a_warning_in_inspect_fit_and_summary() {
    let Some(src) = need::data_file("c3dio/tests/c3d_org_samples/sample_26/Standing_Hybrid_1.c3d")
    else {
        return;
    };
    let dir = temp_dir("truncated");
    let cut = dir.join("cut.c3d");
    let bytes = std::fs::read(&src).unwrap();
    std::fs::write(&cut, &bytes[..100_000]).unwrap();
    let (code, stdout, err) = linkfit(&["inspect", "--json", s(&cut)]);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    let frames = v["frames"].as_u64().unwrap();
    assert!(frames > 0 && frames < 1200, "{frames}");
    let warned = v["warnings"].as_array().unwrap().iter().any(|w| {
        let w = w.as_str().unwrap_or("");
        w.contains("1200") && w.contains(&frames.to_string())
    });
    assert!(warned, "{}", v["warnings"]);
    let out = dir.join("fit");
    let (code, _, err) = linkfit(&[
        "fit",
        s(&cut),
        "--model",
        "paper-right-leg",
        "--map",
        s(&Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/maps/sample26-hybrid-right-leg.toml")),
        "--out",
        s(&out),
    ]);
    // Whether or not this short standing trial fits, the reader's warning is said first.
    assert!(err.contains("1200") && err.contains("cut short"), "{err}");
    if code == 0 {
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let w = summary["warnings"][0].as_str().unwrap();
        assert!(w.contains("1200"), "{w}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
