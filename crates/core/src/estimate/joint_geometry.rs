//! Step 2 over a model: the joint vectors of every joint from the tentative frames of Step 1.
//!
//! For each joint the Eq.-3 sums are accumulated over the frames where both of its segments have
//! a tentative frame ([`accumulate_joint`], with the model's prior point when it names one) and
//! solved ([`solve_joint`]); a joint whose centre is a point of its child's triad (a
//! regression's centre, `joint(NAME)`) is pinned to that centre instead. The diagnostics that
//! call for the user's attention become [`Warning`]s: an undetermined or weakly determined
//! direction, a centre implausibly far from its segment.

use rayon::prelude::*;

use super::accumulator::JointAccumulator;
use super::error::FitError;
use super::frames::SegmentFrames;
use super::joints::{solve_joint, FreeDirectionFix, JointSolution};
use super::options::FitOptions;
use super::points::PointIdx;
use super::tentative::TentativeFrames;
use super::warning::Warning;
use linkfit_data::model::{FrameMethod, Joint, Model, Point};
use linkfit_data::trial::Trial;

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
    for (t, (u, l)) in parent.iter().zip(child.iter()).enumerate() {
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
    joint_geometry_with_sums(trial, model, tentative, opts).map(|(s, w, _)| (s, w))
}

/// Step 2's result with each joint's Eq.-3 sums: solutions, warnings, sums (model order).
pub type GeometryWithSums = (Vec<JointSolution>, Vec<Warning>, Vec<JointAccumulator>);

/// [`joint_geometry`], with each joint's Eq.-3 sums (model order) for callers that need more
/// of them than the solution (a centre's uncertainty, a combination with a prior).
pub fn joint_geometry_with_sums(
    trial: &Trial,
    model: &Model,
    tentative: &TentativeFrames,
    opts: &FitOptions,
) -> Result<GeometryWithSums, FitError> {
    let accumulate = |j: &Joint| {
        let (parent, child) = (&tentative.segments[j.parent], &tentative.segments[j.child]);
        match pinned_centre(trial, model, j) {
            Some(centre) => (true, accumulate_with(trial, parent, child, Some(&centre))),
            None => (
                false,
                accumulate_joint(trial, parent, child, j.prior.as_ref()),
            ),
        }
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
        warnings.extend(solution_warnings(model, j, &sol, opts));
        solutions.push(sol);
    }
    Ok((
        solutions,
        warnings,
        accs.into_iter().map(|(_, a)| a).collect(),
    ))
}

/// The centre of a joint that is a point of its child's triad (`joint(NAME)`, a regression's
/// centre), resolved: Step 2 accumulates it as the joint's "prior", to pin the solution to it.
fn pinned_centre(trial: &Trial, model: &Model, j: &Joint) -> Option<PointIdx> {
    let point = Point::Joint(j.name.clone());
    match &model.segments[j.child].frame {
        FrameMethod::Triad(points) if points.contains(&point) => {
            PointIdx::resolve_in(&point, trial, model).ok()
        }
        _ => None,
    }
}

/// What the user should know about joint `j`'s solution: undetermined or weakly determined
/// directions, a joint vector longer than `opts.far_centre_m`.
fn solution_warnings(
    model: &Model,
    j: &Joint,
    sol: &JointSolution,
    opts: &FitOptions,
) -> Vec<Warning> {
    let mut warnings = Vec::new();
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
    warnings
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
