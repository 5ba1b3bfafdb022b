//! Model files and label maps: loading, every check's error, ordering, round trips, the shipped
//! examples against the data they are for.

mod common;

use std::path::{Path, PathBuf};

use linkfit::model::{self, labels, FrameMethod, LabelMap, ModelError, Point};

fn parse(text: &str) -> Result<linkfit::Model, ModelError> {
    model::from_toml_str(text, Path::new("test.toml"))
}

/// Parses, expects an error, returns its message.
fn error_of(text: &str) -> String {
    match parse(text) {
        Ok(m) => panic!("expected an error, got model {m:?}"),
        Err(e) => e.to_string(),
    }
}

fn assert_error(text: &str, needles: &[&str]) {
    let e = error_of(text);
    for n in needles {
        assert!(e.contains(n), "error {e:?} should contain {n:?}");
    }
}

const GOOD: &str = r#"
name = "leg"
description = "a test leg"

[[segment]]
name = "shank"
parent = "thigh"
markers = ["TT", "LM", "MM"]
frame = { triad = ["TT", "LM", "MM"] }

[[segment]]
name = "pelvis"
markers = ["RA", "LA", "RP", "LP"]
frame = { triad = ["RA", "LA", "mid(RP, LP)"] }

[[segment]]
name = "thigh"
parent = "pelvis"
markers = ["GT", "LE", "ME"]
frame = "cluster"

[[joint]]
name = "knee"
parent = "thigh"
child = "shank"
prior = "mid(LE, ME)"
"#;

#[test]
fn segments_are_reordered_parents_first_and_joints_generated() {
    let m = parse(GOOD).unwrap();
    let names: Vec<&str> = m.segments.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["pelvis", "thigh", "shank"]);
    assert_eq!(m.segments[0].parent, None);
    assert_eq!(m.segments[1].parent, Some(0));
    assert_eq!(m.segments[2].parent, Some(1));
    assert_eq!(m.segments[1].frame, FrameMethod::Cluster);
    assert_eq!(
        m.segments[0].frame,
        FrameMethod::Triad([
            Point::Marker("RA".into()),
            Point::Marker("LA".into()),
            Point::Mid(vec!["RP".into(), "LP".into()]),
        ])
    );
    // Joints in the order of their child segments; the missing one generated.
    let joints: Vec<(&str, usize, usize)> = m
        .joints
        .iter()
        .map(|j| (j.name.as_str(), j.parent, j.child))
        .collect();
    assert_eq!(joints, [("pelvis-thigh", 0, 1), ("knee", 1, 2)]);
    assert_eq!(m.joints[0].prior, None);
    assert_eq!(
        m.joints[1].prior,
        Some(Point::Mid(vec!["LE".into(), "ME".into()]))
    );
    assert_eq!(m.description, "a test leg");
    // Written back and read again: the same model.
    assert_eq!(parse(&m.to_toml()).unwrap(), m);
}

#[test]
fn toml_syntax_errors_give_line_and_column() {
    let e = error_of("name = \"x\"\n[[segment]]\nname = \"a\nmarkers = []\n");
    assert!(e.starts_with("test.toml: line 3, column"), "{e}");
}

#[test]
fn unknown_keys_are_errors() {
    let e = error_of(&GOOD.replace("prior = ", "prio = "));
    assert!(e.contains("prio") && e.contains("line 2"), "{e}");
    assert_error(&format!("{GOOD}\ncolour = 3\n"), &["colour"]);
    assert_error(
        &GOOD.replace(
            "frame = \"cluster\"",
            "frame = { triad = [\"GT\", \"LE\", \"ME\"], x = 1 }",
        ),
        &["thigh", "unknown key \"x\""],
    );
}

#[test]
fn unknown_parent_names_the_segment_and_the_line() {
    let e = error_of(&GOOD.replace("parent = \"pelvis\"", "parent = \"pelvs\""));
    assert!(e.contains("test.toml:18:"), "{e}");
    assert!(
        e.contains("segment thigh: parent \"pelvs\" is not a segment"),
        "{e}"
    );
}

#[test]
fn two_roots_and_cycles_are_errors() {
    assert_error(
        &GOOD.replacen("parent = \"thigh\"\n", "", 1),
        &["2 segments have no parent", "shank", "pelvis"],
    );
    // pelvis <- thigh <- shank, and pelvis's parent made shank: a cycle, no root.
    let cyclic = GOOD.replace(
        "name = \"pelvis\"\n",
        "name = \"pelvis\"\nparent = \"shank\"\n",
    );
    assert_error(&cyclic, &["cycle", "pelvis", "thigh", "shank"]);
    let selfish = GOOD.replace("parent = \"pelvis\"", "parent = \"thigh\"");
    assert_error(&selfish, &["cycle: thigh"]);
}

#[test]
fn frame_and_marker_errors_name_segment_and_marker() {
    assert_error(
        &GOOD.replace("[\"TT\", \"LM\", \"MM\"] }", "[\"TT\", \"LM\"] }"),
        &["segment shank", "exactly three points, this one has 2"],
    );
    assert_error(
        &GOOD.replace("[\"TT\", \"LM\", \"MM\"] }", "[\"TT\", \"LM\", \"GT\"] }"),
        &[
            "segment shank",
            "\"GT\"",
            "not a marker of shank",
            "on segment thigh",
        ],
    );
    assert_error(
        &GOOD.replace("[\"TT\", \"LM\", \"MM\"] }", "[\"TT\", \"LM\", \"LM\"] }"),
        &["segment shank", "same point"],
    );
    assert_error(
        &GOOD.replace(
            "markers = [\"TT\", \"LM\", \"MM\"]",
            "markers = [\"TT\", \"LM\", \"MM\", \"GT\"]",
        ),
        &["marker \"GT\" is on two segments", "thigh", "shank"],
    );
    assert_error(
        &GOOD.replace(
            "markers = [\"GT\", \"LE\", \"ME\"]",
            "markers = [\"GT\", \"LE\"]",
        ),
        &["segment thigh", "at least three markers, it has 2"],
    );
    assert_error(
        &GOOD.replace("frame = \"cluster\"", "frame = \"kabsch\""),
        &["segment thigh", "unknown frame method \"kabsch\""],
    );
    assert_error(
        &GOOD.replace("mid(RP, LP)", "mid(RP LP)"),
        &["segment pelvis", "\"mid(RP LP)\"", "two or more markers"],
    );
    assert_error(
        &GOOD.replace("mid(RP, LP)", "mid(RP, LP"),
        &["segment pelvis", "malformed point"],
    );
    assert_error(
        &GOOD.replace(
            "markers = [\"GT\", \"LE\", \"ME\"]",
            "markers = [\"GT\", \"LE\", \"ME\", \"LE\"]",
        ),
        &["segment thigh", "\"LE\" is listed twice"],
    );
    assert_error(
        &format!(
            "{GOOD}\n[[segment]]\nname = \"thigh\"\nmarkers = [\"A\", \"B\", \"C\"]\nframe = \"cluster\"\n"
        ),
        &["segment \"thigh\" is defined twice (lines 17 and 29)"],
    );
    assert_error("name = \"x\"\n", &["no segments"]);
    assert_error(
        &GOOD.replace("name = \"leg\"", "name = \" \""),
        &["name is empty"],
    );
}

#[test]
fn joint_errors_name_the_joint() {
    assert_error(
        &GOOD.replace("parent = \"thigh\"\nchild", "parent = \"pelvis\"\nchild"),
        &["joint knee", "shank's parent is thigh, not pelvis"],
    );
    assert_error(
        &GOOD.replace("child = \"shank\"", "child = \"shin\""),
        &["joint knee", "child \"shin\" is not a segment"],
    );
    assert_error(
        &GOOD
            .replace("child = \"shank\"", "child = \"pelvis\"")
            .replace("parent = \"thigh\"\nchild", "parent = \"shank\"\nchild"),
        &["joint knee", "child pelvis is the root"],
    );
    let twice =
        format!("{GOOD}\n[[joint]]\nname = \"knee2\"\nparent = \"thigh\"\nchild = \"shank\"\n");
    assert_error(&twice, &["joints knee and knee2 both join shank to thigh"]);
    let dup =
        format!("{GOOD}\n[[joint]]\nname = \"knee\"\nparent = \"pelvis\"\nchild = \"thigh\"\n");
    assert_error(&dup, &["joint \"knee\" is defined twice"]);
    assert_error(
        &GOOD.replace("prior = \"mid(LE, ME)\"", "prior = \"mid(LE, XX)\""),
        &["joint knee", "\"XX\", which is no marker of the model"],
    );
    assert_error(
        &GOOD.replace("prior = \"mid(LE, ME)\"", "prior = \"mid(LE, RA)\""),
        &["joint knee", "marker \"RA\" of segment pelvis"],
    );
    assert_error(
        &GOOD.replace("prior = \"mid(LE, ME)\"", "prior = \"mid(LE)\""),
        &["joint knee: prior: malformed point"],
    );
    // A generated name that collides with a declared joint.
    let clash = format!(
        "{GOOD}\n[[segment]]\nname = \"foot\"\nparent = \"shank\"\nmarkers = [\"A\", \"B\", \"C\"]\nframe = \"cluster\"\n"
    )
    .replace("name = \"knee\"", "name = \"shank-foot\"");
    assert_error(
        &clash,
        &["segment foot has no [[joint]] table", "\"shank-foot\""],
    );
}

#[test]
fn load_takes_builtin_names_and_paths() {
    assert_eq!(
        model::load("paper-right-leg").unwrap().name,
        "paper-right-leg"
    );
    match model::load("no-such-model") {
        Err(ModelError::UnknownModel(n, list)) => {
            assert_eq!(n, "no-such-model");
            assert!(list.contains("paper-right-leg-cluster"));
        }
        other => panic!("{other:?}"),
    }
    let dir = std::env::temp_dir().join(format!("linkfit-model-files-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("leg.toml");
    std::fs::write(&p, GOOD).unwrap();
    assert_eq!(model::load(p.to_str().unwrap()).unwrap().name, "leg");
    let missing = dir.join("absent.toml");
    let e = model::load(missing.to_str().unwrap()).unwrap_err();
    assert!(matches!(e, ModelError::Read { .. }), "{e}");
    assert!(e.to_string().contains("absent.toml"));
    std::fs::remove_dir_all(&dir).unwrap();
}

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples")
}

/// The marker names of a TRC file's header (its fourth line: `Frame#`, `Time`, then one name
/// per marker, each followed by two empty columns).
fn trc_marker_names(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    let line = text.lines().nth(3).unwrap();
    let cols: Vec<&str> = line.split('\t').collect();
    assert_eq!(cols[0], "Frame#");
    cols[2..]
        .iter()
        .map(|s| s.trim())
        .filter(|s| !s.is_empty())
        .map(|s| s.to_string())
        .collect()
}

#[test]
fn gait2354_example_loads_and_names_only_markers_of_the_walk() {
    let m = model::load_file(&examples().join("models/gait2354-right-leg.toml")).unwrap();
    assert_eq!(m.segments.len(), 4);
    assert_eq!(m.joints.len(), 3);
    let Some(trc) =
        common::need::data_file("opensim-models/Pipelines/Gait2354_Simbody/subject01_walk1.trc")
    else {
        return;
    };
    let names = trc_marker_names(&trc);
    assert_eq!(names.len(), 41);
    for s in &m.segments {
        for mk in &s.markers {
            assert!(
                names.contains(mk),
                "marker {mk} of {} not in the TRC",
                s.name
            );
        }
    }
}

#[test]
fn example_maps_load_and_target_paper_markers() {
    let paper = model::load("paper-right-leg").unwrap();
    let both = model::load("paper-lower-body").unwrap();
    let mut count = 0;
    for entry in std::fs::read_dir(examples().join("maps")).unwrap() {
        let p = entry.unwrap().path();
        let map = LabelMap::load(&p).unwrap_or_else(|e| panic!("{e}"));
        assert!(map.pairs.len() >= 8, "{}", p.display());
        for (from, to) in &map.pairs {
            assert!(
                paper.segment_of_marker(to).is_some() || both.segment_of_marker(to).is_some(),
                "{}: {from} -> {to} is no paper marker",
                p.display()
            );
        }
        count += 1;
    }
    assert!(count >= 3);
    // The IOR example is exactly the built-in recognition.
    let ior = LabelMap::load(&examples().join("maps/ior-right-leg.toml")).unwrap();
    let mut builtin = labels::ior_right_leg().pairs;
    builtin.sort();
    assert_eq!(ior.pairs, builtin);
}

#[test]
fn label_map_errors_and_unknown_targets() {
    let o = Path::new("map.toml");
    let m = LabelMap::from_toml_str("[labels]\n\"RASI\" = \"r-ASIS\"\n\" RGT \" = \"GT\"\n", o)
        .unwrap();
    assert_eq!(m.target("RASI"), Some("r-ASIS"));
    assert_eq!(m.target("RGT"), Some("GT"));
    for (bad, needle) in [
        ("[labels]\n\"A\" = 3\n", "line 2"),
        ("[labels]\n\"A\" = \"\"\n", "not a marker name"),
        ("[labels]\n\"\" = \"GT\"\n", "empty file label"),
        ("[lables]\n", "lables"),
        ("[labels]\n\"A\" = \"mid(B, C)\"\n", "not a marker name"),
    ] {
        let e = LabelMap::from_toml_str(bad, o).unwrap_err().to_string();
        assert!(
            e.starts_with("map.toml: ") && e.contains(needle),
            "{bad:?}: {e}"
        );
    }
    // apply: renames, reports what the model lacks and what the map sends nowhere.
    let paper = model::load("paper-right-leg").unwrap();
    let labels_in = ["RASI", "RGT", "XYZ", "R_FLE"];
    let markers =
        linkfit::Markers::new(labels_in.iter().map(|s| s.to_string()).collect(), 2).unwrap();
    let mut trial = linkfit::Trial::from_markers(markers, 100.0);
    let map = LabelMap::from_toml_str(
        "[labels]\n\"RASI\" = \"r-ASIS\"\n\"RGT\" = \"GT\"\n\"XYZ\" = \"NOPE\"\n",
        o,
    )
    .unwrap();
    let r = labels::apply(&mut trial, &paper, Some(&map)).unwrap();
    assert_eq!(trial.markers.labels(), ["r-ASIS", "GT", "XYZ", "LE"]);
    assert_eq!(r.unknown_targets, [("XYZ".to_string(), "NOPE".to_string())]);
    assert_eq!(r.found, ["r-ASIS", "GT", "LE"]);
    assert_eq!(r.missing.len(), 11);
    // Two labels onto one marker: an error naming both.
    let markers = linkfit::Markers::new(vec!["RGT".into(), "R_FTC".into()], 1).unwrap();
    let mut trial = linkfit::Trial::from_markers(markers, 100.0);
    let e = labels::apply(&mut trial, &paper, Some(&map))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("\"RGT\"") && e.contains("\"R_FTC\"") && e.contains("GT"),
        "{e}"
    );
}

#[test]
fn triad_check_flags_the_paper_pelvis_and_passes_the_others() {
    // With 1 mm of marker noise, as on a real recording: fragility is judged on the trial.
    let sim = linkfit::simulate::simulate(&linkfit::simulate::SimOptions {
        frames: 300,
        noise_sd_m: 0.001,
        ..Default::default()
    })
    .unwrap();
    let paper = model::load("paper-right-leg").unwrap();
    let c = linkfit::estimate::triad_conditions(&paper, &sim.trial);
    assert_eq!(c.len(), 4);
    assert_eq!(c[0].segment, "pelvis");
    // The simulated pelvis triangle: incenter 7.7 mm from its centroid (by hand from the
    // simulator's geometry: legs 0.1921 m, base 0.24 m, height 0.1513 m).
    assert!(
        (c[0].incenter_centroid_m - 0.0077).abs() < 0.0005,
        "{:?}",
        c[0]
    );
    assert!(c[0].warning.as_deref().unwrap().contains("fragile"));
    for other in &c[1..] {
        assert!(other.warning.is_none(), "{other:?}");
        assert!(other.incenter_centroid_m > 0.03, "{other:?}");
        assert_eq!(other.frames, 300);
    }
    let cluster = model::load("paper-right-leg-cluster").unwrap();
    assert!(linkfit::estimate::triad_conditions(&cluster, &sim.trial).is_empty());
    // A trial without the pelvis markers: the triad cannot be made, and says why.
    let markers = linkfit::Markers::new(vec!["GT".into()], 3).unwrap();
    let empty = linkfit::Trial::from_markers(markers, 100.0);
    let c = linkfit::estimate::triad_conditions(&paper, &empty);
    assert!(c[0]
        .warning
        .as_deref()
        .unwrap()
        .contains("not in the trial: r-ASIS"));
}

#[test]
fn cli_models_lists_and_shows() {
    let exe = env!("CARGO_BIN_EXE_linkfit");
    let out = std::process::Command::new(exe)
        .arg("models")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for name in model::builtin::names() {
        assert!(text.contains(name), "{text}");
    }
    assert!(
        text.contains("knee     thigh -> shank, prior mid(LE, ME)"),
        "{text}"
    );
    assert!(text.contains("frame triad GT, LE, ME"), "{text}");
    for name in model::builtin::names() {
        let out = std::process::Command::new(exe)
            .args(["models", "--show", name])
            .output()
            .unwrap();
        assert!(out.status.success());
        let shown = String::from_utf8(out.stdout).unwrap();
        let m = model::from_toml_str(&shown, Path::new("shown")).unwrap();
        assert_eq!(m, model::load(name).unwrap());
    }
    let out = std::process::Command::new(exe)
        .args(["models", "--show", "nonesuch"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no built-in model named \"nonesuch\""));
}
