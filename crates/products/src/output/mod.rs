//! The output folder of a fit: `summary.json`, `poses.csv`, `angles.csv`,
//! `joint_centres.trc`, `vmarkers.trc`, and the human summary printed by `linkfit fit`.
//!
//! Every file is written atomically ([`linkfit_io::atomic::write_atomic`]); the TRC files go
//! through [`linkfit_io::write_trial`] (millimetres, readable by OpenSim). Positions in the CSV
//! files are metres in the global (lab) frame, angles degrees.
//!
//! When the trial was conditioned ([`linkfit_core::condition::condition`]: gap filling, low-pass),
//! [`write_fit_conditioned`] also records what was done in `summary.json` (see [`conditioning`]).

pub mod conditioning;
mod kinematics;
mod number;
mod summary;
mod tables;
mod text;

use std::path::{Path, PathBuf};

use linkfit_core::condition::ConditionReport;
use linkfit_core::estimate::{Fit, Kinematics};
use linkfit_data::model::Model;
use linkfit_io::{Error, ErrorKind};

pub use conditioning::{add_conditioning, conditioning_json, conditioning_text};
pub use kinematics::{fit_with_kinematic_poses, kinematics_angles_csv, step3_json};
pub use summary::{read_input, record_input, summary_json};
pub use tables::{angles_csv, joint_centre_trial, poses_csv, vmarker_trial};
pub use text::{summary_text, summary_text_noting};

/// What a fit's output folder holds beyond the fit itself.
#[derive(Clone, Copy, Default)]
pub struct Extras<'a> {
    /// Step 3: `poses.csv` holds the kinematics' poses (anatomical frames unless
    /// `--tentative`), `angles.csv` their angles and the clinical columns
    /// ([`kinematics_angles_csv`]), and `summary.json` gains a `step3` object ([`step3_json`]).
    pub kinematics: Option<&'a Kinematics>,
    /// Conditioning: `summary.json` gets the `conditioning` object and each segment's
    /// `filled_frames` ([`add_conditioning`]).
    pub conditioning: Option<(&'a Model, &'a ConditionReport)>,
}

/// Writes the output folder of `fit` into `dir` (created if needed) and returns the paths
/// written, in order: `summary.json`, `poses.csv`, `angles.csv`, `joint_centres.trc`,
/// `vmarkers.trc` (the last only when the fit has v-markers).
pub fn write_fit(dir: &Path, fit: &Fit) -> Result<Vec<PathBuf>, Error> {
    write_output(dir, fit, Extras::default())
}

/// As [`write_fit`], with Step 3 (see [`Extras::kinematics`]).
pub fn write_fit_kinematics(
    dir: &Path,
    fit: &Fit,
    kin: &Kinematics,
) -> Result<Vec<PathBuf>, Error> {
    write_output(
        dir,
        fit,
        Extras {
            kinematics: Some(kin),
            conditioning: None,
        },
    )
}

/// As [`write_fit`], for a fit of a conditioned trial (see [`Extras::conditioning`]).
pub fn write_fit_conditioned(
    dir: &Path,
    fit: &Fit,
    model: &Model,
    report: &ConditionReport,
) -> Result<Vec<PathBuf>, Error> {
    write_output(
        dir,
        fit,
        Extras {
            kinematics: None,
            conditioning: Some((model, report)),
        },
    )
}

/// As [`write_fit`], with whatever `extras` holds.
pub fn write_output(dir: &Path, fit: &Fit, extras: Extras<'_>) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::new(dir, ErrorKind::Os(e)))?;
    let kin = extras.kinematics;
    let mut written = Vec::new();
    let p = dir.join("summary.json");
    let mut summary = summary_json(fit);
    if let (Some(k), Some(obj)) = (kin, summary.as_object_mut()) {
        obj.insert("step3".into(), step3_json(k));
    }
    if let Some((model, report)) = extras.conditioning {
        add_conditioning(&mut summary, fit, model, report);
    }
    let json = serde_json::to_vec_pretty(&summary)
        .map_err(|e| Error::new(&p, ErrorKind::Unwritable(e.to_string())))?;
    linkfit_io::atomic::write_bytes_atomic(&p, &json)?;
    written.push(p);
    let p = dir.join("poses.csv");
    match kin {
        Some(k) => {
            let view = fit_with_kinematic_poses(fit, k);
            linkfit_io::atomic::write_atomic(&p, |w| poses_csv(&view, w))?
        }
        None => linkfit_io::atomic::write_atomic(&p, |w| poses_csv(fit, w))?,
    }
    written.push(p);
    let p = dir.join("angles.csv");
    match kin {
        Some(k) => linkfit_io::atomic::write_atomic(&p, |w| kinematics_angles_csv(fit, k, w))?,
        None => linkfit_io::atomic::write_atomic(&p, |w| angles_csv(fit, w))?,
    }
    written.push(p);
    let p = dir.join("joint_centres.trc");
    linkfit_io::write_trial(&p, &joint_centre_trial(fit))?;
    written.push(p);
    if !fit.vmarkers.is_empty() {
        let p = dir.join("vmarkers.trc");
        linkfit_io::write_trial(&p, &vmarker_trial(fit))?;
        written.push(p);
    }
    Ok(written)
}
