//! Both legs of `Qualisys.c3d` (Cappozzo/IOR markers, an overground walk at 200 Hz) through
//! `paper-lower-body`: hip, knee and ankle angle curves that look like gait, and the figure of
//! the README (`target/qualisys-angles.svg`; with `LINKFIT_UPDATE_DOCS=1`, `docs/qualisys-angles.svg`).

mod common;

use linkfit::estimate::euler::Sequence;
use linkfit::estimate::{anatomical_kinematics, fit, AnatomyOptions, FitOptions, Kinematics};
use linkfit::model::{builtin, labels, LabelMap, Model};
use linkfit::report::svg::{Line, Plot};
use std::path::Path;

fn range(k: &Kinematics, model: &Model, joint: &str, i: usize) -> (f64, f64) {
    let j = model.joint_index(joint).unwrap();
    let v: Vec<f64> = (0..k.joints[j].euler.len())
        .filter_map(|t| k.joints[j].clinical(t, k.sequence))
        .map(|c| c[i].to_degrees())
        .collect();
    assert!(v.len() > 300, "{joint}: {} frames", v.len());
    (
        v.iter().copied().fold(f64::MAX, f64::min),
        v.iter().copied().fold(f64::MIN, f64::max),
    )
}

#[test]
fn qualisys_both_legs_look_like_gait() {
    let Some(data) = common::need::data_dir() else {
        return;
    };
    let mut trial = linkfit::io::read_trial(data.join("ezc3d-testFiles/Qualisys.c3d")).unwrap();
    let model = builtin::get("paper-lower-body").unwrap();
    let map = LabelMap::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/maps/ior-lower-body.toml"),
    )
    .unwrap();
    let rel = labels::apply(&mut trial, &model, Some(&map)).unwrap();
    assert!(rel.missing.is_empty(), "{:?}", rel.missing);
    let f = fit(&trial, &model, &FitOptions::default()).unwrap();
    let k = anatomical_kinematics(&trial, &model, &f, &AnatomyOptions::default()).unwrap();
    for side in ["r", "l"] {
        let knee = range(&k, &model, &format!("{side}_knee"), 0);
        let hip = range(&k, &model, &format!("{side}_hip"), 0);
        let ankle = range(&k, &model, &format!("{side}_ankle"), 0);
        println!(
            "{side}: knee flexion {:.1}..{:.1} deg, hip flexion {:.1}..{:.1} (range {:.1}), ankle dorsiflexion {:.1}..{:.1}",
            knee.0, knee.1, hip.0, hip.1, hip.1 - hip.0, ankle.0, ankle.1
        );
        assert!(
            (55.0..=70.0).contains(&knee.1),
            "{side} knee flexion peak {:.1}",
            knee.1
        );
        assert!(
            knee.0 > -10.0 && knee.0 < 20.0,
            "{side} knee flexion minimum {:.1}",
            knee.0
        );
        assert!(
            (35.0..=50.0).contains(&(hip.1 - hip.0)),
            "{side} hip flexion range {:.1}",
            hip.1 - hip.0
        );
        assert!(
            ankle.1 - ankle.0 > 15.0 && ankle.1 - ankle.0 < 50.0,
            "{side} ankle range"
        );
    }
    for r in &k.regressions {
        println!(
            "{}: Harrington vs Step 2 hip centre {:.1} mm",
            r.joint,
            r.distance_m * 1e3
        );
    }
    write_figure(&k, &model, f.point_rate_hz);
}

fn write_figure(k: &Kinematics, model: &Model, rate: f64) {
    let curve = |joint: &str, i: usize| -> Vec<Option<(f64, f64)>> {
        let j = model.joint_index(joint).unwrap();
        (0..k.joints[j].euler.len())
            .map(|t| {
                k.joints[j]
                    .clinical(t, Sequence::Xyz)
                    .map(|c| (t as f64 / rate, c[i].to_degrees()))
            })
            .collect()
    };
    let panels = [
        ("hip", "flexion (+) / extension (deg)", 0),
        ("knee", "flexion (deg)", 0),
        ("ankle", "dorsiflexion (+) / plantarflexion (deg)", 0),
        ("hip", "adduction (+) / abduction (deg)", 1),
    ];
    let (w, h) = (640.0, 220.0);
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {}\" width=\"{w}\" height=\"{}\" font-family=\"sans-serif\">\n",
        h * panels.len() as f64,
        h * panels.len() as f64
    );
    for (n, (joint, label, i)) in panels.iter().enumerate() {
        let mut p = Plot::new(
            &format!("Qualisys.c3d, paper-lower-body: {joint}"),
            "time (s)",
            label,
        );
        p.width = w;
        p.height = h;
        p.lines.push(Line::new(
            "right",
            "#d62728",
            curve(&format!("r_{joint}"), *i),
        ));
        p.lines.push(Line::new(
            "left",
            "#1f77b4",
            curve(&format!("l_{joint}"), *i),
        ));
        let body = p.render();
        let body = body.replacen("<svg", &format!("<svg x=\"0\" y=\"{}\"", h * n as f64), 1);
        svg.push_str(&body);
        svg.push('\n');
    }
    svg.push_str("</svg>\n");
    assert!(!svg.contains("NaN"));
    // Under target/ by default, so that the test suite never rewrites a tracked file;
    // LINKFIT_UPDATE_DOCS=1 regenerates the README's figure.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = if std::env::var_os("LINKFIT_UPDATE_DOCS").is_some() {
        root.join("docs/qualisys-angles.svg")
    } else {
        root.join("target/qualisys-angles.svg")
    };
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    std::fs::write(&out, svg).unwrap();
}
