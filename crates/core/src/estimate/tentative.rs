//! Step 1 over a trial: the tentative frames of one segment, or of every segment of a model, in
//! every frame.
//!
//! A segment's Step-1 method resolved against a trial's markers is a [`TentativeFrameDef`]: the
//! paper's triad over three model points, or the least-squares fit of a marker cluster to a
//! reference shape taken from the trial. [`TentativeFrameDef::frames`] makes its tentative frame
//! in every frame of the trial (one pass over the raw marker array, no allocation per frame);
//! [`segment_frames`] does the whole of Step 1 for one segment of a model, [`tentative_frames`]
//! for all of them (in parallel).

use std::collections::HashMap;

use rayon::prelude::*;

use super::error::FitError;
use super::frames::{
    cluster_pose, triad_frame, ClusterReference, ClusterScratch, MissingReason, Pose, SegmentFrames,
};
use super::options::FitOptions;
use super::points::PointIdx;
use super::resolve::{check_markers, check_structure, resolve_segment};
use super::warning::Warning;
use linkfit_data::model::{FrameChoice, Model, Point};
use linkfit_data::trial::Trial;

/// A segment's Step-1 method resolved against a trial's markers (positions in metres, global
/// frame): the paper's triad over three points, or a cluster fit against its reference shape.
#[derive(Debug, Clone, PartialEq)]
pub struct TentativeFrameDef {
    kind: Kind,
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Triad(Box<[PointIdx; 3]>),
    Cluster(ClusterReference),
}

impl TentativeFrameDef {
    /// The paper's triad over `points` (model names, resolved in `trial`; `joint(NAME)` is the
    /// centre of `model`'s regression of that joint). `Err` lists the points that cannot be
    /// resolved: absent marker names, or a `joint(NAME)` without a regression.
    pub fn triad(
        trial: &Trial,
        model: &Model,
        points: &[Point; 3],
    ) -> Result<TentativeFrameDef, Vec<String>> {
        let mut absent = Vec::new();
        let mut out = Vec::with_capacity(3);
        for p in points {
            match PointIdx::resolve_in(p, trial, model) {
                Ok(i) => out.push(i),
                Err(m) => absent.push(m),
            }
        }
        match <[PointIdx; 3]>::try_from(out) {
            Ok(p) if absent.is_empty() => Ok(TentativeFrameDef::of_points(p)),
            _ => Err(absent),
        }
    }

    /// The triad over points already resolved.
    pub(crate) fn of_points(points: [PointIdx; 3]) -> TentativeFrameDef {
        TentativeFrameDef {
            kind: Kind::Triad(Box::new(points)),
        }
    }

    /// The cluster fit against `reference` (built with [`ClusterReference::from_trial`]).
    pub fn cluster(reference: ClusterReference) -> TentativeFrameDef {
        TentativeFrameDef {
            kind: Kind::Cluster(reference),
        }
    }

    /// Triad or cluster.
    pub fn method(&self) -> FrameChoice {
        match self.kind {
            Kind::Triad(_) => FrameChoice::Triad,
            Kind::Cluster(_) => FrameChoice::Cluster,
        }
    }

    /// The cluster's reference shape, `None` for a triad.
    pub fn cluster_reference(&self) -> Option<&ClusterReference> {
        match &self.kind {
            Kind::Triad(_) => None,
            Kind::Cluster(r) => Some(r),
        }
    }

    /// The triad's resolved points, `None` for a cluster.
    pub(crate) fn triad_points(&self) -> Option<&[PointIdx; 3]> {
        match &self.kind {
            Kind::Triad(p) => Some(p),
            Kind::Cluster(_) => None,
        }
    }

    /// The tentative frame (global, m) in one frame's markers: `frame[i]` is marker `i` of the
    /// trial, NaN marking a missing sample (the layout of
    /// [`linkfit_data::trial::Markers::raw_metres`]); `scratch` is working memory for a cluster.
    #[inline]
    pub fn pose(
        &self,
        frame: &[[f64; 3]],
        scratch: &mut ClusterScratch,
    ) -> Result<Pose, MissingReason> {
        match &self.kind {
            Kind::Triad(points) => triad_pose(points, frame),
            Kind::Cluster(reference) => cluster_pose(reference, frame, scratch),
        }
    }

    /// Step 1 of the segment over the whole trial: its tentative frame in every frame, or why it
    /// has none there.
    pub fn frames(&self, trial: &Trial) -> SegmentFrames {
        let n = trial.markers.n_markers();
        if n == 0 {
            return SegmentFrames::default();
        }
        let frames = trial.markers.raw_metres().chunks_exact(n);
        // One loop per method, so that the method is not decided again in every frame.
        match &self.kind {
            Kind::Triad(points) => frames.map(|f| triad_pose(points, f)).collect(),
            Kind::Cluster(reference) => {
                let mut scratch = ClusterScratch::default();
                frames
                    .map(|f| cluster_pose(reference, f, &mut scratch))
                    .collect()
            }
        }
    }
}

/// The paper's triad frame of `points` in one frame's markers.
#[inline]
fn triad_pose(points: &[PointIdx; 3], frame: &[[f64; 3]]) -> Result<Pose, MissingReason> {
    let p1 = points[0].eval(frame)?;
    let p2 = points[1].eval(frame)?;
    let p3 = points[2].eval(frame)?;
    triad_frame(&p1, &p2, &p3)
}

/// Step 1 for every segment of the model.
#[derive(Debug, Clone, PartialEq)]
pub struct TentativeFrames {
    /// Per segment (model order), the tentative frames.
    pub segments: Vec<SegmentFrames>,
    /// Per segment, the method used.
    pub methods: Vec<FrameChoice>,
    /// Warnings of the model check (fragile triads, unused cluster markers).
    pub warnings: Vec<Warning>,
}

/// Step 1 for segment `segment` (index into the model's segments) over the whole trial, whose
/// labels are the model's marker names: its tentative frame in every frame (the method of
/// `opts.frames`, else the model's). Errors as [`tentative_frames`] for that segment; the
/// warnings of its resolution (a fragile triad, unused cluster markers) come with
/// [`resolve_segment`].
pub fn segment_frames(
    trial: &Trial,
    model: &Model,
    segment: usize,
    opts: &FitOptions,
) -> Result<SegmentFrames, FitError> {
    check_trial(trial)?;
    let (def, _) = resolve_segment(trial, model, segment, opts)?;
    let frames = def.frames(trial);
    check_estimated(trial, model, segment, &frames)?;
    Ok(frames)
}

/// Step 1: the tentative frame of every segment in every frame.
pub fn tentative_frames(
    trial: &Trial,
    model: &Model,
    opts: &FitOptions,
) -> Result<TentativeFrames, FitError> {
    check_trial(trial)?;
    check_structure(trial, model)?;
    check_markers(trial, model, 0..model.segments.len())?;
    let mut defs = Vec::with_capacity(model.segments.len());
    let mut warnings = Vec::new();
    for s in 0..model.segments.len() {
        let (def, w) = resolve_segment(trial, model, s, opts)?;
        defs.push(def);
        warnings.extend(w);
    }
    let segments: Vec<SegmentFrames> = if opts.parallel {
        defs.par_iter().map(|d| d.frames(trial)).collect()
    } else {
        defs.iter().map(|d| d.frames(trial)).collect()
    };
    for (s, frames) in segments.iter().enumerate() {
        check_estimated(trial, model, s, frames)?;
    }
    Ok(TentativeFrames {
        segments,
        methods: defs.iter().map(TentativeFrameDef::method).collect(),
        warnings,
    })
}

pub(crate) fn check_trial(trial: &Trial) -> Result<(), FitError> {
    if trial.n_frames() == 0 || trial.markers.n_markers() == 0 {
        return Err(FitError::EmptyTrial {
            source_name: trial.source_name(),
        });
    }
    Ok(())
}

/// [`FitError::SegmentNeverEstimated`] when the segment has no frame at all.
pub(crate) fn check_estimated(
    trial: &Trial,
    model: &Model,
    segment: usize,
    frames: &SegmentFrames,
) -> Result<(), FitError> {
    if frames.present() > 0 {
        return Ok(());
    }
    Err(FitError::SegmentNeverEstimated {
        source_name: trial.source_name(),
        segment: model.segments[segment].name.clone(),
        frames: trial.n_frames(),
        reason: most_frequent_reason(frames, trial.markers.labels()),
    })
}

fn most_frequent_reason(frames: &SegmentFrames, labels: &[String]) -> String {
    let mut counts: HashMap<MissingReason, usize> = HashMap::new();
    for (_, r) in frames.missing() {
        *counts.entry(r).or_default() += 1;
    }
    counts
        .into_iter()
        .max_by_key(|(r, c)| (*c, std::cmp::Reverse(format!("{r:?}"))))
        .map_or_else(|| "no frames".into(), |(r, _)| r.describe(labels))
}
