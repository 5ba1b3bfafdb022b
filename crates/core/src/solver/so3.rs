//! Rotations as the solver needs them: the exponential map of a rotation vector (Rodrigues),
//! its inverse, the minimal rotation between two directions, and re-orthonormalisation.
//!
//! A rotation vector `v` (rad) stands for the rotation by `|v|` about `v / |v|`; increments of
//! the global solver are rotation vectors, never Euler angles, so there is no gimbal lock.

use nalgebra::{Matrix3, Vector3};

/// The skew-symmetric matrix `[v]×` with `[v]× u = v × u`.
#[inline]
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// `exp([v]×)`: the rotation by `|v|` rad about `v` (Rodrigues' formula, with the Taylor
/// series below 1e-4 rad so that tiny increments stay exact to rounding).
#[inline]
pub fn exp(v: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = v.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        // sin(t)/t and (1 - cos t)/t² to O(t⁴).
        (
            1.0 - t2 / 6.0 + t2 * t2 / 120.0,
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
        )
    } else {
        let t = t2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    let k = hat(v);
    Matrix3::identity() + k * a + k * k * b
}

/// The rotation by `angle` rad about the unit vector `axis`.
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    exp(&(axis * angle))
}

/// `log(R)`: the rotation vector (rad, `|v| <= π`) of a rotation matrix.
pub fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    let c = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    let t = c.acos();
    let w = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    if t < 1e-6 {
        return w / 2.0;
    }
    if std::f64::consts::PI - t < 1e-6 {
        // Near π: the axis is the column of R + I of largest norm.
        let b = r + Matrix3::identity();
        let mut best = b.column(0).into_owned();
        for i in 1..3 {
            if b.column(i).norm() > best.norm() {
                best = b.column(i).into_owned();
            }
        }
        let mut axis = best.normalize();
        if axis.dot(&w) < 0.0 {
            axis = -axis;
        }
        return axis * t;
    }
    w * (t / (2.0 * t.sin()))
}

/// The smallest rotation taking the unit vector `a` to the unit vector `b` (about `a × b`).
/// For opposite vectors, a half turn about any axis perpendicular to `a`.
pub fn minimal_rotation(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    let c = a.cross(b);
    let s = c.norm();
    let d = a.dot(b).clamp(-1.0, 1.0);
    if s < 1e-15 {
        if d > 0.0 {
            return Matrix3::identity();
        }
        let p = if a.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let axis = (p - a * a.dot(&p)).normalize();
        return axis_angle(&axis, std::f64::consts::PI);
    }
    axis_angle(&(c / s), s.atan2(d))
}

/// The rotation nearest to `m` by Gram–Schmidt on its columns (x kept, y orthogonalised,
/// z = x × y): cheap, for removing the rounding that products of rotations accumulate.
#[inline]
pub fn reorthonormalise(m: &Matrix3<f64>) -> Matrix3<f64> {
    let x = m.column(0).normalize();
    let y = m.column(1) - x * x.dot(&m.column(1));
    let y = y.normalize();
    let z = x.cross(&y);
    Matrix3::from_columns(&[x, y, z])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_and_log_are_inverse_and_match_axis_angle() {
        for v in [
            Vector3::new(0.3, -1.2, 0.5),
            Vector3::new(1e-9, 2e-9, -1e-9),
            Vector3::new(0.0, 0.0, 3.0),
            Vector3::new(0.0, 0.0, 0.0),
        ] {
            let r = exp(&v);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
            assert!((r.determinant() - 1.0).abs() < 1e-14);
            assert!((log(&r) - v).norm() < 1e-12, "{v}");
            let rot = nalgebra::Rotation3::new(v).into_inner();
            assert!((rot - r).norm() < 1e-14);
        }
        // Near a half turn.
        let v = Vector3::new(1.0, 2.0, -0.5).normalize() * (std::f64::consts::PI - 1e-8);
        assert!((log(&exp(&v)) - v).norm() < 1e-6);
    }

    #[test]
    fn minimal_rotation_maps_a_to_b() {
        let a = Vector3::new(1.0, 0.2, -0.3).normalize();
        for b in [
            Vector3::new(-0.2, 1.0, 0.4).normalize(),
            a,
            -a,
            Vector3::new(0.0, 0.0, 1.0),
        ] {
            let r = minimal_rotation(&a, &b);
            assert!((r * a - b).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn reorthonormalise_keeps_a_rotation() {
        let r = exp(&Vector3::new(0.4, 0.1, -0.7));
        assert!((reorthonormalise(&r) - r).norm() < 1e-14);
        let noisy = r + Matrix3::from_element(1e-9);
        let q = reorthonormalise(&noisy);
        assert!((q.transpose() * q - Matrix3::identity()).norm() < 1e-14);
        assert!((q - r).norm() < 1e-8);
    }
}
