//! Zero-lag Butterworth low-pass filtering of marker trajectories.
//!
//! # The filter
//! [`Butterworth::lowpass`] designs a digital Butterworth low-pass of order `n` as cascaded
//! second-order sections (biquads; one first-order section when `n` is odd) by the bilinear
//! transform with the cut-off pre-warped, `Ωc = tan(π fd / fs)`, so that one pass has exactly
//!
//! ```text
//! |H(f)|² = 1 / (1 + (tan(π f / fs) / tan(π fd / fs))^(2n))
//! ```
//!
//! It is applied forwards and then backwards ([`Butterworth::filtfilt`]): the phase cancels
//! (zero lag) and the gain is squared, so the overall gain is `1 / (1 + (Ω / Ωc)^(2n))`.
//!
//! # Which order, which cut-off
//! "A 4th-order zero-lag Butterworth" means two things in the literature: Winter's
//! 2nd-order filter run twice (4th order overall), or a 4th-order design run twice (8th order
//! overall, what SciPy's `sosfiltfilt(butter(4, fc))` does). linkfit's `order` is the order of
//! the **designed** filter, one pass; the default is 4, applied forwards and backwards, as the
//! project's issue asks, so the default output equals SciPy's
//! `sosfiltfilt(butter(4, fc, fs=fs, output='sos'), x)` (the tests check it to 1e-12).
//! The cut-off convention is an option, [`Cutoff`]:
//! - [`Cutoff::PerPass`] (default): `fd = fc`; each pass is −3 dB at `fc`, so the zero-lag
//!   result is **−6.02 dB** (gain 1/2) at `fc`, as SciPy and most software do.
//! - [`Cutoff::ZeroLag`]: the design cut-off is raised so that the zero-lag result is **−3 dB**
//!   at `fc`: `Ωc = tan(π fc / fs) / (√2 − 1)^(1/(2n))`. For `n = 2` the factor is 0.802,
//!   Winter's correction (Winter, *Biomechanics and Motor Control of Human Movement*); Winter's
//!   convention is `order: 2, cutoff: Cutoff::ZeroLag`.
//!
//! # Edges, gaps and short runs
//! As SciPy's `sosfiltfilt` (default `padtype='odd'`): each run is extended at both ends by an
//! odd reflection of `pad_len` samples (`2 x[0] − x[k]`), the default being SciPy's
//! `3 × (2 × sections + 1 − first-order sections)` (15 for order 4), and both passes start from
//! the steady-state initial conditions of SciPy's `sosfilt_zi`, scaled by the first sample
//! of the pass. Before filtering, the run's first sample is subtracted and it is added back
//! after (the filter is linear with unit DC gain, so this changes nothing mathematically): a
//! constant run then comes out bit-for-bit unchanged, and the filter works on millimetre
//! motions rather than metre offsets.
//!
//! The filter is applied to each contiguous run of valid samples on its own and never across a
//! gap: samples on one side of a gap do not depend on the other side. A run of at most
//! `pad_len` samples (SciPy refuses those) is left **unfiltered and reported**: it is a few
//! frames between gaps, the odd reflection would need more samples than it has, and
//! a short pad would let the edge handling dominate the result.
//!
//! # Why not a crate
//! `biquad` (real-time, one-pass, no filtfilt), `idsp` (fixed-point, embedded) and `sci-rs`
//! (a SciPy port with `butter_dyn` + `sosfiltfilt_dyn`, but with ndarray, rustfft and more
//! behind it, for f64 slices without gap handling) were considered. The part that matters here,
//! filtering each run between gaps with SciPy's edge semantics over three coordinates at once,
//! is about the size of the design code itself, so linkfit has its own, checked against SciPy.

use super::error::ConditionError;
use super::gaps::{columns, present, runs_of, write_columns, FrameRange};
use linkfit_data::trial::Markers;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Largest filter order accepted.
pub const MAX_ORDER: usize = 20;

/// Smallest cut-off accepted, as a fraction of the sample rate: 1e-5 (0.001 Hz at 100 Hz).
/// Below it the sections' coefficients lose the digits that set the gain (at 1e-5 the gain at
/// the cut-off is still right to 1e-7; at 1e-8 to 3 %; at 1e-9 the design underflows).
pub const MIN_CUTOFF_RATIO: f64 = 1e-5;

/// How the cut-off frequency given by the user relates to the designed filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cutoff {
    /// Each pass is −3 dB at the cut-off; the forward-backward result is −6.02 dB there.
    #[default]
    PerPass,
    /// The design cut-off is corrected so that the forward-backward result is −3 dB at the
    /// cut-off (Winter's 0.802 factor for order 2, generalised to order n).
    ZeroLag,
}

/// One second-order section, `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`,
/// in SciPy's `sos` row layout `[b0, b1, b2, 1, a1, a2]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    /// Numerator `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator `[a1, a2]` (`a0 = 1`).
    pub a: [f64; 2],
}

impl Biquad {
    /// Steady-state gain at 0 Hz.
    fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1])
    }

    /// The transposed-direct-form-II state after a unit step has settled (SciPy's
    /// `lfilter_zi`).
    fn step_state(&self) -> [f64; 2] {
        let g = self.dc_gain();
        let z2 = self.b[2] - self.a[1] * g;
        [self.b[1] - self.a[0] * g + z2, z2]
    }
}

/// A digital Butterworth low-pass filter as cascaded biquads (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Butterworth {
    order: usize,
    cutoff_hz: f64,
    design_cutoff_hz: f64,
    rate_hz: f64,
    convention: Cutoff,
    sections: Vec<Biquad>,
    /// Steady-state initial conditions per section for a unit input (SciPy's `sosfilt_zi`).
    zi: Vec<[f64; 2]>,
}

impl Butterworth {
    /// Designs an order-`order` low-pass at `cutoff_hz` for samples at `rate_hz`, with the
    /// cut-off meaning `convention`. Errors: a rate or cut-off that is not positive and finite,
    /// a cut-off below [`MIN_CUTOFF_RATIO`] × `rate_hz` or at or above `rate_hz / 2`, an order
    /// outside `1..=MAX_ORDER`.
    pub fn lowpass(
        order: usize,
        cutoff_hz: f64,
        rate_hz: f64,
        convention: Cutoff,
    ) -> Result<Butterworth, ConditionError> {
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(ConditionError::InvalidRate { rate_hz });
        }
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
            return Err(ConditionError::InvalidCutoff { cutoff_hz });
        }
        if cutoff_hz < MIN_CUTOFF_RATIO * rate_hz {
            return Err(ConditionError::CutoffTooLow {
                cutoff_hz,
                min_hz: MIN_CUTOFF_RATIO * rate_hz,
                rate_hz,
            });
        }
        let nyquist_hz = rate_hz / 2.0;
        if cutoff_hz >= nyquist_hz {
            return Err(ConditionError::CutoffAboveNyquist {
                cutoff_hz,
                nyquist_hz,
                rate_hz,
            });
        }
        if order == 0 || order > MAX_ORDER {
            return Err(ConditionError::InvalidOrder {
                order,
                max: MAX_ORDER,
            });
        }
        let pi = std::f64::consts::PI;
        let mut wc = (pi * cutoff_hz / rate_hz).tan();
        if convention == Cutoff::ZeroLag {
            wc /= (std::f64::consts::SQRT_2 - 1.0).powf(1.0 / (2 * order) as f64);
        }
        let design_cutoff_hz = rate_hz / pi * wc.atan();
        // Analog prototype poles -sin θ + i cos θ, θ = π (2k + 1) / (2n); the upper half-plane
        // ones (k < n/2) stand for their conjugate pairs, k = (n - 1)/2 is the real pole -1.
        let mut sections: Vec<(f64, Biquad)> = Vec::with_capacity(order.div_ceil(2));
        for k in 0..order.div_ceil(2) {
            let theta = pi * (2 * k + 1) as f64 / (2 * order) as f64;
            let (sr, si) = (-theta.sin() * wc, theta.cos() * wc);
            // Bilinear transform z = (1 + s) / (1 - s).
            let den = (1.0 - sr) * (1.0 - sr) + si * si;
            let zr = (1.0 - sr * sr - si * si) / den;
            let zi = 2.0 * si / den;
            let section = if 2 * k + 1 == order {
                let a1 = -zr;
                let g = (1.0 + a1) / 2.0;
                Biquad {
                    b: [g, g, 0.0],
                    a: [a1, 0.0],
                }
            } else {
                let a1 = -2.0 * zr;
                let a2 = zr * zr + zi * zi;
                let g = (1.0 + a1 + a2) / 4.0;
                Biquad {
                    b: [g, 2.0 * g, g],
                    a: [a1, a2],
                }
            };
            sections.push((zr * zr + zi * zi, section));
        }
        // As SciPy's zpk2sos: poles farthest from the unit circle first.
        sections.sort_by(|x, y| x.0.total_cmp(&y.0));
        let sections: Vec<Biquad> = sections.into_iter().map(|(_, s)| s).collect();
        let mut scale = 1.0;
        let zi = sections
            .iter()
            .map(|s| {
                let z = s.step_state();
                let out = [z[0] * scale, z[1] * scale];
                scale *= s.dc_gain();
                out
            })
            .collect();
        Ok(Butterworth {
            order,
            cutoff_hz,
            design_cutoff_hz,
            rate_hz,
            convention,
            sections,
            zi,
        })
    }

    /// The designed order (one pass).
    pub fn order(&self) -> usize {
        self.order
    }

    /// The cut-off asked for, Hz.
    pub fn cutoff_hz(&self) -> f64 {
        self.cutoff_hz
    }

    /// The cut-off of the designed filter (one pass is −3 dB there), Hz: equal to
    /// [`Butterworth::cutoff_hz`] with [`Cutoff::PerPass`], higher with [`Cutoff::ZeroLag`].
    pub fn design_cutoff_hz(&self) -> f64 {
        self.design_cutoff_hz
    }

    /// The sample rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        self.rate_hz
    }

    /// The cut-off convention.
    pub fn convention(&self) -> Cutoff {
        self.convention
    }

    /// The second-order sections, poles farthest from the unit circle first. Each section has
    /// unit gain at 0 Hz (SciPy puts the whole gain in the first section instead; the
    /// cascade is the same filter).
    pub fn sections(&self) -> &[Biquad] {
        &self.sections
    }

    /// SciPy's default `padlen` for this filter: `3 × (2 × sections + 1 − first-order
    /// sections)`.
    pub fn default_pad_len(&self) -> usize {
        let first_order = self.sections.iter().filter(|s| s.b[2] == 0.0).count();
        3 * (2 * self.sections.len() + 1 - first_order)
    }

    /// The magnitude of one pass's frequency response at `f_hz` (computed from the sections).
    pub fn gain(&self, f_hz: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f_hz / self.rate_hz;
        let (c1, s1) = (w.cos(), -w.sin());
        let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
        self.sections
            .iter()
            .map(|s| {
                let nr = s.b[0] + s.b[1] * c1 + s.b[2] * c2;
                let ni = s.b[1] * s1 + s.b[2] * s2;
                let dr = 1.0 + s.a[0] * c1 + s.a[1] * c2;
                let di = s.a[0] * s1 + s.a[1] * s2;
                ((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt()
            })
            .product()
    }

    /// The magnitude of the forward-backward response at `f_hz`: `gain(f_hz)²`.
    pub fn zero_lag_gain(&self, f_hz: f64) -> f64 {
        self.gain(f_hz).powi(2)
    }

    /// Filters `x` forwards and backwards in place, with `pad_len` samples of odd reflection at
    /// each end (see the module documentation). Returns `false`, leaving `x` untouched, when
    /// `x.len() <= pad_len` or `x` is empty (too short to filter), or when a filtered value
    /// would not be finite.
    #[must_use]
    pub fn filtfilt(&self, x: &mut [f64], pad_len: usize) -> bool {
        let mut lanes: Vec<[f64; 1]> = x.iter().map(|&v| [v]).collect();
        let mut scratch = Vec::new();
        if !self.filtfilt_lanes(&mut lanes, pad_len, &mut scratch) {
            return false;
        }
        for (v, l) in x.iter_mut().zip(lanes) {
            *v = l[0];
        }
        true
    }

    /// Forward-backward filtering of `L` signals at once; `scratch` is reused between calls.
    fn filtfilt_lanes<const L: usize>(
        &self,
        x: &mut [[f64; L]],
        pad_len: usize,
        scratch: &mut Vec<[f64; L]>,
    ) -> bool {
        let n = x.len();
        if n == 0 || n <= pad_len {
            return false;
        }
        let offset = x[0];
        let sub = |v: [f64; L]| -> [f64; L] { std::array::from_fn(|c| v[c] - offset[c]) };
        scratch.clear();
        scratch.reserve(n + 2 * pad_len);
        let first = sub(x[0]);
        let last = sub(x[n - 1]);
        for j in 0..pad_len {
            let v = sub(x[pad_len - j]);
            scratch.push(std::array::from_fn(|c| 2.0 * first[c] - v[c]));
        }
        scratch.extend(x.iter().map(|&v| sub(v)));
        for j in 0..pad_len {
            let v = sub(x[n - 2 - j]);
            scratch.push(std::array::from_fn(|c| 2.0 * last[c] - v[c]));
        }
        self.pass(scratch.iter_mut());
        self.pass(scratch.iter_mut().rev());
        let out = &scratch[pad_len..pad_len + n];
        if !out
            .iter()
            .all(|s| (0..L).all(|c| (s[c] + offset[c]).is_finite()))
        {
            return false;
        }
        for (dst, src) in x.iter_mut().zip(out) {
            *dst = std::array::from_fn(|c| src[c] + offset[c]);
        }
        true
    }

    /// One pass of the cascade over `samples` in the order given, in place, from the steady
    /// state of the first sample.
    fn pass<'a, const L: usize>(&self, samples: impl Iterator<Item = &'a mut [f64; L]>) {
        let mut samples = samples.peekable();
        let Some(x0) = samples.peek().map(|v| **v) else {
            return;
        };
        let mut state: Vec<[[f64; 2]; L]> = self
            .zi
            .iter()
            .map(|z| std::array::from_fn(|c| [z[0] * x0[c], z[1] * x0[c]]))
            .collect();
        for v in samples {
            for (s, st) in self.sections.iter().zip(state.iter_mut()) {
                for c in 0..L {
                    let xin = v[c];
                    let y = s.b[0] * xin + st[c][0];
                    st[c][0] = s.b[1] * xin - s.a[0] * y + st[c][1];
                    st[c][1] = s.b[2] * xin - s.a[1] * y;
                    v[c] = y;
                }
            }
        }
    }
}

/// Which runs of one marker were filtered and which were too short.
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize)]
pub struct FilterRuns {
    /// Runs of valid samples that were filtered.
    pub filtered: Vec<FrameRange>,
    /// Runs left unfiltered: at most `pad_len` samples long (or, for absurd inputs near the
    /// largest f64, whose filtered values would overflow).
    pub too_short: Vec<FrameRange>,
}

/// Low-pass filters every run of valid samples of `marker` on its own (never across a gap),
/// with `pad_len` samples of odd reflection (`None`: [`Butterworth::default_pad_len`]).
/// Positions in metres; `marker` out of range does nothing.
pub fn lowpass_marker(
    markers: &mut Markers,
    marker: usize,
    filter: &Butterworth,
    pad_len: Option<usize>,
) -> FilterRuns {
    if marker >= markers.n_markers() {
        return FilterRuns::default();
    }
    let mut col: Vec<[f64; 3]> = markers
        .trajectory(marker)
        .map(|p| p.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z]))
        .collect();
    let runs = filter_column(&mut col, filter, pad_len);
    for r in &runs.filtered {
        for (f, p) in col.iter().enumerate().take(r.end).skip(r.start) {
            markers.set(f, marker, Some(Vector3::from(*p)));
        }
    }
    runs
}

/// Low-pass filters every marker, as [`lowpass_marker`] (in parallel over markers); one entry
/// per marker.
pub fn lowpass_markers(
    markers: &mut Markers,
    filter: &Butterworth,
    pad_len: Option<usize>,
) -> Vec<FilterRuns> {
    let mut cols = columns(markers);
    let runs = cols
        .par_iter_mut()
        .map(|col| filter_column(col, filter, pad_len))
        .collect();
    write_columns(markers, &cols);
    runs
}

/// Filters each run of valid samples of one column (NaN = missing) in place.
pub(crate) fn filter_column(
    col: &mut [[f64; 3]],
    filter: &Butterworth,
    pad_len: Option<usize>,
) -> FilterRuns {
    let mut out = FilterRuns::default();
    let pad = pad_len.unwrap_or_else(|| filter.default_pad_len());
    let mut scratch = Vec::new();
    for run in runs_of(col.len(), |f| present(&col[f])) {
        if filter.filtfilt_lanes(&mut col[run.start..run.end], pad, &mut scratch) {
            out.filtered.push(run);
        } else {
            out.too_short.push(run);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lowest_cut_off_still_has_its_gain() {
        for order in [2, 4, 8] {
            let fc = MIN_CUTOFF_RATIO * 100.0;
            let f = Butterworth::lowpass(order, fc, 100.0, Cutoff::PerPass).unwrap();
            assert!(
                (f.zero_lag_gain(fc) - 0.5).abs() < 1e-7,
                "{}",
                f.zero_lag_gain(fc)
            );
            assert!((f.gain(0.0) - 1.0).abs() < 1e-12);
        }
        assert_eq!(
            Butterworth::lowpass(4, 1e-300, 100.0, Cutoff::PerPass),
            Err(ConditionError::CutoffTooLow {
                cutoff_hz: 1e-300,
                min_hz: MIN_CUTOFF_RATIO * 100.0,
                rate_hz: 100.0
            })
        );
    }

    #[test]
    fn nyquist_and_bad_values_are_typed_errors() {
        assert_eq!(
            Butterworth::lowpass(4, 50.0, 100.0, Cutoff::PerPass),
            Err(ConditionError::CutoffAboveNyquist {
                cutoff_hz: 50.0,
                nyquist_hz: 50.0,
                rate_hz: 100.0
            })
        );
        assert!(matches!(
            Butterworth::lowpass(4, f64::NAN, 100.0, Cutoff::PerPass),
            Err(ConditionError::InvalidCutoff { .. })
        ));
        assert!(matches!(
            Butterworth::lowpass(4, 6.0, 0.0, Cutoff::PerPass),
            Err(ConditionError::InvalidRate { .. })
        ));
        assert_eq!(
            Butterworth::lowpass(0, 6.0, 100.0, Cutoff::PerPass),
            Err(ConditionError::InvalidOrder {
                order: 0,
                max: MAX_ORDER
            })
        );
        let msg = Butterworth::lowpass(4, 60.0, 100.0, Cutoff::PerPass)
            .unwrap_err()
            .to_string();
        assert!(msg.contains("60 Hz") && msg.contains("50 Hz"), "{msg}");
    }

    #[test]
    fn gain_is_the_butterworth_magnitude() {
        for order in 1..=6 {
            let f = Butterworth::lowpass(order, 6.0, 100.0, Cutoff::PerPass).unwrap();
            assert!((f.gain(0.0) - 1.0).abs() < 1e-13);
            assert!((f.gain(6.0) - 0.5f64.sqrt()).abs() < 1e-12);
            for fr in [1.0, 3.0, 9.0, 20.0, 45.0] {
                let r = (std::f64::consts::PI * fr / 100.0).tan()
                    / (std::f64::consts::PI * 6.0 / 100.0).tan();
                let analytic = (1.0 / (1.0 + r.powi(2 * order as i32))).sqrt();
                assert!((f.gain(fr) - analytic).abs() < 1e-12 * analytic.max(1e-3));
            }
        }
    }

    #[test]
    fn too_short_runs_are_refused() {
        let f = Butterworth::lowpass(4, 6.0, 100.0, Cutoff::PerPass).unwrap();
        let mut x = vec![1.0; 15];
        assert!(!f.filtfilt(&mut x, 15));
        assert!(!f.filtfilt(&mut [], 0));
        let mut y = vec![1.0, 2.0];
        assert!(f.filtfilt(&mut y, 1));
    }
}
