//! What signal conditioning did to the trial behind a fit, for the output folder: the
//! `conditioning` object of `summary.json`, the frames whose link poses rest on filled samples,
//! and the gap lines of the human summary.
//!
//! Frames here are the file's frame numbers (`first_frame` + the 0-based index), and ranges are
//! inclusive (`first_frame ..= last_frame`), as in the `missing_frames` list of `summary.json`.

use std::fmt::Write;

use serde_json::{json, Map, Value};

use linkfit_core::condition::{ConditionReport, FrameRange, MarkerCondition};
use linkfit_core::estimate::{Fit, FrameChoice};
use linkfit_data::model::{FrameMethod, Model};

/// A 0-based half-open range as `{first_frame, last_frame, frames}` in file frame numbers.
fn range_json(r: &FrameRange, first: usize) -> Value {
    json!({
        "first_frame": first + r.start,
        "last_frame": first + r.end - 1,
        "frames": r.len(),
    })
}

/// The segment of the model that carries marker `label`, if any.
fn segment_of<'a>(model: &'a Model, label: &str) -> Option<&'a str> {
    model
        .segments
        .iter()
        .find(|s| s.markers.iter().any(|m| m == label))
        .map(|s| s.name.as_str())
}

fn marker_json(m: &MarkerCondition, model: &Model, first: usize) -> Value {
    let gaps: Vec<Value> = m
        .gaps
        .iter()
        .map(|g| {
            json!({
                "first_frame": first + g.start,
                "last_frame": first + g.start + g.len - 1,
                "frames": g.len,
                "kind": g.kind,
                "fill": g.fill,
            })
        })
        .collect();
    let ranges = |rs: &[FrameRange]| rs.iter().map(|r| range_json(r, first)).collect::<Vec<_>>();
    json!({
        "segment": segment_of(model, &m.label),
        "gaps": {
            "count": m.gaps.len(),
            "longest": m.gaps.iter().map(|g| g.len).max().unwrap_or(0),
            "ranges": gaps,
        },
        "filled": ranges(&m.filled),
        "missing_frames": m.missing_frames,
        "filtered_runs": ranges(&m.filtered_runs),
        "unfiltered_runs": ranges(&m.unfiltered_runs),
    })
}

/// The markers whose samples segment `s`'s tentative frame is made from, under the method the
/// fit used (a triad on a cluster segment uses its first three markers, as the fit does).
fn frame_markers(model: &Model, s: usize, method: FrameChoice) -> Vec<&str> {
    let seg = &model.segments[s];
    match (method, &seg.frame) {
        (FrameChoice::Triad, FrameMethod::Triad(points)) => {
            points.iter().flat_map(|p| model.point_markers(p)).collect()
        }
        (FrameChoice::Triad, FrameMethod::Cluster) => {
            seg.markers.iter().take(3).map(|m| m.as_str()).collect()
        }
        (FrameChoice::Cluster, _) => seg.markers.iter().map(|m| m.as_str()).collect(),
    }
}

/// Per segment (model order), the 0-based frames whose link pose rests on filled samples: those
/// in which a marker of its own tentative frame, or of an ancestor's, was filled (a child's link
/// origin is built from its parent's pose, paper Eq. 4–5). Only frames with a link pose are
/// listed; the joint vectors of Step 2 use every frame and are not attributed.
pub fn filled_pose_frames(fit: &Fit, model: &Model, report: &ConditionReport) -> Vec<Vec<bool>> {
    let n = fit.n_frames;
    let ns = fit.segments.len().min(model.segments.len());
    let mut own: Vec<Vec<bool>> = vec![vec![false; n]; ns];
    for (s, flags) in own.iter_mut().enumerate() {
        for label in frame_markers(model, s, fit.segments[s].method) {
            let Some(m) = report.markers.iter().find(|m| m.label == label) else {
                continue;
            };
            for r in &m.filled {
                for f in flags.iter_mut().take(r.end.min(n)).skip(r.start) {
                    *f = true;
                }
            }
        }
    }
    // Parents precede children in the model, so one pass down the tree suffices.
    let mut out = own;
    for s in 0..ns {
        if let Some(p) = model.segments[s].parent.filter(|&p| p < s) {
            let (head, tail) = out.split_at_mut(s);
            for (f, pf) in tail[0].iter_mut().zip(&head[p]) {
                *f |= *pf;
            }
        }
    }
    for (s, flags) in out.iter_mut().enumerate() {
        for (f, pose) in flags.iter_mut().zip(&fit.segments[s].link.poses) {
            *f &= pose.is_ok();
        }
    }
    out
}

/// Maximal runs of `true` as half-open 0-based ranges.
fn runs(flags: &[bool]) -> Vec<FrameRange> {
    let mut out = Vec::new();
    let mut f = 0;
    while f < flags.len() {
        if !flags[f] {
            f += 1;
            continue;
        }
        let start = f;
        while f < flags.len() && flags[f] {
            f += 1;
        }
        out.push(FrameRange { start, end: f });
    }
    out
}

/// The `conditioning` object of `summary.json`: the options, the low-pass filter applied (order,
/// cut-off and its convention, or `null`), totals, and per marker of the trial (keyed by label,
/// with the model `segment` carrying it or `null`): its gaps in the input (count, longest, and
/// each range with its kind and what the filling did), the ranges filled by the spline (these
/// samples are estimates, not measurements), the frames still missing, and the runs filtered and
/// left unfiltered (too short for the filter's edge padding).
pub fn conditioning_json(report: &ConditionReport, model: &Model) -> Value {
    let first = report.first_frame as usize;
    let markers: Map<String, Value> = report
        .markers
        .iter()
        .map(|m| (m.label.clone(), marker_json(m, model, first)))
        .collect();
    json!({
        "fill_gaps_max_frames": report.options.fill_gaps_max_frames,
        "lowpass": report.filter,
        "zero_samples_as_missing": report.zero_samples,
        "filled_samples": report.filled_samples,
        "missing_samples": report.missing_samples,
        "markers": markers,
    })
}

/// Adds conditioning to a `summary.json` value made by [`super::summary_json`]: the
/// `conditioning` object ([`conditioning_json`]) and, under each segment, `filled_frames`: the
/// ranges of frames whose link pose rests on filled samples ([`filled_pose_frames`]).
pub fn add_conditioning(summary: &mut Value, fit: &Fit, model: &Model, report: &ConditionReport) {
    let first = fit.first_frame as usize;
    let flags = filled_pose_frames(fit, model, report);
    if let Some(segments) = summary.get_mut("segments").and_then(Value::as_object_mut) {
        for (s, seg_flags) in fit.segments.iter().zip(&flags) {
            if let Some(entry) = segments.get_mut(&s.name).and_then(Value::as_object_mut) {
                let ranges: Vec<Value> = runs(seg_flags)
                    .iter()
                    .map(|r| range_json(r, first))
                    .collect();
                entry.insert("filled_frames".into(), Value::Array(ranges));
            }
        }
    }
    if let Some(obj) = summary.as_object_mut() {
        obj.insert("conditioning".into(), conditioning_json(report, model));
    }
}

/// The gap lines of the human summary: for every marker of the model, its gaps (count, longest,
/// frames filled, frames still missing) — only markers with gaps are listed — and the filter.
pub fn conditioning_text(report: &ConditionReport, model: &Model) -> String {
    let mut s = String::new();
    if report.zero_samples > 0 {
        let _ = writeln!(
            s,
            "\n{} samples at exactly (0, 0, 0) taken as missing (an exporter's occlusions)",
            report.zero_samples
        );
    }
    if let Some(f) = &report.filter {
        let _ = writeln!(
            s,
            "\nlow-pass: Butterworth order {} forwards and backwards, cut-off {} Hz ({:?}), pad {} samples",
            f.order, f.cutoff_hz, f.convention, f.pad_len
        );
    }
    let rows: Vec<&MarkerCondition> = model
        .segments
        .iter()
        .flat_map(|seg| &seg.markers)
        .filter_map(|l| report.markers.iter().find(|m| &m.label == l))
        .filter(|m| !m.gaps.is_empty())
        .collect();
    if rows.is_empty() {
        let _ = writeln!(s, "\ngaps: none in the model's markers");
        return s;
    }
    let _ = writeln!(
        s,
        "\ngaps (model markers)  gaps  longest  filled  still missing"
    );
    let first = report.first_frame as usize;
    for m in rows {
        let filled: usize = m.filled.iter().map(|r| r.len()).sum();
        let longest = m.gaps.iter().max_by_key(|g| g.len);
        let _ = writeln!(
            s,
            "{:<20} {:>5} {:>8} {:>7} {:>14}{}",
            m.label,
            m.gaps.len(),
            longest.map_or(0, |g| g.len),
            filled,
            m.missing_frames,
            longest.map_or(String::new(), |g| format!(
                "   (longest: frames {}-{})",
                first + g.start,
                first + g.start + g.len - 1
            )),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_maximal() {
        let t = true;
        let f = false;
        assert_eq!(
            runs(&[t, t, f, t, f, f, t]),
            vec![
                FrameRange { start: 0, end: 2 },
                FrameRange { start: 3, end: 4 },
                FrameRange { start: 6, end: 7 }
            ]
        );
        assert!(runs(&[f, f]).is_empty());
    }
}
