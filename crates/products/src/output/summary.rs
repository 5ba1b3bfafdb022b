//! `summary.json`: the fit's geometry, diagnostics, v-marker errors, missing frames and
//! warnings. Lengths in metres, variances in m²; joint vectors in their segment's tentative
//! frame.

use serde_json::{json, Map, Value};

use nalgebra::Matrix3;

use linkfit_core::estimate::euler::NEAR_SINGULAR_RAD;
use linkfit_core::estimate::{ErrorStats, EulerAngles, Fit, Sequence};

fn v3(v: &nalgebra::Vector3<f64>) -> Value {
    json!([v.x, v.y, v.z])
}

/// `sin` of [`NEAR_SINGULAR_RAD`] rounded down: a posture whose `A13 = sin(theta)` is smaller
/// in magnitude is not near the singular configuration of x-y-z, so its angles need not be
/// computed to know it.
const NEAR_SINGULAR_SIN_BELOW: f64 = 0.9998;

/// Whether the x-y-z decomposition of `a` is near its singular configuration (exactly as
/// [`EulerAngles::near_singular`] says, computing the angles only where `|A13|` is close).
fn near_singular(a: &Matrix3<f64>) -> bool {
    a[(0, 2)].abs() >= NEAR_SINGULAR_SIN_BELOW && EulerAngles::of(a, Sequence::Xyz).near_singular
}

/// Frames in which the x-y-z decomposition of a posture is near its singular configuration
/// (|theta| > 89°), for every segment (global posture) and joint (relative posture).
pub fn near_singular_counts(fit: &Fit) -> Vec<(String, usize)> {
    debug_assert!(NEAR_SINGULAR_SIN_BELOW < NEAR_SINGULAR_RAD.sin());
    let mut out = Vec::new();
    for s in &fit.segments {
        let c = s
            .link
            .iter()
            .flatten()
            .filter(|p| near_singular(&p.rotation))
            .count();
        out.push((s.name.clone(), c));
    }
    for j in &fit.joints {
        let pa = &fit.segments[j.parent].link;
        let ch = &fit.segments[j.child].link;
        let c = pa
            .iter()
            .zip(ch.iter())
            .filter(|(u, l)| match (u, l) {
                (Some(u), Some(l)) => {
                    // (A_uᵀ A_l)_13 alone decides most frames; the product only when close.
                    let a13 = u.rotation.column(0).dot(&l.rotation.column(2));
                    a13.abs() >= NEAR_SINGULAR_SIN_BELOW
                        && near_singular(&u.rotation.tr_mul(&l.rotation))
                }
                _ => false,
            })
            .count();
        out.push((j.name.clone(), c));
    }
    out
}

/// v-marker error statistics: `frames`, then `mean_m`, `variance_m2`, `sd_m`, `rms_m`, `max_m`
/// — all `null` when no frame was counted (missing, never zero).
fn stats_value(st: &ErrorStats) -> Value {
    let counted = |v: f64| (st.frames > 0 && v.is_finite()).then_some(v);
    json!({
        "frames": st.frames,
        "mean_m": counted(st.mean_m),
        "variance_m2": counted(st.variance_m2),
        "sd_m": counted(st.sd_m),
        "rms_m": counted(st.rms_m),
        "max_m": counted(st.max_m),
    })
}

/// The content of `summary.json` (keys documented in the README).
pub fn summary_json(fit: &Fit) -> Value {
    let mut segments = Map::new();
    for (i, s) in fit.segments.iter().enumerate() {
        let st = fit.segment_vmarker_stats.get(i);
        segments.insert(
            s.name.clone(),
            json!({
                "length_m": s.length_m,
                "frame_method": s.method.as_str(),
                "frames_with_pose": s.link.present(),
                "vmarker_error": st.map(stats_value),
            }),
        );
    }
    let mut joints = Map::new();
    for j in &fit.joints {
        let sol = &j.solution;
        let warnings: Vec<String> = fit
            .warnings
            .iter()
            .filter(|w| w.joint() == Some(j.name.as_str()))
            .map(|w| w.to_string())
            .collect();
        joints.insert(
            j.name.clone(),
            json!({
                "parent": fit.segments[j.parent].name,
                "child": fit.segments[j.child].name,
                "r_parent_m": v3(&sol.r_parent),
                "r_child_m": v3(&sol.r_child),
                "residual_rms_m": sol.residual_rms_m,
                "condition": sol.condition,
                "singular_values": sol.singular_values,
                "frames_used": sol.frames_used,
                "undetermined": sol.undetermined.is_some(),
                "centre_given": sol.centre_given,
                "warnings": warnings,
            }),
        );
    }
    let mut vmarkers = Map::new();
    for v in &fit.vmarkers {
        let mut entry = Map::new();
        entry.insert("segment".into(), json!(fit.segments[v.segment].name));
        entry.insert("local_m".into(), json!(v.local.as_ref().map(v3)));
        if let Value::Object(st) = stats_value(&v.stats) {
            entry.extend(st);
        }
        vmarkers.insert(v.label.clone(), Value::Object(entry));
    }
    let missing: Vec<Value> = fit
        .missing_runs()
        .iter()
        .map(|r| {
            json!({
                "segment": fit.segments[r.segment].name,
                "reason": r.reason.describe(&fit.labels),
                "first_frame": fit.first_frame as usize + r.first,
                "last_frame": fit.first_frame as usize + r.last,
                "frames": r.last - r.first + 1,
            })
        })
        .collect();
    let singular: Map<String, Value> = near_singular_counts(fit)
        .into_iter()
        .filter(|(_, c)| *c > 0)
        .map(|(n, c)| (n, json!(c)))
        .collect();
    json!({
        "linkfit_version": env!("CARGO_PKG_VERSION"),
        "source": fit.source,
        "model": fit.model,
        "frames": fit.n_frames,
        "first_frame": fit.first_frame,
        "point_rate_hz": fit.point_rate_hz,
        "segments": segments,
        "joints": joints,
        "vmarkers": vmarkers,
        "missing_frames": missing,
        "euler_xyz_near_singular_frames": singular,
        "warnings": fit.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
    })
}

/// The bytes of `dir/summary.json`; a folder without one is not a fit's output folder.
fn read_summary(dir: &std::path::Path) -> Result<Vec<u8>, linkfit_io::Error> {
    use linkfit_io::{Error, ErrorKind};
    let path = dir.join("summary.json");
    std::fs::read(&path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            Error::new(dir, ErrorKind::NotAnOutputFolder)
        } else {
            Error::new(&path, ErrorKind::Os(e))
        }
    })
}

/// Adds (or replaces) the key `input` of `dir/summary.json`, rewriting it atomically.
pub fn record_input(
    dir: &std::path::Path,
    input: &linkfit_data::FitRequest,
) -> Result<(), linkfit_io::Error> {
    use linkfit_io::{Error, ErrorKind};
    let path = dir.join("summary.json");
    let text = read_summary(dir)?;
    let mut v: Value = serde_json::from_slice(&text)
        .map_err(|e| Error::malformed(&path, format!("not JSON: {e}")))?;
    let Some(obj) = v.as_object_mut() else {
        return Err(Error::malformed(&path, "not a JSON object"));
    };
    let input = serde_json::to_value(input)
        .map_err(|e| Error::new(&path, ErrorKind::Unwritable(e.to_string())))?;
    obj.insert("input".into(), input);
    let bytes = serde_json::to_vec_pretty(&v)
        .map_err(|e| Error::new(&path, ErrorKind::Unwritable(e.to_string())))?;
    linkfit_io::atomic::write_bytes_atomic(&path, &bytes)
}

/// The `input` of `dir/summary.json` (see [`linkfit_data::FitRequest`]).
pub fn read_input(dir: &std::path::Path) -> Result<linkfit_data::FitRequest, linkfit_io::Error> {
    read_input_and_summary(dir).map(|(input, _)| input)
}

/// [`read_input`], with the whole `summary.json` it came from (one read of the file).
pub fn read_input_and_summary(
    dir: &std::path::Path,
) -> Result<(linkfit_data::FitRequest, Value), linkfit_io::Error> {
    use linkfit_io::Error;
    let path = dir.join("summary.json");
    let text = read_summary(dir)?;
    let v: Value = serde_json::from_slice(&text)
        .map_err(|e| Error::malformed(&path, format!("not JSON: {e}")))?;
    let input = v.get("input").cloned().ok_or_else(|| {
        Error::malformed(
            &path,
            "no \"input\" key: the folder was written by a linkfit that did not record its input; run linkfit fit again",
        )
    })?;
    let input = serde_json::from_value(input)
        .map_err(|e| Error::malformed(&path, format!("\"input\": {e}")))?;
    Ok((input, v))
}
