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
            let runs = match &filter {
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

fn status(g: Gap, fill: FillOutcome) -> GapStatus {
    GapStatus {
        start: g.start,
        len: g.len,
        kind: g.kind,
        fill,
    }
}
