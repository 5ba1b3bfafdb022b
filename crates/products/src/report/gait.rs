//! The report's gait section: per joint and plane, the left (red) and right (green) cycles over
//! 0–100 % of the gait cycle, each side's mean ± SD as a band, its toe-off (the mean stance)
//! as a dashed vertical line; the spatio-temporal table (mean ± SD per side, and the number of
//! cycles); and the events, marked on the time plots of the angles and dynamics (grey, `LFS`,
//! `RFO`…) and on the replay's slider.
//!
//! [`GaitReport`] is plain data (degrees, N·m/kg, W/kg, seconds) made from the cycles of one
//! trial ([`GaitReport::from_cycles`]) or of several pooled ([`GaitReport::from_pooled`], the
//! batch's per-subject report, [`render_pooled_html`]).
//!
//! Which variables: the clinical joint angles (and with inverse dynamics the clinical moments
//! and powers) of the sided joints, left and right paired by their name without its side prefix
//! (`l_knee_flexion` and `r_knee_flexion` → `knee flexion`); without clinical angles, the
//! joints' Euler angles. Global angles of the links are not shown (they depend on the lab's
//! heading).

use std::fmt::Write;

use serde::{Deserialize, Serialize};

use super::data::ReportData;
use super::svg::{esc, Band, Line, Mark, Plot};
use linkfit_core::cycles::{
    events::side_name, pool, spatiotemporal::NAMES, EventKind, GaitCycles, Pooled, Unit,
};
use linkfit_data::model::Side;

/// Left red, right green (the gait lab convention).
pub const LEFT_COLOUR: &str = "#d62728";
/// See [`LEFT_COLOUR`].
pub const RIGHT_COLOUR: &str = "#2ca02c";

/// One side's curves of one plot.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct SideCurves {
    /// Every cycle's 101 values.
    pub cycles: Vec<Vec<f64>>,
    /// The mean.
    pub mean: Option<Vec<f64>>,
    /// The sample SD (two cycles or more).
    pub sd: Option<Vec<f64>>,
}

/// One plot: a variable, left and right.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct GaitPlot {
    /// Title (`knee flexion`).
    pub title: String,
    /// The y axis' label, with its unit.
    pub y_label: String,
    /// The right side's curves.
    pub right: Option<SideCurves>,
    /// The left side's.
    pub left: Option<SideCurves>,
}

/// One row of the spatio-temporal table.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ParamRow {
    /// The parameter's words (`stride length`).
    pub name: String,
    /// Its unit (`m`).
    pub unit: String,
    /// Right: mean, SD.
    pub right: [Option<f64>; 2],
    /// Left: mean, SD.
    pub left: [Option<f64>; 2],
}

/// An event, for the time plots and the slider.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct EventMark {
    /// Seconds from the trial's first frame.
    pub time_s: f64,
    /// `left` or `right`.
    pub side: String,
    /// `foot_strike` or `foot_off`.
    pub kind: String,
    /// Where it came from (`file`, `plate 2`, `kinematics`).
    pub source: String,
}

/// The gait section's data.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct GaitReport {
    /// One line on where the events and cycles came from.
    pub note: String,
    /// Cycles per side: right, left.
    pub cycles: [usize; 2],
    /// Trials pooled (1 for one trial's report).
    pub trials: usize,
    /// Mean toe-off (% of the cycle) per side: right, left.
    pub toe_off_percent: [Option<f64>; 2],
    /// The plots.
    pub plots: Vec<GaitPlot>,
    /// The spatio-temporal table.
    pub params: Vec<ParamRow>,
    /// The events (one trial's report only).
    pub events: Vec<EventMark>,
}

/// The words and unit of each parameter of [`NAMES`].
const PARAM_WORDS: [(&str, &str); 10] = [
    ("stride time", "s"),
    ("step time", "s"),
    ("cadence", "steps/min"),
    ("stance", "%"),
    ("swing", "%"),
    ("double support", "%"),
    ("stride length", "m"),
    ("step length", "m"),
    ("step width", "m"),
    ("speed", "m/s"),
];

/// `name` without a side prefix (`r_`, `l_`, `R_`, `L_`, `right_`, `left_`, or with `-`).
fn unsided(name: &str) -> &str {
    for p in [
        "right_", "left_", "Right_", "Left_", "r_", "l_", "R_", "L_", "r-", "l-",
    ] {
        if let Some(rest) = name.strip_prefix(p) {
            return rest;
        }
    }
    name
}

fn is_euler(name: &str) -> bool {
    name.ends_with("_phi") || name.ends_with("_theta") || name.ends_with("_psi")
}

impl GaitReport {
    /// The gait section of one trial: its cycles, and its events for the time plots.
    pub fn from_cycles(c: &GaitCycles) -> GaitReport {
        let mut g = GaitReport::from_pooled(&pool(&[c]));
        let mut sources: Vec<(String, usize)> = Vec::new();
        for e in &c.events {
            let s = e.source.name();
            match sources.iter_mut().find(|(k, _)| *k == s) {
                Some((_, n)) => *n += 1,
                None => sources.push((s, 1)),
            }
        }
        g.note = format!(
            "{} events ({}){}",
            c.events.len(),
            sources
                .iter()
                .map(|(s, n)| format!("{n} from {s}"))
                .collect::<Vec<_>>()
                .join(", "),
            if c.rejected.is_empty() {
                String::new()
            } else {
                format!(", {} not used (see cycles.json)", c.rejected.len())
            }
        );
        g.events = c
            .events
            .iter()
            .map(|e| EventMark {
                time_s: e.time_s,
                side: side_name(e.side).into(),
                kind: e.kind.as_str().into(),
                source: e.source.name(),
            })
            .collect();
        g
    }

    /// The gait section of pooled cycles (no events: they belong to different trials).
    pub fn from_pooled(p: &Pooled) -> GaitReport {
        let sides = [p.side(Side::Right), p.side(Side::Left)];
        let clinical = p
            .variables
            .iter()
            .any(|v| v.unit == Unit::Radian && v.side.is_some() && !is_euler(&v.name));
        // Which variables, grouped by their unsided name, in order.
        let mut groups: Vec<(String, Unit, [Option<usize>; 2])> = Vec::new();
        for (i, v) in p.variables.iter().enumerate() {
            let Some(side) = v.side else { continue };
            let shown = match v.unit {
                Unit::Radian => is_euler(&v.name) != clinical,
                Unit::NewtonMetrePerKg | Unit::Watt => true,
                Unit::NewtonMetre => !p.variables.iter().any(|x| x.unit == Unit::NewtonMetrePerKg),
            };
            if !shown {
                continue;
            }
            let key = unsided(&v.name).to_string();
            let k = if side == Side::Right { 0 } else { 1 };
            match groups
                .iter_mut()
                .find(|(n, u, _)| *n == key && *u == v.unit)
            {
                Some((_, _, idx)) => idx[k] = Some(i),
                None => {
                    let mut idx = [None, None];
                    idx[k] = Some(i);
                    groups.push((key, v.unit, idx));
                }
            }
        }
        let plots = groups
            .into_iter()
            .map(|(key, unit, idx)| {
                let scale = match unit {
                    Unit::Radian => 180.0 / std::f64::consts::PI,
                    _ => 1.0,
                };
                let curves = |s: usize| -> Option<SideCurves> {
                    let v = idx[s]?;
                    let side = sides[s];
                    let cycles: Vec<Vec<f64>> = side
                        .cycles
                        .iter()
                        .filter_map(|c| c.curves[v].as_ref())
                        .map(|c| c.iter().map(|x| x * scale).collect())
                        .collect();
                    if cycles.is_empty() {
                        return None;
                    }
                    let sc = |x: &Option<Vec<f64>>| {
                        x.as_ref().map(|m| m.iter().map(|x| x * scale).collect())
                    };
                    Some(SideCurves {
                        cycles,
                        mean: sc(&side.mean[v]),
                        sd: sc(&side.sd[v]),
                    })
                };
                GaitPlot {
                    title: key.replace('_', " "),
                    y_label: match unit {
                        Unit::Radian => "angle (°)",
                        Unit::NewtonMetre => "moment (N·m)",
                        Unit::NewtonMetrePerKg => "moment (N·m/kg)",
                        Unit::Watt => "power (W)",
                    }
                    .into(),
                    right: curves(0),
                    left: curves(1),
                }
            })
            .filter(|g| g.right.is_some() || g.left.is_some())
            .collect();
        let params = NAMES
            .iter()
            .enumerate()
            .map(|(k, _)| ParamRow {
                name: PARAM_WORDS[k].0.into(),
                unit: PARAM_WORDS[k].1.into(),
                right: [sides[0].params_mean[k], sides[0].params_sd[k]],
                left: [sides[1].params_mean[k], sides[1].params_sd[k]],
            })
            .collect();
        GaitReport {
            note: String::new(),
            cycles: [sides[0].cycles.len(), sides[1].cycles.len()],
            trials: p.trials,
            toe_off_percent: [sides[0].params_mean[3], sides[1].params_mean[3]],
            plots,
            params,
            events: Vec::new(),
        }
    }
}

/// Colour of the events on the time plots: grey, apart from the plots' own lines.
const EVENT_COLOUR: &str = "#98a2b3";

/// The marks of the events on a time plot: grey, foot strikes solid, foot offs dashed, each
/// labelled `LFS`, `RFO`… at its top.
pub(crate) fn event_marks(g: &GaitReport) -> Vec<Mark> {
    g.events
        .iter()
        .map(|e| {
            let off = e.kind == EventKind::FootOff.as_str();
            Mark {
                x: e.time_s,
                color: EVENT_COLOUR.into(),
                dashed: off,
                label: format!(
                    "{}{}",
                    if e.side == "left" { "L" } else { "R" },
                    if off { "FO" } else { "FS" }
                ),
            }
        })
        .collect()
}

fn mean_sd(m: Option<f64>, s: Option<f64>, unit: &str) -> String {
    let digits = match unit {
        "m" | "s" | "m/s" => 3,
        _ => 1,
    };
    match (m, s) {
        (Some(m), Some(s)) => format!("{m:.digits$} ± {s:.digits$}"),
        (Some(m), None) => format!("{m:.digits$}"),
        _ => "—".into(),
    }
}

/// The section's HTML (nothing without gait cycles).
pub(crate) fn gait_section(h: &mut String, g: &GaitReport) {
    let _ =
        write!(
        h,
        "<section id=\"gait\"><h2>Gait cycles <span class=\"fig\">{} left, {} right cycle{}{}; \
         <span style=\"color:{LEFT_COLOUR}\">left</span> and \
         <span style=\"color:{RIGHT_COLOUR}\">right</span>: each cycle, mean ± SD, toe-off dashed{}</span></h2>",
        g.cycles[1],
        g.cycles[0],
        if g.cycles[0] + g.cycles[1] == 1 { "" } else { "s" },
        if g.trials > 1 {
            format!(" from {} trials", g.trials)
        } else {
            String::new()
        },
        if g.note.is_empty() {
            String::new()
        } else {
            format!("; {}", esc(&g.note))
        }
    );
    h.push_str(
        "<table class=\"num\"><caption>Spatio-temporal parameters, mean ± SD over the cycles</caption>\
         <thead><tr><th>parameter</th><th>unit</th><th>left</th><th>right</th></tr></thead><tbody>",
    );
    for r in &g.params {
        let _ = write!(
            h,
            "<tr><th>{}</th><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&r.name),
            esc(&r.unit),
            mean_sd(r.left[0], r.left[1], &r.unit),
            mean_sd(r.right[0], r.right[1], &r.unit)
        );
    }
    let _ = write!(
        h,
        "<tr><th>cycles</th><td></td><td>{}</td><td>{}</td></tr></tbody></table><div class=\"grid3\">",
        g.cycles[1], g.cycles[0]
    );
    let x: Vec<f64> = (0..linkfit_core::cycles::POINTS)
        .map(|p| p as f64)
        .collect();
    for plot in &g.plots {
        let mut p = Plot::new(&plot.title, "gait cycle (%)", &plot.y_label);
        p.width = 420.0;
        p.height = 250.0;
        p.legend = false;
        p.x_range = Some((0.0, 100.0));
        for (curves, colour, toe_off) in [
            (&plot.left, LEFT_COLOUR, g.toe_off_percent[1]),
            (&plot.right, RIGHT_COLOUR, g.toe_off_percent[0]),
        ] {
            let Some(c) = curves else { continue };
            if let (Some(m), Some(s)) = (&c.mean, &c.sd) {
                p.bands.push(Band {
                    color: colour.into(),
                    points: x
                        .iter()
                        .zip(m.iter().zip(s))
                        .map(|(&x, (m, s))| (x, m - s, m + s))
                        .collect(),
                });
            }
            if let Some(t) = toe_off {
                p.marks.push(Mark {
                    x: t,
                    color: colour.into(),
                    dashed: true,
                    label: String::new(),
                });
            }
            for cy in &c.cycles {
                let mut l = Line::new(
                    "cycle",
                    colour,
                    x.iter().zip(cy).map(|(&x, &y)| Some((x, y))).collect(),
                );
                l.width = 0.6;
                p.lines.push(l);
            }
            if let Some(m) = &c.mean {
                let mut l = Line::new(
                    "mean",
                    colour,
                    x.iter().zip(m).map(|(&x, &y)| Some((x, y))).collect(),
                );
                l.width = 2.2;
                p.lines.push(l);
            }
        }
        h.push_str("<figure>");
        h.push_str(&p.render());
        let _ = write!(
            h,
            "<figcaption><span style=\"color:{LEFT_COLOUR}\">left {}</span> · <span style=\"color:{RIGHT_COLOUR}\">right {}</span></figcaption></figure>",
            plot.left.as_ref().map_or(0, |c| c.cycles.len()),
            plot.right.as_ref().map_or(0, |c| c.cycles.len())
        );
    }
    h.push_str("</div></section>\n");
}

/// A page of its own for pooled cycles (a subject's walks in a batch): the gait section and
/// the trials it pools.
pub fn render_pooled_html(title: &str, g: &GaitReport, trials: &[String]) -> String {
    let mut h = String::with_capacity(1 << 18);
    let _ = write!(
        h,
        concat!(
            "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n",
            "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; ",
            "style-src 'unsafe-inline'\">\n",
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n",
            "<title>{}</title>\n<style>{}</style>\n</head><body>\n",
            "<header><div class=\"brand\">linkfit gait report</div><h1>{}</h1>",
            "<div class=\"sub\">{} trials: {}</div></header>\n<main>\n"
        ),
        esc(title),
        super::page::CSS,
        esc(title),
        trials.len(),
        esc(&trials.join(", "))
    );
    gait_section(&mut h, g);
    h.push_str("</main>\n<footer><div>Written by linkfit ");
    h.push_str(env!("CARGO_PKG_VERSION"));
    h.push_str(". This page makes no network request.</div></footer>\n</body></html>\n");
    h
}

/// The replay slider's tick marks: a `<datalist>` of the events' replay frames.
pub(crate) fn slider_ticks(g: &GaitReport, d: &ReportData, stride: usize) -> String {
    let mut s = String::from("<datalist id=\"gait-events\">");
    let rate = d.point_rate_hz;
    if rate > 0.0 {
        let step = (stride.max(1) * d.display_step.max(1)) as f64;
        for e in &g.events {
            let f = (e.time_s * rate / step).round();
            let _ = write!(
                s,
                "<option value=\"{}\" label=\"{} {}\"></option>",
                f,
                esc(&e.side),
                esc(&e.kind.replace('_', " "))
            );
        }
    }
    s.push_str("</datalist>");
    s
}
