//! Events from the kinematics: the coordinate-based method of Zeni, Richards & Higginson
//! (2008, *Gait & Posture* 27:710–714).
//!
//! Along the walking direction ([`super::direction`]), relative to a point fixed in the pelvis:
//! a foot strikes when its heel is farthest forward (a maximum of `(heel − pelvis) · forward`),
//! and leaves the ground when its toe is farthest back (a minimum of `(toe − pelvis) ·
//! forward`). Zeni et al. found these within about one or two frames (at 120 Hz) of the
//! force-platform events in healthy gait, overground and on a treadmill.
//!
//! An extremum counts when it is the largest (smallest) value within ±[`ZeniOptions::window_s`]
//! (every sample there present: an extremum at a gap or at the trial's ends could lie beyond
//! it) and stands out by at least [`ZeniOptions::min_prominence_m`] from the lowest (highest)
//! value within ±[`ZeniOptions::prominence_window_s`] (marker noise while standing makes no
//! event). Its time is refined to a fraction of a frame by the parabola through the extremum
//! and its two neighbours.

use super::events::{EventKind, EventSource, GaitEvent};
use linkfit_data::model::Side;

/// Options of the detector.
#[derive(Debug, Clone, PartialEq)]
pub struct ZeniOptions {
    /// Half-width (s) of the window in which an extremum must be the largest. Default 0.15 s.
    pub window_s: f64,
    /// How far (m) an extremum must stand out. Default 0.1 m (a walking heel moves 0.5–0.8 m
    /// back and forth relative to the pelvis).
    pub min_prominence_m: f64,
    /// Half-width (s) of the window over which it must stand out. Default 0.6 s.
    pub prominence_window_s: f64,
}

impl Default for ZeniOptions {
    fn default() -> Self {
        ZeniOptions {
            window_s: 0.15,
            min_prominence_m: 0.1,
            prominence_window_s: 0.6,
        }
    }
}

/// The local maxima of `s` (see the module documentation): `(frame, refined frame)`.
pub fn maxima(s: &[Option<f64>], rate_hz: f64, opts: &ZeniOptions) -> Vec<(usize, f64)> {
    let n = s.len();
    let w = (opts.window_s * rate_hz).round().max(1.0) as usize;
    let pw = (opts.prominence_window_s * rate_hz).round().max(1.0) as usize;
    let mut out = Vec::new();
    let mut k = w;
    while k + w < n {
        let Some(v) = s[k] else {
            k += 1;
            continue;
        };
        let mut is_max = true;
        for (j, sj) in s.iter().enumerate().take(k + w + 1).skip(k - w) {
            match *sj {
                Some(x) if (j < k && x >= v) || (j > k && x > v) => {
                    is_max = false;
                    break;
                }
                Some(_) => {}
                None => {
                    is_max = false;
                    break;
                }
            }
        }
        if !is_max {
            k += 1;
            continue;
        }
        let lo = (k.saturating_sub(pw)..(k + pw + 1).min(n))
            .filter_map(|j| s[j])
            .fold(f64::INFINITY, f64::min);
        if v - lo >= opts.min_prominence_m {
            let (a, c) = (s[k - 1].unwrap_or(v), s[k + 1].unwrap_or(v));
            let den = a - 2.0 * v + c;
            let d = if den < 0.0 {
                (0.5 * (a - c) / den).clamp(-0.5, 0.5)
            } else {
                0.0
            };
            out.push((k, k as f64 + d));
            k += w; // the next maximum is at least a window away
        } else {
            k += 1;
        }
    }
    out
}

/// Zeni's events of one foot: foot strikes from the heel's signal `(heel − pelvis) · forward`
/// (m, per frame) and foot offs from the toe's `(toe − pelvis) · forward`.
pub fn zeni_events(
    side: Side,
    heel_forward: &[Option<f64>],
    toe_forward: &[Option<f64>],
    rate_hz: f64,
    opts: &ZeniOptions,
) -> Vec<GaitEvent> {
    let mut out = Vec::new();
    for (_, f) in maxima(heel_forward, rate_hz, opts) {
        out.push(GaitEvent::at(
            side,
            EventKind::FootStrike,
            f / rate_hz,
            rate_hz,
            EventSource::Kinematics,
            "heel farthest forward of the pelvis".into(),
        ));
    }
    let neg: Vec<Option<f64>> = toe_forward.iter().map(|v| v.map(|x| -x)).collect();
    for (_, f) in maxima(&neg, rate_hz, opts) {
        out.push(GaitEvent::at(
            side,
            EventKind::FootOff,
            f / rate_hz,
            rate_hz,
            EventSource::Kinematics,
            "toe farthest back of the pelvis".into(),
        ));
    }
    out.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maxima_of_a_cosine_to_a_fraction_of_a_frame() {
        // 0.3 cos(2π (t − 0.123) / 1.1): maxima at 0.123 + k 1.1 s.
        let rate = 100.0;
        let s: Vec<Option<f64>> = (0..500)
            .map(|f| {
                let t = f as f64 / rate;
                Some(0.3 * (std::f64::consts::TAU * (t - 0.123) / 1.1).cos())
            })
            .collect();
        let m = maxima(&s, rate, &ZeniOptions::default());
        let want = [1.223, 2.323, 3.423, 4.523];
        assert_eq!(m.len(), 4, "{m:?}"); // 0.123 s is within the window of the start
        for ((k, f), w) in m.iter().zip(want) {
            assert_eq!(*k, (w * rate).round() as usize);
            assert!((f / rate - w).abs() < 2e-4, "{f} {w}");
        }
    }

    #[test]
    fn noise_while_standing_makes_no_event_and_gaps_hide_extrema() {
        let s: Vec<Option<f64>> = (0..400)
            .map(|f| Some(0.002 * ((f * 7919 % 13) as f64 - 6.0)))
            .collect();
        assert!(maxima(&s, 100.0, &ZeniOptions::default()).is_empty());
        let mut c: Vec<Option<f64>> = (0..400)
            .map(|f| Some(0.3 * (std::f64::consts::TAU * f as f64 / 110.0).cos()))
            .collect();
        assert_eq!(maxima(&c, 100.0, &ZeniOptions::default()).len(), 3);
        c[222] = None; // within the window of the maximum at 220
        assert_eq!(maxima(&c, 100.0, &ZeniOptions::default()).len(), 2);
    }
}
