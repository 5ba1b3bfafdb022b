//! The skin-motion analysis ([`linkfit_core::skin`]) as files: the CSV time series and JSON
//! summary ([`output`]) and the Fig. 4 grid as SVG ([`svg`]).

pub mod output;
pub mod svg;
