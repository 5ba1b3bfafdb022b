//! The cycles of several trials pooled, as a clinical report pools the strides of several walks
//! of one subject: per side, every cycle of every trial, the mean and SD curve of each
//! variable over all of them, and the mean and SD of each spatio-temporal parameter.
//!
//! Variables are matched by name (the column of `angles.csv` or `dynamics.csv`); a variable
//! some trials lack is pooled over the cycles of those that have it. Angles are shifted by
//! whole turns so that every cycle starts within π of the first pooled one (a global angle such
//! as the pelvis's heading differs by a turn between walks otherwise identical). Means need one
//! cycle, SDs two, as in [`super::SideCycles`]. One trial pooled alone gives its own
//! [`super::SideCycles`] means back.

use super::events::side_index;
use super::resample::{side_stats, SideStats};
use super::{GaitCycles, SpatioTemporal, Unit, Variable};
use linkfit_data::model::Side;

/// One pooled cycle: which trial it came from and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct PooledCycle {
    /// Index of its trial in the slice given to [`pool`].
    pub trial: usize,
    /// Its index among that trial's cycles of its side (0-based).
    pub cycle: usize,
    /// Its spatio-temporal parameters.
    pub params: SpatioTemporal,
    /// Foot off, % of the cycle (its stance), when known.
    pub foot_off_percent: Option<f64>,
    /// Per variable of [`Pooled::variables`], its values over the cycle, or `None`.
    pub curves: Vec<Option<Vec<f64>>>,
}

/// One side's pooled cycles.
#[derive(Debug, Clone, PartialEq)]
pub struct PooledSide {
    /// The side.
    pub side: Side,
    /// Every cycle of the side, trial by trial in time order.
    pub cycles: Vec<PooledCycle>,
    /// Per variable, the mean curve over the cycles that have one.
    pub mean: Vec<Option<Vec<f64>>>,
    /// Per variable, the sample SD (two cycles or more).
    pub sd: Vec<Option<Vec<f64>>>,
    /// Per spatio-temporal parameter ([`super::spatiotemporal::NAMES`]), the mean.
    pub params_mean: [Option<f64>; 10],
    /// Per parameter, the sample SD.
    pub params_sd: [Option<f64>; 10],
}

/// The pooled cycles of several trials.
#[derive(Debug, Clone, PartialEq)]
pub struct Pooled {
    /// The trials pooled.
    pub trials: usize,
    /// Every variable of any trial, in the order first met.
    pub variables: Vec<Variable>,
    /// `[right, left]`.
    pub sides: [PooledSide; 2],
}

impl Pooled {
    /// The pooled cycles of `side`.
    pub fn side(&self, side: Side) -> &PooledSide {
        &self.sides[side_index(side)]
    }

    /// Index of the variable named `name`.
    pub fn variable(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }
}

/// Pools the cycles of `trials` (see the module documentation).
pub fn pool(trials: &[&GaitCycles]) -> Pooled {
    let mut variables: Vec<Variable> = Vec::new();
    for c in trials {
        for v in &c.variables {
            if !variables.iter().any(|x| x.name == v.name) {
                variables.push(v.clone());
            }
        }
    }
    let sides = [Side::Right, Side::Left].map(|side| {
        let mut cycles = Vec::new();
        for (ti, c) in trials.iter().enumerate() {
            // This trial's variable index of every pooled variable.
            let idx: Vec<Option<usize>> = variables.iter().map(|v| c.variable(&v.name)).collect();
            for (ci, cy) in c.side(side).cycles.iter().enumerate() {
                cycles.push(PooledCycle {
                    trial: ti,
                    cycle: ci,
                    params: cy.params,
                    foot_off_percent: cy.params.stance_percent,
                    curves: idx
                        .iter()
                        .map(|i| i.and_then(|i| cy.curves[i].clone()))
                        .collect(),
                });
            }
        }
        let radian: Vec<bool> = variables.iter().map(|v| v.unit == Unit::Radian).collect();
        let params: Vec<SpatioTemporal> = cycles.iter().map(|c| c.params).collect();
        let params: Vec<&SpatioTemporal> = params.iter().collect();
        let mut curves: Vec<&mut Vec<Option<Vec<f64>>>> =
            cycles.iter_mut().map(|c| &mut c.curves).collect();
        let SideStats {
            mean,
            sd,
            params_mean,
            params_sd,
        } = side_stats(&mut curves, &params, &radian);
        PooledSide {
            side,
            cycles,
            mean,
            sd,
            params_mean,
            params_sd,
        }
    });
    Pooled {
        trials: trials.len(),
        variables,
        sides,
    }
}
