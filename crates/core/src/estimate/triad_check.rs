//! The conditioning of each triad of a model on a trial's markers: a triad whose triangle is
//! nearly equilateral (incenter close to centroid, so that the tentative x' axis is the direction
//! between two points millimetres apart) or nearly flat (normal z' ill-defined) turns marker noise
//! into large posture errors, and the check says so with numbers. (The structural checks of a
//! model file live with the model, in `linkfit_data::model::check`.)

use nalgebra::Vector3;

use super::frames::{triangle_shape, MeanSides};
use super::points::PointIdx;
use super::warning::Warning;
use linkfit_data::model::{FrameMethod, Model, Point};
use linkfit_data::trial::Trial;

/// The one threshold (m) of the fragile-triad check, used by the fit
/// ([`super::FitOptions::fragile_triad_m`]) and the model check ([`triad_conditions`]): a triad is fragile when its mean triangle's
/// incenter lies closer than this to its centroid (x' is the direction between the two) or its
/// smallest altitude is below it (z' is the normal of a nearly flat triangle). 10 mm: with 1 mm
/// marker noise, the direction between two points 10 mm apart swings by a few degrees, which
/// moves a joint centre 10 cm from the origin by about 5 mm; the paper's pelvis triad (about
/// 8 mm) is below it, every other triad of the paper's model (over 30 mm) far above.
pub const FRAGILE_TRIAD_M: f64 = 0.01;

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
/// is fragile is decided by the fit's own check ([`fragile_triad`], one
/// threshold: [`FRAGILE_TRIAD_M`], incenter–centroid distance or smallest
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
        let warning = fragile_triad(trial, &s.name, points, FRAGILE_TRIAD_M)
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
pub(crate) fn triad_check(
    trial: &Trial,
    segment: &str,
    points: &[PointIdx; 3],
    threshold_m: f64,
) -> Option<Warning> {
    let n = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    let step = trial.n_frames().div_ceil(2000).max(1);
    let mut sides = MeanSides::default();
    for t in (0..trial.n_frames()).step_by(step) {
        let f = &raw[t * n..(t + 1) * n];
        if let (Ok(p1), Ok(p2), Ok(p3)) = (points[0].eval(f), points[1].eval(f), points[2].eval(f))
        {
            sides.add(&p1, &p2, &p3);
        }
    }
    let [a, b, c] = sides.mean()?;
    let shape = triangle_shape(a, b, c);
    let (ic, alt) = shape.map_or((0.0, 0.0), |s| (s.incenter_centroid_m, s.min_altitude_m));
    (ic < threshold_m || alt < threshold_m).then(|| Warning::FragileTriad {
        segment: segment.to_string(),
        incenter_centroid_m: ic,
        min_altitude_m: alt,
    })
}
