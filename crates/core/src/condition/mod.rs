//! Signal conditioning: gaps, gap filling, zero-lag low-pass filtering, derivatives.
//!
//! Real recordings have occluded markers and noise. This stage says where each marker is
//! missing ([`gaps`], [`gap_report`]), fills short interior gaps by cubic spline
//! ([`fill_gaps`]; never at the ends of the trial, never beyond a maximum length, every filled
//! sample reported), low-pass filters each run of valid samples with a zero-lag Butterworth
//! filter ([`Butterworth`], [`lowpass_markers`]; never across a gap), and differentiates
//! ([`velocity`], [`acceleration`]). [`condition`] does fill then filter on a whole
//! [`Trial`](linkfit_data::Trial) and returns a [`ConditionReport`].
//!
//! Positions are in metres, rates and cut-offs in Hz, frames are 0-based indices of the trial.
//!
//! ```
//! use linkfit_core::condition::{condition, ConditionOptions};
//! use linkfit_data::{Markers, Trial};
//! use nalgebra::Vector3;
//!
//! let n = 200;
//! let samples = (0..n).map(|f| {
//!     let t = f as f64 / 100.0;
//!     // a marker moving at 1 Hz, occluded over frames 50..54
//!     (!(50..54).contains(&f)).then(|| Vector3::new((6.28 * t).sin(), 0.0, 1.0))
//! });
//! let mut trial = Trial::from_markers(Markers::from_samples(vec!["M".into()], n, samples).unwrap(), 100.0);
//! let opts = ConditionOptions {
//!     fill_gaps_max_frames: Some(10),
//!     lowpass_hz: Some(6.0),
//!     ..Default::default()
//! };
//! let report = condition(&mut trial, &opts).unwrap();
//! assert_eq!(report.filled_samples, 4);
//! assert_eq!(trial.markers.valid_frames(0), n);
//! ```

mod butterworth;
mod derivative;
mod error;
mod fill;
mod gaps;
mod pipeline;

pub use butterworth::{
    lowpass_marker, lowpass_markers, Biquad, Butterworth, Cutoff, FilterRuns, MAX_ORDER,
    MIN_CUTOFF_RATIO,
};
pub use derivative::{acceleration, marker_acceleration, marker_velocity, velocity, Ends};
pub use error::ConditionError;
pub use fill::{
    fill_gaps, fill_marker_gaps, filled_samples, CubicSpline, FillOutcome, GapFill,
    MIN_CONTEXT_SAMPLES,
};
pub use gaps::{gap_report, gaps, valid_runs, FrameRange, Gap, GapKind, GapReport, MarkerGaps};
pub use pipeline::{
    condition, ConditionOptions, ConditionReport, FilterSummary, GapStatus, MarkerCondition,
};
