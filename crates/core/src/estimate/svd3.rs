//! The singular value decomposition of a 3x3 matrix by one-sided Jacobi rotations.
//!
//! Step 2's solve ([`super::joints`]) is one SVD of the mean relative posture `S̄` of a joint,
//! and its answer along a weakly determined direction depends on `1 − σ_i` for `σ_i` close to 1,
//! so the decomposition must reconstruct `S̄` to the rounding of its entries. nalgebra's does
//! not do that here: its 3x3 SVD goes through the eigenvectors of `S̄ᵀS̄` and a QR step, which
//! on means of rotations reconstructs `S̄` only to about 1e-10 (measured over 200,000 such
//! matrices), and its symmetric eigendecomposition can return eigenvalues beside the wrong
//! eigenvectors (nalgebra issue #1109; on a 6x6 normal matrix of Step 2, `|N w − λ w|` up to
//! 0.8). One-sided Jacobi (Hestenes 1958; Demmel & Veselić 1992) rotates pairs of columns of
//! `A V` until they are orthogonal; on the same matrices it reconstructs `A` to 2.5e-15 with `U`
//! and `V` orthogonal to the same order, in a few sweeps of three rotations.

use nalgebra::{Matrix3, Vector3};

/// `A = U diag(σ) Vᵀ` with `U`, `V` orthogonal (columns: the singular vectors) and
/// `σ_0 ≥ σ_1 ≥ σ_2 ≥ 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Svd3 {
    /// Left singular vectors (columns).
    pub u: Matrix3<f64>,
    /// Singular values, descending.
    pub sigma: [f64; 3],
    /// Right singular vectors (columns).
    pub v: Matrix3<f64>,
}

/// Sweeps after which the rotation stops, converged or not (it converges in a handful).
const MAX_SWEEPS: usize = 60;

/// The SVD of `a`; `None` when an entry is not finite.
pub fn svd3(a: &Matrix3<f64>) -> Option<Svd3> {
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    // W = A V, rotated until its columns are orthogonal; then σ_i = |w_i|, u_i = w_i / σ_i.
    let mut w = *a;
    let mut v = Matrix3::identity();
    for _ in 0..MAX_SWEEPS {
        let mut rotated = false;
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let alpha = w.column(p).norm_squared();
            let beta = w.column(q).norm_squared();
            let gamma = w.column(p).dot(&w.column(q));
            if gamma == 0.0 || gamma.abs() <= f64::EPSILON * (alpha * beta).sqrt() {
                continue;
            }
            rotated = true;
            // The rotation that zeroes the columns' inner product (Rutishauser's formulas).
            let zeta = (beta - alpha) / (2.0 * gamma);
            let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
            let c = 1.0 / (1.0 + t * t).sqrt();
            let s = c * t;
            for m in [&mut w, &mut v] {
                for k in 0..3 {
                    let (x, y) = (m[(k, p)], m[(k, q)]);
                    m[(k, p)] = c * x - s * y;
                    m[(k, q)] = s * x + c * y;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut order = [0usize, 1, 2];
    let norms = [w.column(0).norm(), w.column(1).norm(), w.column(2).norm()];
    order.sort_by(|&i, &j| norms[j].total_cmp(&norms[i]));
    let sigma = order.map(|i| norms[i]);
    let v = Matrix3::from_columns(&order.map(|i| v.column(i).into_owned()));
    let w: [Vector3<f64>; 3] = order.map(|i| w.column(i).into_owned());
    // U orthonormal even where a singular value is zero or tiny (then u_i is any unit vector
    // orthogonal to the others, the sign following w_i).
    let tiny = |s: f64| s <= 1e-15 * sigma[0] || s == 0.0;
    let u0 = if tiny(sigma[0]) {
        Vector3::x()
    } else {
        w[0] / sigma[0]
    };
    let u1 = if tiny(sigma[1]) {
        any_orthogonal(&u0)
    } else {
        let x = w[1] / sigma[1];
        (x - u0 * u0.dot(&x)).normalize()
    };
    let c = u0.cross(&u1);
    let u2 = if c.dot(&w[2]) < 0.0 { -c } else { c };
    Some(Svd3 {
        u: Matrix3::from_columns(&[u0, u1, u2]),
        sigma,
        v,
    })
}

/// A unit vector orthogonal to the unit vector `a`.
fn any_orthogonal(a: &Vector3<f64>) -> Vector3<f64> {
    let e = if a.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    (e - a * a.dot(&e)).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(a: &Matrix3<f64>, tol: f64) -> Svd3 {
        let d = svd3(a).unwrap();
        let rec = d.u * Matrix3::from_diagonal(&Vector3::from(d.sigma)) * d.v.transpose();
        assert!((rec - a).norm() <= tol * a.norm().max(1e-300), "{a} {d:?}");
        assert!((d.u.transpose() * d.u - Matrix3::identity()).norm() < 1e-14);
        assert!((d.v.transpose() * d.v - Matrix3::identity()).norm() < 1e-14);
        assert!(d.sigma[0] >= d.sigma[1] && d.sigma[1] >= d.sigma[2] && d.sigma[2] >= 0.0);
        d
    }

    #[test]
    fn decomposes_known_and_degenerate_matrices() {
        // diag(3, -2, 1) permuted: singular values 3, 2, 1 by hand.
        let a = Matrix3::new(0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, -2.0, 0.0);
        assert_eq!(check(&a, 1e-15).sigma, [3.0, 2.0, 1.0]);
        // Rank one, rank zero, a rotation (all singular values 1).
        let r = Matrix3::new(0.36, 0.48, -0.8, -0.8, 0.6, 0.0, 0.48, 0.64, 0.6);
        let d = check(&r, 1e-15);
        assert!(d.sigma.iter().all(|s| (s - 1.0).abs() < 1e-15));
        let one = Vector3::new(1.0, 2.0, 2.0) * Vector3::new(0.0, 3.0, 4.0).transpose();
        let d = check(&one, 1e-15);
        assert!((d.sigma[0] - 15.0).abs() < 1e-13 && d.sigma[1] < 1e-14 && d.sigma[2] < 1e-14);
        assert_eq!(check(&Matrix3::zeros(), 0.0).sigma, [0.0; 3]);
        assert!(svd3(&Matrix3::from_element(f64::NAN)).is_none());
    }
}
