//! Resolution: matching a model to a trial before Step 1. The model's tree must be fittable
//! (one root, every joint's parent before its child), every marker it names must be among the
//! trial's labels (already renamed to the model's names), and each segment's Step-1 method is
//! resolved to marker indices: a triad's points, or a cluster's markers and reference shape.
//! The fragile-triad check ([`super::triad_check::fragile_triad`]) runs here, on the trial.

use super::error::FitError;
use super::frames::ClusterReference;
use super::options::FitOptions;
use super::tentative::TentativeFrameDef;
use super::triad_check::triad_check;
use super::warning::Warning;
use linkfit_data::model::{FrameChoice, FrameMethod, Model, Point};
use linkfit_data::trial::Trial;

/// Checks that the model is a tree that can be fitted in order: one root, and every joint's
/// parent the root or the child of an earlier joint. Returns the root's index.
pub(crate) fn check_structure(trial: &Trial, model: &Model) -> Result<usize, FitError> {
    let invalid = |msg: String| invalid_model(trial, model, msg);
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

/// [`FitError::MarkersAbsent`] listing every marker of `segments` (their markers and the
/// markers their triads are made of) that is not among the trial's labels, each once.
pub(crate) fn check_markers(
    trial: &Trial,
    model: &Model,
    segments: impl IntoIterator<Item = usize>,
) -> Result<(), FitError> {
    let mut absent: Vec<String> = Vec::new();
    for s in segments.into_iter().filter_map(|s| model.segments.get(s)) {
        let mut names: Vec<&str> = s
            .markers
            .iter()
            .filter(|m| !s.optional.contains(m))
            .map(|m| m.as_str())
            .collect();
        if let FrameMethod::Triad(points) = &s.frame {
            names.extend(points.iter().flat_map(|p| model.point_markers(p)));
        }
        for m in names {
            if trial.markers.index_of(m).is_none() && !absent.iter().any(|a| a == m) {
                absent.push(m.to_string());
            }
        }
    }
    if absent.is_empty() {
        return Ok(());
    }
    Err(FitError::MarkersAbsent {
        source_name: trial.source_name(),
        model: model.name.clone(),
        markers: absent,
    })
}

/// Resolves segment `segment`'s Step-1 method against the trial: `opts.frames` when given,
/// else the model's. A triad is checked for fragility, a cluster's markers are those present
/// in the frame that has the most of them, and its reference shape is built from the frames
/// where all of those are present. Returns the resolved method and the warnings (a fragile
/// triad, cluster markers left out).
pub fn resolve_segment(
    trial: &Trial,
    model: &Model,
    segment: usize,
    opts: &FitOptions,
) -> Result<(TentativeFrameDef, Vec<Warning>), FitError> {
    let Some(s) = model.segments.get(segment) else {
        return Err(invalid_model(
            trial,
            model,
            format!("there is no segment #{segment}"),
        ));
    };
    check_markers(trial, model, [segment])?;
    let choice = opts.frames.unwrap_or(match s.frame {
        FrameMethod::Triad(_) => FrameChoice::Triad,
        FrameMethod::Cluster => FrameChoice::Cluster,
    });
    match choice {
        FrameChoice::Triad => resolve_triad(trial, model, segment, opts),
        FrameChoice::Cluster => resolve_cluster(trial, model, segment),
    }
}

/// The triad of segment `segment` (its model triad, or a cluster segment's first three
/// markers), checked for fragility.
fn resolve_triad(
    trial: &Trial,
    model: &Model,
    segment: usize,
    opts: &FitOptions,
) -> Result<(TentativeFrameDef, Vec<Warning>), FitError> {
    let s = &model.segments[segment];
    let points = match &s.frame {
        FrameMethod::Triad(points) => points.clone(),
        FrameMethod::Cluster if s.markers.len() >= 3 => [
            Point::Marker(s.markers[0].clone()),
            Point::Marker(s.markers[1].clone()),
            Point::Marker(s.markers[2].clone()),
        ],
        FrameMethod::Cluster => {
            return Err(invalid_model(
                trial,
                model,
                format!("segment {} has fewer than 3 markers", s.name),
            ))
        }
    };
    // The markers were checked, so only an unresolvable `joint(NAME)` fails here.
    let def = TentativeFrameDef::triad(trial, model, &points).map_err(|_| {
        invalid_model(
            trial,
            model,
            format!("segment {}: the triad's points cannot be resolved", s.name),
        )
    })?;
    let warnings = def
        .triad_points()
        .and_then(|p| triad_check(trial, &s.name, p, opts.fragile_triad_m))
        .into_iter()
        .collect();
    Ok((def, warnings))
}

/// The cluster of segment `segment`: the markers present in the frame that has the most of
/// them, and their reference shape from the frames where all of those are present.
fn resolve_cluster(
    trial: &Trial,
    model: &Model,
    segment: usize,
) -> Result<(TentativeFrameDef, Vec<Warning>), FitError> {
    let s = &model.segments[segment];
    let indices: Vec<usize> = s
        .markers
        .iter()
        .filter_map(|m| trial.markers.index_of(m))
        .collect();
    if indices.len() < 3 {
        return Err(invalid_model(
            trial,
            model,
            format!(
                "segment {} has {} markers; the cluster method needs 3 or more",
                s.name,
                indices.len()
            ),
        ));
    }
    let subset = cluster_subset(trial, &indices);
    let unused: Vec<String> = indices
        .iter()
        .filter(|i| !subset.contains(i))
        .map(|&i| trial.markers.labels()[i].clone())
        .collect();
    let mut warnings = Vec::new();
    if !unused.is_empty() && subset.len() >= 3 {
        warnings.push(Warning::ClusterMarkersUnused {
            segment: s.name.clone(),
            markers: unused,
        });
    }
    match ClusterReference::from_trial(trial, &subset) {
        Some(r) => Ok((TentativeFrameDef::cluster(r), warnings)),
        None => Err(FitError::SegmentNeverEstimated {
            source_name: trial.source_name(),
            segment: s.name.clone(),
            frames: trial.n_frames(),
            reason: "no frame with 3 or more non-collinear cluster markers".into(),
        }),
    }
}

fn invalid_model(trial: &Trial, model: &Model, msg: String) -> FitError {
    FitError::InvalidModel {
        source_name: trial.source_name(),
        model: model.name.clone(),
        msg,
    }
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
