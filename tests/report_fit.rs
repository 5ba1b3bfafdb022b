//! The report of real fits in a real browser: `ReportData::from_fitted` of the pipeline's fit
//! (Steps 1–3: anatomical frames and clinical angles) of `Qualisys.c3d` with `paper-right-leg`
//! (with and without the skin grid of the thigh), of a simulated walk, and of a simulated
//! 10-minute trial at 300 Hz.
//!
//! Each page is opened in headless Chromium (when installed): the page's own self-check must
//! say that the replay drew and every plot has content, with no script error. The page's
//! Content-Security-Policy forbids every request; the page is also checked for any URL.
//! Screenshots go to `target/report-qualisys.png` and `target/report-simulated.png`, the pages
//! beside them (`.html`).

mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use common::chromium::{dump_self_check, run_chromium};
use common::need::chromium;

use linkfit::estimate::FrameChoice;
use linkfit::pipeline::{run_trial, FitRequest};
use linkfit::report::{render_html, write_report, ReportData, REPLAY_MAX_FRAMES};
use linkfit::simulate::{simulate, SimOptions};
use linkfit::skin::{analyse_fitted, output::report_grid, SkinOptions};
use linkfit::trial::Trial;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("linkfit-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Opens `page` headless; returns the page's self-check JSON and the wall time of the load
/// (Chromium start-up included).
fn self_check(exe: &Path, page: &Path) -> (serde_json::Value, f64) {
    let (text, json, secs) = dump_self_check(exe, page);
    assert!(
        text.contains("[self-check ok]"),
        "self-check did not pass: {json}"
    );
    let v = serde_json::from_str(&json).unwrap_or_else(|e| panic!("self-check {json:?}: {e}"));
    (v, secs)
}

fn assert_offline(html: &str) {
    assert!(html.contains("content=\"default-src 'none';"));
    for needle in [
        "http://", "https://", "src=", "<link", "@import", "url(", "fetch(",
    ] {
        assert!(!html.contains(needle), "the page contains {needle:?}");
    }
}

/// Writes the report of `trial` fitted to `paper-right-leg` by the pipeline (Step 3 included)
/// with the tentative-frame method `frames` (the model's when `None`) and, with `skin`, the
/// skin grid of that segment; checks it in the browser and, with `shot`, takes a screenshot
/// into `target/`.
fn check_report(
    name: &str,
    trial: &Trial,
    frames: Option<FrameChoice>,
    skin: Option<&str>,
    shot: Option<&str>,
) -> ReportData {
    let model = linkfit::model::builtin::get("paper-right-leg").unwrap();
    let req = FitRequest {
        frames,
        ..FitRequest::new(trial.source.clone(), "paper-right-leg")
    };
    let t = Instant::now();
    let fitted = run_trial(&req, model, None, trial.clone(), None).unwrap();
    let fit_s = t.elapsed().as_secs_f64();
    let f = &fitted.fit;
    let mut data = ReportData::from_fitted(&fitted);
    assert_eq!(data.frames, "anatomical (Step 3)");
    if let Some(segment) = skin {
        let a = analyse_fitted(&fitted, segment, None, &SkinOptions::default()).unwrap();
        data.skin = Some(report_grid(&a));
    }
    // Every part the page shows is filled from the fit.
    assert_eq!(data.segments.len(), 4);
    assert_eq!(data.joints.len(), 3);
    assert_eq!(data.markers.len(), 14);
    assert_eq!(data.v_markers.len(), 14);
    assert_eq!(data.v_marker_errors.len(), 14);
    assert_eq!(data.joint_centres.len(), 3);
    assert_eq!(data.link_poses.len(), 4);
    assert_eq!(data.angles.len(), 3 + 4);
    assert_eq!(
        data.unestimated.len(),
        f.segments.iter().map(|s| s.link.n_missing()).sum::<usize>()
    );
    let t = Instant::now();
    let html = render_html(&data);
    let render_s = t.elapsed().as_secs_f64();
    assert_offline(&html);
    let dir = temp_dir(&format!("report-fit-{name}"));
    let page = dir.join("report.html");
    write_report(&page, &data).unwrap();
    println!(
        "{name}: {} frames; fit {fit_s:.2} s, render {render_s:.2} s, report.html {:.2} MB",
        trial.n_frames(),
        html.len() as f64 / 1e6
    );
    let Some(exe) = chromium() else {
        return data;
    };
    let (check, secs) = self_check(&exe, &page);
    println!(
        "{name}: chromium load {secs:.2} s (wall, start-up included), page load {} ms; self-check {check}",
        check["load_ms"]
    );
    assert_eq!(check["ok"], true, "{check}");
    assert_eq!(check["errors"].as_array().map(Vec::len), Some(0));
    assert_eq!(check["plots_without_data"], 0, "{check}");
    // Fig. 3b (x, y, z), Fig. 3c, one plot per angle series, the skin grid's cells, and the
    // gait section's plots (one per joint and plane) when the trial has gait cycles.
    let skin_cells = data.skin.as_ref().map_or(0, |s| s.cells.len());
    let gait_plots = data.gait.as_ref().map_or(0, |g| g.plots.len());
    assert_eq!(
        check["plots"],
        3 + 1 + data.angles.len() + skin_cells + gait_plots,
        "{check}"
    );
    assert_eq!(
        check["replay_frames"],
        trial.n_frames().min(REPLAY_MAX_FRAMES)
    );
    assert!(check["canvas_pixels"].as_u64().unwrap() > 2000, "{check}");
    if let Some(file) = shot {
        let png = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("target")
            .join(file);
        let _ = std::fs::remove_file(&png);
        let args = [
            format!("--screenshot={}", png.display()),
            "--window-size=1400,1000".to_string(),
        ];
        assert!(run_chromium(&exe, &page, &args, &dir.join("shot.log")));
        let bytes = std::fs::read(&png).expect("screenshot written");
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000);
        println!("{name}: screenshot {}", png.display());
        // The page itself, beside the screenshot, for people to open.
        let copy = png.with_extension("html");
        std::fs::copy(&page, &copy).unwrap();
        println!("{name}: page {}", copy.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
    data
}

#[test]
fn qualisys_report_opens_offline_and_checks_itself() {
    let Some(path) = common::need::data_file("ezc3d-testFiles/Qualisys.c3d") else {
        return;
    };
    let mut trial = linkfit::io::read_trial(&path).unwrap();
    let model = linkfit::model::builtin::get("paper-right-leg").unwrap();
    linkfit::model::labels::apply(&mut trial, &model, None).unwrap();
    // The paper's triads (the model's own method): the pelvis triad of this trial is fragile.
    let data = check_report("qualisys-triad", &trial, None, None, None);
    assert_eq!(data.trial_name, "Qualisys.c3d");
    assert_eq!(data.model_name, "paper-right-leg");
    // A segment's warning is in the segments' table, not in a joint's row.
    assert!(data.segments[0]
        .warnings
        .iter()
        .any(|w| w.contains("fragile triad")));
    assert!(data
        .joints
        .iter()
        .all(|j| j.warnings.iter().all(|w| !w.contains("fragile triad"))));
    assert!(data.skin.is_none());
    // The cluster fit of every segment's markers with the thigh's skin grid: the README's
    // screenshot.
    let data = check_report(
        "qualisys",
        &trial,
        Some(FrameChoice::Cluster),
        Some("thigh"),
        Some("report-qualisys.png"),
    );
    assert_eq!(
        data.model_name,
        "paper-right-leg (tentative frames: cluster)"
    );
    let skin = data.skin.as_ref().unwrap();
    assert_eq!(skin.segment, "thigh");
    assert_eq!(skin.cells.len(), 9, "GT, LE, ME × x, y, z");
    // The clinical angles of Step 3 are plotted: the knee flexes to 55-70° in swing and the
    // hip's flexion-extension range is that of gait.
    let clinical = |joint: &str, column: &str| -> Vec<f64> {
        let a = data.angles.iter().find(|a| a.name == joint).unwrap();
        let c = a
            .components
            .iter()
            .position(|c| c == column)
            .unwrap_or_else(|| panic!("{joint}: no {column} in {:?}", a.components));
        a.values_deg.iter().flatten().map(|v| v[c]).collect()
    };
    let knee = clinical("knee", "knee_flexion");
    let hip = clinical("hip", "hip_flexion");
    let max = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max);
    let min = |v: &[f64]| v.iter().copied().fold(f64::MAX, f64::min);
    let knee_peak = max(&knee);
    let hip_range = max(&hip) - min(&hip);
    println!("qualisys (cluster): knee flexion peak {knee_peak:.1}°, hip flexion range {hip_range:.1}° over {} frames", knee.len());
    assert!(
        (55.0..=70.0).contains(&knee_peak),
        "knee flexion peak {knee_peak}"
    );
    assert!(
        (30.0..=55.0).contains(&hip_range),
        "hip flexion range {hip_range}"
    );
    let ankle = data.angles.iter().find(|a| a.name == "ankle").unwrap();
    assert_eq!(
        ankle.components,
        [
            "ankle_dorsiflexion",
            "ankle_inversion",
            "ankle_internal_rotation"
        ]
    );
    let mean_cm = |d: &ReportData, seg: &str| {
        let e: Vec<f64> = d
            .v_marker_errors
            .iter()
            .filter(|e| e.segment == seg)
            .map(|e| e.stats.mean_m * 100.0)
            .collect();
        e.iter().sum::<f64>() / e.len() as f64
    };
    let (thigh, shank, foot) = (
        mean_cm(&data, "thigh"),
        mean_cm(&data, "shank"),
        mean_cm(&data, "foot"),
    );
    println!("qualisys (cluster): mean v-marker error thigh {thigh:.2} cm, shank {shank:.2} cm, foot {foot:.2} cm (paper: about 0.77 cm)");
    assert!(thigh < 1.5 && shank < 1.5 && foot < 1.5);
}

#[test]
fn simulated_report_opens_offline_and_checks_itself() {
    let sim = simulate(&SimOptions {
        frames: 1500,
        noise_sd_m: 0.0005,
        artefact_m: 0.005,
        gaps: 4,
        gap_frames: 40,
        ..SimOptions::default()
    })
    .unwrap();
    let data = check_report(
        "simulated",
        &sim.trial,
        None,
        None,
        Some("report-simulated.png"),
    );
    assert!(!data.unestimated.is_empty(), "the gaps leave frames out");
}

#[test]
fn ten_minute_trial_report_stays_small() {
    let sim = simulate(&SimOptions {
        frames: 180_000,
        noise_sd_m: 0.0005,
        artefact_m: 0.005,
        truth_per_frame: false,
        ..SimOptions::default()
    })
    .unwrap();
    let data = check_report("ten-minutes", &sim.trial, None, None, None);
    assert_eq!(data.frame_count, 180_000);
}
