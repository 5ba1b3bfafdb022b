//! The skin-motion analysis of one segment (paper Sec. III-B, Fig. 4).
//!
//! For every marker `m` of the segment's frame and every axis `k` of its local frame, the
//! marker is displaced at time `t` by
//!
//! ```text
//! d(t) = a sin(2π f t) e_k(t),     e_k(t) = axis k of the UNdisplaced local frame at t (global),
//! ```
//!
//! the segment's posture `A'(t)` is recomputed from the displaced markers (Step 1, then the
//! constant rotation `R` to the local frame, computed once from the undisplaced trial), and
//! compared with the undisplaced posture `Ã(t)`: the error is
//! `(phi_e, theta_e, psi_e) = angles(A') - angles(Ã)`, the differences of the x-y-z Euler angles
//! of the postures in the global frame, wrapped to (-180°, 180°] — the paper's definition. (A
//! slip that rotates the frame about its own z changes psi alone, whatever the posture, because
//! `Rx Ry Rz(psi) Rz(δ) = Rx Ry Rz(psi + δ)`; rotations about the local x and y mix into phi and
//! theta as the segment flexes.)
//!
//! # Linearisation
//!
//! The sensitivity `J_k(t) = d angles / d s` of the angles to a slip of `s` metres along `e_k(t)`
//! is computed by central differences, `(angles(+h) - angles(-h)) / 2h` with `h` =
//! [`FD_STEP_M`] = 1 µm. Justification: the posture depends smoothly on the markers, with a
//! length scale `L` of the marker geometry (centimetres), so the truncation error is of relative
//! size `(h / L)² ≈ 1e-9`, and the rounding error `ε L / h ≈ 1e-11` (ε = 2.2e-16): both far
//! below anything reported. An analytic derivative of the incenter construction and of the SVD
//! would be longer and no more accurate. It is reported per cell as the maximum over the trial of
//! `|J_k(t)| × 1 cm` in degrees (`deg_per_cm`), and it predicts the finite-amplitude error as
//! `J_k(t) a sin(2π f t)`; the largest difference between the two over the trial
//! (`linearisation_gap_deg`) shrinks as `a²` for small `a`.
//!
//! # Frequency
//!
//! The paper does not give the frequency of its sinusoidal displacement. The default
//! ([`default_frequency_hz`]) is 1 Hz, raised so that at least three cycles fit in short trials,
//! and kept below a twentieth of the point rate so that every cycle has at least 20 samples
//! (each peak of the sine is then sampled within 1.2 % of its height). Several cycles matter:
//! the peak of the error is where a peak of the sine meets the posture most sensitive to the
//! slip, and with several peaks spread over the trial the maximum approaches `a × max |J|`.

use std::f64::consts::{PI, TAU};

use nalgebra::{Matrix3, Rotation3, Vector3};
use rayon::prelude::*;

use super::error::SkinError;
use super::frame::{FrameDef, LocalFrame, LocalFrameKind};
use crate::estimate::euler::{EulerAngles, Sequence};
use linkfit_data::trial::Trial;

/// An axis of the segment's local frame: the direction of a slip (the model's axis type).
pub use linkfit_data::model::Axis;

/// Central-difference step (m) of the linearised sensitivity: 1 µm (see the module
/// documentation).
pub const FD_STEP_M: f64 = 1e-6;

/// One centimetre, in metres: the unit slip of `deg_per_cm`.
const CM: f64 = 0.01;

/// Largest slip amplitude (m) [`analyse`] accepts: 50 mm. Skin over the thigh slips by up to
/// about 30 mm against the bone in walking (Leardini et al. 2005's review); a slip of
/// decimetres describes no skin, and its linearised sensitivity would mean nothing.
pub const MAX_AMPLITUDE_M: f64 = 0.05;

/// Options of [`analyse`].
#[derive(Debug, Clone, PartialEq)]
pub struct SkinOptions {
    /// Amplitude `a` of the displacement (m). Default 0.01 m (the paper's 1 cm).
    pub amplitude_m: f64,
    /// Frequency `f` of the displacement (Hz); `None`: [`default_frequency_hz`] of the trial.
    pub frequency_hz: Option<f64>,
    /// Central-difference step of the linearisation (m). Default [`FD_STEP_M`].
    pub fd_step_m: f64,
    /// Compute the cells in parallel (rayon). Default true.
    pub parallel: bool,
}

impl Default for SkinOptions {
    fn default() -> Self {
        SkinOptions {
            amplitude_m: 0.01,
            frequency_hz: None,
            fd_step_m: FD_STEP_M,
            parallel: true,
        }
    }
}

/// The default displacement frequency (Hz) of a trial of `n_frames` at `rate_hz`: 1 Hz, or
/// 3 cycles over the trial's duration when that is higher, at most `rate_hz / 20`.
pub fn default_frequency_hz(n_frames: usize, rate_hz: f64) -> f64 {
    let duration = n_frames as f64 / rate_hz;
    let f = if duration.is_finite() && duration > 0.0 {
        (3.0 / duration).max(1.0)
    } else {
        1.0
    };
    if rate_hz.is_finite() && rate_hz > 0.0 {
        f.min(rate_hz / 20.0)
    } else {
        f
    }
}

/// The three x-y-z Euler-angle components `(phi, theta, psi)`, in degrees (or degrees per
/// centimetre, as the field holding them says).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Angles {
    /// About x (ab/adduction in the anatomical frame).
    pub phi: f64,
    /// About the new y (internal/external rotation).
    pub theta: f64,
    /// About the new z (flexion/extension).
    pub psi: f64,
}

impl Angles {
    /// Names of the components, in order.
    pub const NAMES: [&'static str; 3] = ["phi", "theta", "psi"];

    /// From `[phi, theta, psi]`.
    pub fn from_array(a: [f64; 3]) -> Angles {
        Angles {
            phi: a[0],
            theta: a[1],
            psi: a[2],
        }
    }

    /// `[phi, theta, psi]`.
    pub fn to_array(self) -> [f64; 3] {
        [self.phi, self.theta, self.psi]
    }

    /// The largest component: `(index, value)` (the first on ties).
    pub fn max_component(self) -> (usize, f64) {
        let a = self.to_array();
        (0..3).fold(
            (0, a[0]),
            |(k, v), i| if a[i] > v { (i, a[i]) } else { (k, v) },
        )
    }
}

/// One cell of Fig. 4: one marker displaced along one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct SkinCell {
    /// The displaced marker (model name).
    pub marker: String,
    /// The local axis it is displaced along.
    pub axis: Axis,
    /// Per frame of the trial: `(phi_e, theta_e, psi_e)` in degrees; `None` where the
    /// undisplaced posture is missing, the marker is missing, or the displaced markers make no
    /// frame.
    pub errors_deg: Vec<Option<[f64; 3]>>,
    /// Per frame: the linearised sensitivity `J_k(t) × 1 cm` (degrees per centimetre, signed).
    pub sensitivity_deg_per_cm: Vec<Option<[f64; 3]>>,
    /// Maximum over the trial of `|errors_deg|`, per component (degrees).
    pub max_abs_deg: Angles,
    /// Maximum over the trial of `|sensitivity_deg_per_cm|`, per component (degrees per cm).
    pub deg_per_cm: Angles,
    /// Maximum over the trial of `|errors_deg - J_k(t) a sin(2π f t)|`, per component
    /// (degrees): how far the finite-amplitude result is from the linearised prediction.
    pub linearisation_gap_deg: Angles,
    /// Frames where the undisplaced posture exists but the displaced markers make no frame.
    pub displaced_undefined: usize,
}

/// The skin-motion analysis of one segment: one [`SkinCell`] per marker × axis, marker-major.
#[derive(Debug, Clone, PartialEq)]
pub struct SkinAnalysis {
    /// The segment.
    pub segment: String,
    /// The frame whose markers are displaced (`triad(GT, LE, ME)`).
    pub frame: String,
    /// `triad` or `cluster`.
    pub method: &'static str,
    /// The local frame of the displacement axes and of the compared postures.
    pub local_frame: LocalFrameKind,
    /// Amplitude `a` (m).
    pub amplitude_m: f64,
    /// Frequency `f` (Hz).
    pub frequency_hz: f64,
    /// Central-difference step (m).
    pub fd_step_m: f64,
    /// The displaced markers, in row order.
    pub markers: Vec<String>,
    /// Time (s) of every frame of the trial from its start.
    pub time_s: Vec<f64>,
    /// The number the trial's file gives its first frame (`Trial::first_frame`).
    pub first_frame: u32,
    /// Frames without an undisplaced posture.
    pub posture_missing: usize,
    /// Frames whose undisplaced posture is within 1° of the Euler singularity (|theta| > 89°),
    /// where phi and psi are ill-conditioned.
    pub near_singular_frames: usize,
    /// The cells: for every marker (in [`SkinAnalysis::markers`] order), axes x, y, z.
    pub cells: Vec<SkinCell>,
}

impl SkinAnalysis {
    /// The cell of `marker` along `axis`.
    pub fn cell(&self, marker: &str, axis: Axis) -> Option<&SkinCell> {
        self.cells
            .iter()
            .find(|c| c.marker == marker && c.axis == axis)
    }

    /// The cell with the largest linearised sensitivity over its components: `(cell, component
    /// index, deg/cm)`.
    pub fn most_sensitive(&self) -> Option<(&SkinCell, usize, f64)> {
        self.cells
            .iter()
            .map(|c| {
                let (k, v) = c.deg_per_cm.max_component();
                (c, k, v)
            })
            .fold(None, |best, x| match best {
                Some(b) if b.2 >= x.2 => Some(b),
                _ => Some(x),
            })
    }
}

/// The difference `b - a` of two angles (rad), wrapped to (-π, π].
#[inline]
pub fn wrapped_difference(b: f64, a: f64) -> f64 {
    let d = b - a;
    if d > -PI && d <= PI {
        return d;
    }
    let r = d.rem_euclid(TAU);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

/// The undisplaced local posture of one frame and its Euler angles.
#[derive(Clone, Copy)]
struct Base {
    local: Matrix3<f64>,
    angles: [f64; 3],
}

fn angles_of(a: &Matrix3<f64>) -> ([f64; 3], bool) {
    let e = EulerAngles::of(a, Sequence::Xyz);
    ([e.phi, e.theta, e.psi], e.near_singular)
}

/// The skin-motion analysis of `segment` (a name for the results) whose frame is `def`, in the
/// local frame `local`, over `trial` (labels = model names, positions in metres). See the
/// module documentation for the definitions. Errors: a negative or non-finite amplitude, a
/// frequency not in (0, rate/2), a trial without frames or rate, or a frame never defined.
pub fn analyse(
    trial: &Trial,
    segment: &str,
    def: &FrameDef,
    local: &LocalFrame,
    opts: &SkinOptions,
) -> Result<SkinAnalysis, SkinError> {
    let rate = trial.point_rate_hz;
    if trial.n_frames() == 0 || trial.markers.n_markers() == 0 {
        return Err(SkinError::BadTrial {
            source_name: trial.source_name(),
            msg: "the trial has no frames".into(),
        });
    }
    if !(rate.is_finite() && rate > 0.0) {
        return Err(SkinError::BadTrial {
            source_name: trial.source_name(),
            msg: format!("the point rate {rate} Hz is not a positive rate"),
        });
    }
    let a = opts.amplitude_m;
    if !(a.is_finite() && (0.0..=MAX_AMPLITUDE_M).contains(&a)) {
        return Err(SkinError::BadAmplitude(a));
    }
    let f = opts
        .frequency_hz
        .unwrap_or_else(|| default_frequency_hz(trial.n_frames(), rate));
    if !(f.is_finite() && f > 0.0 && f < rate / 2.0) {
        return Err(SkinError::BadFrequency {
            frequency_hz: f,
            rate_hz: rate,
        });
    }
    let h = if opts.fd_step_m.is_finite() && opts.fd_step_m > 0.0 {
        opts.fd_step_m
    } else {
        FD_STEP_M
    };
    let (bases, near_singular_frames) = bases(trial, def, local);
    let present = bases.iter().filter(|b| b.is_some()).count();
    if present == 0 {
        let reason = def.poses(trial).missing().next().map_or_else(
            || "no frames".into(),
            |(_, r)| r.describe(trial.markers.labels()),
        );
        return Err(SkinError::NoFrame {
            source_name: trial.source_name(),
            segment: segment.to_string(),
            reason,
        });
    }
    let time_s: Vec<f64> = (0..trial.n_frames()).map(|t| t as f64 / rate).collect();
    let jobs: Vec<(usize, Axis)> = (0..def.markers().len())
        .flat_map(|j| Axis::ALL.into_iter().map(move |k| (j, k)))
        .collect();
    let run = |&(j, k): &(usize, Axis)| {
        cell(
            trial,
            def,
            local,
            &bases,
            (j, k),
            Some((a, f, &time_s)),
            h,
            Measure::EulerDifference,
        )
    };
    let cells: Vec<SkinCell> = if opts.parallel {
        jobs.par_iter().map(run).collect()
    } else {
        jobs.iter().map(run).collect()
    };
    Ok(SkinAnalysis {
        first_frame: trial.first_frame,
        segment: segment.to_string(),
        frame: def.describe().to_string(),
        method: def.method(),
        local_frame: local.kind,
        amplitude_m: a,
        frequency_hz: f,
        fd_step_m: h,
        markers: def.marker_labels().to_vec(),
        time_s,
        posture_missing: trial.n_frames() - present,
        near_singular_frames,
        cells,
    })
}

/// How a posture error is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// Differences of the x-y-z Euler angles of the global postures, `angles(A') - angles(Ã)`
    /// (the paper's; what [`analyse`] reports).
    EulerDifference,
    /// The rotation vector of the error rotation `Ã^T A'` in the local frame: rotation about
    /// the local x, y and z axes. To first order it is the Euler difference wherever the Euler
    /// sequence is well conditioned and the posture is near `Rx(phi)`; unlike it, it is never
    /// singular and does not depend on the orientation of the lab's axes (the ranking's measure).
    LocalRotation,
}

/// The maximum over the trial of `|J_k(t)| × 1 cm` (degrees per cm) of every marker of `def`
/// along every axis, marker-major (axes x, y, z), for the error `measure`: the linearised
/// sensitivity alone, without the finite-amplitude series. Frames without an undisplaced
/// posture are skipped; all zeros when there is none.
pub fn linearised_sensitivity(
    trial: &Trial,
    def: &FrameDef,
    local: &LocalFrame,
    fd_step_m: f64,
    measure: Measure,
) -> Vec<Angles> {
    let (bases, _) = bases(trial, def, local);
    (0..def.markers().len())
        .flat_map(|j| Axis::ALL.into_iter().map(move |k| (j, k)))
        .map(|(j, k)| cell(trial, def, local, &bases, (j, k), None, fd_step_m, measure).deg_per_cm)
        .collect()
}

fn bases(trial: &Trial, def: &FrameDef, local: &LocalFrame) -> (Vec<Option<Base>>, usize) {
    let mut near = 0;
    let bases = def
        .poses(trial)
        .iter()
        .map(|p| {
            p.map(|p| {
                let l = local.posture(&p.rotation);
                let (angles, singular) = angles_of(&l);
                near += usize::from(singular);
                Base { local: l, angles }
            })
        })
        .collect();
    (bases, near)
}

/// One cell. `series = Some((a, f, times))` also computes the finite-amplitude errors.
#[allow(clippy::too_many_arguments)]
fn cell(
    trial: &Trial,
    def: &FrameDef,
    local: &LocalFrame,
    bases: &[Option<Base>],
    (j, axis): (usize, Axis),
    series: Option<(f64, f64, &[f64])>,
    h: f64,
    measure: Measure,
) -> SkinCell {
    let n = trial.markers.n_markers();
    let mi = def.markers()[j];
    let raw = trial.markers.raw_metres();
    let mut buf = vec![[0.0; 3]; n];
    let mut errors = Vec::with_capacity(if series.is_some() { bases.len() } else { 0 });
    let mut sens = Vec::with_capacity(bases.len());
    let mut max_abs = [0.0f64; 3];
    let mut max_sens = [0.0f64; 3];
    let mut gap = [0.0f64; 3];
    let mut undefined = 0;
    for (t, base) in bases.iter().enumerate() {
        let frame = &raw[t * n..(t + 1) * n];
        let (Some(base), false) = (base, frame[mi][0].is_nan()) else {
            if series.is_some() {
                errors.push(None);
            }
            sens.push(None);
            continue;
        };
        buf.copy_from_slice(frame);
        let m0 = Vector3::from(frame[mi]);
        let e_k = base.local.column(axis.index()).into_owned();
        // The local-frame angles with marker `mi` moved by `s` metres along `e_k`.
        let mut displaced = |s: f64| -> Option<[f64; 3]> {
            let p = m0 + e_k * s;
            buf[mi] = [p.x, p.y, p.z];
            let pose = def.pose(&buf).ok()?;
            let a = local.posture(&pose.rotation);
            Some(match measure {
                Measure::EulerDifference => angles_of(&a).0,
                Measure::LocalRotation => {
                    let w = Rotation3::from_matrix_unchecked(base.local.tr_mul(&a)).scaled_axis();
                    [w.x, w.y, w.z]
                }
            })
        };
        let reference = match measure {
            Measure::EulerDifference => base.angles,
            Measure::LocalRotation => [0.0; 3],
        };
        let diff = |x: [f64; 3], y: [f64; 3]| {
            [
                wrapped_difference(x[0], y[0]),
                wrapped_difference(x[1], y[1]),
                wrapped_difference(x[2], y[2]),
            ]
        };
        let jac = match (displaced(h), displaced(-h)) {
            (Some(p), Some(m)) => {
                let d = diff(p, m);
                Some(d.map(|v| (v / (2.0 * h) * CM).to_degrees()))
            }
            _ => None,
        };
        if let Some(jd) = jac {
            for c in 0..3 {
                max_sens[c] = max_sens[c].max(jd[c].abs());
            }
        }
        sens.push(jac);
        if let Some((a, f, times)) = series {
            let s = a * (TAU * f * times[t]).sin();
            match displaced(s) {
                Some(ang) => {
                    let e = diff(ang, reference).map(f64::to_degrees);
                    for c in 0..3 {
                        max_abs[c] = max_abs[c].max(e[c].abs());
                        if let Some(jd) = jac {
                            gap[c] = gap[c].max((e[c] - jd[c] * s / CM).abs());
                        }
                    }
                    errors.push(Some(e));
                }
                None => {
                    undefined += 1;
                    errors.push(None);
                }
            }
        }
    }
    SkinCell {
        marker: trial.markers.labels()[mi].clone(),
        axis,
        errors_deg: errors,
        sensitivity_deg_per_cm: sens,
        max_abs_deg: Angles::from_array(max_abs),
        deg_per_cm: Angles::from_array(max_sens),
        linearisation_gap_deg: Angles::from_array(gap),
        displaced_undefined: undefined,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_stays_in_the_half_open_interval() {
        assert_eq!(wrapped_difference(0.3, 0.1), 0.3 - 0.1);
        assert!((wrapped_difference(3.1, -3.1) - (6.2 - TAU)).abs() < 1e-12);
        assert!((wrapped_difference(-3.1, 3.1) - (TAU - 6.2)).abs() < 1e-12);
        assert_eq!(wrapped_difference(PI, 0.0), PI);
        assert!((wrapped_difference(-PI, 0.0) - PI).abs() < 1e-15);
        assert!((wrapped_difference(7.0, 0.0) - (7.0 - TAU)).abs() < 1e-12);
    }

    #[test]
    fn default_frequency_fits_three_cycles_and_samples_them() {
        assert_eq!(default_frequency_hz(1200, 300.0), 1.0);
        // Qualisys.c3d: 340 frames at 200 Hz = 1.7 s: 3 cycles.
        assert!((default_frequency_hz(340, 200.0) - 3.0 / 1.7).abs() < 1e-12);
        assert_eq!(default_frequency_hz(10, 100.0), 5.0);
        assert!(default_frequency_hz(0, 0.0).is_finite());
    }

    #[test]
    fn angles_max_component() {
        let a = Angles::from_array([0.5, 5.2, 0.1]);
        assert_eq!(a.max_component(), (1, 5.2));
        assert_eq!(a.to_array(), [0.5, 5.2, 0.1]);
    }
}
