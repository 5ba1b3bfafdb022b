//! Marker-placement ranking: which marker, which direction of slip and which choice of markers
//! a segment's posture is most (and least) sensitive to — the paper's closing question
//! ("examine better positions of markers"), answered for any trial.
//!
//! For a segment, the candidates are its model frame, every triad of three of its markers (for
//! segments with four or more: all `C(n, 3)` choices) whose mean triangle is neither close to a
//! line nor to equilateral, and the cluster fit of all its markers. Every candidate is scored in
//! the same local frame — the segment's (anatomical, or the model frame's tentative frame when
//! no anatomical frame is known): its own tentative frame is carried to it by the constant
//! rotation that best matches the two over the undisplaced trial ([`constant_rotation`]), as the
//! anatomical transform of Step 3 would. So all candidates describe the same axes and angles,
//! and only their sensitivity to slip differs.
//!
//! # Criterion
//!
//! The posture error is measured by its rotation about the local x, y and z axes
//! ([`Measure::LocalRotation`]: the rotation vector of `Ã^T A'`), not by Euler-angle differences:
//! to first order the two agree where the Euler sequence is well conditioned, but the rotation
//! vector is never singular and does not depend on the lab's axes, so segments and candidates
//! compare on equal terms, in the tentative frame too. A candidate's score is its **worst-case**
//! linearised sensitivity: the maximum, over the markers of its frame, the three slip directions,
//! the three rotation components and the trial, of `|d rotation / d slip|` in degrees per
//! centimetre. Any marker may slip in any direction, so a
//! frame is only as trustworthy as its weakest marker and direction, and the worst case is also
//! what the paper reports (5.2° in theta). Candidates are ranked by it, lowest first; ties (within
//! 0.001 °/cm) are broken by the **RMS** over markers × directions × components of the per-cell
//! maxima, which is also reported: it measures the overall exposure to slip of all markers.

use nalgebra::Matrix3;
use rayon::prelude::*;

use super::error::SkinError;
use super::frame::{constant_rotation, FrameDef, LocalFrame, LocalFrameKind};
use super::sensitivity::{linearised_sensitivity, Angles, Axis, Measure, FD_STEP_M};
use crate::estimate::frames::{triangle_shape, MeanSides};
use linkfit_data::model::{Model, Point};
use linkfit_data::trial::Trial;

/// Options of [`rank_segment`] and [`rank_model`].
#[derive(Debug, Clone, PartialEq)]
pub struct RankOptions {
    /// A triad candidate whose mean triangle has its incenter this close to its centroid, or its
    /// smallest altitude this small (m), is excluded as fragile. Default 0.01 m (the fit's own
    /// threshold, [`crate::estimate::FitOptions::fragile_triad_m`]).
    pub fragile_triad_m: f64,
    /// Central-difference step (m). Default [`FD_STEP_M`].
    pub fd_step_m: f64,
}

impl Default for RankOptions {
    fn default() -> Self {
        RankOptions {
            fragile_triad_m: 0.01,
            fd_step_m: FD_STEP_M,
        }
    }
}

/// The linearised sensitivity of one marker × axis of a candidate (maximum over the trial).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CellScore {
    /// The marker.
    pub marker: String,
    /// The slip direction (local axis).
    pub axis: Axis,
    /// Rotation of the posture about the local x, y and z axes per centimetre of slip
    /// (degrees per cm; [`Measure::LocalRotation`]).
    pub deg_per_cm: [f64; 3],
}

/// One candidate frame of a segment, scored.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CandidateScore {
    /// `triad(GT, LE, ME)`, `cluster(TT, HF, LM, MM)`.
    pub frame: String,
    /// `triad` or `cluster`.
    pub method: &'static str,
    /// The markers it depends on.
    pub markers: Vec<String>,
    /// Whether this is the model's own frame of the segment.
    pub model_frame: bool,
    /// Worst case over markers, axes, components and the trial (degrees per cm).
    pub worst_deg_per_cm: f64,
    /// The marker of the worst case.
    pub worst_marker: String,
    /// The slip direction of the worst case.
    pub worst_axis: Axis,
    /// The local axis the posture rotates about in the worst case.
    pub worst_about: Axis,
    /// RMS over markers × axes × components of the per-cell maxima (degrees per cm).
    pub rms_deg_per_cm: f64,
    /// A remark (the model's own triad is fragile), if any.
    pub note: Option<String>,
    /// Every cell, marker-major, axes x, y, z.
    pub cells: Vec<CellScore>,
}

/// A candidate left out of the ranking, and why.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Excluded {
    /// The candidate frame.
    pub frame: String,
    /// Why it is not ranked.
    pub reason: String,
}

/// The ranking of one segment's candidate frames.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SegmentRanking {
    /// The segment.
    pub segment: String,
    /// The local frame every candidate is scored in.
    pub local_frame: LocalFrameKind,
    /// The model's frame of the segment, whose tentative frame defines the local frame when it
    /// is not anatomical.
    pub reference_frame: String,
    /// Ranked candidates, least sensitive first.
    pub candidates: Vec<CandidateScore>,
    /// Candidates left out.
    pub excluded: Vec<Excluded>,
}

impl SegmentRanking {
    /// The model's own frame among the candidates.
    pub fn model_frame(&self) -> Option<&CandidateScore> {
        self.candidates.iter().find(|c| c.model_frame)
    }
}

/// The ranking of segment `seg` of `model` on `trial` (labels = model names), scored in the
/// segment's local frame `local` (relative to the model frame's tentative frame). Errors when the
/// model's own frame of the segment cannot be made.
pub fn rank_segment(
    trial: &Trial,
    model: &Model,
    seg: usize,
    local: &LocalFrame,
    opts: &RankOptions,
) -> Result<SegmentRanking, SkinError> {
    let model_def = FrameDef::of_segment(trial, model, seg, None)?;
    let segment = &model.segments[seg];
    let reference: Vec<Option<Matrix3<f64>>> = model_def
        .poses(trial)
        .iter()
        .map(|p| p.map(|p| local.posture(&p.rotation)))
        .collect();
    if reference.iter().all(|r| r.is_none()) {
        return Err(SkinError::NoFrame {
            source_name: trial.source.clone(),
            segment: segment.name.clone(),
            reason: format!("{} is never defined", model_def.describe()),
        });
    }
    let mut defs: Vec<(FrameDef, bool)> = vec![(model_def.clone(), true)];
    let mut excluded = Vec::new();
    let names = &segment.markers;
    if names.len() >= 4 {
        for i in 0..names.len() {
            for j in i + 1..names.len() {
                for k in j + 1..names.len() {
                    let pts = [&names[i], &names[j], &names[k]].map(|m| Point::Marker(m.clone()));
                    let label = format!("triad({}, {}, {})", names[i], names[j], names[k]);
                    if label == model_def.describe() {
                        continue;
                    }
                    match FrameDef::triad(trial, &segment.name, &pts) {
                        Ok(def) => match fragile(trial, &def, opts.fragile_triad_m) {
                            Some(reason) => excluded.push(Excluded {
                                frame: label,
                                reason,
                            }),
                            None => defs.push((def, false)),
                        },
                        Err(e) => excluded.push(Excluded {
                            frame: label,
                            reason: e.to_string(),
                        }),
                    }
                }
            }
        }
    }
    if names.len() >= 3 {
        let label = format!("cluster({})", names.join(", "));
        if label != model_def.describe() {
            match FrameDef::cluster(trial, &segment.name, names) {
                Ok(def) => defs.push((def, false)),
                Err(e) => excluded.push(Excluded {
                    frame: label,
                    reason: e.to_string(),
                }),
            }
        }
    }
    let mut candidates = Vec::new();
    for (def, is_model) in defs {
        let r = if is_model {
            Some(local.tentative_to_local)
        } else {
            let own: Vec<Option<Matrix3<f64>>> = def
                .poses(trial)
                .iter()
                .map(|p| p.map(|p| p.rotation))
                .collect();
            constant_rotation(&own, &reference)
        };
        let Some(r) = r else {
            excluded.push(Excluded {
                frame: def.describe().to_string(),
                reason: "never defined in the same frames as the model's frame".into(),
            });
            continue;
        };
        let cand_local = LocalFrame {
            kind: local.kind,
            tentative_to_local: r,
        };
        let scores = linearised_sensitivity(
            trial,
            &def,
            &cand_local,
            opts.fd_step_m,
            Measure::LocalRotation,
        );
        let note = if is_model && def.method() == "triad" {
            fragile(trial, &def, opts.fragile_triad_m)
        } else {
            None
        };
        candidates.push(score(&def, is_model, &scores, note));
    }
    candidates.sort_by(|a, b| {
        if (a.worst_deg_per_cm - b.worst_deg_per_cm).abs() <= 1e-3 {
            a.rms_deg_per_cm.total_cmp(&b.rms_deg_per_cm)
        } else {
            a.worst_deg_per_cm.total_cmp(&b.worst_deg_per_cm)
        }
    });
    Ok(SegmentRanking {
        segment: segment.name.clone(),
        local_frame: local.kind,
        reference_frame: model_def.describe().to_string(),
        candidates,
        excluded,
    })
}

/// [`rank_segment`] for every segment of `model`; `locals[s]` is segment `s`'s local frame (the
/// tentative frame for segments beyond the slice). Segments are ranked in parallel.
pub fn rank_model(
    trial: &Trial,
    model: &Model,
    locals: &[LocalFrame],
    opts: &RankOptions,
) -> Result<Vec<SegmentRanking>, SkinError> {
    (0..model.segments.len())
        .into_par_iter()
        .map(|s| {
            let local = locals.get(s).copied().unwrap_or_else(LocalFrame::tentative);
            rank_segment(trial, model, s, &local, opts)
        })
        .collect()
}

fn score(
    def: &FrameDef,
    is_model: bool,
    scores: &[Angles],
    note: Option<String>,
) -> CandidateScore {
    let mut cells = Vec::with_capacity(scores.len());
    let (mut worst, mut at) = (-1.0, (0usize, Axis::X, 0usize));
    let mut sum2 = 0.0;
    for (idx, s) in scores.iter().enumerate() {
        let (j, axis) = (idx / 3, Axis::ALL[idx % 3]);
        let (c, v) = s.max_component();
        if v > worst {
            worst = v;
            at = (j, axis, c);
        }
        sum2 += s.to_array().iter().map(|v| v * v).sum::<f64>();
        cells.push(CellScore {
            marker: def.marker_labels()[j].clone(),
            axis,
            deg_per_cm: s.to_array(),
        });
    }
    let count = (3 * scores.len()).max(1) as f64;
    CandidateScore {
        frame: def.describe().to_string(),
        method: def.method(),
        markers: def.marker_labels().to_vec(),
        model_frame: is_model,
        worst_deg_per_cm: worst.max(0.0),
        worst_marker: def.marker_labels().get(at.0).cloned().unwrap_or_default(),
        worst_axis: at.1,
        worst_about: Axis::ALL[at.2],
        rms_deg_per_cm: (sum2 / count).sqrt(),
        note,
        cells,
    }
}

/// Why a triad is fragile on this trial (its mean triangle, as the fit's model check), if it
/// is; `None` for a cluster.
fn fragile(trial: &Trial, def: &FrameDef, threshold_m: f64) -> Option<String> {
    if def.method() != "triad" {
        return None;
    }
    let n = trial.markers.n_markers().max(1);
    let mut sides = MeanSides::default();
    for f in trial.markers.raw_metres().chunks_exact(n) {
        if let Some([p1, p2, p3]) = def.triad_points(f) {
            sides.add(&p1, &p2, &p3);
        }
    }
    let Some([a, b, c]) = sides.mean() else {
        return Some("its markers are never present together".into());
    };
    match triangle_shape(a, b, c) {
        None => Some("its mean triangle is degenerate".into()),
        Some(s) if s.incenter_centroid_m < threshold_m => Some(format!(
            "fragile: incenter {:.1} mm from the centroid (near equilateral)",
            s.incenter_centroid_m * 1e3
        )),
        Some(s) if s.min_altitude_m < threshold_m => Some(format!(
            "fragile: smallest altitude {:.1} mm (near collinear)",
            s.min_altitude_m * 1e3
        )),
        Some(_) => None,
    }
}
