//! The simulator's own rotations, from unit quaternions: the ground truth of a simulated trial
//! shares no code with the estimation it checks (`estimate::euler`, `estimate::rotation`).
//!
//! A rotation by `angle` (rad, right-handed) about the unit `axis` is the quaternion
//! `q = (cos(angle/2), sin(angle/2) axis)`, whose matrix is
//! `R = (w² − |v|²) I + 2 v vᵀ + 2 w [v]×` (Rodrigues' formula in quaternion form).

use nalgebra::{Matrix3, Vector3};

/// The rotation matrix of `angle` (rad) about `axis` (any non-zero vector; normalised here).
pub(crate) fn axis_angle(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let u = axis / axis.norm();
    let (s, w) = (0.5 * angle).sin_cos();
    let v = u * s;
    let skew = Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0);
    Matrix3::identity() * (w * w - v.norm_squared()) + v * v.transpose() * 2.0 + skew * (2.0 * w)
}

/// The posture of the x-y-z Euler angles `a` (rad) with rotating axes: first `a[0]` about x,
/// then `a[1]` about the new y, then `a[2]` about the newer z. Each rotation about a rotated
/// axis is the product on the right, so the posture is `R(x, a0) R(y, a1) R(z, a2)`.
pub(crate) fn xyz(a: [f64; 3]) -> Matrix3<f64> {
    axis_angle(Vector3::x(), a[0]) * axis_angle(Vector3::y(), a[1]) * axis_angle(Vector3::z(), a[2])
}

/// A turn of `angle` (rad) about the vertical Z axis.
pub(crate) fn about_z(angle: f64) -> Matrix3<f64> {
    axis_angle(Vector3::z(), angle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_turns_move_the_axes_right_handedly() {
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        let q = std::f64::consts::FRAC_PI_2;
        assert!((axis_angle(x, q) * y - z).norm() < 1e-15);
        assert!((axis_angle(y, q) * z - x).norm() < 1e-15);
        assert!((axis_angle(z, q) * x - y).norm() < 1e-15);
        // Any axis: the axis stays, a perpendicular vector turns by the angle.
        let a = Vector3::new(1.0, -2.0, 0.5);
        let r = axis_angle(a, 0.8);
        assert!((r * a - a).norm() < 1e-14);
        let p = a.cross(&x).normalize();
        assert!((p.dot(&(r * p)) - 0.8f64.cos()).abs() < 1e-14);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
        assert!((r.determinant() - 1.0).abs() < 1e-14);
    }
}
