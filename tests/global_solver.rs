//! The global solver's core on chains with known answers, built here with nalgebra's own
//! rotations (not the solver's): a pelvis (free), a thigh on a spherical hip, a shank on a
//! hinge knee, a foot on a universal ankle.
//!
//! - exact markers: every link pose is recovered within 1e-9 m / 1e-9 rad, from a rigid start,
//!   warm or cold;
//! - missing markers: the markers left fix what they can (a thigh with one marker is still
//!   fixed through the knee), and a link they cannot fix is missing with a reason, never
//!   extrapolated;
//! - bad chains (parallel universal axes, an axis of zero length, a second root) are errors
//!   naming the link; a frame that cannot converge says so.

use linkfit::estimate::{MissingReason, Pose};
use linkfit::solver::{
    solve_frames, Chain, ChainError, ChainLink, ChainMarker, ChainState, FrameStatus, JointType,
    Observations, SolverOptions, Start,
};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

fn rot(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).into_inner()
}

fn euler(x: f64, y: f64, z: f64) -> Matrix3<f64> {
    rot(Vector3::x(), x) * rot(Vector3::y(), y) * rot(Vector3::z(), z)
}

const R_HIP: [f64; 3] = [-0.05, -0.08, 0.08];
const R_KNEE_T: [f64; 3] = [0.01, -0.40, 0.0];
const R_HIP_T: [f64; 3] = [0.0, 0.02, -0.01];
const R_KNEE_S: [f64; 3] = [-0.005, 0.03, 0.002];
const R_ANKLE_S: [f64; 3] = [0.0, -0.39, 0.0];
const R_ANKLE_F: [f64; 3] = [-0.03, 0.05, 0.0];

/// (link, local position) of the 14 markers.
fn marker_locals() -> Vec<(usize, Vector3<f64>)> {
    let v = Vector3::new;
    vec![
        (0, v(0.0, 0.0, 0.12)),
        (0, v(0.0, 0.0, -0.12)),
        (0, v(-0.15, 0.02, 0.045)),
        (0, v(-0.15, 0.02, -0.045)),
        (1, v(-0.005, 0.0, 0.07)),
        (1, v(-0.004, -0.38, 0.047)),
        (1, v(0.002, -0.38, -0.044)),
        (2, v(0.04, -0.05, 0.008)),
        (2, v(-0.005, -0.03, 0.042)),
        (2, v(-0.01, -0.40, 0.035)),
        (2, v(0.008, -0.39, -0.035)),
        (3, v(-0.09, 0.01, -0.003)),
        (3, v(0.11, -0.005, -0.012)),
        (3, v(0.085, -0.005, 0.035)),
    ]
}

fn chain() -> Chain {
    let v = Vector3::from;
    let links = vec![
        ChainLink {
            name: "pelvis".into(),
            parent: None,
            joint: JointType::Spherical,
            cos_between: 0.0,
            r_parent: Vector3::zeros(),
            r_child: Vector3::zeros(),
        },
        ChainLink {
            name: "thigh".into(),
            parent: Some(0),
            joint: JointType::Spherical,
            cos_between: 0.0,
            r_parent: v(R_HIP),
            r_child: v(R_HIP_T),
        },
        ChainLink {
            name: "shank".into(),
            parent: Some(1),
            joint: JointType::Hinge {
                axis_parent: Vector3::z(),
                axis_child: Vector3::z(),
            },
            cos_between: 0.0,
            r_parent: v(R_KNEE_T),
            r_child: v(R_KNEE_S),
        },
        ChainLink {
            name: "foot".into(),
            parent: Some(2),
            joint: JointType::Universal {
                axis_parent: Vector3::z(),
                axis_child: Vector3::x(),
            },
            cos_between: 0.0,
            r_parent: v(R_ANKLE_S),
            r_child: v(R_ANKLE_F),
        },
    ];
    let markers = marker_locals()
        .into_iter()
        .enumerate()
        .map(|(i, (link, local))| ChainMarker {
            name: format!("m{i}"),
            link,
            local,
            weight: 1.0,
        })
        .collect();
    Chain::new(links, markers).unwrap()
}

/// True link poses in frame t: a walk-like motion, built link by link.
fn truth(t: usize) -> [Pose; 4] {
    let w = t as f64 / 40.0;
    let a0 = rot(Vector3::z(), 0.3) * euler(0.07 * w.sin(), 0.1 * (w + 1.0).sin(), 0.05 * w.cos());
    let o0 = Vector3::new(0.01 * t as f64, 0.02 * w.sin(), 0.95);
    let a1 = a0 * euler(0.15 * w.sin(), 0.2 * (w + 0.5).cos(), 0.4 * w.sin());
    let o1 = o0 + a0 * Vector3::from(R_HIP) - a1 * Vector3::from(R_HIP_T);
    let a2 = a1 * rot(Vector3::z(), -0.6 * (1.0 - w.cos()));
    let o2 = o1 + a1 * Vector3::from(R_KNEE_T) - a2 * Vector3::from(R_KNEE_S);
    let a3 =
        a2 * rot(Vector3::z(), 0.3 * (w + 2.0).sin()) * rot(Vector3::x(), 0.15 * (1.3 * w).sin());
    let o3 = o2 + a2 * Vector3::from(R_ANKLE_S) - a3 * Vector3::from(R_ANKLE_F);
    [(o0, a0), (o1, a1), (o2, a2), (o3, a3)].map(|(origin, rotation)| Pose { origin, rotation })
}

fn markers_of(frames: usize, drop: &dyn Fn(usize, usize) -> bool) -> Vec<[f64; 3]> {
    let locals = marker_locals();
    let mut raw = Vec::with_capacity(frames * locals.len());
    for t in 0..frames {
        let p = truth(t);
        for (i, (l, v)) in locals.iter().enumerate() {
            let x = p[*l].transform(v);
            raw.push(if drop(t, i) {
                [f64::NAN; 3]
            } else {
                [x.x, x.y, x.z]
            });
        }
    }
    raw
}

fn reference(chain: &Chain) -> ChainState {
    chain.state(truth(0)[0], &[Matrix3::identity(); 4])
}

/// The angle (rad) of the rotation between two postures, from the skew part (exact for small
/// angles, where the arc cosine of the trace is not).
fn angle(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let r = a.transpose() * b;
    let s = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    )
    .norm()
        / 2.0;
    s.atan2((r.trace() - 1.0) / 2.0)
}

#[test]
fn exact_markers_give_the_true_poses() {
    let chain = chain();
    assert_eq!(chain.n_dof(), 6 + 3 + 1 + 2);
    let frames = 300;
    let raw = markers_of(frames, &|_, _| false);
    let cols: Vec<usize> = (0..14).collect();
    let obs = Observations {
        raw: &raw,
        stride: 14,
        columns: &cols,
    };
    for warm in [true, false] {
        let opts = SolverOptions {
            warm_start: warm,
            ..SolverOptions::default()
        };
        let sol = solve_frames(&chain, &obs, None, &reference(&chain), &opts);
        let (mut worst_o, mut worst_a) = (0.0f64, 0.0f64);
        for t in 0..frames {
            let f = &sol.frames[t];
            assert_eq!(f.status, FrameStatus::Converged, "frame {t}: {f:?}");
            assert!(f.rms_m.unwrap() < 1e-9);
            for (l, want) in truth(t).iter().enumerate() {
                let got = sol.links[l][t].unwrap();
                worst_o = worst_o.max((got.origin - want.origin).norm());
                worst_a = worst_a.max(angle(&got.rotation, &want.rotation));
            }
        }
        let its: Vec<u32> = sol.frames.iter().map(|f| f.iterations).collect();
        println!(
            "exact markers, warm {warm}: worst origin {worst_o:.1e} m, posture {worst_a:.1e} rad; iterations mean {:.2}, max {}",
            its.iter().sum::<u32>() as f64 / its.len() as f64,
            its.iter().max().unwrap()
        );
        assert!(worst_o < 1e-9 && worst_a < 1e-9);
        if warm {
            assert_eq!(sol.frames[0].start, Start::Rigid);
            assert!(sol.frames[1..].iter().all(|f| f.start == Start::Warm));
        } else {
            assert!(sol.frames.iter().all(|f| f.start == Start::Rigid));
        }
    }
}

#[test]
fn missing_markers_fix_what_they_can_and_nothing_more() {
    let chain = chain();
    let frames = 120;
    // Frames 20-39: only GT left on the thigh (the knee, through the shank, fixes the rest).
    // Frames 50-69: the foot's markers gone. Frames 80-89: the shank's gone and one foot
    // marker.
    let drop = |t: usize, i: usize| {
        (20..40).contains(&t) && (i == 5 || i == 6)
            || (50..70).contains(&t) && i >= 11
            || (80..90).contains(&t) && (7..=11).contains(&i)
    };
    let raw = markers_of(frames, &drop);
    let cols: Vec<usize> = (0..14).collect();
    let obs = Observations {
        raw: &raw,
        stride: 14,
        columns: &cols,
    };
    let sol = solve_frames(
        &chain,
        &obs,
        None,
        &reference(&chain),
        &SolverOptions::default(),
    );
    for t in 0..frames {
        for (l, want) in truth(t).iter().enumerate() {
            let foot_gone = (50..70).contains(&t) && l == 3;
            let shank_gone = (80..90).contains(&t) && (l == 3 || l == 2);
            match sol.links[l][t] {
                Ok(p) => {
                    assert!(!foot_gone, "frame {t}: the foot has no markers but a pose");
                    assert!((p.origin - want.origin).norm() < 1e-9, "frame {t} link {l}");
                    assert!(angle(&p.rotation, &want.rotation) < 1e-9);
                }
                Err(r) => {
                    assert!(foot_gone || shank_gone, "frame {t} link {l}: {r:?}");
                    assert_eq!(r, MissingReason::NotFixed);
                }
            }
        }
    }
    // With two foot markers and none on the shank, the hinge knee and the universal ankle (three
    // rotations) are still fixed by the foot's two markers (six equations).
    assert!(sol.links[2][85].is_ok() && sol.links[3][85].is_ok());
    assert!(
        sol.links[1][30].is_ok(),
        "a thigh with GT alone is fixed through the knee"
    );
    assert!(sol.residual(60, 12).is_none());
    assert!(sol.residual(60, 0).unwrap() < 1e-9);
}

#[test]
fn too_few_markers_and_non_convergence_are_reported() {
    let chain = chain();
    let drop = |t: usize, i: usize| t == 3 && i >= 2;
    let raw = markers_of(10, &drop);
    let cols: Vec<usize> = (0..14).collect();
    let obs = Observations {
        raw: &raw,
        stride: 14,
        columns: &cols,
    };
    let sol = solve_frames(
        &chain,
        &obs,
        None,
        &reference(&chain),
        &SolverOptions::default(),
    );
    assert_eq!(sol.frames[3].status, FrameStatus::TooFewMarkers);
    assert!(sol
        .links
        .iter()
        .all(|l| l[3] == Err(MissingReason::NotFixed)));
    assert_eq!(sol.frames[4].status, FrameStatus::Converged);
    // One iteration from the rigid start cannot converge: the frame says so and has no pose.
    let opts = SolverOptions {
        max_iterations: 1,
        warm_start: false,
        ..SolverOptions::default()
    };
    let sol = solve_frames(&chain, &obs, None, &reference(&chain), &opts);
    assert_eq!(sol.frames[0].status, FrameStatus::MaxIterations);
    assert!(sol
        .links
        .iter()
        .all(|l| l[0] == Err(MissingReason::NotConverged)));
    assert!(sol.frames[0]
        .status
        .describe(&opts)
        .contains("did not converge in 1 iterations"));
}

#[test]
fn unsolvable_chains_are_errors_naming_the_link() {
    let good = chain();
    let mut links = good.links().to_vec();
    links[3].cos_between = 1.0;
    let e = Chain::new(links, good.markers().to_vec()).unwrap_err();
    assert!(
        matches!(&e, ChainError::UnsolvableJoint { link, .. } if link == "foot"),
        "{e}"
    );
    assert!(e.to_string().contains("declare a hinge"), "{e}");
    let mut links = good.links().to_vec();
    links[2].joint = JointType::Hinge {
        axis_parent: Vector3::zeros(),
        axis_child: Vector3::z(),
    };
    let e = Chain::new(links, good.markers().to_vec()).unwrap_err();
    assert!(
        e.to_string().contains("shank") && e.to_string().contains("no direction"),
        "{e}"
    );
    let mut links = good.links().to_vec();
    links[2].parent = None;
    assert!(matches!(
        Chain::new(links, good.markers().to_vec()),
        Err(ChainError::Structure { .. })
    ));
    let mut markers = good.markers().to_vec();
    markers[0].weight = -1.0;
    assert!(matches!(
        Chain::new(good.links().to_vec(), markers),
        Err(ChainError::Marker { .. })
    ));
}

#[test]
fn a_link_its_markers_can_never_fix_is_found_before_solving() {
    use linkfit::solver::solve::fixed_links_at;
    let good = chain();
    let reference = reference(&good);
    let opts = SolverOptions::default();
    assert_eq!(fixed_links_at(&good, &reference, &opts), vec![true; 4]);
    // The foot with one marker on a universal ankle: two rotations, one marker off the ankle:
    // fixed. The same foot on a spherical ankle: it can spin about the line from the ankle to
    // its marker: never fixed.
    let one_foot_marker: Vec<ChainMarker> = good
        .markers()
        .iter()
        .filter(|m| m.link != 3 || m.name == "m12")
        .cloned()
        .collect();
    let c = Chain::new(good.links().to_vec(), one_foot_marker.clone()).unwrap();
    assert_eq!(fixed_links_at(&c, &reference, &opts), vec![true; 4]);
    let mut links = good.links().to_vec();
    links[3].joint = JointType::Spherical;
    let c = Chain::new(links, one_foot_marker).unwrap();
    assert_eq!(
        fixed_links_at(&c, &reference, &opts),
        vec![true, true, true, false]
    );
}
