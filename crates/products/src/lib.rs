//! # linkfit-products — what a fit produces
//!
//! The fourth layer of linkfit: the output folder's tables and summary ([`output`]), the files
//! other tools open ([`export`]: OpenSim `.mot`, C3D with the fit added, BVH), the self-contained
//! HTML report and its plots ([`report`]), the skin-motion analysis as files ([`skin`]) and the
//! description of a trial file ([`inspect`]). Everything here takes the estimation core's results
//! and turns them into bytes; nothing here estimates.

pub mod export;
pub mod inspect;
pub mod output;
pub mod report;
pub mod skin;
