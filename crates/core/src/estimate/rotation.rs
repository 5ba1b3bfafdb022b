//! The nearest rotation: the one routine behind every least-squares rotation in linkfit.
//!
//! Given a 3×3 matrix `M`, [`nearest_rotation`] finds the proper rotation `R` (det +1) that
//! maximises `trace(Rᵀ M)`, which is the rotation nearest to `M` in the Frobenius norm. Two
//! problems reduce to it:
//! - the rigid fit of a marker cluster (Kabsch / Söderkvist–Wedin, [`super::frames::kabsch`]):
//!   with `M = Σ (p_i − p̄)(q_i − q̄)ᵀ` (measured positions `p`, reference coordinates `q`), `R`
//!   minimises `Σ |R (q_i − q̄) − (p_i − p̄)|²`;
//! - a constant rotation between two series of postures (the skin analysis' tentative → local
//!   rotation, [`crate::skin::constant_rotation`]): with `M = Σ_t A_tᵀ B_t`, `R` minimises
//!   `Σ_t |A_t R − B_t|²`.
//!
//! # Method
//! Horn's unit quaternion (Horn 1987, *J. Opt. Soc. Am. A* 4:629): `R` is the rotation of the
//! unit eigenvector of the largest eigenvalue of a symmetric 4×4 matrix `N(M)`. With `M`'s
//! singular values `s₀ ≥ s₁ ≥ s₂ ≥ 0` and `d = sign det M`, the eigenvalues of `N` are
//! `s₀ + s₁ + d s₂ ≥ s₀ − s₁ − d s₂ ≥ −s₀ + s₁ − d s₂ ≥ −s₀ − s₁ + d s₂`, so
//! - a reflection needs no special case: the answer is a proper rotation by construction;
//! - equal singular values (a symmetric cluster, such as six markers on the vertices of an
//!   octahedron, where `M` is a multiple of the identity) need none either: the largest
//!   eigenvalue stays simple;
//! - the answer is undefined exactly when the two largest eigenvalues meet, their gap being
//!   `2 (s₁ + d s₂)`: when `M` has rank below two (collinear or coincident points, see
//!   [`RotationError::RankDeficient`]) or when `M` is a reflection whose two smallest singular
//!   values are equal (a mirrored, axially symmetric set; [`RotationError::Ambiguous`]). Both
//!   are detected from the same eigenvalues (`s₁ = (λ₁ + λ₃) / 2`, `s₀ = (λ₁ + λ₂) / 2`) and
//!   returned as errors, never as an arbitrary rotation.
//!
//! The eigenvector's error is about `ε s₀ / (s₁ + d s₂)`, that of a full SVD; it does not square
//! the condition number as an eigen-decomposition of `MᵀM` would (nalgebra's 3×3 SVD works that
//! way, McAdams et al. 2011, and it is also the routine whose near-equal singular values used to
//! be mis-sorted here). `M` is scaled by its largest entry first, so positions of any magnitude
//! that do not overflow `M` itself (coordinates of 1e9 m, subnormal spreads) neither overflow nor
//! underflow; a non-finite `M` is an error. nalgebra's symmetric eigen-solver runs with a bounded
//! number of iterations, so no input can make it loop.

use nalgebra::{Matrix3, Matrix4, Quaternion, SymmetricEigen, UnitQuaternion};

/// Relative size of `s₁` (or of the eigenvalue gap) below which the rotation counts as
/// undefined: `s₁ ≤ 1e-9 s₀` is rank below two.
const DEGENERATE_REL: f64 = 1e-9;

/// Iteration bound of the 4×4 symmetric eigen-solver (it needs a handful).
const MAX_ITERATIONS: usize = 1000;

/// Why [`nearest_rotation`] has no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RotationError {
    /// `M` has a NaN or infinite entry (for a cluster fit: coordinates so large that their
    /// products overflow).
    NonFinite,
    /// `M` has rank below two (`s₁ ≤ 1e-9 s₀`): for a cluster fit, the points are collinear or
    /// coincide; every rotation about the line fits them equally well.
    RankDeficient,
    /// `M` is a reflection (det < 0) whose two smallest singular values are equal (within
    /// `1e-9 s₀`): a whole circle of rotations fits equally well. For a cluster fit: the
    /// measured markers are a mirror image of the reference shape (two labels swapped?) and the
    /// shape is symmetric about an axis.
    Ambiguous,
    /// The eigen-solver did not converge within its iteration bound (not seen on any finite
    /// input; kept so that no input can make it loop).
    NoConvergence,
}

impl std::fmt::Display for RotationError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            RotationError::NonFinite => "the matrix has a NaN or infinite entry",
            RotationError::RankDeficient => "the matrix has rank below two (collinear points)",
            RotationError::Ambiguous => {
                "the matrix is a reflection with two equal singular values (mirrored, symmetric points)"
            }
            RotationError::NoConvergence => "the eigen-solver did not converge",
        })
    }
}

impl std::error::Error for RotationError {}

/// The proper rotation `R` maximising `trace(Rᵀ M)` (the rotation nearest to `M`): see the
/// module documentation. Frames and units are the caller's: for a cluster fit `M = Σ p qᵀ`
/// with `p` global and `q` local, `R` maps local coordinates to global ones.
pub fn nearest_rotation(m: &Matrix3<f64>) -> Result<Matrix3<f64>, RotationError> {
    if !m.iter().all(|v| v.is_finite()) {
        return Err(RotationError::NonFinite);
    }
    let scale = m.amax();
    if scale == 0.0 {
        return Err(RotationError::RankDeficient);
    }
    let s = m.transpose() / scale;
    // Horn's N for S = Mᵀ (S_ab = Σ q_a p_b; R maps q to p).
    let (sxx, sxy, sxz) = (s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let (syx, syy, syz) = (s[(1, 0)], s[(1, 1)], s[(1, 2)]);
    let (szx, szy, szz) = (s[(2, 0)], s[(2, 1)], s[(2, 2)]);
    #[rustfmt::skip]
    let n = Matrix4::new(
        sxx + syy + szz, syz - szy,       szx - sxz,        sxy - syx,
        syz - szy,       sxx - syy - szz, sxy + syx,        szx + sxz,
        szx - sxz,       sxy + syx,       -sxx + syy - szz, syz + szy,
        sxy - syx,       szx + sxz,       syz + szy,        -sxx - syy + szz,
    );
    let eig = SymmetricEigen::try_new(n, f64::EPSILON, MAX_ITERATIONS)
        .ok_or(RotationError::NoConvergence)?;
    let mut order = [0usize, 1, 2, 3];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let l = order.map(|i| eig.eigenvalues[i]);
    if !l.iter().all(|v| v.is_finite()) {
        return Err(RotationError::NoConvergence);
    }
    let s0 = 0.5 * (l[0] + l[1]);
    let s1 = 0.5 * (l[0] + l[2]);
    if s0 <= 0.0 || s1 <= DEGENERATE_REL * s0 {
        return Err(RotationError::RankDeficient);
    }
    if l[0] - l[1] <= 2.0 * DEGENERATE_REL * s0 {
        return Err(RotationError::Ambiguous);
    }
    let v = eig.eigenvectors.column(order[0]);
    let q = Quaternion::new(v[0], v[1], v[2], v[3]);
    let norm = q.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(RotationError::NoConvergence);
    }
    Ok(UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Vector3};

    fn rot(axis: [f64; 3], angle: f64) -> Matrix3<f64> {
        Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::from(axis)), angle)
            .into_inner()
    }

    fn close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
        (a - b).amax() <= tol
    }

    #[test]
    fn polar_factor_of_a_rotation_times_a_positive_matrix() {
        let r0 = rot([0.3, -1.0, 0.4], 2.1);
        let p = Matrix3::new(3.0, 0.5, -0.2, 0.5, 2.0, 0.1, -0.2, 0.1, 1.0);
        let r = nearest_rotation(&(r0 * p)).unwrap();
        assert!(close(&r, &r0, 1e-13), "{r} vs {r0}");
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn equal_singular_values_give_the_rotation() {
        // An octahedron's covariance: a multiple of a rotation.
        let r0 = rot([1.0, 2.0, 3.0], 0.7);
        assert!(close(&nearest_rotation(&(r0 * 2.0)).unwrap(), &r0, 1e-14));
        assert!(close(
            &nearest_rotation(&Matrix3::identity()).unwrap(),
            &Matrix3::identity(),
            0.0
        ));
        // Two equal, one different; and a rotation by exactly pi (a symmetric M).
        let d = Matrix3::from_diagonal(&Vector3::new(2.0, 2.0, 0.5));
        assert!(close(&nearest_rotation(&(r0 * d)).unwrap(), &r0, 1e-14));
        let half = rot([0.0, 0.0, 1.0], std::f64::consts::PI);
        assert!(close(&nearest_rotation(&half).unwrap(), &half, 1e-15));
    }

    #[test]
    fn rank_two_is_enough() {
        // Three points: a planar covariance, s2 = 0 exactly.
        let r0 = rot([0.0, 1.0, 1.0], -1.2);
        let d = Matrix3::from_diagonal(&Vector3::new(1.0, 0.25, 0.0));
        assert!(close(&nearest_rotation(&(r0 * d)).unwrap(), &r0, 1e-14));
        // Two equal singular values and a zero one.
        let d = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0));
        assert!(close(&nearest_rotation(&(r0 * d)).unwrap(), &r0, 1e-14));
    }

    #[test]
    fn reflections_give_the_nearest_proper_rotation() {
        // M = R0 diag(3, 2, -1): the best proper rotation is R0 (trace 3 + 2 - 1).
        let r0 = rot([0.5, 0.5, -1.0], 0.9);
        let d = Matrix3::from_diagonal(&Vector3::new(3.0, 2.0, -1.0));
        let r = nearest_rotation(&(r0 * d)).unwrap();
        assert!(close(&r, &r0, 1e-14), "{r}");
        // A pure reflection with distinct singular values.
        let d = Matrix3::from_diagonal(&Vector3::new(-3.0, 2.0, 1.0));
        let r = nearest_rotation(&d).unwrap();
        let want = Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, -1.0));
        assert!(close(&r, &want, 1e-14), "{r}");
    }

    #[test]
    fn undefined_rotations_are_errors() {
        let r0 = rot([1.0, 0.0, 0.0], 0.3);
        let rank1 = r0 * Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 0.0));
        assert_eq!(nearest_rotation(&rank1), Err(RotationError::RankDeficient));
        assert_eq!(
            nearest_rotation(&Matrix3::zeros()),
            Err(RotationError::RankDeficient)
        );
        // A mirror with two equal singular values: every rotation about x fits equally well.
        let mirror = r0 * Matrix3::from_diagonal(&Vector3::new(3.0, 1.0, -1.0));
        assert_eq!(nearest_rotation(&mirror), Err(RotationError::Ambiguous));
        assert_eq!(
            nearest_rotation(&-Matrix3::identity()),
            Err(RotationError::Ambiguous)
        );
        let mut nan = Matrix3::identity();
        nan[(1, 2)] = f64::NAN;
        assert_eq!(nearest_rotation(&nan), Err(RotationError::NonFinite));
        nan[(1, 2)] = f64::INFINITY;
        assert_eq!(nearest_rotation(&nan), Err(RotationError::NonFinite));
    }

    #[test]
    fn any_magnitude_that_does_not_overflow() {
        let r0 = rot([0.2, 0.3, 0.4], 1.3);
        let p = Matrix3::new(3.0, 0.5, -0.2, 0.5, 2.0, 0.1, -0.2, 0.1, 1.0);
        for scale in [1e-300, 1e-20, 1e20, 1e300] {
            let r = nearest_rotation(&(r0 * p * scale)).unwrap();
            assert!(close(&r, &r0, 1e-13), "{scale}: {r}");
        }
        // Subnormal entries carry fewer digits, but still give the rotation.
        let r = nearest_rotation(&(r0 * p * 1e-310)).unwrap();
        assert!(close(&r, &r0, 1e-9), "{r}");
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }
}
