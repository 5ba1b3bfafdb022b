//! Options of a fit ([`super::fit()`]): the Step-1 method, the thresholds of Step 2's and the
//! model check's warnings, v-markers, parallelism.

use super::triad_check::FRAGILE_TRIAD_M;
use linkfit_data::model::FrameChoice;

/// Options of [`fit`](super::fit()).
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Override the model's frame method for every segment.
    pub frames: Option<FrameChoice>,
    /// A direction of a joint centre is weakly determined when a perturbation as large as the
    /// observed Eq.-3 residual could shift the centre along it by more than this (m); the
    /// model's prior then fixes it (see [`super::joints::solve_joint`]). Default 0.05 m.
    pub undetermined_bound_m: f64,
    /// Warn when a joint vector is longer than this (m): no segment's markers sit half a metre
    /// from its joints. Default 0.5 m.
    pub far_centre_m: f64,
    /// Warn about a triad whose mean triangle has its incenter this close to its centroid, or
    /// its smallest altitude this small (m). Default [`FRAGILE_TRIAD_M`].
    pub fragile_triad_m: f64,
    /// Compute v-markers (an extra pass over the trial). Default true.
    pub vmarkers: bool,
    /// Use rayon across segments and joints. Default true.
    pub parallel: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            frames: None,
            undetermined_bound_m: 0.05,
            far_centre_m: 0.5,
            fragile_triad_m: FRAGILE_TRIAD_M,
            vmarkers: true,
            parallel: true,
        }
    }
}
