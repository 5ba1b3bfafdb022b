//! The report's inverse-dynamics parts: the plates and the ground-reaction vector at the centre
//! of pressure in the 3D replay, and plots of the ground reactions, the clinical joint moments
//! (per kg) and the joint powers.

use std::fmt::Write;

use serde::{Deserialize, Serialize};

use super::data::ReportData;
use super::svg::{esc, Line, Plot};
use linkfit_core::dynamics::Dynamics;
use linkfit_core::estimate::angles::clinical_names;

/// One force platform for the replay: its outline and, per frame, the ground reaction at the
/// centre of pressure (where the plate is loaded).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct PlateSeries {
    /// `plate 1`…
    pub name: String,
    /// Corners (m, lab).
    pub corners: [[f64; 3]; 4],
    /// Centre of pressure (m, lab) per frame, `None` when unloaded.
    pub cop: Vec<Option<[f64; 3]>>,
    /// Ground reaction force on the subject (N, lab) per frame, `None` when unloaded.
    pub force: Vec<Option<[f64; 3]>>,
}

/// One plot of the dynamics section: named lines over time.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SeriesPlot {
    /// Title.
    pub title: String,
    /// The y axis' label, with its unit.
    pub y_label: String,
    /// `(name, values per frame)`.
    pub lines: Vec<(String, Vec<Option<f64>>)>,
}

const COLOURS: [&str; 3] = ["#1971c2", "#e8590c", "#2f9e44"];

/// Fills `d`'s plates and dynamics plots from inverse dynamics.
pub fn add_dynamics(d: &mut ReportData, dy: &Dynamics) {
    for r in &dy.reactions {
        let Some(g) = r.geometry() else { continue };
        d.plates.push(PlateSeries {
            name: r.name.clone(),
            corners: std::array::from_fn(|k| [g.corners[k].x, g.corners[k].y, g.corners[k].z]),
            cop: r.cop.iter().map(|c| c.map(|c| [c.x, c.y, c.z])).collect(),
            force: (0..r.force.len())
                .map(|t| {
                    r.loaded(t)
                        .then(|| [r.force[t].x, r.force[t].y, r.force[t].z])
                })
                .collect(),
        });
    }
    d.dynamics.push(SeriesPlot {
        title: "vertical ground reaction".into(),
        y_label: "force (N)".into(),
        lines: dy
            .reactions
            .iter()
            .map(|r| {
                (
                    r.name.clone(),
                    (0..r.force.len()).map(|t| Some(r.vertical(t))).collect(),
                )
            })
            .collect(),
    });
    for j in &dy.joints {
        if let Some(k) = j.kind {
            let names = clinical_names(k);
            d.dynamics.push(SeriesPlot {
                title: format!("{} moment (internal)", j.name),
                y_label: "moment (N·m/kg)".into(),
                lines: (0..3)
                    .map(|c| {
                        (
                            names[c].replace('_', " "),
                            j.clinical
                                .iter()
                                .map(|m| m.map(|m| m[c] / dy.body_mass_kg))
                                .collect(),
                        )
                    })
                    .collect(),
            });
        }
        d.dynamics.push(SeriesPlot {
            title: format!("{} power", j.name),
            y_label: "power (W/kg)".into(),
            lines: vec![(
                "power".into(),
                j.power
                    .iter()
                    .map(|p| p.map(|p| p / dy.body_mass_kg))
                    .collect(),
            )],
        });
    }
}

/// The dynamics section of the page (nothing without dynamics).
pub(crate) fn dynamics_section(h: &mut String, d: &ReportData, max_points: usize) {
    if d.dynamics.is_empty() {
        return;
    }
    h.push_str(
        "<section id=\"dynamics\"><h2>Inverse dynamics <span class=\"fig\">ground reactions; \
         internal joint moments per kg, positive in the direction that increases the angle of \
         the same name; joint powers per kg</span></h2><div class=\"grid3\">",
    );
    for s in &d.dynamics {
        let mut p = Plot::new(&s.title, "time (s)", &s.y_label);
        p.width = 420.0;
        p.height = 250.0;
        p.time_cursor = true;
        p.max_points = max_points;
        if let Some(g) = &d.gait {
            p.marks = super::gait::event_marks(g);
        }
        let chars: usize = s.lines.iter().map(|l| l.0.chars().count()).sum();
        p.legend = chars + s.title.chars().count() <= 40;
        for (k, (name, v)) in s.lines.iter().enumerate() {
            let pts = d
                .time_s
                .iter()
                .zip(v)
                .map(|(t, x)| x.map(|x| (*t, x)))
                .collect();
            p.lines.push(Line::new(name, COLOURS[k % 3], pts));
        }
        h.push_str("<figure>");
        h.push_str(&p.render());
        let _ = write!(
            h,
            "<figcaption>{}</figcaption></figure>",
            s.lines
                .iter()
                .enumerate()
                .map(|(k, l)| format!(
                    "<span style=\"color:{}\">{}</span>",
                    COLOURS[k % 3],
                    esc(&l.0)
                ))
                .collect::<Vec<_>>()
                .join(" · ")
        );
    }
    h.push_str("</div></section>\n");
}

/// The replay's `"plates"` JSON member (leading comma included): per plate its corners and,
/// for the chosen frames, the centre of pressure (0.1 mm) and the force (0.1 N), nulls when
/// unloaded.
pub(crate) fn replay_plates(d: &ReportData, frames: &[usize]) -> String {
    let mut j = String::from(",\"plates\":[");
    for (i, p) in d.plates.iter().enumerate() {
        if i > 0 {
            j.push(',');
        }
        let c: Vec<String> = p
            .corners
            .iter()
            .flatten()
            .map(|v| format!("{}", (v * 1e4).round()))
            .collect();
        let _ = write!(j, "{{\"corners\":[{}],\"cop\":[", c.join(","));
        let series = |j: &mut String, v: &[Option<[f64; 3]>], scale: f64| {
            for (k, &f) in frames.iter().enumerate() {
                if k > 0 {
                    j.push(',');
                }
                match v.get(f).copied().flatten() {
                    Some(x) if x.iter().all(|a| a.is_finite()) => {
                        let _ = write!(
                            j,
                            "{},{},{}",
                            (x[0] * scale).round(),
                            (x[1] * scale).round(),
                            (x[2] * scale).round()
                        );
                    }
                    _ => j.push_str("null,null,null"),
                }
            }
        };
        series(&mut j, &p.cop, 1e4);
        j.push_str("],\"f\":[");
        series(&mut j, &p.force, 10.0);
        j.push_str("]}");
    }
    j.push(']');
    j
}
