//! Model points resolved against a trial's markers: a marker, a midpoint of markers, or a hip
//! centre by regression over pelvis points, evaluated frame by frame on the raw marker array
//! (positions in metres, global frame; NaN marks a missing sample).

use nalgebra::Vector3;

use super::frames::MissingReason;
use super::regression::hip_centre_from_points;
use linkfit_data::model::{Model, Point, RegressionMethod, Side};
use linkfit_data::trial::Trial;

/// A model point resolved to trial marker indices.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum PointIdx {
    One(usize),
    Mid(Vec<usize>),
    /// A hip centre by regression over three points (r-ASIS, l-ASIS, PSIS point) of the same
    /// frame: `joint(NAME)` in a triad ([`PointIdx::resolve_in`]).
    Regression {
        method: RegressionMethod,
        side: Side,
        points: Box<[PointIdx; 3]>,
    },
}

impl PointIdx {
    /// Resolves `point` against the trial's labels; `Err(name)` names the first absent marker
    /// (or, for `joint(NAME)`, which needs the model, the point: see [`PointIdx::resolve_in`]).
    pub(crate) fn resolve(point: &Point, trial: &Trial) -> Result<PointIdx, String> {
        let find = |m: &str| trial.markers.index_of(m).ok_or_else(|| m.to_string());
        Ok(match point {
            Point::Marker(m) => PointIdx::One(find(m)?),
            Point::Mid(ms) => PointIdx::Mid(ms.iter().map(|m| find(m)).collect::<Result<_, _>>()?),
            Point::Joint(_) => return Err(point.to_string()),
        })
    }

    /// [`PointIdx::resolve`], with `joint(NAME)` resolved to the regression of `model`'s joint
    /// NAME over its points; `Err(name)` names the first absent marker, or the point when the
    /// joint or its regression (with a PSIS point) does not exist.
    pub(crate) fn resolve_in(
        point: &Point,
        trial: &Trial,
        model: &Model,
    ) -> Result<PointIdx, String> {
        let Point::Joint(name) = point else {
            return PointIdx::resolve(point, trial);
        };
        let r = model
            .joint_index(name)
            .map(|j| &model.joints[j])
            .and_then(|j| j.regression.as_ref().map(|r| (j.side, r)));
        let Some((side, r)) = r else {
            return Err(point.to_string());
        };
        let psis = r.psis.as_ref().ok_or_else(|| point.to_string())?;
        Ok(PointIdx::Regression {
            method: r.method,
            side,
            points: Box::new([
                PointIdx::resolve(&r.r_asis, trial)?,
                PointIdx::resolve(&r.l_asis, trial)?,
                PointIdx::resolve(psis, trial)?,
            ]),
        })
    }

    /// The point's position (m, global) in a frame's marker slice, or why it has none: a
    /// missing marker, or for a regression centre a degenerate pelvis frame
    /// ([`MissingReason::Collinear`]: the ASIS coincide or the PSIS point is on their line).
    #[inline]
    pub(crate) fn eval(&self, frame: &[[f64; 3]]) -> Result<Vector3<f64>, MissingReason> {
        match self {
            PointIdx::One(i) => sample(frame, *i).ok_or(MissingReason::MarkerMissing(*i)),
            PointIdx::Mid(is) => {
                let mut acc = Vector3::zeros();
                for &i in is {
                    acc += sample(frame, i).ok_or(MissingReason::MarkerMissing(i))?;
                }
                Ok(acc / is.len().max(1) as f64)
            }
            PointIdx::Regression {
                method,
                side,
                points,
            } => {
                let r = points[0].eval(frame)?;
                let l = points[1].eval(frame)?;
                let p = points[2].eval(frame)?;
                hip_centre_from_points(*method, *side, &r, &l, &p)
                    .map(|(c, _, _)| c)
                    .ok_or(MissingReason::Collinear)
            }
        }
    }
}

/// Marker `i` of a frame's marker slice (NaN = missing).
#[inline]
pub(crate) fn sample(frame: &[[f64; 3]], i: usize) -> Option<Vector3<f64>> {
    let p = frame[i];
    if p[0].is_nan() {
        None
    } else {
        Some(Vector3::new(p[0], p[1], p[2]))
    }
}
