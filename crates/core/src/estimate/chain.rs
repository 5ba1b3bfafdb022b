//! The connected chain (paper Eq. 4–6, generalised to a tree): link poses that keep every
//! joint connected and every link its length.
//!
//! - root: `O_root(t) = o_root'(t)`;
//! - child l of u through joint n: `O_l(t) = O_u(t) + A_u'(t) r_un - A_l'(t) r_ln`;
//! - postures are kept: `A_l = A_l'`.
//!
//! So `O_u + A_u r_un = O_l + A_l r_ln` holds exactly in every frame (Eq. 6), and the joint
//! centre trajectory is `j_n(t) = O_u(t) + A_u(t) r_un`. A link whose parent has no pose in a
//! frame has none either ([`MissingReason::ParentLinkMissing`]). The link poses replace the
//! tentative frames in place: the chain needs no second copy of the trial's frames.

use nalgebra::Vector3;

use super::frames::{MissingReason, SegmentFrames};
use super::joints::JointSolution;
use linkfit_data::model::Model;

/// A joint of the chain as the chain needs it: parent and child segment indices and the joint
/// vectors `r_un` (parent's tentative frame, m) and `r_ln` (child's, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainJoint {
    /// Parent segment index.
    pub parent: usize,
    /// Child segment index.
    pub child: usize,
    /// `r_un` (m, parent's frame).
    pub r_parent: Vector3<f64>,
    /// `r_ln` (m, child's frame).
    pub r_child: Vector3<f64>,
}

impl ChainJoint {
    /// The chain's joints of `model` with the joint vectors of Step 2 (`solutions[j]` for the
    /// model's joint `j`).
    pub fn of_model(model: &Model, solutions: &[JointSolution]) -> Vec<ChainJoint> {
        model
            .joints
            .iter()
            .zip(solutions)
            .map(|(j, s)| ChainJoint {
                parent: j.parent,
                child: j.child,
                r_parent: s.r_parent,
                r_child: s.r_child,
            })
            .collect()
    }
}

/// Turns the tentative frames `frames[seg]` into link poses in place (global, m): postures
/// are kept, child origins are replaced by Eq. 5 (`O_l = O_u + A_u r_un - A_l r_ln`; the
/// child's own tentative origin is not needed), and a child whose parent link is missing in a
/// frame loses its pose there too. `joints` must be ordered so that each joint's parent is the
/// root or the child of an earlier joint (the model's order: parents before children); the
/// root keeps its tentative frame (Eq. 4 with `p(t) = o_root'(t) + A_root'(t) r_root,m`).
pub fn link_poses_in_place(frames: &mut [SegmentFrames], joints: &[ChainJoint]) {
    for j in joints {
        if j.parent == j.child || j.parent >= frames.len() || j.child >= frames.len() {
            continue;
        }
        let (parent, child) = if j.parent < j.child {
            let (a, b) = frames.split_at_mut(j.child);
            (&a[j.parent], &mut b[0])
        } else {
            let (a, b) = frames.split_at_mut(j.parent);
            (&b[0], &mut a[j.child])
        };
        for (pu, pl) in parent.poses.iter().zip(child.poses.iter_mut()) {
            match (pu, pl.as_mut()) {
                (Ok(u), Ok(l)) => {
                    l.origin = u.origin + u.rotation * j.r_parent - l.rotation * j.r_child;
                }
                (Err(_), Ok(_)) => *pl = Err(MissingReason::ParentLinkMissing),
                (_, Err(_)) => {}
            }
        }
    }
}

/// The trajectory of a joint centre (global, m): `O_u(t) + A_u(t) r_un` where the parent link
/// has a pose and the child's exists too (so the joint is connected), `None` elsewhere.
pub fn joint_centres(
    parent: &SegmentFrames,
    child: &SegmentFrames,
    r_parent: &Vector3<f64>,
) -> Vec<Option<Vector3<f64>>> {
    parent
        .iter()
        .zip(child.iter())
        .map(|(u, l)| match (u, l) {
            (Some(u), Some(_)) => Some(u.transform(r_parent)),
            _ => None,
        })
        .collect()
}

/// The length (m) of a segment between its proximal joint vector `r_um` and a distal one
/// `r_un`, both in the segment's tentative frame (m): `|r_um - r_un|`.
pub fn segment_length(r_proximal: &Vector3<f64>, r_distal: &Vector3<f64>) -> f64 {
    (r_proximal - r_distal).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::frames::Pose;
    use nalgebra::{Matrix3, Rotation3};

    #[test]
    fn chain_keeps_joints_connected_and_propagates_missing_parents() {
        let p = |o: [f64; 3], r: Matrix3<f64>| {
            Ok(Pose {
                origin: Vector3::from(o),
                rotation: r,
            })
        };
        let r1 = Rotation3::from_euler_angles(0.2, 0.1, -0.3).into_inner();
        let r2 = Rotation3::from_euler_angles(-0.5, 0.4, 0.9).into_inner();
        let root = SegmentFrames {
            poses: vec![p([0.0, 0.0, 1.0], r1), Err(MissingReason::MarkerMissing(0))],
        };
        let child = SegmentFrames {
            poses: vec![p([5.0, 5.0, 5.0], r2), p([1.0, 1.0, 1.0], r2)],
        };
        let j = ChainJoint {
            parent: 0,
            child: 1,
            r_parent: Vector3::new(0.0, -0.1, 0.02),
            r_child: Vector3::new(0.01, 0.2, 0.0),
        };
        let mut links = vec![root, child];
        link_poses_in_place(&mut links, &[j]);
        let u = *links[0].pose(0).unwrap();
        let l = *links[1].pose(0).unwrap();
        // Eq. 6: both sides of the joint coincide; the posture is the child's own.
        assert!((u.transform(&j.r_parent) - l.transform(&j.r_child)).norm() < 1e-15);
        assert_eq!(l.rotation, r2);
        assert_eq!(links[1].poses[1], Err(MissingReason::ParentLinkMissing));
        assert_eq!(
            links[1].missing().collect::<Vec<_>>(),
            vec![(1, MissingReason::ParentLinkMissing)]
        );
        let c = joint_centres(&links[0], &links[1], &j.r_parent);
        assert_eq!(c[1], None);
        assert!((c[0].unwrap() - (Vector3::new(0.0, 0.0, 1.0) + r1 * j.r_parent)).norm() < 1e-15);
        assert!(
            (segment_length(&Vector3::new(0.0, 0.3, 0.0), &Vector3::new(0.0, -0.1, 0.0)) - 0.4)
                .abs()
                < 1e-15
        );
    }
}
