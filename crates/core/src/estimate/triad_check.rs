//! The conditioning of each triad of a model on a trial's markers: a triad whose triangle is
//! nearly equilateral (incenter close to centroid, so that the tentative x' axis is the direction
//! between two points millimetres apart) or nearly flat (normal z' ill-defined) turns marker noise
//! into large posture errors, and the check says so with numbers. (The structural checks of a
//! model file live with the model, in `linkfit_data::model::check`.)

use nalgebra::Vector3;

use super::frames::PointIdx;
use linkfit_data::model::{FrameMethod, Model};
use linkfit_data::trial::Trial;

/// How well-conditioned a segment's triad is on a trial's markers.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TriadCondition {
    /// The segment.
    pub segment: String,
    /// Frames in which all three triad points exist (and were measured).
    pub frames: usize,
    /// Mean distance (m) between the triangle's incenter and its centroid: the length of the
    /// baseline that fixes the tentative x' axis.
    pub incenter_centroid_m: f64,
    /// Mean of the triangle's smallest angle (degrees): near 0 the triangle is flat and its
    /// normal z' ill-defined.
    pub smallest_angle_deg: f64,
    /// Mean length of the triangle's longest side (m).
    pub longest_side_m: f64,
    /// Approximate tilt (degrees) of x' caused by 1 mm of independent marker noise:
    /// `atan(1 mm / incenter_centroid_m)` scaled by the spread of the incenter–centroid
    /// difference (`sqrt(2/3)` of the per-marker noise for a near-equilateral triangle).
    pub x_tilt_deg_per_mm_noise: f64,
    /// A warning when the triad is fragile (see [`triad_conditions`]), else `None`.
    pub warning: Option<String>,
}

/// The conditioning of every triad of `model` on `trial` (whose labels must already be the
/// model's marker names), from up to 2000 frames spread evenly over the trial. Whether a triad
/// is fragile is decided by the fit's own check ([`crate::estimate::fit::fragile_triad`], one
/// threshold: [`crate::estimate::fit::FRAGILE_TRIAD_M`], incenter–centroid distance or smallest
/// altitude of the mean triangle), so the model check and the fit always agree; the other
/// fields describe the triangle. A triad whose points never exist together gets a warning
/// saying so. Segments with a cluster frame are not listed.
pub fn triad_conditions(model: &Model, trial: &Trial) -> Vec<TriadCondition> {
    let mk = &trial.markers;
    let n = trial.n_frames();
    let step = n.div_ceil(2000).max(1);
    let mut out = Vec::new();
    for s in &model.segments {
        let FrameMethod::Triad(points) = &s.frame else {
            continue;
        };
        let idx: Option<Vec<PointIdx>> = points
            .iter()
            .map(|p| PointIdx::resolve_in(p, trial, model).ok())
            .collect();
        let k = mk.n_markers();
        let raw = mk.raw_metres();
        let point_at = |f: usize, p: &PointIdx| -> Option<Vector3<f64>> {
            p.eval(&raw[f * k..(f + 1) * k]).ok()
        };
        let (mut count, mut d_sum, mut ang_sum, mut long_sum) = (0usize, 0.0, 0.0, 0.0);
        if let Some(idx) = &idx {
            for f in (0..n).step_by(step) {
                let (Some(a), Some(b), Some(c)) = (
                    point_at(f, &idx[0]),
                    point_at(f, &idx[1]),
                    point_at(f, &idx[2]),
                ) else {
                    continue;
                };
                let (la, lb, lc) = ((b - c).norm(), (a - c).norm(), (a - b).norm());
                let per = la + lb + lc;
                if per <= 0.0 {
                    continue;
                }
                let incenter = (a * la + b * lb + c * lc) / per;
                let centroid = (a + b + c) / 3.0;
                d_sum += (incenter - centroid).norm();
                let angle = |opp: f64, s1: f64, s2: f64| {
                    if s1 * s2 <= 0.0 {
                        0.0
                    } else {
                        ((s1 * s1 + s2 * s2 - opp * opp) / (2.0 * s1 * s2))
                            .clamp(-1.0, 1.0)
                            .acos()
                    }
                };
                let smallest = angle(la, lb, lc)
                    .min(angle(lb, la, lc))
                    .min(angle(lc, la, lb));
                ang_sum += smallest.to_degrees();
                long_sum += la.max(lb).max(lc);
                count += 1;
            }
        }
        let triad: Vec<String> = points.iter().map(|p| p.to_string()).collect();
        let triad = triad.join(", ");
        if count == 0 {
            let missing: Vec<&str> = points
                .iter()
                .flat_map(|p| model.point_markers(p))
                .filter(|m| mk.index_of(m).is_none())
                .collect();
            let why = if missing.is_empty() {
                "never all present in the same frame".to_string()
            } else {
                format!("not in the trial: {}", missing.join(", "))
            };
            out.push(TriadCondition {
                segment: s.name.clone(),
                frames: 0,
                incenter_centroid_m: f64::NAN,
                smallest_angle_deg: f64::NAN,
                longest_side_m: f64::NAN,
                x_tilt_deg_per_mm_noise: f64::NAN,
                warning: Some(format!(
                    "segment {}: triad {triad} cannot be made ({why})",
                    s.name
                )),
            });
            continue;
        }
        let d = d_sum / count as f64;
        let ang = ang_sum / count as f64;
        let tilt = (1e-3 * (2.0f64 / 3.0).sqrt()).atan2(d).to_degrees();
        let warning = crate::estimate::fit::fragile_triad(
            trial,
            &s.name,
            points,
            crate::estimate::fit::FRAGILE_TRIAD_M,
        )
        .map(|w| format!("{w} (1 mm of marker noise tilts x' by about {tilt:.1} deg)"));
        out.push(TriadCondition {
            segment: s.name.clone(),
            frames: count,
            incenter_centroid_m: d,
            smallest_angle_deg: ang,
            longest_side_m: long_sum / count as f64,
            x_tilt_deg_per_mm_noise: tilt,
            warning,
        });
    }
    out
}
