//! The conventional gait model's machinery in the model language: the virtual points of
//! `examples/models/cgm1-virtual-points.toml` (Davis's hip centres, the chord function's knee
//! and ankle centres, with the knee alignment device's wand rotations and ankle ab/adduction)
//! reproduce the built-in `cgm1-lower-body` recipe's centres on corpus trials — whose built-in
//! angles equal Vicon's stored ones (tests/cgm_corpus.rs) — to 1e-9 mm; its clinical
//! conventions, progression frame, feet (projected and levelled points, static offsets) and
//! ankles (a joint's own proximal frame) give the built-in's angles to 1e-9°; a subject file
//! holds the static offsets and the measurements of the points, so that a fit with it gives the
//! angles of the fit with the static trial; and a model file's bad points, offsets and frames
//! (and a subject file's bad measurements) are refused with their reason.

mod common;

use linkfit::estimate::cgm::find_marker;
use linkfit::pipeline;
use linkfit::request::FitRequest;

fn example() -> String {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/models/cgm1-virtual-points.toml")
        .display()
        .to_string()
}

/// A fit of `path` by `model` with the subject measurements `params` (`Name=value`) and, if
/// any, the static trial `static_trial`.
fn request(path: &str, model: &str, params: &[&str], static_trial: Option<String>) -> FitRequest {
    let mut req = FitRequest::new(path, model);
    req.subject_params = params.iter().map(|p| p.to_string()).collect();
    req.static_trial = static_trial;
    req
}

/// Three walks of the data folder fitted with their static trials, as `(name, motion trial,
/// static trial, measurements)`.
const WALKS_WITH_STATICS: [(&str, &str, Option<&str>, &[&str]); 3] = [
    (
        "pyCGM Movement_trial",
        "pyCGM/SampleData/Test_Files/Movement_trial.c3d",
        Some("pyCGM/SampleData/Test_Files/Static_trial.c3d"),
        &[],
    ),
    (
        "BTKData PiG 3_FF",
        "BTKData/Input/C3DSamples/PiG/PiG_Motion3_FF.c3d",
        Some("BTKData/Input/C3DSamples/PiG/PiG_Calibration3_FF.c3d"),
        &["FlatFoot=1"],
    ),
    (
        "kineticstoolkit walk (KAD, torsion)",
        "kineticstoolkit/data/walk.c3d",
        None,
        &["MarkerDiameter=9.5"],
    ),
];

#[test]
fn virtual_points_reproduce_the_recipes_centres() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let mut md = String::from("| trial | centre | frames | max |Δ| vs built-in (mm) | max |Δ| vs Vicon's bone origin (mm) |\n|---|---|---:|---:|---:|\n");
    for (name, file, params) in [
        (
            "kineticstoolkit walk (KAD, torsion)",
            "kineticstoolkit/data/walk.c3d",
            &["MarkerDiameter=9.5"][..],
        ),
        (
            "pyCGM Movement_trial",
            "pyCGM/SampleData/Test_Files/Movement_trial.c3d",
            &[][..],
        ),
        (
            "BTKData PiG 3_FF",
            "BTKData/Input/C3DSamples/PiG/PiG_Motion3_FF.c3d",
            &[][..],
        ),
    ] {
        let path = root.join(file).display().to_string();
        let builtin = request(&path, "cgm1-lower-body", params, None);
        let b = pipeline::run(&builtin).unwrap_or_else(|e| panic!("{name}: {e}"));
        let run = &b.conventional.as_ref().unwrap().run;
        let generic = request(&path, &example(), params, None);
        let g = pipeline::run(&generic).unwrap_or_else(|e| panic!("{name}: {e}"));
        let tr = &g.trial;
        for (i, side) in ["L", "R"].iter().enumerate() {
            for (k, centre) in ["HJC", "KJC", "AJC"].iter().enumerate() {
                let label = format!("{side}{centre}");
                let idx = find_marker(tr.markers.labels(), &label).unwrap();
                let (mut worst, mut n) = (0.0f64, 0usize);
                for (t, f) in run.frames.iter().enumerate() {
                    let want = [f.hjc, f.kjc, f.ajc][k][i];
                    match (want, tr.markers.get(t, idx)) {
                        (Some(a), Some(b)) => {
                            worst = worst.max((a - b).norm() * 1e3);
                            n += 1;
                        }
                        (None, None) => {}
                        (a, b) => panic!("{name} {label} frame {t}: {a:?} vs {b:?}"),
                    }
                }
                assert!(n > 100, "{name} {label}: {n} frames");
                assert!(worst <= 1e-9, "{name} {label}: {worst} mm");
                // Vicon's own centres where the file stores its bones: the femur's origin is
                // the knee centre, the tibia's the ankle centre (PELO: mid-hips).
                let bone = [None, Some("FEO"), Some("TIO")][k]
                    .and_then(|b| find_marker(tr.markers.labels(), &format!("{side}{b}")));
                let vicon = match bone {
                    Some(bi) => {
                        let mut w = 0.0f64;
                        for t in 0..tr.n_frames() {
                            if let (Some(a), Some(b)) =
                                (tr.markers.get(t, bi), tr.markers.get(t, idx))
                            {
                                w = w.max((a - b).norm() * 1e3);
                            }
                        }
                        assert!(w < 0.01, "{name} {label} vs Vicon's bone: {w} mm");
                        format!("{w:.4}")
                    }
                    None => "–".into(),
                };
                md.push_str(&format!(
                    "| {name} | {label} | {n} | {worst:.1e} | {vicon} |\n"
                ));
            }
        }
    }
    common::need::tell(&md);
}

#[test]
fn bad_points_are_refused_with_their_reason() {
    let load = |points: &str| {
        let text = format!(
            "name = \"x\"\n{points}\n[[segment]]\nname = \"a\"\nmarkers = [\"A\", \"B\", \"C\"]\nframe = \"cluster\"\n"
        );
        linkfit::model::file::from_toml_str(&text, std::path::Path::new("m.toml"))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    assert!(load("[[point]]\nname = \"K\"\nchord = { marker = \"A\", proximal = \"B\", wand = \"C\", width = \"LKneeWidth\" }").is_ok());
    let e = load("[[point]]\nname = \"K\"\nchord = { marker = \"A\", proximal = \"B\", wand = \"C\", width = \"KneeWidth\" }").unwrap_err();
    assert!(e.contains("not a length measurement"), "{e}");
    let e = load("[[point]]\nname = \"K\"\nchord = { marker = \"A\", proximal = \"B\", wand = \"C\", width = \"LKneeWidth\", rotation = \"LThighRotation\" }").unwrap_err();
    assert!(e.contains("needs side"), "{e}");
    let e = load("[[point]]\nname = \"K\"\nchord = { marker = \"A\", proximal = \"H\", wand = \"C\", width = \"LKneeWidth\" }\n[[point]]\nname = \"H\"\ndavis = { side = \"left\", asis = [\"A\", \"B\"], posterior = [\"C\"] }").unwrap_err();
    assert!(e.contains("defined at or after it"), "{e}");
    let turn = |rest: &str| {
        format!(
            "[[point]]\nname = \"T\"\nturn = {{ point = \"A\", from = \"B\", to = \"C\", {rest} }}"
        )
    };
    assert!(load(&turn("angle = \"LTibialTorsion\", sign = 1")).is_ok());
    let e = load(&turn("angle = \"LKneeWidth\", sign = 1")).unwrap_err();
    assert!(e.contains("not an angle measurement"), "{e}");
    let e = load(&turn("angle = \"LTibialTorsion\", sign = 2")).unwrap_err();
    assert!(e.contains("sign must be 1 or -1"), "{e}");
    let project = |normal: &str| {
        format!("[[point]]\nname = \"P\"\nproject = {{ point = \"A\", through = \"B\", normal = {normal} }}")
    };
    assert!(load(&project("[\"B\", \"C\"]")).is_ok());
    let e = load(&project("[\"C\", \"C\"]")).unwrap_err();
    assert!(
        e.contains("point P: the normal's two points are the same (C)"),
        "{e}"
    );
    let level = |rest: &str| {
        format!("[[point]]\nname = \"H\"\nlevel = {{ point = \"A\", to = \"B\"{rest} }}")
    };
    assert!(load(&level("")).is_ok());
    assert!(load(&level(", raise = \"LSoleDelta\", when = \"FlatFoot\"")).is_ok());
    let e = load(&level(", raise = \"LAnkleAbAdd\"")).unwrap_err();
    assert!(
        e.contains("point H: raise \"LAnkleAbAdd\" is not a length measurement"),
        "{e}"
    );
    let e = load(&level(", when = \"Bodymass\"")).unwrap_err();
    assert!(e.contains("is not an option measurement (FlatFoot)"), "{e}");
    let e = load(&level(", lift = \"LSoleDelta\"")).unwrap_err();
    assert!(e.contains("unknown field `lift`"), "{e}");
    let e = load("[[point]]\nname = \"K\"").unwrap_err();
    assert!(e.contains("exactly one of"), "{e}");
    let e = load("[[point]]\nname = \"H\"\ndavis = { side = \"left\", asis = [\"A\", \"B\"], posterior = [] }").unwrap_err();
    assert!(e.contains("posterior"), "{e}");
}

/// Plug-in Gait's uncorrected foot in the language: x from the ankle centre to the toe, z
/// across the torsioned shank through a `project` point (the turned ankle marker projected
/// onto the plane through the ankle centre perpendicular to the shank's long axis). Its frames
/// equal the built-in's uncorrected feet (`CgmFrame::foot_uncorrected` in linkfit's axes) on
/// a trial with tibial torsion; and a `level`led point is its point at the other's height.
#[test]
fn a_projection_states_plug_in_gaits_uncorrected_foot() {
    use linkfit::estimate::cgm::to_design_axes;
    let Some(root) = common::need::data_dir() else {
        return;
    };
    // The example's feet without their static offsets (the uncorrected feet), the right
    // foot's link point raised by the sole delta.
    let text = std::fs::read_to_string(example()).unwrap();
    let mut model = String::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with('[') {
            skip = line == "[segment.anatomical.static_offset]";
        }
        if !skip {
            model.push_str(line);
            model.push('\n');
        }
    }
    let model = model.replacen(
        "level = { point = \"RAJC\", to = \"RTOE\" }",
        "level = { point = \"RAJC\", to = \"RTOE\", raise = \"RSoleDelta\" }",
        1,
    );
    assert!(!model.contains("reference = ") && model.contains("RSoleDelta\" }"));
    let dir = std::env::temp_dir().join(format!("linkfit-cgm-foot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = dir.join("feet.toml");
    std::fs::write(&m, &model).unwrap();
    let path = root
        .join("kineticstoolkit/data/walk.c3d")
        .display()
        .to_string();
    let params = vec![
        "MarkerDiameter=9.5".to_string(),
        "RSoleDelta=12".to_string(),
    ];
    let mut breq = FitRequest::new(path.clone(), "cgm1-lower-body");
    breq.subject_params = params.clone();
    let b = pipeline::run(&breq).unwrap();
    let run = &b.conventional.as_ref().unwrap().run;
    let mut greq = FitRequest::new(path, m.display().to_string());
    greq.subject_params = params;
    let g = pipeline::run(&greq).unwrap();
    let kin = g.kinematics.as_ref().unwrap();
    let tr = &g.trial;
    let mut md = String::from("| foot | frames | max |Δ| axes vs the built-in's uncorrected foot | origin (mm) |\n|---|---:|---:|---:|\n");
    for (i, name) in ["l_foot", "r_foot"].iter().enumerate() {
        let seg = kin.segments.iter().find(|s| s.name == *name).unwrap();
        let (mut worst, mut wo, mut n) = (0.0f64, 0.0f64, 0usize);
        for (t, f) in run.frames.iter().enumerate() {
            match (f.foot_uncorrected[i], seg.poses.pose(t)) {
                (Some(u), Some(p)) => {
                    worst = worst.max((to_design_axes(&u.rotation, true) - p.rotation).amax());
                    wo = wo.max((u.origin - p.origin).norm() * 1e3);
                    n += 1;
                }
                (None, None) => {}
                (a, b) => panic!("{name} frame {t}: {a:?} vs {b:?}"),
            }
        }
        assert!(
            n > 100 && worst < 1e-12 && wo < 1e-9,
            "{name}: {worst} {wo} mm over {n}"
        );
        md.push_str(&format!("| {name} | {n} | {worst:.1e} | {wo:.1e} |\n"));
        // The levelled point: the ankle centre at the toe's height (+ the sole delta).
        let side = ["L", "R"][i];
        let lv = tr.markers.index_of(&format!("{side}AJC_TOE")).unwrap();
        let toe = find_marker(tr.markers.labels(), &format!("{side}TOE")).unwrap();
        let ajc = tr.markers.index_of(&format!("{side}AJC")).unwrap();
        let raise = [0.0, 0.012][i];
        for t in 0..tr.n_frames() {
            if let (Some(l), Some(o), Some(a)) = (
                tr.markers.get(t, lv),
                tr.markers.get(t, toe),
                tr.markers.get(t, ajc),
            ) {
                assert!((l.z - o.z - raise).abs() < 1e-12 && (l.xy() - a.xy()).norm() == 0.0);
            }
        }
    }
    common::need::tell(&md);
}

/// A trial without a measurement a point needs, or without an input marker: the error names
/// the point and what is missing.
#[test]
fn a_point_without_its_inputs_is_a_clear_error() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    // Static_trial.c3d: Plug-in Gait markers; its PROCESSING holds the widths. Drop them.
    let dir = std::env::temp_dir().join(format!("linkfit-cgm-lang-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = root.join("pyCGM/SampleData/Test_Files/Movement_trial.c3d");
    let mut rec = linkfit::io::read(&src).unwrap();
    let mut params = rec.c3d.take().unwrap();
    params.remove_group("PROCESSING");
    let bare = dir.join("bare.c3d");
    linkfit::io::c3d::write_with_parameters(&bare, &rec.trial, Some(&params)).unwrap();
    let req = FitRequest::new(bare.display().to_string(), example());
    let e = pipeline::run(&req).unwrap_err().to_string();
    assert!(
        e.contains("virtual point LHJC needs the measurement LLegLength"),
        "{e}"
    );
    let mut req = FitRequest::new(src.display().to_string(), example());
    req.map = None;
    let mut rec = linkfit::io::read(&src).unwrap();
    let i = rec
        .trial
        .markers
        .index_of("LTHI")
        .or_else(|| find_marker(rec.trial.markers.labels(), "LTHI"))
        .unwrap();
    rec.trial.markers.rename(i, "LTHIGH".into());
    let no_thi = dir.join("nothi.c3d");
    linkfit::io::c3d::write_with_parameters(&no_thi, &rec.trial, rec.c3d.as_ref()).unwrap();
    req.trial = no_thi.display().to_string();
    let e = pipeline::run(&req).unwrap_err().to_string();
    assert!(e.contains("virtual point LKJC needs marker LTHI"), "{e}");
}

/// The `clinical` convention of the model language states Plug-in Gait's: applied to the
/// built-in's own segment frames (in linkfit's axes), Cardan z-x-y with Plug-in Gait's signs
/// gives its hip and knee angles, z-y-x its ankle's, to 1e-9° on corpus trials (angles equal
/// to Vicon's stored ones, tests/cgm_corpus.rs). And a model file written in the language
/// (virtual points, cluster frames, the convention) comes close to Vicon's angles.
#[test]
fn the_clinical_convention_states_plug_in_gaits_angles() {
    use linkfit::estimate::angles::convention_angles;
    use linkfit::model::cardan::{AngleWrap, ClinicalConvention};
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let conv = |seq: &str, signs: [f64; 3], order: [usize; 3]| ClinicalConvention {
        sequence: seq.into(),
        signs,
        order,
        offset_deg: [0.0; 3],
        wrap: AngleWrap::Vicon,
        point: None,
    };
    let mut md = String::from(
        "| trial | joint | frames | max |Δ| vs the built-in (°) |\n|---|---|---:|---:|\n",
    );
    for (name, file, st, params) in WALKS_WITH_STATICS {
        let static_trial = st.map(|s| root.join(s).display().to_string());
        let req = request(
            &root.join(file).display().to_string(),
            "cgm1-lower-body",
            params,
            static_trial,
        );
        let f = pipeline::run(&req).unwrap_or_else(|e| panic!("{name}: {e}"));
        let cg = f.conventional.as_ref().unwrap();
        let torsion = cg.subject.tibial_torsion_rad.iter().any(|t| *t != 0.0);
        let kin = f.kinematics.as_ref().unwrap();
        for (i, s) in [-1.0, 1.0].into_iter().enumerate() {
            let seg = |k: usize| &kin.segments[1 + 3 * i + k - 1].poses;
            let pelvis = &kin.segments[0].poses;
            let mut joints = vec![
                (
                    "hip",
                    1usize,
                    convention_angles(pelvis, seg(1), &conv("zxy", [1.0, s, s], [0, 1, 2])),
                ),
                (
                    "knee",
                    2,
                    convention_angles(seg(1), seg(2), &conv("zxy", [-1.0, s, s], [0, 1, 2])),
                ),
            ];
            // Plug-in Gait's ankle takes the shank as the ankle axis places it; the fit's shank
            // is the tibia turned back by the torsion, the same without torsion.
            if !torsion {
                joints.push((
                    "ankle",
                    3,
                    convention_angles(seg(2), seg(3), &conv("zyx", [1.0, -s, s], [0, 2, 1])),
                ));
            }
            for (jn, k, got) in joints {
                let want = &cg.run.angles_deg[i][k];
                let (mut worst, mut n) = (0.0f64, 0usize);
                for (g, w) in got.iter().zip(want) {
                    match (g, w) {
                        (Some(g), Some(w)) => {
                            for c in 0..3 {
                                let d = g[c].to_degrees() - w[c];
                                worst = worst.max(d.abs());
                            }
                            n += 1;
                        }
                        (None, None) => {}
                        _ => panic!("{name} {jn}: one present, the other missing"),
                    }
                }
                assert!(
                    n > 100 && worst < 1e-9,
                    "{name} {}{jn}: {worst}° over {n}",
                    ["L", "R"][i]
                );
                md.push_str(&format!(
                    "| {name} | {}{jn} | {n} | {worst:.1e} |\n",
                    ["L", "R"][i]
                ));
            }
        }
    }
    // The example model file (virtual points, per-frame anatomical frames, the convention):
    // its hip and knee clinical columns are Plug-in Gait's, on trials without tibial torsion.
    md.push_str("\nThe example model file's hip and knee clinical columns against the built-in's Plug-in Gait angles and Vicon's stored ones:\n\n| trial | joint | frames | max |Δ| vs built-in (°) | RMS vs Vicon X / Y / Z (°) |\n|---|---|---:|---:|---|\n");
    for (name, file, params) in [
        (
            "pyCGM Movement_trial",
            "pyCGM/SampleData/Test_Files/Movement_trial.c3d",
            &[][..],
        ),
        (
            "BTKData PiG FlatFoot-Full",
            "BTKData/Input/C3DSamples/PiG/PiG_Motion-FlatFoot-Full.c3d",
            &["MarkerDiameter=16"][..],
        ),
        (
            "kineticstoolkit walk (KAD, torsion)",
            "kineticstoolkit/data/walk.c3d",
            &["MarkerDiameter=9.5"][..],
        ),
    ] {
        let path = root.join(file).display().to_string();
        let breq = request(&path, "cgm1-lower-body", params, None);
        let b = pipeline::run(&breq).unwrap();
        let run = &b.conventional.as_ref().unwrap().run;
        if name.contains("torsion") {
            // The `turn` points matter here: the trial's torsion is not zero.
            let tt = b.conventional.as_ref().unwrap().subject.tibial_torsion_rad;
            assert!(tt.iter().all(|t| t.abs() > 1e-3), "{name}: torsion {tt:?}");
        }
        let greq = request(&path, &example(), params, None);
        let g = pipeline::run(&greq).unwrap();
        let kin = g.kinematics.as_ref().unwrap();
        let tr = &g.trial;
        let to_deg = 1.0 / tr.units.to_metres();
        for j in &kin.joints {
            let (side, k, label) = match j.name.as_str() {
                "l_hip" => (0, 1, "LHipAngles"),
                "r_hip" => (1, 1, "RHipAngles"),
                "l_knee" => (0, 2, "LKneeAngles"),
                "r_knee" => (1, 2, "RKneeAngles"),
                // The ankles: the_feet_state_plug_in_gaits_ankle_and_foot_progression_angles.
                _ => continue,
            };
            let want = &run.angles_deg[side][k];
            let idx = find_marker(tr.markers.labels(), label);
            let (mut worst, mut n) = (0.0f64, 0usize);
            let mut sum = [0.0; 3];
            let mut nv = 0usize;
            for (t, w) in want.iter().enumerate().take(tr.n_frames()) {
                let c = j.clinical(t, kin.sequence);
                match (c, *w) {
                    (Some(c), Some(w)) => {
                        for q in 0..3 {
                            let d = c[q].to_degrees() - w[q];
                            worst = worst.max(d.abs());
                        }
                        n += 1;
                    }
                    (None, None) => {}
                    (a, b) => panic!("{name} {} frame {t}: {a:?} vs {b:?}", j.name),
                }
                if let (Some(c), Some(v)) = (c, idx.and_then(|i| tr.markers.get(t, i))) {
                    for q in 0..3 {
                        let d = c[q].to_degrees() - v[q] * to_deg;
                        sum[q] += d * d;
                    }
                    nv += 1;
                }
            }
            assert!(
                n > 100 && worst < 1e-9,
                "{name} {}: {worst}° over {n} frames",
                j.name
            );
            let rms = sum.map(|s| (s / nv.max(1) as f64).sqrt());
            let vicon = if nv == 0 {
                "– (no stored angles)".to_string()
            } else {
                format!("{:.5} / {:.5} / {:.5}", rms[0], rms[1], rms[2])
            };
            md.push_str(&format!(
                "| {name} | {} | {n} | {worst:.1e} | {vicon} |\n",
                j.name
            ));
        }
    }
    common::need::tell(&md);
}

/// The example model prints in the model format (`linkfit models --show`) and reads back to
/// the same model: points, per-frame frames and conventions included.
#[test]
fn the_example_prints_and_reads_back() {
    let m = linkfit::model::load(&example()).unwrap();
    assert_eq!(m.points.len(), 14);
    assert!(m.joints.iter().all(|j| j.clinical.is_some()));
    assert!(m
        .segments
        .iter()
        .all(|s| s.anatomical.as_ref().is_some_and(|a| a.per_frame)));
    let text = m.to_toml();
    let back = linkfit::model::file::from_toml_str(&text, std::path::Path::new("back.toml"))
        .unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(back, m);
    // A per-frame frame names no joint centre; a convention needs a kind.
    let bad = text.replacen("origin = \"LHJC\"", "origin = \"joint(l_hip)\"", 1);
    let e = linkfit::model::file::from_toml_str(&bad, std::path::Path::new("b.toml")).unwrap_err();
    assert!(
        e.to_string()
            .contains("per-frame frame is built from the trial's points"),
        "{e}"
    );
    let bad = text.replacen("kind = \"knee\"\n", "", 1);
    let e = linkfit::model::file::from_toml_str(&bad, std::path::Path::new("b.toml")).unwrap_err();
    assert!(
        e.to_string()
            .contains("names its columns by the joint's kind"),
        "{e}"
    );
    let bad = text.replacen("sequence = \"zxy\"", "sequence = \"zzy\"", 1);
    let e = linkfit::model::file::from_toml_str(&bad, std::path::Path::new("b.toml")).unwrap_err();
    assert!(e.to_string().contains("is not one of xyz"), "{e}");
}

/// The example's `[progression]`: its pelvis angles (the pelvis in the trial's progression
/// frame) equal the built-in's Plug-in Gait pelvis angles — Vicon's — on corpus trials walking
/// along different lab axes; and the convention with the progression frame, applied to the
/// built-in's own feet, gives its foot progression angles. Bad tables are refused.
#[test]
fn the_progression_frame_states_plug_in_gaits_pelvis_angles() {
    use linkfit::model::cardan::{AngleWrap, ClinicalConvention};
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let mut md = String::from("| trial | angle | forward | frames | max |Δ| vs built-in (°) | RMS vs Vicon X / Y / Z (°) |\n|---|---|---|---:|---:|---|\n");
    for (name, file, st, params) in WALKS_WITH_STATICS {
        let path = root.join(file).display().to_string();
        let static_trial = st.map(|s| root.join(s).display().to_string());
        let breq = request(&path, "cgm1-lower-body", params, static_trial);
        let b = pipeline::run(&breq).unwrap_or_else(|e| panic!("{name}: {e}"));
        let cg = b.conventional.as_ref().unwrap();
        let run = &cg.run;
        let greq = request(&path, &example(), params, None);
        let g = pipeline::run(&greq).unwrap_or_else(|e| panic!("{name}: {e}"));
        let prog = g.kinematics.as_ref().unwrap().progression.as_ref().unwrap();
        // The same lab axes as the built-in's (forward, up, right = forward × up).
        let rg = run.progression;
        let want = nalgebra::Matrix3::from_columns(&[
            rg.column(0).into_owned(),
            rg.column(2).into_owned(),
            -rg.column(1),
        ]);
        assert!(
            (prog.frame - want).norm() == 0.0,
            "{name}: {} vs {want}",
            prog.frame
        );
        let fwd = prog.frame.column(0);
        let fwd = format!("({:+.0}, {:+.0}, {:+.0})", fwd.x, fwd.y, fwd.z);
        let tr = &g.trial;
        let to_deg = 1.0 / tr.units.to_metres();
        let compare = |label: &str, got: &[Option<[f64; 3]>], want: &[Option<[f64; 3]>]| {
            let (mut worst, mut n) = (0.0f64, 0usize);
            for (t, (c, w)) in got.iter().zip(want).enumerate() {
                match (c, w) {
                    (Some(c), Some(w)) => {
                        for q in 0..3 {
                            let d = c[q].to_degrees() - w[q];
                            worst = worst.max(d.abs());
                        }
                        n += 1;
                    }
                    (None, None) => {}
                    (a, b) => panic!("{name} {label} frame {t}: {a:?} vs {b:?}"),
                }
            }
            assert!(n > 100 && worst < 1e-9, "{name} {label}: {worst}° over {n}");
            let idx = find_marker(tr.markers.labels(), label);
            let (mut sum, mut nv) = ([0.0; 3], 0usize);
            for (t, c) in got.iter().enumerate() {
                if let (Some(c), Some(v)) = (c, idx.and_then(|i| tr.markers.get(t, i))) {
                    for q in 0..3 {
                        let d = c[q].to_degrees() - v[q] * to_deg;
                        sum[q] += d * d;
                    }
                    nv += 1;
                }
            }
            let vicon = if nv == 0 {
                "– (no stored angles)".to_string()
            } else {
                let r = sum.map(|s| (s / nv as f64).sqrt());
                format!("{:.5} / {:.5} / {:.5}", r[0], r[1], r[2])
            };
            (n, worst, vicon)
        };
        for (i, side) in ["L", "R"].iter().enumerate() {
            let label = format!("{side}PelvisAngles");
            let a = prog.angles.iter().find(|a| a.name == label).unwrap();
            let (n, worst, vicon) = compare(&label, &a.values, &run.angles_deg[i][0]);
            md.push_str(&format!(
                "| {name} | {label} | {fwd} | {n} | {worst:.1e} | {vicon} |\n"
            ));
            // Foot progression: the built-in's own feet (linkfit's axes) in the same frame.
            let s = [-1.0, 1.0][i];
            let conv = ClinicalConvention {
                sequence: "zyx".into(),
                signs: [-1.0, s, s],
                order: [0, 2, 1],
                offset_deg: [-90.0, 0.0, 0.0],
                wrap: AngleWrap::Vicon,
                point: None,
            };
            let lab = linkfit::estimate::SegmentFrames {
                poses: vec![
                    Ok(linkfit::estimate::Pose {
                        origin: nalgebra::Vector3::zeros(),
                        rotation: prog.frame,
                    });
                    tr.n_frames()
                ],
            };
            let kin = b.kinematics.as_ref().unwrap();
            let foot = &kin.segments[3 + 3 * i].poses;
            let got = linkfit::estimate::angles::convention_angles(&lab, foot, &conv);
            let label = format!("{side}FootProgressAngles");
            let (n, worst, vicon) = compare(&label, &got, &run.angles_deg[i][4]);
            md.push_str(&format!(
                "| {name} | {label} (built-in feet) | {fwd} | {n} | {worst:.1e} | {vicon} |\n"
            ));
        }
    }
    common::need::tell(&md);
    // Bad tables.
    let text = std::fs::read_to_string(example()).unwrap();
    let load = |t: &str| {
        linkfit::model::file::from_toml_str(t, std::path::Path::new("p.toml"))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    // (an edit of the file, what the error says)
    for (from, to, says) in [
        (
            "segment = \"pelvis\"\nclinical",
            "segment = \"pelvic\"\nclinical",
            "no segment named \"pelvic\"",
        ),
        (
            "facing = { from = [\"LPSI\", \"RPSI\"]",
            "facing = { from = []",
            "facing needs markers",
        ),
        (
            "name = \"RPelvisAngles\"",
            "name = \"LPelvisAngles\"",
            "defined twice",
        ),
    ] {
        let e = load(&text.replacen(from, to, 1)).unwrap_err();
        assert!(e.contains(says), "{from} -> {to}: {e}");
    }
    // A wrap that is not one of the two.
    let e = load(&text.replacen(
        "signs = [1, -1, -1], wrap = \"vicon\"",
        "signs = [1, -1, -1], wrap = \"sometimes\"",
        1,
    ))
    .unwrap_err();
    assert!(
        e.contains("sometimes") && e.contains("none") && e.contains("vicon"),
        "{e}"
    );
}

/// The largest |Δ| (degrees; not modulo 360: the conventions continue as Vicon's) between two
/// series of angle triples (the first in
/// radians, the second in degrees) and the number of frames compared; panics where one is
/// present and the other missing.
fn worst_deg(what: &str, got: &[Option<[f64; 3]>], want: &[Option<[f64; 3]>]) -> (f64, usize) {
    let (mut worst, mut n) = (0.0f64, 0usize);
    for (t, (c, w)) in got.iter().zip(want).enumerate() {
        match (c, w) {
            (Some(c), Some(w)) => {
                for q in 0..3 {
                    let d = c[q].to_degrees() - w[q];
                    worst = worst.max(d.abs());
                }
                n += 1;
            }
            (None, None) => {}
            (a, b) => panic!("{what} frame {t}: {a:?} vs {b:?}"),
        }
    }
    (worst, n)
}

/// The largest RMS (°) over X, Y, Z of `got` (rad) against the angles Vicon stored in the trial
/// as point `label`, when it stores them.
fn vicon_rms(tr: &linkfit::Trial, label: &str, got: &[Option<[f64; 3]>]) -> Option<f64> {
    let idx = find_marker(tr.markers.labels(), label)?;
    let to_deg = 1.0 / tr.units.to_metres();
    let (mut sum, mut n) = ([0.0; 3], 0usize);
    for (t, c) in got.iter().enumerate() {
        if let (Some(c), Some(v)) = (c, tr.markers.get(t, idx)) {
            for q in 0..3 {
                let d = c[q].to_degrees() - v[q] * to_deg;
                sum[q] += d * d;
            }
            n += 1;
        }
    }
    (n > 0).then(|| {
        sum.iter()
            .map(|s| (s / n as f64).sqrt())
            .fold(0.0, f64::max)
    })
}

/// The example's ankle and foot progression angles against the built-in's, per side: the
/// largest |Δ| (°) over each and the frames.
fn feet_against_builtin(
    name: &str,
    g: &linkfit::pipeline::Fitted,
    b: &linkfit::pipeline::Fitted,
) -> [(f64, f64, usize); 2] {
    feet_against_builtin_and_vicon(name, g, b).map(|(a, f, n, _)| (a, f, n))
}

/// [`feet_against_builtin`], with the largest RMS (°) of the two against Vicon's stored angles
/// (`None` when the trial does not store them).
fn feet_against_builtin_and_vicon(
    name: &str,
    g: &linkfit::pipeline::Fitted,
    b: &linkfit::pipeline::Fitted,
) -> [(f64, f64, usize, Option<f64>); 2] {
    let run = &b.conventional.as_ref().unwrap().run;
    let kin = g.kinematics.as_ref().unwrap();
    let prog = kin.progression.as_ref().unwrap();
    [0, 1].map(|i| {
        let side = ["L", "R"][i];
        let j = kin
            .joints
            .iter()
            .find(|j| j.name == format!("{}_ankle", side.to_lowercase()))
            .unwrap();
        let ankle: Vec<_> = (0..g.trial.n_frames())
            .map(|t| j.clinical(t, kin.sequence))
            .collect();
        let (wa, n) = worst_deg(
            &format!("{name} {side}AnkleAngles"),
            &ankle,
            &run.angles_deg[i][3],
        );
        let fp = prog
            .angles
            .iter()
            .find(|a| a.name == format!("{side}FootProgressAngles"))
            .unwrap();
        let (wf, nf) = worst_deg(
            &format!("{name} {side}FootProgressAngles"),
            &fp.values,
            &run.angles_deg[i][4],
        );
        assert!(n > 100 && nf > 100, "{name} {side}: {n} / {nf} frames");
        let va = vicon_rms(&g.trial, &format!("{side}AnkleAngles"), &ankle);
        let vf = vicon_rms(&g.trial, &format!("{side}FootProgressAngles"), &fp.values);
        (wa, wf, n, va.zip(vf).map(|(a, f)| a.max(f)))
    })
}

/// The example's feet — the uncorrected foot (a `project` point), the static offsets measured
/// in the static trial against the foot from the (flat-foot `level`led) heel, the ankle's own
/// proximal frame (the shank without the torsion) — give the built-in's ankle and foot
/// progression angles (Vicon's, tests/cgm_corpus.rs) with a static trial and with the
/// trial's stored offsets, flat foot on and off; and its offsets are the built-in
/// calibration's.
#[test]
fn the_feet_state_plug_in_gaits_ankle_and_foot_progression_angles() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let mut md = String::from("| trial | offsets from | side | frames | max |Δ| ankle (°) | max |Δ| foot progression (°) | RMS vs Vicon's stored (°) | plantar flexion / rotation offset (°) | |Δ| vs built-in's (°) |\n|---|---|---|---:|---:|---:|---:|---|---:|\n");
    for (name, file, st, params) in [
        (
            "BTKData PiG 3_FF (flat foot)",
            "BTKData/Input/C3DSamples/PiG/PiG_Motion3_FF.c3d",
            "BTKData/Input/C3DSamples/PiG/PiG_Calibration3_FF.c3d",
            &["FlatFoot=1"][..],
        ),
        (
            "BTKData PiG 3_noFF",
            "BTKData/Input/C3DSamples/PiG/PiG_Motion3_noFF.c3d",
            "BTKData/Input/C3DSamples/PiG/PiG_Calibration3_noFF.c3d",
            &[][..],
        ),
        (
            "BTKData PiG FlatFoot-Full (flat foot)",
            "BTKData/Input/C3DSamples/PiG/PiG_Motion-FlatFoot-Full.c3d",
            "BTKData/Input/C3DSamples/PiG/PiG_Calibration-FlatFoot-Full.c3d",
            &["MarkerDiameter=16", "FlatFoot=1"][..],
        ),
        (
            "pyCGM Movement_trial",
            "pyCGM/SampleData/Test_Files/Movement_trial.c3d",
            "pyCGM/SampleData/Test_Files/Static_trial.c3d",
            &[][..],
        ),
    ] {
        let path = root.join(file).display().to_string();
        let params: Vec<String> = params.iter().map(|s| s.to_string()).collect();
        for with_static in [true, false] {
            let mut breq = FitRequest::new(path.clone(), "cgm1-lower-body");
            let mut greq = FitRequest::new(path.clone(), example());
            for r in [&mut breq, &mut greq] {
                r.subject_params = params.clone();
                r.static_trial = with_static.then(|| root.join(st).display().to_string());
            }
            let b = pipeline::run(&breq).unwrap_or_else(|e| panic!("{name}: {e}"));
            let g = pipeline::run(&greq).unwrap_or_else(|e| panic!("{name}: {e}"));
            let cg = b.conventional.as_ref().unwrap();
            let offsets = &g.kinematics.as_ref().unwrap().static_offsets;
            assert_eq!(offsets.len(), 2);
            let feet = feet_against_builtin_and_vicon(name, &g, &b);
            // summary.json reports them, as the fit found them.
            let js = pipeline::summary_json(&g);
            let so = &js["step3"]["static_offsets"];
            assert_eq!(so[0]["segment"], "l_foot", "{so}");
            assert_eq!(
                so[1]["as_measurements_deg"]["RStaticPlantFlex"].as_f64(),
                Some(offsets[1].angles_rad[0].to_degrees()),
                "{so}"
            );
            assert_eq!(so[0]["source"]["frames"].is_u64(), with_static, "{so}");
            for (i, (wa, wf, n, vicon)) in feet.into_iter().enumerate() {
                let s = [-1.0, 1.0][i];
                let o = &offsets[i];
                assert_eq!(o.segment, ["l_foot", "r_foot"][i]);
                // Plug-in Gait's offsets in linkfit's z-y-x: plantar flexion = z, rotation
                // offset = s × y, the x angle dropped.
                let pf = o.angles_rad[0];
                let ro = s * o.angles_rad[1];
                assert_eq!(o.angles_rad[2], 0.0);
                let want = (cg.offsets.plant_flex_rad[i], cg.offsets.rot_off_rad[i]);
                let d = (pf - want.0).abs().max((ro - want.1).abs()).to_degrees();
                let from = if with_static {
                    "static trial"
                } else {
                    "trial's PROCESSING"
                };
                assert!(
                    wa <= 1e-9 && wf <= 1e-9 && d <= 1e-9,
                    "{name} ({from}) side {i}: ankle {wa}°, foot progression {wf}°, offsets {d}°"
                );
                let vicon = vicon.map_or("–".to_string(), |v| format!("{v:.5}"));
                md.push_str(&format!(
                    "| {name} | {from} | {} | {n} | {wa:.1e} | {wf:.1e} | {vicon} | {:.4} / {:.4} | {d:.1e} |\n",
                    ["L", "R"][i],
                    pf.to_degrees(),
                    ro.to_degrees()
                ));
            }
        }
    }
    common::need::tell(&md);
}

/// With tibial torsion (kineticstoolkit walk.c3d) the ankle's own proximal frame matters, and
/// the offsets' measurement signs: given offsets of both signs, the example equals the
/// built-in; the ankle without its proximal_frame, or a measurement sign flipped, does not.
#[test]
fn the_ankle_frame_and_offset_signs_matter() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let path = root
        .join("kineticstoolkit/data/walk.c3d")
        .display()
        .to_string();
    let params: Vec<String> = [
        "MarkerDiameter=9.5",
        "LStaticPlantFlex=7",
        "RStaticPlantFlex=-4",
        "LStaticRotOff=5",
        "RStaticRotOff=-3",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let mut breq = FitRequest::new(path.clone(), "cgm1-lower-body");
    breq.subject_params = params.clone();
    let b = pipeline::run(&breq).unwrap();
    let tt = b.conventional.as_ref().unwrap().subject.tibial_torsion_rad;
    assert!(tt.iter().all(|t| t.abs() > 0.1), "torsion {tt:?}");
    let text = std::fs::read_to_string(example()).unwrap();
    let dir = std::env::temp_dir().join(format!("linkfit-cgm-feet-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run_with = |t: &str, tag: &str| {
        let m = dir.join(format!("{tag}.toml"));
        std::fs::write(&m, t).unwrap();
        let mut greq = FitRequest::new(path.clone(), m.display().to_string());
        greq.subject_params = params.clone();
        let g = pipeline::run(&greq).unwrap();
        feet_against_builtin(tag, &g, &b)
    };
    let mut md = String::from("| model | side | max |Δ| ankle (°) | max |Δ| foot progression (°) |\n|---|---|---:|---:|\n");
    for (tag, t, equal) in [
        ("the example", text.clone(), true),
        (
            "no proximal_frame on the ankles",
            text.lines()
                .filter(|l| !l.starts_with("proximal_frame"))
                .collect::<Vec<_>>()
                .join("\n"),
            false,
        ),
        (
            "left rotation offset's sign flipped",
            text.replacen("signs = [1, -1] }", "signs = [1, 1] }", 1),
            false,
        ),
        (
            "right plantar flexion's sign flipped",
            text.replacen(
                "names = [\"RStaticPlantFlex\", \"RStaticRotOff\"], signs = [1, 1]",
                "names = [\"RStaticPlantFlex\", \"RStaticRotOff\"], signs = [-1, 1]",
                1,
            ),
            false,
        ),
    ] {
        assert!(equal || t != text, "{tag}: the edit did not apply");
        let r = run_with(&t, &tag.replace(' ', "_").replace('\'', ""));
        for (i, (wa, wf, _)) in r.iter().enumerate() {
            md.push_str(&format!(
                "| {tag} | {} | {wa:.1e} | {wf:.1e} |\n",
                ["L", "R"][i]
            ));
        }
        if equal {
            assert!(
                r.iter().all(|(a, f, _)| *a <= 1e-9 && *f <= 1e-9),
                "{tag}: {r:?}"
            );
        } else {
            assert!(r.iter().any(|(a, _, _)| *a > 1.0), "{tag}: {r:?}");
        }
    }
    common::need::tell(&md);
}

/// Bad feet are refused when the model loads, naming the point or segment and the line; a fit
/// whose static offset has neither a static trial nor its measurements says so.
#[test]
fn bad_feet_are_refused_with_their_reason() {
    let text = std::fs::read_to_string(example()).unwrap();
    let load = |t: &str| {
        linkfit::model::file::from_toml_str(t, std::path::Path::new("f.toml"))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    load(&text).unwrap();
    // A functional axis in a static offset's reference: the error names the file too.
    let e = load(&text.replacen(
        "reference = { origin = \"LAJC\", first = { axis = \"x\", from = \"LHEE_F\", to = \"LTOE\" }",
        "reference = { origin = \"LAJC\", first = { axis = \"x\", from = \"LHEE_F\", to = \"LTOE\", functional = \"l_ankle\" }",
        1,
    ))
    .unwrap_err();
    assert!(
        e.contains("segment l_foot: anatomical frame: static_offset: reference: functional"),
        "{e}"
    );
    assert!(e.starts_with("f.toml:"), "{e}");
    // (an edit of the file, what the error says)
    for (from, to, says) in [
        (
            "normal = [\"LAJC\", \"LKJC\"]",
            "normal = [\"LKJC\", \"LKJC\"]",
            "point LANK_P: the normal's two points are the same",
        ),
        (
            "raise = \"LSoleDelta\"",
            "raise = \"LTibialTorsion\"",
            "point LHEE_F: raise \"LTibialTorsion\" is not a length measurement",
        ),
        (
            "when = \"FlatFoot\"",
            "when = \"LSoleDelta\"",
            "is not an option measurement",
        ),
        (
            "first = { axis = \"x\", from = \"LAJC\", to = \"LTOE\" }",
            "first = { axis = \"x\", from = \"LAJC\", to = \"LTOE\", functional = \"l_ankle\" }",
            "static_offset: the frame uses joint l_ankle's functional axis",
        ),
        (
            "keep = [true, true, false]",
            "keep = [false, false, false]",
            "keeps no angle",
        ),
        (
            "sequence = \"zyx\"\nkeep",
            "sequence = \"zzx\"\nkeep",
            "static_offset: sequence \"zzx\" is not one of",
        ),
        (
            "signs = [1, -1] }",
            "signs = [1] }",
            "one name and one sign per kept angle",
        ),
        (
            "names = [\"LStaticPlantFlex\", \"LStaticRotOff\"]",
            "names = [\"LStaticPlantFlex\", \"LSoleDelta\"]",
            "\"LSoleDelta\" is not an angle measurement",
        ),
        (
            "per_frame = true\n\n[segment.anatomical.static_offset]",
            "\n[segment.anatomical.static_offset]",
            "a static offset turns a per-frame frame",
        ),
        (
            "proximal_frame = { origin = \"LKJC\"",
            "proximal_frame = { origin = \"joint(l_knee)\"",
            "joint l_ankle: proximal_frame: origin: joint(l_knee)",
        ),
        (
            "sequence = \"zyx\"\nkeep",
            "sequence = \"zyx\"\nkept = 1\nkeep",
            "unknown field `kept`",
        ),
    ] {
        let e = load(&text.replacen(from, to, 1)).unwrap_err();
        assert!(e.contains(says), "{from} -> {to}: {e}");
    }

    // Neither a static trial nor the measurements: the fit names the segment and what is
    // missing.
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("linkfit-cgm-nostatic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = root.join("pyCGM/SampleData/Test_Files/Movement_trial.c3d");
    let mut rec = linkfit::io::read(&src).unwrap();
    let mut params = rec.c3d.take().unwrap();
    for n in [
        "LStaticPlantFlex",
        "RStaticPlantFlex",
        "LStaticRotOff",
        "RStaticRotOff",
    ] {
        assert!(params.get("PROCESSING", n).is_some(), "{n}");
        params.group_mut("PROCESSING").remove(n);
    }
    let bare = dir.join("nooffsets.c3d");
    linkfit::io::c3d::write_with_parameters(&bare, &rec.trial, Some(&params)).unwrap();
    let e = pipeline::run(&FitRequest::new(bare.display().to_string(), example()))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("segment l_foot: its static offset is measured in a static trial, and none was given; nor were the measurements LStaticPlantFlex, LStaticRotOff that give it without one"),
        "{e}"
    );
    // The static trial alone gives them.
    let mut req = FitRequest::new(bare.display().to_string(), example());
    req.static_trial = Some(
        root.join("pyCGM/SampleData/Test_Files/Static_trial.c3d")
            .display()
            .to_string(),
    );
    pipeline::run(&req).unwrap();
}

/// A subject file calibrated with the example from its static trial holds the static
/// offsets, and a fit with it gives the feet a fit with the static trial gives (the offsets
/// identical, the ankle and foot progression angles within 1e-9°); a subject file whose
/// offset names another sequence is refused.
#[test]
fn a_subject_file_holds_the_static_offsets() {
    use linkfit::visit::{run_calibrate, write_subject, CalibrateRequest};
    let Some(root) = common::need::data_dir() else {
        return;
    };
    // pyCGM's pair: the trial's PROCESSING holds the static's measurements.
    let motion = root
        .join("pyCGM/SampleData/Test_Files/Movement_trial.c3d")
        .display()
        .to_string();
    let st = root
        .join("pyCGM/SampleData/Test_Files/Static_trial.c3d")
        .display()
        .to_string();
    let params = vec!["FlatFoot=1".to_string()];
    let cal = run_calibrate(&CalibrateRequest {
        model: example(),
        static_trial: Some(st.clone()),
        subject_params: params.clone(),
        ..CalibrateRequest::default()
    })
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(cal.subject.static_offsets.len(), 2);
    let dir = std::env::temp_dir().join(format!("linkfit-cgm-subject-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("subject.toml");
    write_subject(&file, &cal.subject).unwrap();
    let mut sreq = FitRequest::new(motion.clone(), example());
    sreq.subject_params = params.clone();
    sreq.static_trial = Some(st);
    let with_static = pipeline::run(&sreq).unwrap();
    let mut freq = FitRequest::new(motion, example());
    freq.subject_params = params;
    freq.subject = Some(file.display().to_string());
    let with_file = pipeline::run(&freq).unwrap_or_else(|e| panic!("{e}"));
    let (a, b) = (
        with_static.kinematics.as_ref().unwrap(),
        with_file.kinematics.as_ref().unwrap(),
    );
    for (x, y) in a.static_offsets.iter().zip(&b.static_offsets) {
        assert_eq!(x.angles_rad, y.angles_rad, "{}", x.segment);
        assert!(matches!(
            y.source,
            linkfit::estimate::static_offset::OffsetSource::SubjectFile { frames: 498, .. }
        ));
    }
    let mut md = String::from(
        "| angle | frames | max |Δ| subject file vs static trial (°) |\n|---|---:|---:|\n",
    );
    for j in ["l_ankle", "r_ankle"] {
        let get = |k: &linkfit::estimate::Kinematics| {
            let jj = k.joints.iter().find(|x| x.name == j).unwrap();
            (0..with_static.trial.n_frames())
                .map(|t| jj.clinical(t, k.sequence))
                .collect::<Vec<_>>()
        };
        let want: Vec<_> = get(a)
            .iter()
            .map(|v| v.map(|v| v.map(f64::to_degrees)))
            .collect();
        let (w, n) = worst_deg(j, &get(b), &want);
        assert!(n > 100 && w <= 1e-9, "{j}: {w}° over {n}");
        md.push_str(&format!("| {j} | {n} | {w:.1e} |\n"));
    }
    for (pa, pb) in a
        .progression
        .as_ref()
        .unwrap()
        .angles
        .iter()
        .zip(&b.progression.as_ref().unwrap().angles)
    {
        let want: Vec<_> = pa
            .values
            .iter()
            .map(|v| v.map(|v| v.map(f64::to_degrees)))
            .collect();
        let (w, n) = worst_deg(&pa.name, &pb.values, &want);
        assert!(n > 100 && w <= 1e-9, "{}: {w}° over {n}", pa.name);
        md.push_str(&format!("| {} | {n} | {w:.1e} |\n", pa.name));
    }
    common::need::tell(&md);
    // An offset of another sequence than the model's.
    let text = std::fs::read_to_string(&file).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        text.replacen("sequence = \"zyx\"", "sequence = \"yxz\"", 1),
    )
    .unwrap();
    freq.subject = Some(bad.display().to_string());
    let e = pipeline::run(&freq).unwrap_err().to_string();
    assert!(
        e.contains("static offset of segment l_foot") && e.contains("the model's is \"zyx\""),
        "{e}"
    );
}

/// The example's conventions name their `point`s (`LHipAngles`…): `fit --export c3d` writes its
/// ten angle points in degrees under Plug-in Gait's names, and read back from `fit.c3d` they
/// equal the angles Vicon stored in the same trial (kept beside them as `<name>-input`) to the
/// file's float precision. A point name used twice, or one that is a marker of the model, is a
/// load error.
#[test]
fn the_examples_angle_points_in_fit_c3d_are_vicons() {
    use common::cli::{s, succeed};
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let pig = root.join("BTKData/Input/C3DSamples/PiG");
    let out = common::cli::temp("cgm-language", "angle-points");
    succeed(&[
        "fit",
        s(&pig.join("PiG_Motion-FlatFoot-Full.c3d")),
        "--model",
        &example(),
        "--static",
        s(&pig.join("PiG_Calibration-FlatFoot-Full.c3d")),
        "--subject-param",
        "MarkerDiameter=16",
        "--subject-param",
        "FlatFoot=1",
        "--export",
        "c3d",
        "--out",
        s(&out),
    ]);
    let back = linkfit::io::read(out.join("fit.c3d")).unwrap().trial;
    let m = &back.markers;
    let to_deg = 1.0 / back.units.to_metres();
    let mut md = String::from("| point | frames | max |Δ| vs Vicon's (°) |\n|---|---:|---:|\n");
    for side in ["L", "R"] {
        for name in [
            "PelvisAngles",
            "HipAngles",
            "KneeAngles",
            "AnkleAngles",
            "FootProgressAngles",
        ] {
            let label = format!("{side}{name}");
            let ours = m
                .index_of(&label)
                .unwrap_or_else(|| panic!("{label} written"));
            let vicon = m
                .index_of(&format!("{label}-input"))
                .unwrap_or_else(|| panic!("Vicon's {label}, renamed"));
            let (mut worst, mut n) = (0.0f64, 0);
            for t in 0..back.n_frames() {
                match (m.get(t, ours), m.get(t, vicon)) {
                    (Some(a), Some(b)) => {
                        worst = worst.max(((a - b) * to_deg).amax());
                        n += 1;
                    }
                    (None, None) => {}
                    (a, b) => panic!("{label} frame {t}: {a:?} vs Vicon's {b:?}"),
                }
            }
            md.push_str(&format!("| {label} | {n} | {worst:.1e} |\n"));
            assert!(n > 250, "{label}: {n} frames");
            assert!(worst < 1e-3, "{label}: {worst}° from Vicon's");
        }
    }
    common::need::tell(&md);
    // Bad names.
    let text = std::fs::read_to_string(example()).unwrap();
    let load = |t: &str| {
        linkfit::model::file::from_toml_str(t, std::path::Path::new("p.toml"))
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    let e =
        load(&text.replacen("point = \"RHipAngles\"", "point = \"LHipAngles\"", 1)).unwrap_err();
    assert!(
        e.contains("joint r_hip") && e.contains("already joint l_hip's"),
        "{e}"
    );
    let e = load(&text.replacen("point = \"RHipAngles\"", "point = \"LASI\"", 1)).unwrap_err();
    assert!(e.contains("\"LASI\" is a marker"), "{e}");
}

/// The largest |Δ| (°) between two fits' angles — every joint's clinical angles and the
/// progression angles — and the frames compared.
fn largest_angle_difference(
    a: &linkfit::estimate::Kinematics,
    b: &linkfit::estimate::Kinematics,
    frames: usize,
) -> (f64, usize) {
    let (mut worst, mut n) = (0.0f64, 0usize);
    for ja in &a.joints {
        let jb = b.joints.iter().find(|x| x.name == ja.name).unwrap();
        let got: Vec<_> = (0..frames).map(|t| jb.clinical(t, b.sequence)).collect();
        let want: Vec<_> = (0..frames)
            .map(|t| ja.clinical(t, a.sequence).map(|v| v.map(f64::to_degrees)))
            .collect();
        let (w, k) = worst_deg(&ja.name, &got, &want);
        worst = worst.max(w);
        n = n.max(k);
    }
    for (pa, pb) in a
        .progression
        .as_ref()
        .unwrap()
        .angles
        .iter()
        .zip(&b.progression.as_ref().unwrap().angles)
    {
        let want: Vec<_> = pa
            .values
            .iter()
            .map(|v| v.map(|v| v.map(f64::to_degrees)))
            .collect();
        worst = worst.max(worst_deg(&pa.name, &pb.values, &want).0);
    }
    (worst, n)
}

/// A subject file calibrated with the example holds every measurement its virtual points
/// read, with its source, as a fit with the static trial reads them (given, then the static
/// trial's PROCESSING); a fit with it gives the angles of the fit with the static trial on
/// BTKData PiG 3_FF, whose trial's PROCESSING differs from its static's (a file without them,
/// as earlier versions wrote, still loads and takes the trial's, as before); a measurement
/// given that differs from the file's is refused naming both values; an unknown or non-finite
/// measurement in the file is an error naming the file.
#[test]
fn a_subject_file_holds_the_measurements_of_the_points() {
    use linkfit::model::measurements::Source;
    use linkfit::visit::{run_calibrate, write_subject, CalibrateRequest};
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let dir_pig = "BTKData/Input/C3DSamples/PiG";
    let motion = root
        .join(format!("{dir_pig}/PiG_Motion3_FF.c3d"))
        .display()
        .to_string();
    let st = root
        .join(format!("{dir_pig}/PiG_Calibration3_FF.c3d"))
        .display()
        .to_string();
    let params = vec!["FlatFoot=1".to_string()];
    let cal = run_calibrate(&CalibrateRequest {
        model: example(),
        static_trial: Some(st.clone()),
        subject_params: params.clone(),
        ..CalibrateRequest::default()
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let dir = std::env::temp_dir().join(format!("linkfit-cgm-meas-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("subject.toml");
    write_subject(&file, &cal.subject).unwrap();
    let stored = linkfit::subject::Subject::load(&file)
        .unwrap()
        .measurements();

    // The measurements the fit with the static trial reads.
    let model = linkfit::model::load(&example()).unwrap();
    let mut sreq = FitRequest::new(motion.clone(), example());
    sreq.subject_params = params.clone();
    sreq.static_trial = Some(st.clone());
    let trial_params = pipeline::read_recording(std::path::Path::new(&motion))
        .unwrap()
        .c3d;
    let static_params = pipeline::read_recording(std::path::Path::new(&st))
        .unwrap()
        .c3d;
    let mut notes = Vec::new();
    let (static_fit_trial, static_fit_static) = linkfit::conventional::model_measurements(
        &sreq,
        &model,
        &motion,
        trial_params.as_ref(),
        Some((&st, static_params.as_ref())),
        &mut notes,
    )
    .unwrap();
    let static_fit_static = static_fit_static.unwrap();
    let used = model.point_measurements();
    let mut md = String::from(
        "| measurement | stored (SI) | source | the trial's PROCESSING |\n|---|---:|---|---:|\n",
    );
    let trial_only =
        linkfit::conventional::c3d_measurements(trial_params.as_ref().unwrap(), &motion).0;
    for n in &used {
        assert_eq!(
            stored.values.get(*n),
            static_fit_static.values.get(*n),
            "{n}: the file's vs the static fit's"
        );
        if let Some((v, src)) = stored.values.get(*n) {
            md.push_str(&format!(
                "| {n} | {v} | {src} | {} |\n",
                trial_only.get(n).map_or("–".into(), |w| format!("{w}"))
            ));
        }
    }
    // Only what the points read, and what was found: FlatFoot given, the rest the static's.
    assert!(stored.values.keys().all(|k| used.contains(&k.as_str())));
    assert_eq!(stored.source("FlatFoot"), Some(&Source::Given));
    assert_eq!(
        stored.source("LLegLength"),
        Some(&Source::File {
            file: st.clone(),
            group: "PROCESSING".into()
        })
    );
    // The trial's PROCESSING differs from the static's on some of them.
    let differs: Vec<&str> = used
        .iter()
        .copied()
        .filter(|n| {
            stored.get(n).is_some() && trial_only.get(n).is_some_and(|w| Some(w) != stored.get(n))
        })
        .collect();
    assert!(
        !differs.is_empty(),
        "the trial's PROCESSING equals the static's"
    );

    // A fit with the file reads what the fit with the static trial reads.
    let mut freq = FitRequest::new(motion.clone(), example());
    freq.subject_params = params.clone();
    freq.subject = Some(file.display().to_string());
    let mut notes = Vec::new();
    let (subject_fit_trial, _) = linkfit::conventional::model_measurements(
        &freq,
        &model,
        &motion,
        trial_params.as_ref(),
        None,
        &mut notes,
    )
    .unwrap();
    for n in &used {
        assert_eq!(subject_fit_trial.get(n), static_fit_trial.get(n), "{n}");
    }
    let with_static = pipeline::run(&sreq).unwrap();
    let with_file = pipeline::run(&freq).unwrap_or_else(|e| panic!("{e}"));
    let frames = with_static.trial.n_frames();
    let (w, n) = largest_angle_difference(
        with_static.kinematics.as_ref().unwrap(),
        with_file.kinematics.as_ref().unwrap(),
        frames,
    );
    assert!(
        n > 100 && w == 0.0,
        "subject file vs static trial: {w}° over {n} frames"
    );

    // A file without measurements (as earlier versions wrote): the trial's, as before.
    let text = std::fs::read_to_string(&file).unwrap();
    let old = dir.join("old.toml");
    let mut cut = String::new();
    let mut skip = false;
    for line in text.lines() {
        if line.starts_with('[') {
            skip = line == "[[measurement]]";
        }
        if !skip {
            cut.push_str(line);
            cut.push('\n');
        }
    }
    assert!(text.contains("[[measurement]]") && !cut.contains("measurement"));
    std::fs::write(&old, &cut).unwrap();
    let mut oreq = freq.clone();
    oreq.subject = Some(old.display().to_string());
    let with_old = pipeline::run(&oreq).unwrap_or_else(|e| panic!("{e}"));
    let (w_old, _) = largest_angle_difference(
        with_static.kinematics.as_ref().unwrap(),
        with_old.kinematics.as_ref().unwrap(),
        frames,
    );
    assert!(
        w_old > 0.0 && w_old < 1e-3,
        "a file without measurements vs the static trial: {w_old}°"
    );
    assert!(
        with_old
            .notes
            .iter()
            .any(|x| x.contains("the trial's parameters") && x.contains("old.toml")),
        "{:?}",
        with_old.notes
    );
    md.push_str(&format!(
        "\nLargest angle difference over {n} frames, fit with the subject file vs with the static trial: {w}° (a file without measurements: {w_old:.1e}°; the trial's PROCESSING differs on {})\n",
        differs.join(", ")
    ));
    common::need::tell(&md);

    // A batch goes the same way, with the subject file and with the static trial: the angles
    // of the fit alone with the subject file.
    let out = dir.join("out");
    let csv = |name: &str| std::fs::read_to_string(out.join(name).join("angles.csv")).unwrap();
    pipeline::write_outputs(&out.join("alone"), &with_file).unwrap();
    let static_trial = pipeline::read_recording(std::path::Path::new(&st))
        .unwrap()
        .trial;
    for (name, req, static_trial) in [
        ("batch-subject", &freq, None),
        ("batch-static", &sreq, Some(static_trial)),
    ] {
        let opts = linkfit::batch::BatchOptions {
            request: req.clone(),
            map: None,
            static_trial,
        };
        linkfit::batch::fit_one(
            std::path::Path::new(&motion),
            &model,
            &opts,
            &out.join(name),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(csv(name), csv("alone"), "{name}");
    }
    assert!(csv("alone").lines().count() > 100);

    // A measurement given that differs from the file's.
    let knee = stored.get("LKneeWidth").unwrap();
    let mut dreq = freq.clone();
    dreq.subject_params = vec![
        "FlatFoot=1".into(),
        format!("LKneeWidth={}", knee * 1e3 + 5.0),
    ];
    let e = pipeline::run(&dreq).unwrap_err().to_string();
    let (given_mm, file_mm) = (
        format!("{:.3} mm", knee * 1e3 + 5.0),
        format!("{:.3} mm", knee * 1e3),
    );
    assert!(
        e.contains("subject.toml")
            && e.contains("LKneeWidth")
            && e.contains(&given_mm)
            && e.contains(&file_mm),
        "{e}"
    );
    // An unknown name, a value that is not finite.
    for (what, edit, says) in [
        (
            "unknown",
            ("name = \"LKneeWidth\"", "name = \"LKneeWidht\""),
            "measurement LKneeWidht",
        ),
        (
            "not finite",
            ("value = ", "value = nan #"),
            "not a finite number",
        ),
    ] {
        let bad = dir.join("bad.toml");
        assert!(text.contains(edit.0), "{what}");
        std::fs::write(&bad, text.replacen(edit.0, edit.1, 1)).unwrap();
        let mut breq = freq.clone();
        breq.subject = Some(bad.display().to_string());
        let e = pipeline::run(&breq).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains(says), "{what}: {e}");
    }
}

/// The example in a lab whose vertical is not Z: the same pair (BTKData PiG 3_FF, flat foot)
/// with every marker of both trials turned to ±Y, ±X or −Z up gives the same clinical and
/// progression angles to 1e-9° — the `level` points (the flat-foot heel, the levelled ankle
/// centre) measure height along the lab's vertical and the progression frame turns with it —
/// with a note naming the vertical.
#[test]
fn the_example_in_a_lab_with_another_vertical() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let pig = root.join("BTKData/Input/C3DSamples/PiG");
    let dir = common::cli::temp("cgm-language", "vertical");
    let (motion, stat) = (
        pig.join("PiG_Motion3_FF.c3d"),
        pig.join("PiG_Calibration3_FF.c3d"),
    );
    let fit = |m: &std::path::Path, s: &std::path::Path| {
        let mut req = FitRequest::new(m.display().to_string(), example());
        req.static_trial = Some(s.display().to_string());
        req.subject_params = vec!["FlatFoot=1".into()];
        pipeline::run(&req).unwrap()
    };
    let base = fit(&motion, &stat);
    let mut md =
        String::from("| vertical | frames | max |Δ| vs the Z-up trial (°) |\n|---|---:|---:|\n");
    for (up, turn) in common::lab::TURNS {
        let f = fit(
            &common::lab::turned_copy(&motion, &dir, up, "m.c3d", turn),
            &common::lab::turned_copy(&stat, &dir, up, "s.c3d", turn),
        );
        assert!(
            common::lab::says_vertical(&f.notes, up),
            "{up}: {:?}",
            f.notes
        );
        let (worst, n) = largest_angle_difference(
            base.kinematics.as_ref().unwrap(),
            f.kinematics.as_ref().unwrap(),
            base.trial.n_frames(),
        );
        md.push_str(&format!("| {up} | {n} | {worst:.1e} |\n"));
        assert!(n > 250, "{up}: {n} frames");
        assert!(worst < 1e-9, "{up}: {worst}°");
    }
    common::need::tell(&md);
}

/// A model file with virtual points refuses a static trial or a subject file of another
/// subject, as the built-in does: pyCGM's `Static_trial` (its PROCESSING: another body) with
/// BTKData's `PiG_Motion-FlatFoot-Full`, and a subject file calibrated on it, are refused naming
/// the measurement that disagrees and both values; giving that measurement decides.
#[test]
fn another_subjects_static_or_subject_file_is_refused() {
    use common::cli::{s, succeed};
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let motion = root.join("BTKData/Input/C3DSamples/PiG/PiG_Motion-FlatFoot-Full.c3d");
    let other = root.join("pyCGM/SampleData/Test_Files/Static_trial.c3d");
    let dir = common::cli::temp("cgm-language", "other-subject");
    let mut req = FitRequest::new(motion.display().to_string(), example());
    req.static_trial = Some(other.display().to_string());
    let e = pipeline::run(&req).unwrap_err().to_string();
    assert!(
        e.contains("does not look like the same subject")
            && e.contains("Static_trial.c3d")
            && e.contains("in the static trial and"),
        "{e}"
    );
    let subject = dir.join("other.toml");
    succeed(&[
        "calibrate",
        "--model",
        &example(),
        "--static",
        s(&other),
        "--out",
        s(&subject),
    ]);
    let mut req = FitRequest::new(motion.display().to_string(), example());
    req.subject = Some(subject.display().to_string());
    let e = pipeline::run(&req).unwrap_err().to_string();
    assert!(
        e.contains("does not look like the same subject")
            && e.contains("other.toml")
            && e.contains("in the subject file and"),
        "{e}"
    );
}
