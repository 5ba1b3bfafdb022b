//! A small SVG line-plot writer: axes, ticks at nice numbers, labels, a legend and several
//! coloured lines, where a missing sample breaks its line instead of being bridged.
//!
//! The output is plain SVG text meant to be inlined into HTML (no `xmlns`, no external
//! references); it never contains NaN or infinity. Long lines are reduced to a point budget by
//! keeping the minimum and maximum of each bucket of samples (peaks survive), never across a gap.
//!
//! ```
//! use linkfit_products::report::svg::{Line, Plot};
//! let mut plot = Plot::new("error", "time (s)", "cm");
//! plot.lines.push(Line::new("GT", "#d62728", vec![Some((0.0, 0.5)), None, Some((2.0, 0.7))]));
//! let svg = plot.render();
//! assert!(svg.starts_with("<svg") && !svg.contains("NaN"));
//! ```

use std::fmt::Write as _;

/// One line of a plot: `(x, y)` samples in data units, `None` (or a non-finite value) for a gap.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend text.
    pub name: String,
    /// CSS colour.
    pub color: String,
    /// Drawn dashed.
    pub dashed: bool,
    /// Stroke width in px.
    pub width: f64,
    /// Samples in x order.
    pub points: Vec<Option<(f64, f64)>>,
}

impl Line {
    /// A solid line of width 1.5 px.
    pub fn new(name: &str, color: &str, points: Vec<Option<(f64, f64)>>) -> Line {
        Line {
            name: name.to_string(),
            color: color.to_string(),
            dashed: false,
            width: 1.5,
            points,
        }
    }
}

/// A filled band between two curves over the same x (mean ± SD).
#[derive(Debug, Clone)]
pub struct Band {
    /// CSS colour of the fill (drawn at 18 % opacity).
    pub color: String,
    /// `(x, lower, upper)` in x order.
    pub points: Vec<(f64, f64, f64)>,
}

/// A vertical line across the plot at an x (an event: a toe-off, a foot strike).
#[derive(Debug, Clone)]
pub struct Mark {
    /// Its x.
    pub x: f64,
    /// CSS colour.
    pub color: String,
    /// Drawn dashed.
    pub dashed: bool,
    /// A short label drawn at its top (`LFS`), or empty.
    pub label: String,
}

/// A line plot.
#[derive(Debug, Clone)]
pub struct Plot {
    /// Title, drawn top left.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Width of the drawing in px (the SVG scales with its container).
    pub width: f64,
    /// Height in px.
    pub height: f64,
    /// The lines.
    pub lines: Vec<Line>,
    /// A fixed y range instead of the data's.
    pub y_range: Option<(f64, f64)>,
    /// Draw a legend (top right).
    pub legend: bool,
    /// At most this many points per line (see [`decimate_line`]).
    pub max_points: usize,
    /// Add a hidden vertical cursor the page's script moves to the replay's time (x = time).
    pub time_cursor: bool,
    /// Filled bands, drawn under the lines.
    pub bands: Vec<Band>,
    /// Vertical lines, drawn under the lines; outside the x range they are left out.
    pub marks: Vec<Mark>,
    /// A fixed x range instead of the data's (0–100 % of a gait cycle).
    pub x_range: Option<(f64, f64)>,
}

impl Plot {
    /// A 520 × 240 px plot with a legend, at most 2,000 points per line and no cursor.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Plot {
        Plot {
            title: title.to_string(),
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            width: 520.0,
            height: 240.0,
            lines: Vec::new(),
            y_range: None,
            legend: true,
            max_points: 2000,
            time_cursor: false,
            bands: Vec::new(),
            marks: Vec::new(),
            x_range: None,
        }
    }

    /// The finite data range of all lines: `((x_lo, x_hi), (y_lo, y_hi))`, or `None`.
    pub fn data_range(&self) -> Option<((f64, f64), (f64, f64))> {
        let mut r: Option<((f64, f64), (f64, f64))> = None;
        for (x, y) in self.lines.iter().flat_map(|l| l.points.iter().flatten()) {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            r = Some(match r {
                None => ((*x, *x), (*y, *y)),
                Some(((a, b), (c, d))) => ((a.min(*x), b.max(*x)), (c.min(*y), d.max(*y))),
            });
        }
        for &(x, lo, hi) in self.bands.iter().flat_map(|b| b.points.iter()) {
            if !(x.is_finite() && lo.is_finite() && hi.is_finite()) {
                continue;
            }
            r = Some(match r {
                None => ((x, x), (lo.min(hi), lo.max(hi))),
                Some(((a, b), (c, d))) => ((a.min(x), b.max(x)), (c.min(lo), d.max(hi))),
            });
        }
        r
    }

    /// The SVG text.
    pub fn render(&self) -> String {
        let (w, h) = (self.width.max(120.0), self.height.max(90.0));
        let (mr, mt, mb) = (14.0, 30.0, 38.0);
        let ph = h - mt - mb;
        let range = self.data_range();
        let mut s = String::with_capacity(4096);
        let class = if range.is_some() {
            "plot"
        } else {
            "plot nodata"
        };
        let ((x_lo, x_hi), (y_lo, y_hi)) = range.unwrap_or(((0.0, 1.0), (0.0, 1.0)));
        let (x_lo, x_hi) = match self.x_range {
            Some((a, b)) if a.is_finite() && b.is_finite() && a < b => (a, b),
            _ => (x_lo, x_hi),
        };
        let (x_lo, x_hi) = widen(x_lo, x_hi);
        let (y_lo, y_hi) = match self.y_range {
            Some((a, b)) if a.is_finite() && b.is_finite() && a < b => (a, b),
            _ => (y_lo, y_hi),
        };
        let (y_lo, y_hi) = widen(y_lo, y_hi);
        let yt = nice_ticks(y_lo, y_hi, ((ph / 40.0) as usize).clamp(3, 8));
        let (y_lo, y_hi) = (y_lo.min(yt.lo), y_hi.max(yt.hi));
        // The left margin holds the rotated y label (centred at x = 13) and, right-aligned
        // beside it, the longest tick label (about 6.5 px a character at the page's 11 px):
        // wide enough that the two never overlap.
        let widest = yt
            .values
            .iter()
            .map(|v| fmt_tick(*v, yt.step).chars().count())
            .max()
            .unwrap_or(1);
        let ml = (28.0 + 6.5 * widest as f64).max(54.0);
        let pw = w - ml - mr;
        let xt = nice_ticks(x_lo, x_hi, ((pw / 80.0) as usize).clamp(3, 9));
        // The x axis spans the data exactly (time from the first to the last frame), so the
        // nice ticks below and above it would fall outside the plot: draw only those inside.
        let x_ticks = ticks_within(&xt.values, x_lo, x_hi);
        let y_ticks = ticks_within(&yt.values, y_lo, y_hi);
        let sx = |x: f64| ml + (x - x_lo) / (x_hi - x_lo) * pw;
        let sy = |y: f64| mt + (y_hi - y) / (y_hi - y_lo) * ph;

        let _ = write!(
            s,
            r#"<svg class="{class}" viewBox="0 0 {} {}" role="img" aria-label="{}""#,
            num(w),
            num(h),
            esc(&self.title)
        );
        if self.time_cursor {
            let _ = write!(
                s,
                r#" data-t0="{}" data-t1="{}" data-x0="{}" data-x1="{}""#,
                fmt_tick(x_lo, 1e-6),
                fmt_tick(x_hi, 1e-6),
                num(ml),
                num(ml + pw)
            );
        }
        s.push('>');
        let _ = write!(
            s,
            r#"<text class="title" x="{}" y="18">{}</text>"#,
            num(ml),
            esc(&self.title)
        );
        // Grid and tick labels.
        s.push_str(r#"<g class="grid">"#);
        for &v in &y_ticks {
            let y = sy(v);
            let _ = write!(
                s,
                r#"<line x1="{}" x2="{}" y1="{y}" y2="{y}"/>"#,
                num(ml),
                num(ml + pw),
                y = num(y)
            );
        }
        for &v in &x_ticks {
            let x = sx(v);
            let _ = write!(
                s,
                r#"<line x1="{x}" x2="{x}" y1="{}" y2="{}"/>"#,
                num(mt),
                num(mt + ph),
                x = num(x)
            );
        }
        s.push_str("</g><g class=\"ticks\">");
        for &v in &y_ticks {
            let _ = write!(
                s,
                r#"<text x="{}" y="{}" text-anchor="end">{}</text>"#,
                num(ml - 6.0),
                num(sy(v) + 4.0),
                fmt_tick(v, yt.step)
            );
        }
        for &v in &x_ticks {
            let _ = write!(
                s,
                r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
                num(sx(v)),
                num(mt + ph + 15.0),
                fmt_tick(v, xt.step)
            );
        }
        s.push_str("</g>");
        let _ = write!(
            s,
            r#"<rect class="frame" x="{}" y="{}" width="{}" height="{}"/>"#,
            num(ml),
            num(mt),
            num(pw),
            num(ph)
        );
        let _ = write!(
            s,
            r#"<text class="label" x="{}" y="{}" text-anchor="middle">{}</text>"#,
            num(ml + pw / 2.0),
            num(h - 6.0),
            esc(&self.x_label)
        );
        let _ = write!(
            s,
            r#"<text class="label" transform="translate(13 {}) rotate(-90)" text-anchor="middle">{}</text>"#,
            num(mt + ph / 2.0),
            esc(&self.y_label)
        );
        // Bands and marks under the lines.
        for b in &self.bands {
            let pts: Vec<&(f64, f64, f64)> = b
                .points
                .iter()
                .filter(|(x, lo, hi)| x.is_finite() && lo.is_finite() && hi.is_finite())
                .collect();
            if pts.len() < 2 {
                continue;
            }
            let mut d = String::new();
            for (k, (x, _, hi)) in pts.iter().enumerate() {
                let _ = write!(
                    d,
                    "{}{},{}",
                    if k == 0 { "M" } else { "L" },
                    num(sx(*x)),
                    num(sy(*hi))
                );
            }
            for (x, lo, _) in pts.iter().rev() {
                let _ = write!(d, "L{},{}", num(sx(*x)), num(sy(*lo)));
            }
            let _ = write!(
                s,
                r#"<path class="band" d="{d}Z" fill="{}" fill-opacity="0.18" stroke="none"/>"#,
                esc(&b.color)
            );
        }
        for m in &self.marks {
            if !(m.x.is_finite() && m.x >= x_lo && m.x <= x_hi) {
                continue;
            }
            let _ = write!(
                s,
                r#"<line class="mark" x1="{x}" x2="{x}" y1="{}" y2="{}" stroke="{}" stroke-width="1"{}/>"#,
                num(mt),
                num(mt + ph),
                esc(&m.color),
                if m.dashed {
                    r#" stroke-dasharray="4 3""#
                } else {
                    ""
                },
                x = num(sx(m.x))
            );
            if !m.label.is_empty() {
                let _ = write!(
                    s,
                    r#"<text class="marklabel" x="{}" y="{}" text-anchor="middle" font-size="9" fill="{}">{}</text>"#,
                    num(sx(m.x)),
                    num(mt - 3.0),
                    esc(&m.color),
                    esc(&m.label)
                );
            }
        }
        // Lines.
        for line in &self.lines {
            let pts = decimate_line(&line.points, self.max_points);
            let d = path_data(&pts, &sx, &sy);
            if d.is_empty() {
                continue;
            }
            let _ = write!(
                s,
                r#"<path class="line" d="{d}" stroke="{}" stroke-width="{}"{}/>"#,
                esc(&line.color),
                num(line.width),
                if line.dashed {
                    r#" stroke-dasharray="5 3""#
                } else {
                    ""
                }
            );
        }
        if range.is_none() {
            let _ = write!(
                s,
                r#"<text class="nodata" x="{}" y="{}" text-anchor="middle">no data</text>"#,
                num(ml + pw / 2.0),
                num(mt + ph / 2.0)
            );
        }
        if self.time_cursor {
            let _ = write!(
                s,
                r#"<line class="cursor" x1="{x}" x2="{x}" y1="{}" y2="{}"/>"#,
                num(mt),
                num(mt + ph),
                x = num(ml)
            );
        }
        if self.legend && !self.lines.is_empty() {
            // Right-aligned row of swatches; text width estimated at 6.2 px per character.
            let mut x = w - mr;
            let mut items = String::new();
            for line in self.lines.iter().rev() {
                let tw = 6.2 * line.name.chars().count() as f64;
                x -= tw;
                let _ = write!(
                    items,
                    r#"<text x="{}" y="18">{}</text><line x1="{}" x2="{}" y1="14" y2="14" stroke="{}" stroke-width="2.5"{}/>"#,
                    num(x),
                    esc(&line.name),
                    num(x - 20.0),
                    num(x - 5.0),
                    esc(&line.color),
                    if line.dashed {
                        r#" stroke-dasharray="4 2""#
                    } else {
                        ""
                    }
                );
                x -= 34.0;
            }
            let _ = write!(s, r#"<g class="legend">{items}</g>"#);
        }
        s.push_str("</svg>");
        s
    }
}

/// Tick marks at nice numbers (1, 2 or 5 times a power of ten).
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// The step between ticks.
    pub step: f64,
    /// The nice range that contains the data: `lo <= data lo`, `hi >= data hi`.
    pub lo: f64,
    /// See `lo`.
    pub hi: f64,
    /// The ticks, from `lo` to `hi`.
    pub values: Vec<f64>,
}

/// About `target` ticks at nice numbers covering `[lo, hi]` (Heckbert's algorithm). Any input
/// gives finite ticks: non-finite or empty ranges are widened to a unit range.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let (lo, hi) = widen(lo, hi);
    let target = target.max(2);
    let step = nice_number((hi - lo) / (target - 1) as f64, true);
    let nlo = (lo / step).floor() * step;
    let nhi = (hi / step).ceil() * step;
    let count = ((nhi - nlo) / step).round() as usize;
    let values = (0..=count.min(100))
        .map(|i| {
            let v = nlo + i as f64 * step;
            // Snap to the step's precision so that 0.30000000000000004 prints as 0.3.
            if v.abs() < step * 1e-9 {
                0.0
            } else {
                v
            }
        })
        .collect();
    Ticks {
        step,
        lo: nlo,
        hi: nhi,
        values,
    }
}

/// The ticks of `values` that lie in `[lo, hi]`, up to a rounding tolerance of 1e-9 of the
/// range (so that a tick at the very end of the axis stays).
fn ticks_within(values: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let tol = (hi - lo).abs() * 1e-9;
    values
        .iter()
        .copied()
        .filter(|v| *v >= lo - tol && *v <= hi + tol)
        .collect()
}

/// A nice number near `x > 0`: 1, 2, 5 or 10 times a power of ten (rounded, or the ceiling).
fn nice_number(x: f64, round: bool) -> f64 {
    let x = if x.is_finite() && x > 0.0 { x } else { 1.0 };
    let e = x.log10().floor();
    let f = x / 10f64.powf(e);
    let nf = if round {
        if f < 1.5 {
            1.0
        } else if f < 3.0 {
            2.0
        } else if f < 7.0 {
            5.0
        } else {
            10.0
        }
    } else if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    nf * 10f64.powf(e)
}

/// A finite range with `lo < hi`: a point is widened around itself, garbage becomes `[0, 1]`.
fn widen(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    if hi - lo > 1e-12 * (lo.abs() + hi.abs()).max(1e-300) {
        (lo, hi)
    } else {
        let d = if lo.abs() > 0.0 { lo.abs() * 0.05 } else { 0.5 };
        (lo - d, hi + d)
    }
}

/// Reduces `points` to at most `max_points` points: samples are cut into buckets and each
/// bucket keeps its minimum and maximum (by y, in x order), so peaks survive. Gaps are kept:
/// a bucket with a missing or non-finite sample is never joined across it. Non-finite
/// samples come out as `None`; consecutive `None`s are merged.
pub fn decimate_line(points: &[Option<(f64, f64)>], max_points: usize) -> Vec<Option<(f64, f64)>> {
    let valid = |p: &Option<(f64, f64)>| p.filter(|(x, y)| x.is_finite() && y.is_finite());
    let mut out: Vec<Option<(f64, f64)>> = Vec::new();
    let push = |out: &mut Vec<Option<(f64, f64)>>, p: Option<(f64, f64)>| {
        if p.is_some() || out.last().is_some_and(|q| q.is_some()) {
            out.push(p);
        }
    };
    let max_points = max_points.max(2);
    if points.len() <= max_points {
        for p in points {
            push(&mut out, valid(p));
        }
        return out;
    }
    let bucket = points.len().div_ceil(max_points / 2);
    for chunk in points.chunks(bucket) {
        let mut lo: Option<(usize, (f64, f64))> = None;
        let mut hi: Option<(usize, (f64, f64))> = None;
        let mut runs = 0;
        let mut prev_valid = false;
        for (i, p) in chunk.iter().enumerate() {
            match valid(p) {
                Some(q) => {
                    if !prev_valid {
                        runs += 1;
                    }
                    prev_valid = true;
                    if lo.is_none_or(|(_, l)| q.1 < l.1) {
                        lo = Some((i, q));
                    }
                    if hi.is_none_or(|(_, h)| q.1 > h.1) {
                        hi = Some((i, q));
                    }
                }
                None => prev_valid = false,
            }
        }
        let (Some((il, l)), Some((ih, hv))) = (lo, hi) else {
            push(&mut out, None);
            continue;
        };
        let leading_gap = valid(&chunk[0]).is_none();
        let trailing_gap = valid(&chunk[chunk.len() - 1]).is_none();
        if runs > 1 || leading_gap {
            push(&mut out, None);
        }
        let (a, b) = if il <= ih { (l, hv) } else { (hv, l) };
        push(&mut out, Some(a));
        if il != ih {
            push(&mut out, Some(b));
        }
        if runs > 1 || trailing_gap {
            push(&mut out, None);
        }
    }
    out
}

/// SVG path data for the points (already finite), one subpath per run between gaps; a run of
/// a single point becomes a dot (a zero-length segment, drawn by the round line cap).
fn path_data(
    pts: &[Option<(f64, f64)>],
    sx: &dyn Fn(f64) -> f64,
    sy: &dyn Fn(f64) -> f64,
) -> String {
    let mut d = String::with_capacity(pts.len() * 10);
    let mut run = 0usize;
    for p in pts {
        match p {
            Some((x, y)) => {
                let (px, py) = (sx(*x), sy(*y));
                if !(px.is_finite() && py.is_finite()) {
                    continue;
                }
                d.push_str(if run == 0 { "M" } else { " " });
                d.push_str(&num(px));
                d.push(' ');
                d.push_str(&num(py));
                run += 1;
            }
            None => {
                if run == 1 {
                    d.push_str("h0");
                }
                run = 0;
            }
        }
    }
    if run == 1 {
        d.push_str("h0");
    }
    d
}

/// A pixel coordinate to one decimal, without a trailing `.0`, `-0` or NaN (non-finite → 0).
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "0".to_string();
    }
    let t = (v * 10.0).round() as i64;
    let (sign, a) = if t < 0 { ("-", -t) } else { ("", t) };
    if a % 10 == 0 {
        format!("{sign}{}", a / 10)
    } else {
        format!("{sign}{}.{}", a / 10, a % 10)
    }
}

/// A tick label with as many decimals as the step needs (never `-0`, never NaN).
pub fn fmt_tick(v: f64, step: f64) -> String {
    if !v.is_finite() {
        return "0".to_string();
    }
    let decimals = if step.is_finite() && step > 0.0 && step < 1.0 {
        (-step.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        0
    };
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// Escapes text for SVG/HTML content and attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_cover_the_range() {
        let t = nice_ticks(0.13, 9.7, 5);
        assert_eq!(t.step, 2.0);
        assert_eq!(t.values, vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        let t = nice_ticks(-0.0123, 0.0311, 5);
        assert_eq!(t.step, 0.01);
        assert!(t.lo <= -0.0123 && t.hi >= 0.0311);
        let labels: Vec<String> = t.values.iter().map(|v| fmt_tick(*v, t.step)).collect();
        assert_eq!(
            labels,
            ["-0.02", "-0.01", "0.00", "0.01", "0.02", "0.03", "0.04"]
        );
        // Degenerate and garbage input still gives finite ticks.
        for (a, b) in [
            (5.0, 5.0),
            (0.0, 0.0),
            (f64::NAN, 1.0),
            (3.0, 1.0),
            (1e-12, 1e-12),
        ] {
            let t = nice_ticks(a, b, 5);
            assert!(t.values.len() >= 2, "{a} {b}: {t:?}");
            assert!(t.values.iter().all(|v| v.is_finite()) && t.step > 0.0);
        }
    }

    /// The x positions and texts of the x tick labels (the centred texts of the ticks group).
    fn x_tick_labels(svg: &str) -> Vec<(f64, String)> {
        let ticks = svg.split("<g class=\"ticks\">").nth(1).unwrap();
        let ticks = &ticks[..ticks.find("</g>").unwrap()];
        ticks
            .split("<text ")
            .filter(|t| t.contains("text-anchor=\"middle\""))
            .map(|t| {
                let x = t.split("x=\"").nth(1).unwrap();
                let x: f64 = x[..x.find('"').unwrap()].parse().unwrap();
                let label = t.split('>').nth(1).unwrap();
                (x, label[..label.find('<').unwrap()].to_string())
            })
            .collect()
    }

    #[test]
    fn no_x_tick_beyond_the_ends_of_the_axis() {
        // Time from 0 to 1.94 s: the nice ticks run 0.0 .. 2.0 in steps of 0.5, and 2.0 lies
        // past the end of the data, so past the right edge of the plot.
        let mut p = Plot::new("t", "time (s)", "y");
        p.lines.push(Line::new(
            "a",
            "#000",
            (0..=194).map(|i| Some((i as f64 * 0.01, 1.0))).collect(),
        ));
        let labels = x_tick_labels(&p.render());
        let (left, right) = (54.0, 520.0 - 14.0);
        for (x, l) in &labels {
            assert!(*x >= left - 0.1 && *x <= right + 0.1, "tick {l} at x = {x}");
        }
        let names: Vec<&str> = labels.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(names, ["0.0", "0.5", "1.0", "1.5"]);
        // Data starting past a nice number: no tick before the left edge either, and a tick
        // at the very end of the range is kept.
        let mut p = Plot::new("t", "x", "y");
        p.lines.push(Line::new(
            "a",
            "#000",
            vec![Some((0.3, 0.0)), Some((2.0, 1.0))],
        ));
        let names: Vec<String> = x_tick_labels(&p.render())
            .into_iter()
            .map(|l| l.1)
            .collect();
        assert_eq!(names, ["0.5", "1.0", "1.5", "2.0"]);
    }

    #[test]
    fn tick_labels_and_numbers() {
        assert_eq!(fmt_tick(-0.0000001, 0.5), "0.0");
        assert_eq!(fmt_tick(250.0, 50.0), "250");
        assert_eq!(num(-0.04), "0");
        assert_eq!(num(12.0), "12");
        assert_eq!(num(-3.25), "-3.3");
        assert_eq!(num(f64::NAN), "0");
    }

    #[test]
    fn gaps_break_lines_and_single_points_are_dots() {
        let pts = vec![
            Some((0.0, 0.0)),
            Some((1.0, 1.0)),
            None,
            Some((2.0, 0.0)),
            Some((3.0, f64::NAN)),
            Some((4.0, 1.0)),
            Some((5.0, 0.5)),
        ];
        let mut p = Plot::new("t", "x", "y");
        p.lines.push(Line::new("a", "#000", pts));
        let svg = p.render();
        let d = svg.split("class=\"line\" d=\"").nth(1).unwrap();
        let d = &d[..d.find('"').unwrap()];
        assert_eq!(d.matches('M').count(), 3, "{d}");
        assert_eq!(d.matches("h0").count(), 1, "{d}");
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
    }

    #[test]
    fn decimation_keeps_peaks_budget_and_gaps() {
        let n = 100_000;
        let mut pts: Vec<Option<(f64, f64)>> = (0..n)
            .map(|i| Some((i as f64, (i as f64 * 0.01).sin())))
            .collect();
        pts[50_000] = Some((50_000.0, 9.0)); // a spike
        for p in &mut pts[70_000..70_100] {
            *p = None;
        }
        let out = decimate_line(&pts, 2000);
        assert!(out.iter().flatten().count() <= 2000);
        assert!(
            out.iter().flatten().any(|p| p.1 == 9.0),
            "the peak survives"
        );
        assert!(out.iter().any(|p| p.is_none()), "the gap survives");
        let before_gap = out.iter().flatten().filter(|p| p.0 < 70_000.0).count();
        let idx = out
            .iter()
            .position(|p| p.is_some_and(|q| q.0 >= 70_000.0))
            .unwrap();
        assert!(out[idx - 1].is_none(), "the line is broken at the gap");
        assert!(before_gap > 0);
        // x order is kept.
        let xs: Vec<f64> = out.iter().flatten().map(|p| p.0).collect();
        assert!(xs.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn empty_and_all_missing_plots_render() {
        let mut p = Plot::new("empty <&>", "x", "y");
        assert!(p.render().contains("nodata"));
        p.lines.push(Line::new("a", "#000", vec![None, None]));
        let svg = p.render();
        assert!(svg.contains("no data") && svg.contains("empty &lt;&amp;&gt;"));
        assert!(!svg.contains("NaN"));
        p.lines.push(Line::new("b", "#000", vec![Some((1.0, 1.0))]));
        let svg = p.render();
        assert!(svg.contains("h0") && !svg.contains("nodata"));
    }
}
