//! What the skin-motion analysis displaces and what it compares.
//!
//! A [`FrameDef`] is a segment's Step-1 frame resolved against a trial's markers: the paper's
//! triad over three points (each a marker or a midpoint of markers) or the least-squares
//! cluster fit of four or more markers to a reference shape. Its [`FrameDef::pose`] is the
//! pipeline's own computation ([`TentativeFrameDef::pose`]) on one frame's markers, so that a
//! displaced marker enters the posture exactly as it would in a fit.
//!
//! A [`LocalFrame`] is the segment's local frame: `A_local(t) = A'(t) R`, with `A'(t)` the
//! tentative frame (Step 1) and `R` a constant rotation. With the anatomical frames of Step 3,
//! `R` is the constant tentative→anatomical rotation; without them, `R = I` and the local frame
//! is the tentative frame itself. Displacement axes are the local frame's axes, and compared
//! postures are local-frame postures.

use nalgebra::{Matrix3, Vector3};

use super::error::SkinError;
use crate::estimate::frames::{
    ClusterReference, ClusterScratch, MissingReason, Pose, SegmentFrames,
};
use crate::estimate::points::PointIdx;
use crate::estimate::tentative::TentativeFrameDef;
use crate::estimate::{FrameKind, Kinematics};
use linkfit_data::model::{FrameMethod, Model, Point};
use linkfit_data::trial::Trial;

/// A segment's Step-1 frame over a trial's markers (positions in metres, global frame).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameDef {
    def: TentativeFrameDef,
    /// Trial indices of every marker the frame depends on, each once, in order of appearance.
    markers: Vec<usize>,
    /// Their labels (model names).
    labels: Vec<String>,
    /// `triad(GT, LE, ME)`, `cluster(TT, HF, LM, MM)`.
    description: String,
}

impl FrameDef {
    /// The frame of segment `seg` of `model`. With `markers = None`, the model's own frame
    /// (its triad, or the cluster fit of all its markers). With a list of the segment's markers
    /// (model names): three give the triad over them in that order, four or more the cluster fit
    /// of them. Errors name the segment and the marker: a marker not on the segment or absent from
    /// the trial, a marker given twice, fewer than three, or a cluster with no usable reference.
    pub fn of_segment(
        trial: &Trial,
        model: &Model,
        seg: usize,
        markers: Option<&[String]>,
    ) -> Result<FrameDef, SkinError> {
        let segment = model
            .segments
            .get(seg)
            .ok_or_else(|| SkinError::UnknownSegment {
                model: model.name.clone(),
                segment: format!("#{seg}"),
                known: model.segments.iter().map(|s| s.name.clone()).collect(),
            })?;
        let Some(list) = markers else {
            return match &segment.frame {
                FrameMethod::Triad(points) => FrameDef::triad(trial, &segment.name, points),
                FrameMethod::Cluster => FrameDef::cluster(trial, &segment.name, &segment.markers),
            };
        };
        for (i, m) in list.iter().enumerate() {
            if !segment.markers.contains(m) {
                return Err(SkinError::MarkerNotOnSegment {
                    segment: segment.name.clone(),
                    marker: m.clone(),
                    markers: segment.markers.clone(),
                });
            }
            if list[..i].contains(m) {
                return Err(SkinError::DuplicateMarker {
                    segment: segment.name.clone(),
                    marker: m.clone(),
                });
            }
        }
        match list.len() {
            0..=2 => Err(SkinError::TooFewMarkers {
                segment: segment.name.clone(),
                given: list.to_vec(),
            }),
            3 => FrameDef::triad(
                trial,
                &segment.name,
                &[
                    Point::Marker(list[0].clone()),
                    Point::Marker(list[1].clone()),
                    Point::Marker(list[2].clone()),
                ],
            ),
            _ => FrameDef::cluster(trial, &segment.name, list),
        }
    }

    /// The paper's triad over `points` (model names resolved in `trial`); `segment` names the
    /// segment in errors.
    pub fn triad(trial: &Trial, segment: &str, points: &[Point; 3]) -> Result<FrameDef, SkinError> {
        let mut resolved = Vec::with_capacity(3);
        for p in points {
            let r = PointIdx::resolve(p, trial).map_err(|marker| SkinError::MarkerAbsent {
                source_name: trial.source_name(),
                segment: segment.to_string(),
                marker,
            })?;
            resolved.push(r);
        }
        let mut markers = Vec::new();
        for r in &resolved {
            let idx: &[usize] = match r {
                PointIdx::One(i) => std::slice::from_ref(i),
                PointIdx::Mid(is) => is,
                // `PointIdx::resolve` rejects `joint(NAME)` (the skin study has no regressions).
                PointIdx::Regression { .. } => &[],
            };
            for &i in idx {
                if !markers.contains(&i) {
                    markers.push(i);
                }
            }
        }
        let [a, b, c]: [PointIdx; 3] = match resolved.try_into() {
            Ok(p) => p,
            Err(_) => unreachable_three(segment)?,
        };
        let labels = markers
            .iter()
            .map(|&i| trial.markers.labels()[i].clone())
            .collect();
        Ok(FrameDef {
            def: TentativeFrameDef::of_points([a, b, c]),
            markers,
            labels,
            description: format!("triad({}, {}, {})", points[0], points[1], points[2]),
        })
    }

    /// The least-squares cluster fit of `names` (three or more model names, resolved in
    /// `trial`), against a reference shape built from the (undisplaced) trial by
    /// [`ClusterReference::from_trial`].
    pub fn cluster(trial: &Trial, segment: &str, names: &[String]) -> Result<FrameDef, SkinError> {
        if names.len() < 3 {
            return Err(SkinError::TooFewMarkers {
                segment: segment.to_string(),
                given: names.to_vec(),
            });
        }
        let mut markers = Vec::with_capacity(names.len());
        for m in names {
            let i = trial
                .markers
                .index_of(m)
                .ok_or_else(|| SkinError::MarkerAbsent {
                    source_name: trial.source_name(),
                    segment: segment.to_string(),
                    marker: m.clone(),
                })?;
            if markers.contains(&i) {
                return Err(SkinError::DuplicateMarker {
                    segment: segment.to_string(),
                    marker: m.clone(),
                });
            }
            markers.push(i);
        }
        let reference =
            ClusterReference::from_trial(trial, &markers).ok_or_else(|| SkinError::NoFrame {
                source_name: trial.source_name(),
                segment: segment.to_string(),
                reason: format!(
                    "no frame has all of {} present in a non-collinear shape",
                    names.join(", ")
                ),
            })?;
        Ok(FrameDef {
            def: TentativeFrameDef::cluster(reference),
            markers,
            labels: names.to_vec(),
            description: format!("cluster({})", names.join(", ")),
        })
    }

    /// Trial indices of the markers the frame depends on (each once).
    pub fn markers(&self) -> &[usize] {
        &self.markers
    }

    /// Labels (model names) of [`FrameDef::markers`].
    pub fn marker_labels(&self) -> &[String] {
        &self.labels
    }

    /// `triad(GT, LE, ME)`, `triad(r-ASIS, l-ASIS, mid(r-PSIS, l-PSIS))`, `cluster(TT, HF, LM, MM)`.
    pub fn describe(&self) -> &str {
        &self.description
    }

    /// `triad` or `cluster`.
    pub fn method(&self) -> &'static str {
        self.def.method().as_str()
    }

    /// The tentative frame (global, metres) from one frame's markers: `frame[i]` is marker `i`
    /// of the trial, NaN components marking a missing sample (the layout of
    /// [`linkfit_data::trial::Markers::raw_metres`]). The computation is the pipeline's (Step 1).
    pub fn pose(&self, frame: &[[f64; 3]]) -> Result<Pose, MissingReason> {
        self.def.pose(frame, &mut ClusterScratch::default())
    }

    /// The three points of a triad (global, metres) in one frame's markers, or `None` for a
    /// cluster or when a marker is missing.
    pub fn triad_points(&self, frame: &[[f64; 3]]) -> Option<[Vector3<f64>; 3]> {
        let points = self.def.triad_points()?;
        Some([
            points[0].eval(frame).ok()?,
            points[1].eval(frame).ok()?,
            points[2].eval(frame).ok()?,
        ])
    }

    /// The tentative frames over the whole trial.
    pub fn poses(&self, trial: &Trial) -> SegmentFrames {
        self.def.frames(trial)
    }
}

/// A triad always resolves three points; this only satisfies the type system.
fn unreachable_three(segment: &str) -> Result<[PointIdx; 3], SkinError> {
    Err(SkinError::TooFewMarkers {
        segment: segment.to_string(),
        given: Vec::new(),
    })
}

/// Which local frame the analysis works in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LocalFrameKind {
    /// The tentative frame of Step 1 (no anatomical frame known).
    Tentative,
    /// The anatomical frame of Step 3 (x anterior, y proximal, z to the right).
    Anatomical,
}

impl LocalFrameKind {
    /// `tentative` or `anatomical`.
    pub fn as_str(self) -> &'static str {
        match self {
            LocalFrameKind::Tentative => "tentative",
            LocalFrameKind::Anatomical => "anatomical",
        }
    }
}

/// A segment's local frame relative to its tentative frame: `A_local(t) = A'(t) R` with the
/// constant rotation `R = tentative_to_local` (columns: the local axes in tentative-frame
/// coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    /// Tentative or anatomical.
    pub kind: LocalFrameKind,
    /// `R`, a proper rotation.
    pub tentative_to_local: Matrix3<f64>,
}

impl LocalFrame {
    /// The tentative frame itself (`R = I`).
    pub fn tentative() -> LocalFrame {
        LocalFrame {
            kind: LocalFrameKind::Tentative,
            tentative_to_local: Matrix3::identity(),
        }
    }

    /// The anatomical frame, from the constant tentative→anatomical rotation of Step 3.
    pub fn anatomical(tentative_to_anatomical: Matrix3<f64>) -> LocalFrame {
        LocalFrame {
            kind: LocalFrameKind::Anatomical,
            tentative_to_local: tentative_to_anatomical,
        }
    }

    /// The local posture `A' R` of a tentative posture `A'`.
    #[inline]
    pub fn posture(&self, tentative: &Matrix3<f64>) -> Matrix3<f64> {
        tentative * self.tentative_to_local
    }
}

/// Every segment's local frame (model order) from the anatomical frames of Step 3: a segment with
/// an anatomical transform (its anatomical axes in link coordinates, `R_a`) gets
/// `LocalFrame::anatomical(R_a)`; the others, and all segments when `kinematics` is `None` or
/// describes tentative frames, keep their tentative frame.
pub fn local_frames(model: &Model, kinematics: Option<&Kinematics>) -> Vec<LocalFrame> {
    model
        .segments
        .iter()
        .map(|s| {
            kinematics
                .filter(|k| k.frames == FrameKind::Anatomical)
                .and_then(|k| k.segments.iter().find(|a| a.name == s.name))
                .and_then(|a| a.transform)
                .map_or_else(LocalFrame::tentative, |p| {
                    LocalFrame::anatomical(p.rotation)
                })
        })
        .collect()
}

/// The local frame of `def` that matches `reference_local`, the local frame of another frame
/// definition `reference` of the same segment (for instance the model's): `R` carries `def`'s
/// tentative frame onto the reference's local postures over the undisplaced trial
/// ([`constant_rotation`]). So a different choice of markers still describes the segment's axes
/// and angles. `None` when the two frames never exist in the same frames.
pub fn local_frame_for(
    trial: &Trial,
    def: &FrameDef,
    reference: &FrameDef,
    reference_local: &LocalFrame,
) -> Option<LocalFrame> {
    if def == reference {
        return Some(*reference_local);
    }
    let target: Vec<Option<Matrix3<f64>>> = reference
        .poses(trial)
        .iter()
        .map(|p| p.map(|p| reference_local.posture(&p.rotation)))
        .collect();
    let own: Vec<Option<Matrix3<f64>>> = def
        .poses(trial)
        .iter()
        .map(|p| p.map(|p| p.rotation))
        .collect();
    constant_rotation(&own, &target).map(|r| LocalFrame {
        kind: reference_local.kind,
        tentative_to_local: r,
    })
}

/// The constant rotation `R` that best carries the postures `from[t]` onto `to[t]` over the
/// frames where both exist: `R` minimises `sum_t |from[t] R - to[t]|²` (Frobenius), i.e. the
/// proper rotation nearest to `sum_t from[t]^T to[t]`
/// ([`crate::estimate::rotation::nearest_rotation`]). This is how a constant tentative→local
/// rotation is computed from an undisplaced trial. `None` when no frame has both, or the
/// rotation is undefined (the sum has rank below two, or is an ambiguous reflection).
pub fn constant_rotation(
    from: &[Option<Matrix3<f64>>],
    to: &[Option<Matrix3<f64>>],
) -> Option<Matrix3<f64>> {
    let mut m = Matrix3::zeros();
    let mut count = 0usize;
    for (a, b) in from.iter().zip(to) {
        if let (Some(a), Some(b)) = (a, b) {
            m += a.tr_mul(b);
            count += 1;
        }
    }
    if count == 0 {
        return None;
    }
    crate::estimate::rotation::nearest_rotation(&m).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::euler::{rx, ry, rz};

    #[test]
    fn constant_rotation_recovers_a_fixed_offset() {
        let r = rx(0.4) * ry(-1.0) * rz(2.5);
        let from: Vec<Option<Matrix3<f64>>> = (0..20)
            .map(|i| Some(rz(0.1 * i as f64) * rx(0.05 * i as f64)))
            .collect();
        let to: Vec<Option<Matrix3<f64>>> = from.iter().map(|a| a.map(|a| a * r)).collect();
        let got = constant_rotation(&from, &to).unwrap();
        assert!((got - r).abs().max() < 1e-12);
        assert!(constant_rotation(&from, &vec![None; 20]).is_none());
    }
}
