//! The conditioning stage of the pipeline: fill, then filter, every marker of a trial.

use super::butterworth::{filter_column, Butterworth, Cutoff, FilterRuns};
use super::error::ConditionError;
use super::fill::{fill_column, FillOutcome};
use super::gaps::{columns, gaps_of, present, write_columns, FrameRange, Gap, GapKind};
use linkfit_data::trial::Trial;
use rayon::prelude::*;

/// What [`condition`] does. The default does nothing (no filling, no filtering).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ConditionOptions {
    /// Fill interior gaps of at most this many frames by cubic spline (`--fill-gaps`);
    /// `None`: no filling.
    pub fill_gaps_max_frames: Option<usize>,
    /// Zero-lag Butterworth low-pass cut-off in Hz (`--lowpass`); `None`: no filtering.
    pub lowpass_hz: Option<f64>,
    /// Order of the designed Butterworth filter, one pass (default 4; applied forwards and
    /// backwards).
    pub order: usize,
    /// What the cut-off means: −3 dB per pass (default) or −3 dB after both passes.
    pub cutoff: Cutoff,
    /// Samples of odd reflection at each end of a run; `None`: SciPy's default
    /// ([`Butterworth::default_pad_len`], 15 for order 4).
    pub pad_len: Option<usize>,
    /// Take samples at exactly (0, 0, 0) as missing before anything else (default false).
    /// Some exporters (the Vicon walks of c3dio's sample_26, older OpenSim TRC files) write an
    /// occluded marker so, with a valid C3D residual; a measured marker is never exactly at the
    /// lab origin to the last bit, and fitting one there would be a wrong number, not a gap.
    pub zeros_as_missing: bool,
}

impl Default for ConditionOptions {
    fn default() -> Self {
        ConditionOptions {
            fill_gaps_max_frames: None,
            lowpass_hz: None,
            order: 4,
            cutoff: Cutoff::PerPass,
            pad_len: None,
            zeros_as_missing: false,
        }
    }
}

/// A gap of the input and what became of it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct GapStatus {
    /// First missing frame (0-based).
    pub start: usize,
    /// Number of missing frames.
    pub len: usize,
    /// Interior, or at the start or end of the trial.
    pub kind: GapKind,
    /// Filled, or why not.
    pub fill: FillOutcome,
}

/// What conditioning did to one marker. Frames are 0-based indices of the trial's frames.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct MarkerCondition {
    /// The marker's label.
    pub label: String,
    /// Its gaps in the input, each with what the filling did.
    pub gaps: Vec<GapStatus>,
    /// The frame ranges filled by the spline (these samples are estimates, not measurements).
    pub filled: Vec<FrameRange>,
    /// Frames still missing after filling.
    pub missing_frames: usize,
    /// Runs of valid samples (after filling) that were low-pass filtered.
    pub filtered_runs: Vec<FrameRange>,
    /// Runs too short to filter (at most the pad length), left unfiltered.
    pub unfiltered_runs: Vec<FrameRange>,
}

/// The low-pass filter that was applied.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FilterSummary {
    /// Designed order, one pass.
    pub order: usize,
    /// Cut-off asked for, Hz.
    pub cutoff_hz: f64,
    /// What the cut-off means.
    pub convention: Cutoff,
    /// Cut-off of the designed filter (−3 dB per pass), Hz.
    pub design_cutoff_hz: f64,
    /// Gain of the forward-backward filter at `cutoff_hz` (0.5 per pass convention, 0.707
    /// zero-lag convention).
    pub zero_lag_gain_at_cutoff: f64,
    /// Samples of odd reflection at each end of a run.
    pub pad_len: usize,
}

/// What [`condition`] did to a trial; serialises to JSON for the fit summary.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ConditionReport {
    /// The trial's source (file name), possibly empty.
    pub source: String,
    /// Frames in the trial.
    pub n_frames: usize,
    /// File frame number of frame 0 (add it to the 0-based frames here to get file frames).
    pub first_frame: u32,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// The options used.
    pub options: ConditionOptions,
    /// The filter applied, if any.
    pub filter: Option<FilterSummary>,
    /// Samples at exactly (0, 0, 0) taken as missing
    /// ([`ConditionOptions::zeros_as_missing`]); they count as gaps below.
    pub zero_samples: usize,
    /// Samples filled over all markers.
    pub filled_samples: usize,
    /// Samples still missing over all markers.
    pub missing_samples: usize,
    /// One entry per marker, in file order.
    pub markers: Vec<MarkerCondition>,
}

/// Conditions every marker of `trial` in place: first fills short gaps
/// ([`ConditionOptions::fill_gaps_max_frames`]), then low-pass filters each run of valid
/// samples ([`ConditionOptions::lowpass_hz`]).
///
/// Fill before filter: the filter then runs over the filled gaps instead of stopping at each,
/// so short occlusions add no edge transients and cost no data to the pad, and the noise that
/// the interpolating spline passes through at its knots is filtered with the rest. (Filtering
/// first would split every trajectory at every gap.) This is the order of Vicon Nexus's
/// standard pipelines (fill gaps, then filter trajectories).
///
/// The filter is designed before anything is changed, so an error (cut-off at or above
/// Nyquist, bad rate, bad order) leaves the trial untouched.
pub fn condition(
    trial: &mut Trial,
    opts: &ConditionOptions,
) -> Result<ConditionReport, ConditionError> {
    let filter = match opts.lowpass_hz {
        Some(hz) => Some(Butterworth::lowpass(
            opts.order,
            hz,
            trial.point_rate_hz,
            opts.cutoff,
        )?),
        None => None,
    };
    let pad_len = filter
        .as_ref()
        .map(|f| opts.pad_len.unwrap_or_else(|| f.default_pad_len()));
    let (per_marker, zero_samples) = if opts.fill_gaps_max_frames.is_none() && filter.is_none() {
        detect_gaps(trial, opts.zeros_as_missing)
    } else {
        fill_and_filter(trial, opts, filter.as_ref(), pad_len)
    };
    let report_markers: Vec<MarkerCondition> = per_marker
        .into_iter()
        .zip(trial.markers.labels())
        .map(
            |((gaps, filled, runs, missing_frames), label)| MarkerCondition {
                label: label.clone(),
                gaps,
                filled,
                missing_frames,
                filtered_runs: runs.filtered,
                unfiltered_runs: runs.too_short,
            },
        )
        .collect();
    Ok(ConditionReport {
        source: trial.source.clone(),
        n_frames: trial.markers.n_frames(),
        first_frame: trial.first_frame,
        rate_hz: trial.point_rate_hz,
        options: opts.clone(),
        zero_samples,
        filter: filter.map(|f| FilterSummary {
            order: f.order(),
            cutoff_hz: f.cutoff_hz(),
            convention: f.convention(),
            design_cutoff_hz: f.design_cutoff_hz(),
            zero_lag_gain_at_cutoff: f.zero_lag_gain(f.cutoff_hz()),
            pad_len: pad_len.unwrap_or(0),
        }),
        filled_samples: report_markers
            .iter()
            .flat_map(|m| &m.filled)
            .map(|r| r.len())
            .sum(),
        missing_samples: report_markers.iter().map(|m| m.missing_frames).sum(),
        markers: report_markers,
    })
}

/// One marker's part of the report: its gaps with what became of them, the ranges filled,
/// the runs filtered or not, and the frames still missing.
type MarkerOutcome = (Vec<GapStatus>, Vec<FrameRange>, FilterRuns, usize);

/// Gap detection alone (no filling, no filtering: what `linkfit fit` does by default), in one
/// pass over the frame-major samples: every marker's gaps and missing frames, and, with
/// `zeros_as_missing`, samples at exactly (0, 0, 0) made missing first. Returns the markers'
/// outcomes and the number of such samples. The same gaps as [`gaps_of`] per marker, without
/// copying the trajectories into columns.
fn detect_gaps(trial: &mut Trial, zeros_as_missing: bool) -> (Vec<MarkerOutcome>, usize) {
    let nm = trial.markers.n_markers();
    let n = trial.markers.n_frames();
    // Per marker: the first frame of the gap being scanned, the gaps, the missing frames.
    let mut open: Vec<Option<usize>> = vec![None; nm];
    let mut gaps: Vec<Vec<GapStatus>> = vec![Vec::new(); nm];
    let mut missing = vec![0usize; nm];
    let mut zeros: Vec<(usize, usize)> = Vec::new();
    let close = |start: usize, end: usize| GapStatus {
        start,
        len: end - start,
        kind: match (start == 0, end == n) {
            (true, true) => GapKind::Whole,
            (true, false) => GapKind::Start,
            (false, true) => GapKind::End,
            (false, false) => GapKind::Interior,
        },
        fill: FillOutcome::NotRequested,
    };
    if nm > 0 {
        for (f, frame) in trial.markers.raw_metres().chunks_exact(nm).enumerate() {
            for (m, p) in frame.iter().enumerate() {
                let mut present = present(p);
                if present && zeros_as_missing && *p == [0.0; 3] {
                    zeros.push((f, m));
                    present = false;
                }
                match (present, open[m]) {
                    (false, None) => open[m] = Some(f),
                    (true, Some(start)) => {
                        gaps[m].push(close(start, f));
                        open[m] = None;
                    }
                    _ => {}
                }
                missing[m] += usize::from(!present);
            }
        }
    }
    for (m, g) in gaps.iter_mut().enumerate() {
        if let Some(start) = open[m] {
            g.push(close(start, n));
        }
    }
    for &(f, m) in &zeros {
        trial.markers.set(f, m, None);
    }
    let outcomes = gaps
        .into_iter()
        .zip(missing)
        .map(|(g, miss)| (g, Vec::new(), FilterRuns::default(), miss))
        .collect();
    (outcomes, zeros.len())
}

/// Filling and filtering, marker by marker in parallel over contiguous columns.
fn fill_and_filter(
    trial: &mut Trial,
    opts: &ConditionOptions,
    filter: Option<&Butterworth>,
    pad_len: Option<usize>,
) -> (Vec<MarkerOutcome>, usize) {
    let mut cols = columns(&trial.markers);
    let mut zero_samples = 0;
    if opts.zeros_as_missing {
        for (m, col) in cols.iter_mut().enumerate() {
            for (f, p) in col.iter_mut().enumerate() {
                if *p == [0.0; 3] {
                    *p = [f64::NAN; 3];
                    trial.markers.set(f, m, None);
                    zero_samples += 1;
                }
            }
        }
    }
    let per_marker: Vec<(Vec<GapStatus>, Vec<FrameRange>, FilterRuns, usize)> = cols
        .par_iter_mut()
        .map(|col| {
            let (gaps, filled) = match opts.fill_gaps_max_frames {
                Some(max) => {
                    let fills = fill_column(col, max);
                    let filled = fills
                        .iter()
                        .filter(|(_, o)| *o == FillOutcome::Filled)
                        .map(|(g, _)| FrameRange {
                            start: g.start,
                            end: g.end(),
                        })
                        .collect();
                    (
                        fills.into_iter().map(|(g, o)| status(g, o)).collect(),
                        filled,
                    )
                }
                None => (
                    gaps_of(col.len(), |f| present(&col[f]))
                        .into_iter()
                        .map(|g| status(g, FillOutcome::NotRequested))
                        .collect(),
                    Vec::new(),
                ),
            };
            let runs = match filter {
                Some(f) => filter_column(col, f, pad_len),
                None => FilterRuns::default(),
            };
            let missing = col.iter().filter(|p| !present(p)).count();
            (gaps, filled, runs, missing)
        })
        .collect();
    if filter.is_some() {
        write_columns(&mut trial.markers, &cols);
    } else {
        // Only the filled samples changed.
        for (m, (col, (_, filled, _, _))) in cols.iter().zip(&per_marker).enumerate() {
            for f in filled.iter().flat_map(|r| r.start..r.end) {
                trial
                    .markers
                    .set(f, m, Some(nalgebra::Vector3::from(col[f])));
            }
        }
    }
    drop(cols);
    (per_marker, zero_samples)
}

fn status(g: Gap, fill: FillOutcome) -> GapStatus {
    GapStatus {
        start: g.start,
        len: g.len,
        kind: g.kind,
        fill,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::condition::gaps::gaps;
    use linkfit_data::trial::Markers;
    use nalgebra::Vector3;

    /// A trial with gaps of every kind, samples at (0, 0, 0), a marker never present.
    fn gappy(n_frames: usize) -> Trial {
        let labels = (0..5).map(|i| format!("M{i}")).collect();
        let mut m = Markers::new(labels, n_frames).unwrap();
        let mut state = 7u64;
        for f in 0..n_frames {
            for k in 0..4 {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = (state >> 33) % 100;
                let p = match r {
                    0..=7 => None,
                    8..=9 => Some(Vector3::zeros()),
                    _ => Some(Vector3::new(f as f64, k as f64, 1.0)),
                };
                // Marker 3 starts late and ends early.
                let p = if k == 3 && (f < 5 || f + 5 >= n_frames) {
                    None
                } else {
                    p
                };
                m.set(f, k, p);
            }
        }
        Trial::from_markers(m, 100.0)
    }

    #[test]
    fn gap_detection_alone_finds_what_the_column_scan_finds() {
        for zeros_as_missing in [false, true] {
            let mut t = gappy(1000);
            let zeros = t
                .markers
                .raw_metres()
                .iter()
                .filter(|p| **p == [0.0; 3])
                .count();
            assert!(zeros > 0);
            let opts = ConditionOptions {
                zeros_as_missing,
                ..ConditionOptions::default()
            };
            let r = condition(&mut t, &opts).unwrap();
            assert_eq!(r.zero_samples, if zeros_as_missing { zeros } else { 0 });
            // After conditioning, the trial's own gaps (independent scan per marker).
            for (k, mc) in r.markers.iter().enumerate() {
                let want: Vec<(usize, usize, GapKind)> = gaps(&t.markers, k)
                    .iter()
                    .map(|g| (g.start, g.len, g.kind))
                    .collect();
                let got: Vec<(usize, usize, GapKind)> =
                    mc.gaps.iter().map(|g| (g.start, g.len, g.kind)).collect();
                assert_eq!(got, want, "marker {k}");
                assert_eq!(mc.missing_frames, 1000 - t.markers.valid_frames(k));
                assert!(mc.gaps.iter().all(|g| g.fill == FillOutcome::NotRequested));
            }
            assert_eq!(r.markers[4].gaps.len(), 1);
            assert_eq!(r.markers[4].gaps[0].kind, GapKind::Whole);
            assert_eq!(r.markers[3].gaps[0].kind, GapKind::Start);
            assert_eq!(r.markers[3].gaps.last().unwrap().kind, GapKind::End);
            // The same as the filling path with nothing short enough to fill.
            let mut u = gappy(1000);
            let fill = ConditionOptions {
                fill_gaps_max_frames: Some(0),
                ..opts.clone()
            };
            let rf = condition(&mut u, &fill).unwrap();
            assert_eq!(rf.zero_samples, r.zero_samples);
            assert_eq!(u.markers, t.markers);
            for (a, b) in r.markers.iter().zip(&rf.markers) {
                let span = |m: &MarkerCondition| {
                    m.gaps
                        .iter()
                        .map(|g| (g.start, g.len, g.kind))
                        .collect::<Vec<_>>()
                };
                assert_eq!(span(a), span(b));
                assert_eq!(a.missing_frames, b.missing_frames);
            }
        }
    }
}
