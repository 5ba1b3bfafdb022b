//! What a test needs that a machine may lack — the shared recordings, Chromium, Python's
//! `opensim` — and the one way a test skips without it.
//!
//! The recordings are found in `LINKFIT_DATA`, by default `../shared/data` beside the checkout
//! ([`data_root`]; benches include this file too). A test that lacks what it needs calls
//! [`skip`], which
//! - prints one line, `SKIPPED <test>: <what is missing>`, straight to the process's standard
//!   error (a raw write on file descriptor 2, which the test harness does not capture, unlike
//!   `println!` and `eprintln!`), so the line is in the terminal and in any CI log;
//! - under `LINKFIT_REQUIRE_ALL=1` (CI sets it) fails the test instead, naming what is missing.
//!
//! A test skips only for the absence it names: once the file is there, any error reading or
//! using it fails the test.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// The folder of shared recordings: `LINKFIT_DATA` when set (relative paths against the
/// checkout), else `../shared/data` relative to the checkout.
pub fn data_root() -> PathBuf {
    let checkout = Path::new(env!("CARGO_MANIFEST_DIR"));
    match std::env::var_os("LINKFIT_DATA") {
        Some(d) if !d.is_empty() => checkout.join(d),
        _ => checkout.join("../shared/data"),
    }
}

/// Whether `LINKFIT_REQUIRE_ALL` is set to anything but empty or `0`.
pub fn require_all() -> bool {
    std::env::var("LINKFIT_REQUIRE_ALL").is_ok_and(|v| !v.is_empty() && v != "0")
}

/// The running test, as `binary::test` (libtest names each test's thread after the test).
fn test_name() -> String {
    let binary = std::env::current_exe()
        .ok()
        .and_then(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .map(|s| match s.rsplit_once('-') {
            Some((name, hash)) if hash.chars().all(|c| c.is_ascii_hexdigit()) => name.to_string(),
            _ => s,
        })
        .unwrap_or_default();
    let thread = std::thread::current();
    match thread.name() {
        Some(t) if t != "main" => format!("{binary}::{t}"),
        _ => binary,
    }
}

/// Says, where nothing captures it, that the running test skips because `missing` is absent;
/// under `LINKFIT_REQUIRE_ALL=1` fails the test instead. Call it and return.
pub fn skip(missing: &str) {
    say_skipped(test_name(), missing);
}

/// As [`skip`] for one part of the running test (which goes on with the rest): the line reads
/// `SKIPPED <test> (<part>): <what is missing>`.
pub fn skip_part(part: &str, missing: &str) {
    say_skipped(format!("{} ({part})", test_name()), missing);
}

fn say_skipped(what: String, missing: &str) {
    if require_all() {
        panic!("{what}: {missing}; LINKFIT_REQUIRE_ALL=1 forbids skipping");
    }
    tell(&format!("SKIPPED {what}: {missing}"));
}

/// Writes `line` (and a line break) straight to standard error, where the test harness does
/// not capture it: for a skip, or a suite's count that belongs in every log.
pub fn tell(line: &str) {
    // One test at a time, the harness has printed `test NAME ... ` without a line break: start
    // a line of our own.
    let args: Vec<String> = std::env::args().collect();
    let serial = std::env::var("RUST_TEST_THREADS").is_ok_and(|v| v.trim() == "1")
        || args.iter().any(|a| a == "--test-threads=1")
        || args
            .windows(2)
            .any(|w| w[0] == "--test-threads" && w[1] == "1");
    let text = if serial {
        format!("\n{line}\n")
    } else {
        format!("{line}\n")
    };
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// The data root when it is a folder; otherwise skips (see [`skip`]) and returns `None`.
pub fn data_dir() -> Option<PathBuf> {
    let d = data_root();
    if d.is_dir() {
        Some(d)
    } else {
        skip(&missing_data(&d));
        None
    }
}

/// `data_root()/rel`; when the data root is absent, skips (see [`skip`]) and returns `None`.
/// A data root without `rel` fails the test: the recordings are there but not whole.
pub fn data_file(rel: &str) -> Option<PathBuf> {
    let root = data_dir()?;
    let p = root.join(rel);
    assert!(
        p.exists(),
        "the shared recordings at {} lack {rel}",
        root.display()
    );
    Some(p)
}

/// The data root when it is a folder; otherwise says that `part` of the running test skips
/// (see [`skip_part`]) and returns `None`.
pub fn data_dir_for_part(part: &str) -> Option<PathBuf> {
    let d = data_root();
    if d.is_dir() {
        Some(d)
    } else {
        skip_part(part, &missing_data(&d));
        None
    }
}

fn missing_data(p: &Path) -> String {
    format!(
        "needs the shared recordings, {} is absent (set LINKFIT_DATA to the data folder)",
        p.display()
    )
}

/// Chromium (`/usr/bin/chromium`, else `chromium` on PATH) for the browser part of the running
/// test; otherwise says that part skips (see [`skip_part`]) and returns `None`.
pub fn chromium() -> Option<PathBuf> {
    let fixed = PathBuf::from("/usr/bin/chromium");
    let found = if fixed.is_file() {
        Some(fixed)
    } else {
        std::env::var_os("PATH").and_then(|path| {
            std::env::split_paths(&path)
                .map(|d| d.join("chromium"))
                .find(|p| p.is_file())
        })
    };
    if found.is_none() {
        skip_part(
            "its browser check",
            "needs Chromium, not found (apt-get install chromium)",
        );
    }
    found
}

/// A Python interpreter that imports `opensim` (`LINKFIT_PYTHON`, else `python3`); otherwise
/// skips and returns `None`.
pub fn python_with_opensim() -> Option<PathBuf> {
    python_with("opensim", "opensim", None)
}

/// A Python interpreter (`LINKFIT_PYTHON`, else `python3`) that imports `module` (installed by
/// `pip install <pip>`); otherwise skips the running test, or its `part` when given, and
/// returns `None`.
pub fn python_with(module: &str, pip: &str, part: Option<&str>) -> Option<PathBuf> {
    let python = std::env::var_os("LINKFIT_PYTHON")
        .filter(|p| !p.is_empty())
        .map_or_else(|| PathBuf::from("python3"), PathBuf::from);
    let ok = std::process::Command::new(&python)
        .args(["-c", &format!("import {module}")])
        .current_dir(std::env::temp_dir())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        return Some(python);
    }
    let missing = format!(
        "needs Python's {module} package, not importable by {} (pip install {pip})",
        python.display()
    );
    match part {
        Some(part) => skip_part(part, &missing),
        None => skip(&missing),
    }
    None
}
