//! Gait cycles on bad input: events outside the trial, one event only, events out of the order
//! of a gait cycle, a trial with no events, no plates and no foot. Each gives a message naming
//! the trial and what was missing — from the library and from `linkfit fit` — and never a cycle
//! made of guesses.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use linkfit::cycles::{gait_cycles, CycleError, CycleOptions, EventKind, GaitInput};
use linkfit::request::EventChoice;
use linkfit::simulate::walk::{simulate_walk, WalkOptions, WalkSimulation};
use linkfit::trial::{Event, Trial};
use linkfit::FitRequest;

fn walk() -> WalkSimulation {
    simulate_walk(&WalkOptions {
        file_events: true,
        first_frame: 101,
        ..WalkOptions::default()
    })
    .unwrap()
}

/// The cycles of `trial` fitted with `model` (a built-in's name or TOML text).
fn cycles(
    trial: &Trial,
    model: linkfit::model::Model,
    choice: EventChoice,
) -> Result<linkfit::cycles::GaitCycles, CycleError> {
    let req = FitRequest::new("", &model.name);
    let f = linkfit::pipeline::run_trial(&req, model, None, trial.clone(), None).unwrap();
    let input = GaitInput::from_fit(&f.trial, &f.model, &f.fit, f.kinematics.as_ref(), None);
    gait_cycles(
        &f.trial,
        &input,
        &CycleOptions {
            events: choice,
            ..CycleOptions::default()
        },
    )
}

fn lower_body() -> linkfit::model::Model {
    linkfit::model::load("paper-lower-body").unwrap()
}

/// `paper-lower-body` without its feet and ankles: nothing to time a step by.
fn footless() -> linkfit::model::Model {
    let text = linkfit::model::builtin::source("paper-lower-body").unwrap();
    let mut out = String::new();
    for (i, block) in text.split("\n[[").enumerate() {
        let head: String = block.lines().take(2).collect::<Vec<_>>().join(" ");
        if i > 0 && (head.contains("foot") || head.contains("ankle")) {
            continue;
        }
        if i > 0 {
            out.push_str("\n[[");
        }
        out.push_str(block);
    }
    // Without the ankles, the shanks' inertia (which runs to the ankle) goes too.
    let mut kept = String::new();
    let mut skip = false;
    for line in out.lines() {
        if line.starts_with('[') {
            skip = line.starts_with("[segment.inertia]");
        }
        if !skip {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    let out = kept.replace("name = \"paper-lower-body\"", "name = \"footless\"");
    linkfit::model::from_toml_str(&out, Path::new("footless.toml")).unwrap()
}

fn strike(label_side: &str, time_s: f64) -> Event {
    Event {
        label: "Foot Strike".into(),
        context: label_side.into(),
        time_s,
    }
}

#[test]
fn events_outside_the_trial_are_named_and_not_used() {
    let sim = walk();
    let mut trial = sim.trial.clone();
    // Every event 100 s later: all after the trial's last frame.
    for e in &mut trial.events {
        e.time_s += 100.0;
    }
    let err = cycles(&trial, lower_body(), EventChoice::File).unwrap_err();
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(matches!(err, CycleError::NoEvents { .. }), "{msg}");
    assert!(msg.contains("outside the trial"), "{msg}");
    assert!(
        msg.contains("left foot strike") || msg.contains("right foot strike"),
        "{msg}"
    );
    assert!(
        msg.contains("detect them from the plates or the kinematics"),
        "{msg}"
    );
    // Auto: the kinematics take over, and the file's events are reported as not used.
    let c = cycles(&trial, lower_body(), EventChoice::Auto).unwrap();
    assert!(c.events.iter().all(|e| e.source.name() == "kinematics"));
    assert_eq!(c.rejected.len(), trial.events.len());
    assert!(
        c.rejected
            .iter()
            .all(|r| r.reason.contains("outside the trial")),
        "{:?}",
        c.rejected
    );
}

#[test]
fn one_event_only_makes_no_cycle() {
    let sim = walk();
    let mut trial = sim.trial.clone();
    let first = sim.truth.events.iter().find(|e| e.strike).unwrap();
    let clock = (trial.first_frame - 1) as f64 / trial.point_rate_hz;
    trial.events = vec![strike(
        if first.side == linkfit::model::Side::Left {
            "Left"
        } else {
            "Right"
        },
        first.time_s + clock,
    )];
    let err = cycles(&trial, lower_body(), EventChoice::File).unwrap_err();
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(matches!(err, CycleError::NoCycles { .. }), "{msg}");
    assert!(msg.contains("only one gait event"), "{msg}");
    assert!(msg.contains("two foot strikes of one foot"), "{msg}");
    let frame = (first.time_s * trial.point_rate_hz).round() as i64 + trial.first_frame as i64;
    assert!(msg.contains(&format!("frame {frame}")), "{msg}");
}

#[test]
fn two_strikes_without_a_foot_off_are_rejected_not_used() {
    let sim = walk();
    let mut trial = sim.trial.clone();
    // A second right foot strike 0.1 s after each true one: nothing says which is right.
    let extra: Vec<Event> = trial
        .events
        .iter()
        .filter(|e| e.label == "Foot Strike" && e.context == "Right")
        .map(|e| strike("Right", e.time_s + 0.1))
        .collect();
    let n_right_strikes = extra.len();
    trial.events.extend(extra);
    let c = cycles(&trial, lower_body(), EventChoice::File).unwrap();
    // No right cycle survives (every right strike has a twin), the left ones all do.
    assert!(c.side(linkfit::model::Side::Right).cycles.is_empty());
    assert!(c.side(linkfit::model::Side::Left).cycles.len() >= 3);
    let rejected_strikes = c
        .rejected
        .iter()
        .filter(|r| {
            r.event.side == linkfit::model::Side::Right && r.event.kind == EventKind::FootStrike
        })
        .count();
    assert_eq!(rejected_strikes, 2 * n_right_strikes);
    assert!(
        c.rejected
            .iter()
            .all(|r| r.reason.contains("out of the order")),
        "{:?}",
        c.rejected
    );
}

#[test]
fn nothing_to_detect_from_says_what_was_missing() {
    let sim = walk();
    let mut trial = sim.trial.clone();
    trial.events.clear();
    let model = footless();
    let err = cycles(&trial, model.clone(), EventChoice::Auto).unwrap_err();
    let msg = err.to_string();
    eprintln!("{msg}");
    assert!(msg.contains("the file holds no events"), "{msg}");
    assert!(msg.contains("no force platforms"), "{msg}");
    assert!(
        msg.contains("has no right foot") && msg.contains("declares a heel marker"),
        "{msg}"
    );
    // The pipeline: with auto the fit goes on with a note, asked for it is an error.
    let req = FitRequest::new("", "footless");
    let f = linkfit::pipeline::run_trial(&req, model.clone(), None, trial.clone(), None).unwrap();
    assert!(f.cycles.is_none());
    assert!(
        f.notes.iter().any(|n| n.contains("no gait cycles")),
        "{:?}",
        f.notes
    );
    let mut req = req;
    req.events = EventChoice::Kinematics;
    let err = linkfit::pipeline::run_trial(&req, model, None, trial, None).unwrap_err();
    assert!(err.to_string().contains("has no right foot"), "{err}");
}

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-cycles-err-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn command_line_messages() {
    let dir = out_dir("cli");
    let sim = walk();
    let mut trial = sim.trial.clone();
    let first = sim.truth.events.iter().find(|e| e.strike).unwrap();
    let clock = (trial.first_frame - 1) as f64 / trial.point_rate_hz;
    trial.events = vec![strike(
        if first.side == linkfit::model::Side::Left {
            "Left"
        } else {
            "Right"
        },
        first.time_s + clock,
    )];
    let one = dir.join("one-event.c3d");
    linkfit::io::c3d::write(&one, &trial).unwrap();
    let out = dir.join("out");
    let (ok, _, err) = run(&[
        "fit",
        one.to_str().unwrap(),
        "--model",
        "paper-lower-body",
        "--events",
        "file",
        "--out",
        out.to_str().unwrap(),
    ]);
    eprintln!("{err}");
    assert!(!ok);
    assert!(
        err.contains("one-event.c3d") && err.contains("only one gait event"),
        "{err}"
    );
    assert!(!out.join("cycles.json").exists());
    // auto: the fit is written, the cycles come from the kinematics.
    let (ok, stdout, err) = run(&[
        "fit",
        one.to_str().unwrap(),
        "--model",
        "paper-lower-body",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(stdout.contains("gait cycles:"), "{stdout}");
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("cycles.json")).unwrap()).unwrap();
    assert_eq!(js["events_from"], "auto");
    // --events none: no cycle files.
    let out2 = dir.join("none");
    let (ok, stdout, err) = run(&[
        "fit",
        one.to_str().unwrap(),
        "--model",
        "paper-lower-body",
        "--events",
        "none",
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(!stdout.contains("gait cycles:"));
    assert!(!out2.join("cycles.json").exists() && !out2.join("cycles.csv").exists());
    // A threshold that is no force.
    let (ok, _, err) = run(&[
        "fit",
        one.to_str().unwrap(),
        "--model",
        "paper-lower-body",
        "--event-threshold=-5",
        "--out",
        dir.join("neg").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("-5 N is not a positive force") && err.contains("(--event-threshold N)"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
