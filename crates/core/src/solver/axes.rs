//! Hinge and universal axes calibrated from a trial: the relative postures `Q(t) = A_uᵀ A_l`
//! of a joint's two links (from the per-segment chain) say about which axes the child turned.
//!
//! - **Hinge.** A hinge about `a_u` (parent's frame) = `a_l` (child's frame) has
//!   `Q(t) a_l = a_u` in every frame. The unit pair maximising `Σ_t a_uᵀ Q(t) a_l` (the sum of
//!   the cosines between the two) is the leading singular pair of `M = Σ_t Q(t)`: one SVD,
//!   no iteration. The other singular values say how much the joint turned about the axis:
//!   `(σ1 − σ2) / N ≈ var(θ) / 2`, so a joint that barely moved has an undetermined axis.
//! - **Universal.** A Cardan (Hooke) joint, first axis `a1` fixed in the parent, second `a2`
//!   in the child, perpendicular, keeps `a1ᵀ Q(t) a2 = 0`: `b(t) = Q(t) a2` turns in the plane
//!   perpendicular to `a1`. With `a2` fixed, `a1` is the direction most nearly perpendicular to
//!   every `b(t)` (the smallest eigenvector of `Σ b bᵀ`); with `a1` fixed, `a2` is that of
//!   `Q(t)ᵀ a1`. Alternating the two (started from the hinge's axis as either one, keeping the
//!   better) minimises `Σ (a1ᵀ Q(t) a2)²`. (Minimising only its variance would let the axes
//!   collapse onto each other, where `a1ᵀ Q a2` is stationary near 1.)

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// A calibrated hinge axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeAxis {
    /// The axis in the parent's link frame (unit).
    pub axis_parent: Vector3<f64>,
    /// The axis in the child's link frame (unit).
    pub axis_child: Vector3<f64>,
    /// RMS over the frames of the angle (rad) between `Q(t) axis_child` and `axis_parent`: how
    /// far the joint's motion is from a hinge about this axis.
    pub off_axis_rms_rad: f64,
    /// RMS spread (rad) of the rotation about the axis, `sqrt(2 (σ1 − σ2) / N)`: how well the
    /// axis is determined.
    pub spread_rad: f64,
}

/// The hinge axis of the relative postures `q` (see the module documentation); `None` for no
/// posture.
pub fn functional_hinge(q: &[Matrix3<f64>]) -> Option<HingeAxis> {
    if q.is_empty() {
        return None;
    }
    let m: Matrix3<f64> = q.iter().sum();
    let svd = m.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let s = svd.singular_values;
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| s[b].total_cmp(&s[a]));
    let i = order[0];
    let axis_parent = u.column(i).into_owned();
    let axis_child = vt.row(i).transpose();
    let n = q.len() as f64;
    let off = q
        .iter()
        .map(|r| {
            let c = (r * axis_child).dot(&axis_parent).clamp(-1.0, 1.0);
            c.acos().powi(2)
        })
        .sum::<f64>()
        / n;
    Some(HingeAxis {
        axis_parent,
        axis_child,
        off_axis_rms_rad: off.sqrt(),
        spread_rad: (2.0 * ((s[i] - s[order[1]]) / n).max(0.0)).sqrt(),
    })
}

/// Calibrated universal-joint axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniversalAxes {
    /// The first axis, fixed in the parent's link frame (unit).
    pub axis_parent: Vector3<f64>,
    /// The second axis, fixed in the child's link frame (unit).
    pub axis_child: Vector3<f64>,
    /// The mean of `axis_parent · Q(t) axis_child`: the cosine of the angle between the axes
    /// (near 0: the calibration looks for perpendicular axes).
    pub cos_between: f64,
    /// The RMS (over frames) of `axis_parent · Q(t) axis_child`: 0 for an exact Cardan joint.
    pub rms: f64,
    /// RMS spread (rad) of the rotation about the first and about the second axis.
    pub spread_rad: [f64; 2],
}

/// The eigenvector of the smallest eigenvalue of the symmetric `m` (for `m = Σ v vᵀ`, the
/// direction most nearly perpendicular to every `v`).
fn smallest_eigenvector(m: &Matrix3<f64>) -> Vector3<f64> {
    let e = m.symmetric_eigen();
    let mut k = 0;
    for i in 1..3 {
        if e.eigenvalues[i] < e.eigenvalues[k] {
            k = i;
        }
    }
    e.eigenvectors.column(k).into_owned()
}

/// The RMS spread (rad) of the directions `v` turning about the unit `axis`: the azimuth of
/// each about the axis, measured from their mean direction in the plane perpendicular to it.
/// 0 when fewer than two have a component off the axis.
pub fn spread_about(axis: &Vector3<f64>, v: &[Vector3<f64>]) -> f64 {
    let p: Vec<Vector3<f64>> = v
        .iter()
        .map(|x| x - axis * axis.dot(x))
        .filter(|x| x.norm() > 1e-9)
        .map(|x| x.normalize())
        .collect();
    if p.len() < 2 {
        return 0.0;
    }
    let mean: Vector3<f64> = p.iter().sum();
    if mean.norm() < 1e-12 {
        return std::f64::consts::PI;
    }
    let r = mean.normalize();
    let az: Vec<f64> = p
        .iter()
        .map(|x| axis.dot(&r.cross(x)).atan2(r.dot(x)))
        .collect();
    let n = az.len() as f64;
    let m = az.iter().sum::<f64>() / n;
    (az.iter().map(|a| (a - m).powi(2)).sum::<f64>() / n).sqrt()
}

/// The Cardan-joint axes of the relative postures `q`: perpendicular unit axes `a1` (parent's
/// frame) and `a2` (child's) minimising `Σ_t (a1ᵀ Q(t) a2)²` (module documentation); `None`
/// for fewer than two postures.
pub fn functional_universal(q: &[Matrix3<f64>]) -> Option<UniversalAxes> {
    if q.len() < 2 {
        return None;
    }
    let hinge = functional_hinge(q)?;
    let n = q.len() as f64;
    // Σ_t Q(t) X Q(t)ᵀ = unvec(K vec X) with K = Σ_t Q(t) ⊗ Q(t) (and Σ Qᵀ X Q with Kᵀ): one
    // pass over the trial, then each alternation costs a 9×9 product and a 3×3 eigenproblem.
    let k: SMatrix<f64, 9, 9> = q.iter().map(|r| r.kronecker(r)).sum();
    let apply = |m: &SMatrix<f64, 9, 9>, v: &Vector3<f64>| -> Matrix3<f64> {
        let x = v * v.transpose();
        let y = m * SVector::<f64, 9>::from_column_slice(x.as_slice());
        Matrix3::from_column_slice(y.as_slice())
    };
    let kt = k.transpose();
    let mut best: Option<UniversalAxes> = None;
    // Start from the hinge's axis as the first axis, or as the second.
    for first_is_parent in [true, false] {
        let (mut a1, mut a2) = (hinge.axis_parent, hinge.axis_child);
        for _ in 0..5000 {
            let (prev1, prev2) = (a1, a2);
            if first_is_parent {
                a2 = smallest_eigenvector(&apply(&kt, &a1));
                a1 = smallest_eigenvector(&apply(&k, &a2));
            } else {
                a1 = smallest_eigenvector(&apply(&k, &a2));
                a2 = smallest_eigenvector(&apply(&kt, &a1));
            }
            // Eigenvectors have no sign: keep the previous one's.
            if a1.dot(&prev1) < 0.0 {
                a1 = -a1;
            }
            if a2.dot(&prev2) < 0.0 {
                a2 = -a2;
            }
            if (a1 - prev1).norm() < 1e-14 && (a2 - prev2).norm() < 1e-14 {
                break;
            }
        }
        let c: Vec<f64> = q.iter().map(|r| a1.dot(&(r * a2))).collect();
        let mean = c.iter().sum::<f64>() / n;
        let rms = (c.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        let b: Vec<Vector3<f64>> = q.iter().map(|r| r * a2).collect();
        let d: Vec<Vector3<f64>> = q.iter().map(|r| r.tr_mul(&a1)).collect();
        let cand = UniversalAxes {
            axis_parent: a1,
            axis_child: a2,
            cos_between: mean,
            rms,
            spread_rad: [spread_about(&a1, &b), spread_about(&a2, &d)],
        };
        if best.is_none_or(|b| cand.rms < b.rms) {
            best = Some(cand);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::so3::axis_angle;

    #[test]
    fn a_hinge_axis_is_recovered_in_both_frames() {
        let a_p = Vector3::new(0.2, -0.1, 1.0).normalize();
        let q0 = crate::solver::so3::exp(&Vector3::new(0.3, 0.5, -0.2));
        let a_c = q0.transpose() * a_p;
        let q: Vec<Matrix3<f64>> = (0..200)
            .map(|t| axis_angle(&a_p, -0.9 * (t as f64 / 30.0).sin().abs()) * q0)
            .collect();
        let h = functional_hinge(&q).unwrap();
        let sign = h.axis_parent.dot(&a_p).signum();
        assert!((h.axis_parent * sign - a_p).norm() < 1e-12, "{h:?}");
        assert!((h.axis_child * sign - a_c).norm() < 1e-12);
        assert!(h.off_axis_rms_rad < 1e-7);
        assert!(h.spread_rad > 0.1);
        // A joint that does not move leaves the axis undetermined, and says so.
        let still = vec![q0; 50];
        assert!(functional_hinge(&still).unwrap().spread_rad < 1e-6);
    }

    #[test]
    fn universal_axes_are_recovered() {
        let a1 = Vector3::new(0.0, 0.0, 1.0);
        let q0 = crate::solver::so3::exp(&Vector3::new(0.1, -0.2, 0.05));
        // Second axis in the child: perpendicular to a1 at q0.
        let a2 = q0.transpose() * Vector3::new(1.0, 0.1, 0.0).normalize();
        let q: Vec<Matrix3<f64>> = (0..300)
            .map(|t| {
                let s = t as f64 / 40.0;
                axis_angle(&a1, 0.6 * s.sin()) * q0 * axis_angle(&a2, 0.25 * (1.7 * s).cos())
            })
            .collect();
        let u = functional_universal(&q).unwrap();
        assert!(u.axis_parent.dot(&a1).abs() > 1.0 - 1e-9, "{u:?}");
        assert!(u.axis_child.dot(&a2).abs() > 1.0 - 1e-9, "{u:?}");
        assert!(u.rms < 1e-9 && u.cos_between.abs() < 1e-9);
        // The angles' RMS about their means: 0.6 / √2 and 0.25 / √2 rad, about.
        assert!((u.spread_rad[0] - 0.6 / 2f64.sqrt()).abs() < 0.05, "{u:?}");
        assert!((u.spread_rad[1] - 0.25 / 2f64.sqrt()).abs() < 0.03, "{u:?}");
        assert!(spread_about(&a1, &[a1, a1]) == 0.0);
    }
}
