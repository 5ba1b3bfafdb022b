//! Kinematics for dynamics: each segment's centre of mass, its acceleration, and the segment's
//! angular velocity and acceleration, from the fitted link poses.
//!
//! The poses are those of the connected chain (constant segment lengths: the paper's point), in
//! the segments' anatomical frames. The centre of mass is fixed in its segment, `c(t) = o(t) +
//! A(t) c_local`. Derivatives are taken of the pose samples themselves — the nine entries of
//! `A(t)` and the three of `c(t)` — within each run of frames where the pose exists, never
//! across a missing one:
//!
//! - **interior** (two samples each side): fourth-order central differences,
//!   `ẋ = (x₋₂ − 8x₋₁ + 8x₁ − x₂) / 12h`, `ẍ = (−x₋₂ + 16x₋₁ − 30x₀ + 16x₁ − x₂) / 12h²`;
//!   truncation error `−h⁴ x⁽⁵⁾/30` and `−h⁴ x⁽⁶⁾/90` (for a component of frequency f:
//!   relative errors `(2πfh)⁴/30` and `(2πfh)⁴/90`, 2·10⁻⁵ and 7·10⁻⁶ for 6 Hz at 100 Hz);
//! - **one sample from a run's end**: second-order central differences, errors `h² x⁽³⁾/6` and
//!   `h² x⁽⁴⁾/12`;
//! - **at a run's end**: second-order one-sided differences (`(−3x₀ + 4x₁ − x₂)/2h`,
//!   `(2x₀ − 5x₁ + 4x₂ − x₃)/h²`); runs of fewer than four frames have no derivatives.
//!
//! Angular velocity comes from `Ȧ Aᵀ = [ω]×` (never from differentiated Euler angles), and the
//! angular acceleration from `Ä Aᵀ = [α]× + [ω]×[ω]×` (the second term symmetric), both as the
//! skew-symmetric part of the product, so that a numerical `Ȧ` that is not exactly tangent
//! contributes nothing symmetric. All in the lab frame: m, m/s², rad/s, rad/s².

use nalgebra::{Matrix3, Vector3};

use crate::estimate::Pose;

/// The state of one segment in one frame, what Newton–Euler needs (lab frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Posture `A` of the segment's (anatomical) frame.
    pub rotation: Matrix3<f64>,
    /// Centre of mass (m).
    pub com: Vector3<f64>,
    /// Acceleration of the centre of mass (m/s²).
    pub com_acc: Vector3<f64>,
    /// Angular velocity (rad/s).
    pub omega: Vector3<f64>,
    /// Angular acceleration (rad/s²).
    pub alpha: Vector3<f64>,
}

/// `vee` of the skew-symmetric part of `m`: the vector `w` with `[w]× = (m − mᵀ)/2`.
#[inline]
pub fn vee_skew(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// Pose samples as 12 numbers: the posture column-major, then the centre of mass.
type Sample = [f64; 12];

#[inline]
fn sample(p: &Pose, com_local: &Vector3<f64>) -> Sample {
    let c = p.origin + p.rotation * com_local;
    let r = p.rotation.as_slice();
    [
        r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], c.x, c.y, c.z,
    ]
}

#[inline]
fn combine(x: &[Sample], idx: [usize; 5], w: [f64; 5], k: f64) -> Sample {
    let mut out = [0.0; 12];
    for j in 0..5 {
        if w[j] == 0.0 {
            continue;
        }
        let s = &x[idx[j]];
        let wj = w[j] * k;
        for c in 0..12 {
            out[c] += wj * s[c];
        }
    }
    out
}

/// First and second derivatives of sample `i` of a run `x` (len ≥ 4) with step `h`.
#[inline]
fn derivatives(x: &[Sample], i: usize, h: f64) -> (Sample, Sample) {
    let n = x.len();
    let (k1, k2) = (1.0 / h, 1.0 / (h * h));
    if i >= 2 && i + 2 < n {
        let idx = [i - 2, i - 1, i, i + 1, i + 2];
        (
            combine(x, idx, [1.0, -8.0, 0.0, 8.0, -1.0], k1 / 12.0),
            combine(x, idx, [-1.0, 16.0, -30.0, 16.0, -1.0], k2 / 12.0),
        )
    } else if i >= 1 && i + 1 < n {
        let idx = [i - 1, i, i + 1, i, i];
        (
            combine(x, idx, [-0.5, 0.0, 0.5, 0.0, 0.0], k1),
            combine(x, idx, [1.0, -2.0, 1.0, 0.0, 0.0], k2),
        )
    } else if i == 0 {
        let idx = [0, 1, 2, 3, 0];
        (
            combine(x, idx, [-1.5, 2.0, -0.5, 0.0, 0.0], k1),
            combine(x, idx, [2.0, -5.0, 4.0, -1.0, 0.0], k2),
        )
    } else {
        let idx = [n - 1, n - 2, n - 3, n - 4, n - 1];
        (
            combine(x, idx, [1.5, -2.0, 0.5, 0.0, 0.0], k1),
            combine(x, idx, [2.0, -5.0, 4.0, -1.0, 0.0], k2),
        )
    }
}

/// The states of one segment over a trial: poses (anatomical frames, lab, m) per frame,
/// `com_local` its centre of mass in that frame (m), `rate_hz` the frame rate. A frame without
/// a pose, or in a run of fewer than four poses, has no state.
pub fn segment_states(
    poses: &[Option<Pose>],
    com_local: &Vector3<f64>,
    rate_hz: f64,
) -> Vec<Option<BodyState>> {
    let h = 1.0 / rate_hz;
    let n = poses.len();
    let mut out = vec![None; n];
    let mut run: Vec<Sample> = Vec::new();
    let mut t = 0;
    while t < n {
        if poses[t].is_none() {
            t += 1;
            continue;
        }
        let start = t;
        run.clear();
        while t < n {
            match &poses[t] {
                Some(p) => run.push(sample(p, com_local)),
                None => break,
            }
            t += 1;
        }
        if run.len() < 4 {
            continue;
        }
        for (i, s) in run.iter().enumerate() {
            let (d1, d2) = derivatives(&run, i, h);
            let a = Matrix3::from_column_slice(&s[..9]);
            let ad = Matrix3::from_column_slice(&d1[..9]);
            let add = Matrix3::from_column_slice(&d2[..9]);
            out[start + i] = Some(BodyState {
                rotation: a,
                com: Vector3::new(s[9], s[10], s[11]),
                com_acc: Vector3::new(d2[9], d2[10], d2[11]),
                omega: vee_skew(&(ad * a.transpose())),
                alpha: vee_skew(&(add * a.transpose())),
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::euler::{rx, ry, rz};

    /// A body spinning with known ω(t) = (0.3 cos t, 2 sin 2t, 1.5): posture Rz(1.5t) Ry(..)…
    /// is awkward in closed form; instead take A(t) = Rz(a t) Rx(b sin t), whose angular velocity
    /// is a ez + b cos t · Rz(a t) ex (lab frame).
    #[test]
    fn angular_velocity_and_acceleration_of_a_known_rotation() {
        let (a, b) = (1.2, 0.7);
        let rate = 200.0;
        let n = 400;
        let poses: Vec<Option<Pose>> = (0..n)
            .map(|f| {
                let t = f as f64 / rate;
                Some(Pose {
                    origin: Vector3::new(t * t, 0.5 * t, (3.0 * t).sin()),
                    rotation: rz(a * t) * rx(b * t.sin()),
                })
            })
            .collect();
        let com = Vector3::new(0.0, -0.2, 0.0);
        let s = segment_states(&poses, &com, rate);
        for f in 2..n - 2 {
            let t = f as f64 / rate;
            let st = s[f].unwrap();
            let ex = rz(a * t) * Vector3::x();
            let w = Vector3::z() * a + ex * (b * t.cos());
            // α = d/dt(b cos t ex) = −b sin t ex + b cos t (a ez × ex)
            let al = ex * (-b * t.sin()) + Vector3::z().cross(&ex) * (a * b * t.cos());
            assert!((st.omega - w).norm() < 1e-7, "{f}: {} vs {w}", st.omega);
            assert!((st.alpha - al).norm() < 1e-5, "{f}: {} vs {al}", st.alpha);
        }
        // Ends: one-sided, second order.
        assert!(s[0].is_some() && s[n - 1].is_some());
        let _ = ry(0.0);
    }

    #[test]
    fn gaps_are_respected_and_short_runs_have_no_state() {
        let p = Some(Pose {
            origin: Vector3::zeros(),
            rotation: Matrix3::identity(),
        });
        let mut poses = vec![p; 12];
        poses[3] = None;
        let s = segment_states(&poses, &Vector3::zeros(), 100.0);
        assert!(s[..3].iter().all(|x| x.is_none()));
        assert!(s[3].is_none());
        assert!(s[4..].iter().all(|x| x.is_some()));
        assert_eq!(s[5].unwrap().com_acc, Vector3::zeros());
    }
}
