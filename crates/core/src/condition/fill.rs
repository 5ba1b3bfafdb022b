//! Gap filling by cubic-spline interpolation.
//!
//! Each interior gap of at most `max_frames` frames is filled with the values of a
//! **not-a-knot cubic spline** through the valid samples around it; every other gap (longer, at
//! the start or end of the trial, or with too little data around it) is left missing. Nothing
//! is ever extrapolated, and nothing is filled beyond `max_frames`.
//!
//! Choices, and why:
//! - *Not-a-knot* rather than natural end conditions: it reproduces any cubic exactly (a natural
//!   spline forces a zero second derivative at its ends, which is wrong for a moving marker),
//!   it is the default of MATLAB's `spline` and SciPy's `CubicSpline`, and with the minimum
//!   context (two samples either side) it is the single cubic through four points, which is
//!   Qualisys QTM's "polynomial" gap fill.
//! - *Context*: the valid samples within `len / 2 + 5` frames before and after a gap of `len`
//!   frames, as Vicon Nexus's Woltring pipeline fill searches (`gap / 2 + 5` frames each side).
//!   A cubic spline's dependence on a knot decays by a factor of about 0.27 per knot, so knots
//!   farther away would not change the fill, but would tie it to distant data. At least two
//!   valid samples are needed on each side; otherwise the gap stays missing
//!   ([`FillOutcome::TooLittleContext`]). Only samples present before filling are used, so
//!   the fill of one gap never depends on the fill of another, nor on the order of filling.
//! - Knots are the frame indices of the valid samples (they need not be consecutive: a short
//!   gap nearby just makes the knots uneven).

use super::gaps::{columns, gaps_of, present, Gap, GapKind};
use linkfit_data::trial::Markers;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Minimum number of valid samples needed on each side of a gap.
pub const MIN_CONTEXT_SAMPLES: usize = 2;

/// What became of a gap.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FillOutcome {
    /// Every frame of the gap was filled from the spline.
    Filled,
    /// Longer than the maximum fillable length: left missing.
    TooLong,
    /// At the start or end of the trial (or the marker is never present): left missing, as
    /// filling it would be extrapolation.
    AtTrialEdge,
    /// Fewer than [`MIN_CONTEXT_SAMPLES`] valid samples on one side within the context window:
    /// left missing.
    TooLittleContext,
    /// Gap filling was not asked for.
    NotRequested,
}

/// One gap of one marker and what the filling did with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct GapFill {
    /// Index of the marker.
    pub marker: usize,
    /// The gap, as it was before filling.
    pub gap: Gap,
    /// Whether it was filled, and if not why.
    pub outcome: FillOutcome,
}

/// Every `(marker, frame)` that a fill set, from the list [`fill_gaps`] returned.
pub fn filled_samples(fills: &[GapFill]) -> impl Iterator<Item = (usize, usize)> + '_ {
    fills
        .iter()
        .filter(|g| g.outcome == FillOutcome::Filled)
        .flat_map(|g| (g.gap.start..g.gap.end()).map(move |f| (g.marker, f)))
}

/// Fills the interior gaps of at most `max_frames` frames of every marker (see the module
/// documentation). Returns one entry per gap of every marker, in marker then frame order.
/// `max_frames = 0` fills nothing.
pub fn fill_gaps(markers: &mut Markers, max_frames: usize) -> Vec<GapFill> {
    let mut cols = columns(markers);
    let per_marker: Vec<Vec<(Gap, FillOutcome)>> = cols
        .par_iter_mut()
        .map(|col| fill_column(col, max_frames))
        .collect();
    write_filled(markers, &cols, &per_marker);
    per_marker
        .into_iter()
        .enumerate()
        .flat_map(|(marker, v)| {
            v.into_iter().map(move |(gap, outcome)| GapFill {
                marker,
                gap,
                outcome,
            })
        })
        .collect()
}

/// Fills the gaps of one marker, as [`fill_gaps`] does. `marker` out of range does nothing.
pub fn fill_marker_gaps(markers: &mut Markers, marker: usize, max_frames: usize) -> Vec<GapFill> {
    if marker >= markers.n_markers() {
        return Vec::new();
    }
    let mut col: Vec<[f64; 3]> = markers
        .trajectory(marker)
        .map(|p| p.map_or([f64::NAN; 3], |v| [v.x, v.y, v.z]))
        .collect();
    let fills = fill_column(&mut col, max_frames);
    for (gap, outcome) in &fills {
        if *outcome == FillOutcome::Filled {
            for (f, p) in col.iter().enumerate().take(gap.end()).skip(gap.start) {
                markers.set(f, marker, Some(Vector3::from(*p)));
            }
        }
    }
    fills
        .into_iter()
        .map(|(gap, outcome)| GapFill {
            marker,
            gap,
            outcome,
        })
        .collect()
}

/// Writes the filled samples of `cols` into `markers`.
fn write_filled(markers: &mut Markers, cols: &[Vec<[f64; 3]>], fills: &[Vec<(Gap, FillOutcome)>]) {
    for (m, (col, fills)) in cols.iter().zip(fills).enumerate() {
        for (gap, outcome) in fills {
            if *outcome == FillOutcome::Filled {
                for (f, p) in col.iter().enumerate().take(gap.end()).skip(gap.start) {
                    markers.set(f, m, Some(Vector3::from(*p)));
                }
            }
        }
    }
}

/// Fills the gaps of one column (NaN = missing) in place; one entry per gap.
pub(crate) fn fill_column(col: &mut [[f64; 3]], max_frames: usize) -> Vec<(Gap, FillOutcome)> {
    let n = col.len();
    let gaps = gaps_of(n, |f| present(&col[f]));
    let mut out = Vec::with_capacity(gaps.len());
    let mut knots_x = Vec::new();
    let mut knots_y = Vec::new();
    // Fills are written after every gap is done, so knots are only original samples.
    let mut pending: Vec<(usize, Vec<[f64; 3]>)> = Vec::new();
    for gap in gaps {
        let outcome = if gap.kind != GapKind::Interior {
            FillOutcome::AtTrialEdge
        } else if gap.len > max_frames {
            FillOutcome::TooLong
        } else {
            let window = gap.len / 2 + 5;
            let lo = gap.start.saturating_sub(window);
            let hi = (gap.end() + window).min(n);
            knots_x.clear();
            knots_y.clear();
            let mut add = |range: std::ops::Range<usize>| {
                let mut count = 0;
                for (f, p) in col.iter().enumerate().take(range.end).skip(range.start) {
                    if present(p) {
                        knots_x.push(f as f64);
                        knots_y.push(*p);
                        count += 1;
                    }
                }
                count
            };
            let before = add(lo..gap.start);
            let after = add(gap.end()..hi);
            if before < MIN_CONTEXT_SAMPLES || after < MIN_CONTEXT_SAMPLES {
                FillOutcome::TooLittleContext
            } else {
                match CubicSpline::not_a_knot(&knots_x, &knots_y) {
                    Some(spline) => {
                        let values: Vec<[f64; 3]> = (gap.start..gap.end())
                            .map(|f| spline.eval_in(before - 1, f as f64))
                            .collect();
                        if values.iter().flatten().all(|v| v.is_finite()) {
                            pending.push((gap.start, values));
                            FillOutcome::Filled
                        } else {
                            FillOutcome::TooLittleContext
                        }
                    }
                    None => FillOutcome::TooLittleContext,
                }
            }
        };
        out.push((gap, outcome));
    }
    for (start, values) in pending {
        col[start..start + values.len()].copy_from_slice(&values);
    }
    out
}

/// An interpolating cubic spline of 3-vectors over increasing knots.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<[f64; 3]>,
    /// Second derivatives at the knots.
    m: Vec<[f64; 3]>,
}

impl CubicSpline {
    /// The not-a-knot spline through `(x[i], y[i])` (third derivative continuous at the second
    /// and the second-to-last knot). Needs at least 4 strictly increasing finite knots and as
    /// many values; returns `None` otherwise.
    pub fn not_a_knot(x: &[f64], y: &[[f64; 3]]) -> Option<CubicSpline> {
        let n = x.len();
        if n < 4 || y.len() != n || x.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        if h.iter().any(|&d| d.is_nan() || d <= 0.0) {
            return None;
        }
        // Unknowns M_1 ..= M_{n-2} (m of them); M_0 and M_{n-1} follow from not-a-knot.
        let m = n - 2;
        let mut sub = vec![0.0; m];
        let mut diag = vec![0.0; m];
        let mut sup = vec![0.0; m];
        let mut rhs = vec![[0.0; 3]; m];
        for r in 0..m {
            let i = r + 1;
            sub[r] = h[i - 1];
            diag[r] = 2.0 * (h[i - 1] + h[i]);
            sup[r] = h[i];
            for c in 0..3 {
                rhs[r][c] =
                    6.0 * ((y[i + 1][c] - y[i][c]) / h[i] - (y[i][c] - y[i - 1][c]) / h[i - 1]);
            }
        }
        // Left: M_0 = ((h0 + h1) M_1 - h0 M_2) / h1, substituted into row 1.
        let (h0, h1) = (h[0], h[1]);
        diag[0] += h0 * (h0 + h1) / h1;
        sup[0] -= h0 * h0 / h1;
        sub[0] = 0.0;
        // Right: M_{n-1} = ((hb + ha) M_{n-2} - hb M_{n-3}) / ha, into row n-2.
        let (ha, hb) = (h[n - 3], h[n - 2]);
        diag[m - 1] += hb * (ha + hb) / ha;
        sub[m - 1] -= hb * hb / ha;
        sup[m - 1] = 0.0;
        // Thomas algorithm (the system is strictly diagonally dominant).
        for r in 1..m {
            let w = sub[r] / diag[r - 1];
            diag[r] -= w * sup[r - 1];
            let prev = rhs[r - 1];
            for c in 0..3 {
                rhs[r][c] -= w * prev[c];
            }
        }
        let mut sol = vec![[0.0; 3]; m];
        for r in (0..m).rev() {
            for c in 0..3 {
                let next = if r + 1 < m { sol[r + 1][c] } else { 0.0 };
                sol[r][c] = (rhs[r][c] - sup[r] * next) / diag[r];
            }
        }
        let mut mm = Vec::with_capacity(n);
        let first: [f64; 3] =
            std::array::from_fn(|c| ((h0 + h1) * sol[0][c] - h0 * sol[1][c]) / h1);
        mm.push(first);
        mm.extend_from_slice(&sol);
        let last: [f64; 3] =
            std::array::from_fn(|c| ((ha + hb) * sol[m - 1][c] - hb * sol[m - 2][c]) / ha);
        mm.push(last);
        Some(CubicSpline {
            x: x.to_vec(),
            y: y.to_vec(),
            m: mm,
        })
    }

    /// The spline's value at `t`, evaluated on the polynomial piece of interval `k`
    /// (`x[k] ..= x[k + 1]`; `k` is clamped to the valid pieces).
    fn eval_in(&self, k: usize, t: f64) -> [f64; 3] {
        let k = k.min(self.x.len() - 2);
        let (x0, x1) = (self.x[k], self.x[k + 1]);
        let h = x1 - x0;
        let (a, b) = (x1 - t, t - x0);
        std::array::from_fn(|c| {
            let (m0, m1) = (self.m[k][c], self.m[k + 1][c]);
            let (y0, y1) = (self.y[k][c], self.y[k + 1][c]);
            (m0 * a * a * a + m1 * b * b * b) / (6.0 * h)
                + (y0 / h - m0 * h / 6.0) * a
                + (y1 / h - m1 * h / 6.0) * b
        })
    }

    /// The spline's value at `t` (the piece containing `t`; the end pieces beyond the knots).
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let k = self.x.partition_point(|&v| v <= t).saturating_sub(1);
        self.eval_in(k, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn not_a_knot_reproduces_a_cubic_on_uneven_knots() {
        let f = |t: f64| 0.3 - 0.2 * t + 0.05 * t * t - 0.004 * t * t * t;
        let x = [0.0, 1.0, 3.0, 4.0, 9.0, 10.5];
        let y: Vec<[f64; 3]> = x.iter().map(|&t| [f(t), 2.0 * f(t), -f(t)]).collect();
        let s = CubicSpline::not_a_knot(&x, &y).unwrap();
        for i in 0..=105 {
            let t = i as f64 * 0.1;
            let v = s.eval(t);
            assert!((v[0] - f(t)).abs() < 1e-12, "t={t}: {} vs {}", v[0], f(t));
            assert!((v[1] - 2.0 * f(t)).abs() < 1e-12);
            assert!((v[2] + f(t)).abs() < 1e-12);
        }
    }

    #[test]
    fn spline_rejects_bad_knots() {
        let y = [[0.0; 3]; 4];
        assert!(CubicSpline::not_a_knot(&[0.0, 1.0, 2.0], &y[..3]).is_none());
        assert!(CubicSpline::not_a_knot(&[0.0, 1.0, 1.0, 2.0], &y).is_none());
        assert!(CubicSpline::not_a_knot(&[0.0, 1.0, f64::NAN, 2.0], &y).is_none());
        assert!(CubicSpline::not_a_knot(&[0.0, 1.0, 2.0, 3.0], &y[..3]).is_none());
    }
}
