//! The conditioning of each triad of a model on a trial's markers: a triad whose triangle is
//! nearly equilateral (incenter close to centroid, so that the tentative x' axis is the direction
//! between two points millimetres apart) or nearly flat (normal z' ill-defined) turns marker noise
//! into large posture errors, and the check says so with numbers. (The structural checks of a
//! model file live with the model, in `linkfit_data::model::check`.)

use nalgebra::Vector3;

use super::frames::{kabsch, triad_frame, triangle_shape, MeanSides};
use super::points::PointIdx;
use super::warning::Warning;
use linkfit_data::model::{FrameMethod, Model, Point};
use linkfit_data::trial::Trial;

/// The geometric floor (m) of the fragile-triad check, used by the fit
/// ([`super::FitOptions::fragile_triad_m`]) and the model check ([`triad_conditions`]): a triad
/// whose mean triangle has its incenter closer than this to its centroid, or its smallest
/// altitude below it, is fragile whatever the trial shows — 2 mm is twice the noise of a good
/// camera system, so the axis between the two points means nothing on any other recording.
pub const FRAGILE_TRIAD_M: f64 = 0.002;

/// The orientation error (degrees, RMS over the trial) above which a triad is fragile: the
/// angle between the triad's frame and the least-squares rigid fit of its mean triangle to the
/// same three markers. 2°: the cluster fits of the corpus's real recordings differ from their
/// triads by 1–2° where the triads are sound; the fragile ones measured (incenter 5–15 mm from
/// the centroid, sides varying by 1–20 mm) by 5–30°.
pub const FRAGILE_TRIAD_DEG: f64 = 2.0;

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
    // Second pass: how far the triad's frame turns against the rigid fit of the mean
    // triangle to the same three points, and how much the sides vary.
    let reference = reference_triangle(a, b, c);
    let ref_frame = reference
        .as_ref()
        .and_then(|r| triad_frame(&r[0], &r[1], &r[2]).ok());
    let (mut sq_angle, mut count) = (0.0, 0usize);
    let mut sq_sides = [0.0f64; 3];
    for t in (0..trial.n_frames()).step_by(step) {
        let f = &raw[t * n..(t + 1) * n];
        let (Ok(p1), Ok(p2), Ok(p3)) = (points[0].eval(f), points[1].eval(f), points[2].eval(f))
        else {
            continue;
        };
        let s = [(p2 - p3).norm(), (p1 - p3).norm(), (p1 - p2).norm()];
        for k in 0..3 {
            sq_sides[k] += (s[k] - [a, b, c][k]).powi(2);
        }
        let angle = match (&reference, &ref_frame, triad_frame(&p1, &p2, &p3)) {
            (Some(r), Some(rf), Ok(tf)) => match kabsch(r, &[p1, p2, p3], &[0, 1, 2]) {
                Ok(rigid) => {
                    let predicted = rigid.rotation * rf.rotation;
                    let cos = ((tf.rotation.tr_mul(&predicted)).trace() - 1.0) / 2.0;
                    cos.clamp(-1.0, 1.0).acos()
                }
                Err(_) => std::f64::consts::PI,
            },
            // A frame the triad cannot make counts as the largest error.
            _ => std::f64::consts::PI,
        };
        sq_angle += angle * angle;
        count += 1;
    }
    let k = count.max(1) as f64;
    let error_deg = (sq_angle / k).sqrt().to_degrees();
    let side_sd = sq_sides.iter().map(|s| (s / k).sqrt()).fold(0.0, f64::max);
    (ic < threshold_m || alt < threshold_m || error_deg >= FRAGILE_TRIAD_DEG).then(|| {
        Warning::FragileTriad {
            segment: segment.to_string(),
            incenter_centroid_m: ic,
            min_altitude_m: alt,
            side_sd_m: side_sd,
            orientation_error_deg: error_deg,
        }
    })
}

/// The triangle with side lengths `a, b, c` (m; `a` opposite the first point), centred on its
/// centroid in the x-y plane; `None` when the lengths make no triangle.
fn reference_triangle(a: f64, b: f64, c: f64) -> Option<[Vector3<f64>; 3]> {
    if !(a > 0.0 && b > 0.0 && c > 0.0) {
        return None;
    }
    let x3 = (b * b + c * c - a * a) / (2.0 * c);
    let h2 = b * b - x3 * x3;
    if h2 <= 0.0 {
        return None;
    }
    let p = [
        Vector3::zeros(),
        Vector3::new(c, 0.0, 0.0),
        Vector3::new(x3, h2.sqrt(), 0.0),
    ];
    let centroid = (p[0] + p[1] + p[2]) / 3.0;
    Some(p.map(|q| q - centroid))
}
