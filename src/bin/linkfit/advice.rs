//! Which command-line flag to use: the library's errors and warnings say what is wrong and
//! what it needs (a label map, a static trial, the cluster method...); the command line knows
//! the flag that gives it, and adds it in parentheses.

use std::error::Error;

use linkfit::batch::{BatchError, TrialError};
use linkfit::cycles::CycleError;
use linkfit::dynamics::{DynamicsError, PlateError};
use linkfit::estimate::{AnatomyError, CalibrationError, FitError, Warning};
use linkfit::model::{FileRole, ModelError};
use linkfit::pipeline::{PipelineError, NOTE_DYNAMICS_UNFILTERED};
use linkfit::skin::SkinError;

/// The error's text: each cause of its chain once (a cause whose text an earlier one already
/// shows is not repeated, as an OS error inside a file error).
pub fn message(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for c in e.chain() {
        let t = c.to_string();
        if out.contains(&t) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&t);
    }
    out
}

/// The flag that helps with `e` (any error in its chain), if one does.
pub fn for_error(e: &anyhow::Error) -> Option<String> {
    e.chain().find_map(of)
}

/// The flag that helps with a warning, if one does.
pub fn for_warning(w: &Warning) -> Option<String> {
    match w {
        Warning::FragileTriad { .. } => Some("--frames cluster".into()),
        _ => None,
    }
}

/// The flag that helps with a note of a fit, if one does.
pub fn for_note(note: &str) -> Option<String> {
    (note == NOTE_DYNAMICS_UNFILTERED).then(|| "--lowpass HZ".into())
}

/// `message`, with the flag that helps in parentheses.
pub fn with_flag(message: impl std::fmt::Display, flag: Option<&str>) -> String {
    match flag {
        Some(f) => format!("{message} ({f})"),
        None => message.to_string(),
    }
}

fn of(e: &(dyn Error + 'static)) -> Option<String> {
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
    if let Some(e) = e.downcast_ref::<DynamicsError>() {
        return dynamics(e);
    }
    if let Some(e) = e.downcast_ref::<PlateError>() {
        return plate(e);
    }
    if let Some(e) = e.downcast_ref::<ModelError>() {
        return model(e);
    }
    if let Some(e) = e.downcast_ref::<linkfit::io::Error>() {
        return match e.kind {
            linkfit::io::ErrorKind::NotAnOutputFolder => Some(format!(
                "`linkfit fit TRIAL --model MODEL --out {}`",
                e.path.display()
            )),
            _ => None,
        };
    }
    None
}

fn model(e: &ModelError) -> Option<String> {
    match e {
        ModelError::UnknownModel(..)
        | ModelError::Read {
            role: FileRole::Model,
            ..
        } => Some("`linkfit models` lists the built-ins".into()),
        ModelError::Read {
            role: FileRole::LabelMap,
            ..
        } => Some(
            "`linkfit inspect TRIAL` lists the trial's labels; examples/maps/ holds label maps for common marker sets".into(),
        ),
        _ => None,
    }
}

/// The flag for a failed trial of a batch.
pub fn for_pipeline(e: &PipelineError) -> Option<String> {
    pipeline(e)
}

fn pipeline(e: &PipelineError) -> Option<String> {
    match e {
        PipelineError::Fit(e) => fit(e),
        PipelineError::Anatomy(e) => anatomy(e),
        PipelineError::Calibration(e) => calibration(e),
        PipelineError::Dynamics(e) => dynamics(e),
        PipelineError::Model(e) => model(e),
        PipelineError::StaticMarkersWithoutStatic => Some("--static TRIAL".into()),
        PipelineError::Cycles(CycleError::BadOption { .. }) => Some("--event-threshold N".into()),
        PipelineError::Cycles(_) => Some(
            "--events auto detects what it can and makes this a note; --events none turns gait cycles off"
                .into(),
        ),
        _ => None,
    }
}

fn fit(e: &FitError) -> Option<String> {
    match e {
        FitError::MarkersAbsent { .. } => Some(
            "--map FILE; `linkfit inspect TRIAL` lists the trial's labels, examples/maps/ holds label maps for common marker sets".into(),
        ),
        _ => None,
    }
}

fn anatomy(e: &AnatomyError) -> Option<String> {
    match e {
        AnatomyError::MarkerAbsent { .. } => Some("--static TRIAL".into()),
        _ => None,
    }
}

fn calibration(e: &CalibrationError) -> Option<String> {
    match e {
        CalibrationError::ClusterMismatch(_) => Some("--cluster-tolerance-mm MM".into()),
        _ => None,
    }
}

fn skin(e: &SkinError) -> Option<String> {
    match e {
        SkinError::MarkerAbsent { .. } => Some("--map FILE".into()),
        SkinError::Fit(e) => fit(e),
        SkinError::Anatomy(e) => anatomy(e),
        _ => None,
    }
}

fn batch(e: &BatchError) -> Option<String> {
    match e {
        BatchError::OutputIsInput { .. }
        | BatchError::OutputHoldsInput { .. }
        | BatchError::OutputIsFile { .. } => Some("--out".into()),
        BatchError::OutputNotEmpty { .. } => Some("--force, or another --out".into()),
        _ => None,
    }
}

fn dynamics(e: &DynamicsError) -> Option<String> {
    match e {
        DynamicsError::Plate(e) => plate(e),
        DynamicsError::PlateAssignment { .. } => Some("--plate N=SIDE".into()),
        DynamicsError::Mass { .. } | DynamicsError::NoMass { .. } => Some("--mass KG".into()),
        _ => None,
    }
}

fn plate(e: &PlateError) -> Option<String> {
    match e {
        PlateError::UnknownType { plate, .. } | PlateError::MissingChannel { plate, .. } => {
            Some(format!("--plate {plate}=none"))
        }
        _ => None,
    }
}
