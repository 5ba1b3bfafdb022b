//! Static calibration of anatomical landmarks (CAST: Cappozzo, Catani, Della Croce & Leardini
//! 1995).
//!
//! In a standing (static) trial every segment's markers and its landmarks are all present.
//! [`calibrate`] takes, per segment with landmarks, the mean shape of markers and landmarks
//! together, rigidly aligned over the static frames (generalised Procrustes, as the cluster
//! method of Step 1 does; m, in the segment's calibration frame). In another trial of the same
//! subject where the landmark markers were taken off, [`StaticCalibration::reconstruct`] fits
//! the segment's markers present in each frame (three or more) to their calibrated shape
//! (Söderkvist–Wedin / Kabsch) and places each landmark where that rigid fit puts it: a virtual
//! marker pushed into the trial under the landmark's name, so that anatomical frames and joint
//! angles exist for the walk too.
//!
//! Checks, all with named markers and millimetres:
//! - a landmark or marker absent from the static trial is an error;
//! - a walk whose cluster is not the static one (a marker moved, renamed, or on another
//!   subject) is an error: the median distance between two cluster markers over the walk must
//!   be within [`CalibrationOptions::max_distance_change_m`] of the static trial's;
//! - in a single frame, a marker the rigid fit leaves further than
//!   [`CalibrationOptions::max_marker_residual_m`] from its calibrated place (a swap, a ghost,
//!   a sample at the lab's origin) is dropped and the fit redone from the others; if three good
//!   markers do not remain, the landmark is missing in that frame, with the reason.

use nalgebra::Vector3;

use super::frames::{kabsch, ClusterReference, MissingReason};
use linkfit_data::model::Model;
use linkfit_data::trial::Trial;

/// Options of the static calibration and reconstruction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationOptions {
    /// Largest change (m) of the median distance between two cluster markers from the static
    /// trial to the trial being reconstructed. Default 10 mm.
    pub max_distance_change_m: f64,
    /// Largest distance (m) between a marker and its place in the rigidly fitted calibrated
    /// shape, in one frame. Default 10 mm.
    pub max_marker_residual_m: f64,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            max_distance_change_m: 0.010,
            max_marker_residual_m: 0.010,
        }
    }
}

/// What is wrong with a static calibration or its use.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// The static trial lacks a landmark or marker of a segment with landmarks.
    #[error("static trial {source_name}: segment {segment}: {kind} {name} is {why}; a static trial must show every landmark and marker of the segment")]
    StaticPointMissing {
        /// The static trial.
        source_name: String,
        /// The segment.
        segment: String,
        /// `landmark` or `marker`.
        kind: &'static str,
        /// Its model name.
        name: String,
        /// `absent` or `never present`.
        why: &'static str,
    },
    /// The static trial has no frame with the whole segment.
    #[error("static trial {source_name}: segment {segment}: no frame has all its markers and landmarks (or they are collinear)")]
    StaticShapeUndefined {
        /// The static trial.
        source_name: String,
        /// The segment.
        segment: String,
    },
    /// A segment of the trial has fewer than three of its calibrated markers.
    #[error("{source_name}: segment {segment}: only {present} of its calibrated markers ({markers}) are in the trial; three are needed to place its landmarks")]
    TooFewMarkers {
        /// The trial.
        source_name: String,
        /// The segment.
        segment: String,
        /// How many are present.
        present: usize,
        /// The calibrated markers.
        markers: String,
    },
    /// A cluster of the trial does not match the static trial's.
    #[error("{0}")]
    ClusterMismatch(Box<ClusterMismatch>),
    /// A tolerance of [`CalibrationOptions`] is negative or not finite.
    #[error("the cluster tolerance ({what}) must be a length ≥ 0, not {value_m} m")]
    BadTolerance {
        /// Which tolerance: `distance change` or `marker residual`.
        what: &'static str,
        /// The value given (m).
        value_m: f64,
    },
    /// The trial cannot hold the reconstructed landmark's trajectory.
    #[error("{source_name}: cannot add landmark {name}: {error}")]
    LandmarkNotAdded {
        /// The trial.
        source_name: String,
        /// The landmark.
        name: String,
        /// Why.
        error: linkfit_data::trial::MarkersError,
    },
}

/// A trial's cluster whose inter-marker distances differ from the static trial's.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterMismatch {
    /// The trial.
    pub source_name: String,
    /// The static trial.
    pub static_source: String,
    /// The segment.
    pub segment: String,
    /// The marker whose distances changed most.
    pub marker: String,
    /// The other marker of the worst pair.
    pub other: String,
    /// Median distance in the trial (mm).
    pub distance_mm: f64,
    /// Distance in the static trial (mm).
    pub static_mm: f64,
    /// Difference (mm).
    pub change_mm: f64,
    /// Tolerance (mm).
    pub tolerance_mm: f64,
}

impl std::fmt::Display for ClusterMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let ClusterMismatch {
            source_name,
            static_source,
            segment,
            marker,
            other,
            distance_mm,
            static_mm,
            change_mm,
            tolerance_mm,
        } = self;
        write!(f, "{source_name}: segment {segment}: the cluster does not match the static trial {static_source}: marker {marker} is {distance_mm:.1} mm from {other} here but {static_mm:.1} mm in the static trial ({change_mm:+.1} mm, tolerance {tolerance_mm:.1} mm); check the labels, use the static trial of this session, or allow a larger cluster tolerance")
    }
}

/// One segment's calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentCalibration {
    /// Segment name.
    pub segment: String,
    /// The segment's markers and their calibrated positions (m, calibration frame).
    pub markers: Vec<(String, Vector3<f64>)>,
    /// The landmarks and their calibrated positions (m, calibration frame).
    pub landmarks: Vec<(String, Vector3<f64>)>,
    /// Static frames used.
    pub frames: usize,
}

/// Landmarks calibrated in a static trial.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticCalibration {
    /// The static trial's source.
    pub source: String,
    /// Per segment with landmarks, in the model's order.
    pub segments: Vec<SegmentCalibration>,
}

/// Why a reconstructed landmark is missing in a frame.
#[derive(Debug, Clone, PartialEq)]
pub enum LandmarkGap {
    /// Fewer than three good cluster markers (how many were usable).
    TooFewMarkers(usize),
}

/// One landmark reconstructed in a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct ReconstructedLandmark {
    /// Landmark name (now a marker label of the trial).
    pub name: String,
    /// Its segment.
    pub segment: String,
    /// Frames in which it was placed.
    pub frames: usize,
    /// `(frame, reason)` where it could not be placed.
    pub missing: Vec<(usize, LandmarkGap)>,
}

/// What [`StaticCalibration::reconstruct`] did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Reconstruction {
    /// Landmarks added to the trial.
    pub landmarks: Vec<ReconstructedLandmark>,
    /// `(segment, marker, frames)`: markers dropped from single frames' fits as outliers.
    pub outliers: Vec<(String, String, usize)>,
    /// Landmarks already measured in the trial, left as they are.
    pub measured: Vec<String>,
}

/// Calibrates every segment of `model` that has landmarks on the static trial (labels already
/// the model's names).
pub fn calibrate(
    static_trial: &Trial,
    model: &Model,
) -> Result<StaticCalibration, CalibrationError> {
    let src = static_trial.source_name();
    let mut segments = Vec::new();
    for seg in model.segments.iter().filter(|s| !s.landmarks.is_empty()) {
        let mut idx = Vec::new();
        for (kind, names) in [("marker", &seg.markers), ("landmark", &seg.landmarks)] {
            for m in names {
                let missing = |why| CalibrationError::StaticPointMissing {
                    source_name: src.clone(),
                    segment: seg.name.clone(),
                    kind,
                    name: m.clone(),
                    why,
                };
                let i = static_trial
                    .markers
                    .index_of(m)
                    .ok_or_else(|| missing("absent"))?;
                if static_trial.markers.valid_frames(i) == 0 {
                    return Err(missing("never present"));
                }
                idx.push(i);
            }
        }
        let reference = ClusterReference::from_trial(static_trial, &idx).ok_or_else(|| {
            CalibrationError::StaticShapeUndefined {
                source_name: src.clone(),
                segment: seg.name.clone(),
            }
        })?;
        let nm = seg.markers.len();
        let frames = (0..static_trial.n_frames())
            .filter(|&t| idx.iter().all(|&i| static_trial.markers.is_present(t, i)))
            .count();
        segments.push(SegmentCalibration {
            segment: seg.name.clone(),
            markers: seg
                .markers
                .iter()
                .cloned()
                .zip(reference.shape[..nm].iter().copied())
                .collect(),
            landmarks: seg
                .landmarks
                .iter()
                .cloned()
                .zip(reference.shape[nm..].iter().copied())
                .collect(),
            frames,
        });
    }
    Ok(StaticCalibration {
        source: src,
        segments,
    })
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    Some(v[v.len() / 2])
}

impl StaticCalibration {
    /// Adds to `trial` (labels already the model's names) every calibrated landmark it lacks,
    /// reconstructed frame by frame from the segment's markers (module documentation). A
    /// landmark already in the trial is left as measured.
    pub fn reconstruct(
        &self,
        trial: &mut Trial,
        opts: &CalibrationOptions,
    ) -> Result<Reconstruction, CalibrationError> {
        for (what, v) in [
            ("distance change", opts.max_distance_change_m),
            ("marker residual", opts.max_marker_residual_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CalibrationError::BadTolerance { what, value_m: v });
            }
        }
        let src = trial.source_name();
        let mut report = Reconstruction::default();
        let n = trial.n_frames();
        for cal in &self.segments {
            let to_add: Vec<&(String, Vector3<f64>)> = cal
                .landmarks
                .iter()
                .filter(|(l, _)| match trial.markers.index_of(l) {
                    Some(i) if trial.markers.valid_frames(i) > 0 => {
                        report.measured.push(l.clone());
                        false
                    }
                    _ => true,
                })
                .collect();
            if to_add.is_empty() {
                continue;
            }
            // Calibrated markers present in the trial.
            let present: Vec<(usize, Vector3<f64>, &str)> = cal
                .markers
                .iter()
                .filter_map(|(m, q)| trial.markers.index_of(m).map(|i| (i, *q, m.as_str())))
                .collect();
            if present.len() < 3 {
                return Err(CalibrationError::TooFewMarkers {
                    source_name: src.clone(),
                    segment: cal.segment.clone(),
                    present: present.len(),
                    markers: cal
                        .markers
                        .iter()
                        .map(|(m, _)| m.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                });
            }
            self.check_distances(trial, cal, &present, opts, &src)?;
            let mut outlier_counts = vec![0usize; present.len()];
            let mut placed: Vec<Vec<Option<Vector3<f64>>>> = vec![vec![None; n]; to_add.len()];
            let mut gaps: Vec<(usize, LandmarkGap)> = Vec::new();
            let q: Vec<Vector3<f64>> = present.iter().map(|p| p.1).collect();
            for t in 0..n {
                let p: Vec<Vector3<f64>> = present
                    .iter()
                    .map(|(i, _, _)| trial.markers.get(t, *i).unwrap_or_else(Vector3::zeros))
                    .collect();
                let mut use_idx: Vec<usize> = (0..present.len())
                    .filter(|&k| trial.markers.is_present(t, present[k].0))
                    .collect();
                let pose = loop {
                    if use_idx.len() < 3 {
                        break Err(MissingReason::TooFewClusterMarkers(use_idx.len()));
                    }
                    let Ok(pose) = kabsch(&q, &p, &use_idx) else {
                        break Err(MissingReason::Collinear);
                    };
                    let worst = use_idx
                        .iter()
                        .map(|&k| (k, (pose.transform(&q[k]) - p[k]).norm()))
                        .max_by(|a, b| a.1.total_cmp(&b.1));
                    match worst {
                        Some((k, r)) if r > opts.max_marker_residual_m => {
                            outlier_counts[k] += 1;
                            use_idx.retain(|&x| x != k);
                        }
                        _ => break Ok(pose),
                    }
                };
                match pose {
                    Ok(pose) => {
                        for (slot, (_, local)) in placed.iter_mut().zip(&to_add) {
                            slot[t] = Some(pose.transform(local));
                        }
                    }
                    Err(_) => gaps.push((t, LandmarkGap::TooFewMarkers(use_idx.len()))),
                }
            }
            for (k, c) in outlier_counts.iter().enumerate() {
                if *c > 0 {
                    report
                        .outliers
                        .push((cal.segment.clone(), present[k].2.to_string(), *c));
                }
            }
            for ((name, _), samples) in to_add.iter().zip(placed) {
                let frames = samples.iter().filter(|s| s.is_some()).count();
                match trial.markers.index_of(name) {
                    Some(i) => {
                        for (t, s) in samples.iter().enumerate() {
                            trial.markers.set(t, i, *s);
                        }
                    }
                    None => trial
                        .markers
                        .push_marker(name.clone(), &samples)
                        .map_err(|error| CalibrationError::LandmarkNotAdded {
                            source_name: src.clone(),
                            name: name.clone(),
                            error,
                        })?,
                }
                report.landmarks.push(ReconstructedLandmark {
                    name: name.clone(),
                    segment: cal.segment.clone(),
                    frames,
                    missing: gaps.clone(),
                });
            }
        }
        Ok(report)
    }

    /// The cluster check: median inter-marker distances against the static shape's.
    pub(crate) fn check_distances(
        &self,
        trial: &Trial,
        cal: &SegmentCalibration,
        present: &[(usize, Vector3<f64>, &str)],
        opts: &CalibrationOptions,
        src: &str,
    ) -> Result<(), CalibrationError> {
        let n = trial.n_frames();
        let step = n.div_ceil(2000).max(1);
        let mut worst: Option<(usize, usize, f64, f64)> = None;
        let mut score = vec![0.0f64; present.len()];
        for a in 0..present.len() {
            for b in a + 1..present.len() {
                let d: Vec<f64> = (0..n)
                    .step_by(step)
                    .filter_map(|t| {
                        Some(
                            (trial.markers.get(t, present[a].0)?
                                - trial.markers.get(t, present[b].0)?)
                            .norm(),
                        )
                    })
                    .collect();
                let Some(m) = median(d) else { continue };
                let s = (present[a].1 - present[b].1).norm();
                let change = (m - s).abs();
                if change > opts.max_distance_change_m {
                    score[a] += change;
                    score[b] += change;
                    if worst.is_none_or(|w| change > (w.2 - w.3).abs()) {
                        worst = Some((a, b, m, s));
                    }
                }
            }
        }
        if let Some((a, b, m, s)) = worst {
            // Name the marker in most (and largest) bad pairs.
            let (marker, other) = if score[a] >= score[b] { (a, b) } else { (b, a) };
            return Err(CalibrationError::ClusterMismatch(Box::new(
                ClusterMismatch {
                    source_name: src.to_string(),
                    static_source: self.source.clone(),
                    segment: cal.segment.clone(),
                    marker: present[marker].2.to_string(),
                    other: present[other].2.to_string(),
                    distance_mm: m * 1e3,
                    static_mm: s * 1e3,
                    change_mm: (m - s) * 1e3,
                    tolerance_mm: opts.max_distance_change_m * 1e3,
                },
            )));
        }
        Ok(())
    }
}
