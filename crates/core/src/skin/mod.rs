//! Skin-motion sensitivity (the paper's Section III-B and Fig. 4) and marker-placement ranking.
//!
//! Markers sit on skin, and skin slides over bone. The paper asks how much the estimated
//! posture of a segment moves when one of the markers that make its frame slides: displace one
//! marker by `a sin(2π f t)` along the x, y or z axis of the segment's local frame, recompute
//! the segment's posture from the displaced markers exactly as the pipeline does (Step 1 triad
//! or cluster fit, then the constant rotation to the local frame taken from the undisplaced
//! trial), and compare it with the undisplaced posture as differences of the x-y-z Euler angles
//! `(phi_e, theta_e, psi_e)`. One marker × one axis is one cell of the paper's Fig. 4.
//!
//! - [`frame`]: what is displaced and what is compared: a segment's frame definition over the
//!   trial's markers ([`FrameDef`]) and the segment's local frame ([`LocalFrame`], the
//!   anatomical frame when the model defines one, the tentative frame otherwise);
//! - [`sensitivity`]: the analysis itself ([`analyse`]): the time series of every cell, their
//!   maxima, and the linearised sensitivity (degrees per centimetre of slip);
//! - [`ranking`]: which marker and which direction of slip a segment's posture is most
//!   sensitive to, and which choice of markers (every valid triad, the cluster fit) is least
//!   sensitive ([`rank_segment`], [`rank_model`]);
//! - [`analyse_fitted`]: the analysis of a fitted trial of the pipeline, in the frames the fit
//!   used (what `linkfit skin` and `linkfit fit --report --skin` run);
//!
//! Writing the analysis as files (the CSV time series, the JSON summary, the Fig. 4 grid as
//! SVG) is the products layer's (`linkfit_products::skin`).
//!
//! Everything is a plain function of a [`Trial`](linkfit_data::Trial) whose labels are the model's
//! names: no I/O. Positions in metres (global frame), angles in radians inside, degrees in the
//! results, as their names say.
//!
//! ```
//! use linkfit_core::simulate::{simulate, SimOptions};
//! use linkfit_core::skin::{analyse, FrameDef, LocalFrame, SkinOptions};
//! let sim = simulate(&SimOptions { frames: 300, ..SimOptions::default() }).unwrap();
//! let model = linkfit_data::model::builtin::paper_right_leg();
//! let thigh = model.segment_index("thigh").unwrap();
//! let def = FrameDef::of_segment(&sim.trial, &model, thigh, None).unwrap();
//! let skin = analyse(&sim.trial, "thigh", &def, &LocalFrame::tentative(), &SkinOptions::default())
//!     .unwrap();
//! assert_eq!(skin.cells.len(), 9); // GT, LE, ME × x, y, z
//! ```

mod error;
mod fitted;
pub mod frame;
pub mod ranking;
pub mod sensitivity;

pub use error::SkinError;
pub use fitted::analyse_fitted;
pub use frame::{
    constant_rotation, local_frame_for, local_frames, FrameDef, LocalFrame, LocalFrameKind,
};
pub use ranking::{
    rank_model, rank_segment, CandidateScore, CellScore, Excluded, RankOptions, SegmentRanking,
};
pub use sensitivity::{
    analyse, default_frequency_hz, linearised_sensitivity, Angles, Axis, Measure, SkinAnalysis,
    SkinCell, SkinOptions,
};
