//! The input trial with the fit added as points, written as C3D: Mokka, Visual3D, ezc3d and
//! every other C3D reader show the joint centres and v-markers beside the markers.
//!
//! Added points, after the trial's own: one per joint, labelled with the joint's name
//! (`hip`, `knee`, ...), at its centre `j_n(t)`; one per v-marker, labelled `v-<marker>`
//! (`v-GT`), at `O_k(t) + A_k(t) v_i`. A label already taken in the trial gets a numeric
//! suffix (`hip-2`). Positions are in the trial's units (the writer honours
//! [`Trial::units`]); a frame without an estimate is a missing sample (negative residual).
//! The trial's analog channels, force platforms, events and preserved parameters are passed
//! through unchanged: [`linkfit_io::c3d::write_with_parameters`] rewrites only the parameters that describe the
//! points.

use std::path::Path;

use linkfit_core::estimate::Fit;
use linkfit_data::trial::Trial;
use linkfit_io::{Error, ErrorKind};

/// The label of a v-marker's point: `v-<marker>`.
pub fn vmarker_label(marker: &str) -> String {
    format!("v-{marker}")
}

/// `trial` with the joint centres and v-markers of `fit` appended as points (see the module
/// documentation). `fit` must be a fit of `trial` (same number of frames).
pub fn trial_with_fit(trial: &Trial, fit: &Fit) -> Result<Trial, String> {
    if fit.n_frames != trial.n_frames() {
        return Err(format!(
            "the fit has {} frames but the trial {}",
            fit.n_frames,
            trial.n_frames()
        ));
    }
    let mut out = trial.clone();
    for j in &fit.joints {
        let label = unique_label(&out, &j.name);
        out.markers
            .push_marker(label, &j.centres)
            .map_err(|e| e.to_string())?;
    }
    for v in &fit.vmarkers {
        let link = &fit.segments[v.segment].link;
        let samples: Vec<_> = (0..fit.n_frames).map(|t| v.position(link, t)).collect();
        let label = unique_label(&out, &vmarker_label(&v.label));
        out.markers
            .push_marker(label, &samples)
            .map_err(|e| e.to_string())?;
    }
    Ok(out)
}

fn unique_label(trial: &Trial, want: &str) -> String {
    let taken = |l: &str| trial.markers.index_of(l).is_some();
    if !taken(want) {
        return want.to_string();
    }
    (2..)
        .map(|k| format!("{want}-{k}"))
        .find(|l| !taken(l))
        .unwrap_or_else(|| want.to_string())
}

/// Writes `trial` with `fit` added (see [`trial_with_fit`]) as a C3D file at `path`
/// (atomically), keeping the parameter section `parameters` of the trial's file when given.
pub fn write(
    path: &Path,
    trial: &Trial,
    fit: &Fit,
    parameters: Option<&linkfit_io::c3d::Parameters>,
) -> Result<(), Error> {
    let out = trial_with_fit(trial, fit).map_err(|m| Error::new(path, ErrorKind::Unwritable(m)))?;
    linkfit_io::c3d::write_with_parameters(path, &out, parameters)
}
