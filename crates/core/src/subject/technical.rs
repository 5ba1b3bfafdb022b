//! Technical frames of a subject: each segment's Step-1 frame fixed once for the whole visit.
//!
//! The cluster method's reference shape is otherwise taken from each trial anew (its own mean
//! shape, with the global axes at its first complete frame), so that joint vectors found in one
//! trial mean nothing in another. A subject fixes it: the shape from the static trial (or the
//! first functional trial that shows the segment), and every trial of the visit is framed by
//! the least-squares fit of its markers to that shape. The paper's triad needs nothing fixed:
//! its frame is a function of the three points; the subject then keeps the markers' (and
//! landmarks') mean positions in it for the landmarks' reconstruction.

use nalgebra::Vector3;

use super::CalibrateError;
use crate::estimate::calibration::{CalibrationOptions, SegmentCalibration, StaticCalibration};
use crate::estimate::frames::ClusterReference;
use crate::estimate::options::FitOptions;
use crate::estimate::resolve::resolve_segment;
use crate::estimate::tentative::TentativeFrameDef;
use linkfit_data::model::{FrameChoice, Model};
use linkfit_data::subject::{NamedPoint, Subject, SubjectSegment};
use linkfit_data::trial::Trial;

fn v3(p: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(p[0], p[1], p[2])
}

/// The Step-1 frame definition of subject segment `seg` (model index `s`) resolved against
/// `trial`: the cluster fit of the trial's markers to the subject's reference shape (those of
/// its markers the trial has; three or more are needed), or the model's triad.
pub(crate) fn frame_def(
    trial: &Trial,
    model: &Model,
    s: usize,
    seg: &SubjectSegment,
) -> Result<TentativeFrameDef, CalibrateError> {
    match seg.frame {
        FrameChoice::Recipe => Err(CalibrateError::RecipeModel {
            segment: seg.name.clone(),
        }),
        FrameChoice::Triad => {
            let opts = FitOptions {
                frames: Some(FrameChoice::Triad),
                ..FitOptions::default()
            };
            Ok(resolve_segment(trial, model, s, &opts)?.0)
        }
        FrameChoice::Cluster => {
            let mut markers = Vec::new();
            let mut shape = Vec::new();
            for p in &seg.markers {
                if let Some(i) = trial.markers.index_of(&p.name) {
                    if trial.markers.valid_frames(i) > 0 {
                        markers.push(i);
                        shape.push(v3(&p.position_m));
                    }
                }
            }
            if markers.len() < 3 {
                return Err(CalibrateError::ClusterAbsent {
                    source_name: trial.source_name(),
                    segment: seg.name.clone(),
                    present: markers.len(),
                    markers: seg
                        .markers
                        .iter()
                        .map(|p| p.name.clone())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            Ok(TentativeFrameDef::cluster(ClusterReference {
                markers,
                shape,
            }))
        }
    }
}

/// The subject's segments with static landmarks, as a [`StaticCalibration`] (the markers and
/// landmarks in the technical frame), so that [`StaticCalibration::reconstruct`] places the
/// landmarks in a trial and checks its clusters against the subject's.
pub fn landmark_calibration(subject: &Subject) -> StaticCalibration {
    let pts = |v: &[NamedPoint]| {
        v.iter()
            .map(|p| (p.name.clone(), v3(&p.position_m)))
            .collect::<Vec<_>>()
    };
    StaticCalibration {
        source: subject
            .static_trial
            .as_ref()
            .map_or_else(|| "the subject file".into(), |s| s.source.clone()),
        segments: subject
            .segments
            .iter()
            .filter(|s| !s.landmarks.is_empty())
            .map(|s| SegmentCalibration {
                segment: s.name.clone(),
                markers: pts(&s.markers),
                landmarks: pts(&s.landmarks),
                frames: 0,
            })
            .collect(),
    }
}

/// Checks that `trial`'s cluster of subject segment `seg` is the subject's: the median distance
/// between two of its markers within `opts.max_distance_change_m` of the reference shape's
/// (the static calibration's check).
pub(crate) fn check_cluster(
    trial: &Trial,
    seg: &SubjectSegment,
    opts: &CalibrationOptions,
) -> Result<(), CalibrateError> {
    let cal = StaticCalibration {
        source: seg.reference_from.clone(),
        segments: Vec::new(),
    };
    let sc = SegmentCalibration {
        segment: seg.name.clone(),
        markers: seg
            .markers
            .iter()
            .map(|p| (p.name.clone(), v3(&p.position_m)))
            .collect(),
        landmarks: Vec::new(),
        frames: 0,
    };
    let present: Vec<(usize, Vector3<f64>, &str)> = seg
        .markers
        .iter()
        .filter_map(|p| {
            trial
                .markers
                .index_of(&p.name)
                .map(|i| (i, v3(&p.position_m), p.name.as_str()))
        })
        .collect();
    cal.check_distances(trial, &sc, &present, opts, &trial.source_name())
        .map_err(CalibrateError::from)
}

/// The reference shape of segment `s` from `trial`: the model's Step-1 method (or `frames`)
/// resolved on it (a cluster's mean shape; a triad) with the mean positions of the segment's
/// markers and `landmarks` in that frame. `None` when the trial cannot frame the segment.
pub(crate) fn reference_from(
    trial: &Trial,
    model: &Model,
    s: usize,
    frames: Option<FrameChoice>,
    static_cal: Option<&StaticCalibration>,
) -> Option<SubjectSegment> {
    let seg = &model.segments[s];
    let opts = FitOptions {
        frames,
        ..FitOptions::default()
    };
    let (def, _) = resolve_segment(trial, model, s, &opts).ok()?;
    let frame = def.method();
    // A cluster segment with static landmarks: the static calibration's shape (markers and
    // landmarks aligned together).
    if let (FrameChoice::Cluster, Some(cal)) = (frame, static_cal) {
        if let Some(c) = cal.segments.iter().find(|c| c.segment == seg.name) {
            let pts = |v: &[(String, Vector3<f64>)]| {
                v.iter()
                    .map(|(n, p)| NamedPoint {
                        name: n.clone(),
                        position_m: [p.x, p.y, p.z],
                    })
                    .collect()
            };
            return Some(SubjectSegment {
                name: seg.name.clone(),
                frame,
                reference_from: trial.source_name(),
                markers: pts(&c.markers),
                landmarks: pts(&c.landmarks),
            });
        }
    }
    let poses = def.frames(trial);
    let mean_local = |name: &str| -> Option<[f64; 3]> {
        let i = trial.markers.index_of(name)?;
        let mut sum = Vector3::zeros();
        let mut k = 0usize;
        for (t, p) in poses.iter().enumerate() {
            if let (Some(p), Some(x)) = (p, trial.markers.get(t, i)) {
                sum += p.local(&x);
                k += 1;
            }
        }
        (k > 0).then(|| {
            let m = sum / k as f64;
            [m.x, m.y, m.z]
        })
    };
    let markers: Vec<NamedPoint> = match (frame, def.cluster_reference()) {
        (FrameChoice::Cluster, Some(r)) => r
            .markers
            .iter()
            .zip(&r.shape)
            .map(|(&i, p)| NamedPoint {
                name: trial.markers.labels()[i].clone(),
                position_m: [p.x, p.y, p.z],
            })
            .collect(),
        _ => seg
            .markers
            .iter()
            .filter_map(|m| {
                mean_local(m).map(|position_m| NamedPoint {
                    name: m.clone(),
                    position_m,
                })
            })
            .collect(),
    };
    let landmarks = seg
        .landmarks
        .iter()
        .filter_map(|m| {
            mean_local(m).map(|position_m| NamedPoint {
                name: m.clone(),
                position_m,
            })
        })
        .collect();
    (markers.len() >= 3).then(|| SubjectSegment {
        name: seg.name.clone(),
        frame,
        reference_from: trial.source_name(),
        markers,
        landmarks,
    })
}
