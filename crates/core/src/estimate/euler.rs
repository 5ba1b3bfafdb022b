//! Euler angles of a posture matrix.
//!
//! The paper's sequence is x-y-z with rotating axes: `A = Rx(phi) Ry(theta) Rz(psi)` (first
//! about x, then the new y, then the new z). z-x-y (`A = Rz(phi) Rx(theta) Ry(psi)`, the ISB
//! joint coordinate system's order) is offered as a second sequence. Angles are in radians
//! here; writers convert to degrees.
//!
//! Both sequences are singular when the middle angle is ±90°: the first and third rotations
//! then share an axis and only their sum (or difference) is defined. That case is reported
//! ([`EulerAngles::near_singular`]), the third angle set to zero and the first carrying the
//! whole rotation — never NaN.

use nalgebra::Matrix3;

/// `|cos(theta)|` below which the decomposition uses the singular branch (third angle 0).
const GIMBAL_COS: f64 = 1e-9;

/// Middle angle (rad) beyond which (in absolute value) a decomposition is reported as near the
/// singular configuration: 89°. There the first and third angles are ill-conditioned
/// (a change of `d` in the posture can move them by `d / cos(theta)`, 57× at 89°).
pub const NEAR_SINGULAR_RAD: f64 = 89.0 * std::f64::consts::PI / 180.0;

/// An Euler sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sequence {
    /// `A = Rx(phi) Ry(theta) Rz(psi)` (the paper's).
    Xyz,
    /// `A = Rz(phi) Rx(theta) Ry(psi)`.
    Zxy,
}

/// Three angles (rad) of a sequence: `phi` about its first axis, `theta` the second, `psi` the
/// third.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerAngles {
    /// First rotation (rad), in (-pi, pi].
    pub phi: f64,
    /// Second rotation (rad), in [-pi/2, pi/2].
    pub theta: f64,
    /// Third rotation (rad), in (-pi, pi].
    pub psi: f64,
    /// `|theta|` exceeds [`NEAR_SINGULAR_RAD`]: `phi` and `psi` are ill-conditioned (and at
    /// exactly ±90° only their combination is meaningful; `psi` is then 0).
    pub near_singular: bool,
}

/// Rotation about x by `a` (rad).
pub fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `a` (rad).
pub fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `a` (rad).
pub fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

impl EulerAngles {
    /// The posture matrix of these angles in `seq`.
    pub fn matrix(&self, seq: Sequence) -> Matrix3<f64> {
        match seq {
            Sequence::Xyz => rx(self.phi) * ry(self.theta) * rz(self.psi),
            Sequence::Zxy => rz(self.phi) * rx(self.theta) * ry(self.psi),
        }
    }

    /// The angles (rad) of the rotation `a` in `seq`. Non-finite input gives non-finite
    /// angles; callers pass rotations.
    pub fn of(a: &Matrix3<f64>, seq: Sequence) -> EulerAngles {
        match seq {
            Sequence::Xyz => xyz(a),
            Sequence::Zxy => zxy(a),
        }
    }
}

/// x-y-z: `A13 = sin(theta)`, `A23 = -sin(phi) cos(theta)`, `A33 = cos(phi) cos(theta)`,
/// `A12 = -cos(theta) sin(psi)`, `A11 = cos(theta) cos(psi)`.
fn xyz(a: &Matrix3<f64>) -> EulerAngles {
    let s = a[(0, 2)].clamp(-1.0, 1.0);
    let theta = s.asin();
    let c = (a[(0, 0)].powi(2) + a[(0, 1)].powi(2)).sqrt();
    let (phi, psi) = if c > GIMBAL_COS {
        ((-a[(1, 2)]).atan2(a[(2, 2)]), (-a[(0, 1)]).atan2(a[(0, 0)]))
    } else if s > 0.0 {
        // theta = +90°: A21 = sin(phi + psi), A22 = cos(phi + psi).
        (a[(1, 0)].atan2(a[(1, 1)]), 0.0)
    } else {
        // theta = -90°: A21 = sin(psi - phi), A22 = cos(psi - phi).
        ((-a[(1, 0)]).atan2(a[(1, 1)]), 0.0)
    };
    EulerAngles {
        phi,
        theta,
        psi,
        near_singular: theta.abs() > NEAR_SINGULAR_RAD,
    }
}

/// z-x-y: `A32 = sin(theta)`, `A12 = -sin(phi) cos(theta)`, `A22 = cos(phi) cos(theta)`,
/// `A31 = -cos(theta) sin(psi)`, `A33 = cos(theta) cos(psi)`.
fn zxy(a: &Matrix3<f64>) -> EulerAngles {
    let s = a[(2, 1)].clamp(-1.0, 1.0);
    let theta = s.asin();
    let c = (a[(2, 0)].powi(2) + a[(2, 2)].powi(2)).sqrt();
    let (phi, psi) = if c > GIMBAL_COS {
        ((-a[(0, 1)]).atan2(a[(1, 1)]), (-a[(2, 0)]).atan2(a[(2, 2)]))
    } else if s > 0.0 {
        // theta = +90°: A13 = sin(phi + psi), A11 = cos(phi + psi).
        (a[(0, 2)].atan2(a[(0, 0)]), 0.0)
    } else {
        // theta = -90°: A13 = sin(psi - phi), A11 = cos(psi - phi).
        ((-a[(0, 2)]).atan2(a[(0, 0)]), 0.0)
    };
    EulerAngles {
        phi,
        theta,
        psi,
        near_singular: theta.abs() > NEAR_SINGULAR_RAD,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
        (a - b).abs().max() < tol
    }

    #[test]
    fn xyz_matches_the_paper_convention() {
        // A pure rotation about x is phi alone.
        let e = EulerAngles::of(&rx(0.5), Sequence::Xyz);
        assert!((e.phi - 0.5).abs() < 1e-12 && e.theta.abs() < 1e-12 && e.psi.abs() < 1e-12);
        // Rotating axes: Rx then the new y: A = Rx Ry, not Ry Rx.
        let a = rx(0.3) * ry(0.2) * rz(-0.7);
        let e = EulerAngles::of(&a, Sequence::Xyz);
        assert!((e.phi - 0.3).abs() < 1e-12);
        assert!((e.theta - 0.2).abs() < 1e-12);
        assert!((e.psi + 0.7).abs() < 1e-12);
        assert!(!e.near_singular);
    }

    #[test]
    fn round_trips_including_near_and_at_singular() {
        for seq in [Sequence::Xyz, Sequence::Zxy] {
            for &(p, t, s) in &[
                (0.1, 0.2, 0.3),
                (-2.9, 1.2, 3.0),
                (1.0, -1.4, -2.0),
                (0.4, std::f64::consts::FRAC_PI_2 - 1e-4, 0.2),
                (0.4, -std::f64::consts::FRAC_PI_2 + 3e-8, -0.25),
            ] {
                let a = EulerAngles {
                    phi: p,
                    theta: t,
                    psi: s,
                    near_singular: false,
                }
                .matrix(seq);
                let e = EulerAngles::of(&a, seq);
                assert!(close(&e.matrix(seq), &a, 1e-7), "{seq:?} {p} {t} {s}");
                assert!(e.phi.is_finite() && e.psi.is_finite());
                assert_eq!(e.near_singular, t.abs() > NEAR_SINGULAR_RAD);
                if t.abs() < 1.5 {
                    assert!((e.phi - p).abs() < 1e-9 && (e.psi - s).abs() < 1e-9);
                }
            }
            // Exactly singular: theta = ±90°, the matrix is still reproduced, psi is 0.
            for t in [std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2] {
                let a = EulerAngles {
                    phi: 0.7,
                    theta: t,
                    psi: -0.2,
                    near_singular: false,
                }
                .matrix(seq);
                let e = EulerAngles::of(&a, seq);
                assert!(e.near_singular);
                assert!(close(&e.matrix(seq), &a, 1e-9), "{seq:?} {t}");
                assert!(e.phi.is_finite() && e.psi.is_finite() && e.theta.is_finite());
            }
        }
    }
}
