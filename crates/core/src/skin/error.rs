//! Why a skin-motion analysis could not run: each error names the trial, segment or marker.

use crate::estimate::{AnatomyError, FitError};

/// Why a skin-motion analysis or ranking failed.
#[derive(Debug, thiserror::Error)]
pub enum SkinError {
    /// The model has no segment of that name.
    #[error("model {model} has no segment {segment:?} (its segments: {}){}", known.join(", "), linkfit_data::suggest::did_you_mean(segment, known.iter().map(String::as_str)))]
    UnknownSegment {
        /// The model.
        model: String,
        /// The name asked for.
        segment: String,
        /// The model's segments.
        known: Vec<String>,
    },
    /// A marker asked for is not one of the segment's.
    #[error("marker {marker:?} is not on segment {segment} (its markers: {})", markers.join(", "))]
    MarkerNotOnSegment {
        /// The segment.
        segment: String,
        /// The marker asked for.
        marker: String,
        /// The segment's markers.
        markers: Vec<String>,
    },
    /// A marker is given twice.
    #[error("segment {segment}: marker {marker} is given twice")]
    DuplicateMarker {
        /// The segment.
        segment: String,
        /// The marker.
        marker: String,
    },
    /// Fewer than three markers cannot make a frame.
    #[error("segment {segment}: a frame needs 3 or more markers, got {} ({})", given.len(), given.join(", "))]
    TooFewMarkers {
        /// The segment.
        segment: String,
        /// The markers given.
        given: Vec<String>,
    },
    /// A marker of the frame is not among the trial's labels.
    #[error("{source_name}: segment {segment}: marker {marker} is not in the trial; if the file names it otherwise, rename its labels to the model's with a label map")]
    MarkerAbsent {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// The marker (model name).
        marker: String,
    },
    /// The segment has no frame in any frame of the trial.
    #[error("{source_name}: segment {segment} has no frame in any frame of the trial ({reason})")]
    NoFrame {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// Why.
        reason: String,
    },
    /// The amplitude is negative, not finite, or above [`super::sensitivity::MAX_AMPLITUDE_M`].
    #[error("the slip amplitude must be from 0 to 50 mm (skin over the thigh slips by up to about 30 mm), not {} mm", .0 * 1e3)]
    BadAmplitude(f64),
    /// The frequency is not positive, or too high for the trial's point rate.
    #[error("frequency must be positive and below half the point rate ({rate_hz} Hz / 2), not {frequency_hz} Hz")]
    BadFrequency {
        /// The frequency asked for (Hz).
        frequency_hz: f64,
        /// The trial's point rate (Hz).
        rate_hz: f64,
    },
    /// The trial has no frames or no valid point rate.
    #[error("{source_name}: {msg}")]
    BadTrial {
        /// The trial's source.
        source_name: String,
        /// What is wrong.
        msg: String,
    },
    /// The local frame's rotation could not be computed (no frames in common with the
    /// reference, or a degenerate reference).
    #[error("segment {segment}: {msg}")]
    LocalFrame {
        /// The segment.
        segment: String,
        /// What is wrong.
        msg: String,
    },
    /// The fit the analysis builds on failed.
    #[error(transparent)]
    Fit(#[from] FitError),
    /// The anatomical frames (Step 3) the analysis builds on failed.
    #[error(transparent)]
    Anatomy(#[from] AnatomyError),
}
