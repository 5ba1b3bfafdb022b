//! The fit: Step 1 (tentative frames, [`super::tentative`]), Step 2 (joint vectors,
//! [`super::joint_geometry`](mod@super::joint_geometry)), the connected chain ([`super::chain`]) and v-marker validation
//! ([`super::vmarkers`]), from a [`Trial`] whose labels are already the model's marker names
//! (see [`linkfit_data::model::labels::apply`]); [`Fit`] is what it finds.
//!
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use linkfit_core::simulate::{simulate, SimOptions};
//! let sim = simulate(&SimOptions { frames: 300, ..SimOptions::default() })?;
//! let model = linkfit_data::model::builtin::paper_right_leg();
//! let fit = linkfit_core::estimate::fit(&sim.trial, &model, &Default::default())?;
//! for j in &fit.joints {
//!     println!("{}: residual {:.1} mm", j.name, j.solution.residual_rms_m * 1e3);
//! }
//! # Ok(()) }
//! ```

use nalgebra::Vector3;

use super::chain::{joint_centres, link_poses_in_place, segment_length, ChainJoint};
use super::error::FitError;
use super::frames::{MissingReason, Pose, SegmentFrames};
use super::joint_geometry::joint_geometry;
use super::joints::JointSolution;
use super::options::FitOptions;
use super::points::sample;
use super::stats::ErrorStats;
use super::tentative::{tentative_frames, TentativeFrames};
use super::vmarkers::{compute_vmarkers, VMarker};
use super::warning::Warning;
use linkfit_data::model::{FrameChoice, Model};
use linkfit_data::trial::Trial;

/// The fitted segment: its link poses and length.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentFit {
    /// Segment name.
    pub name: String,
    /// The Step-1 method used.
    pub method: FrameChoice,
    /// Link poses (global, m): the posture is the tentative frame's `A'`, the origin `O(t)` of
    /// Eq. 4–5. Missing frames carry their Step-1 reason, or
    /// [`MissingReason::ParentLinkMissing`].
    pub link: SegmentFrames,
    /// `|r_um - r_un|` (m) between the proximal joint and the first distal joint; `None` for
    /// the root or a leaf.
    pub length_m: Option<f64>,
}

/// The fitted joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointFit {
    /// Joint name.
    pub name: String,
    /// Parent segment index.
    pub parent: usize,
    /// Child segment index.
    pub child: usize,
    /// Joint vectors and diagnostics (Step 2).
    pub solution: JointSolution,
    /// Joint-centre trajectory `j_n(t)` (global, m).
    pub centres: Vec<Option<Vector3<f64>>>,
}

/// A run of consecutive frames in which a segment has no frame for the same reason.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissingRun {
    /// Segment index.
    pub segment: usize,
    /// The reason.
    pub reason: MissingReason,
    /// First frame (0-based) of the run.
    pub first: usize,
    /// Last frame (0-based, inclusive).
    pub last: usize,
}

/// A fitted trial: see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The model's name.
    pub model: String,
    /// The trial's source.
    pub source: String,
    /// Frames in the trial.
    pub n_frames: usize,
    /// Point rate (Hz).
    pub point_rate_hz: f64,
    /// The file's number of the trial's first frame (frame `t` here is file frame
    /// `first_frame + t`).
    pub first_frame: u32,
    /// The trial's marker labels (reasons refer to them by index).
    pub labels: Vec<String>,
    /// Segments, in the model's order.
    pub segments: Vec<SegmentFit>,
    /// Joints, in the model's order.
    pub joints: Vec<JointFit>,
    /// V-markers (empty when not computed), segment by segment in the model's marker order.
    pub vmarkers: Vec<VMarker>,
    /// Per segment, v-marker errors pooled over its markers.
    pub segment_vmarker_stats: Vec<ErrorStats>,
    /// Warnings, in the order they arose.
    pub warnings: Vec<Warning>,
}

impl Fit {
    /// Time (s) of frame `t` from the start of the trial.
    pub fn time_s(&self, t: usize) -> f64 {
        t as f64 / self.point_rate_hz
    }

    /// The frames without a link pose, as runs per segment.
    pub fn missing_runs(&self) -> Vec<MissingRun> {
        let mut runs: Vec<MissingRun> = Vec::new();
        for (s, seg) in self.segments.iter().enumerate() {
            for (t, reason) in seg.link.missing() {
                match runs.last_mut() {
                    Some(r) if r.segment == s && r.reason == reason && r.last + 1 == t => {
                        r.last = t
                    }
                    _ => runs.push(MissingRun {
                        segment: s,
                        reason,
                        first: t,
                        last: t,
                    }),
                }
            }
        }
        runs
    }
}

/// The whole fit: Step 1, Step 2, the connected chain, segment lengths, joint-centre
/// trajectories and (unless `opts.vmarkers` is false) v-markers.
pub fn fit(trial: &Trial, model: &Model, opts: &FitOptions) -> Result<Fit, FitError> {
    let tentative = tentative_frames(trial, model, opts)?;
    let (solutions, joint_warnings) = joint_geometry(trial, model, &tentative, opts)?;
    Ok(fit_from_geometry(
        trial,
        model,
        tentative,
        solutions,
        joint_warnings,
        opts,
    ))
}

/// The rest of the fit once Steps 1 and 2 are done, however they were done (the trial's own
/// Step 2, or joint vectors from a subject file): the connected chain, segment lengths,
/// joint-centre trajectories and (unless `opts.vmarkers` is false) v-markers. `solutions` are
/// in the model's joint order; `joint_warnings` come after the tentative frames' warnings.
pub fn fit_from_geometry(
    trial: &Trial,
    model: &Model,
    tentative: TentativeFrames,
    solutions: Vec<JointSolution>,
    joint_warnings: Vec<Warning>,
    opts: &FitOptions,
) -> Fit {
    let chain_joints = ChainJoint::of_model(model, &solutions);
    let TentativeFrames {
        segments: mut links,
        methods,
        mut warnings,
    } = tentative;
    link_poses_in_place(&mut links, &chain_joints);
    warnings.extend(joint_warnings);
    for s in &model.segments {
        let absent: Vec<String> = s
            .optional
            .iter()
            .filter(|m| trial.markers.index_of(m).is_none())
            .cloned()
            .collect();
        if !absent.is_empty() {
            warnings.push(Warning::OptionalMarkersAbsent {
                segment: s.name.clone(),
                markers: absent,
            });
        }
    }
    let n_frames = trial.n_frames();
    for (s, l) in model.segments.iter().zip(&links) {
        let missing = l.n_missing();
        if missing > 0 {
            warnings.push(Warning::FramesMissing {
                segment: s.name.clone(),
                frames: missing,
                of: n_frames,
            });
        }
    }
    let joints: Vec<JointFit> = model
        .joints
        .iter()
        .zip(solutions)
        .map(|(j, solution)| JointFit {
            name: j.name.clone(),
            parent: j.parent,
            child: j.child,
            centres: joint_centres(&links[j.parent], &links[j.child], &solution.r_parent),
            solution,
        })
        .collect();
    let segments: Vec<SegmentFit> = model
        .segments
        .iter()
        .enumerate()
        .zip(links)
        .map(|((i, s), link)| {
            let proximal = joints.iter().find(|j| j.child == i);
            let distal = joints.iter().find(|j| j.parent == i);
            SegmentFit {
                name: s.name.clone(),
                method: methods[i],
                link,
                length_m: match (proximal, distal) {
                    (Some(p), Some(d)) => {
                        Some(segment_length(&p.solution.r_child, &d.solution.r_parent))
                    }
                    _ => None,
                },
            }
        })
        .collect();
    let (vmarkers, segment_vmarker_stats) = if opts.vmarkers {
        compute_vmarkers(trial, model, &segments, opts.parallel)
    } else {
        (Vec::new(), Vec::new())
    };
    Fit {
        model: model.name.clone(),
        source: trial.source.clone(),
        n_frames,
        point_rate_hz: trial.point_rate_hz,
        first_frame: trial.first_frame,
        labels: trial.markers.labels().to_vec(),
        segments,
        joints,
        vmarkers,
        segment_vmarker_stats,
        warnings,
    }
}

/// The global position (m) of marker `label` in frame `t` of `trial`, if present: a helper for
/// callers comparing fitted centres with landmarks.
pub fn marker_position(trial: &Trial, label: &str, t: usize) -> Option<Vector3<f64>> {
    let i = trial.markers.index_of(label)?;
    let n = trial.markers.n_markers();
    sample(trial.markers.raw_metres().get(t * n..(t + 1) * n)?, i)
}

/// The link pose of segment `s` in frame `t`, if any (global, m).
pub fn link_pose(fit: &Fit, s: usize, t: usize) -> Option<Pose> {
    fit.segments.get(s)?.link.pose(t).copied()
}
