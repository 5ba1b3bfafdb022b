//! Which command-line flag to use: the library's errors and warnings say what is wrong and
//! what it needs (a label map, a static trial, the cluster method...); the command line knows
//! the flag that gives it, and adds it in parentheses.

use std::error::Error;

use linkfit::batch::{BatchError, TrialError};
use linkfit::estimate::{AnatomyError, CalibrationError, FitError, Warning};
use linkfit::pipeline::PipelineError;
use linkfit::skin::SkinError;

/// The flag that helps with `e` (any error in its chain), if one does.
pub fn for_error(e: &anyhow::Error) -> Option<&'static str> {
    e.chain().find_map(of)
}

/// The flag that helps with a warning, if one does.
pub fn for_warning(w: &Warning) -> Option<&'static str> {
    match w {
        Warning::FragileTriad { .. } => Some("--frames cluster"),
        _ => None,
    }
}

/// `message`, with the flag that helps with `e` in parentheses.
pub fn with_flag(message: impl std::fmt::Display, flag: Option<&str>) -> String {
    match flag {
        Some(f) => format!("{message} ({f})"),
        None => message.to_string(),
    }
}

fn of(e: &(dyn Error + 'static)) -> Option<&'static str> {
    if let Some(e) = e.downcast_ref::<PipelineError>() {
        return pipeline(e);
    }
    if let Some(e) = e.downcast_ref::<TrialError>() {
        return match e {
            TrialError::Fit(p) => pipeline(p),
            TrialError::Write { .. } => None,
        };
    }
    if let Some(e) = e.downcast_ref::<FitError>() {
        return fit(e);
    }
    if let Some(e) = e.downcast_ref::<AnatomyError>() {
        return anatomy(e);
    }
    if let Some(e) = e.downcast_ref::<CalibrationError>() {
        return calibration(e);
    }
    if let Some(e) = e.downcast_ref::<SkinError>() {
        return skin(e);
    }
    if let Some(e) = e.downcast_ref::<BatchError>() {
        return batch(e);
    }
    None
}

/// The flag for a failed trial of a batch.
pub fn for_pipeline(e: &PipelineError) -> Option<&'static str> {
    pipeline(e)
}

fn pipeline(e: &PipelineError) -> Option<&'static str> {
    match e {
        PipelineError::Fit(e) => fit(e),
        PipelineError::Anatomy(e) => anatomy(e),
        PipelineError::Calibration(e) => calibration(e),
        PipelineError::Io(_) | PipelineError::Model(_) | PipelineError::Condition { .. } => None,
    }
}

fn fit(e: &FitError) -> Option<&'static str> {
    match e {
        FitError::MarkersAbsent { .. } => Some("--map FILE"),
        _ => None,
    }
}

fn anatomy(e: &AnatomyError) -> Option<&'static str> {
    match e {
        AnatomyError::MarkerAbsent { .. } => Some("--static TRIAL"),
        _ => None,
    }
}

fn calibration(e: &CalibrationError) -> Option<&'static str> {
    match e {
        CalibrationError::ClusterMismatch(_) => Some("--cluster-tolerance-mm MM"),
        _ => None,
    }
}

fn skin(e: &SkinError) -> Option<&'static str> {
    match e {
        SkinError::MarkerAbsent { .. } => Some("--map FILE"),
        SkinError::Fit(e) => fit(e),
        SkinError::Anatomy(e) => anatomy(e),
        _ => None,
    }
}

fn batch(e: &BatchError) -> Option<&'static str> {
    match e {
        BatchError::OutputIsInput { .. }
        | BatchError::OutputHoldsInput { .. }
        | BatchError::OutputIsFile { .. } => Some("--out"),
        BatchError::OutputNotEmpty { .. } => Some("--force, or another --out"),
        _ => None,
    }
}
