//! Hip-joint-centre regressions from pelvis landmarks, in the regression's pelvis frame.
//!
//! Both regressions place the hip centre in a pelvis frame with its origin at the midpoint of
//! the two ASIS, z along `unit(r-ASIS − l-ASIS)` (to the right), x along the part of
//! `mid-ASIS − PSIS point` orthogonal to z (anterior), y = z × x (up) — the pelvis frame of
//! docs/method.md's table, and of the ISB (Wu et al. 2002). PW is the pelvic width (distance between
//! the ASIS), PD the pelvic depth (distance between the ASIS midpoint and the PSIS midpoint).
//!
//! - **Bell, Pedersen & Brand (1990)**, *A comparison of the accuracy of several hip center
//!   location prediction methods*, J Biomech 23(6):617–621: `x = −0.19 PW`, `y = −0.30 PW`,
//!   `z = ±0.36 PW`.
//! - **Harrington, Zavatsky, Lawson, Yuan & Theologis (2007)**, *Prediction of the hip joint
//!   centre in adults, children, and patients with cerebral palsy based on magnetic resonance
//!   imaging*, J Biomech 40(3):595–602 (doi 10.1016/j.jbiomech.2006.02.003), in millimetres:
//!   `x = −0.24 PD − 9.9`, `y = −0.30 PW − 10.9`, `z = ±(0.33 PW + 7.3)`.
//!
//! `+` is the right hip and `−` the left. Coefficients as implemented by the public regressors
//! of the gait community (e.g. the `hipjcbell` / `hipjcharrington` MATLAB functions and
//! pyCGM2's CGM2.1 documentation), which agree with the papers.

use nalgebra::{Matrix3, Vector3};

use super::frames::Pose;
use linkfit_data::model::{RegressionMethod, Side};

/// The regression's pelvis frame of three points (any one coordinate frame, m): origin at
/// mid-ASIS, x anterior, y up, z right (module documentation). `None` when the ASIS coincide or
/// the PSIS point lies on the inter-ASIS line.
pub fn pelvis_frame(
    r_asis: &Vector3<f64>,
    l_asis: &Vector3<f64>,
    psis: &Vector3<f64>,
) -> Option<Pose> {
    let o = (r_asis + l_asis) / 2.0;
    let z = r_asis - l_asis;
    let zn = z.norm();
    if zn.is_nan() || zn <= 1e-6 {
        return None;
    }
    let z = z / zn;
    let v = o - psis;
    let w = v - z * z.dot(&v);
    let wn = w.norm();
    if wn.is_nan() || wn <= 1e-6 {
        return None;
    }
    let x = w / wn;
    let y = z.cross(&x);
    Some(Pose {
        origin: o,
        rotation: Matrix3::from_columns(&[x, y, z]),
    })
}

/// The hip centre (m) in the regression's pelvis frame, from the pelvic width `pw_m` and depth
/// `pd_m` (m; the depth is used by Harrington only).
pub fn hip_centre(method: RegressionMethod, side: Side, pw_m: f64, pd_m: f64) -> Vector3<f64> {
    let s = match side {
        Side::Right => 1.0,
        Side::Left => -1.0,
    };
    match method {
        RegressionMethod::Bell => Vector3::new(-0.19 * pw_m, -0.30 * pw_m, s * 0.36 * pw_m),
        RegressionMethod::Harrington => {
            let (pw, pd) = (pw_m * 1e3, pd_m * 1e3);
            Vector3::new(-0.24 * pd - 9.9, -0.30 * pw - 10.9, s * (0.33 * pw + 7.3)) * 1e-3
        }
    }
}

/// The hip centre from the three pelvis points (any one coordinate frame, m), in that same
/// frame, with the pelvic width and depth used: `(centre, PW, PD)`.
pub fn hip_centre_from_points(
    method: RegressionMethod,
    side: Side,
    r_asis: &Vector3<f64>,
    l_asis: &Vector3<f64>,
    psis: &Vector3<f64>,
) -> Option<(Vector3<f64>, f64, f64)> {
    let frame = pelvis_frame(r_asis, l_asis, psis)?;
    let pw = (r_asis - l_asis).norm();
    let pd = ((r_asis + l_asis) / 2.0 - psis).norm();
    Some((frame.transform(&hip_centre(method, side, pw, pd)), pw, pd))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn published_coefficients_on_a_typical_pelvis() {
        // PW 240 mm, PD 150 mm.
        let h = hip_centre(RegressionMethod::Harrington, Side::Right, 0.24, 0.15);
        assert!(
            (h - Vector3::new(-0.0459, -0.0829, 0.0865)).norm() < 1e-9,
            "{h}"
        );
        let l = hip_centre(RegressionMethod::Harrington, Side::Left, 0.24, 0.15);
        assert!((l.z + h.z).abs() < 1e-15 && l.x == h.x && l.y == h.y);
        let b = hip_centre(RegressionMethod::Bell, Side::Right, 0.24, 0.15);
        assert!(
            (b - Vector3::new(-0.0456, -0.072, 0.0864)).norm() < 1e-12,
            "{b}"
        );
    }

    #[test]
    fn frame_is_the_pelvis_frame_and_degenerate_points_give_none() {
        let r = Vector3::new(0.0, 0.0, 0.12);
        let l = Vector3::new(0.0, 0.0, -0.12);
        let p = Vector3::new(-0.15, 0.0, 0.0);
        let f = pelvis_frame(&r, &l, &p).unwrap();
        assert!((f.rotation - Matrix3::identity()).norm() < 1e-15);
        assert!(pelvis_frame(&r, &r, &p).is_none());
        assert!(pelvis_frame(&r, &l, &Vector3::new(0.0, 0.0, 0.3)).is_none());
    }
}
