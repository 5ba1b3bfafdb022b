//! Inverse dynamics of one fitted trial as a [`FitRequest`] asks (`linkfit fit --dynamics`):
//! the body mass (given, or the C3D's `PROCESSING:Bodymass` / `SUBJECTS:WEIGHT`), the ground
//! reactions (the C3D's platforms, or an OpenSim external-loads pair), the low-pass of the
//! markers applied to them, and [`linkfit_core::dynamics::inverse_dynamics`].

use std::path::Path;

use linkfit_core::condition::{Butterworth, Cutoff};
use linkfit_core::dynamics::{
    self, plates::PlateOptions, Dynamics, DynamicsError, DynamicsOptions,
};
use linkfit_core::estimate::{Fit, Kinematics, Sequence};
use linkfit_data::model::Model;
use linkfit_data::trial::Trial;
use linkfit_data::{AngleSequence, DynamicsRequest, FitRequest};
use linkfit_io::c3d::Parameters;

use crate::pipeline::PipelineError;

/// Body masses at or below this (kg) in a C3D parameter are placeholders (Vicon writes 0 or 1
/// when nobody entered the mass), not masses.
const PLACEHOLDER_KG: f64 = 1.0;

/// The body mass (kg) and where it came from: the request's (`given`), else the C3D's
/// `PROCESSING:Bodymass` (also `$Bodymass`, `BodyMass`), `SUBJECTS:WEIGHT` or `SUBJECT:WEIGHT`
/// (kg), when one holds a value above 1 kg. `None`: nowhere.
pub fn body_mass(req: &DynamicsRequest, c3d: Option<&Parameters>) -> Option<(f64, String)> {
    if let Some(m) = req.mass_kg {
        return Some((m, "given".into()));
    }
    let ps = c3d?;
    for (g, n) in [
        ("PROCESSING", "Bodymass"),
        ("PROCESSING", "$Bodymass"),
        ("SUBJECTS", "WEIGHT"),
        ("SUBJECT", "WEIGHT"),
        ("SUBJECTS", "MASS"),
    ] {
        if let Some(v) = ps.get_float(g, n) {
            if v.is_finite() && v > PLACEHOLDER_KG {
                return Some((v, format!("the C3D's {g}:{n}")));
            }
        }
    }
    None
}

/// The markers' low-pass as a filter at the trial's rate, for the ground reactions.
fn lowpass(req: &FitRequest, rate_hz: f64) -> Option<Butterworth> {
    // The conditioning stage has already designed the same filter without error.
    req.lowpass_hz
        .and_then(|hz| Butterworth::lowpass(4, hz, rate_hz, Cutoff::PerPass).ok())
}

/// Inverse dynamics of a fitted trial (`trial` conditioned as fitted).
pub fn run_dynamics(
    req: &FitRequest,
    dreq: &DynamicsRequest,
    trial: &Trial,
    model: &Model,
    fit: &Fit,
    kin: &Kinematics,
    c3d: Option<&Parameters>,
) -> Result<Dynamics, PipelineError> {
    let source = trial.source_name();
    let filter = lowpass(req, trial.point_rate_hz);
    let threshold_n = dynamics::plates::DEFAULT_THRESHOLD_N;
    let reactions = match (&dreq.grf, &dreq.grf_setup) {
        (Some(data), Some(setup)) => {
            let loads = linkfit_io::grf::read_external_loads(Path::new(data), Path::new(setup))?;
            dynamics::external_reactions(&loads, trial, threshold_n, filter.as_ref())?
        }
        (Some(_), None) | (None, Some(_)) => {
            return Err(DynamicsError::Loads {
                file: dreq.grf.clone().or(dreq.grf_setup.clone()).unwrap_or_default(),
                what: "an external-loads data file needs its setup (the OpenSim ExternalLoads .xml), and the other way round".into(),
            }
            .into())
        }
        (None, None) => {
            let ignore: Vec<usize> = dreq
                .plates
                .iter()
                .filter(|a| a.to == "none")
                .map(|a| a.plate.saturating_sub(1))
                .collect();
            let opts = PlateOptions {
                threshold_n,
                baseline: true,
                lowpass: filter.clone(),
            };
            dynamics::plate_reactions(trial, &opts, &ignore).map_err(DynamicsError::from)?
        }
    };
    let (mass, from) = body_mass(dreq, c3d).ok_or_else(|| DynamicsError::NoMass {
        source_name: source.clone(),
        why: match (c3d.is_some(), trial.format) {
            (true, _) => "the C3D has no PROCESSING:Bodymass or SUBJECTS:WEIGHT".into(),
            (false, linkfit_data::trial::Format::Trc) => "a TRC file holds no body mass".into(),
            (false, _) => {
                "there are no C3D parameters (PROCESSING:Bodymass, SUBJECTS:WEIGHT) to read it from"
                    .into()
            }
        },
    })?;
    let opts = DynamicsOptions {
        body_mass_kg: mass,
        mass_source: from,
        moments_in: dreq.moments_in,
        sequence: match req.angles {
            AngleSequence::Xyz => Sequence::Xyz,
            AngleSequence::Isb => Sequence::Zxy,
        },
        plates: dreq.plates.clone(),
        ..DynamicsOptions::default()
    };
    Ok(dynamics::inverse_dynamics(
        trial, model, fit, kin, reactions, &opts,
    )?)
}
