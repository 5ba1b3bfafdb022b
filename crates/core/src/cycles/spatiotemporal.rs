//! Spatio-temporal parameters of one gait cycle, from its events and the heels.
//!
//! For a cycle of side `s` from its foot strike at `t0` to the next at `t1`, with its foot off
//! at `to`, and between them the other foot's off at `co` and strike at `cs` (`t0 < co < cs <
//! to < t1` in normal walking):
//!
//! | parameter | definition |
//! |---|---|
//! | `stride_time_s` | `t1 − t0` |
//! | `step_time_s` | `t1 − cs` (the step that ends the cycle) |
//! | `cadence_steps_per_min` | `2 · 60 / stride_time` (two steps a stride) |
//! | `stance_percent` | `100 (to − t0) / (t1 − t0)`; `swing_percent` the rest |
//! | `double_support_percent` | `100 ((co − t0) + (to − cs)) / (t1 − t0)`: both feet down after each strike |
//! | `stride_length_m` | the heel's travel from `t0` to `t1` along the walking direction |
//! | `step_length_m` | from the other heel at `cs` to this heel at `t1`, along the walking direction |
//! | `step_width_m` | the same two heels' distance across it (horizontal) |
//! | `speed_m_s` | `stride_length / stride_time` |
//!
//! Heel positions at an event's time are interpolated linearly between the two frames around
//! it (the heel barely moves at a strike). Lengths are measured along the mean walking direction
//! over the cycle ([`super::direction`]); they and the speed are missing when the subject does
//! not progress (a treadmill), when a heel is missing at the time, or when the other side's
//! events are not there.

use nalgebra::Vector3;

use super::direction::Progression;

/// Names of the parameters, in the order of [`SpatioTemporal::values`].
pub const NAMES: [&str; 10] = [
    "stride_time_s",
    "step_time_s",
    "cadence_steps_per_min",
    "stance_percent",
    "swing_percent",
    "double_support_percent",
    "stride_length_m",
    "step_length_m",
    "step_width_m",
    "speed_m_s",
];

/// The spatio-temporal parameters of one cycle (see the module documentation); `None` where
/// not measured.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpatioTemporal {
    /// Stride time (s).
    pub stride_time_s: f64,
    /// Step time (s).
    pub step_time_s: Option<f64>,
    /// Cadence (steps/min).
    pub cadence_steps_per_min: f64,
    /// Stance (% of the cycle).
    pub stance_percent: Option<f64>,
    /// Swing (% of the cycle).
    pub swing_percent: Option<f64>,
    /// Double support, initial and terminal together (% of the cycle).
    pub double_support_percent: Option<f64>,
    /// Stride length (m).
    pub stride_length_m: Option<f64>,
    /// Step length (m).
    pub step_length_m: Option<f64>,
    /// Step width (m).
    pub step_width_m: Option<f64>,
    /// Walking speed (m/s).
    pub speed_m_s: Option<f64>,
}

impl SpatioTemporal {
    /// The values in the order of [`NAMES`].
    pub fn values(&self) -> [Option<f64>; 10] {
        [
            Some(self.stride_time_s),
            self.step_time_s,
            Some(self.cadence_steps_per_min),
            self.stance_percent,
            self.swing_percent,
            self.double_support_percent,
            self.stride_length_m,
            self.step_length_m,
            self.step_width_m,
            self.speed_m_s,
        ]
    }
}

/// The position (m, lab) of a trajectory at time `t` (s from the trial's first frame), linear
/// between the frames around it; `None` if either is missing.
pub fn position_at(traj: &[Option<Vector3<f64>>], rate_hz: f64, t: f64) -> Option<Vector3<f64>> {
    let u = t * rate_hz;
    if u < 0.0 {
        return None;
    }
    let k = u.floor() as usize;
    let a = (*traj.get(k)?)?;
    let w = u - k as f64;
    if w < 1e-12 {
        return Some(a);
    }
    let b = (*traj.get(k + 1)?)?;
    Some(a + (b - a) * w)
}

/// The events of a cycle (s from the trial's first frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleTimes {
    /// Foot strike that starts it.
    pub start: f64,
    /// The next foot strike of the same side.
    pub end: f64,
    /// Its foot off.
    pub foot_off: Option<f64>,
    /// The other foot's off after `start`.
    pub other_off: Option<f64>,
    /// The other foot's strike after that.
    pub other_strike: Option<f64>,
}

/// The parameters of a cycle (see the module documentation). `heel` and `other_heel` are the
/// two heels' trajectories (m, lab) when known.
pub fn parameters(
    c: &CycleTimes,
    heel: Option<&[Option<Vector3<f64>>]>,
    other_heel: Option<&[Option<Vector3<f64>>]>,
    prog: &Progression,
    rate_hz: f64,
) -> SpatioTemporal {
    let stride = c.end - c.start;
    let pct = |d: f64| 100.0 * d / stride;
    let stance = c
        .foot_off
        .filter(|&o| o > c.start && o < c.end)
        .map(|o| pct(o - c.start));
    let inside = |t: Option<f64>| t.filter(|&t| t > c.start && t < c.end);
    let (co, cs) = (inside(c.other_off), inside(c.other_strike));
    let double = match (co, cs, c.foot_off) {
        (Some(co), Some(cs), Some(to)) if co < cs && cs < to && to < c.end => {
            Some(pct((co - c.start) + (to - cs)))
        }
        _ => None,
    };
    let mut p = SpatioTemporal {
        stride_time_s: stride,
        step_time_s: cs.map(|cs| c.end - cs),
        cadence_steps_per_min: 120.0 / stride,
        stance_percent: stance,
        swing_percent: stance.map(|s| 100.0 - s),
        double_support_percent: double,
        ..SpatioTemporal::default()
    };
    if !prog.progresses {
        return p;
    }
    let f0 = (c.start * rate_hz).floor().max(0.0) as usize;
    let f1 = (c.end * rate_hz).ceil() as usize;
    let Some(fwd) = prog.mean_forward(f0, f1) else {
        return p;
    };
    let left = prog.left_of(&fwd);
    let heel_end = heel.and_then(|h| position_at(h, rate_hz, c.end));
    if let (Some(h), Some(b)) = (heel, heel_end) {
        if let Some(a) = position_at(h, rate_hz, c.start) {
            let l = (b - a).dot(&fwd);
            p.stride_length_m = Some(l);
            p.speed_m_s = Some(l / stride);
        }
    }
    if let (Some(oh), Some(b), Some(cs)) = (other_heel, heel_end, cs) {
        if let Some(a) = position_at(oh, rate_hz, cs) {
            let d = b - a;
            p.step_length_m = Some(d.dot(&fwd));
            p.step_width_m = Some(d.dot(&left).abs());
        }
    }
    p
}
