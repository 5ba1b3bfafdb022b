//! Step 3: anatomical frames, a stage after [`fit`](super::fit()): from a [`Fit`]
//! ([`anatomical_kinematics`]) or from link poses and joint vectors alone
//! ([`kinematics_from_links`]).
//!
//! Each segment with an anatomical frame in the model ([`AnatomicalFrameDef`]) gets a constant
//! transform from its link frame (the tentative frame's axes `A'`, at the origin of Eq. 4–5) to
//! its anatomical frame. The transform is computed once per trial: every named point of the
//! definition — a marker or landmark, a midpoint, a joint centre — is expressed in the link frame
//! and averaged over the frames where both exist; the origin, the first axis `unit(to − from)`,
//! the second `orth(to − from)` and the third (right-handed) are then built from these mean
//! local points. A joint centre of Step 2 is constant in both of its segments' link frames
//! (`r_un`, `r_ln`), so it enters exactly; with `centre = "regression"` the regression's centre
//! is used instead ([`super::regression`]). The anatomical pose in frame t is then
//! `(O(t) + A(t) o_a, A(t) R_a)`.
//!
//! **Functional axes.** An axis of a definition may be a joint's calibrated functional axis
//! instead of a direction between two points (`{ axis = "z", functional = "knee", from = "ME",
//! to = "LE" }`): the hinge axis SARA found in the two segments' technical frames (a subject
//! file's, [`crate::subject`]), given here per joint as a [`JointAxis`]
//! ([`anatomical_kinematics_with_axes`]). It is a direction fixed in both segments, so it enters
//! the link frame exactly; `from -> to` only signs it (and must lie within
//! [`MAX_SIGN_ANGLE_DEG`] of it). With the thigh's and the shank's z both the knee's functional
//! axis, a knee that moves as a hinge turns about the z of both frames: its x-y-z angles are
//! flexion alone, whatever the epicondyle markers' placement. A model asking for a functional
//! axis that the fit was not given is an error ([`AnatomyError::FunctionalAxisMissing`]).
//!
//! **Per-frame frames, static offsets, a joint's own frames.** A per-frame definition is built
//! in every frame from its points instead; with a static offset
//! ([`super::static_offset`], resolved before Step 3 and given to
//! [`anatomical_kinematics_with_offsets`]) it is turned by that constant rotation. A joint with
//! its own `proximal_frame` / `distal_frame` (frames of points, built in every frame) takes
//! them for its angles instead of its segments' anatomical frames.
//!
//! Joint angles ([`super::angles`]) are those of the anatomical frames, in the sequence of
//! [`AnatomyOptions::sequence`]. A model without anatomical frames gives the same
//! [`Kinematics`] over the link frames ([`FrameKind::Tentative`]).

use nalgebra::{Matrix3, Vector3};

use super::angles::{relative_angles, JointAngles};
use super::chain::{joint_centres, ChainJoint};
use super::euler::Sequence;
use super::fit::Fit;
use super::frames::{Pose, SegmentFrames};
use super::points::PointIdx;
use super::regression::{hip_centre_from_points, pelvis_frame};
use linkfit_data::model::{
    AnatomicalFrameDef, Axis, AxisDef, HipRegression, Model, Point, RegressionMethod, Side,
};
use linkfit_data::trial::Trial;

/// Options of [`anatomical_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnatomyOptions {
    /// Euler sequence of the joint and segment angles (default x-y-z, the paper's).
    pub sequence: Sequence,
    /// A direction shorter than this (m) is degenerate (its two points coincide). Default 5 mm.
    pub min_direction_m: f64,
    /// A second direction within this angle (deg) of the first axis is degenerate. Default 5°.
    pub min_angle_deg: f64,
    /// Keep the link (tentative) frames even when the model has anatomical frames.
    pub tentative: bool,
}

impl Default for AnatomyOptions {
    fn default() -> Self {
        AnatomyOptions {
            sequence: Sequence::Xyz,
            min_direction_m: 0.005,
            min_angle_deg: 5.0,
            tentative: false,
        }
    }
}

/// The largest angle (degrees) allowed between a functional axis and the `from -> to`
/// direction that signs it: beyond it, the points do not say which way the axis points (a
/// marker swapped, or an axis of another joint).
pub const MAX_SIGN_ANGLE_DEG: f64 = 60.0;

/// A joint's functional (hinge) axis, fixed in both of its segments: unit vectors in the
/// parent's and the child's link (technical) frames, the same line in space in every frame
/// (e.g. a subject file's SARA axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAxis {
    /// Unit axis in the parent's link frame.
    pub axis_parent: Vector3<f64>,
    /// Unit axis in the child's link frame.
    pub axis_child: Vector3<f64>,
}

/// Which frames a [`Kinematics`] describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameKind {
    /// The anatomical frames of Step 3 (segments without a definition keep their link frame).
    Anatomical,
    /// The link frames (tentative axes, Eq. 4–5 origins).
    Tentative,
}

/// Why Step 3 failed: each names the trial, the segment and the point or axis concerned.
#[derive(Debug, thiserror::Error)]
pub enum AnatomyError {
    /// A point of an anatomical frame, or of a regression, never exists together with the
    /// segment's link frame.
    #[error("{source_name}: segment {segment}: {role} {point} is never available: {why}")]
    PointUnavailable {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// `origin`, `first axis (from)`, `regression r_asis`...
        role: String,
        /// The point, as written in the model.
        point: String,
        /// Why (a marker absent from the trial, never present with the frame).
        why: String,
    },
    /// A marker or landmark of an anatomical frame, or of a regression, is not in the trial: a
    /// landmark worn only in a static trial is reconstructed from a static calibration
    /// ([`super::calibration`]).
    #[error("{source_name}: segment {segment}: {point} is never available: marker {marker} is not in the trial; a landmark worn only in a static trial is reconstructed from a static calibration")]
    MarkerAbsent {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// The point's role and the point as written in the model: `origin FH`,
        /// `first axis (from) mid(LE, ME)`, `joint hip regression r_asis r-ASIS`...
        point: String,
        /// The marker absent from the trial.
        marker: String,
    },
    /// An anatomical frame definition is degenerate on this trial.
    #[error("{source_name}: segment {segment}: degenerate anatomical frame: {what}")]
    Degenerate {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// What is degenerate, with numbers.
        what: String,
    },
    /// An anatomical frame is defined by a joint's functional axis that the fit was not given
    /// (no subject file, or one that did not calibrate the joint as a hinge).
    #[error("{source_name}: segment {segment}: its anatomical {axis} axis is joint {joint}'s functional axis, which this fit does not have: calibrate joint {joint} with a functional trial in which it flexes (the subject file then holds its SARA axis) and fit with that subject file")]
    FunctionalAxisMissing {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// Its axis (`x`, `y`, `z`).
        axis: String,
        /// The joint whose functional axis is asked for.
        joint: String,
    },
    /// A segment's static offset has neither a static trial nor its measurements to come from.
    #[error("{source_name}: segment {segment}: its static offset is measured in a static trial, and none was given{measurements}")]
    StaticOffsetUnavailable {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
        /// `; nor were the measurements A, B that give it without one` (empty when the
        /// definition names none).
        measurements: String,
    },
    /// No frame of the static trial has both the segment's frame and its static offset's
    /// reference.
    #[error("static trial {source_name}: segment {segment}: its static offset needs a frame where both its frame and the reference exist; none has (the points of either are missing or degenerate in every frame)")]
    StaticOffsetNoFrame {
        /// The static trial's source.
        source_name: String,
        /// The segment.
        segment: String,
    },
    /// Step 3 of a model with a static offset was not given the resolved offset.
    #[error("{source_name}: segment {segment} has a static offset, and Step 3 was not given it (resolve the model's static offsets with a static trial or the subject's measurements first)")]
    StaticOffsetUnresolved {
        /// The trial's source.
        source_name: String,
        /// The segment.
        segment: String,
    },
    /// The fit does not belong to the model (segment or joint counts differ).
    #[error("{source_name}: the fit ({fit_model}) is not of model {model}")]
    FitMismatch {
        /// The trial's source.
        source_name: String,
        /// The fit's model.
        fit_model: String,
        /// The model given.
        model: String,
    },
    /// The link poses or joint vectors given do not match the model or the trial.
    #[error("{source_name}: model {model}: {what}")]
    LinksMismatch {
        /// The trial's source.
        source_name: String,
        /// The model given.
        model: String,
        /// What does not match, with the numbers.
        what: String,
    },
}

/// A segment's anatomical frame and poses.
#[derive(Debug, Clone, PartialEq)]
pub struct AnatomicalSegment {
    /// Segment name.
    pub name: String,
    /// The anatomical frame in the link frame (origin `o_a` in m, posture `R_a`: columns are the
    /// anatomical axes in link coordinates); `None` when the segment keeps its link frame.
    pub transform: Option<Pose>,
    /// Per frame, the anatomical pose (global, m), or the link pose without a transform.
    pub poses: SegmentFrames,
}

/// A hip-centre regression and how far Step 2's centre lies from it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RegressionReport {
    /// The joint.
    pub joint: String,
    /// The regression.
    pub method: RegressionMethod,
    /// Side.
    pub side: Side,
    /// Pelvic width (m).
    pub pelvic_width_m: f64,
    /// Pelvic depth (m).
    pub pelvic_depth_m: f64,
    /// The regression's centre in the pelvis link frame (m).
    pub centre_parent_m: [f64; 3],
    /// Step 2's centre `r_un` in the same frame (m).
    pub fit_centre_parent_m: [f64; 3],
    /// Their distance (m).
    pub distance_m: f64,
    /// Whether anatomical frames use the regression's centre.
    pub used_for_frames: bool,
}

/// The kinematics of Step 3: frames, joint angles, regressions.
#[derive(Debug, Clone, PartialEq)]
pub struct Kinematics {
    /// Which frames the poses and angles are of.
    pub frames: FrameKind,
    /// The Euler sequence of the angles.
    pub sequence: Sequence,
    /// Segments, in the model's order.
    pub segments: Vec<AnatomicalSegment>,
    /// Joints, in the model's order.
    pub joints: Vec<JointAngles>,
    /// Hip-centre regressions of the model's joints.
    pub regressions: Vec<RegressionReport>,
    /// The model's progression frame and the segment angles relative to it
    /// ([`linkfit_data::model::progression`]), when it states one.
    pub progression: Option<Progression>,
    /// The static offsets applied to the segments' frames ([`super::static_offset`]).
    pub static_offsets: Vec<super::static_offset::StaticOffset>,
}

/// The progression frame of a trial and the segment angles relative to it.
#[derive(Debug, Clone, PartialEq)]
pub struct Progression {
    /// The frame (columns: forward, up, right, each a lab axis; linkfit's anatomical
    /// convention), constant over the trial.
    pub frame: Matrix3<f64>,
    /// The angles, in the model's order.
    pub angles: Vec<ProgressionAngles>,
}

/// One segment's angles relative to the progression frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ProgressionAngles {
    /// The columns' name (`<name>_x`, `_y`, `_z`).
    pub name: String,
    /// The segment.
    pub segment: String,
    /// Per frame, the convention's three columns (rad), `None` where the segment's frame is
    /// missing.
    pub values: Vec<Option<[f64; 3]>>,
}

/// The progression frame of `def` over `trial` (the conventional model's rule,
/// [`super::cgm::progression_frame`], with the model's points and travel), and its angles.
fn progression(
    trial: &Trial,
    model: &Model,
    def: &linkfit_data::model::progression::ProgressionDef,
    segments: &[AnatomicalSegment],
) -> Result<Progression, AnatomyError> {
    // The rule takes lab Z as up: a lab with another vertical is turned to Z up for it
    // ([`super::vertical::lab_vertical`]) and the frame turned back.
    let turn = super::vertical::lab_vertical(trial, model)
        .and_then(|(up, _)| super::cgm::turn_to_z_up(&up));
    let turned = |v: Vector3<f64>| turn.map_or(v, |r| r * v);
    let idx = |m: &str, role: &str| {
        trial
            .markers
            .index_of(m)
            .ok_or_else(|| AnatomyError::MarkerAbsent {
                source_name: trial.source_name(),
                segment: "[progression]".into(),
                point: format!("{role} {m}"),
                marker: m.to_string(),
            })
    };
    let p = idx(&def.point, "point")?;
    let from: Vec<usize> = def
        .facing
        .from
        .iter()
        .map(|m| idx(m, "facing.from"))
        .collect::<Result<_, _>>()?;
    let to: Vec<usize> = def
        .facing
        .to
        .iter()
        .map(|m| idx(m, "facing.to"))
        .collect::<Result<_, _>>()?;
    let n = trial.n_frames();
    let travel: Vec<_> = (0..n)
        .map(|t| trial.markers.get(t, p).map(turned))
        .collect();
    let mean = |t: usize, ms: &[usize]| -> Option<Vector3<f64>> {
        let mut s = Vector3::zeros();
        for &m in ms {
            s += trial.markers.get(t, m)?;
        }
        Some(s / ms.len() as f64)
    };
    let facing: Vec<_> = (0..n)
        .map(|t| {
            let mut a = turned(mean(t, &to)? - mean(t, &from)?);
            a.z = 0.0;
            Some(a)
        })
        .collect();
    let rg = super::cgm::progression_frame_with(&travel, &facing, false, def.min_travel_m);
    let rg = turn.map_or(rg, |r| r.transpose() * rg);
    // Plug-in Gait's (forward, left, up) in linkfit's convention: (forward, up, right).
    let frame = super::cgm::to_design_axes(&rg, false);
    let lab = SegmentFrames {
        poses: vec![
            Ok(Pose {
                origin: Vector3::zeros(),
                rotation: frame,
            });
            n
        ],
    };
    let angles = def
        .angles
        .iter()
        .map(|a| {
            let seg = segments
                .iter()
                .find(|s| s.name == a.segment)
                .map(|s| &s.poses);
            ProgressionAngles {
                name: a.name.clone(),
                segment: a.segment.clone(),
                values: match seg {
                    Some(s) => super::angles::convention_angles(&lab, s, &a.clinical),
                    None => vec![None; n],
                },
            }
        })
        .collect();
    Ok(Progression { frame, angles })
}

/// Evaluates named points per frame, globally (m).
struct Points<'a> {
    trial: &'a Trial,
    model: &'a Model,
    /// Per segment, its link poses.
    links: &'a [&'a SegmentFrames],
    /// Per joint, its joint vectors.
    joints: &'a [ChainJoint],
    /// Per joint, the regression's centre in the parent's link frame, when used for frames.
    regression_local: Vec<Option<Vector3<f64>>>,
    /// Per joint, its functional axis, when given.
    functional: &'a [Option<JointAxis>],
}

/// The trajectory (global, m) of a marker or a midpoint of markers, or the marker absent.
fn marker_trajectory(trial: &Trial, p: &Point) -> Result<Vec<Option<Vector3<f64>>>, Unavailable> {
    let idx = PointIdx::resolve(p, trial).map_err(Unavailable::Absent)?;
    let k = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    Ok((0..trial.n_frames())
        .map(|t| idx.eval(&raw[t * k..(t + 1) * k]).ok())
        .collect())
}

/// A frame of points ([`AnatomicalFrameDef`] without joint centres or functional axes) built
/// in every frame of `trial` from its points' positions there: missing where a point is (the
/// reason names its first marker) or where the frame is degenerate. `owner` names it in
/// errors (a segment, `joint ankle proximal_frame`...).
pub(crate) fn frames_of_points(
    trial: &Trial,
    def: &AnatomicalFrameDef,
    owner: &str,
    opts: &AnatomyOptions,
) -> Result<SegmentFrames, AnatomyError> {
    use super::frames::MissingReason;
    let source_name = trial.source_name();
    let named = named_points(def);
    let series: Vec<Vec<Option<Vector3<f64>>>> = named
        .iter()
        .map(|(role, p)| {
            marker_trajectory(trial, p)
                .map_err(|u| u.into_error(source_name.clone(), owner, role, p))
        })
        .collect::<Result<_, _>>()?;
    let degenerate = |what: String| AnatomyError::Degenerate {
        source_name: source_name.clone(),
        segment: owner.to_string(),
        what,
    };
    let no_axis = |_: &AxisDef, _: &str| -> Result<Vector3<f64>, AnatomyError> {
        Err(degenerate(
            "a frame of points has no functional axis".into(),
        ))
    };
    let marker_of = |p: &Point| p.markers().first().and_then(|m| trial.markers.index_of(m));
    let poses = (0..trial.n_frames())
        .map(|t| {
            let at = points_in_frame(&series, &named, t, &marker_of)?;
            let local = |role: &str, _p: &Point| Ok(at_role(&named, &at, role));
            build_frame(def, &local, &no_axis, &degenerate, opts)
                .map_err(|_| MissingReason::Collinear)
        })
        .collect();
    Ok(SegmentFrames { poses })
}

/// Why a named point has no position in a link frame.
enum Unavailable {
    /// A marker it is made of is not in the trial.
    Absent(String),
    /// Something else, in a sentence.
    Other(String),
}

impl Unavailable {
    /// The error naming the trial, the segment (or other owner) and the point in its role.
    fn into_error(self, source_name: String, segment: &str, role: &str, p: &Point) -> AnatomyError {
        match self {
            Unavailable::Absent(marker) => AnatomyError::MarkerAbsent {
                source_name,
                segment: segment.to_string(),
                point: format!("{role} {p}"),
                marker,
            },
            Unavailable::Other(why) => AnatomyError::PointUnavailable {
                source_name,
                segment: segment.to_string(),
                role: role.to_string(),
                point: p.to_string(),
                why,
            },
        }
    }
}

impl Points<'_> {
    /// The functional axis that `d` names, in segment `s`'s link frame (unit), or the error
    /// naming the segment, the axis and the joint.
    fn local_axis(&self, s: usize, d: &AxisDef) -> Result<Vector3<f64>, AnatomyError> {
        let joint = d.functional.as_deref().unwrap_or_default();
        let missing = || AnatomyError::FunctionalAxisMissing {
            source_name: self.trial.source_name(),
            segment: self.model.segments[s].name.clone(),
            axis: d.axis.as_str().into(),
            joint: joint.into(),
        };
        let ji = self.model.joint_index(joint).ok_or_else(missing)?;
        let a = self
            .functional
            .get(ji)
            .copied()
            .flatten()
            .ok_or_else(missing)?;
        let mj = &self.model.joints[ji];
        let v = if mj.parent == s {
            a.axis_parent
        } else if mj.child == s {
            a.axis_child
        } else {
            return Err(missing());
        };
        v.try_normalize(1e-12).ok_or_else(missing)
    }

    /// The point's trajectory (global, m), or why it cannot have one.
    fn trajectory(&self, p: &Point) -> Result<Vec<Option<Vector3<f64>>>, Unavailable> {
        match p {
            Point::Joint(j) => {
                let ji = self
                    .model
                    .joint_index(j)
                    .ok_or_else(|| Unavailable::Other(format!("joint {j} is not in the model")))?;
                let joint = &self.joints[ji];
                let parent = self.links[joint.parent];
                if let Some(r) = self.regression_local[ji] {
                    return Ok(parent.iter().map(|p| p.map(|p| p.transform(&r))).collect());
                }
                Ok(joint_centres(
                    parent,
                    self.links[joint.child],
                    &joint.r_parent,
                ))
            }
            Point::Marker(_) | Point::Mid(_) => marker_trajectory(self.trial, p),
        }
    }

    /// The mean of point `p` in the link frame of segment `s` (m), or the error naming the
    /// segment (`segment`, the point's owner in messages), the role and the point.
    fn local_mean(
        &self,
        s: usize,
        p: &Point,
        segment: &str,
        role: &str,
    ) -> Result<Vector3<f64>, AnatomyError> {
        let traj = self
            .trajectory(p)
            .map_err(|u| u.into_error(self.trial.source_name(), segment, role, p))?;
        let mut sum = Vector3::zeros();
        let mut k = 0usize;
        for (pose, x) in self.links[s].iter().zip(&traj) {
            if let (Some(pose), Some(x)) = (pose, x) {
                sum += pose.local(x);
                k += 1;
            }
        }
        if k == 0 {
            return Err(Unavailable::Other(
                "never present in a frame where the segment has a pose".into(),
            )
            .into_error(self.trial.source_name(), segment, role, p));
        }
        Ok(sum / k as f64)
    }
}

/// A named point's mean position in a link frame (m), or the error naming it.
type LocalPoint<'a> = dyn Fn(&str, &Point) -> Result<Vector3<f64>, AnatomyError> + 'a;

/// A joint's functional axis in the segment's link frame (unit), or the error naming it.
type LocalAxis<'a> = dyn Fn(&AxisDef, &str) -> Result<Vector3<f64>, AnatomyError> + 'a;

/// The five points of a frame definition, each with the role errors name it by (`origin`,
/// `first axis (from)`...).
fn named_points(def: &AnatomicalFrameDef) -> [(&'static str, &Point); 5] {
    [
        ("origin", &def.origin),
        ("first axis (from)", &def.first.from),
        ("first axis (to)", &def.first.to),
        ("second axis (from)", &def.second.from),
        ("second axis (to)", &def.second.to),
    ]
}

/// The positions in frame `t` of a definition's five points (`named`, their trajectories
/// `series` in the same order), or why the frame has none: the first missing point's first
/// marker (`marker_of`), or [`MissingReason::Collinear`] for a point without markers.
fn points_in_frame(
    series: &[Vec<Option<Vector3<f64>>>],
    named: &[(&str, &Point); 5],
    t: usize,
    marker_of: &dyn Fn(&Point) -> Option<usize>,
) -> Result<[Vector3<f64>; 5], super::frames::MissingReason> {
    use super::frames::MissingReason;
    let mut at = [Vector3::zeros(); 5];
    for ((slot, s), (_, p)) in at.iter_mut().zip(series).zip(named) {
        *slot = s.get(t).copied().flatten().ok_or_else(|| {
            marker_of(p).map_or(MissingReason::Collinear, MissingReason::MarkerMissing)
        })?;
    }
    Ok(at)
}

/// The position `at` holds for the point playing `role` in `named` (the origin's for an
/// unknown role).
fn at_role(named: &[(&str, &Point); 5], at: &[Vector3<f64>; 5], role: &str) -> Vector3<f64> {
    let k = named.iter().position(|(r, _)| *r == role).unwrap_or(0);
    at[k]
}

/// The anatomical frame of a definition from mean local points (m, link frame) and, for an axis
/// that is a joint's functional axis, that axis in the link frame.
fn build_frame(
    def: &AnatomicalFrameDef,
    local: &LocalPoint<'_>,
    functional: &LocalAxis<'_>,
    degenerate: &dyn Fn(String) -> AnatomyError,
    opts: &AnatomyOptions,
) -> Result<Pose, AnatomyError> {
    let origin = local("origin", &def.origin)?;
    let dir = |role: &str, d: &AxisDef| -> Result<Vector3<f64>, AnatomyError> {
        let from = local(&format!("{role} axis (from)"), &d.from)?;
        let to = local(&format!("{role} axis (to)"), &d.to)?;
        let v = to - from;
        if v.norm().is_nan() || v.norm() < opts.min_direction_m {
            return Err(degenerate(format!(
                "{role} axis {}: {} and {} are only {:.1} mm apart (need {:.1} mm)",
                d.axis.as_str(),
                d.from,
                d.to,
                v.norm() * 1e3,
                opts.min_direction_m * 1e3
            )));
        }
        if d.functional.is_none() {
            return Ok(v);
        }
        let a = functional(d, role)?;
        let a = if a.dot(&v) < 0.0 { -a } else { a };
        let angle = (a.dot(&v) / v.norm()).clamp(-1.0, 1.0).acos().to_degrees();
        if angle.is_nan() || angle > MAX_SIGN_ANGLE_DEG {
            return Err(degenerate(format!(
                "{role} axis {}: {} is {angle:.1} deg from {} -> {}, which signs it (at most {MAX_SIGN_ANGLE_DEG} deg): the points do not say which way the axis points",
                d.axis.as_str(),
                d.describe(),
                d.from,
                d.to,
            )));
        }
        Ok(a * v.norm())
    };
    let v1 = dir("first", &def.first)?;
    let e1 = v1.normalize();
    let v2 = dir("second", &def.second)?;
    let w = v2 - e1 * e1.dot(&v2);
    let angle = (w.norm() / v2.norm()).clamp(0.0, 1.0).asin().to_degrees();
    if angle.is_nan() || angle < opts.min_angle_deg {
        return Err(degenerate(format!(
            "second axis {} ({}) is only {angle:.2} deg from the first axis {} ({}); they must span a plane (at least {} deg apart)",
            def.second.axis.as_str(),
            def.second.describe(),
            def.first.axis.as_str(),
            def.first.describe(),
            opts.min_angle_deg
        )));
    }
    let e2 = w.normalize();
    let (a1, a2) = (def.first.axis, def.second.axis);
    let a3 = Axis::ALL
        .into_iter()
        .find(|a| *a != a1 && *a != a2)
        .unwrap_or(Axis::X);
    // (a1, a2, a3) cyclic (x y z, y z x, z x y): e3 = e1 × e2; otherwise e2 × e1.
    let cyclic = (a1.index() + 1) % 3 == a2.index();
    let e3 = if cyclic { e1.cross(&e2) } else { e2.cross(&e1) };
    let mut cols = [Vector3::zeros(); 3];
    cols[a1.index()] = e1;
    cols[a2.index()] = e2;
    cols[a3.index()] = e3;
    Ok(Pose {
        origin,
        rotation: Matrix3::from_columns(&cols),
    })
}

/// Step 3: anatomical frames of every segment that has a definition, their poses over the
/// trial, the joint angles and the hip regressions, from a fit. `trial` is the one `fit` was
/// made from (after static calibration added its landmarks, if any).
pub fn anatomical_kinematics(
    trial: &Trial,
    model: &Model,
    fit: &Fit,
    opts: &AnatomyOptions,
) -> Result<Kinematics, AnatomyError> {
    anatomical_kinematics_with_axes(trial, model, fit, &[], opts)
}

/// [`anatomical_kinematics`] with the joints' functional axes (`axes[j]` for the model's joint
/// `j`, in its segments' link frames; a shorter slice, or `None`, for joints without one) for
/// the anatomical axes the model defines by them (module documentation).
pub fn anatomical_kinematics_with_axes(
    trial: &Trial,
    model: &Model,
    fit: &Fit,
    axes: &[Option<JointAxis>],
    opts: &AnatomyOptions,
) -> Result<Kinematics, AnatomyError> {
    anatomical_kinematics_with_offsets(trial, model, fit, axes, &[], opts)
}

/// [`anatomical_kinematics_with_axes`] with the model's static offsets resolved
/// ([`super::static_offset::resolve_static_offsets`]): each applied to its segment's frame. A
/// model with a static offset needs this entry; the others report
/// [`AnatomyError::StaticOffsetUnresolved`].
pub fn anatomical_kinematics_with_offsets(
    trial: &Trial,
    model: &Model,
    fit: &Fit,
    axes: &[Option<JointAxis>],
    offsets: &[super::static_offset::StaticOffset],
    opts: &AnatomyOptions,
) -> Result<Kinematics, AnatomyError> {
    if fit.segments.len() != model.segments.len()
        || fit.joints.len() != model.joints.len()
        || fit.n_frames != trial.n_frames()
    {
        return Err(AnatomyError::FitMismatch {
            source_name: trial.source_name(),
            fit_model: fit.model.clone(),
            model: model.name.clone(),
        });
    }
    let links: Vec<&SegmentFrames> = fit.segments.iter().map(|s| &s.link).collect();
    let joints: Vec<ChainJoint> = fit
        .joints
        .iter()
        .map(|j| ChainJoint {
            parent: j.parent,
            child: j.child,
            r_parent: j.solution.r_parent,
            r_child: j.solution.r_child,
        })
        .collect();
    kinematics(trial, model, &links, &joints, axes, offsets, opts)
}

/// Step 3 from link poses and joint vectors alone, without a [`Fit`]: `links[s]` are segment
/// `s`'s link poses over `trial` (global, m; Eq. 4–5, e.g. from
/// [`super::chain::link_poses_in_place`]) and `joints[j]` the joint vectors `r_un`, `r_ln` (m,
/// in the parent's and the child's link frames) of the model's joint `j`; a joint centre is
/// `O_u(t) + A_u(t) r_un` where both links have a pose. The result is what
/// [`anatomical_kinematics`] gives for a fit with these link poses and joint vectors.
pub fn kinematics_from_links(
    trial: &Trial,
    model: &Model,
    links: &[SegmentFrames],
    joints: &[ChainJoint],
    opts: &AnatomyOptions,
) -> Result<Kinematics, AnatomyError> {
    let mismatch = |what: String| AnatomyError::LinksMismatch {
        source_name: trial.source_name(),
        model: model.name.clone(),
        what,
    };
    if links.len() != model.segments.len() || joints.len() != model.joints.len() {
        return Err(mismatch(format!(
            "{} link pose series and {} joints given for {} segments and {} joints",
            links.len(),
            joints.len(),
            model.segments.len(),
            model.joints.len()
        )));
    }
    if let Some((s, l)) = links
        .iter()
        .enumerate()
        .find(|(_, l)| l.len() != trial.n_frames())
    {
        return Err(mismatch(format!(
            "segment {} has link poses for {} frames, the trial has {}",
            model.segments[s].name,
            l.len(),
            trial.n_frames()
        )));
    }
    if let Some((g, m)) = joints
        .iter()
        .zip(&model.joints)
        .find(|(g, m)| g.parent != m.parent || g.child != m.child)
    {
        return Err(mismatch(format!(
            "joint {} joins segments {} and {}, the joint vectors given join {} and {}",
            m.name, m.parent, m.child, g.parent, g.child
        )));
    }
    let links: Vec<&SegmentFrames> = links.iter().collect();
    kinematics(trial, model, &links, joints, &[], &[], opts)
}

/// Step 3 on checked inputs (see [`kinematics_from_links`]).
fn kinematics(
    trial: &Trial,
    model: &Model,
    links: &[&SegmentFrames],
    joints: &[ChainJoint],
    axes: &[Option<JointAxis>],
    offsets: &[super::static_offset::StaticOffset],
    opts: &AnatomyOptions,
) -> Result<Kinematics, AnatomyError> {
    let mut points = Points {
        trial,
        model,
        links,
        joints,
        regression_local: vec![None; model.joints.len()],
        functional: axes,
    };
    // Regressions first: a frame may use their centres.
    let mut regressions = Vec::new();
    for (ji, j) in model.joints.iter().enumerate() {
        let Some(r) = &j.regression else { continue };
        let report = regression_report(&points, ji, r)?;
        if r.use_for_frames {
            points.regression_local[ji] = Some(Vector3::from(report.centre_parent_m));
        }
        regressions.push(report);
    }
    let anatomical = model.has_anatomical_frames() && !opts.tentative;
    let mut segments = Vec::with_capacity(model.segments.len());
    for (si, (seg, link)) in model.segments.iter().zip(links).enumerate() {
        if let (Some(def), true) = (&seg.anatomical, anatomical) {
            if def.per_frame {
                let mut poses = per_frame_poses(&points, si, def, link, opts)?;
                if def.static_offset.is_some() {
                    let o = offsets
                        .iter()
                        .find(|o| o.segment == seg.name)
                        .ok_or_else(|| AnatomyError::StaticOffsetUnresolved {
                            source_name: trial.source_name(),
                            segment: seg.name.clone(),
                        })?;
                    poses = poses.map(|p| Pose {
                        origin: p.origin,
                        rotation: p.rotation * o.rotation,
                    });
                }
                segments.push(AnatomicalSegment {
                    name: seg.name.clone(),
                    transform: None,
                    poses,
                });
                continue;
            }
        }
        let transform = match (&seg.anatomical, anatomical) {
            (Some(def), true) => {
                let local = |role: &str, p: &Point| points.local_mean(si, p, &seg.name, role);
                let functional = |d: &AxisDef, _role: &str| points.local_axis(si, d);
                let degenerate = |what: String| AnatomyError::Degenerate {
                    source_name: trial.source_name(),
                    segment: seg.name.clone(),
                    what,
                };
                Some(build_frame(def, &local, &functional, &degenerate, opts)?)
            }
            _ => None,
        };
        let poses = match &transform {
            None => (*link).clone(),
            Some(tr) => link.map(|p| Pose {
                origin: p.transform(&tr.origin),
                rotation: p.rotation * tr.rotation,
            }),
        };
        segments.push(AnatomicalSegment {
            name: seg.name.clone(),
            transform,
            poses,
        });
    }
    // A joint's own frames (of points) replace its segments' for its angles.
    let own = |j: &linkfit_data::model::Joint,
               def: &Option<AnatomicalFrameDef>,
               which: &str|
     -> Result<Option<SegmentFrames>, AnatomyError> {
        match (def, anatomical) {
            (Some(d), true) => {
                frames_of_points(trial, d, &format!("joint {} {which}", j.name), opts).map(Some)
            }
            _ => Ok(None),
        }
    };
    let mut joint_angles = Vec::with_capacity(model.joints.len());
    for j in &model.joints {
        let prox = own(j, &j.proximal_frame, "proximal_frame")?;
        let dist = own(j, &j.distal_frame, "distal_frame")?;
        let parent = prox.as_ref().unwrap_or(&segments[j.parent].poses);
        let child = dist.as_ref().unwrap_or(&segments[j.child].poses);
        joint_angles.push(JointAngles {
            name: j.name.clone(),
            kind: j.kind,
            side: j.side,
            euler: relative_angles(parent, child, opts.sequence),
            convention: j
                .clinical
                .as_ref()
                .map(|c| super::angles::convention_angles(parent, child, c)),
        });
    }
    let joints = joint_angles;
    let progression = match (&model.progression, anatomical) {
        (Some(def), true) => Some(progression(trial, model, def, &segments)?),
        _ => None,
    };
    Ok(Kinematics {
        progression,
        static_offsets: offsets.to_vec(),
        frames: if anatomical {
            FrameKind::Anatomical
        } else {
            FrameKind::Tentative
        },
        sequence: opts.sequence,
        segments,
        joints,
        regressions,
    })
}

/// A per-frame anatomical frame ([`AnatomicalFrameDef::per_frame`]): in every frame where the
/// segment has a link pose and every point of the definition exists, the frame built from the
/// points' positions in that frame (missing where they are degenerate).
fn per_frame_poses(
    points: &Points<'_>,
    si: usize,
    def: &AnatomicalFrameDef,
    link: &SegmentFrames,
    opts: &AnatomyOptions,
) -> Result<SegmentFrames, AnatomyError> {
    let seg = &points.model.segments[si].name;
    let source_name = points.trial.source_name();
    let traj = |role: &str, p: &Point| {
        points
            .trajectory(p)
            .map_err(|u| u.into_error(source_name.clone(), seg, role, p))
    };
    let named = named_points(def);
    let series: Vec<Vec<Option<Vector3<f64>>>> = named
        .iter()
        .map(|(role, p)| traj(role, p))
        .collect::<Result<_, _>>()?;
    // A functional axis the fit does not have is the fit's error, not a frame's missing value.
    for d in [&def.first, &def.second] {
        if d.functional.is_some() {
            points.local_axis(si, d)?;
        }
    }
    let degenerate = |what: String| AnatomyError::Degenerate {
        source_name: source_name.clone(),
        segment: seg.clone(),
        what,
    };
    use super::frames::MissingReason;
    // The first marker of a point, for the reason of a frame where the point is missing.
    let marker_of = |p: &Point| {
        p.markers()
            .first()
            .and_then(|m| points.trial.markers.index_of(m))
    };
    let poses = link
        .poses
        .iter()
        .enumerate()
        .map(|(t, lp)| {
            if let Err(r) = lp {
                return Err(*r);
            }
            let at = points_in_frame(&series, &named, t, &marker_of)?;
            let local = |role: &str, _p: &Point| Ok(at_role(&named, &at, role));
            // A functional axis is fixed in the link frame; this frame's points are global, so
            // the axis is turned by this frame's link pose.
            let rotation = lp.as_ref().map(|p| p.rotation).map_err(|r| *r)?;
            let functional =
                |d: &AxisDef, _role: &str| points.local_axis(si, d).map(|a| rotation * a);
            build_frame(def, &local, &functional, &degenerate, opts)
                .map_err(|_| MissingReason::Collinear)
        })
        .collect();
    Ok(SegmentFrames { poses })
}

/// The hip-centre regression `r` of joint `ji` over its parent's (the pelvis') mean points, and
/// how far Step 2's centre lies from it.
fn regression_report(
    points: &Points<'_>,
    ji: usize,
    r: &HipRegression,
) -> Result<RegressionReport, AnatomyError> {
    let j = &points.model.joints[ji];
    let pelvis = &points.model.segments[j.parent].name;
    let degenerate = |what: String| AnatomyError::Degenerate {
        source_name: points.trial.source_name(),
        segment: pelvis.clone(),
        what,
    };
    let get = |role: &str, p: &Point| {
        points.local_mean(
            j.parent,
            p,
            pelvis,
            &format!("joint {} regression {role}", j.name),
        )
    };
    let ra = get("r_asis", &r.r_asis)?;
    let la = get("l_asis", &r.l_asis)?;
    let ps = match &r.psis {
        Some(p) => get("psis", p)?,
        None => {
            return Err(degenerate(format!(
                "joint {}: the regression needs a psis point",
                j.name
            )))
        }
    };
    let Some((c, pw, pd)) = hip_centre_from_points(r.method, j.side, &ra, &la, &ps) else {
        return Err(degenerate(format!(
            "joint {} regression: the ASIS coincide or the PSIS point is on the inter-ASIS line (pelvis frame undefined)",
            j.name
        )));
    };
    debug_assert!(pelvis_frame(&ra, &la, &ps).is_some());
    let fitted = points.joints[ji].r_parent;
    Ok(RegressionReport {
        joint: j.name.clone(),
        method: r.method,
        side: j.side,
        pelvic_width_m: pw,
        pelvic_depth_m: pd,
        centre_parent_m: [c.x, c.y, c.z],
        fit_centre_parent_m: [fitted.x, fitted.y, fitted.z],
        distance_m: (c - fitted).norm(),
        used_for_frames: r.use_for_frames,
    })
}
