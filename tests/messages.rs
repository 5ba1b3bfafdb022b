//! Errors a user can act on: `linkfit fit` on bad inputs names the file and, where it applies,
//! the frame, marker, segment or joint, and says what to do.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-msg-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn walk(dir: &Path, name: &str) -> PathBuf {
    // 1 mm of marker noise: the paper's pelvis triad is then fragile (its frame turns by
    // several degrees more than its markers do).
    let sim = linkfit::simulate::simulate(&linkfit::simulate::SimOptions {
        frames: 120,
        rate_hz: 100.0,
        noise_sd_m: 0.001,
        ..Default::default()
    })
    .unwrap();
    let p = dir.join(name);
    linkfit::io::write_trial(&p, &sim.trial).unwrap();
    p
}

/// Runs `linkfit fit ARGS --out DIR/out-N` and returns (exit code, stderr).
fn fit(d: &Path, args: &[&str]) -> (Option<i32>, String) {
    static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let o = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .current_dir(d)
        .arg("fit")
        .args(args)
        .arg("--out")
        .arg(format!("out-{n}"))
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn assert_says(got: &(Option<i32>, String), words: &[&str]) {
    assert_eq!(got.0, Some(1), "{}", got.1);
    for w in words {
        assert!(got.1.contains(w), "{w:?} missing from: {}", got.1);
    }
}

const MODEL: [&str; 2] = ["--model", "paper-right-leg"];

#[test]
fn bad_trials_name_the_file_and_what_to_do() {
    let d = scratch("trials");
    walk(&d, "walk.c3d");
    assert_says(
        &fit(&d, &["missing.c3d", MODEL[0], MODEL[1]]),
        &["missing.c3d", "no such file", "check the path"],
    );
    std::fs::create_dir_all(d.join("empty")).unwrap();
    assert_says(
        &fit(&d, &["empty", MODEL[0], MODEL[1]]),
        &["empty", "no .c3d or .trc file"],
    );
    std::fs::write(d.join("notes.txt"), "x").unwrap();
    assert_says(
        &fit(&d, &["notes.txt", MODEL[0], MODEL[1]]),
        &["notes.txt", "not a trial file", ".c3d and .trc"],
    );
    let bytes = std::fs::read(d.join("walk.c3d")).unwrap();
    std::fs::write(d.join("cut.c3d"), &bytes[..700]).unwrap();
    assert_says(
        &fit(&d, &["cut.c3d", MODEL[0], MODEL[1]]),
        &["cut.c3d", "export it again"],
    );
    std::fs::write(
        d.join("bad.trc"),
        "PathFileType\t4\t(X/Y/Z)\tbad.trc\nGarbage\n",
    )
    .unwrap();
    assert_says(
        &fit(&d, &["bad.trc", MODEL[0], MODEL[1]]),
        &["bad.trc", "line 2"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_models_and_maps_name_the_file_the_segment_and_the_marker() {
    let d = scratch("models");
    walk(&d, "walk.c3d");
    let builtin = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("crates/data/src/model/builtin/paper-right-leg.toml");
    let text = std::fs::read_to_string(builtin).unwrap();
    assert!(text.contains("parent = \"pelvis\""));
    std::fs::write(
        d.join("typo.toml"),
        text.replacen("parent = \"pelvis\"", "parent = \"pelvsi\"", 1),
    )
    .unwrap();
    assert_says(
        &fit(&d, &["walk.c3d", "--model", "typo.toml"]),
        &["typo.toml:", "segment", "pelvsi", "segments: pelvis"],
    );
    assert_says(
        &fit(&d, &["walk.c3d", "--model", "paper-rigth-leg"]),
        &["paper-rigth-leg", "built-ins: paper-right-leg"],
    );
    // Two labels of the trial mapped to one model marker.
    std::fs::write(d.join("clash.toml"), "[labels]\n\"LE\" = \"GT\"\n").unwrap();
    assert_says(
        &fit(
            &d,
            &[
                "walk.c3d",
                "--model",
                "paper-right-leg",
                "--map",
                "clash.toml",
            ],
        ),
        &["walk.c3d", "\"LE\"", "\"GT\"", "label map"],
    );
    std::fs::write(d.join("broken.toml"), "[labels\n").unwrap();
    assert_says(
        &fit(
            &d,
            &[
                "walk.c3d",
                "--model",
                "paper-right-leg",
                "--map",
                "broken.toml",
            ],
        ),
        &["broken.toml", "line 1"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_trial_missing_a_model_marker_names_it_and_suggests_a_map() {
    let d = scratch("marker");
    let sim = linkfit::simulate::simulate(&linkfit::simulate::SimOptions {
        frames: 120,
        rate_hz: 100.0,
        ..Default::default()
    })
    .unwrap();
    let mut trial = sim.trial;
    let i = trial.markers.index_of("TT").unwrap();
    trial.markers.rename(i, "TIBTUB".into());
    linkfit::io::write_trial(d.join("renamed.c3d"), &trial).unwrap();
    assert_says(
        &fit(&d, &["renamed.c3d", MODEL[0], MODEL[1]]),
        &["renamed.c3d", "TT", "--map"],
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// Library messages say what is wrong and what it needs, never a command-line flag: the command
/// line adds the flag. Any `--word` inside a string literal of the library's sources (outside
/// comments and test modules) fails this.
#[test]
fn library_messages_name_no_command_line_flag() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates");
    let mut files = Vec::new();
    let mut stack = vec![root];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    assert!(files.len() > 40, "{} source files", files.len());
    let mut found = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for (i, line) in code.lines().enumerate() {
            let line = line.trim_start();
            if line.starts_with("//") {
                continue;
            }
            // The string literals of the line: every other piece between quotes.
            for lit in line.split('"').skip(1).step_by(2) {
                let flag = lit.match_indices("--").any(|(k, _)| {
                    lit[k + 2..].starts_with(|c: char| c.is_ascii_lowercase())
                        && (k == 0 || !lit[..k].ends_with(|c: char| c.is_alphanumeric()))
                });
                if flag {
                    found.push(format!("{}:{}: {line}", f.display(), i + 1));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "library messages naming flags:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_command_line_adds_the_flag_to_use() {
    let d = scratch("flags");
    walk(&d, "walk.c3d");
    // The paper's pelvis triad is fragile: the warning names the cluster method, the command
    // line its flag; summary.json keeps the library's words.
    let o = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .current_dir(&d)
        .args(["fit", "walk.c3d", MODEL[0], MODEL[1], "--out", "out"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("fragile triad") && stdout.contains("is more robust (--frames cluster)"),
        "{stdout}"
    );
    let summary = std::fs::read_to_string(d.join("out/summary.json")).unwrap();
    assert!(summary.contains("fragile triad") && !summary.contains("--frames"));
    // The output folder is not empty: replacing it is --force.
    let again = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .current_dir(&d)
        .args(["fit", "walk.c3d", MODEL[0], MODEL[1], "--out", "out"])
        .output()
        .unwrap();
    assert_says(
        &(
            again.status.code(),
            String::from_utf8_lossy(&again.stderr).into_owned(),
        ),
        &["not empty", "(--force, or another --out)"],
    );
    // A landmark worn only in a static trial: --static.
    let model = linkfit::model::builtin::source("paper-right-leg")
        .unwrap()
        .replace(
            r#"markers = ["GT", "LE", "ME"]"#,
            "markers = [\"GT\", \"LE\", \"ME\"]\nlandmarks = [\"FH\"]",
        )
        .replace(r#"origin = "joint(hip)""#, r#"origin = "FH""#);
    std::fs::write(d.join("landmark.toml"), model).unwrap();
    assert_says(
        &fit(&d, &["walk.c3d", "--model", "landmark.toml"]),
        &[
            "marker FH is not in the trial",
            "static calibration (--static TRIAL)",
        ],
    );
    std::fs::remove_dir_all(&d).unwrap();
}
