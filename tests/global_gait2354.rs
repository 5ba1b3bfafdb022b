//! The global solver on OpenSim's Gait2354 walk (`opensim-models/Pipelines/Gait2354_Simbody`,
//! `subject01_walk1.trc`, its static trial for the knee and ankle landmarks), beside OpenSim's
//! own inverse kinematics of the same walk (`subject01_walk1_ik.mot`, 0.4–1.6 s) with
//! `examples/models/gait2354-right-leg-anatomical.toml` (ball hip, hinge knee and ankle, as
//! Gait2354's IK has them, and OpenSim's marker weights):
//!
//! - hip, knee and ankle flexion of both linkfit solvers against OpenSim's `hip_flexion_r`,
//!   `knee_angle_r` (negated: OpenSim's knee flexion is negative) and `ankle_angle_r`: range,
//!   constant offset (the joints' zero is defined differently, see the README), RMS difference
//!   after the offset, correlation;
//! - marker residuals: linkfit's global solution against OpenSim's model markers, per marker,
//!   by running OpenSim's IK tool (Python's `opensim` package; that part skips visibly
//!   without it, and fails under `LINKFIT_REQUIRE_ALL=1`).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use linkfit::estimate::Sequence;
use linkfit::pipeline::{run, FitRequest, SolverChoice};

fn folder() -> Option<PathBuf> {
    common::need::data_file("opensim-models/Pipelines/Gait2354_Simbody/subject01_walk1.trc")
        .and_then(|p| p.parent().map(PathBuf::from))
}

/// OpenSim's IK table: column names and rows.
fn mot(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text
        .lines()
        .skip_while(|l| !l.trim().eq_ignore_ascii_case("endheader"));
    lines.next();
    let head: Vec<String> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect::<Vec<f64>>()
        })
        .filter(|r| r.len() == head.len())
        .collect();
    (head, rows)
}

struct Agreement {
    offset: f64,
    rms_after: f64,
    r: f64,
    range: (f64, f64),
}

fn agreement(ours: &[f64], theirs: &[f64]) -> Agreement {
    let n = ours.len() as f64;
    let d: Vec<f64> = ours.iter().zip(theirs).map(|(a, b)| a - b).collect();
    let offset = d.iter().sum::<f64>() / n;
    let rms_after = (d.iter().map(|x| (x - offset).powi(2)).sum::<f64>() / n).sqrt();
    let (ma, mb) = (ours.iter().sum::<f64>() / n, theirs.iter().sum::<f64>() / n);
    let cov: f64 = ours
        .iter()
        .zip(theirs)
        .map(|(a, b)| (a - ma) * (b - mb))
        .sum();
    let va: f64 = ours.iter().map(|a| (a - ma).powi(2)).sum();
    let vb: f64 = theirs.iter().map(|b| (b - mb).powi(2)).sum();
    let lo = ours.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = ours.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    Agreement {
        offset,
        rms_after,
        r: cov / (va * vb).sqrt(),
        range: (lo, hi),
    }
}

#[test]
fn gait2354_walk_global_solver_beside_opensim() {
    let Some(dir) = folder() else { return };
    let model = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/models/gait2354-right-leg-anatomical.toml");
    let req = FitRequest {
        static_trial: Some(dir.join("subject01_static.trc").display().to_string()),
        solver: SolverChoice::Global,
        compare_solvers: true,
        ..FitRequest::new(
            dir.join("subject01_walk1.trc").display().to_string(),
            model.display().to_string(),
        )
    };
    let f = run(&req).unwrap();
    let g = f.global.as_ref().unwrap();
    assert_eq!(g.converged(), 151);
    let (mean_it, max_it) = g.iterations();
    println!("Gait2354: global solver, 151 of 151 frames converged, iterations mean {mean_it:.2}, max {max_it}");
    for j in &g.joints {
        if let (Some(a), Some(off)) = (j.axis_parent, j.off_axis_rms) {
            println!(
                "Gait2354: {} {} axis ({:.3}, {:.3}, {:.3}) in the parent; per-segment motion off the axis {:.1} deg RMS, about it {:.1} deg RMS",
                j.name, j.joint_type, a[0], a[1], a[2], off.to_degrees(), j.spread_rad[0].to_degrees()
            );
        }
    }
    let (head, rows) = mot(&dir.join("subject01_walk1_ik.mot"));
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let frames: Vec<usize> = rows
        .iter()
        .map(|r| (r[0] * 60.0).round() as usize)
        .collect();
    let compared = f.compared.as_ref().unwrap();
    println!("| joint | OpenSim range | solver | linkfit range | offset | RMS after offset | r |");
    println!("|---|---|---|---|---|---|---|");
    let mut best = [[0.0f64; 2]; 3];
    for (j, (name, ocol, sign)) in [
        ("hip", "hip_flexion_r", 1.0),
        ("knee", "knee_angle_r", -1.0),
        ("ankle", "ankle_angle_r", 1.0),
    ]
    .into_iter()
    .enumerate()
    {
        let theirs: Vec<f64> = rows.iter().map(|r| sign * r[col(ocol)]).collect();
        for (k, (solver, kin)) in [
            ("global", f.kinematics.as_ref()),
            ("per-segment", compared.kinematics.as_ref()),
        ]
        .into_iter()
        .enumerate()
        {
            let kin = kin.unwrap();
            let ours: Vec<f64> = frames
                .iter()
                .map(|&t| kin.joints[j].clinical(t, Sequence::Xyz).unwrap()[0].to_degrees())
                .collect();
            let a = agreement(&ours, &theirs);
            let lo = theirs.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = theirs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            println!(
                "| {name} flexion | {lo:.1} to {hi:.1}° | {solver} | {:.1} to {:.1}° | {:+.1}° | {:.2}° | {:.4} |",
                a.range.0, a.range.1, a.offset, a.rms_after, a.r
            );
            best[j][k] = a.rms_after;
            // The same movement: a constant offset (the definition of zero) and little else.
            assert!(
                a.r > if name == "ankle" { 0.9 } else { 0.99 },
                "{name} {solver}: r {}",
                a.r
            );
            assert!(a.rms_after < 3.0, "{name} {solver}: {}", a.rms_after);
            assert!(
                a.offset.abs() < 12.0,
                "{name} {solver}: offset {}",
                a.offset
            );
        }
    }
    // The global solver's angles follow OpenSim's more closely than the per-segment chain's.
    for (j, b) in best.iter().enumerate() {
        assert!(
            b[0] < b[1],
            "joint {j}: global {} vs per-segment {}",
            b[0],
            b[1]
        );
    }
    // The markers' shapes from the static trial instead of the walk's means: every segment's
    // cluster is in the static trial; the angles hardly move.
    let fs = run(&FitRequest {
        marker_positions: linkfit::pipeline::MarkerSource::Static,
        compare_solvers: false,
        ..req.clone()
    })
    .unwrap();
    let gs = fs.global.as_ref().unwrap();
    assert_eq!(gs.markers_from_static, ["pelvis", "thigh", "shank", "foot"]);
    assert_eq!(gs.converged(), 151);
    let ks = fs.kinematics.as_ref().unwrap();
    let k0 = f.kinematics.as_ref().unwrap();
    let mut worst = 0.0f64;
    for t in 0..151 {
        for j in 0..3 {
            let (a, b) = (
                ks.joints[j].clinical(t, Sequence::Xyz).unwrap(),
                k0.joints[j].clinical(t, Sequence::Xyz).unwrap(),
            );
            worst = worst.max((a[0] - b[0]).abs().to_degrees());
        }
    }
    println!(
        "Gait2354: markers at the static trial's cluster shapes: residual RMS per frame mean {:.2} mm (walk's means {:.2} mm), flexion angles within {worst:.2} deg of the walk-mean solution",
        gs.frame_rms_stats.mean_m * 1e3,
        g.frame_rms_stats.mean_m * 1e3
    );
    assert!(worst < 2.0);
    // The ankle as a universal joint with both axes calibrated (Cardan: perpendicular axes)
    // solves every frame too.
    let text = std::fs::read_to_string(&model).unwrap();
    let at = text.rfind("type = \"hinge\"").unwrap();
    let universal = format!("{}type = \"universal\"\n", &text[..at]);
    let up = std::env::temp_dir().join(format!(
        "linkfit-gait2354-universal-{}.toml",
        std::process::id()
    ));
    std::fs::write(&up, universal).unwrap();
    let fu = run(&FitRequest {
        model: up.display().to_string(),
        compare_solvers: false,
        ..req.clone()
    })
    .unwrap();
    let gu = fu.global.as_ref().unwrap();
    std::fs::remove_file(&up).unwrap();
    assert_eq!(gu.joints[2].joint_type, "universal");
    assert!(gu.joints[2].cos_between.unwrap().abs() < 1e-3);
    assert_eq!(gu.converged(), 151);
    println!(
        "Gait2354: universal ankle, axes {:?} (shank) and {:?} (foot), 151 of 151 frames converged, residual RMS per frame mean {:.2} mm",
        gu.joints[2].axis_parent.unwrap(),
        gu.joints[2].axis_child.unwrap(),
        gu.frame_rms_stats.mean_m * 1e3
    );

    // Marker residuals over OpenSim's window, per marker.
    let window = |t: usize| frames.contains(&t);
    let ours: Vec<(String, f64)> = g
        .markers
        .iter()
        .enumerate()
        .map(|(i, (label, ..))| {
            let v: Vec<f64> = (0..151)
                .filter(|&t| window(t))
                .filter_map(|t| g.residual(t, i))
                .collect();
            (
                label.clone(),
                (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt(),
            )
        })
        .collect();
    let ours_mean = ours.iter().map(|(_, r)| r).sum::<f64>() / ours.len() as f64;
    assert!(ours.iter().all(|(_, r)| *r < 0.02), "{ours:?}");
    println!(
        "Gait2354: linkfit global marker RMS, mean over the leg's markers {:.1} mm",
        ours_mean * 1e3
    );
    let Some(python) = common::need::python_with(
        "opensim",
        "opensim",
        Some("the marker comparison with OpenSim's IK"),
    ) else {
        return;
    };
    let work = std::env::temp_dir().join(format!("linkfit-gait2354-ik-{}", std::process::id()));
    let out = work.join("ik.json");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/opensim/gait2354_ik.py");
    let r = Command::new(&python)
        .args([
            script.as_os_str(),
            dir.as_os_str(),
            work.as_os_str(),
            out.as_os_str(),
        ])
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    assert!(
        r.status.success(),
        "OpenSim IK failed: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    let ik: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(ik["frames"], 73);
    println!("| marker | OpenSim IK RMS | linkfit global RMS |");
    println!("|---|---|---|");
    let mut theirs_sum = 0.0;
    for (label, r) in &ours {
        let o = ik["marker_rms_m"][label].as_f64().unwrap();
        theirs_sum += o;
        println!("| {label} | {:.1} mm | {:.1} mm |", o * 1e3, r * 1e3);
    }
    let theirs_mean = theirs_sum / ours.len() as f64;
    let all: Vec<f64> = ik["marker_rms_m"]
        .as_object()
        .unwrap()
        .values()
        .filter_map(|v| v.as_f64())
        .collect();
    println!(
        "| mean over the right leg's {} markers | {:.1} mm | {:.1} mm |",
        ours.len(),
        theirs_mean * 1e3,
        ours_mean * 1e3
    );
    println!(
        "Gait2354: OpenSim's mean marker RMS over all {} of its markers: {:.1} mm",
        all.len(),
        all.iter().sum::<f64>() / all.len() as f64 * 1e3
    );
    assert!(ours_mean < theirs_mean);
    std::fs::remove_dir_all(&work).ok();
}
