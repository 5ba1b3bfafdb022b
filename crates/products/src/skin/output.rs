//! The skin-motion analysis as files' contents: the CSV time series, the JSON summary, and the
//! tables printed on stdout. Writing them to disk is the caller's (atomically, through
//! [`linkfit_io::atomic::write_atomic`]).
//!
//! # `skin.csv`
//!
//! One row per frame of the trial: `frame` (numbered as the trial's file numbers its frames),
//! `time_s`, then for every marker × axis
//! (marker-major, axes x, y, z) the three angle differences in degrees, in columns named
//! `{marker}_{axis}_{phi|theta|psi}_deg`. A missing value is an empty field. Numbers are
//! written in Rust's shortest round-trip form, so the maxima of the columns are exactly the
//! `max_abs_deg` of the JSON grid.
//!
//! # `skin.json`
//!
//! `segment`, `frame`, `method`, `local_frame`, `amplitude_m`, `frequency_hz`, `fd_step_m`,
//! `markers`, `posture_missing_frames`, `near_singular_frames`, and `grid`: one entry per
//! marker × axis, `{marker, axis, max_abs_deg: {phi, theta, psi}, deg_per_cm: {phi, theta, psi},
//! linearisation_gap_deg: {phi, theta, psi}, displaced_undefined}`; then `ranking`: the
//! [`SegmentRanking`]s.

use std::fmt::Write as _;
use std::io::{self, Write};

use linkfit_core::skin::ranking::SegmentRanking;
use linkfit_core::skin::sensitivity::{Angles, SkinAnalysis};

/// Writes the CSV time series of `a` (see the module documentation).
pub fn write_csv<W: Write>(w: &mut W, a: &SkinAnalysis) -> io::Result<()> {
    write!(w, "frame,time_s")?;
    for c in &a.cells {
        for name in Angles::NAMES {
            write!(w, ",{}_{}_{}_deg", c.marker, c.axis.as_str(), name)?;
        }
    }
    writeln!(w)?;
    for (t, time) in a.time_s.iter().enumerate() {
        write!(w, "{},{time}", u64::from(a.first_frame) + t as u64)?;
        for c in &a.cells {
            match c.errors_deg.get(t).copied().flatten() {
                Some(e) => write!(w, ",{},{},{}", e[0], e[1], e[2])?,
                None => write!(w, ",,,")?,
            }
        }
        writeln!(w)?;
    }
    Ok(())
}

/// The JSON summary of `a` with the rankings `ranking` (see the module documentation).
pub fn summary_json(a: &SkinAnalysis, ranking: &[SegmentRanking]) -> serde_json::Value {
    let grid: Vec<serde_json::Value> = a
        .cells
        .iter()
        .map(|c| {
            serde_json::json!({
                "marker": c.marker,
                "axis": c.axis,
                "max_abs_deg": c.max_abs_deg,
                "deg_per_cm": c.deg_per_cm,
                "linearisation_gap_deg": c.linearisation_gap_deg,
                "displaced_undefined": c.displaced_undefined,
            })
        })
        .collect();
    serde_json::json!({
        "segment": a.segment,
        "frame": a.frame,
        "method": a.method,
        "local_frame": a.local_frame,
        "amplitude_m": a.amplitude_m,
        "frequency_hz": a.frequency_hz,
        "fd_step_m": a.fd_step_m,
        "markers": a.markers,
        "posture_missing_frames": a.posture_missing,
        "near_singular_frames": a.near_singular_frames,
        "grid": grid,
        "ranking": ranking,
    })
}

/// The 3 × 3 table of `a` as text: one row per marker × axis, the maxima of
/// `(phi_e, theta_e, psi_e)` (degrees) and the linearised sensitivity (degrees per cm).
pub fn grid_table(a: &SkinAnalysis) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({}, {} frame): slip {:.1} mm at {:.3} Hz",
        a.segment,
        a.frame,
        a.local_frame.as_str(),
        a.amplitude_m * 1e3,
        a.frequency_hz
    );
    let _ = writeln!(
        s,
        "{:<8} {:>4}  {:>8} {:>8} {:>8}   {:>8} {:>8} {:>8}",
        "marker", "axis", "phi°", "theta°", "psi°", "phi°/cm", "theta°/cm", "psi°/cm"
    );
    for c in &a.cells {
        let m = c.max_abs_deg;
        let d = c.deg_per_cm;
        let _ = writeln!(
            s,
            "{:<8} {:>4}  {:>8.3} {:>8.3} {:>8.3}   {:>8.3} {:>8.3} {:>8.3}",
            c.marker,
            c.axis.as_str(),
            m.phi,
            m.theta,
            m.psi,
            d.phi,
            d.theta,
            d.psi
        );
    }
    s
}

/// The placement rankings as text: per segment, its candidates least sensitive first, with the
/// worst case (°/cm, where) and the RMS, then the excluded candidates.
pub fn ranking_table(rankings: &[SegmentRanking]) -> String {
    let mut s = String::new();
    for r in rankings {
        let _ = writeln!(
            s,
            "{} ({} frame of {}): rotation per cm of slip, worst case and RMS over markers × slip directions × rotation axes, °/cm",
            r.segment,
            r.local_frame.as_str(),
            r.reference_frame
        );
        let _ = writeln!(
            s,
            "  {:>2}  {:<48} {:>7}  {:<24} {:>7}",
            "#", "frame", "worst", "at", "RMS"
        );
        for (i, c) in r.candidates.iter().enumerate() {
            let at = format!(
                "{} along {}, about {}",
                c.worst_marker,
                c.worst_axis.as_str(),
                c.worst_about.as_str()
            );
            let tag = if c.model_frame { " (model)" } else { "" };
            let _ = writeln!(
                s,
                "  {:>2}  {:<48} {:>7.3}  {:<24} {:>7.3}{}",
                i + 1,
                format!("{}{}", c.frame, tag),
                c.worst_deg_per_cm,
                at,
                c.rms_deg_per_cm,
                c.note
                    .as_ref()
                    .map_or(String::new(), |n| format!("  [{n}]"))
            );
        }
        for e in &r.excluded {
            let _ = writeln!(s, "   -  {:<48} excluded: {}", e.frame, e.reason);
        }
    }
    s
}

/// The analysis as the HTML report's skin grid ([`crate::report::SkinGrid`]), so that
/// `report.html` can show the same Fig. 4.
pub fn report_grid(a: &SkinAnalysis) -> crate::report::SkinGrid {
    crate::report::SkinGrid {
        segment: a.segment.clone(),
        amplitude_m: a.amplitude_m,
        frequency_hz: a.frequency_hz,
        time_s: a.time_s.clone(),
        cells: a
            .cells
            .iter()
            .map(|c| crate::report::SkinCell {
                marker: c.marker.clone(),
                axis: c.axis.as_str().to_string(),
                errors_deg: c.errors_deg.clone(),
                max_abs_deg: c.max_abs_deg.to_array(),
            })
            .collect(),
    }
}
