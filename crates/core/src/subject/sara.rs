//! The functional hinge axis of a joint by SARA, the symmetrical axis of rotation approach
//! (Ehrig, Taylor, Duda & Heller 2007, *A survey of formal methods for determining functional
//! joint axes*, J Biomech 40(10):2150–2157).
//!
//! SARA looks for the line fixed in both segments: points `a_u + λ d_u` (parent's technical
//! frame) and `a_l + λ d_l` (child's) that coincide in space in every frame. That is Eq. 3
//! with a whole line of solutions: for a hinge, the normal matrix `N` of Eq. 3 has one (near)
//! null direction `[d_u; d_l]` — one SVD of the same sums Step 2 accumulates, no iteration —
//! and the solution of Eq. 3 with that direction fixed by a prior is a point on the axis. The
//! axis's residual is the RMS angle between `A_u(t) d_u` and `A_l(t) d_l` in space; how well
//! the rotation about it determines it is the RMS spread of the relative rotation about the
//! axis ([`crate::solver::axes::functional_hinge`], which fits the axis from the postures
//! alone and is reported with it).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::estimate::accumulator::JointAccumulator;
use crate::estimate::frames::SegmentFrames;
use crate::solver::axes::functional_hinge;

/// A SARA axis (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaraAxis {
    /// Unit axis in the parent's technical frame.
    pub axis_parent: Vector3<f64>,
    /// Unit axis in the child's technical frame.
    pub axis_child: Vector3<f64>,
    /// RMS over the frames of the angle (rad) between the two in space.
    pub residual_rad: f64,
    /// RMS spread (rad) of the relative rotation about the axis.
    pub spread_rad: f64,
}

/// The SARA axis of a joint from its Eq.-3 sums and the two segments' frames over the trial.
/// `None` without common frames or with non-finite sums.
pub fn sara_axis(
    acc: &JointAccumulator,
    parent: &SegmentFrames,
    child: &SegmentFrames,
) -> Option<SaraAxis> {
    if acc.n == 0 {
        return None;
    }
    let (n_mat, _) = acc.normal_equations();
    if n_mat.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let e = SymmetricEigen::new(n_mat / acc.n as f64);
    let k = e.eigenvalues.imin();
    let w = e.eigenvectors.column(k);
    let du = Vector3::new(w[0], w[1], w[2]).try_normalize(1e-12)?;
    let dl = Vector3::new(w[3], w[4], w[5]).try_normalize(1e-12)?;
    // A sign that does not depend on the decomposition's: the parent's largest component
    // positive.
    let s = if du[du.iamax()] < 0.0 { -1.0 } else { 1.0 };
    let (du, dl) = (du * s, dl * s);
    let mut sum_sq = 0.0;
    let mut count = 0usize;
    let mut q: Vec<Matrix3<f64>> = Vec::with_capacity(parent.len());
    for (u, l) in parent.iter().zip(child.iter()) {
        if let (Some(u), Some(l)) = (u, l) {
            let c = (u.rotation * du).dot(&(l.rotation * dl)).clamp(-1.0, 1.0);
            sum_sq += c.acos().powi(2);
            count += 1;
            q.push(u.rotation.tr_mul(&l.rotation));
        }
    }
    let spread_rad = functional_hinge(&q).map_or(0.0, |h| h.spread_rad);
    Some(SaraAxis {
        axis_parent: du,
        axis_child: dl,
        residual_rad: (sum_sq / count.max(1) as f64).sqrt(),
        spread_rad,
    })
}
