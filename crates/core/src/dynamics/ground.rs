//! Ground reactions at the point rate, from either source: a force platform of the trial
//! ([`super::plates`]) or an external force of an OpenSim external-loads pair
//! ([`linkfit_data::loads`]).
//!
//! Either way a [`GroundReaction`] holds, per frame, the force on the subject and its moment
//! about the lab origin (what Newton–Euler adds to the foot), the centre of pressure and the
//! free moment (missing below the load threshold), and the upward direction of the surface.

use nalgebra::Vector3;

use super::plates::{lowpass_vectors, Baseline, PlateGeometry, PlateLoads};
use crate::condition::Butterworth;
use linkfit_data::loads::ExternalForce;

/// Where a ground reaction was measured.
// One per ground reaction (a handful per trial): the size of the plate variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum ReactionSource {
    /// A force platform of the trial.
    Plate {
        /// 0-based index into the trial's platforms.
        index: usize,
        /// Its C3D type.
        kind: i32,
        /// Its geometry.
        geometry: PlateGeometry,
        /// Its zero baseline.
        baseline: Baseline,
        /// Whether the channels stored the action on the plate.
        stored_action: bool,
        /// What the decoder assumed.
        notes: Vec<String>,
    },
    /// An external force of an OpenSim external-loads file.
    File {
        /// The body the setup applies it to.
        body: String,
    },
}

/// One ground reaction over the trial (lab frame; N, N·m, m).
#[derive(Debug, Clone, PartialEq)]
pub struct GroundReaction {
    /// `plate 1`, or the external force's name.
    pub name: String,
    /// Where it was measured.
    pub source: ReactionSource,
    /// Force on the subject (N) per frame.
    pub force: Vec<Vector3<f64>>,
    /// Its moment about the lab origin (N·m) per frame.
    pub moment: Vec<Vector3<f64>>,
    /// Centre of pressure (m), where the vertical force reaches the threshold.
    pub cop: Vec<Option<Vector3<f64>>>,
    /// Free moment about the upward direction (N·m), where the centre of pressure exists.
    pub free_moment: Vec<Option<f64>>,
    /// The surface's upward direction (unit).
    pub up: Vector3<f64>,
    /// The load threshold (N).
    pub threshold_n: f64,
}

impl GroundReaction {
    /// From a decoded platform (1-based name `plate N`).
    pub fn from_plate(p: PlateLoads) -> GroundReaction {
        let s = p.geometry.centre;
        let moment = p
            .force
            .iter()
            .zip(&p.moment)
            .map(|(f, m)| m + s.cross(f))
            .collect();
        GroundReaction {
            name: format!("plate {}", p.plate + 1),
            up: p.geometry.normal_up(),
            source: ReactionSource::Plate {
                index: p.plate,
                kind: p.kind,
                geometry: p.geometry,
                baseline: p.baseline,
                stored_action: p.stored_action,
                notes: p.notes,
            },
            force: p.force,
            moment,
            cop: p.cop,
            free_moment: p.free_moment,
            threshold_n: p.threshold_n,
        }
    }

    /// From an external force sampled at its own times, averaged over each frame's sampling
    /// interval (centred on frame `t`'s time `t0 + t / rate`) and low-passed like the markers.
    /// `up` is the lab's vertical. The caller has checked that the force's times cover the
    /// frames.
    pub fn from_external(
        f: &ExternalForce,
        n_frames: usize,
        rate_hz: f64,
        t0_s: f64,
        up: Vector3<f64>,
        threshold_n: f64,
        lowpass: Option<&Butterworth>,
    ) -> GroundReaction {
        let v3 = Vector3::from;
        let fs: Vec<Vector3<f64>> = f.force.iter().map(|x| v3(*x)).collect();
        let ps: Vec<Vector3<f64>> = f.point.iter().map(|x| v3(*x)).collect();
        let ts: Vec<Vector3<f64>> = f.torque.iter().map(|x| v3(*x)).collect();
        let ms: Vec<Vector3<f64>> = (0..fs.len()).map(|i| ps[i].cross(&fs[i]) + ts[i]).collect();
        let times: Vec<f64> = (0..n_frames).map(|t| t0_s + t as f64 / rate_hz).collect();
        let half = 0.5 / rate_hz;
        let mut force = resample(&f.time_s, &fs, &times, half);
        let mut moment = resample(&f.time_s, &ms, &times, half);
        let point = resample(&f.time_s, &ps, &times, half);
        let torque = resample(&f.time_s, &ts, &times, half);
        if let Some(filter) = lowpass {
            lowpass_vectors(&mut force, filter);
            lowpass_vectors(&mut moment, filter);
        }
        let mut cop = Vec::with_capacity(n_frames);
        let mut free_moment = Vec::with_capacity(n_frames);
        for t in 0..n_frames {
            if force[t].dot(&up) >= threshold_n {
                cop.push(Some(point[t]));
                free_moment.push(Some(torque[t].dot(&up)));
            } else {
                cop.push(None);
                free_moment.push(None);
            }
        }
        GroundReaction {
            name: f.name.clone(),
            source: ReactionSource::File {
                body: f.body.clone(),
            },
            force,
            moment,
            cop,
            free_moment,
            up,
            threshold_n,
        }
    }

    /// Whether frame `t` is loaded.
    pub fn loaded(&self, t: usize) -> bool {
        self.cop.get(t).is_some_and(|c| c.is_some())
    }

    /// The vertical force (N) in frame `t`.
    pub fn vertical(&self, t: usize) -> f64 {
        self.force[t].dot(&self.up)
    }

    /// Runs of loaded frames, `(first, last)` inclusive.
    pub fn contacts(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut start = None;
        let n = self.cop.len();
        for t in 0..n {
            match (self.loaded(t), start) {
                (true, None) => start = Some(t),
                (false, Some(s)) => {
                    out.push((s, t - 1));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            out.push((s, n - 1));
        }
        out
    }

    /// The platform's geometry, for a platform.
    pub fn geometry(&self) -> Option<&PlateGeometry> {
        match &self.source {
            ReactionSource::Plate { geometry, .. } => Some(geometry),
            ReactionSource::File { .. } => None,
        }
    }
}

/// Values `x` sampled at increasing `ts`, averaged over `[t − half, t + half]` for each of
/// `times` (the samples inside, with the interval's ends linearly interpolated, trapezoid
/// rule); where the interval holds no sample, linearly interpolated at `t`.
pub fn resample(ts: &[f64], x: &[Vector3<f64>], times: &[f64], half: f64) -> Vec<Vector3<f64>> {
    let n = ts.len();
    let at = |t: f64| -> Vector3<f64> {
        if n == 0 {
            return Vector3::zeros();
        }
        if t <= ts[0] {
            return x[0];
        }
        if t >= ts[n - 1] {
            return x[n - 1];
        }
        let k = ts.partition_point(|&s| s <= t).clamp(1, n - 1);
        let (t0, t1) = (ts[k - 1], ts[k]);
        let w = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
        x[k - 1] * (1.0 - w) + x[k] * w
    };
    times
        .iter()
        .map(|&t| {
            let (a, b) = (t - half, t + half);
            let lo = ts.partition_point(|&s| s <= a);
            let hi = ts.partition_point(|&s| s < b);
            if hi <= lo || n < 2 {
                return at(t);
            }
            // Trapezoid over a, ts[lo..hi], b.
            let mut pts: Vec<(f64, Vector3<f64>)> = Vec::with_capacity(hi - lo + 2);
            pts.push((a.max(ts[0]), at(a)));
            for k in lo..hi {
                pts.push((ts[k], x[k]));
            }
            pts.push((b.min(ts[n - 1]), at(b)));
            let mut sum = Vector3::zeros();
            let mut w = 0.0;
            for k in 1..pts.len() {
                let dt = pts[k].0 - pts[k - 1].0;
                if dt > 0.0 {
                    sum += (pts[k].1 + pts[k - 1].1) * (0.5 * dt);
                    w += dt;
                }
            }
            if w > 0.0 {
                sum / w
            } else {
                at(t)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resampling_a_ramp_keeps_it_and_a_constant_stays_constant() {
        let ts: Vec<f64> = (0..601).map(|i| i as f64 / 600.0).collect();
        let x: Vec<Vector3<f64>> = ts.iter().map(|&t| Vector3::new(t, 2.0, 0.0)).collect();
        let times: Vec<f64> = (0..61).map(|i| i as f64 / 60.0).collect();
        let y = resample(&ts, &x, &times, 0.5 / 60.0);
        for (t, v) in times.iter().zip(&y).skip(1).take(58) {
            assert!((v.x - t).abs() < 1e-12, "{t}: {}", v.x);
            assert!((v.y - 2.0).abs() < 1e-12);
        }
    }
}
