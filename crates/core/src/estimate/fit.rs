//! The fit pipeline: Step 1 (tentative frames), Step 2 (joint vectors), the connected chain,
//! and v-marker validation, from a [`Trial`] whose labels are already the model's marker names
//! (see [`linkfit_data::model::labels::apply`]).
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

use std::collections::HashMap;

use nalgebra::Vector3;
use rayon::prelude::*;

use super::chain::{segment_length, ChainJoint};
use super::frames::{
    resolve_triad, sample, triangle_shape, ClusterReference, MissingReason, PointIdx, Pose,
    ResolvedFrame, SegmentFrames,
};
use super::joints::{solve_joint, FreeDirectionFix, JointAccumulator, JointSolution};
use super::vmarkers::{pooled, vmarker, ErrorStats, VMarker};
use linkfit_data::model::{FrameChoice, FrameMethod, Model, Point};
use linkfit_data::trial::Trial;

/// The one threshold (m) of the fragile-triad check, used by the fit
/// ([`FitOptions::fragile_triad_m`]) and the model check
/// ([`linkfit_data::model::check::triad_conditions`]): a triad is fragile when its mean triangle's
/// incenter lies closer than this to its centroid (x' is the direction between the two) or its
/// smallest altitude is below it (z' is the normal of a nearly flat triangle). 10 mm: with 1 mm
/// marker noise, the direction between two points 10 mm apart swings by a few degrees, which
/// moves a joint centre 10 cm from the origin by about 5 mm; the paper's pelvis triad (about
/// 8 mm) is below it, every other triad of the paper's model (over 30 mm) far above.
pub const FRAGILE_TRIAD_M: f64 = 0.01;

/// Options of [`fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Override the model's frame method for every segment.
    pub frames: Option<FrameChoice>,
    /// A direction of a joint centre is weakly determined when a perturbation as large as the
    /// observed Eq.-3 residual could shift the centre along it by more than this (m); the
    /// model's prior then fixes it (see [`solve_joint`]). Default 0.05 m.
    pub undetermined_bound_m: f64,
    /// Warn when a joint vector is longer than this (m): no segment's markers sit half a metre
    /// from its joints. Default 0.5 m.
    pub far_centre_m: f64,
    /// Warn about a triad whose mean triangle has its incenter this close to its centroid, or
    /// its smallest altitude this small (m). Default [`FRAGILE_TRIAD_M`].
    pub fragile_triad_m: f64,
    /// Compute v-markers (an extra pass over the trial). Default true.
    pub vmarkers: bool,
    /// Use rayon across segments and joints. Default true.
    pub parallel: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            frames: None,
            undetermined_bound_m: 0.05,
            far_centre_m: 0.5,
            fragile_triad_m: FRAGILE_TRIAD_M,
            vmarkers: true,
            parallel: true,
        }
    }
}

/// Why a fit failed: each names the trial's source and what is wrong.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    /// The trial has no frames.
    #[error("{source_name}: the trial has no frames")]
    EmptyTrial {
        /// The trial's source.
        source_name: String,
    },
    /// Model markers are not among the trial's labels.
    #[error("{source_name}: model {model} needs markers absent from the trial: {} (use --map to rename the file's labels)", markers.join(", "))]
    MarkersAbsent {
        /// The trial's source.
        source_name: String,
        /// The model's name.
        model: String,
        /// The absent markers (model names).
        markers: Vec<String>,
    },
    /// The model's structure cannot be fitted (it should have been caught when loading).
    #[error("{source_name}: model {model}: {msg}")]
    InvalidModel {
        /// The trial's source.
        source_name: String,
        /// The model's name.
        model: String,
        /// What is wrong.
        msg: String,
    },
    /// A segment has no tentative frame in any frame.
    #[error(
        "{source_name}: segment {segment} has no frame in any of the {frames} frames ({reason})"
    )]
    SegmentNeverEstimated {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// Frames in the trial.
        frames: usize,
        /// The most frequent reason.
        reason: String,
    },
    /// No frame has both segments of a joint.
    #[error("{source_name}: joint {joint}: segments {parent} and {child} never have frames at the same time")]
    NoCommonFrames {
        /// The trial's source.
        source_name: String,
        /// The joint.
        joint: String,
        /// Its parent segment.
        parent: String,
        /// Its child segment.
        child: String,
    },
}

/// Something the user should know about a fit that did not stop it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Warning {
    /// A triad's mean triangle is close to equilateral or to a line.
    FragileTriad {
        /// The segment.
        segment: String,
        /// Incenter–centroid distance of the mean triangle (m).
        incenter_centroid_m: f64,
        /// Smallest altitude of the mean triangle (m).
        min_altitude_m: f64,
    },
    /// A joint centre was undetermined along some direction(s), fixed from a prior or the
    /// midpoint of the frames' origins.
    Undetermined {
        /// The joint.
        joint: String,
        /// Free directions in the parent's tentative frame (unit vectors).
        axes_parent: Vec<[f64; 3]>,
        /// Worst-case shift (m) along each from a perturbation as large as the residual
        /// (`null` in JSON when numerically free).
        shift_bound_m: Vec<f64>,
        /// `prior mid(LE, ME)` or `midpoint of the frames' origins`.
        fixed_by: String,
        /// The model named a prior, but its markers were never present with both frames.
        prior_unavailable: bool,
    },
    /// A joint centre is weakly determined along some direction(s) and the model names no
    /// prior to fix them: the data's solution is kept.
    WeaklyDetermined {
        /// The joint.
        joint: String,
        /// The directions in the parent's tentative frame (unit vectors).
        axes_parent: Vec<[f64; 3]>,
        /// Worst-case shift (m) along each from a perturbation as large as the residual.
        shift_bound_m: Vec<f64>,
    },
    /// A joint vector is implausibly long.
    FarCentre {
        /// The joint.
        joint: String,
        /// The segment whose frame the vector is in.
        segment: String,
        /// Its length (m).
        distance_m: f64,
    },
    /// Some of a cluster segment's markers are never present together with the others and were
    /// left out of its reference shape.
    ClusterMarkersUnused {
        /// The segment.
        segment: String,
        /// The markers left out.
        markers: Vec<String>,
    },
    /// A segment's frame is missing in some frames.
    FramesMissing {
        /// The segment.
        segment: String,
        /// Frames without a link pose.
        frames: usize,
        /// Frames in the trial.
        of: usize,
    },
}

impl Warning {
    /// The joint the warning is about, if any.
    pub fn joint(&self) -> Option<&str> {
        match self {
            Warning::Undetermined { joint, .. }
            | Warning::WeaklyDetermined { joint, .. }
            | Warning::FarCentre { joint, .. } => Some(joint),
            _ => None,
        }
    }
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::FragileTriad {
                segment,
                incenter_centroid_m,
                min_altitude_m,
            } => write!(
                f,
                "segment {segment}: fragile triad (incenter {:.1} mm from the centroid, smallest altitude {:.1} mm): marker noise swings its x' axis; the cluster method (--frames cluster) is more robust",
                incenter_centroid_m * 1e3,
                min_altitude_m * 1e3
            ),
            Warning::Undetermined {
                joint,
                axes_parent,
                shift_bound_m,
                fixed_by,
                prior_unavailable,
            } => {
                write!(f, "joint {joint}: centre undetermined along")?;
                for (a, b) in axes_parent.iter().zip(shift_bound_m) {
                    write!(f, " ({:.2}, {:.2}, {:.2})", a[0], a[1], a[2])?;
                    if b.is_finite() {
                        write!(f, " [could shift {:.1} cm]", b * 100.0)?;
                    } else {
                        write!(f, " [no information]")?;
                    }
                }
                write!(f, " (parent's tentative frame); fixed by the {fixed_by}")?;
                if *prior_unavailable {
                    write!(f, " (the model's prior was unavailable)")?;
                }
                Ok(())
            }
            Warning::WeaklyDetermined {
                joint,
                axes_parent,
                shift_bound_m,
            } => {
                write!(f, "joint {joint}: centre weakly determined along")?;
                for (a, b) in axes_parent.iter().zip(shift_bound_m) {
                    write!(
                        f,
                        " ({:.2}, {:.2}, {:.2}) [could shift {:.1} cm]",
                        a[0],
                        a[1],
                        a[2],
                        b * 100.0
                    )?;
                }
                write!(f, " (parent's tentative frame); no prior in the model to fix it")
            }
            Warning::FarCentre {
                joint,
                segment,
                distance_m,
            } => write!(
                f,
                "joint {joint}: centre {:.2} m from the origin of {segment}'s tentative frame",
                distance_m
            ),
            Warning::ClusterMarkersUnused { segment, markers } => write!(
                f,
                "segment {segment}: markers {} never present with the others, not used",
                markers.join(", ")
            ),
            Warning::FramesMissing {
                segment,
                frames,
                of,
            } => write!(f, "segment {segment}: no pose in {frames} of {of} frames"),
        }
    }
}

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
            for &(t, reason) in &seg.link.missing {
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

fn check_structure(trial: &Trial, model: &Model) -> Result<usize, FitError> {
    let invalid = |msg: String| FitError::InvalidModel {
        source_name: trial.source_name(),
        model: model.name.clone(),
        msg,
    };
    let ns = model.segments.len();
    let roots: Vec<usize> = (0..ns)
        .filter(|&i| model.segments[i].parent.is_none())
        .collect();
    if roots.len() != 1 {
        return Err(invalid(format!("{} root segments (need one)", roots.len())));
    }
    let mut connected = vec![false; ns];
    connected[roots[0]] = true;
    for j in &model.joints {
        if j.parent >= ns || j.child >= ns {
            return Err(invalid(format!("joint {} names no segment", j.name)));
        }
        if !connected[j.parent] || connected[j.child] {
            return Err(invalid(format!(
                "joint {}: parent {} must precede child {} in the tree",
                j.name, model.segments[j.parent].name, model.segments[j.child].name
            )));
        }
        connected[j.child] = true;
    }
    if let Some(s) = connected.iter().position(|c| !c) {
        return Err(invalid(format!(
            "segment {} is joined to no parent",
            model.segments[s].name
        )));
    }
    Ok(roots[0])
}

fn resolve_segments(
    trial: &Trial,
    model: &Model,
    opts: &FitOptions,
) -> Result<(Vec<ResolvedFrame>, Vec<Warning>), FitError> {
    let mut absent: Vec<String> = Vec::new();
    for s in &model.segments {
        let mut names: Vec<&str> = s.markers.iter().map(|m| m.as_str()).collect();
        if let FrameMethod::Triad(points) = &s.frame {
            names.extend(points.iter().flat_map(|p| model.point_markers(p)));
        }
        for m in names {
            if trial.markers.index_of(m).is_none() && !absent.iter().any(|a| a == m) {
                absent.push(m.to_string());
            }
        }
    }
    if !absent.is_empty() {
        return Err(FitError::MarkersAbsent {
            source_name: trial.source_name(),
            model: model.name.clone(),
            markers: absent,
        });
    }
    let mut warnings = Vec::new();
    let mut resolved = Vec::new();
    for s in &model.segments {
        let choice = opts.frames.unwrap_or(match s.frame {
            FrameMethod::Triad(_) => FrameChoice::Triad,
            FrameMethod::Cluster => FrameChoice::Cluster,
        });
        let indices: Vec<usize> = s
            .markers
            .iter()
            .filter_map(|m| trial.markers.index_of(m))
            .collect();
        let r = match choice {
            FrameChoice::Triad => {
                let method = match &s.frame {
                    FrameMethod::Triad(_) => s.frame.clone(),
                    FrameMethod::Cluster if s.markers.len() >= 3 => FrameMethod::Triad([
                        Point::Marker(s.markers[0].clone()),
                        Point::Marker(s.markers[1].clone()),
                        Point::Marker(s.markers[2].clone()),
                    ]),
                    FrameMethod::Cluster => {
                        return Err(FitError::InvalidModel {
                            source_name: trial.source_name(),
                            model: model.name.clone(),
                            msg: format!("segment {} has fewer than 3 markers", s.name),
                        })
                    }
                };
                match resolve_triad(&method, trial, model) {
                    Some(Ok(p)) => {
                        if let Some(w) = triad_check(trial, &s.name, &p, opts.fragile_triad_m) {
                            warnings.push(w);
                        }
                        ResolvedFrame::Triad(Box::new(p))
                    }
                    _ => unreachable_absent(trial, model, &s.name)?,
                }
            }
            FrameChoice::Cluster => {
                if indices.len() < 3 {
                    return Err(FitError::InvalidModel {
                        source_name: trial.source_name(),
                        model: model.name.clone(),
                        msg: format!(
                            "segment {} has {} markers; the cluster method needs 3 or more",
                            s.name,
                            indices.len()
                        ),
                    });
                }
                let subset = cluster_subset(trial, &indices);
                let unused: Vec<String> = indices
                    .iter()
                    .filter(|i| !subset.contains(i))
                    .map(|&i| trial.markers.labels()[i].clone())
                    .collect();
                if !unused.is_empty() && subset.len() >= 3 {
                    warnings.push(Warning::ClusterMarkersUnused {
                        segment: s.name.clone(),
                        markers: unused,
                    });
                }
                match ClusterReference::from_trial(trial, &subset) {
                    Some(r) => ResolvedFrame::Cluster(r),
                    None => {
                        return Err(FitError::SegmentNeverEstimated {
                            source_name: trial.source_name(),
                            segment: s.name.clone(),
                            frames: trial.n_frames(),
                            reason: "no frame with 3 or more non-collinear cluster markers".into(),
                        })
                    }
                }
            }
        };
        resolved.push(r);
    }
    Ok((resolved, warnings))
}

/// Only reached if a triad names a marker that the absent-marker check missed (it cannot).
fn unreachable_absent(
    trial: &Trial,
    model: &Model,
    segment: &str,
) -> Result<ResolvedFrame, FitError> {
    Err(FitError::InvalidModel {
        source_name: trial.source_name(),
        model: model.name.clone(),
        msg: format!("segment {segment}: the triad's points cannot be resolved"),
    })
}

/// The cluster markers to use: those present in the frame that has the most of them (the
/// first such frame), so that the reference shape can be built from frames with all of them.
fn cluster_subset(trial: &Trial, indices: &[usize]) -> Vec<usize> {
    let n = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    let mut best: (usize, usize) = (0, usize::MAX);
    for t in 0..trial.n_frames() {
        let c = indices
            .iter()
            .filter(|&&m| !raw[t * n + m][0].is_nan())
            .count();
        if c > best.0 || best.1 == usize::MAX {
            best = (c, t);
        }
        if c == indices.len() {
            break;
        }
    }
    if best.1 == usize::MAX {
        return Vec::new();
    }
    let t = best.1;
    indices
        .iter()
        .copied()
        .filter(|&m| !raw[t * n + m][0].is_nan())
        .collect()
}

/// The fragile-triad check of one segment's triad `points` on `trial` (labels already the
/// model's names): a [`Warning::FragileTriad`] when the mean triangle (mean side lengths over
/// up to 2000 evenly spread frames where its points are present) has its incenter closer than
/// `threshold_m` to its centroid or its smallest altitude below it (see [`FRAGILE_TRIAD_M`]).
/// `None` when the triad is sound, or when its points never exist together or are not in the
/// trial (the fit reports those as missing frames or absent markers).
pub fn fragile_triad(
    trial: &Trial,
    segment: &str,
    points: &[Point; 3],
    threshold_m: f64,
) -> Option<Warning> {
    let [a, b, c] = points;
    let resolved = [
        PointIdx::resolve(a, trial).ok()?,
        PointIdx::resolve(b, trial).ok()?,
        PointIdx::resolve(c, trial).ok()?,
    ];
    triad_check(trial, segment, &resolved, threshold_m)
}

/// [`fragile_triad`] on resolved points.
fn triad_check(
    trial: &Trial,
    segment: &str,
    points: &[PointIdx; 3],
    threshold_m: f64,
) -> Option<Warning> {
    let n = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    let step = trial.n_frames().div_ceil(2000).max(1);
    let (mut sa, mut sb, mut sc, mut k) = (0.0, 0.0, 0.0, 0usize);
    for t in (0..trial.n_frames()).step_by(step) {
        let f = &raw[t * n..(t + 1) * n];
        if let (Ok(p1), Ok(p2), Ok(p3)) = (points[0].eval(f), points[1].eval(f), points[2].eval(f))
        {
            sa += (p2 - p3).norm();
            sb += (p1 - p3).norm();
            sc += (p1 - p2).norm();
            k += 1;
        }
    }
    if k == 0 {
        return None;
    }
    let k = k as f64;
    let shape = triangle_shape(sa / k, sb / k, sc / k);
    let (ic, alt) = shape.map_or((0.0, 0.0), |s| (s.incenter_centroid_m, s.min_altitude_m));
    (ic < threshold_m || alt < threshold_m).then(|| Warning::FragileTriad {
        segment: segment.to_string(),
        incenter_centroid_m: ic,
        min_altitude_m: alt,
    })
}

/// Step 1: the tentative frame of every segment in every frame.
pub fn tentative_frames(
    trial: &Trial,
    model: &Model,
    opts: &FitOptions,
) -> Result<TentativeFrames, FitError> {
    if trial.n_frames() == 0 || trial.markers.n_markers() == 0 {
        return Err(FitError::EmptyTrial {
            source_name: trial.source_name(),
        });
    }
    check_structure(trial, model)?;
    let (resolved, warnings) = resolve_segments(trial, model, opts)?;
    let segments: Vec<SegmentFrames> = if opts.parallel {
        resolved.par_iter().map(|r| r.frames(trial)).collect()
    } else {
        resolved.iter().map(|r| r.frames(trial)).collect()
    };
    for (s, frames) in model.segments.iter().zip(&segments) {
        if frames.present() == 0 {
            return Err(FitError::SegmentNeverEstimated {
                source_name: trial.source_name(),
                segment: s.name.clone(),
                frames: trial.n_frames(),
                reason: most_frequent_reason(frames, trial.markers.labels()),
            });
        }
    }
    Ok(TentativeFrames {
        segments,
        methods: resolved
            .iter()
            .map(|r| match r.method() {
                "triad" => FrameChoice::Triad,
                _ => FrameChoice::Cluster,
            })
            .collect(),
        warnings,
    })
}

fn most_frequent_reason(frames: &SegmentFrames, labels: &[String]) -> String {
    let mut counts: HashMap<MissingReason, usize> = HashMap::new();
    for (_, r) in &frames.missing {
        *counts.entry(*r).or_default() += 1;
    }
    counts
        .into_iter()
        .max_by_key(|(r, c)| (*c, std::cmp::Reverse(format!("{r:?}"))))
        .map_or_else(|| "no frames".into(), |(r, _)| r.describe(labels))
}

/// The Eq.-3 sums of one joint over the frames where both tentative frames exist, with the
/// prior point (when the model names one) in both frames.
pub fn accumulate_joint(
    trial: &Trial,
    parent: &SegmentFrames,
    child: &SegmentFrames,
    prior: Option<&Point>,
) -> JointAccumulator {
    let prior = prior.and_then(|p| PointIdx::resolve(p, trial).ok());
    accumulate_with(trial, parent, child, prior.as_ref())
}

/// [`accumulate_joint`] with the prior point resolved.
fn accumulate_with(
    trial: &Trial,
    parent: &SegmentFrames,
    child: &SegmentFrames,
    prior: Option<&PointIdx>,
) -> JointAccumulator {
    let n = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    let mut acc = JointAccumulator::default();
    for (t, (u, l)) in parent.poses.iter().zip(&child.poses).enumerate() {
        if let (Some(u), Some(l)) = (u, l) {
            acc.add(u, l);
            if let Some(p) = prior {
                if let Ok(x) = p.eval(&raw[t * n..(t + 1) * n]) {
                    acc.add_prior(u, l, &x);
                }
            }
        }
    }
    acc
}

/// Step 2 for every joint: the joint vectors, their diagnostics and warnings.
pub fn joint_geometry(
    trial: &Trial,
    model: &Model,
    tentative: &TentativeFrames,
    opts: &FitOptions,
) -> Result<(Vec<JointSolution>, Vec<Warning>), FitError> {
    // A joint whose centre is a point of its child's triad (`joint(NAME)`, a regression's
    // centre): accumulated with that centre as its "prior", to pin the solution to it below.
    let pinned = |j: &linkfit_data::model::Joint| -> Option<PointIdx> {
        let point = Point::Joint(j.name.clone());
        match &model.segments[j.child].frame {
            FrameMethod::Triad(points) if points.contains(&point) => {
                PointIdx::resolve_in(&point, trial, model).ok()
            }
            _ => None,
        }
    };
    let accumulate = |j: &linkfit_data::model::Joint| match pinned(j) {
        Some(centre) => (
            true,
            accumulate_with(
                trial,
                &tentative.segments[j.parent],
                &tentative.segments[j.child],
                Some(&centre),
            ),
        ),
        None => (
            false,
            accumulate_joint(
                trial,
                &tentative.segments[j.parent],
                &tentative.segments[j.child],
                j.prior.as_ref(),
            ),
        ),
    };
    let accs: Vec<(bool, JointAccumulator)> = if opts.parallel {
        model.joints.par_iter().map(accumulate).collect()
    } else {
        model.joints.iter().map(accumulate).collect()
    };
    let mut solutions = Vec::new();
    let mut warnings = Vec::new();
    for (j, (pinned, acc)) in model.joints.iter().zip(&accs) {
        let prior_name = j.prior.as_ref().map(|p| p.to_string());
        let solved = solve_joint(acc, prior_name.as_deref(), opts.undetermined_bound_m);
        let solved = match solved {
            Some(sol) if *pinned => pin_to_centre(sol, acc),
            s => s,
        };
        let Some(sol) = solved else {
            return Err(FitError::NoCommonFrames {
                source_name: trial.source_name(),
                joint: j.name.clone(),
                parent: model.segments[j.parent].name.clone(),
                child: model.segments[j.child].name.clone(),
            });
        };
        if let Some(u) = &sol.undetermined {
            warnings.push(Warning::Undetermined {
                joint: j.name.clone(),
                axes_parent: u.axes_parent.iter().map(|a| [a.x, a.y, a.z]).collect(),
                shift_bound_m: u.shift_bound_m.clone(),
                fixed_by: match &u.fixed_by {
                    FreeDirectionFix::Prior(p) => format!("prior {p}"),
                    FreeDirectionFix::OriginsMidpoint => "midpoint of the frames' origins".into(),
                },
                prior_unavailable: u.prior_unavailable,
            });
        }
        if !sol.weak.is_empty() {
            warnings.push(Warning::WeaklyDetermined {
                joint: j.name.clone(),
                axes_parent: sol.weak.iter().map(|(a, _)| [a.x, a.y, a.z]).collect(),
                shift_bound_m: sol.weak.iter().map(|(_, b)| *b).collect(),
            });
        }
        for (seg, r) in [(j.parent, sol.r_parent), (j.child, sol.r_child)] {
            if r.norm() > opts.far_centre_m {
                warnings.push(Warning::FarCentre {
                    joint: j.name.clone(),
                    segment: model.segments[seg].name.clone(),
                    distance_m: r.norm(),
                });
            }
        }
        solutions.push(sol);
    }
    Ok((solutions, warnings))
}

/// Step 2 for a joint whose centre is a point of its child's triad: the centre is known in every
/// frame (a regression's, see [`PointIdx::resolve_in`]), so Eq. 3 is solved with it given,
/// `r_un` and `r_ln` being its mean in the two tentative frames (constant when the regression
/// centre moves rigidly with both segments). The residual then measures how far the regression's
/// centre is from a point fixed in the child. `None` when the centre never exists with both
/// frames.
fn pin_to_centre(mut sol: JointSolution, acc: &JointAccumulator) -> Option<JointSolution> {
    if acc.n_prior == 0 {
        return None;
    }
    let k = acc.n_prior as f64;
    sol.r_parent = acc.prior_u / k;
    sol.r_child = acc.prior_l / k;
    let x = nalgebra::SVector::<f64, 6>::from_iterator(
        sol.r_parent.iter().chain(&sol.r_child).copied(),
    );
    sol.residual_rms_m = acc.mean_square_residual(&x).sqrt();
    sol.undetermined = None;
    sol.weak.clear();
    sol.centre_given = true;
    Some(sol)
}

/// The whole fit: Step 1, Step 2, the connected chain, segment lengths, joint-centre
/// trajectories and (unless `opts.vmarkers` is false) v-markers.
pub fn fit(trial: &Trial, model: &Model, opts: &FitOptions) -> Result<Fit, FitError> {
    let tentative = tentative_frames(trial, model, opts)?;
    let (solutions, joint_warnings) = joint_geometry(trial, model, &tentative, opts)?;
    let chain_joints: Vec<ChainJoint> = model
        .joints
        .iter()
        .zip(&solutions)
        .map(|(j, s)| ChainJoint {
            parent: j.parent,
            child: j.child,
            r_parent: s.r_parent,
            r_child: s.r_child,
        })
        .collect();
    let TentativeFrames {
        segments: mut links,
        methods,
        mut warnings,
    } = tentative;
    super::chain::link_poses_in_place(&mut links, &chain_joints);
    warnings.extend(joint_warnings);
    let n_frames = trial.n_frames();
    for (s, l) in model.segments.iter().zip(&links) {
        if !l.missing.is_empty() {
            warnings.push(Warning::FramesMissing {
                segment: s.name.clone(),
                frames: l.missing.len(),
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
            centres: super::chain::joint_centres(
                &links[j.parent],
                &links[j.child],
                &solution.r_parent,
            ),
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
    Ok(Fit {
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
    })
}

/// V-markers of every marker of every segment, and per-segment pooled statistics.
pub fn compute_vmarkers(
    trial: &Trial,
    model: &Model,
    segments: &[SegmentFit],
    parallel: bool,
) -> (Vec<VMarker>, Vec<ErrorStats>) {
    let jobs: Vec<(usize, usize)> = model
        .segments
        .iter()
        .enumerate()
        .flat_map(|(s, seg)| {
            seg.markers
                .iter()
                .filter_map(move |m| trial.markers.index_of(m).map(|i| (s, i)))
        })
        .collect();
    let one = |&(s, i): &(usize, usize)| vmarker(trial, i, s, &segments[s].link);
    let vms: Vec<VMarker> = if parallel {
        jobs.par_iter().map(one).collect()
    } else {
        jobs.iter().map(one).collect()
    };
    let stats = (0..model.segments.len())
        .map(|s| pooled(&vms.iter().filter(|v| v.segment == s).collect::<Vec<_>>()))
        .collect();
    (vms, stats)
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
    fit.segments.get(s)?.link.poses.get(t).copied().flatten()
}
