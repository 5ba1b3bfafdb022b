//! Joint types and marker weights in model files (the global solver's): every form parses,
//! writes back and parses to the same model; every mistake is an error naming the joint or
//! segment and the line.

use std::path::Path;

use linkfit::model::{self, AxisSource, JointType, ModelError, Point};

fn parse(text: &str) -> Result<linkfit::Model, ModelError> {
    model::from_toml_str(text, Path::new("types.toml"))
}

const LEG: &str = r#"
name = "leg"

[[segment]]
name = "pelvis"
markers = ["RA", "LA", "RP", "LP"]
frame = "cluster"
weights = { "RA" = 10, "LA" = 2.5 }

[[segment]]
name = "thigh"
parent = "pelvis"
markers = ["GT", "LE", "ME"]
frame = "cluster"

[[segment]]
name = "shank"
parent = "thigh"
markers = ["TT", "LM", "MM"]
frame = "cluster"

[[segment]]
name = "foot"
parent = "shank"
markers = ["CT", "M2", "M5"]
frame = "cluster"

[[joint]]
name = "hip"
parent = "pelvis"
child = "thigh"
type = "spherical"

[[joint]]
name = "knee"
parent = "thigh"
child = "shank"
type = "hinge"
axis = { from = "ME", to = "LE" }

[[joint]]
name = "ankle"
parent = "shank"
child = "foot"
type = "universal"
axis = { from = "MM", to = "LM" }
second_axis = "functional"
"#;

#[test]
fn joint_types_and_weights_parse_and_round_trip() {
    let m = parse(LEG).unwrap();
    assert_eq!(m.joints[0].joint_type, JointType::Spherical);
    assert_eq!(
        m.joints[1].joint_type,
        JointType::Hinge {
            axis: AxisSource::Points {
                from: Point::Marker("ME".into()),
                to: Point::Marker("LE".into())
            }
        }
    );
    assert!(matches!(
        &m.joints[2].joint_type,
        JointType::Universal {
            first: AxisSource::Points { .. },
            second: AxisSource::Functional
        }
    ));
    assert_eq!(m.segments[0].weights, vec![10.0, 2.5, 1.0, 1.0]);
    assert_eq!(m.segments[1].weights, vec![1.0; 3]);
    let text = m.to_toml();
    assert!(
        text.contains("type = \"hinge\"") && text.contains("second_axis = \"functional\""),
        "{text}"
    );
    assert_eq!(parse(&text).unwrap(), m);
    // A joint without a type is spherical; a hinge without an axis is functional.
    let plain = LEG
        .replace("type = \"spherical\"\n", "")
        .replace("axis = { from = \"ME\", to = \"LE\" }\n", "");
    let m2 = parse(&plain).unwrap();
    assert_eq!(m2.joints[0].joint_type, JointType::Spherical);
    assert_eq!(
        m2.joints[1].joint_type,
        JointType::Hinge {
            axis: AxisSource::Functional
        }
    );
    // The built-in models are all spherical, unweighted.
    for name in [
        "paper-right-leg",
        "paper-right-leg-cluster",
        "paper-lower-body",
    ] {
        let b = model::load(name).unwrap();
        assert!(b
            .joints
            .iter()
            .all(|j| j.joint_type == JointType::Spherical));
        assert!(b
            .segments
            .iter()
            .all(|s| s.weights.iter().all(|w| *w == 1.0) && s.weights.len() == s.markers.len()));
    }
}

fn error_of(text: &str) -> String {
    match parse(text) {
        Ok(m) => panic!("expected an error, got {m:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn mistakes_are_errors_naming_the_joint_and_line() {
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "type = \"spherical\"",
            "type = \"ball\"",
            &[
                "joint hip",
                "\"ball\"",
                "spherical",
                "hinge",
                "universal",
                "types.toml:32",
            ],
        ),
        (
            "type = \"spherical\"",
            "type = \"spherical\"\naxis = \"functional\"",
            &["joint hip", "hinge or universal"],
        ),
        (
            "axis = { from = \"ME\", to = \"LE\" }",
            "axis = { from = \"ME\", to = \"LE\" }\nsecond_axis = \"functional\"",
            &["joint knee", "a hinge has one axis"],
        ),
        (
            "axis = { from = \"ME\", to = \"LE\" }",
            "axis = { from = \"ME\", to = \"CT\" }",
            &["joint knee", "\"CT\"", "thigh, shank"],
        ),
        (
            "axis = { from = \"ME\", to = \"LE\" }",
            "axis = { from = \"ME\", to = \"ME\" }",
            &["joint knee", "same point"],
        ),
        (
            "axis = { from = \"ME\", to = \"LE\" }",
            "axis = \"sideways\"",
            &["joint knee", "\"functional\""],
        ),
        (
            "axis = { from = \"ME\", to = \"LE\" }",
            "axis = { from = \"ME\" }",
            &["joint knee", "from = "],
        ),
        (
            "weights = { \"RA\" = 10, \"LA\" = 2.5 }",
            "weights = { \"GT\" = 10 }",
            &["segment pelvis", "\"GT\" is not one of its markers"],
        ),
        (
            "weights = { \"RA\" = 10, \"LA\" = 2.5 }",
            "weights = { \"RA\" = -1 }",
            &["segment pelvis", "positive"],
        ),
        (
            "weights = { \"RA\" = 10, \"LA\" = 2.5 }",
            "weights = { \"RA\" = \"heavy\" }",
            &["segment pelvis", "not a number"],
        ),
    ];
    for (from, to, needles) in cases {
        assert!(LEG.contains(from), "{from}");
        let e = error_of(&LEG.replacen(from, to, 1));
        for n in *needles {
            assert!(e.contains(n), "{to:?}: error {e:?} should contain {n:?}");
        }
        assert!(e.contains("types.toml"), "{e}");
    }
}

#[test]
fn the_gait2354_anatomical_example_declares_opensims_joints() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/models/gait2354-right-leg-anatomical.toml");
    let m = model::load_file(&p).unwrap();
    let types: Vec<&str> = m.joints.iter().map(|j| j.joint_type.name()).collect();
    assert_eq!(types, ["spherical", "hinge", "hinge"]);
    assert_eq!(m.segments[0].weights, vec![10.0; 3]);
    assert_eq!(m.segments[3].weights, vec![10.0, 1.0, 1.0, 1.0, 1.0, 10.0]);
}
