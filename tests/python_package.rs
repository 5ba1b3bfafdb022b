//! The Python package's pytest suite (`python/tests`), run against this build's `linkfit`
//! binary: the Python API checked against the command line's files and messages.
//!
//! It needs a Python interpreter (`LINKFIT_PYTHON_PACKAGE`, else `python3`) in which the package
//! is installed from this checkout (`pip install '.[test]'`, which builds it with maturin) with
//! pytest, pandas and Dask; `.ci/run` makes one. Without it the test skips visibly (and fails
//! under `LINKFIT_REQUIRE_ALL=1`). With it, the suite must pass with every test run: none
//! skipped, and as many run as the suite defines (so a test that is silently not collected
//! fails this one).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::need;

/// The interpreter with the package, or `None` after a visible skip.
fn python() -> Option<PathBuf> {
    let python = std::env::var_os("LINKFIT_PYTHON_PACKAGE")
        .filter(|p| !p.is_empty())
        .map_or_else(|| PathBuf::from("python3"), PathBuf::from);
    let ok = Command::new(&python)
        .args(["-c", "import linkfit, pytest, pandas, dask.distributed"])
        .current_dir(std::env::temp_dir())
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        return Some(python);
    }
    need::skip(&format!(
        "needs the linkfit Python package with pytest, pandas and dask, not importable by {} \
         (pip install '.[test]' from the checkout; set LINKFIT_PYTHON_PACKAGE)",
        python.display()
    ));
    None
}

/// The number of `def test_` functions in the suite's files.
fn defined_tests(dir: &Path) -> usize {
    let mut n = 0;
    for e in std::fs::read_dir(dir).expect("python/tests is readable") {
        let p = e.expect("a directory entry").path();
        let name = p
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        if name.starts_with("test_") && name.ends_with(".py") {
            let text = std::fs::read_to_string(&p).expect("a test file is readable");
            n += text.lines().filter(|l| l.starts_with("def test_")).count();
        }
    }
    n
}

/// The integer attribute `name="N"` of the first `<testsuite` element of a JUnit report.
fn attribute(xml: &str, name: &str) -> usize {
    let suite = &xml[xml.find("<testsuite ").expect("a <testsuite> element")..];
    let key = format!(" {name}=\"");
    let at = suite
        .find(&key)
        .map(|i| i + key.len())
        .expect("the attribute");
    suite[at..]
        .split('"')
        .next()
        .and_then(|v| v.parse().ok())
        .expect("an integer")
}

#[test]
fn the_python_suite_passes_with_every_test_run() {
    let Some(python) = python() else { return };
    let checkout = Path::new(env!("CARGO_MANIFEST_DIR"));
    let suite = checkout.join("python/tests");
    let tmp = std::env::temp_dir().join(format!("linkfit-pytest-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("a temporary folder");
    let report = tmp.join("junit.xml");
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs"])
        .arg(format!("--junitxml={}", report.display()))
        .arg(&suite)
        .env("LINKFIT_BIN", env!("CARGO_BIN_EXE_linkfit"))
        .env("LINKFIT_DATA", need::data_root())
        .current_dir(&tmp)
        .output()
        .expect("pytest runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the Python suite failed:\n{stdout}\n{stderr}"
    );
    let xml = std::fs::read_to_string(&report).expect("pytest wrote its JUnit report");
    let (tests, skipped) = (attribute(&xml, "tests"), attribute(&xml, "skipped"));
    let (failures, errors) = (attribute(&xml, "failures"), attribute(&xml, "errors"));
    let defined = defined_tests(&suite);
    assert!(
        defined >= 30,
        "only {defined} tests found in {}",
        suite.display()
    );
    assert_eq!(
        (tests, skipped, failures, errors),
        (defined, 0, 0, 0),
        "pytest ran {tests} of the {defined} tests, skipped {skipped}:\n{stdout}"
    );
    // Say what ran, where the harness does not swallow it.
    need::tell(&format!(
        "python suite: pytest ran all {tests} tests, none skipped ({})",
        python.display()
    ));
    let _ = std::fs::remove_dir_all(&tmp);
}
