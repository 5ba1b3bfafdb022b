//! The paper's Fig. 4 as a standalone SVG: a grid of plots, rows the displaced markers,
//! columns the local axes x, y, z, in every panel `phi_e` (red), `theta_e` (green) and `psi_e`
//! (blue) in degrees over time, as the paper.
//!
//! The panels are the report's line plots ([`crate::report::svg::Plot`]: nice ticks, gaps
//! breaking lines, peak-preserving decimation, never NaN), placed in one document with a
//! title, a legend, row and column headings, and the plots' style sheet embedded so that the
//! file stands alone (a browser, Inkscape, a paper). All panels share one symmetric y range, so
//! that the cells compare at a glance: the paper's point is that some directions matter far more
//! than others.

use std::fmt::Write as _;

use crate::report::svg::{esc, num, Line, Plot};
use linkfit_core::skin::sensitivity::{Axis, SkinAnalysis};

/// Colours of `phi_e`, `theta_e`, `psi_e`: red, green, blue, as the paper's Fig. 4.
pub const ANGLE_COLOURS: [&str; 3] = ["#d62728", "#2ca02c", "#1f77b4"];

/// Legend names of the three components.
const ANGLE_NAMES: [&str; 3] = ["φe (phi)", "θe (theta)", "ψe (psi)"];

/// The style of the report's plots (src/report/report.css, `svg.plot` rules), made standalone.
const STYLE: &str = "svg.plot .title{font-size:13px;font-weight:600;fill:#1f2328}\
svg.plot .grid line{stroke:#eef0f3;stroke-width:1}\
svg.plot .ticks text{font-size:11px;fill:#5b6472;font-variant-numeric:tabular-nums}\
svg.plot .frame{fill:none;stroke:#c3c9d1;stroke-width:1}\
svg.plot .label{font-size:11.5px;fill:#5b6472}\
svg.plot path.line{fill:none;stroke-linejoin:round;stroke-linecap:round}\
svg.plot .cursor{visibility:hidden}\
svg.plot .nodata{font-size:13px;fill:#98a2b3;font-style:italic}\
.head{font-size:14px;font-weight:600;fill:#1f2328}\
.sub{font-size:12px;fill:#5b6472}";

/// Panel size (px) and the margins around the grid.
const PANEL_W: f64 = 380.0;
const PANEL_H: f64 = 210.0;
const LEFT: f64 = 74.0;
const TOP: f64 = 104.0;
const GAP: f64 = 10.0;
const BOTTOM: f64 = 18.0;

/// The Fig. 4 grid of `a` as an SVG document.
pub fn skin_svg(a: &SkinAnalysis) -> String {
    let rows = a.markers.len().max(1);
    let width = LEFT + 3.0 * PANEL_W + 2.0 * GAP + 16.0;
    let height = TOP + rows as f64 * PANEL_H + (rows - 1) as f64 * GAP + BOTTOM;
    let ymax = a
        .cells
        .iter()
        .flat_map(|c| c.errors_deg.iter().flatten().flatten())
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let ymax = if ymax > 0.0 { ymax * 1.05 } else { 1.0 };

    let mut s = String::with_capacity(256 * 1024);
    let _ = write!(
        s,
        r##"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="Helvetica, Arial, sans-serif"><style>{STYLE}</style><rect width="{w}" height="{h}" fill="#ffffff"/>"##,
        w = num(width),
        h = num(height)
    );
    let _ = write!(
        s,
        r#"<text class="head" x="16" y="26" font-size="17">Skin-motion sensitivity of the {} (cf. the paper's Fig. 4)</text>"#,
        esc(&a.segment)
    );
    let _ = write!(
        s,
        r#"<text class="sub" x="16" y="46">Frame {}: one marker (rows) displaced by {} mm × sin(2π·{:.3} Hz·t) along an axis of the {} frame (columns); posture error as x-y-z Euler-angle differences, common scale.</text>"#,
        esc(&a.frame),
        num(a.amplitude_m * 1e3),
        a.frequency_hz,
        a.local_frame.as_str()
    );
    // Legend.
    let mut lx = 16.0;
    for k in 0..3 {
        let _ = write!(
            s,
            r#"<line x1="{}" x2="{}" y1="66" y2="66" stroke="{}" stroke-width="3"/><text class="sub" x="{}" y="70">{}</text>"#,
            num(lx),
            num(lx + 24.0),
            ANGLE_COLOURS[k],
            num(lx + 30.0),
            ANGLE_NAMES[k]
        );
        lx += 120.0;
    }
    for (c, axis) in Axis::ALL.into_iter().enumerate() {
        let _ = write!(
            s,
            r#"<text class="head" x="{}" y="{}" text-anchor="middle">displaced along {}</text>"#,
            num(LEFT + c as f64 * (PANEL_W + GAP) + PANEL_W / 2.0),
            num(TOP - 10.0),
            axis.as_str()
        );
    }
    for (r, m) in a.markers.iter().enumerate() {
        let y = TOP + r as f64 * (PANEL_H + GAP);
        let _ = write!(
            s,
            r#"<text class="head" x="{x}" y="{yc}" text-anchor="middle" transform="rotate(-90 {x} {yc})">{}</text>"#,
            esc(m),
            x = num(30.0),
            yc = num(y + PANEL_H / 2.0)
        );
        for (c, axis) in Axis::ALL.into_iter().enumerate() {
            let x = LEFT + c as f64 * (PANEL_W + GAP);
            let Some(cell) = a.cell(m, axis) else {
                continue;
            };
            let (k, v) = cell.max_abs_deg.max_component();
            let mut p = Plot::new(
                &format!(
                    "{m} along {}: max |{}| = {:.2}°",
                    axis.as_str(),
                    ["φe", "θe", "ψe"][k],
                    v
                ),
                "time (s)",
                "error (°)",
            );
            p.width = PANEL_W;
            p.height = PANEL_H;
            p.legend = false;
            p.y_range = Some((-ymax, ymax));
            for (k, colour) in ANGLE_COLOURS.iter().enumerate() {
                p.lines.push(Line::new(
                    ANGLE_NAMES[k],
                    colour,
                    cell.errors_deg
                        .iter()
                        .zip(&a.time_s)
                        .map(|(e, t)| e.map(|e| (*t, e[k])))
                        .collect(),
                ));
            }
            let panel = p.render();
            // Place the panel: give the nested <svg> a position and a size.
            let body = panel.strip_prefix("<svg").unwrap_or(&panel);
            let _ = write!(
                s,
                r#"<svg x="{}" y="{}" width="{}" height="{}"{body}"#,
                num(x),
                num(y),
                num(PANEL_W),
                num(PANEL_H)
            );
        }
    }
    s.push_str("</svg>\n");
    s
}
