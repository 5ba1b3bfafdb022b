//! `Qualisys.c3d` (an overground walk at 200 Hz, two type-2 plates at 2000 Hz wired to analog
//! channels 58–69) through inverse dynamics with `paper-lower-body` (cluster frames, 6 Hz):
//! which foot each plate gets, the centre-of-pressure paths under the feet, and moments through
//! the stance phases that look like gait; and the README's figure
//! (`target/qualisys-dynamics.svg`; with `LINKFIT_UPDATE_DOCS=1`, `docs/qualisys-dynamics.svg`).
//! The file carries no body mass: the run assumes 70 kg (its single-support vertical force peaks
//! at 808 and 840 N, about 1.2 body weights for such a mass).

mod common;

use std::path::{Path, PathBuf};

use linkfit::dynamics::Dynamics;
use linkfit::report::svg::{Line, Plot};
use linkfit::FitRequest;

fn data() -> Option<PathBuf> {
    common::need::data_file("ezc3d-testFiles/Qualisys.c3d")
}

/// Distance (m) on the floor from `p` to the polygon of points `q` (0 inside), by the edges.
fn outline_distance(p: &nalgebra::Vector3<f64>, q: &[nalgebra::Vector3<f64>]) -> f64 {
    let inside = {
        let mut c = false;
        for i in 0..q.len() {
            let (a, b) = (q[i], q[(i + 1) % q.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
                c = !c;
            }
        }
        c
    };
    if inside {
        return 0.0;
    }
    (0..q.len())
        .map(|i| {
            let (a, b) = (q[i].xy(), q[(i + 1) % q.len()].xy());
            let d = b - a;
            let u = ((p.xy() - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            (p.xy() - (a + d * u)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn qualisys_plates_feet_and_stance_moments() {
    let Some(path) = data() else { return };
    let mut req = FitRequest::new(path.display().to_string(), "paper-lower-body");
    req.map = Some(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/maps/ior-lower-body.toml")
            .display()
            .to_string(),
    );
    req.frames = Some(linkfit::estimate::FrameChoice::Cluster);
    req.lowpass_hz = Some(6.0);
    req.dynamics = Some(linkfit::request::DynamicsRequest {
        mass_kg: Some(70.0),
        ..Default::default()
    });
    let fitted = linkfit::pipeline::run(&req).unwrap();
    let d = fitted.dynamics.as_ref().unwrap();
    let model = &fitted.model;
    let trial = &fitted.trial;
    let first = trial.first_frame as usize;

    // Plate 1 carries the left foot, plate 2 the right (automatic).
    let feet: Vec<(String, &str, usize, usize)> = d
        .contacts
        .iter()
        .map(|c| {
            (
                d.reactions[c.reaction].name.clone(),
                model.segments[c.segment.unwrap()].name.as_str(),
                first + c.first,
                first + c.last,
            )
        })
        .collect();
    eprintln!("contacts: {feet:?}");
    assert_eq!(feet.len(), 2);
    assert_eq!((feet[0].0.as_str(), feet[0].1), ("plate 1", "l_foot"));
    assert_eq!((feet[1].0.as_str(), feet[1].1), ("plate 2", "r_foot"));

    // The centre of pressure lies under the foot: within 40 mm of the heel–MT1–MT5 outline in
    // the middle 80 % of each contact (the colleague peers' figures: medians 10 and 22 mm).
    for c in &d.contacts {
        let r = &d.reactions[c.reaction];
        let side = if model.segments[c.segment.unwrap()].name == "l_foot" {
            "l"
        } else {
            "r"
        };
        let m = |n: &str| trial.markers.index_of(&format!("{side}-{n}")).unwrap();
        let (heel, m1, m5) = (m("CT"), m("MTP2"), m("MTP5"));
        let len = c.last - c.first;
        let mut dist = Vec::new();
        for t in c.first + len / 10..=c.last - len / 10 {
            let q: Vec<_> = [heel, m1, m5]
                .iter()
                .map(|&k| trial.markers.get(t, k).unwrap())
                .collect();
            dist.push(outline_distance(&r.cop[t].unwrap(), &q));
        }
        dist.sort_by(f64::total_cmp);
        let median = dist[dist.len() / 2];
        let p90 = dist[dist.len() * 9 / 10];
        eprintln!(
            "{}: COP to the {side} foot's outline: median {:.1} mm, 90th percentile {:.1} mm",
            r.name,
            median * 1e3,
            p90 * 1e3
        );
        assert!(median < 0.025 && p90 < 0.045, "{median} {p90}");
    }

    // Stance moments (N·m/kg) that look like gait: an ankle plantarflexor moment peaking at
    // push-off, a knee extensor moment after foot strike, a hip extensor moment in early stance.
    for (side, c) in [("l", &d.contacts[0]), ("r", &d.contacts[1])] {
        let series = |joint: &str| -> Vec<f64> {
            let j = model.joint_index(&format!("{side}_{joint}")).unwrap();
            (c.first..=c.last)
                .filter_map(|t| d.joints[j].clinical[t].map(|m| m[0] / d.body_mass_kg))
                .collect()
        };
        let ankle = series("ankle");
        let knee = series("knee");
        let hip = series("hip");
        let n = ankle.len();
        assert!(n > 90, "{side}: {n} frames of stance");
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        eprintln!(
            "{side} stance: ankle {:.2}..{:.2}, knee {:.2}..{:.2}, hip {:.2}..{:.2} N·m/kg",
            min(&ankle),
            max(&ankle),
            min(&knee),
            max(&knee),
            min(&hip),
            max(&hip)
        );
        let late = &ankle[n / 2..];
        assert!(
            (-1.8..-0.8).contains(&min(late)),
            "{side} ankle push-off {}",
            min(late)
        );
        assert!(
            min(&knee[..n / 3]) < -0.3,
            "{side}: no knee extensor moment after strike"
        );
        assert!(
            min(&hip[..n / 3]) < -0.2,
            "{side}: no hip extensor moment in early stance"
        );
        assert!(
            max(&hip[n / 2..]) > 0.3,
            "{side}: no hip flexor moment in late stance"
        );
    }
    write_figure(d, &fitted);
    // The report shows the plates and ground reactions in the replay and the dynamics plots.
    let html = linkfit::report::render_html(&linkfit::report::ReportData::from_fitted(&fitted));
    assert!(html.contains("<section id=\"dynamics\">"));
    assert!(html.contains("\"plates\":[{\"corners\":["));
    assert!(html.contains("l_knee moment (internal)") && html.contains("vertical ground reaction"));
}

fn write_figure(d: &Dynamics, f: &linkfit::Fitted) {
    let rate = f.fit.point_rate_hz;
    let model = &f.model;
    let time = |t: usize| t as f64 / rate;
    let moment = |joint: &str| -> Vec<Option<(f64, f64)>> {
        let j = model.joint_index(joint).unwrap();
        d.joints[j]
            .clinical
            .iter()
            .enumerate()
            .map(|(t, m)| m.map(|m| (time(t), m[0] / d.body_mass_kg)))
            .collect()
    };
    let (w, h) = (640.0, 220.0);
    let mut panels: Vec<Plot> = Vec::new();
    // Vertical ground reactions.
    let mut p = Plot::new(
        "Qualisys.c3d: vertical ground reaction",
        "time (s)",
        "force (N)",
    );
    for (k, r) in d.reactions.iter().enumerate() {
        let col = ["#1f77b4", "#d62728"][k % 2];
        let who = d
            .contacts
            .iter()
            .find(|c| c.reaction == k)
            .and_then(|c| c.segment)
            .map_or("", |s| model.segments[s].name.as_str());
        p.lines.push(Line::new(
            &format!("{} ({who})", r.name),
            col,
            (0..r.force.len())
                .map(|t| Some((time(t), r.vertical(t))))
                .collect(),
        ));
    }
    panels.push(p);
    // Centre-of-pressure paths (top view) with the plates and the feet at mid-stance.
    let mut p = Plot::new(
        "COP paths, top view (feet: heel, MT1, MT5 at mid-stance)",
        "lab x (m)",
        "lab y (m)",
    );
    for (k, r) in d.reactions.iter().enumerate() {
        if let Some(g) = r.geometry() {
            let mut c: Vec<Option<(f64, f64)>> =
                g.corners.iter().map(|c| Some((c.x, c.y))).collect();
            c.push(c[0]);
            let mut l = Line::new(&format!("plate {}", k + 1), "#888888", c);
            l.dashed = true;
            p.lines.push(l);
        }
        let col = ["#1f77b4", "#d62728"][k % 2];
        p.lines.push(Line::new(
            &format!("COP {}", k + 1),
            col,
            r.cop.iter().map(|c| c.map(|c| (c.x, c.y))).collect(),
        ));
    }
    for c in &d.contacts {
        let seg = c.segment.unwrap();
        let side = &model.segments[seg].name[..1];
        let t = (c.first + c.last) / 2;
        let m = |n: &str| {
            let i = f.trial.markers.index_of(&format!("{side}-{n}")).unwrap();
            f.trial.markers.get(t, i).map(|p| (p.x, p.y))
        };
        p.lines.push(Line::new(
            &format!("{} foot", if side == "l" { "left" } else { "right" }),
            "#2ca02c",
            vec![m("CT"), m("MTP2"), m("MTP5"), m("CT")],
        ));
    }
    panels.push(p);
    for (joint, label) in [
        ("ankle", "dorsiflexion (+) moment (N·m/kg)"),
        ("knee", "flexion (+) moment (N·m/kg)"),
        ("hip", "flexion (+) moment (N·m/kg)"),
    ] {
        let mut p = Plot::new(&format!("{joint} moment (internal)"), "time (s)", label);
        p.lines
            .push(Line::new("right", "#d62728", moment(&format!("r_{joint}"))));
        p.lines
            .push(Line::new("left", "#1f77b4", moment(&format!("l_{joint}"))));
        panels.push(p);
    }
    let mut svg = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {}\" width=\"{w}\" height=\"{}\" font-family=\"sans-serif\">\n",
        h * panels.len() as f64,
        h * panels.len() as f64
    );
    for (n, mut p) in panels.into_iter().enumerate() {
        p.width = w;
        p.height = h;
        let body = p.render();
        svg.push_str(&body.replacen("<svg", &format!("<svg x=\"0\" y=\"{}\"", h * n as f64), 1));
        svg.push('\n');
    }
    svg.push_str("</svg>\n");
    assert!(!svg.contains("NaN"));
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = if std::env::var_os("LINKFIT_UPDATE_DOCS").is_some() {
        root.join("docs/qualisys-dynamics.svg")
    } else {
        root.join("target/qualisys-dynamics.svg")
    };
    std::fs::create_dir_all(out.parent().unwrap()).unwrap();
    std::fs::write(&out, svg).unwrap();
}
