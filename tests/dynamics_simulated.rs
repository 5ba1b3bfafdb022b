//! Inverse dynamics on simulated trials with known answers (`simulate::contact`): the walking
//! leg stepping on force platforms with a prescribed ground reaction, whose joint moments the
//! simulation computes by its own (whole distal subsystem) balance.
//!
//! - exact kinematics (the simulation's closed-form states) → moments to 1e-6 of their peak;
//! - the exact poses through the differentiator → the differentiator's error, per joint;
//! - the whole pipeline (C3D written and read, Steps 1–3, inertial parameters from the model's
//!   tables) → the error, per joint;
//! - platform types 1–4 decoding the same load to the same force and centre of pressure.

use linkfit::dynamics::{
    self, plates::PlateOptions, BodyState, Chain, DynamicsOptions, Motion, SegmentInertia,
};
use linkfit::simulate::contact::{simulate_contact, ContactOptions, ContactTruth, PlateSpec};
use linkfit::simulate::SimOptions;
use nalgebra::{Matrix3, Vector3};

fn inertia(t: &ContactTruth) -> Vec<Option<SegmentInertia>> {
    t.inertia
        .iter()
        .enumerate()
        .map(|(s, i)| {
            (s > 0).then(|| SegmentInertia {
                segment: i.segment.clone(),
                mass_kg: i.mass_kg,
                com_m: i.com_m,
                inertia_kg_m2: i.inertia_kg_m2,
                length_m: None,
                source: "truth".into(),
            })
        })
        .collect()
}

fn exact_states(t: &ContactTruth) -> Vec<Vec<Option<BodyState>>> {
    t.states
        .iter()
        .map(|seg| {
            seg.iter()
                .map(|s| {
                    Some(BodyState {
                        rotation: Matrix3::from_fn(|i, j| s.rotation[i][j]),
                        com: Vector3::from(s.com_m),
                        com_acc: Vector3::from(s.com_acc_m_s2),
                        omega: Vector3::from(s.omega_rad_s),
                        alpha: Vector3::from(s.alpha_rad_s2),
                    })
                })
                .collect()
        })
        .collect()
}

fn centres(t: &ContactTruth) -> Vec<std::borrow::Cow<'static, [Option<Vector3<f64>>]>> {
    t.joint_centres_m
        .iter()
        .map(|c| {
            c.iter()
                .map(|p| Some(Vector3::from(*p)))
                .collect::<Vec<_>>()
                .into()
        })
        .collect()
}

/// Frames next to a contact's start or end: the ground reaction steps there (by 0.12 body
/// weights), and the average of a frame's analog samples over the step is part of it.
fn at_contact_edge(t: &ContactTruth, f: usize) -> bool {
    t.plates.iter().any(|p| {
        let l = |k: usize| p.cop_m.get(k).is_some_and(|c| c.is_some());
        (f > 0 && l(f) != l(f - 1)) || l(f) != l(f + 1)
    })
}

/// Per joint: max |moment − truth| / max |truth moment| over the frames where both exist (less
/// `skip` at each end, and the frames at contact edges when `edges` is false), and the same
/// for forces; and the number of frames compared.
fn errors_except(
    d: &dynamics::Dynamics,
    t: &ContactTruth,
    skip: usize,
    edges: bool,
) -> Vec<(f64, f64, usize)> {
    d.joints
        .iter()
        .zip(&t.joints)
        .map(|(j, tj)| {
            let n = tj.moment_nm.len();
            let peak_m = tj
                .moment_nm
                .iter()
                .map(|m| Vector3::from(*m).norm())
                .fold(0.0, f64::max);
            let peak_f = tj
                .force_n
                .iter()
                .map(|m| Vector3::from(*m).norm())
                .fold(0.0, f64::max);
            let (mut em, mut ef, mut k) = (0.0f64, 0.0f64, 0);
            for f in skip..n - skip {
                if !edges && at_contact_edge(t, f) {
                    continue;
                }
                if let Some(l) = j.lab[f] {
                    em = em.max((l.moment - Vector3::from(tj.moment_nm[f])).norm());
                    ef = ef.max((l.force - Vector3::from(tj.force_n[f])).norm());
                    k += 1;
                }
            }
            (em / peak_m, ef / peak_f, k)
        })
        .collect()
}

fn errors(d: &dynamics::Dynamics, t: &ContactTruth, skip: usize) -> Vec<(f64, f64, usize)> {
    errors_except(d, t, skip, true)
}

fn opts(mass: f64) -> DynamicsOptions {
    DynamicsOptions {
        body_mass_kg: mass,
        mass_source: "test".into(),
        ..DynamicsOptions::default()
    }
}

#[test]
fn exact_kinematics_recover_the_moments_to_1e6_of_their_peak() {
    let sim = simulate_contact(&ContactOptions {
        analog_per_frame: 1,
        ..ContactOptions::default()
    })
    .unwrap();
    let model = linkfit::model::load("paper-right-leg").unwrap();
    let reactions = dynamics::plate_reactions(&sim.trial, &PlateOptions::default(), &[]).unwrap();
    let chain = Chain {
        inertia: inertia(&sim.contact),
        motion: Motion::States(exact_states(&sim.contact)),
        centres: centres(&sim.contact),
        leg_lengths: vec![None; 3],
    };
    let d = dynamics::solve(&sim.trial, &model, chain, reactions, &opts(75.0)).unwrap();
    // Both platforms' contacts went to the foot.
    assert_eq!(d.contacts.len(), 2, "{:?}", d.contacts);
    assert!(
        d.contacts.iter().all(|c| c.segment == Some(3)),
        "{:?}",
        d.contacts
    );
    eprintln!("{:?}", d.warnings);
    assert!(d
        .warnings
        .iter()
        .any(|w| w.contains("off the force plates")));
    for (j, (em, ef, k)) in ["hip", "knee", "ankle"]
        .iter()
        .zip(errors(&d, &sim.contact, 0))
    {
        eprintln!(
            "exact kinematics, {j}: moment error {em:.2e} of peak, force {ef:.2e}, {k} frames"
        );
        // Every frame but those of the stances off the plates (stance 0 at the start, stance
        // 3 at the end: the foot is down there, its load unmeasured, so its moments missing).
        assert!(k > 1100, "{j}: {k} frames");
        assert!(em < 1e-6 && ef < 1e-6, "{j}: {em:e} {ef:e}");
    }
}

#[test]
fn the_differentiator_states_its_error_per_joint() {
    let sim = simulate_contact(&ContactOptions {
        analog_per_frame: 1,
        ..ContactOptions::default()
    })
    .unwrap();
    let model = linkfit::model::load("paper-right-leg").unwrap();
    let reactions = dynamics::plate_reactions(&sim.trial, &PlateOptions::default(), &[]).unwrap();
    let n = sim.trial.n_frames();
    let rate = sim.trial.point_rate_hz;
    let inertia = inertia(&sim.contact);
    let poses: Vec<std::borrow::Cow<[Option<linkfit::estimate::Pose>]>> = (0..4)
        .map(|s| {
            (0..n)
                .map(|f| {
                    let (o, a) = sim.walk.pose(s, f).unwrap();
                    Some(linkfit::estimate::Pose {
                        origin: o,
                        rotation: a,
                    })
                })
                .collect::<Vec<_>>()
                .into()
        })
        .collect();
    let chain = Chain {
        inertia,
        motion: Motion::Poses {
            poses,
            rate_hz: rate,
        },
        centres: centres(&sim.contact),
        leg_lengths: vec![None; 3],
    };
    let d = dynamics::solve(&sim.trial, &model, chain, reactions, &opts(75.0)).unwrap();
    // Interior frames (fourth-order differences) and all frames (the ends one-sided).
    let interior = errors(&d, &sim.contact, 2);
    let all = errors(&d, &sim.contact, 0);
    for (j, (i, a)) in ["hip", "knee", "ankle"]
        .iter()
        .zip(interior.iter().zip(&all))
    {
        eprintln!(
            "differentiator at {rate} Hz, {j}: moment error {:.2e} of peak inside, {:.2e} with the ends; force {:.2e}",
            i.0, a.0, i.1
        );
        assert!(i.0 < 2e-3 && i.1 < 2e-3, "{j}: {i:?}");
        assert!(a.0 < 2e-2, "{j}: {a:?}");
    }
}

#[test]
fn the_whole_pipeline_recovers_the_moments() {
    let sim = simulate_contact(&ContactOptions::default()).unwrap();
    let mut req = linkfit::FitRequest::new("walk.c3d", "paper-right-leg");
    req.dynamics = Some(linkfit::request::DynamicsRequest {
        mass_kg: Some(75.0),
        ..Default::default()
    });
    // In memory, and through a C3D file (float32 storage: at 4.8 m from the origin a
    // coordinate's resolution is 0.6 µm, which differentiated twice at 300 Hz is 0.3 m/s²).
    let dir = std::env::temp_dir().join(format!("linkfit-dyn-sim-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("walk.c3d");
    linkfit::io::write_trial(&path, &sim.trial).unwrap();
    let model = || linkfit::model::load("paper-right-leg").unwrap();
    let in_memory =
        linkfit::pipeline::run_trial(&req, model(), None, sim.trial.clone(), None).unwrap();
    req.trial = path.display().to_string();
    let from_file = linkfit::pipeline::run(&req).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    for (what, fitted, tol) in [
        ("in memory", &in_memory, 1e-3),
        ("through C3D", &from_file, 2e-2),
    ] {
        let d = fitted.dynamics.as_ref().unwrap();
        assert_eq!(d.contacts.len(), 2);
        for (s, i) in d.inertia.iter().enumerate().skip(1) {
            let i = i.as_ref().unwrap();
            let t = &sim.contact.inertia[s];
            assert!((i.mass_kg - t.mass_kg).abs() < 1e-9, "{}", i.segment);
        }
        let inside = errors_except(d, &sim.contact, 2, false);
        let all = errors(d, &sim.contact, 2);
        for (j, ((em, ef, k), (ea, _, _))) in
            ["hip", "knee", "ankle"].iter().zip(inside.iter().zip(&all))
        {
            eprintln!("pipeline {what} (300 Hz, 4 analog samples per frame), {j}: moment error {em:.2e} of peak, force {ef:.2e} ({k} frames); {ea:.2e} with the contact edges");
            assert!(*em < tol && *ef < tol, "{what} {j}: {em:e} {ef:e}");
            assert!(*k > 1100);
            assert!(*ea < 0.2, "{j}: {ea}");
        }
    }
}

#[test]
fn every_plate_type_decodes_the_same_load_to_the_same_force_and_cop() {
    let sim = simulate_contact(&ContactOptions {
        walk: SimOptions {
            yaw_deg: 30.0,
            ..SimOptions::default()
        },
        plates: (1..=4).map(|kind| PlateSpec { kind, stance: 1 }).collect(),
        analog_per_frame: 1,
        ..ContactOptions::default()
    })
    .unwrap();
    // Through a C3D file (float storage) too.
    let bytes = linkfit::io::c3d::to_bytes(&sim.trial, None).unwrap();
    let back = linkfit::io::c3d::read_bytes(&bytes, std::path::Path::new("types.c3d")).unwrap();
    for (trial, tol_n, tol_m) in [(&sim.trial, 1e-9, 1e-12), (&back, 2e-3, 2e-6)] {
        let r = dynamics::plate_reactions(trial, &PlateOptions::default(), &[]).unwrap();
        assert_eq!(r.len(), 4);
        let truth = &sim.contact.plates[0];
        let (mut df, mut dc, mut dt) = (0.0f64, 0.0f64, 0.0f64);
        for t in 0..trial.n_frames() {
            for p in &r {
                let f = Vector3::from(truth.force_n[t]);
                df = df.max((p.force[t] - f).norm());
                match (p.cop[t], truth.cop_m[t]) {
                    (Some(c), Some(tc)) => {
                        dc = dc.max((c - Vector3::from(tc)).norm());
                        dt = dt.max(
                            (p.free_moment[t].unwrap() - truth.free_moment_nm[t].unwrap()).abs(),
                        );
                    }
                    (None, None) => {}
                    (a, b) => panic!("frame {t}: {} loaded {:?}, truth {:?}", p.name, a, b),
                }
            }
        }
        eprintln!("types 1-4 against the prescribed load: force {df:.1e} N, COP {dc:.1e} m, free moment {dt:.1e} N·m");
        assert!(df < tol_n && dc < tol_m && dt < tol_n, "{df} {dc} {dt}");
    }
}

#[test]
fn noise_and_an_offset_removed_by_the_zero_baseline() {
    let sim = simulate_contact(&ContactOptions {
        channel_noise_n: 2.0,
        channel_offset_n: 60.0,
        ..ContactOptions::default()
    })
    .unwrap();
    let r = dynamics::plate_reactions(&sim.trial, &PlateOptions::default(), &[]).unwrap();
    for (p, truth) in r.iter().zip(&sim.contact.plates) {
        assert!(
            matches!(
                p.source,
                dynamics::ReactionSource::Plate {
                    baseline: dynamics::plates::Baseline::Zero { .. },
                    ..
                }
            ),
            "{:?}",
            p.source
        );
        let mut worst = 0.0f64;
        for t in 0..r[0].force.len() {
            if at_contact_edge(&sim.contact, t) {
                continue;
            }
            worst = worst.max((p.force[t] - Vector3::from(truth.force_n[t])).norm());
        }
        // Noise of 2 N per channel (type 4: 2 N / 500 N/V per volt channel, so up to 4 N on Fz
        // through the calibration matrix, plus its cross-talk), averaged over 4 samples; the
        // 60 N offset must be gone.
        assert!(worst < 15.0, "{}: {worst} N", p.name);
    }
}

/// The clinical moments are the generalised forces of the clinical angles: the joint power
/// `M · (ω_distal − ω_proximal)` equals `Σ Qᵢ q̇ᵢ` with `q̇ᵢ` the angles' rates (differentiated
/// here by central differences), for both Euler sequences; and the moment columns in the
/// proximal, distal and lab frames are one vector turned by the segments' postures.
#[test]
fn clinical_moments_are_the_angles_generalised_forces_and_frames_agree() {
    let sim = simulate_contact(&ContactOptions::default()).unwrap();
    for angles in [
        linkfit::request::AngleSequence::Xyz,
        linkfit::request::AngleSequence::Isb,
    ] {
        let mut req = linkfit::FitRequest::new("walk.c3d", "paper-right-leg");
        req.angles = angles;
        let mut runs = Vec::new();
        for frame in [
            linkfit::request::MomentFrame::Lab,
            linkfit::request::MomentFrame::Proximal,
            linkfit::request::MomentFrame::Distal,
        ] {
            req.dynamics = Some(linkfit::request::DynamicsRequest {
                mass_kg: Some(75.0),
                moments_in: frame,
                ..Default::default()
            });
            let model = linkfit::model::load("paper-right-leg").unwrap();
            runs.push(
                linkfit::pipeline::run_trial(&req, model, None, sim.trial.clone(), None).unwrap(),
            );
        }
        let f = &runs[0];
        let d = f.dynamics.as_ref().unwrap();
        let k = f.kinematics.as_ref().unwrap();
        let rate = f.fit.point_rate_hz;
        for (ji, j) in d.joints.iter().enumerate() {
            let ang = &k.joints[ji];
            let peak = j.power.iter().flatten().fold(0.0f64, |a, p| a.max(p.abs()));
            let mut worst = 0.0f64;
            for t in 2..f.fit.n_frames - 2 {
                let (Some(p), Some(q), Some(a0), Some(a1)) = (
                    j.power[t],
                    j.clinical[t],
                    ang.clinical(t - 1, k.sequence),
                    ang.clinical(t + 1, k.sequence),
                ) else {
                    continue;
                };
                let sum: f64 = (0..3).map(|c| q[c] * (a1[c] - a0[c]) * rate / 2.0).sum();
                worst = worst.max((sum - p).abs());
            }
            eprintln!(
                "{angles:?} {}: |P − Σ Q q̇| ≤ {:.2e} of the peak power {peak:.1} W",
                j.name,
                worst / peak
            );
            // Central differences of the angles at 300 Hz: about 1e-3 where the knee flexes fast.
            assert!(worst / peak < 4e-3, "{}: {worst}", j.name);
            // Frames: proximal = A_pᵀ lab, distal = A_cᵀ lab.
            let (prox, dist) = (
                &runs[1].dynamics.as_ref().unwrap().joints[ji],
                &runs[2].dynamics.as_ref().unwrap().joints[ji],
            );
            for t in (10..f.fit.n_frames - 10).step_by(97) {
                let (Some(l), Some(p), Some(c)) = (j.moment[t], prox.moment[t], dist.moment[t])
                else {
                    continue;
                };
                let ap = k.segments[j.parent].poses.poses[t].unwrap().rotation;
                let ac = k.segments[j.child].poses.poses[t].unwrap().rotation;
                assert!((ap * p - l).norm() < 1e-9 && (ac * c - l).norm() < 1e-9);
            }
        }
    }
}
