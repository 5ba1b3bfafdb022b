//! Headless Chromium for the report tests: open a page, read the page's self-check (finding
//! Chromium, or skipping without it, is [`super::need::chromium`]'s).

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Runs headless Chromium on `page` with `extra` arguments, stdout to `out`, with a fresh
/// profile and no background networking; whether it exited successfully within two minutes
/// (it is killed otherwise).
pub fn run_chromium(exe: &Path, page: &Path, extra: &[String], out: &Path) -> bool {
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let profile = std::env::temp_dir().join(format!(
        "linkfit-chromium-{}-{}",
        std::process::id(),
        RUNS.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&profile);
    std::fs::create_dir_all(&profile).unwrap();
    let mut child = Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--virtual-time-budget=5000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(out).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .expect("start chromium");
    let start = Instant::now();
    let ok = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status.success(),
            Ok(None) if start.elapsed() < Duration::from_secs(120) => {
                std::thread::sleep(Duration::from_millis(50))
            }
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                break false;
            }
        }
    };
    let _ = std::fs::remove_dir_all(&profile);
    ok
}

/// Opens `page` headless (`--dump-dom`) and returns the DOM after the page's script ran, the
/// text of its `<pre id="selfcheck">` element (HTML entities decoded), and the wall time of the
/// load in seconds (Chromium start-up included).
pub fn dump_self_check(exe: &Path, page: &Path) -> (String, String, f64) {
    let dom = page.with_extension("dom.html");
    let t = Instant::now();
    assert!(
        run_chromium(exe, page, &["--dump-dom".to_string()], &dom),
        "chromium --dump-dom failed"
    );
    let secs = t.elapsed().as_secs_f64();
    let text = std::fs::read_to_string(&dom).unwrap();
    let tag = "<pre id=\"selfcheck\">";
    let start = text.rfind(tag).expect("self-check element in the DOM") + tag.len();
    let end = start + text[start..].find("</pre>").unwrap();
    let json = text[start..end]
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&");
    (text, json, secs)
}
