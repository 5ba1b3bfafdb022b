//! The short human summary of a fit that `linkfit fit` prints.

use std::fmt::Write;

use linkfit_core::estimate::{ErrorStats, Fit, Warning};

/// The summary: joints (residual RMS in mm, condition, frames used), segment lengths,
/// v-marker errors per marker and per segment (mean ± SD and mean ± variance in cm, as the
/// paper prints them), missing frames and warnings.
pub fn summary_text(fit: &Fit) -> String {
    summary_text_noting(fit, &|_| None)
}

/// [`summary_text`] with `note(w)`, when it gives one, added in parentheses after warning `w`
/// (the command line adds which flag to use).
pub fn summary_text_noting(fit: &Fit, note: &dyn Fn(&Warning) -> Option<String>) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: model {}, {} frames at {} Hz",
        if fit.source.is_empty() {
            "trial"
        } else {
            &fit.source
        },
        fit.model,
        fit.n_frames,
        fit.point_rate_hz
    );
    let methods: Vec<String> = fit
        .segments
        .iter()
        .map(|g| format!("{} {}", g.name, g.method.as_str()))
        .collect();
    let _ = writeln!(s, "tentative frames: {}", methods.join(", "));
    if fit.joints.is_empty() {
        let _ = writeln!(
            s,
            "\nno joints: the model has one segment, so Step 2 estimates nothing and no length is defined"
        );
    } else {
        let _ = writeln!(s, "\njoint    residual RMS   condition   frames used");
    }
    for j in &fit.joints {
        let sol = &j.solution;
        let cond = sol
            .condition
            .map_or("inf".to_string(), |c| format!("{c:.1}"));
        let _ = writeln!(
            s,
            "{:<8} {:>9.2} mm   {:>9}   {:>6}{}",
            j.name,
            sol.residual_rms_m * 1e3,
            cond,
            sol.frames_used,
            if sol.undetermined.is_some() {
                "   (undetermined direction fixed, see warnings)"
            } else {
                ""
            }
        );
    }
    if !fit.joints.is_empty() {
        let _ = writeln!(s, "\nsegment  length");
    }
    for g in fit.segments.iter().filter(|_| !fit.joints.is_empty()) {
        match g.length_m {
            Some(l) => {
                let _ = writeln!(s, "{:<8} {:.1} cm", g.name, l * 100.0);
            }
            None => {
                let _ = writeln!(s, "{:<8} - (no distal joint)", g.name);
            }
        }
    }
    if !fit.vmarkers.is_empty() {
        let _ = writeln!(
            s,
            "\nv-marker error (cm)  mean ± SD       mean ± variance   max"
        );
        let row = |s: &mut String, label: &str, segment: &str, st: &ErrorStats| {
            if st.frames == 0 {
                let _ = writeln!(
                    s,
                    "{label:<8} {segment:<10} no frame (no link pose where the marker is seen)"
                );
            } else {
                let _ = writeln!(
                    s,
                    "{:<8} {:<10} {:.3} ± {:.3}   {:.3} ± {:.3}     {:.3}",
                    label,
                    segment,
                    st.mean_m * 100.0,
                    st.sd_m * 100.0,
                    st.mean_m * 100.0,
                    st.variance_m2 * 1e4,
                    st.max_m * 100.0
                );
            }
        };
        for v in &fit.vmarkers {
            row(&mut s, &v.label, &fit.segments[v.segment].name, &v.stats);
        }
        for (g, st) in fit.segments.iter().zip(&fit.segment_vmarker_stats) {
            row(&mut s, "all", &g.name, st);
        }
    }
    if !fit.warnings.is_empty() {
        let _ = writeln!(s, "\nwarnings:");
        for w in &fit.warnings {
            match note(w) {
                Some(n) => writeln!(s, "  - {w} ({n})"),
                None => writeln!(s, "  - {w}"),
            }
            .ok();
        }
    }
    s
}

/// The clinical angles of `kin` at a glance: per joint of known kind, each angle's minimum,
/// maximum and range over the frames where it exists (degrees, the signs of `angles.csv`).
/// Empty when no joint has a clinical kind.
pub fn clinical_text(kin: &linkfit_core::estimate::Kinematics) -> String {
    let mut s = String::new();
    for j in &kin.joints {
        let columns = j.clinical_columns();
        if columns.len() != 3 {
            continue;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for t in 0..j.euler.len() {
            if let Some(c) = j.clinical(t, kin.sequence) {
                for k in 0..3 {
                    let d = c[k].to_degrees();
                    lo[k] = lo[k].min(d);
                    hi[k] = hi[k].max(d);
                }
            }
        }
        if s.is_empty() {
            let _ = writeln!(
                s,
                "\nclinical angles (deg)              min      max    range"
            );
        }
        for k in 0..3 {
            if lo[k].is_finite() {
                let _ = writeln!(
                    s,
                    "{:<30} {:>8.1} {:>8.1} {:>8.1}",
                    columns[k],
                    lo[k],
                    hi[k],
                    hi[k] - lo[k]
                );
            } else {
                let _ = writeln!(s, "{:<30} no frame", columns[k]);
            }
        }
    }
    s
}
