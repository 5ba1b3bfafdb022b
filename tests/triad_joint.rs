//! A joint centre as a point of a child's triad (`joint(hip)`): the thigh framed from the
//! regression's hip centre and its two epicondyle markers; Step 2 then finds that same centre.
//! Triads naming a joint without a regression, or another segment's joint, are load errors.

use linkfit::estimate::frames::MissingReason;
use linkfit::estimate::regression::hip_centre_from_points;
use linkfit::estimate::{fit, FitOptions};
use linkfit::model::{from_toml_str, FrameMethod, ModelError, Point, RegressionMethod, Side};
use linkfit::simulate::{simulate, SimOptions};
use nalgebra::Vector3;
use std::path::Path;

const PELVIS: &str = r#"
name = "triad-joint"

[[segment]]
name = "pelvis"
markers = ["r-ASIS", "l-ASIS", "r-PSIS", "l-PSIS"]
frame = { triad = ["r-ASIS", "l-ASIS", "mid(r-PSIS, l-PSIS)"] }
"#;

const REST: &str = r#"
[[segment]]
name = "shank"
parent = "thigh"
markers = ["TT", "LM", "MM"]
frame = { triad = ["TT", "LM", "MM"] }

[[joint]]
name = "knee"
parent = "thigh"
child = "shank"
prior = "mid(LE, ME)"
"#;

fn model_text(thigh_triad: &str, hip_regression: bool) -> String {
    let regression = if hip_regression {
        "regression = { method = \"harrington\", r_asis = \"r-ASIS\", l_asis = \"l-ASIS\", psis = \"mid(r-PSIS, l-PSIS)\" }\n"
    } else {
        ""
    };
    format!(
        "{PELVIS}
[[segment]]
name = \"thigh\"
parent = \"pelvis\"
markers = [\"LE\", \"ME\"]
frame = {{ triad = [{thigh_triad}] }}
{REST}
[[joint]]
name = \"hip\"
parent = \"pelvis\"
child = \"thigh\"
kind = \"hip\"
{regression}"
    )
}

fn load(text: &str) -> Result<linkfit::model::Model, ModelError> {
    from_toml_str(text, Path::new("triad-joint.toml"))
}

#[test]
fn thigh_framed_from_the_regression_hip_centre() {
    let model = load(&model_text("\"joint(hip)\", \"LE\", \"ME\"", true)).unwrap();
    assert_eq!(
        model.segments[1].frame,
        FrameMethod::Triad([
            Point::Joint("hip".into()),
            Point::Marker("LE".into()),
            Point::Marker("ME".into())
        ])
    );
    // The model writes back and loads to the same model.
    assert_eq!(load(&model.to_toml()).unwrap(), model);

    let sim = simulate(&SimOptions {
        frames: 900,
        gaps: 8,
        gap_frames: 25,
        seed: 7,
        ..Default::default()
    })
    .unwrap();
    let trial = &sim.trial;
    let f = fit(trial, &model, &FitOptions::default()).unwrap();
    let idx = |m: &str| trial.markers.index_of(m).unwrap();
    let pelvis = ["r-ASIS", "l-ASIS", "r-PSIS", "l-PSIS"].map(idx);
    let (le, me) = (idx("LE"), idx("ME"));
    let hip = &f.joints[0];
    assert_eq!(hip.name, "hip");
    let thigh = &f.segments[1].link;
    let (mut compared, mut worst, mut gaps_seen) = (0usize, 0.0f64, 0usize);
    for t in 0..trial.n_frames() {
        let p = |i: usize| trial.markers.get(t, i);
        let pel: Option<Vec<Vector3<f64>>> = pelvis.iter().map(|&i| p(i)).collect();
        let expected = pel.as_ref().and_then(|v| {
            hip_centre_from_points(
                RegressionMethod::Harrington,
                Side::Right,
                &v[0],
                &v[1],
                &((v[2] + v[3]) / 2.0),
            )
            .map(|(c, _, _)| c)
        });
        let thigh_markers = p(le).is_some() && p(me).is_some();
        assert_eq!(
            thigh.pose(t).is_some(),
            expected.is_some() && thigh_markers,
            "frame {t}: thigh frame exists exactly where the pelvis markers and LE, ME do"
        );
        if let (Some(e), Some(c)) = (expected, hip.centres[t]) {
            worst = worst.max((e - c).norm());
            compared += 1;
        }
        if thigh_markers && pel.is_none() {
            gaps_seen += 1;
            let reason = thigh.poses[t].unwrap_err();
            assert!(
                matches!(reason, MissingReason::MarkerMissing(i) if pelvis.contains(&i))
                    || reason == MissingReason::ParentLinkMissing,
                "frame {t}: {reason:?}"
            );
        }
    }
    assert!(
        gaps_seen > 0,
        "the simulated gaps should hit a pelvis marker"
    );
    assert!(compared > 700, "{compared} frames compared");
    assert!(worst < 1e-9, "hip centre {worst:e} m from the regression's");
    // The simulator's hip is Harrington's in its own pelvis frame, a few mm from the
    // regression's (whose frame is tilted by the PSIS height): the regression centre is then not
    // fixed in the thigh, and Step 2's residual says by how much (millimetres, not zero).
    let rms = hip.solution.residual_rms_m;
    assert!(rms > 1e-5 && rms < 0.02, "{rms}");
    assert!(hip.solution.undetermined.is_none());
    assert!(hip.solution.centre_given && !f.joints[1].solution.centre_given);
}

#[test]
fn triad_joint_without_regression_or_of_another_segment_is_a_load_error() {
    let e = load(&model_text("\"joint(hip)\", \"LE\", \"ME\"", false))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("thigh") && e.contains("joint(hip)") && e.contains("no regression"),
        "{e}"
    );
    let e = load(&model_text("\"joint(knee)\", \"LE\", \"ME\"", true))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("thigh")
            && e.contains("joint(knee)")
            && e.contains("not thigh's proximal joint"),
        "{e}"
    );
    let e = load(&model_text("\"joint(elbow)\", \"LE\", \"ME\"", true))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no joint elbow"), "{e}");
    // A triad still needs three different points, and of the segment's own markers.
    let e = load(&model_text("\"joint(hip)\", \"LE\", \"LE\"", true))
        .unwrap_err()
        .to_string();
    assert!(e.contains("same point"), "{e}");
    let e = load(&model_text("\"joint(hip)\", \"LE\", \"TT\"", true))
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a marker of thigh"), "{e}");
}
