//! Why a fit failed: each error names the trial's source and what is wrong with the trial or
//! the model, and what it needs.

/// Why a fit failed: each names the trial's source and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The trial has no frames.
    #[error("{source_name}: the trial has no frames")]
    EmptyTrial {
        /// The trial's source.
        source_name: String,
    },
    /// Model markers are not among the trial's labels: the file names them otherwise (a label
    /// map renames them) or lacks them.
    #[error("{source_name}: model {model} needs markers absent from the trial: {}; if the file names them otherwise, rename its labels to the model's with a label map", markers.join(", "))]
    MarkersAbsent {
        /// The trial's source.
        source_name: String,
        /// The model's name.
        model: String,
        /// The absent markers (model names).
        markers: Vec<String>,
    },
    /// The model's structure cannot be fitted (it should have been caught when loading).
    #[error("{source_name}: model {model}: {msg}")]
    InvalidModel {
        /// The trial's source.
        source_name: String,
        /// The model's name.
        model: String,
        /// What is wrong.
        msg: String,
    },
    /// A segment has no tentative frame in any frame.
    #[error(
        "{source_name}: segment {segment} has no frame in any of the {frames} frames ({reason})"
    )]
    SegmentNeverEstimated {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// Frames in the trial.
        frames: usize,
        /// The most frequent reason.
        reason: String,
    },
    /// No frame has both segments of a joint.
    #[error("{source_name}: joint {joint}: segments {parent} and {child} never have frames at the same time")]
    NoCommonFrames {
        /// The trial's source.
        source_name: String,
        /// The joint.
        joint: String,
        /// Its parent segment.
        parent: String,
        /// Its child segment.
        child: String,
    },
}
