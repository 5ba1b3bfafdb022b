//! Bad input to inverse dynamics gives a clear error (or warning) naming the plate, channel,
//! file or segment, and what to do — never a panic, never a zero that was not measured:
//! plate channels missing, an unknown plate type, a calibration matrix of the wrong size, loads
//! but no mass, ground-reaction times that do not cover the trial, a mass the plates disagree
//! with, a segment without inertial parameters, a `--plate` that names nothing.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use linkfit::simulate::contact::{
    simulate_contact, simulate_standing, ContactOptions, StandingOptions,
};
use linkfit::FitRequest;

fn dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-dyn-err-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Fits `trial` with `paper-right-leg` and dynamics (mass `mass`), returning the error text.
fn fit_error(trial: linkfit::Trial, mass: Option<f64>, model: &str) -> String {
    let mut req = FitRequest::new("t.c3d", model);
    req.dynamics = Some(linkfit::request::DynamicsRequest {
        mass_kg: mass,
        ..Default::default()
    });
    let model = linkfit::model::load(model).unwrap();
    match linkfit::pipeline::run_trial(&req, model, None, trial, None) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn walk() -> linkfit::Trial {
    let mut t = simulate_contact(&ContactOptions {
        walk: linkfit::simulate::SimOptions {
            frames: 900,
            ..Default::default()
        },
        plates: vec![linkfit::simulate::contact::PlateSpec { kind: 4, stance: 1 }],
        ..ContactOptions::default()
    })
    .unwrap()
    .trial;
    t.source = "walk.c3d".into();
    t
}

#[test]
fn a_plate_channel_that_is_not_wired() {
    let mut t = walk();
    t.force_platforms[0].channels[4] = None;
    let e = fit_error(t, Some(75.0), "paper-right-leg");
    eprintln!("{e}");
    assert!(e.contains("walk.c3d") && e.contains("force platform 1") && e.contains("My channel"));
    assert!(
        e.contains("entry 5 of FORCE_PLATFORM:CHANNEL")
            && e.contains("leave the plate out of the dynamics")
    );
    let mut t = walk();
    t.force_platforms[0].channels.truncate(3);
    let e = fit_error(t, Some(75.0), "paper-right-leg");
    assert!(
        e.contains("Mx channel") && e.contains("lists 3 channels"),
        "{e}"
    );
}

#[test]
fn an_unknown_plate_type_and_how_to_ignore_it() {
    let mut t = walk();
    t.force_platforms[0].kind = 7;
    let e = fit_error(t.clone(), Some(75.0), "paper-right-leg");
    eprintln!("{e}");
    assert!(
        e.contains("force platform 1")
            && e.contains("type 7")
            && e.contains("leave it out of the dynamics")
    );
    let mut req = FitRequest::new("t.c3d", "paper-right-leg");
    req.dynamics = Some(linkfit::request::DynamicsRequest {
        mass_kg: Some(75.0),
        plates: vec![linkfit::request::PlateAssignment {
            plate: 1,
            to: "none".into(),
        }],
        ..Default::default()
    });
    let model = linkfit::model::load("paper-right-leg").unwrap();
    let f = linkfit::pipeline::run_trial(&req, model, None, t, None).unwrap();
    assert!(f.dynamics.unwrap().reactions.is_empty());
}

#[test]
fn a_calibration_matrix_of_the_wrong_size() {
    let mut t = walk();
    t.force_platforms[0]
        .cal_matrix
        .as_mut()
        .unwrap()
        .truncate(30);
    let e = fit_error(t, Some(75.0), "paper-right-leg");
    eprintln!("{e}");
    assert!(e.contains("force platform 1") && e.contains("6 x 6") && e.contains("gives 30"));
}

#[test]
fn loads_but_no_mass() {
    let e = fit_error(walk(), None, "paper-right-leg");
    eprintln!("{e}");
    assert!(
        e.contains("walk.c3d")
            && e.contains("needs the body mass in kg")
            && e.contains("PROCESSING:Bodymass")
    );
}

#[test]
fn a_segment_without_inertial_parameters() {
    let text = linkfit::model::load("paper-right-leg").unwrap().to_toml();
    let i = text.find("[segment.inertia]").unwrap();
    let j = i + text[i..].find("\n\n").unwrap();
    let d = dir("inertia");
    let p = d.join("no-thigh-inertia.toml");
    std::fs::write(&p, format!("{}{}", &text[..i], &text[j..])).unwrap();
    let e = fit_error(walk(), Some(75.0), p.to_str().unwrap());
    eprintln!("{e}");
    assert!(
        e.contains("segment thigh declares no inertial parameters")
            && e.contains("[segment.inertia]")
    );
}

#[test]
fn a_plate_assignment_naming_nothing() {
    let mut req = FitRequest::new("t.c3d", "paper-right-leg");
    for (plate, to, expect) in [
        (3, "right", "has 1 force platforms"),
        (1, "tail", "no foot of the model"),
    ] {
        req.dynamics = Some(linkfit::request::DynamicsRequest {
            mass_kg: Some(75.0),
            plates: vec![linkfit::request::PlateAssignment {
                plate,
                to: to.into(),
            }],
            ..Default::default()
        });
        let model = linkfit::model::load("paper-right-leg").unwrap();
        let e = linkfit::pipeline::run_trial(&req, model, None, walk(), None)
            .unwrap_err()
            .to_string();
        eprintln!("{e}");
        assert!(
            e.contains(&format!("plate {plate} assigned to {to}")) && e.contains(expect),
            "{e}"
        );
    }
}

#[test]
fn a_mass_the_plates_disagree_with_is_a_warning_with_both_figures() {
    // The standing subject weighs 75 kg on the plates.
    let sim = simulate_standing(&StandingOptions::default()).unwrap();
    let mut req = FitRequest::new("standing.c3d", "paper-lower-body");
    req.dynamics = Some(linkfit::request::DynamicsRequest {
        mass_kg: Some(60.0),
        ..Default::default()
    });
    // A still trial leaves Step 2's centres undetermined; inverse dynamics runs all the same.
    let model = linkfit::model::load("paper-lower-body").unwrap();
    let f = linkfit::pipeline::run_trial(&req, model, None, sim.trial, None).unwrap();
    let d = f.dynamics.unwrap();
    let w: Vec<&String> = d
        .warnings
        .iter()
        .filter(|w| w.contains("disagrees"))
        .collect();
    eprintln!("{w:?}");
    assert_eq!(w.len(), 1, "{:?}", d.warnings);
    assert!(
        w[0].contains("60.0 kg") && w[0].contains("75.0 kg"),
        "{}",
        w[0]
    );
}

fn gait2354() -> Option<PathBuf> {
    common::need::data_file("opensim-models/Pipelines/Gait2354_Simbody")
}

#[test]
fn ground_reactions_that_do_not_cover_the_trial() {
    let Some(g) = gait2354() else { return };
    let d = dir("grf");
    // The first second of the ground reactions only.
    let text = std::fs::read_to_string(g.join("subject01_walk1_grf.mot")).unwrap();
    let (head, rows) = text.split_once("endheader").unwrap();
    let mut lines = rows.lines().filter(|l| !l.trim().is_empty());
    let labels = lines.next().unwrap();
    let kept: Vec<&str> = lines
        .filter(|l| l.split_whitespace().next().unwrap().parse::<f64>().unwrap() <= 1.0)
        .collect();
    let short = d.join("short_grf.mot");
    std::fs::write(
        &short,
        format!("{head}endheader\n{labels}\n{}\n", kept.join("\n")),
    )
    .unwrap();
    let model =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/gait2354-lower-body.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(["fit"])
        .arg(g.join("subject01_walk1.trc"))
        .arg("--model")
        .arg(&model)
        .arg("--static")
        .arg(g.join("subject01_static.trc"))
        .args(["--dynamics", "--mass", "72.6", "--grf"])
        .arg(&short)
        .arg("--grf-setup")
        .arg(g.join("subject01_walk1_grf.xml"))
        .arg("--out")
        .arg(d.join("fit"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    eprintln!("{e}");
    assert_eq!(out.status.code(), Some(1));
    assert!(
        e.contains("short_grf.mot")
            && e.contains("do not cover the trial")
            && e.contains("0.0000-1.0000 s"),
        "{e}"
    );
    // And a setup naming a column the data file lacks.
    let setup = std::fs::read_to_string(g.join("subject01_walk1_grf.xml")).unwrap();
    let bad = d.join("bad.xml");
    std::fs::write(&bad, setup.replace("1_ground_force_p", "2_ground_force_p")).unwrap();
    let e = linkfit::io::grf::read_external_loads(&g.join("subject01_walk1_grf.mot"), &bad)
        .unwrap_err()
        .to_string();
    eprintln!("{e}");
    assert!(
        e.contains("subject01_walk1_grf.mot")
            && e.contains("no column 2_ground_force_px")
            && e.contains("left")
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_command_line_adds_the_flags_for_the_mass_and_the_plates() {
    let d = dir("cli-flags");
    let good = d.join("walk.c3d");
    linkfit::io::write_trial(&good, &walk()).unwrap();
    let mut t = walk();
    t.force_platforms[0].kind = 7;
    let bad = d.join("type7.c3d");
    linkfit::io::write_trial(&bad, &t).unwrap();
    assert!(!linkfit::io::read_trial(&bad)
        .unwrap()
        .force_platforms
        .is_empty());
    let run = |path: &Path, args: &[&str], out: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_linkfit"))
            .arg("fit")
            .arg(path)
            .args(["--model", "paper-right-leg", "--dynamics"])
            .args(args)
            .arg("--out")
            .arg(d.join(out))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = run(&bad, &["--mass", "75"], "a");
    assert!(
        e.contains("type 7") && e.contains("leave it out of the dynamics (--plate 1=none)"),
        "{e}"
    );
    let e = run(&good, &[], "b");
    assert!(
        e.contains("needs the body mass in kg") && e.contains("(--mass KG)"),
        "{e}"
    );
    let e = run(&good, &["--mass", "75", "--plate", "1=tail"], "c");
    assert!(
        e.contains("plate 1 assigned to tail") && e.contains("(--plate N=SIDE)"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}
