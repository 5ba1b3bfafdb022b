//! One calibration visit end to end: read the static and functional trials, rename their labels
//! to the model's, condition them (samples at exactly (0, 0, 0) are occlusions), calibrate the
//! subject ([`linkfit_core::subject::calibrate`](fn@linkfit_core::subject::calibrate)) and write the subject file atomically.
//!
//! This is what `linkfit calibrate` does; the file it writes is what `linkfit fit --subject`
//! reads ([`crate::pipeline`]).

use std::path::Path;

use linkfit_core::condition::ConditionOptions;
use linkfit_core::subject::{calibrate, CalibrateOptions, Calibrated, FunctionalTrial, Subject};
use linkfit_data::model::{labels::LabelMap, FrameChoice};
use linkfit_data::trial::Trial;

use crate::pipeline::{read_named, PipelineError};

/// A functional trial of the visit and the joints it calibrates.
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionalSpec {
    /// The model's names of the joints it calibrates.
    pub joints: Vec<String>,
    /// The trial file.
    pub trial: String,
}

/// Everything that decides a calibration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CalibrateRequest {
    /// A built-in model's name or a model file's path.
    pub model: String,
    /// A label map file, if any.
    pub map: Option<String>,
    /// The static trial, if any.
    pub static_trial: Option<String>,
    /// The functional trials (a file may be named for several joints: it is read once).
    pub functional: Vec<FunctionalSpec>,
    /// The Step-1 method of every segment, overriding the model's.
    pub frames: Option<FrameChoice>,
    /// How far (m) a functional trial's cluster may differ from the reference shape. `None`:
    /// 10 mm.
    pub cluster_tolerance_m: Option<f64>,
}

/// Reads a trial of the visit, renames its labels and marks its (0, 0, 0) samples missing.
fn prepare(
    path: &str,
    model: &linkfit_data::model::Model,
    map: Option<&LabelMap>,
) -> Result<Trial, PipelineError> {
    let mut t = read_named(Path::new(path))?;
    t.source = path.to_string();
    linkfit_data::model::labels::apply(&mut t, model, map)?;
    let zeros = ConditionOptions {
        zeros_as_missing: true,
        ..ConditionOptions::default()
    };
    linkfit_core::condition::condition(&mut t, &zeros).map_err(|error| {
        PipelineError::Condition {
            source_name: t.source.clone(),
            error,
        }
    })?;
    Ok(t)
}

/// Calibrates the subject of `req` (module documentation).
pub fn run_calibrate(req: &CalibrateRequest) -> Result<Calibrated, PipelineError> {
    let model = linkfit_data::model::load(&req.model)?;
    let map = req
        .map
        .as_deref()
        .map(|m| LabelMap::load(Path::new(m)))
        .transpose()?;
    let static_trial = req
        .static_trial
        .as_deref()
        .map(|s| prepare(s, &model, map.as_ref()))
        .transpose()?;
    // One trial per file, with all the joints it calibrates.
    let mut files: Vec<(String, Vec<String>)> = Vec::new();
    for f in &req.functional {
        match files.iter_mut().find(|(p, _)| *p == f.trial) {
            Some((_, joints)) => joints.extend(f.joints.iter().cloned()),
            None => files.push((f.trial.clone(), f.joints.clone())),
        }
    }
    let trials: Vec<Trial> = files
        .iter()
        .map(|(p, _)| prepare(p, &model, map.as_ref()))
        .collect::<Result<_, _>>()?;
    let functional: Vec<FunctionalTrial<'_>> = trials
        .iter()
        .zip(&files)
        .map(|(trial, (_, joints))| FunctionalTrial { trial, joints })
        .collect();
    let mut opts = CalibrateOptions {
        frames: req.frames,
        ..CalibrateOptions::default()
    };
    if let Some(t) = req.cluster_tolerance_m {
        opts.clusters.max_distance_change_m = t;
        opts.clusters.max_marker_residual_m = t;
    }
    Ok(calibrate(
        static_trial.as_ref(),
        &functional,
        &model,
        &opts,
    )?)
}

/// Writes `subject` to `path` atomically (a temporary file beside it, renamed into place), after
/// checking that it reads back to the same subject.
pub fn write_subject(path: &Path, subject: &Subject) -> Result<(), linkfit_io::Error> {
    use linkfit_io::{Error, ErrorKind};
    let text = subject
        .to_toml_string()
        .map_err(|e| Error::new(path, ErrorKind::Unwritable(e)))?;
    match Subject::from_toml_str(&text, path) {
        Ok(back) if back == *subject => {}
        _ => {
            return Err(Error::new(
                path,
                ErrorKind::Unwritable("the subject file would not read back as written".into()),
            ))
        }
    }
    linkfit_io::atomic::write_bytes_atomic(path, text.as_bytes())
}
