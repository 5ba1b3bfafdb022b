//! The estimation core: the paper's posture estimation (Steps 1–2) and its validation.
//!
//! - [`frames`]: Step 1, the tentative frame of every segment in every frame (the paper's
//!   triad, or a least-squares cluster fit);
//! - [`joints`]: Step 2, the constant joint vectors `r_un`, `r_ln` of Eq. 3 by SVD, with
//!   diagnostics and the handling of undetermined directions;
//! - [`chain`]: the connected chain of Eq. 4–6 (link poses, segment lengths, joint centres);
//! - [`anatomy`]: Step 3, anatomical frames and the [`Kinematics`] over them;
//! - [`angles`]: joint angles of anatomical frames, clinical names and signs;
//! - [`calibration`]: static calibration of landmarks (CAST) and their reconstruction;
//! - [`regression`]: Bell and Harrington hip-centre regressions;
//! - [`vmarkers`]: validation by virtual markers (Eq. 8);
//! - [`triad_check`]: how well-conditioned each triad is on a trial's markers;
//! - [`rotation`]: the nearest rotation (every least-squares rotation: cluster fits, constant
//!   rotations between posture series);
//! - [`euler`]: Euler angles of postures (x-y-z, z-x-y);
//! - [`fit`](mod@fit): the pipeline, [`fit()`].
//!
//! Everything here is plain functions of plain data: no I/O, no file formats. Positions are in
//! metres in the global (lab) frame unless a doc comment says otherwise.

pub mod anatomy;
pub mod angles;
pub mod calibration;
pub mod chain;
pub mod euler;
pub mod fit;
pub mod frames;
pub mod joints;
pub mod regression;
pub mod rotation;
pub mod triad_check;
pub mod vmarkers;

pub use anatomy::{
    anatomical_kinematics, AnatomicalSegment, AnatomyError, AnatomyOptions, FrameKind, Kinematics,
    RegressionReport,
};
pub use angles::JointAngles;
pub use calibration::{
    calibrate, CalibrationError, CalibrationOptions, Reconstruction, StaticCalibration,
};
pub use euler::{EulerAngles, Sequence};
pub use fit::{fit, Fit, FitError, FitOptions, JointFit, MissingRun, SegmentFit, Warning};
pub use frames::{MissingReason, Pose, SegmentFrames};
pub use joints::JointSolution;
pub use linkfit_data::model::FrameChoice;
pub use triad_check::{triad_conditions, TriadCondition};
pub use vmarkers::{ErrorStats, VMarker};
