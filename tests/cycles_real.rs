//! Gait cycles on real trials that hold events: the cycles made from the file's events, and the
//! events the force platforms give beside the file's.
//!
//! - `Qualisys.c3d`, fitted (`paper-lower-body`, the IOR label map): its seven events, as the
//!   issue and ezc3d list them (LHS 3.59, RTO 3.685, RHS 4.05, LTO 4.16, LHS 4.535, RTO 4.65,
//!   RHS 5.03 s), make one left and one right cycle whose frames, stride times and stance are
//!   those times' own arithmetic; the plates' strikes and offs are within 2 frames of the
//!   file's (at a 5 N threshold: this file's events sit where the force leaves the noise; at
//!   the default 20 N the left foot off comes 5 frames early, the force falling slowly from 20
//!   to 2 N over 25 ms).
//! - The BTKData and c3d.org Plug-in Gait walks with plates (and Kinetics Toolkit's and
//!   nimblephysics' walks), through the library with the feet given by their markers (`LHEE`,
//!   `LTOE`, `LANK`…): every plate event within 2 frames of the file's event of the same foot
//!   and kind, at the default 20 N; cycles from the file's events as their order gives them.

mod common;

use std::path::Path;

use linkfit::cycles::{
    events::file_events, gait_cycles, CycleOptions, EventKind, FootInput, GaitCycles, GaitEvent,
    GaitInput, Trajectory,
};
use linkfit::model::Side;
use linkfit::request::EventChoice;
use linkfit::{FitRequest, Trial};
use nalgebra::Vector3;

/// The Qualisys walk's events on the recording's clock (s), as listed by the issue and ezc3d.
const QUALISYS_EVENTS: [(Side, EventKind, f64); 7] = [
    (Side::Left, EventKind::FootStrike, 3.59),
    (Side::Right, EventKind::FootOff, 3.685),
    (Side::Right, EventKind::FootStrike, 4.05),
    (Side::Left, EventKind::FootOff, 4.16),
    (Side::Left, EventKind::FootStrike, 4.535),
    (Side::Right, EventKind::FootOff, 4.65),
    (Side::Right, EventKind::FootStrike, 5.03),
];

fn fit_qualisys(path: &Path, events: EventChoice, threshold_n: Option<f64>) -> linkfit::Fitted {
    let mut req = FitRequest::new(path.to_str().unwrap(), "paper-lower-body");
    req.map = Some(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/maps/ior-lower-body.toml")
            .to_str()
            .unwrap()
            .into(),
    );
    req.events = events;
    req.event_threshold_n = threshold_n;
    linkfit::pipeline::run(&req).unwrap().fitted
}

/// The file frame of a time on the recording's clock (frame f at (f − 1) / rate).
fn file_frame(t: f64, rate: f64) -> i64 {
    (t * rate).round() as i64 + 1
}

/// Largest distance (frames: each event at its nearest frame) from each detected event to the
/// file's event of the same foot and kind nearest it; every detected event must have one within
/// `max`. Also the largest distance in time (frames, unrounded).
fn worst_against_file(
    detected: &[GaitEvent],
    file: &[GaitEvent],
    rate: f64,
    max: i64,
) -> (i64, f64) {
    let (mut worst, mut worst_t): (i64, f64) = (0, 0.0);
    for e in detected {
        let near = file
            .iter()
            .filter(|f| f.side == e.side && f.kind == e.kind)
            .min_by(|a, b| {
                (a.time_s - e.time_s)
                    .abs()
                    .total_cmp(&(b.time_s - e.time_s).abs())
            })
            .unwrap_or_else(|| panic!("{e:?}: no file event of that foot and kind"));
        let d = (near.frame - e.frame).abs();
        assert!(d <= max, "{e:?}: {d} frames from the file's {near:?}");
        worst = worst.max(d);
        worst_t = worst_t.max((near.time_s - e.time_s).abs() * rate);
    }
    (worst, worst_t)
}

#[test]
fn qualisys_cycles_from_the_file_and_the_plates() {
    let Some(path) = common::need::data_file("ezc3d-testFiles/Qualisys.c3d") else {
        return;
    };
    let f = fit_qualisys(&path, EventChoice::File, None);
    let c = f.cycles.as_ref().expect("cycles from the file's events");
    let rate = 200.0;
    assert_eq!(c.events.len(), 7);
    for (e, (side, kind, t)) in c.events.iter().zip(QUALISYS_EVENTS) {
        assert_eq!((e.side, e.kind), (side, kind));
        assert_eq!(e.frame + c.first_frame as i64, file_frame(t, rate), "{e:?}");
        assert_eq!(e.source.name(), "file");
    }
    let t = |i: usize| QUALISYS_EVENTS[i].2;
    for (side, (a, off, b)) in [(Side::Left, (0, 3, 4)), (Side::Right, (2, 5, 6))] {
        let s = c.side(side);
        assert_eq!(s.cycles.len(), 1, "{side:?}");
        let cy = &s.cycles[0];
        assert_eq!(
            cy.start.frame + c.first_frame as i64,
            file_frame(t(a), rate)
        );
        assert_eq!(cy.end.frame + c.first_frame as i64, file_frame(t(b), rate));
        let stride = t(b) - t(a);
        // C3D stores event times as 32-bit floats.
        assert!((cy.params.stride_time_s - stride).abs() < 1e-6);
        assert!((cy.params.cadence_steps_per_min - 120.0 / stride).abs() < 1e-4);
        let stance = 100.0 * (t(off) - t(a)) / stride;
        assert!((cy.params.stance_percent.unwrap() - stance).abs() < 1e-4);
        // A walk of about 1.4 m strides at about 1.5 m/s.
        let l = cy.params.stride_length_m.unwrap();
        assert!((1.3..1.5).contains(&l), "{l}");
        assert!((1.35..1.6).contains(&cy.params.speed_m_s.unwrap()));
        // Every angle of the side resampled over the cycle; the knee flexes 55-70° in swing.
        let knee = c
            .variable(if side == Side::Left {
                "l_knee_flexion"
            } else {
                "r_knee_flexion"
            })
            .unwrap();
        let curve = cy.curves[knee].as_ref().unwrap();
        let peak = curve.iter().cloned().fold(f64::MIN, f64::max).to_degrees();
        assert!((55.0..70.0).contains(&peak), "{side:?} knee peak {peak}");
        eprintln!(
            "Qualisys {side:?}: frames {}-{}, stride {:.3} s, {:.3} m, {:.3} m/s, stance {:.1} %, knee peak {peak:.1}°",
            cy.start.frame + c.first_frame as i64,
            cy.end.frame + c.first_frame as i64,
            stride,
            l,
            cy.params.speed_m_s.unwrap(),
            stance
        );
    }
    let file = c.events.clone();
    // The plates: one contact of each foot (plate 1 left, plate 2 right).
    for (threshold, max) in [(5.0, 2), (20.0, 5)] {
        let fp = fit_qualisys(&path, EventChoice::Auto, Some(threshold));
        let trial = &fp.trial;
        let input = GaitInput::from_fit(trial, &fp.model, &fp.fit, fp.kinematics.as_ref(), None);
        let c = gait_cycles(
            trial,
            &input,
            &CycleOptions {
                events: EventChoice::Plates,
                threshold_n: threshold,
                ..CycleOptions::default()
            },
        );
        // Plates alone make no cycle here (one step on each), and say so.
        let msg = c.unwrap_err().to_string();
        assert!(
            msg.contains("4 gait events") && msg.contains("(plate 1)"),
            "{msg}"
        );
        let (plate, contacts, _) = plate_events(trial, &input, threshold);
        assert_eq!(plate.len(), 4, "{contacts:?}");
        let (worst, worst_t) = worst_against_file(&plate, &file, rate, max);
        eprintln!(
            "Qualisys plates at {threshold} N: worst {worst} frames ({worst_t:.2} in time) from the file's events"
        );
    }
}

fn plate_events(
    trial: &Trial,
    input: &GaitInput,
    threshold: f64,
) -> (
    Vec<GaitEvent>,
    Vec<linkfit::cycles::PlateContact>,
    Vec<String>,
) {
    let outlines: Vec<linkfit::cycles::plates::FootOutline<'_>> = input
        .feet
        .iter()
        .map(|f| linkfit::cycles::plates::FootOutline {
            side: f.side,
            markers: f
                .markers
                .iter()
                .chain(f.heel.iter())
                .chain(f.toe.iter())
                .map(|m| m.positions.as_slice())
                .collect(),
        })
        .collect();
    linkfit::cycles::plates::plate_events(trial, &outlines, threshold, &[])
}

/// A marker's trajectory (the mean of `names`, present where all are).
fn traj(t: &Trial, names: &[String]) -> Option<Trajectory> {
    let idx: Vec<usize> = names
        .iter()
        .map(|n| t.markers.index_of(n))
        .collect::<Option<_>>()?;
    let positions = (0..t.n_frames())
        .map(|f| {
            let mut s = Vector3::zeros();
            for &i in &idx {
                s += t.markers.get(f, i)?;
            }
            Some(s / idx.len() as f64)
        })
        .collect();
    Some(Trajectory {
        name: names.join("+"),
        positions,
    })
}

/// What the cycles need from a Plug-in Gait trial's markers: the pelvis (mid-ASIS and PSIS or
/// SACR), each foot's heel, toe and ankle markers.
fn pig_input(t: &mut Trial) -> GaitInput {
    let labels: Vec<String> = t.markers.labels().to_vec();
    for (i, l) in labels.iter().enumerate() {
        if let Some((_, b)) = l.split_once(':') {
            t.markers.rename(i, b.to_string());
        }
    }
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let pelvis = [
        s(&["LASI", "RASI", "LPSI", "RPSI"]),
        s(&["LASI", "RASI", "SACR"]),
    ]
    .iter()
    .find_map(|n| traj(t, n))
    .expect("pelvis markers")
    .positions;
    let feet = [(Side::Right, "R"), (Side::Left, "L")]
        .into_iter()
        .map(|(side, p)| FootInput {
            side,
            segment: None,
            heel: traj(t, &[format!("{p}HEE")]),
            toe: traj(t, &[format!("{p}TOE")]),
            markers: ["ANK", "HEE", "TOE"]
                .iter()
                .filter_map(|m| traj(t, &[format!("{p}{m}")]))
                .collect(),
        })
        .collect();
    GaitInput {
        model: "Plug-in Gait markers".into(),
        pelvis,
        pelvis_anterior: None,
        feet,
        missing_feet: Vec::new(),
        series: Vec::new(),
    }
}

/// The cycles the file's events make, worked out here from the events alone: per side,
/// consecutive strikes with exactly one foot off of that side between them.
fn expected_cycles(events: &[GaitEvent], side: Side) -> Vec<(i64, i64)> {
    let mine: Vec<&GaitEvent> = events.iter().filter(|e| e.side == side).collect();
    let mut out = Vec::new();
    for (i, a) in mine.iter().enumerate() {
        if a.kind != EventKind::FootStrike {
            continue;
        }
        let Some(j) = (i + 1..mine.len()).find(|&j| mine[j].kind == EventKind::FootStrike) else {
            continue;
        };
        if j == i + 2 && mine[i + 1].kind == EventKind::FootOff {
            out.push((a.frame, mine[j].frame));
        }
    }
    out
}

#[test]
fn btk_and_c3d_org_walks_plates_agree_with_the_files_events() {
    let trials = [
        (
            "BTKData/Input/C3DSamples/PiG/PiG_Motion-FlatFoot-Full.c3d",
            4,
        ),
        ("BTKData/Input/C3DSamples/PiG/PiG_Motion3_FF.c3d", 6),
        ("BTKData/Input/C3DSamples/c3d.org/sample09/PlugInC3D.c3d", 4),
        ("BTKData/Input/C3DSamples/others/FunctionalWalk.c3d", 6),
        ("kineticstoolkit/data/walk.c3d", 5),
        ("nimblephysics/data/c3d/JA1Gait35.c3d", 8),
        // Plates whose centre of pressure lies metres off them (moments in N·mm labelled N·m):
        // the foot over the plate decides.
        ("c3dio/tests/c3d_org_samples/sample_03/gait-pig.c3d", 4),
        (
            "c3dio/tests/c3d_org_samples/sample_23/Vicon_analysis.c3d",
            6,
        ),
    ];
    let mut ran = 0;
    for (rel, n_plate_events) in trials {
        let Some(path) = common::need::data_file(rel) else {
            continue;
        };
        ran += 1;
        let mut t = linkfit::io::read_trial(&path).unwrap();
        // Older Vicon files store a missing marker as (0, 0, 0).
        linkfit::condition::condition(
            &mut t,
            &linkfit::condition::ConditionOptions {
                zeros_as_missing: true,
                ..Default::default()
            },
        )
        .unwrap();
        let input = pig_input(&mut t);
        let rate = t.point_rate_hz;
        let file = file_events(&t).events;
        assert!(file.len() >= 7, "{rel}: {} file events", file.len());
        // Cycles from the file's events, as their order gives them.
        let c: GaitCycles = gait_cycles(
            &t,
            &input,
            &CycleOptions {
                events: EventChoice::File,
                ..CycleOptions::default()
            },
        )
        .unwrap();
        for side in [Side::Right, Side::Left] {
            let got: Vec<(i64, i64)> = c
                .side(side)
                .cycles
                .iter()
                .map(|cy| (cy.start.frame, cy.end.frame))
                .collect();
            assert_eq!(got, expected_cycles(&file, side), "{rel} {side:?}");
        }
        // The plates at the default 20 N.
        let (plate, contacts, notes) = plate_events(&t, &input, 20.0);
        assert_eq!(plate.len(), n_plate_events, "{rel}: {contacts:?} {notes:?}");
        let (worst, worst_t) = worst_against_file(&plate, &file, rate, 2);
        eprintln!(
            "{rel}: {} file events, {} cycles from them; {} plate events, worst {worst} frames ({worst_t:.2} in time) from the file's ({rate} Hz)",
            file.len(),
            c.all_cycles().count(),
            plate.len()
        );
    }
    if ran == 0 {
        common::need::skip("the BTKData, Kinetics Toolkit and nimblephysics walks");
    }
}
