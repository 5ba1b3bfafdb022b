//! The fit of `examples/models/gait2354-right-leg.toml` on OpenSim's Gait2354 walk
//! (`opensim-models/Pipelines/Gait2354_Simbody/subject01_walk1.trc`): it completes, its joint
//! centres are where anatomy puts them (the knee and ankle centres against the midpoints of the
//! epicondyle and malleolus markers of the static trial, carried over through the thigh and shank
//! clusters), segment lengths are adult values, and the v-marker errors are reported. OpenSim's
//! own inverse kinematics of the walk gives the knee flexion range to compare with (reported).

mod common;

use std::path::{Path, PathBuf};

use linkfit::estimate::{fit, FitOptions};
use linkfit::model::labels;
use linkfit::Trial;
use nalgebra::{Matrix3, Vector3};

fn folder() -> Option<PathBuf> {
    common::need::data_file("opensim-models/Pipelines/Gait2354_Simbody")
}

fn at(trial: &Trial, label: &str, t: usize) -> Option<Vector3<f64>> {
    trial.markers.get(t, trial.markers.index_of(label)?)
}

/// A frame made from three cluster markers the same way in any trial (origin at the first,
/// x towards the second, z normal to the three): rigid with the cluster, so local coordinates
/// in it carry a point from the static trial to the walk.
fn marker_frame(trial: &Trial, m: [&str; 3], t: usize) -> Option<(Vector3<f64>, Matrix3<f64>)> {
    let (a, b, c) = (
        at(trial, m[0], t)?,
        at(trial, m[1], t)?,
        at(trial, m[2], t)?,
    );
    let x = (b - a).normalize();
    let z = x.cross(&(c - a)).normalize();
    let y = z.cross(&x);
    Some((a, Matrix3::from_columns(&[x, y, z])))
}

/// Mean local coordinates (m) of `point(t)` in the marker frame over the frames where both exist.
fn mean_local(
    trial: &Trial,
    cluster: [&str; 3],
    point: impl Fn(usize) -> Option<Vector3<f64>>,
) -> Vector3<f64> {
    let mut sum = Vector3::zeros();
    let mut k = 0;
    for t in 0..trial.n_frames() {
        if let (Some((o, a)), Some(p)) = (marker_frame(trial, cluster, t), point(t)) {
            sum += a.tr_mul(&(p - o));
            k += 1;
        }
    }
    assert!(k > 0);
    sum / k as f64
}

const THIGH: [&str; 3] = ["R.Thigh.Upper", "R.Thigh.Front", "R.Thigh.Rear"];
const SHANK: [&str; 3] = ["R.Shank.Upper", "R.Shank.Front", "R.Shank.Rear"];

#[test]
fn gait2354_walk_fits_with_anatomical_centres() {
    let Some(dir) = folder() else {
        return;
    };
    let model_path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/gait2354-right-leg.toml");
    let model = linkfit::model::load(model_path.to_str().unwrap()).unwrap();
    let mut walk = linkfit::io::read_trial(dir.join("subject01_walk1.trc")).unwrap();
    labels::apply(&mut walk, &model, None).unwrap();
    let stat = linkfit::io::read_trial(dir.join("subject01_static.trc")).unwrap();
    let f = fit(&walk, &model, &FitOptions::default()).unwrap();
    let n = walk.n_frames();
    assert_eq!(n, 151);
    for s in &f.segments {
        assert_eq!(s.link.present(), n, "{}", s.name);
    }
    for j in &f.joints {
        println!(
            "Gait2354: {} residual {:.2} mm, condition {:.0?}, frames {}, undetermined {}",
            j.name,
            j.solution.residual_rms_m * 1e3,
            j.solution.condition,
            j.solution.frames_used,
            j.solution.undetermined.is_some()
        );
    }
    for w in &f.warnings {
        println!("Gait2354: warning: {w}");
    }

    // Knee and ankle centres against the static trial's landmark midpoints, in the clusters'
    // marker frames.
    let mid = |a: &'static str, b: &'static str| {
        let stat = &stat;
        move |t: usize| Some((at(stat, a, t)? + at(stat, b, t)?) / 2.0)
    };
    let centre = |j: usize| {
        let c = &f.joints[j].centres;
        move |t: usize| c[t]
    };
    let weak = |joint: &str| {
        f.warnings.iter().any(|w| {
            matches!(w, linkfit::estimate::Warning::WeaklyDetermined { joint: j, .. } if j == joint)
        })
    };
    let one = |m: &'static str| {
        let stat = &stat;
        move |t: usize| at(stat, m, t)
    };
    let checks = [
        ("knee", "thigh", THIGH, 1, ["R.Knee.Lat", "R.Knee.Med"]),
        ("knee", "shank", SHANK, 1, ["R.Knee.Lat", "R.Knee.Med"]),
        ("ankle", "shank", SHANK, 2, ["R.Ankle.Lat", "R.Ankle.Med"]),
    ];
    for (joint, seg, cluster, j, [lat, med]) in checks {
        let landmark_local = mean_local(&stat, cluster, mid(lat, med));
        // Without landmarks in the walk the model has no prior: along the joint's flexion
        // axis (lateral to medial landmark) Step 2 is weakly determined, and says so. Across
        // it, the data fix the centre.
        let axis = (mean_local(&stat, cluster, one(lat)) - mean_local(&stat, cluster, one(med)))
            .normalize();
        let fit_local = mean_local(&walk, cluster, centre(j));
        let d = fit_local - landmark_local;
        let across = (d - axis * axis.dot(&d)).norm();
        println!(
            "Gait2354: {joint} centre vs the static trial's mid({lat}, {med}), in the {seg} cluster: {:.1} mm in all, {:.1} mm along the lateral-medial axis, {:.1} mm across it",
            d.norm() * 1e3,
            axis.dot(&d) * 1e3,
            across * 1e3
        );
        assert!(across < 0.03, "{joint} in {seg}: {d:?}");
        assert!(
            d.norm() < 0.02 || weak(joint),
            "{joint}: {d:?} without a warning"
        );
    }

    // Segment lengths of an adult; the hip medial of and below the right ASIS (lab: y up, z to
    // the subject's right in this walk, along which it progresses in x).
    for s in &f.segments[1..3] {
        let l = s.length_m.unwrap();
        println!("Gait2354: {} length {:.1} cm", s.name, l * 100.0);
        assert!((0.35..0.50).contains(&l), "{} {l}", s.name);
    }
    let (mut medial, mut below) = (0.0, 0.0);
    for t in 0..n {
        let hip = f.joints[0].centres[t].unwrap();
        let (ra, la) = (
            at(&walk, "R.ASIS", t).unwrap(),
            at(&walk, "L.ASIS", t).unwrap(),
        );
        let right = (ra - la).normalize();
        medial += (ra - hip).dot(&right);
        below += ra.y - hip.y;
    }
    let (medial, below) = (medial / n as f64, below / n as f64);
    println!(
        "Gait2354: hip centre {:.1} cm medial and {:.1} cm below the right ASIS",
        medial * 100.0,
        below * 100.0
    );
    assert!((0.02..0.15).contains(&below), "{below}");
    // This walk moves the hip mostly in flexion, and the model has no prior: the medio-lateral
    // position is weakly determined. Where it comes out lateral of the ASIS the fit must say so.
    assert!(medial > 0.0 || weak("hip"), "{medial}");
    assert!(medial.abs() < 0.12);

    for v in &f.vmarkers {
        println!(
            "Gait2354: v-marker {:<14} {:<6} {:.3} ± {:.3} cm (mean ± SD), max {:.3} cm",
            v.label,
            f.segments[v.segment].name,
            v.stats.mean_m * 100.0,
            v.stats.sd_m * 100.0,
            v.stats.max_m * 100.0
        );
        assert!(v.stats.mean_m < 0.03, "{}", v.label);
    }

    // Knee flexion proxy: the angle between the thigh (hip -> knee) and shank (knee -> ankle)
    // axes, over the time window of OpenSim's IK, beside OpenSim's knee_angle_r.
    let mot = std::fs::read_to_string(dir.join("subject01_walk1_ik.mot")).unwrap();
    let mut lines = mot
        .lines()
        .skip_while(|l| !l.trim().eq_ignore_ascii_case("endheader"));
    lines.next();
    let head: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    let col = head.iter().position(|h| *h == "knee_angle_r").unwrap();
    let rows: Vec<(f64, f64)> = lines
        .filter_map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            (v.len() == head.len()).then(|| (v[0], v[col]))
        })
        .collect();
    let (t0, t1) = (rows[0].0, rows[rows.len() - 1].0);
    let range = |v: &[f64]| {
        v.iter().cloned().fold(f64::INFINITY, f64::min)
            ..v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
    };
    let opensim = range(&rows.iter().map(|r| r.1.abs()).collect::<Vec<_>>());
    let ours: Vec<f64> = (0..n)
        .filter(|&t| (t0 - 1e-6..=t1 + 1e-6).contains(&walk.time_s(t)))
        .map(|t| {
            let (h, k, a) = (
                f.joints[0].centres[t].unwrap(),
                f.joints[1].centres[t].unwrap(),
                f.joints[2].centres[t].unwrap(),
            );
            (k - h).angle(&(a - k)).to_degrees()
        })
        .collect();
    let ours = range(&ours);
    println!(
        "Gait2354: knee flexion {:.0}..{:.0} deg (linkfit, thigh-shank axis angle), {:.0}..{:.0} deg (OpenSim IK |knee_angle_r|), {t0:.2}-{t1:.2} s",
        ours.start, ours.end, opensim.start, opensim.end
    );
    assert!(ours.end - ours.start > 30.0);
}
