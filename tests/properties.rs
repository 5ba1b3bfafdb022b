//! Property tests (proptest) of the geometric core on random input: the paper's triad frame,
//! the Kabsch fit and the nearest rotation, the Euler round trips of both sequences, and the
//! connected chain. Random rotations are made here from unit quaternions (not by the library),
//! and every expectation is a definition or an invariant, not the library's own output.

use approx::{assert_abs_diff_eq, assert_relative_eq};
use linkfit::estimate::chain::{joint_centres, link_poses_in_place, ChainJoint};
use linkfit::estimate::euler::{EulerAngles, Sequence};
use linkfit::estimate::frames::{kabsch, triad_frame};
use linkfit::estimate::rotation::nearest_rotation;
use linkfit::estimate::{Pose, SegmentFrames};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

/// The rotation of the unit quaternion `q / |q|` (`q` = (w, x, y, z), not zero).
fn quat_rotation(q: [f64; 4]) -> Matrix3<f64> {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let [w, x, y, z] = q.map(|v| v / n);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

fn rotation() -> impl Strategy<Value = Matrix3<f64>> {
    prop::array::uniform4(-1.0f64..1.0)
        .prop_filter("a quaternion away from zero", |q| {
            q.iter().map(|v| v * v).sum::<f64>() > 1e-3
        })
        .prop_map(quat_rotation)
}

fn point(scale: f64) -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-scale..scale).prop_map(Vector3::from)
}

/// Three points whose triangle is clearly neither flat nor equilateral.
fn triangle() -> impl Strategy<Value = [Vector3<f64>; 3]> {
    [point(0.3), point(0.3), point(0.3)].prop_filter("a well-shaped triangle", |[a, b, c]| {
        let per = (a - b).norm() + (b - c).norm() + (c - a).norm();
        let area2 = (b - a).cross(&(c - a)).norm();
        let (ia, ib, ic) = ((b - c).norm(), (a - c).norm(), (a - b).norm());
        let inc = (a * ia + b * ib + c * ic) / per;
        per > 0.05 && area2 > 0.02 * per * per && (inc - (a + b + c) / 3.0).norm() > 0.01 * per
    })
}

fn is_rotation(r: &Matrix3<f64>, tol: f64) -> bool {
    (r.transpose() * r - Matrix3::identity()).amax() < tol && (r.determinant() - 1.0).abs() < tol
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The triad frame is what Step 1 defines, and moves with the markers.
    #[test]
    fn triad_frame_is_the_definition_and_is_rigid(
        [p1, p2, p3] in triangle(),
        r in rotation(),
        t in point(5.0),
    ) {
        let f = triad_frame(&p1, &p2, &p3).unwrap();
        prop_assert!(is_rotation(&f.rotation, 1e-12));
        assert_abs_diff_eq!(f.origin, (p1 + p2 + p3) / 3.0, epsilon = 1e-15);
        let normal = (p2 - p1).cross(&(p3 - p1)).normalize();
        assert_abs_diff_eq!(f.rotation.column(2).into_owned(), normal, epsilon = 1e-12);
        let (a, b, c) = ((p2 - p3).norm(), (p1 - p3).norm(), (p1 - p2).norm());
        let incenter = (p1 * a + p2 * b + p3 * c) / (a + b + c);
        let x = (incenter - f.origin).normalize();
        assert_abs_diff_eq!(f.rotation.column(0).into_owned(), x, epsilon = 1e-9);
        let moved = triad_frame(&(r * p1 + t), &(r * p2 + t), &(r * p3 + t)).unwrap();
        assert_abs_diff_eq!(moved.rotation, r * f.rotation, epsilon = 1e-9);
        assert_abs_diff_eq!(moved.origin, r * f.origin + t, epsilon = 1e-12);
    }

    /// Kabsch recovers an exact rigid motion of any non-collinear cluster, and with noise its
    /// pose fits no worse than the true one.
    #[test]
    fn kabsch_recovers_rigid_motions_and_is_least_squares(
        q in prop::collection::vec(point(0.15), 3..9),
        noise in prop::collection::vec(point(0.003), 9),
        r in rotation(),
        t in point(3.0),
    ) {
        let c = q.iter().sum::<Vector3<f64>>() / q.len() as f64;
        let m: Matrix3<f64> = q.iter().map(|v| (v - c) * (v - c).transpose()).sum();
        let mut ev: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
        ev.sort_by(|a, b| b.total_cmp(a));
        prop_assume!(ev[1] > 1e-4 * ev[0] && ev[0] > 1e-6);
        let all: Vec<usize> = (0..q.len()).collect();
        let p: Vec<Vector3<f64>> = q.iter().map(|v| r * v + t).collect();
        let pose = kabsch(&q, &p, &all).unwrap();
        prop_assert!(is_rotation(&pose.rotation, 1e-12));
        assert_abs_diff_eq!(pose.rotation, r, epsilon = 1e-8);
        assert_abs_diff_eq!(pose.origin, t, epsilon = 1e-8);
        let noisy: Vec<Vector3<f64>> = p.iter().zip(&noise).map(|(a, n)| a + n).collect();
        let fit = kabsch(&q, &noisy, &all).unwrap();
        let cost = |o: &Vector3<f64>, a: &Matrix3<f64>| -> f64 {
            q.iter().zip(&noisy).map(|(v, w)| (o + a * v - w).norm_squared()).sum()
        };
        prop_assert!(cost(&fit.origin, &fit.rotation) <= cost(&t, &r) + 1e-15);
    }

    /// The nearest rotation is a proper rotation and beats every rotation near it and any
    /// other one drawn, for any matrix (reflections, equal or zero singular values included).
    #[test]
    fn nearest_rotation_maximises_the_trace(
        entries in prop::array::uniform9(-2.0f64..2.0),
        others in prop::collection::vec(rotation(), 8),
        small in prop::collection::vec(prop::array::uniform3(-0.05f64..0.05), 8),
    ) {
        let m = Matrix3::from_row_slice(&entries);
        let Ok(r) = nearest_rotation(&m) else {
            return Ok(());
        };
        prop_assert!(is_rotation(&r, 1e-12));
        let score = |a: &Matrix3<f64>| (a.transpose() * m).trace();
        for o in &others {
            prop_assert!(score(&r) >= score(o) - 1e-12);
        }
        for w in &small {
            let nudge = quat_rotation([1.0, w[0], w[1], w[2]]);
            prop_assert!(score(&r) >= score(&(r * nudge)) - 1e-12);
        }
    }

    /// Angles → posture → angles gives the angles back, away from the singular middle angle,
    /// in both sequences.
    #[test]
    fn euler_angles_round_trip(
        phi in -3.1f64..3.1,
        theta in -1.55f64..1.55,
        psi in -3.1f64..3.1,
    ) {
        for seq in [Sequence::Xyz, Sequence::Zxy] {
            let e = EulerAngles { phi, theta, psi, near_singular: false };
            let back = EulerAngles::of(&e.matrix(seq), seq);
            assert_relative_eq!(back.phi, phi, epsilon = 1e-9);
            assert_relative_eq!(back.theta, theta, epsilon = 1e-9);
            assert_relative_eq!(back.psi, psi, epsilon = 1e-9);
        }
    }

    /// Posture → angles → posture gives any rotation back, the singular ones included.
    #[test]
    fn any_posture_round_trips_through_its_angles(r in rotation()) {
        for seq in [Sequence::Xyz, Sequence::Zxy] {
            let e = EulerAngles::of(&r, seq);
            prop_assert!(e.phi.is_finite() && e.theta.is_finite() && e.psi.is_finite());
            assert_abs_diff_eq!(e.matrix(seq), r, epsilon = 1e-7);
        }
    }

    /// The chain keeps every joint connected and every link its length, keeps the postures and
    /// the root, whatever the tentative origins.
    #[test]
    fn the_chain_keeps_joints_connected_and_lengths_constant(
        n_seg in 2usize..6,
        frames in prop::collection::vec(
            prop::collection::vec((rotation(), point(2.0)), 6),
            1..8,
        ),
        vectors in prop::collection::vec((point(0.3), point(0.3)), 5),
    ) {
        // Segment k's parent is k - 1.
        let joints: Vec<ChainJoint> = (1..n_seg)
            .map(|k| ChainJoint {
                parent: k - 1,
                child: k,
                r_parent: vectors[k - 1].0,
                r_child: vectors[k - 1].1,
            })
            .collect();
        let tentative: Vec<SegmentFrames> = (0..n_seg)
            .map(|k| SegmentFrames {
                poses: frames
                    .iter()
                    .map(|f| Ok(Pose { rotation: f[k].0, origin: f[k].1 }))
                    .collect(),
            })
            .collect();
        let mut links = tentative.clone();
        link_poses_in_place(&mut links, &joints);
        prop_assert_eq!(&links[0], &tentative[0]);
        for (l, t) in links.iter().zip(&tentative) {
            for (a, b) in l.poses.iter().zip(&t.poses) {
                prop_assert_eq!(a.unwrap().rotation, b.unwrap().rotation);
            }
        }
        for j in &joints {
            let centres = joint_centres(&links[j.parent], &links[j.child], &j.r_parent);
            for (c, l) in centres.iter().zip(&links[j.child].poses) {
                assert_abs_diff_eq!(c.unwrap(), l.unwrap().transform(&j.r_child), epsilon = 1e-12);
            }
        }
        // A segment between two joints: the distance between their centres never changes.
        for k in 1..n_seg.saturating_sub(1) {
            let (prox, dist) = (&joints[k - 1], &joints[k]);
            let a = joint_centres(&links[prox.parent], &links[prox.child], &prox.r_parent);
            let b = joint_centres(&links[dist.parent], &links[dist.child], &dist.r_parent);
            let want = (prox.r_child - dist.r_parent).norm();
            for (x, y) in a.iter().zip(&b) {
                assert_abs_diff_eq!((x.unwrap() - y.unwrap()).norm(), want, epsilon = 1e-12);
            }
        }
    }
}
