//! # linkfit-app — one trial end to end, and many
//!
//! The fifth layer of linkfit: [`pipeline`] reads one trial, renames its labels, calibrates,
//! conditions, fits and expresses it in anatomical frames, and writes its output folder;
//! [`batch`] does it for many trials in parallel; [`remedy`] says which option of a fit helps
//! with an error or a warning; [`visit`] calibrates a subject from the trials of a calibration
//! visit and writes its subject file. The front ends (the command line, Python) call
//! these.

pub mod batch;
pub mod conventional;
pub mod dynamics;
pub mod pipeline;
pub mod remedy;
pub mod visit;
