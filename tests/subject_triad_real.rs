//! Triad calibration on a real functional trial: `linkfit calibrate --frames triad` of BTKData's
//! left-hip star arc (`FunctionalLHip.c3d`, with `FunctionalStatic.c3d` as the static trial)
//! under `examples/models/btk-functional-lower-body.toml`, whose cluster segments then use
//! their first three markers as the paper's triad. The calibrated centre is checked against
//! two independent computations: this test's own triad frames (centroid, incenter, normal: the
//! paper's Step 1) and its own least-squares solution of Eq. 3 (nalgebra's SVD of the stacked
//! 6 × 6 normal equations), and `linkfit fit --frames triad` of the same trial (Step 2 of a
//! plain fit, in the same frames).

mod common;

use std::path::{Path, PathBuf};

use common::need::data_dir;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// `linkfit ARGS…`, which must succeed: its standard output.
fn linkfit(args: &[&str]) -> String {
    String::from_utf8_lossy(&common::cli::succeed(args).stdout).into_owned()
}

/// The paper's triad frame of three points: origin at the centroid, x towards the incenter,
/// z normal to the plane, y = z × x (this test's own code).
fn triad(p1: Vector3<f64>, p2: Vector3<f64>, p3: Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let (a, b, c) = ((p2 - p3).norm(), (p1 - p3).norm(), (p1 - p2).norm());
    let centroid = (p1 + p2 + p3) / 3.0;
    let incenter = (p1 * a + p2 * b + p3 * c) / (a + b + c);
    let x = (incenter - centroid).normalize();
    let z = (p2 - p1).cross(&(p3 - p1)).normalize();
    let y = z.cross(&x);
    (centroid, Matrix3::from_columns(&[x, y, z]))
}

#[test]
fn triad_calibration_of_a_real_hip_star_arc() {
    let Some(data) = data_dir() else {
        return;
    };
    let dir = data.join("BTKData/Input/C3DSamples/others");
    let path = |f: &str| dir.join(f).display().to_string();
    let model = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/models/btk-functional-lower-body.toml")
        .display()
        .to_string();
    let out: PathBuf =
        std::env::temp_dir().join(format!("linkfit-triad-real-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let subject = out.join("subject.toml");
    let s = |p: &Path| p.display().to_string();
    let said = linkfit(&[
        "calibrate",
        "--model",
        &model,
        "--frames",
        "triad",
        "--static",
        &path("FunctionalStatic.c3d"),
        "--functional",
        &format!("l_hip={}", path("FunctionalLHip.c3d")),
        "--out",
        &s(&subject),
    ]);
    assert!(said.contains("l_hip"), "{said}");
    let sub = linkfit::subject::Subject::load(&subject).unwrap();
    for seg in ["pelvis", "l_thigh"] {
        assert_eq!(
            sub.segment(seg).unwrap().frame,
            linkfit::model::FrameChoice::Triad,
            "{seg}"
        );
    }
    let hip = sub.joint("l_hip").unwrap();

    // This test's own Step 1 and Eq. 3 on the functional trial.
    let trial = linkfit::pipeline::read_named(Path::new(&path("FunctionalLHip.c3d"))).unwrap();
    let idx = |l: &str| trial.markers.index_of(l).unwrap();
    let pelvis = ["LASI", "RASI", "LPSI"].map(idx);
    let thigh = ["LF01", "LF02", "LF03"].map(idx);
    let mut n = Matrix6::zeros();
    let mut g = Vector6::zeros();
    let mut frames = 0u64;
    let get = |t: usize, i: usize| {
        trial
            .markers
            .get(t, i)
            .filter(|p| p.iter().any(|v| *v != 0.0))
    };
    for t in 0..trial.n_frames() {
        let (Some(a1), Some(a2), Some(a3), Some(b1), Some(b2), Some(b3)) = (
            get(t, pelvis[0]),
            get(t, pelvis[1]),
            get(t, pelvis[2]),
            get(t, thigh[0]),
            get(t, thigh[1]),
            get(t, thigh[2]),
        ) else {
            continue;
        };
        let (ou, au) = triad(a1, a2, a3);
        let (ol, al) = triad(b1, b2, b3);
        // [A_u  -A_l] [r_u; r_l] = o_l - o_u
        let mut m = nalgebra::Matrix3x6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&au);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-al));
        n += m.transpose() * m;
        g += m.transpose() * (ol - ou);
        frames += 1;
    }
    let x = n.svd(true, true).solve(&g, 1e-12).unwrap();
    let own_parent = Vector3::new(x[0], x[1], x[2]);
    let own_child = Vector3::new(x[3], x[4], x[5]);
    let cal_parent = Vector3::from(hip.centre_parent_m);
    let cal_child = Vector3::from(hip.centre_child_m);
    eprintln!(
        "FunctionalLHip, triads: calibrated l_hip centre {:.2} / {:.2} / {:.2} mm in the pelvis triad (own Eq. 3: {:.2} / {:.2} / {:.2} mm; {} of {} frames), residual {:.2} mm",
        cal_parent.x * 1e3,
        cal_parent.y * 1e3,
        cal_parent.z * 1e3,
        own_parent.x * 1e3,
        own_parent.y * 1e3,
        own_parent.z * 1e3,
        hip.frames_used,
        frames,
        hip.residual_rms_m * 1e3
    );
    assert_eq!(hip.frames_used, frames);
    // The triads of three markers (a pelvis triad and a small thigh plate) are noisier frames
    // than the clusters: the star arc leaves a weakly determined direction here (reported with
    // its bound), which the clusters' calibration does not.
    for w in &hip.weak {
        eprintln!(
            "  weak direction {:?} (pelvis triad), could move {:?} m, fixed by {}",
            w.axis_parent, w.could_move_m, w.fixed_by
        );
    }
    assert!((cal_parent - own_parent).norm() < 1e-6);
    assert!((cal_child - own_child).norm() < 1e-6);

    // `linkfit fit --frames triad` of the same trial: Step 2 of a plain fit.
    let fit_dir = out.join("fit");
    linkfit(&[
        "fit",
        &path("FunctionalLHip.c3d"),
        "--model",
        &model,
        "--frames",
        "triad",
        // The unmoved right leg's centres are arbitrary in this trial: no anatomical frames.
        "--tentative",
        "--out",
        &s(&fit_dir),
    ]);
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fit_dir.join("summary.json")).unwrap()).unwrap();
    let r: Vec<f64> = summary["joints"]["l_hip"]["r_parent_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let fit_parent = Vector3::new(r[0], r[1], r[2]);
    assert!(
        (fit_parent - cal_parent).norm() < 1e-9,
        "{fit_parent:?} vs {cal_parent:?}"
    );
    // Every fit reports the centre's uncertainty: the plain fit's equals the calibration's.
    let c = summary["centres"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["joint"] == "l_hip")
        .unwrap();
    let sd0 = c["uncertainty_sd_mm"][0].as_f64().unwrap();
    assert!((sd0 - hip.uncertainty.sd_m[0] * 1e3).abs() < 1e-6 * sd0.max(1.0));

    // Beside the clusters' calibration of the same visit: the centres in the lab, frame by
    // frame, in fits of the star arc with each subject file.
    let clusters = out.join("clusters.toml");
    linkfit(&[
        "calibrate",
        "--model",
        &model,
        "--static",
        &path("FunctionalStatic.c3d"),
        "--functional",
        &format!("l_hip={}", path("FunctionalLHip.c3d")),
        "--out",
        &s(&clusters),
    ]);
    let fit_with = |subject: &Path, frames: Option<linkfit::model::FrameChoice>| {
        linkfit::pipeline::run(&linkfit::pipeline::FitRequest {
            subject: Some(s(subject)),
            frames,
            tentative: true,
            ..linkfit::pipeline::FitRequest::new(path("FunctionalLHip.c3d"), model.clone())
        })
        .unwrap_or_else(|e| panic!("{e}"))
    };
    let (ft, fc) = (
        fit_with(&subject, Some(linkfit::model::FrameChoice::Triad)),
        fit_with(&clusters, None),
    );
    let ji = ft
        .fit
        .joints
        .iter()
        .position(|j| j.name == "l_hip")
        .unwrap();
    let (mut sum, mut k) = (0.0, 0usize);
    for (a, b) in ft.fit.joints[ji]
        .centres
        .iter()
        .zip(&fc.fit.joints[ji].centres)
    {
        if let (Some(a), Some(b)) = (a, b) {
            sum += (a - b).norm();
            k += 1;
        }
    }
    let d = sum / k as f64;
    eprintln!(
        "FunctionalLHip: the triads' l_hip centre is {:.1} mm (mean over {k} frames) from the clusters'",
        d * 1e3
    );
    assert!(k > 1000 && d < 0.05, "{d} m over {k} frames");
}
