//! Safe outputs of `linkfit fit`: documented exit codes, inputs never modified, an output
//! folder never silently mixed with an earlier run's files, outputs written atomically.

use std::path::{Path, PathBuf};
use std::process::Command;

fn linkfit() -> Command {
    Command::new(env!("CARGO_BIN_EXE_linkfit"))
}

/// A fresh temp folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-safe-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A simulated walk of the paper's right leg, written as C3D.
fn walk(dir: &Path, name: &str) -> PathBuf {
    let sim = linkfit::simulate::simulate(&linkfit::simulate::SimOptions {
        frames: 150,
        rate_hz: 100.0,
        ..Default::default()
    })
    .unwrap();
    let p = dir.join(name);
    linkfit::io::write_trial(&p, &sim.trial).unwrap();
    p
}

fn fit(trial: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    linkfit()
        .arg("fit")
        .arg(trial)
        .args(["--model", "paper-right-leg", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn exit_codes_are_0_ok_1_failed_2_usage() {
    let d = scratch("codes");
    let t = walk(&d, "walk.c3d");
    let ok = fit(&t, &d.join("out"), &[]);
    assert_eq!(ok.status.code(), Some(0), "{}", stderr(&ok));
    let failed = fit(&d.join("absent.c3d"), &d.join("out2"), &[]);
    assert_eq!(failed.status.code(), Some(1));
    assert!(
        stderr(&failed).starts_with("error: "),
        "{}",
        stderr(&failed)
    );
    let usage = linkfit()
        .args(["fit", "--model", "paper-right-leg"])
        .output()
        .unwrap();
    assert_eq!(usage.status.code(), Some(2), "{}", stderr(&usage));
    let usage = linkfit().args(["fit", "--no-such-flag"]).output().unwrap();
    assert_eq!(usage.status.code(), Some(2));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn inputs_are_never_modified() {
    let d = scratch("inputs");
    let t = walk(&d, "walk.c3d");
    let before = std::fs::read(&t).unwrap();
    let mtime = std::fs::metadata(&t).unwrap().modified().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    let out = d.join("out");
    assert!(fit(&t, &out, &[]).status.success());
    assert!(fit(&t, &out, &["--force"]).status.success());
    // OUT may not be the input, nor contain it.
    let same = fit(&t, &t, &[]);
    assert_eq!(same.status.code(), Some(1));
    assert!(
        stderr(&same).contains("is the input file"),
        "{}",
        stderr(&same)
    );
    let parent = fit(&t, &d, &["--force"]);
    assert_eq!(parent.status.code(), Some(1));
    assert!(
        stderr(&parent).contains("contains the input"),
        "{}",
        stderr(&parent)
    );
    let dotted = fit(&t, &d.join("out/../."), &["--force"]);
    assert_eq!(dotted.status.code(), Some(1), "{}", stderr(&dotted));
    assert_eq!(std::fs::read(&t).unwrap(), before);
    assert_eq!(std::fs::metadata(&t).unwrap().modified().unwrap(), mtime);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_earlier_run_is_never_mixed_with_a_new_one() {
    let d = scratch("mix");
    let t = walk(&d, "walk.c3d");
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // Outputs of an earlier run (one the new run would not write) and a file of the user's.
    std::fs::write(out.join("report.html"), "old report").unwrap();
    std::fs::write(out.join("summary.json"), "{}").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let refused = fit(&t, &out, &[]);
    assert_eq!(refused.status.code(), Some(1));
    let msg = stderr(&refused);
    assert!(
        msg.contains("not empty") && msg.contains("--force"),
        "{msg}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        "{}"
    );

    let forced = fit(&t, &out, &["--force"]);
    assert!(forced.status.success(), "{}", stderr(&forced));
    assert!(
        !out.join("report.html").exists(),
        "a stale output survived --force"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.len() > 10);
    // Atomic writes leave no temporary file behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.ends_with(".tmp"), "temporary file left: {name}");
    }
    // An output path that is a file is refused.
    let file_out = fit(&t, &out.join("notes.txt"), &["--force"]);
    assert_eq!(file_out.status.code(), Some(1));
    assert!(
        stderr(&file_out).contains("is a file"),
        "{}",
        stderr(&file_out)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "mine"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// Every output goes through `io::atomic`: no other code in `src/` creates or writes files.
#[test]
fn no_output_is_written_outside_the_atomic_writer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut offenders = Vec::new();
    let mut stack = vec![src.clone()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().is_none_or(|x| x != "rs") || p.ends_with("io/atomic.rs") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            // Only the code before the unit tests counts.
            let code = text.split("#[cfg(test)]").next().unwrap_or("");
            for pat in ["File::create(", "fs::write(", "OpenOptions::new("] {
                if code.contains(pat) {
                    offenders.push(format!(
                        "{}: {pat}",
                        p.strip_prefix(&src).unwrap().display()
                    ));
                }
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "outputs not written atomically: {offenders:?}"
    );
}
