//! Time normalisation: a variable over one gait cycle as 101 values, at 0, 1, … 100 % of the
//! cycle.
//!
//! The cycle runs from its first foot strike at `t0` to the next foot strike of the same side at
//! `t1` (seconds, to a fraction of a frame); point `p` is at `t0 + p (t1 − t0) / 100`. The
//! values there come from the **not-a-knot cubic spline** through the variable's samples
//! ([`crate::condition::CubicSpline`], as SciPy's `CubicSpline` and MATLAB's `spline`), over the
//! frames that bracket the cycle and up to three more on each side where present (so that the
//! spline's end conditions lie outside the cycle). Its error is of the fourth order in the frame
//! interval: about 1e-7 rad on a walking knee at 200 Hz, where linear interpolation is off by
//! 1e-3 rad at the peaks. Every frame from the one at or before `t0` to the one at or after
//! `t1` must hold a value: a cycle with a gap in a variable has no curve of that variable
//! (never an interpolation across missing data).
//!
//! An angle is unwrapped along the cycle (no jump of more than π between frames), so a global
//! heading near ±180° stays continuous.

use crate::condition::CubicSpline;

/// Values per cycle: 0 to 100 % in steps of 1 %.
pub const POINTS: usize = 101;

/// Frames beyond the cycle used on each side when present.
const MARGIN: usize = 3;

/// `values` (per frame of a trial sampled at `rate_hz`) over the cycle `t0..=t1` (s from the
/// trial's first frame), at [`POINTS`] points (see the module documentation); `None` when a
/// frame the cycle needs is missing or outside the trial. `angle`: unwrap first.
pub fn time_normalise(
    values: &[Option<f64>],
    rate_hz: f64,
    t0: f64,
    t1: f64,
    angle: bool,
) -> Option<Vec<f64>> {
    let n = values.len();
    if t1.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) || t0 < -1e-9 || n == 0 {
        return None;
    }
    let f0 = (t0 * rate_hz + 1e-9).floor().max(0.0) as usize;
    let f1 = (t1 * rate_hz - 1e-9).ceil() as usize;
    if f1 >= n {
        return None;
    }
    if (f0..=f1).any(|f| values[f].is_none()) {
        return None;
    }
    let mut a = f0;
    while a > 0 && f0 - a < MARGIN && values[a - 1].is_some() {
        a -= 1;
    }
    let mut b = f1;
    while b + 1 < n && b - f1 < MARGIN && values[b + 1].is_some() {
        b += 1;
    }
    let mut y: Vec<f64> = values[a..=b].iter().map(|v| v.unwrap_or(0.0)).collect();
    if angle {
        unwrap(&mut y);
    }
    let tau = std::f64::consts::TAU;
    let at = |p: usize| t0 + (t1 - t0) * p as f64 / (POINTS - 1) as f64;
    if y.len() < 4 {
        // Two or three samples: linear (a cycle this short has no shape to keep).
        let x0 = a as f64 / rate_hz;
        return Some(
            (0..POINTS)
                .map(|p| {
                    let u = (at(p) - x0) * rate_hz;
                    let k = (u.floor().max(0.0) as usize).min(y.len() - 2);
                    y[k] + (y[k + 1] - y[k]) * (u - k as f64)
                })
                .collect(),
        );
    }
    let x: Vec<f64> = (a..=b).map(|f| f as f64 / rate_hz).collect();
    let yy: Vec<[f64; 3]> = y.iter().map(|&v| [v, 0.0, 0.0]).collect();
    let spline = CubicSpline::not_a_knot(&x, &yy)?;
    let mut out: Vec<f64> = (0..POINTS).map(|p| spline.eval(at(p))[0]).collect();
    if angle {
        // Back to the principal range at the cycle's start (the unwrapped curve keeps going).
        let k = ((out[0] + std::f64::consts::PI) / tau).floor();
        if k != 0.0 {
            for v in &mut out {
                *v -= k * tau;
            }
        }
    }
    Some(out)
}

/// Removes jumps of more than π between neighbours by adding multiples of 2π.
pub fn unwrap(y: &mut [f64]) {
    let tau = std::f64::consts::TAU;
    for i in 1..y.len() {
        let d = y[i] - y[i - 1];
        if d.abs() > std::f64::consts::PI {
            let k = (d / tau).round();
            y[i] -= k * tau;
        }
    }
}

/// The mean and sample standard deviation (`n − 1`) of curves, point by point: the mean needs
/// one curve, the SD two.
pub fn mean_sd(curves: &[&[f64]]) -> (Option<Vec<f64>>, Option<Vec<f64>>) {
    let k = curves.len();
    if k == 0 {
        return (None, None);
    }
    let len = curves[0].len();
    let mean: Vec<f64> = (0..len)
        .map(|p| curves.iter().map(|c| c[p]).sum::<f64>() / k as f64)
        .collect();
    if k < 2 {
        return (Some(mean), None);
    }
    let sd = (0..len)
        .map(|p| {
            let m = mean[p];
            (curves.iter().map(|c| (c[p] - m).powi(2)).sum::<f64>() / (k - 1) as f64).sqrt()
        })
        .collect();
    (Some(mean), Some(sd))
}

/// The mean and sample SD of values (the mean needs one, the SD two).
pub fn mean_sd_values(v: &[f64]) -> (Option<f64>, Option<f64>) {
    let (m, s) = mean_sd(&v.iter().map(std::slice::from_ref).collect::<Vec<_>>());
    (m.map(|m| m[0]), s.map(|s| s[0]))
}

/// The statistics of one side's cycles: per variable the mean and SD curves, per
/// spatio-temporal parameter the mean and SD.
pub(crate) struct SideStats {
    /// Per variable, the mean curve over the cycles that have one.
    pub mean: Vec<Option<Vec<f64>>>,
    /// Per variable, the sample SD curve.
    pub sd: Vec<Option<Vec<f64>>>,
    /// Per parameter, the mean.
    pub params_mean: [Option<f64>; 10],
    /// Per parameter, the sample SD.
    pub params_sd: [Option<f64>; 10],
}

/// Puts the angle curves of a side's cycles on one branch, then takes the side's statistics:
/// for each variable whose `radian[v]` is set, every cycle's curve is shifted by whole turns so
/// that it starts within half a turn of the first cycle's start (an angle that wrapped between
/// cycles would otherwise average to nonsense). `curves[c][v]` is cycle `c`'s curve of variable
/// `v`; `params[c]` its spatio-temporal parameters. Used for one trial's cycles and for pooled
/// ones alike.
pub(crate) fn side_stats(
    curves: &mut [&mut Vec<Option<Vec<f64>>>],
    params: &[&super::spatiotemporal::SpatioTemporal],
    radian: &[bool],
) -> SideStats {
    let tau = std::f64::consts::TAU;
    for (v, _) in radian.iter().enumerate().filter(|(_, r)| **r) {
        let Some(reference) = curves.iter().find_map(|c| c[v].as_ref().map(|x| x[0])) else {
            continue;
        };
        for c in curves.iter_mut() {
            if let Some(x) = &mut c[v] {
                let k = ((x[0] - reference) / tau).round();
                if k != 0.0 {
                    x.iter_mut().for_each(|y| *y -= k * tau);
                }
            }
        }
    }
    let (mut mean, mut sd) = (
        Vec::with_capacity(radian.len()),
        Vec::with_capacity(radian.len()),
    );
    for v in 0..radian.len() {
        let of_v: Vec<&[f64]> = curves.iter().filter_map(|c| c[v].as_deref()).collect();
        let (m, s) = mean_sd(&of_v);
        mean.push(m);
        sd.push(s);
    }
    let mut params_mean = [None; 10];
    let mut params_sd = [None; 10];
    for k in 0..10 {
        let vals: Vec<f64> = params.iter().filter_map(|p| p.values()[k]).collect();
        (params_mean[k], params_sd[k]) = mean_sd_values(&vals);
    }
    SideStats {
        mean,
        sd,
        params_mean,
        params_sd,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_smooth_curve_is_reproduced_between_frames() {
        let rate = 200.0;
        let f = |t: f64| 0.5 * (3.1 * t).sin() + 0.2 * (7.3 * t + 0.4).cos();
        let v: Vec<Option<f64>> = (0..400).map(|k| Some(f(k as f64 / rate))).collect();
        let (t0, t1) = (0.3137, 1.4519);
        let c = time_normalise(&v, rate, t0, t1, false).unwrap();
        for (p, x) in c.iter().enumerate() {
            let t = t0 + (t1 - t0) * p as f64 / 100.0;
            assert!((x - f(t)).abs() < 1e-8, "{p}: {x} {}", f(t));
        }
    }

    #[test]
    fn a_gap_in_the_cycle_leaves_it_without_a_curve_and_ends_need_frames() {
        let mut v: Vec<Option<f64>> = (0..100).map(|k| Some(k as f64)).collect();
        assert!(time_normalise(&v, 100.0, 0.1, 0.5, false).is_some());
        v[30] = None;
        assert!(time_normalise(&v, 100.0, 0.1, 0.5, false).is_none());
        assert!(time_normalise(&v, 100.0, 0.31, 0.995, false).is_none()); // needs frame 100
        assert!(time_normalise(&v, 100.0, 0.31, 0.98, false).is_some());
    }

    #[test]
    fn angles_across_the_wrap_stay_continuous() {
        let rate = 100.0;
        let pi = std::f64::consts::PI;
        let g = |t: f64| pi - 0.2 + 0.4 * t; // crosses pi at t = 0.5
        let wrap = |a: f64| (a + pi).rem_euclid(2.0 * pi) - pi;
        let v: Vec<Option<f64>> = (0..100).map(|k| Some(wrap(g(k as f64 / rate)))).collect();
        let c = time_normalise(&v, rate, 0.1, 0.9, true).unwrap();
        for (p, x) in c.iter().enumerate() {
            let t = 0.1 + 0.8 * p as f64 / 100.0;
            assert!((x - g(t)).abs() < 1e-9, "{p} {x}");
        }
    }

    #[test]
    fn mean_and_sample_sd() {
        let (m, s) = mean_sd_values(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, Some(2.5));
        assert!((s.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_sd_values(&[2.0]), (Some(2.0), None));
    }
}
