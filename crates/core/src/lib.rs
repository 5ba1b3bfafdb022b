//! # linkfit-core — the estimation core
//!
//! The third layer of linkfit: everything that computes, and nothing that reads or writes a
//! file. [`condition`] fills gaps and filters a [`Trial`](linkfit_data::Trial); [`estimate`]
//! carries out the paper's method (Step 1 tentative frames, Step 2 joint vectors, the connected
//! chain, v-markers, Step 3 anatomical frames and joint angles); [`solver`] fits the whole chain
//! to all markers at once, frame by frame (the global solver); [`skin`] measures how marker
//! slip moves the posture; [`dynamics`] computes joint forces, moments and powers from the
//! fitted chain and the ground reactions; [`simulate`] makes trials with known answers. [`Fitted`] bundles a
//! fitted trial for the products layer.

pub mod condition;
pub mod cycles;
pub mod dynamics;
pub mod estimate;
mod fitted;
pub mod simulate;
pub mod skin;
pub mod solver;
pub mod subject;

pub use fitted::{ComparedFit, Fitted};
