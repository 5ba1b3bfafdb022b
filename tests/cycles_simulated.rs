//! Gait cycles on a simulated walk with known cadence, stride length, foot strikes and joint
//! angles (`linkfit::simulate::walk`): events from the kinematics within one frame of the
//! truth, spatio-temporal parameters within 1 % of it, resampled curves equal to the
//! closed-form angles within 1e-6 rad — under several lab headings, and through a C3D file.

use linkfit::cycles::{gait_cycles, CycleOptions, EventKind, GaitCycles, GaitInput, POINTS};
use linkfit::model::Side;
use linkfit::request::EventChoice;
use linkfit::simulate::walk::{simulate_walk, WalkOptions, WalkSimulation};
use linkfit::FitRequest;

fn fit_and_cycle(sim: &WalkSimulation, choice: EventChoice) -> GaitCycles {
    let model = linkfit::model::load("paper-lower-body").unwrap();
    let req = FitRequest::new("", "paper-lower-body");
    let f = linkfit::pipeline::run_trial(&req, model, None, sim.trial.clone(), None).unwrap();
    let input = GaitInput::from_fit(&f.trial, &f.model, &f.fit, f.kinematics.as_ref(), None);
    let opts = CycleOptions {
        events: choice,
        ..CycleOptions::default()
    };
    gait_cycles(&f.trial, &input, &opts).unwrap()
}

fn check_events(sim: &WalkSimulation, c: &GaitCycles) -> f64 {
    let rate = sim.truth.options.rate_hz;
    let w = 0.6; // the detector's windows reach 0.15 s (extremum) and 0.6 s (prominence)
    let dur = (sim.trial.n_frames() - 1) as f64 / rate;
    let mut worst: f64 = 0.0;
    for t in &sim.truth.events {
        let kind = if t.strike {
            EventKind::FootStrike
        } else {
            EventKind::FootOff
        };
        let found = c
            .events
            .iter()
            .filter(|e| e.side == t.side && e.kind == kind)
            .min_by(|a, b| {
                (a.time_s - t.time_s)
                    .abs()
                    .total_cmp(&(b.time_s - t.time_s).abs())
            });
        let interior = t.time_s > 0.15 && t.time_s < dur - 0.15;
        match found {
            Some(e) if (e.time_s - t.time_s).abs() < 0.5 => {
                let frames = (e.time_s - t.time_s).abs() * rate;
                let frame_off = (e.frame - (t.time_s * rate).round() as i64).abs();
                assert!(
                    frame_off <= 1,
                    "{t:?}: detected at frame {} ({frames} frames)",
                    e.frame
                );
                worst = worst.max(frames);
            }
            _ => assert!(
                !interior || t.time_s < w || t.time_s > dur - w,
                "{t:?} not detected"
            ),
        }
    }
    worst
}

#[test]
fn kinematic_events_parameters_and_curves_match_the_truth() {
    for yaw in [0.0, 37.0, 180.0, -100.0] {
        let o = WalkOptions {
            yaw_deg: yaw,
            start_m: [2.0, -3.0],
            ..WalkOptions::default()
        };
        let sim = simulate_walk(&o).unwrap();
        let c = fit_and_cycle(&sim, EventChoice::Kinematics);
        let worst = check_events(&sim, &c);
        eprintln!("yaw {yaw}: worst event {worst:.4} frames");
        let t = &sim.truth;
        let (mut worst_rel, mut worst_curve): (f64, f64) = (0.0, 0.0);
        for side in [Side::Right, Side::Left] {
            let s = c.side(side);
            assert!(s.cycles.len() >= 3, "{side:?}: {} cycles", s.cycles.len());
            for cy in &s.cycles {
                let p = &cy.params;
                let mut rel = |x: f64, want: f64| {
                    let r = ((x - want) / want).abs();
                    worst_rel = worst_rel.max(r);
                    r
                };
                assert!(rel(p.stride_time_s, t.stride_time_s) < 0.01);
                assert!(rel(p.cadence_steps_per_min, t.cadence_steps_per_min) < 0.01);
                assert!(
                    rel(p.stride_length_m.unwrap(), t.stride_length_m) < 0.01,
                    "{p:?}"
                );
                assert!(rel(p.speed_m_s.unwrap(), t.speed_m_s) < 0.01);
                if let Some(sl) = p.step_length_m {
                    assert!(rel(sl, t.step_length_m) < 0.01, "{p:?}");
                    assert!(
                        rel(p.step_width_m.unwrap(), t.step_width_m) < 0.01,
                        "{p:?} {}",
                        t.step_width_m
                    );
                }
                assert!(
                    rel(p.stance_percent.unwrap(), t.stance_percent) < 0.01,
                    "{p:?} {}",
                    t.stance_percent
                );
                if let Some(d) = p.double_support_percent {
                    assert!(
                        rel(d, t.double_support_percent) < 0.01,
                        "{p:?} {}",
                        t.double_support_percent
                    );
                }
                // Curves against the closed form.
                let prefix = if side == Side::Right { "r" } else { "l" };
                let mut max_err: f64 = 0.0;
                for (joint, names) in [
                    ("hip", ["flexion", "adduction", "internal_rotation"]),
                    ("knee", ["flexion", "adduction", "internal_rotation"]),
                    ("ankle", ["dorsiflexion", "inversion", "internal_rotation"]),
                ] {
                    let j = format!("{prefix}_{joint}");
                    for (k, n) in names.iter().enumerate() {
                        let v = c.variable(&format!("{j}_{n}")).unwrap();
                        let curve = cy.curves[v].as_ref().unwrap();
                        assert_eq!(curve.len(), POINTS);
                        for (pc, x) in curve.iter().enumerate() {
                            let time = cy.start.time_s
                                + (cy.end.time_s - cy.start.time_s) * pc as f64 / 100.0;
                            let want = t.clinical(&j, time).unwrap()[k];
                            max_err = max_err.max((x - want).abs());
                        }
                    }
                }
                assert!(max_err < 1e-6, "{side:?}: {max_err}");
                worst_curve = worst_curve.max(max_err);
            }
        }
        eprintln!(
            "yaw {yaw}: worst parameter {:.4} %, worst curve {worst_curve:.2e} rad",
            worst_rel * 100.0
        );
    }
}

/// The report's gait section on the simulated walk: each side's mean curve is the closed form
/// (the walk is periodic, so every cycle is the same), its SD nil, its toe-off the true stance;
/// the page draws a band and a toe-off line per side and plot, and marks the events.
#[test]
fn report_gait_section_shows_the_truth() {
    use linkfit::report::gait::GaitReport;
    let sim = simulate_walk(&WalkOptions::default()).unwrap();
    let model = linkfit::model::load("paper-lower-body").unwrap();
    let req = FitRequest::new("", "paper-lower-body");
    let f = linkfit::pipeline::run_trial(&req, model, None, sim.trial.clone(), None).unwrap();
    let c = f.cycles.as_ref().expect("cycles (auto: kinematics)");
    let g = GaitReport::from_cycles(c);
    let t = &sim.truth;
    for (k, side) in [(0, Side::Right), (1, Side::Left)] {
        let to = g.toe_off_percent[k].unwrap();
        assert!(
            (to - t.stance_percent).abs() / t.stance_percent < 0.01,
            "{to}"
        );
        assert_eq!(g.cycles[k], c.side(side).cycles.len());
    }
    let knee = g.plots.iter().find(|p| p.title == "knee flexion").unwrap();
    for (curves, joint, side) in [
        (&knee.right, "r_knee", Side::Right),
        (&knee.left, "l_knee", Side::Left),
    ] {
        let curves = curves.as_ref().unwrap();
        let mean = curves.mean.as_ref().unwrap();
        let sd = curves.sd.as_ref().unwrap();
        let cycles = &c.side(side).cycles;
        for (p, (m, s)) in mean.iter().zip(sd).enumerate() {
            // The closed form at each cycle's own p %, averaged.
            let v: Vec<f64> = cycles
                .iter()
                .map(|cy| {
                    let time =
                        cy.start.time_s + (cy.end.time_s - cy.start.time_s) * p as f64 / 100.0;
                    t.clinical(joint, time).unwrap()[0].to_degrees()
                })
                .collect();
            let want = v.iter().sum::<f64>() / v.len() as f64;
            let want_sd =
                (v.iter().map(|x| (x - want).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
            assert!((m - want).abs() < 1e-4, "{joint} {p} %: {m} vs {want}");
            assert!(
                (s - want_sd).abs() < 1e-4,
                "{joint} {p} %: SD {s} vs {want_sd}"
            );
            // The cycles differ only by where a frame-sampled event falls: a small SD.
            assert!(*s < 0.1, "{joint} {p} %: SD {s}");
        }
    }
    assert_eq!(g.plots.len(), 9, "hip, knee, ankle × three planes");
    let html = linkfit::report::render_html(&linkfit::report::ReportData::from_fitted(&f));
    assert!(html.contains("<section id=\"gait\">"));
    assert_eq!(html.matches("class=\"band\"").count(), 9 * 2);
    assert!(html.matches("class=\"mark\"").count() >= 9 * 2 + c.events.len());
    assert!(html.contains("list=\"gait-events\""));
}

/// The true events written as a C3D file's `EVENT` group (first frame 101) and read back:
/// `--events file` gives every true event at its nearest frame and the parameters within 1 %.
#[test]
fn true_events_through_a_c3d_file() {
    let sim = simulate_walk(&WalkOptions {
        file_events: true,
        first_frame: 101,
        ..WalkOptions::default()
    })
    .unwrap();
    let dir = std::env::temp_dir().join(format!("linkfit-cycles-c3d-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("walk.c3d");
    linkfit::io::c3d::write(&path, &sim.trial).unwrap();
    let trial = linkfit::io::read_trial(&path).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(trial.events.len(), sim.truth.events.len());
    let c = fit_and_cycle(
        &WalkSimulation {
            trial,
            truth: sim.truth.clone(),
        },
        EventChoice::File,
    );
    let rate = sim.truth.options.rate_hz;
    assert_eq!(c.events.len(), sim.truth.events.len());
    for (e, t) in c.events.iter().zip(&sim.truth.events) {
        assert_eq!(e.side, t.side);
        assert_eq!(e.kind == EventKind::FootStrike, t.strike);
        assert_eq!(e.frame, (t.time_s * rate).round() as i64, "{e:?} {t:?}");
        assert!((e.time_s - t.time_s).abs() < 1e-5, "{e:?} {t:?}");
        assert_eq!(e.source.name(), "file");
    }
    for cy in c.all_cycles() {
        let rel = |x: f64, want: f64| ((x - want) / want).abs();
        assert!(rel(cy.params.stride_time_s, sim.truth.stride_time_s) < 1e-4);
        assert!(
            rel(
                cy.params.stride_length_m.unwrap(),
                sim.truth.stride_length_m
            ) < 0.01
        );
        assert!(rel(cy.params.stance_percent.unwrap(), sim.truth.stance_percent) < 0.01);
    }
    assert!(c.all_cycles().count() >= 6);
}

/// On a treadmill (the pelvis stays in place, the belt carries the feet back): the walking
/// direction comes from the pelvis's anterior axis, the kinematic events are still within one
/// frame of the truth, and lengths and speed are missing (null), never zero.
#[test]
fn treadmill_walk_has_events_and_no_lengths() {
    let o = WalkOptions {
        yaw_deg: 62.0,
        ..WalkOptions::default()
    };
    let mut sim = simulate_walk(&o).unwrap();
    // The belt: every marker carried back by the walk's own progression.
    let heading = nalgebra::Vector3::new(
        o.yaw_deg.to_radians().cos(),
        o.yaw_deg.to_radians().sin(),
        0.0,
    );
    let m = &mut sim.trial.markers;
    for f in 0..m.n_frames() {
        let back = heading * (o.speed_m_s * f as f64 / o.rate_hz);
        for i in 0..m.n_markers() {
            let p = m.get(f, i).map(|p| p - back);
            m.set(f, i, p);
        }
    }
    let c = fit_and_cycle(&sim, EventChoice::Kinematics);
    assert!(
        c.progression.as_ref().is_some_and(|p| !p.progresses),
        "{:?}",
        c.progression
    );
    let worst = check_events(&sim, &c);
    eprintln!("treadmill: worst event {worst:.4} frames");
    assert!(c.all_cycles().count() >= 6);
    for cy in c.all_cycles() {
        assert!(cy.params.stride_length_m.is_none(), "{:?}", cy.params);
        assert!(cy.params.speed_m_s.is_none());
        let rel =
            (cy.params.stride_time_s - sim.truth.stride_time_s).abs() / sim.truth.stride_time_s;
        assert!(rel < 0.01);
    }
}
