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

/// The stencil for frame `t` given how many consecutive poses precede it (`left`, counted up
/// to 3) and follow it (`right`, up to 3) in its run: `(offsets, first-derivative weights,
/// second-derivative weights)`, `None` when the run is shorter than four poses.
#[inline]
fn stencil(left: usize, right: usize) -> Option<([isize; 5], [f64; 5], [f64; 5])> {
    if left + right + 1 < 4 {
        return None;
    }
    Some(if left >= 2 && right >= 2 {
        (
            [-2, -1, 0, 1, 2],
            [1.0 / 12.0, -8.0 / 12.0, 0.0, 8.0 / 12.0, -1.0 / 12.0],
            [
                -1.0 / 12.0,
                16.0 / 12.0,
                -30.0 / 12.0,
                16.0 / 12.0,
                -1.0 / 12.0,
            ],
        )
    } else if left >= 1 && right >= 1 {
        (
            [-1, 0, 1, 0, 0],
            [-0.5, 0.0, 0.5, 0.0, 0.0],
            [1.0, -2.0, 1.0, 0.0, 0.0],
        )
    } else if left == 0 {
        (
            [0, 1, 2, 3, 0],
            [-1.5, 2.0, -0.5, 0.0, 0.0],
            [2.0, -5.0, 4.0, -1.0, 0.0],
        )
    } else {
        (
            [0, -1, -2, -3, 0],
            [1.5, -2.0, 0.5, 0.0, 0.0],
            [2.0, -5.0, 4.0, -1.0, 0.0],
        )
    })
}

/// The state of a segment in frame `t` from its poses (`poses[k]`: the pose in frame `k`, or
/// `None`), its centre of mass `com_local` in its frame (m) and the frame interval `h` (s): the
/// module's stencils, chosen by the poses around `t` (never across a missing one).
#[inline]
pub fn state_at(
    poses: &[Option<Pose>],
    com_local: &Vector3<f64>,
    t: usize,
    h: f64,
) -> Option<BodyState> {
    let n = poses.len();
    let p0 = poses.get(t)?.as_ref()?;
    let mut left = 0;
    while left < 3 && t > left && poses[t - left - 1].is_some() {
        left += 1;
    }
    let mut right = 0;
    while right < 3 && t + right + 1 < n && poses[t + right + 1].is_some() {
        right += 1;
    }
    let (off, w1, w2) = stencil(left, right)?;
    let (k1, k2) = (1.0 / h, 1.0 / (h * h));
    let mut d1 = [0.0; 12];
    let mut d2 = [0.0; 12];
    for j in 0..5 {
        if w1[j] == 0.0 && w2[j] == 0.0 {
            continue;
        }
        let k = (t as isize + off[j]) as usize;
        let s = sample(poses[k].as_ref()?, com_local);
        let (a, b) = (w1[j] * k1, w2[j] * k2);
        for c in 0..12 {
            d1[c] += a * s[c];
            d2[c] += b * s[c];
        }
    }
    let a = p0.rotation;
    let com = p0.origin + a * com_local;
    let ad = Matrix3::from_column_slice(&d1[..9]);
    let add = Matrix3::from_column_slice(&d2[..9]);
    Some(BodyState {
        rotation: a,
        com,
        com_acc: Vector3::new(d2[9], d2[10], d2[11]),
        omega: vee_skew(&(ad * a.transpose())),
        alpha: vee_skew(&(add * a.transpose())),
    })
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
    (0..n).map(|t| state_at(poses, com_local, t, h)).collect()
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
        for (f, st) in s.iter().enumerate().take(n - 2).skip(2) {
            let t = f as f64 / rate;
            let st = st.unwrap();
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
