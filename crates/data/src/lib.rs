//! # linkfit-data — the plain data types
//!
//! The first layer of linkfit: the types every other layer speaks, and nothing else. A
//! [`Trial`] is what every reader returns and every stage takes (marker trajectories in metres
//! with explicit missing samples, analog channels, force platforms, events). A [`Model`] is the
//! multi-rigid-link model (segments in a tree, their markers and tentative-frame methods, the
//! joints, anatomical frames), loaded from TOML or a built-in, with its structural checks. A
//! [`FitRequest`] records what decides a fit of one trial.
//!
//! This crate does no I/O except reading model and label-map files (and subject files, [`subject`]), and knows no trial format.

pub mod loads;
pub mod model;
pub mod request;
pub mod subject;
pub mod suggest;
pub mod trial;

pub use model::Model;
pub use request::{
    AngleSequence, DynamicsRequest, EventChoice, FitRequest, InputFile, MarkerSource, MomentFrame,
    PlateAssignment, SolverChoice,
};
pub use subject::Subject;
pub use trial::{Markers, Trial};
