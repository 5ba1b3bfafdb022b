//! What the global solver adds to an output folder: `residuals.csv` (per frame: status,
//! iterations, start, residual RMS, and every marker's residual), the `solver` object of
//! `summary.json` (and `compared_solver` with `--compare-solvers`), and the lines `linkfit fit`
//! prints. Distances in metres.

use linkfit_io::rows::write_rows;

use super::tables::push_frame_time;
use std::fmt::Write as _;
use std::io::Write;

use serde_json::{json, Map, Value};

use linkfit_core::estimate::{ErrorStats, Fit};
use linkfit_core::solver::{FrameStatus, GlobalReport, Start};
use linkfit_data::SolverChoice;
use linkfit_io::number::{push_fixed, push_u64};

const DIST_DECIMALS: u32 = 6;

fn status_name(s: FrameStatus) -> &'static str {
    match s {
        FrameStatus::Converged => "converged",
        FrameStatus::MaxIterations => "max_iterations",
        FrameStatus::Stalled => "stalled",
        FrameStatus::TooFewMarkers => "too_few_markers",
    }
}

fn start_name(s: Start) -> &'static str {
    match s {
        Start::Warm => "warm",
        Start::Cold => "cold",
        Start::Rigid => "rigid",
    }
}

/// Writes `residuals.csv`: `frame,time_s,status,iterations,start,markers_used,rms_m`, then per
/// fitted marker `<label>_m`, the distance (m) between the marker and its model position in the
/// global solution; empty where the marker is missing, its segment has no pose, or the frame
/// did not converge. `frame` is the file's frame number; `status` is `converged`,
/// `max_iterations`, `stalled` or `too_few_markers`; `start` is `warm` (the previous frame's
/// solution), `cold` (the per-segment chain) or `rigid` (the chain in its mean posture).
pub fn residuals_csv(fit: &Fit, g: &GlobalReport, w: &mut impl Write) -> std::io::Result<()> {
    let mut head = String::from("frame,time_s,status,iterations,start,markers_used,rms_m");
    for (label, ..) in &g.markers {
        let _ = write!(head, ",{label}_m");
    }
    head.push('\n');
    w.write_all(head.as_bytes())?;
    write_rows(w, g.frames.len(), |t, buf| {
        let f = &g.frames[t];
        push_frame_time(buf, fit, t);
        buf.push(b',');
        buf.extend_from_slice(status_name(f.status).as_bytes());
        buf.push(b',');
        push_u64(buf, f.iterations as u64);
        buf.push(b',');
        buf.extend_from_slice(start_name(f.start).as_bytes());
        buf.push(b',');
        push_u64(buf, f.markers_used as u64);
        buf.push(b',');
        if let Some(r) = f.rms_m {
            push_fixed(buf, r, DIST_DECIMALS);
        }
        for i in 0..g.markers.len() {
            buf.push(b',');
            if let Some(r) = g.residual(t, i) {
                push_fixed(buf, r, DIST_DECIMALS);
            }
        }
        buf.push(b'\n');
    })
}

fn stats(s: &ErrorStats) -> Value {
    json!({
        "frames": s.frames,
        "mean_m": s.mean_m,
        "sd_m": s.sd_m,
        "rms_m": s.rms_m,
        "max_m": s.max_m,
    })
}

/// The `solver` object of `summary.json` for a fit by `solver`; with the global solver's
/// report `g`: its options, joints (type, axes in the link frames, where they came from, how
/// far the per-segment motion was from the joint type), markers (segment, weight, position in
/// the link, residual statistics), frames converged, iterations, the per-frame residual RMS,
/// the runs of frames that did not converge with their reason, and the segments whose marker
/// positions came from a static trial.
pub fn solver_json(fit: &Fit, solver: SolverChoice, g: Option<&GlobalReport>) -> Value {
    let Some(g) = g.filter(|_| solver == SolverChoice::Global) else {
        return json!({ "name": solver.as_str() });
    };
    let mut markers = Map::new();
    for ((label, seg, local, weight), st) in g.markers.iter().zip(&g.marker_stats) {
        markers.insert(
            label.clone(),
            json!({
                "segment": fit.segments.get(*seg).map(|s| s.name.as_str()),
                "weight": weight,
                "local_m": local,
                "residual": stats(st),
            }),
        );
    }
    let not_converged: Vec<Value> = g
        .failed_runs()
        .into_iter()
        .map(|(status, first, last)| {
            json!({
                "first_frame": fit.first_frame as usize + first,
                "last_frame": fit.first_frame as usize + last,
                "frames": last - first + 1,
                "status": status_name(status),
                "reason": status.describe(&g.options.solver),
            })
        })
        .collect();
    let (mean_it, max_it) = g.iterations();
    let mut starts = Map::new();
    for s in [Start::Warm, Start::Cold, Start::Rigid] {
        let c = g
            .frames
            .iter()
            .filter(|f| f.start == s && f.status.converged())
            .count();
        starts.insert(start_name(s).into(), json!(c));
    }
    let o = &g.options.solver;
    json!({
        "name": "global",
        "options": {
            "max_iterations": o.max_iterations,
            "step_tolerance": o.step_tolerance,
            "min_lever_arm_m": o.min_lever_arm_m,
            "max_origin_sd_ratio": o.max_origin_sd_ratio,
            "warm_start": o.warm_start,
            "min_axis_spread_rad": g.options.min_axis_spread_rad,
        },
        "joints": g.joints,
        "markers": markers,
        "frames": g.frames.len(),
        "converged_frames": g.converged(),
        "converged_from": starts,
        "retried_frames": g.frames.iter().filter(|f| f.retried).count(),
        "iterations_mean": mean_it,
        "iterations_max": max_it,
        "frame_residual_rms": stats(&g.frame_rms_stats),
        "not_converged": not_converged,
        "markers_from_static": g.markers_from_static,
    })
}

/// The `compared_solver` object of `summary.json`: the other solver's name, v-marker error
/// statistics per marker and segment (Eq. 8 on its own link poses), and for the global solver
/// its `solver` object.
pub fn compared_json(other: &Fit, solver: SolverChoice, g: Option<&GlobalReport>) -> Value {
    let mut vm = Map::new();
    for v in &other.vmarkers {
        vm.insert(v.label.clone(), stats(&v.stats));
    }
    let mut seg = Map::new();
    for (s, st) in other.segments.iter().zip(&other.segment_vmarker_stats) {
        seg.insert(s.name.clone(), stats(st));
    }
    json!({
        "name": solver.as_str(),
        "vmarker_error": vm,
        "segment_vmarker_error": seg,
        "solver": (solver == SolverChoice::Global).then(|| solver_json(other, solver, g)),
    })
}

/// The lines `linkfit fit` prints about the global solver.
pub fn global_text(fit: &Fit, g: &GlobalReport) -> String {
    let mut s = String::new();
    let (mean_it, max_it) = g.iterations();
    let _ = writeln!(
        s,
        "\nglobal solver: {} of {} frames converged, iterations mean {:.2} (max {}), residual RMS per frame mean {:.2} mm (max {:.2} mm)",
        g.converged(),
        g.frames.len(),
        mean_it,
        max_it,
        g.frame_rms_stats.mean_m * 1e3,
        g.frame_rms_stats.max_m * 1e3
    );
    for j in &g.joints {
        if j.joint_type == "spherical" {
            continue;
        }
        let f = |a: Option<[f64; 3]>| {
            a.map_or("-".into(), |a| {
                format!("({:.3}, {:.3}, {:.3})", a[0], a[1], a[2])
            })
        };
        let _ = writeln!(
            s,
            "  joint {} {}: axis {} in the parent, {} in the child ({}), off-axis {:.2}",
            j.name,
            j.joint_type,
            f(j.axis_parent),
            f(j.axis_child),
            j.axis_source.join(", "),
            j.off_axis_rms.unwrap_or(f64::NAN)
        );
    }
    for (status, first, last) in g.failed_runs() {
        let _ = writeln!(
            s,
            "  frames {}-{}: {}",
            fit.first_frame as usize + first,
            fit.first_frame as usize + last,
            status.describe(&g.options.solver)
        );
    }
    s
}
