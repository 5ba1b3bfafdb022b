//! The skin-motion analysis of a fitted trial of the pipeline ([`crate::Fitted`]):
//! what `linkfit skin` and `linkfit fit --report --skin SEGMENT` run.

use super::error::SkinError;
use super::frame::{local_frame_for, local_frames, FrameDef};
use super::sensitivity::{analyse, SkinAnalysis, SkinOptions};
use crate::Fitted;
use linkfit_data::model::FrameChoice;
use linkfit_data::model::FrameMethod;

/// The skin-motion analysis ([`analyse`]) of segment `segment` of the fitted trial `f`.
///
/// The displaced frame is made of `markers` (model names: three give a triad in that order,
/// four or more the cluster fit, as [`FrameDef::of_segment`]), or by default the frame the fit
/// used for the segment (the model's, or the method that overrode it: the cluster fit of all
/// the segment's markers, or the triad of its first three). Displacement axes and compared
/// postures are those of the segment's local frame in the fit: the anatomical frame of Step 3
/// when `f` has one for the segment, the tentative frame otherwise; a frame of other markers
/// is carried onto it by a constant rotation ([`local_frame_for`]). Positions in metres (global
/// frame), results in degrees.
pub fn analyse_fitted(
    f: &Fitted,
    segment: &str,
    markers: Option<&[String]>,
    opts: &SkinOptions,
) -> Result<SkinAnalysis, SkinError> {
    let (trial, model) = (&f.trial, &f.model);
    let seg = model
        .segment_index(segment)
        .ok_or_else(|| SkinError::UnknownSegment {
            model: model.name.clone(),
            segment: segment.to_string(),
            known: model.segments.iter().map(|s| s.name.clone()).collect(),
        })?;
    let fitted_def = fitted_frame_def(f, seg)?;
    let def = match markers {
        Some(m) => FrameDef::of_segment(trial, model, seg, Some(m))?,
        None => fitted_def.clone(),
    };
    let locals = local_frames(model, f.kinematics.as_ref());
    let local = local_frame_for(trial, &def, &fitted_def, &locals[seg]).ok_or_else(|| {
        SkinError::LocalFrame {
            segment: segment.to_string(),
            msg: format!(
                "{} and the fit's {} are never defined in the same frames",
                def.describe(),
                fitted_def.describe()
            ),
        }
    })?;
    analyse(trial, segment, &def, &local, opts)
}

/// The frame definition the fit used for segment `seg`: the model's, unless the fit's method
/// overrode it (see [`analyse_fitted`]).
fn fitted_frame_def(f: &Fitted, seg: usize) -> Result<FrameDef, SkinError> {
    let (trial, model) = (&f.trial, &f.model);
    let s = &model.segments[seg];
    let used = f.fit.segments.get(seg).map(|s| s.method);
    match (&s.frame, used) {
        (FrameMethod::Triad(_), Some(FrameChoice::Cluster)) => {
            FrameDef::cluster(trial, &s.name, &s.markers)
        }
        (FrameMethod::Cluster, Some(FrameChoice::Triad)) => FrameDef::of_segment(
            trial,
            model,
            seg,
            Some(&s.markers[..s.markers.len().min(3)]),
        ),
        _ => FrameDef::of_segment(trial, model, seg, None),
    }
}
