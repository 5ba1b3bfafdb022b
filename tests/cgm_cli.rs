//! `linkfit fit --model cgm1-lower-body` from the command line: the Plug-in Gait outputs of
//! `fit.c3d` read back against the angles Vicon stored in the same file, and the errors of bad
//! input — a missing Plug-in Gait marker, a static trial of another subject, no static trial,
//! a missing measurement — each naming what is wrong and what to do.

mod common;

use common::cli::{linkfit, s, succeed};
use common::lab::{rewrite, says_vertical, turned_copy, TURNS};

use std::path::{Path, PathBuf};

const PIG: &str = "BTKData/Input/C3DSamples/PiG";

fn temp(name: &str) -> PathBuf {
    common::cli::temp("cgm", name)
}

#[test]
fn fit_c3d_holds_plug_in_gait_angles_and_centres_equal_to_vicons() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let out = temp("c3d");
    let run = linkfit(&[
        "fit",
        s(&root.join(PIG).join("PiG_Motion-FlatFoot-Full.c3d")),
        "--model",
        "cgm1-lower-body",
        "--static",
        s(&root.join(PIG).join("PiG_Calibration-FlatFoot-Full.c3d")),
        "--subject-param",
        "MarkerDiameter=16",
        "--subject-param",
        "FlatFoot=1",
        "--export",
        "c3d",
        "--out",
        s(&out),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stderr}");
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("static calibration"), "{stdout}");
    // The clinical columns of angles.csv, as for every model.
    let angles = std::fs::read_to_string(out.join("angles.csv")).unwrap();
    let head = angles.lines().next().unwrap();
    for c in ["l_hip_flexion", "r_knee_flexion", "l_ankle_dorsiflexion"] {
        assert!(head.contains(c), "{head}");
    }
    let back = linkfit::io::read(out.join("fit.c3d")).unwrap().trial;
    let m = &back.markers;
    let to_deg = 1.0 / back.units.to_metres();
    let mut compared = 0;
    for side in ["L", "R"] {
        for name in [
            "PelvisAngles",
            "HipAngles",
            "KneeAngles",
            "AnkleAngles",
            "FootProgressAngles",
        ] {
            let ours = m
                .index_of(&format!("{side}{name}"))
                .expect("our angle point");
            let vicon = m
                .index_of(&format!("{side}{name}-input"))
                .expect("Vicon's point, renamed");
            for t in 0..back.n_frames() {
                if let (Some(a), Some(b)) = (m.get(t, ours), m.get(t, vicon)) {
                    let d = (a - b) * to_deg;
                    assert!(d.amax() < 1e-3, "{side}{name} frame {t}: {a:?} vs {b:?}");
                    compared += 1;
                }
            }
        }
        // Vicon's femur origin is the knee centre.
        let kjc = m.index_of(&format!("{side}KJC")).unwrap();
        let feo = m.index_of(&format!("{side}FEO")).unwrap();
        for t in 0..back.n_frames() {
            if let (Some(a), Some(b)) = (m.get(t, kjc), m.get(t, feo)) {
                assert!((a - b).norm() < 1e-5, "{side}KJC frame {t}");
            }
        }
        assert!(m.index_of(&format!("{side}HJC")).is_some());
        assert!(m.index_of(&format!("{side}AJC")).is_some());
    }
    assert!(compared > 3000, "{compared}");
}

/// With `--dynamics`, `fit.c3d` holds the moments, forces and powers under Plug-in Gait's names
/// in Plug-in Gait's units (N·mm/kg, N/kg, W/kg in a millimetre file), beside Vicon's own
/// (renamed `<name>-input`): the RMS difference of each, in those units, within what
/// tests/cgm_dynamics.rs finds for the same trial in memory — a unit or sign slip would be
/// 1000 times or twice the signal.
#[test]
fn fit_c3d_holds_plug_in_gait_kinetics_in_its_units() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let out = temp("kinetics");
    succeed(&[
        "fit",
        s(&root.join(PIG).join("PiG_Motion3_FF.c3d")),
        "--model",
        "cgm1-lower-body",
        "--static",
        s(&root.join(PIG).join("PiG_Calibration3_FF.c3d")),
        "--subject-param",
        "FlatFoot=1",
        "--dynamics",
        "--lowpass",
        "6",
        "--export",
        "c3d",
        "--out",
        s(&out),
    ]);
    let back = linkfit::io::read(out.join("fit.c3d")).unwrap().trial;
    assert_eq!(back.units, linkfit::trial::LengthUnit::Mm);
    let m = &back.markers;
    // The reader made metres of the file's millimetres: N·mm/kg -> N·m/kg; N/kg and W/kg,
    // which are not lengths, come back divided by 1000.
    let per = 1.0 / back.units.to_metres();
    for side in ["L", "R"] {
        for joint in ["Hip", "Knee", "Ankle"] {
            // (quantity, component compared, scale to SI, bound on the RMS difference)
            for (q, c, scale, bound) in [
                ("Moment", 0, 1.0, 0.25),
                ("Force", 2, per, 0.25),
                ("Force", 0, per, 0.25),
                ("Power", 2, per, 0.35),
            ] {
                let name = format!("{side}{joint}{q}");
                let ours = m
                    .index_of(&name)
                    .unwrap_or_else(|| panic!("{name} written"));
                let vicon = m
                    .index_of(&format!("{name}-input"))
                    .unwrap_or_else(|| panic!("Vicon's {name}, renamed"));
                let mut se = 0.0;
                let mut n = 0;
                for t in 0..back.n_frames() {
                    if let (Some(a), Some(b)) = (m.get(t, ours), m.get(t, vicon)) {
                        se += ((a[c] - b[c]) * scale).powi(2);
                        n += 1;
                        if q == "Power" {
                            assert_eq!(
                                (a.x, a.y),
                                (0.0, 0.0),
                                "{name} frame {t}: X and Y are zero"
                            );
                        }
                    }
                }
                assert!(n > 100, "{name}: {n} frames compared");
                let rms = (se / n as f64).sqrt();
                assert!(
                    rms < bound,
                    "{name} component {c}: RMS {rms} against Vicon's"
                );
            }
        }
    }
}

#[test]
fn a_missing_plug_in_gait_marker_is_named_with_what_it_costs() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let dir = temp("missing");
    let trial = dir.join("no-lkne.c3d");
    rewrite(
        &root.join(PIG).join("PiG_Motion-FlatFoot-Full.c3d"),
        &trial,
        |t, _| {
            let i = t.markers.index_of("LKNE").unwrap();
            t.markers.rename(i, "LKNEE_OLD".into());
        },
    );
    let run = linkfit(&[
        "fit",
        s(&trial),
        "--model",
        "cgm1-lower-body",
        "--static",
        s(&root.join(PIG).join("PiG_Calibration-FlatFoot-Full.c3d")),
        "--out",
        s(&dir.join("out")),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("no-lkne.c3d"), "{err}");
    assert!(err.contains("marker LKNE is missing"), "{err}");
    assert!(err.contains("knee centre"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_static_trial_of_another_subject_is_refused() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let dir = temp("other");
    let run = linkfit(&[
        "fit",
        s(&root.join(PIG).join("PiG_Motion-FlatFoot-Full.c3d")),
        "--model",
        "cgm1-lower-body",
        "--static",
        s(&root.join("pyCGM/SampleData/Test_Files/Static_trial.c3d")),
        "--out",
        s(&dir.join("out")),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("does not look like the same subject"), "{err}");
    assert!(err.contains("Static_trial.c3d"), "{err}");
    // Which measurement, with both values.
    assert!(err.contains("in the static trial and"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn another_subjects_static_without_measurements_is_refused_by_its_pelvis() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let dir = temp("other-pelvis");
    // The other subject's static without its PROCESSING: the ASIS distance tells.
    let st = dir.join("static-no-processing.c3d");
    rewrite(
        &root.join("pyCGM/SampleData/Test_Files/Static_trial.c3d"),
        &st,
        |_, p| p.remove_group("PROCESSING"),
    );
    let run = linkfit(&[
        "fit",
        s(&root.join(PIG).join("PiG_Motion-FlatFoot-Full.c3d")),
        "--model",
        "cgm1-lower-body",
        "--static",
        s(&st),
        "--out",
        s(&dir.join("out")),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("does not look like the same subject"), "{err}");
    assert!(err.contains("ASIS markers are"), "{err}");
}

#[test]
fn no_static_trial_and_no_offsets_is_a_clear_error() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let dir = temp("nostatic");
    let trial = dir.join("no-offsets.c3d");
    rewrite(
        &root.join(PIG).join("PiG_Motion-FlatFoot-Full.c3d"),
        &trial,
        |_, p| {
            let g = p.group_mut("PROCESSING");
            for n in [
                "LStaticPlantFlex",
                "RStaticPlantFlex",
                "LStaticRotOff",
                "RStaticRotOff",
            ] {
                g.remove(n);
            }
        },
    );
    let run = linkfit(&[
        "fit",
        s(&trial),
        "--model",
        "cgm1-lower-body",
        "--out",
        s(&dir.join("out")),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("needs a static trial"), "{err}");
    assert!(err.contains("--static TRIAL"), "{err}");
    assert!(err.contains("no-offsets.c3d"), "{err}");
    // With the offsets given, it fits.
    succeed(&[
        "fit",
        s(&trial),
        "--model",
        "cgm1-lower-body",
        "--subject-param",
        "LStaticPlantFlex=6.6",
        "--subject-param",
        "RStaticPlantFlex=9.3",
        "--out",
        s(&dir.join("out2")),
    ]);
}

#[test]
fn a_missing_measurement_is_named_and_can_be_given() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let dir = temp("measure");
    let trial = dir.join("no-knee-width.c3d");
    rewrite(
        &root.join(PIG).join("PiG_Motion-FlatFoot-Full.c3d"),
        &trial,
        |_, p| {
            p.group_mut("PROCESSING").remove("LKneeWidth");
        },
    );
    let static_trial = dir.join("static.c3d");
    rewrite(
        &root.join(PIG).join("PiG_Calibration-FlatFoot-Full.c3d"),
        &static_trial,
        |_, p| p.group_mut("PROCESSING").remove("LKneeWidth"),
    );
    let args = |extra: &[&'static str], out: &str| -> Vec<String> {
        let mut v: Vec<String> = [
            "fit",
            s(&trial),
            "--model",
            "cgm1-lower-body",
            "--static",
            s(&static_trial),
            "--out",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        v.push(dir.join(out).display().to_string());
        v.extend(extra.iter().map(|x| x.to_string()));
        v
    };
    let a = args(&[], "out");
    let run = linkfit(&a.iter().map(|x| x.as_str()).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(err.contains("LKneeWidth"), "{err}");
    assert!(err.contains("--subject-param"), "{err}");
    assert!(!err.contains("RKneeWidth"), "{err}");
    // Where it looked: both files, by name.
    assert!(
        err.contains(&format!("the static trial {}", s(&static_trial)))
            && err.contains(&format!("the trial {}", s(&trial))),
        "{err}"
    );
    // Without a static trial, the trial alone.
    let run = linkfit(&[
        "fit",
        s(&trial),
        "--model",
        "cgm1-lower-body",
        "--out",
        s(&dir.join("out4")),
    ]);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        err.contains(&format!("LKneeWidth (for the knee centre (chord), hence the thigh, shank and foot), not found in the trial {}", s(&trial))),
        "{err}"
    );
    let a = args(&["--subject-param", "LKneeWidth=95"], "out2");
    succeed(&a.iter().map(|x| x.as_str()).collect::<Vec<_>>());
    // A misspelt name is refused with the list of known ones.
    let a = args(&["--subject-param", "KneeWidth=95"], "out3");
    let run = linkfit(&a.iter().map(|x| x.as_str()).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        err.contains("unknown subject parameter") && err.contains("LKneeWidth"),
        "{err}"
    );
}

/// Plug-in Gait's recipe takes lab Z as up (the flat foot's heel height, the progression
/// frame). The same pair recorded in a lab whose vertical is another axis — every marker of
/// both trials turned by a quarter or half turn, as a Y-up system writes them — gives the same
/// angles (to 1e-9°) and the same centres turned with the lab (to 1e-9 m), with a note naming
/// the vertical; before, a Y-up trial's pelvis angles came out at −227°, 89°, 320°.
#[test]
fn a_lab_with_another_vertical_gives_the_same_angles() {
    let Some(root) = common::need::data_dir() else {
        return;
    };
    let dir = temp("vertical");
    let fit = |motion: &Path, stat: &Path| {
        let mut req =
            linkfit::request::FitRequest::new(motion.display().to_string(), "cgm1-lower-body");
        req.static_trial = Some(stat.display().to_string());
        req.subject_params = vec!["FlatFoot=1".into()];
        linkfit::pipeline::run(&req).unwrap()
    };
    let (motion, stat) = (
        root.join(PIG).join("PiG_Motion3_FF.c3d"),
        root.join(PIG).join("PiG_Calibration3_FF.c3d"),
    );
    let base = fit(&motion, &stat);
    let cb = base.conventional.as_ref().unwrap();
    for (up, turn) in TURNS {
        let f = fit(
            &turned_copy(&motion, &dir, up, "motion.c3d", turn),
            &turned_copy(&stat, &dir, up, "static.c3d", turn),
        );
        assert!(says_vertical(&f.notes, up), "{up}: {:?}", f.notes);
        let c = f.conventional.as_ref().unwrap();
        let mut compared = 0;
        for i in 0..2 {
            for k in 0..5 {
                for (t, (a, b)) in c.run.angles_deg[i][k]
                    .iter()
                    .zip(&cb.run.angles_deg[i][k])
                    .enumerate()
                {
                    match (a, b) {
                        (Some(a), Some(b)) => {
                            for q in 0..3 {
                                assert!(
                                    (a[q] - b[q]).abs() < 1e-9,
                                    "{up} side {i} angle {k} frame {t}: {a:?} vs {b:?}"
                                );
                            }
                            compared += 1;
                        }
                        (None, None) => {}
                        _ => panic!("{up} side {i} angle {k} frame {t}: {a:?} vs {b:?}"),
                    }
                }
            }
            for (t, (a, b)) in c.run.frames.iter().zip(&cb.run.frames).enumerate() {
                for (x, y) in [
                    (a.hjc[i], b.hjc[i]),
                    (a.kjc[i], b.kjc[i]),
                    (a.ajc[i], b.ajc[i]),
                ] {
                    let (Some(x), Some(y)) = (x, y) else {
                        assert_eq!(x.is_some(), y.is_some(), "{up} frame {t}");
                        continue;
                    };
                    assert!(
                        (x - turn(y)).norm() < 1e-9,
                        "{up} frame {t}: {x:?} vs {y:?} turned"
                    );
                }
            }
        }
        assert!(compared > 2500, "{up}: {compared}");
    }
}
