//! Joint moments as OpenSim's inverse dynamics writes them: `inverse_dynamics.sto`, the layout
//! of OpenSim's `InverseDynamicsTool` output (a Storage file: `Inverse Dynamics Generalized
//! Forces`, `version=1`, `nRows`, `nColumns`, `inDegrees=no`, `endheader`, tab-separated columns,
//! N·m), so that tools reading OpenSim's results read linkfit's.
//!
//! Columns: `time` (s, `frame / rate` from the trial's first frame), then per joint of known
//! kind three generalised moments named as OpenSim's gait models name their coordinates, with
//! `_r`/`_l` for the side: `hip_flexion_r_moment`, `hip_adduction_r_moment`,
//! `hip_rotation_r_moment`; `knee_angle_r_moment`, `knee_adduction_r_moment`,
//! `knee_rotation_r_moment`; `ankle_angle_r_moment`, `ankle_inversion_r_moment`,
//! `ankle_rotation_r_moment`. Each is linkfit's clinical moment (the joint coordinate system
//! projection, positive in the direction that increases the angle) with OpenSim's sign:
//! OpenSim's `knee_angle` grows in extension, so `knee_angle_r_moment` is minus linkfit's
//! `knee_flexion_moment` (a knee extensor moment is positive there); the others keep linkfit's
//! sign (`hip_rotation` internal, `ankle_angle` dorsiflexion). Missing values are `NaN`, as
//! OpenSim writes them.

use std::io::Write;
use std::path::Path;

use linkfit_core::dynamics::Dynamics;
use linkfit_core::estimate::Fit;
use linkfit_data::model::{JointKind, Side};
use linkfit_io::Error;

/// The first line of the file, as OpenSim writes it.
pub const STORAGE_NAME: &str = "Inverse Dynamics Generalized Forces";

/// OpenSim's column names of a joint's three moments, and each one's sign against linkfit's
/// clinical moment.
pub fn opensim_columns(kind: JointKind, side: Side) -> [(String, f64); 3] {
    let s = match side {
        Side::Right => "r",
        Side::Left => "l",
    };
    let names = match kind {
        JointKind::Hip => ["hip_flexion", "hip_adduction", "hip_rotation"],
        JointKind::Knee => ["knee_angle", "knee_adduction", "knee_rotation"],
        JointKind::Ankle => ["ankle_angle", "ankle_inversion", "ankle_rotation"],
    };
    let first = if kind == JointKind::Knee { -1.0 } else { 1.0 };
    [
        (format!("{}_{s}_moment", names[0]), first),
        (format!("{}_{s}_moment", names[1]), 1.0),
        (format!("{}_{s}_moment", names[2]), 1.0),
    ]
}

/// Writes the Storage text to `w`.
pub fn write_to(w: &mut impl Write, fit: &Fit, d: &Dynamics) -> std::io::Result<()> {
    let cols: Vec<(usize, usize, String, f64)> = d
        .joints
        .iter()
        .enumerate()
        .filter_map(|(j, jd)| jd.kind.map(|k| (j, k, jd.side)))
        .flat_map(|(j, k, side)| {
            opensim_columns(k, side)
                .into_iter()
                .enumerate()
                .map(move |(c, (name, sign))| (j, c, name, sign))
        })
        .collect();
    writeln!(w, "{STORAGE_NAME}")?;
    writeln!(w, "version=1")?;
    writeln!(w, "nRows={}", fit.n_frames)?;
    writeln!(w, "nColumns={}", cols.len() + 1)?;
    writeln!(w, "inDegrees=no")?;
    writeln!(
        w,
        "Written by linkfit {}: net joint moments (N.m) of {} by inverse dynamics, OpenSim's coordinate signs.",
        env!("CARGO_PKG_VERSION"),
        fit.source.replace(['\n', '='], " ")
    )?;
    writeln!(w, "endheader")?;
    let mut head = String::from("time");
    for (_, _, name, _) in &cols {
        head.push('\t');
        head.push_str(name);
    }
    writeln!(w, "{head}")?;
    let mut line = String::new();
    for t in 0..fit.n_frames {
        line.clear();
        line.push_str(&format!("{:.9}", fit.time_s(t)));
        for (j, c, _, sign) in &cols {
            match d.joints[*j].clinical.get(t).copied().flatten() {
                Some(m) => line.push_str(&format!("\t{:.9}", sign * m[*c])),
                None => line.push_str("\tNaN"),
            }
        }
        line.push('\n');
        w.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// Writes `path` atomically.
pub fn write(path: &Path, fit: &Fit, d: &Dynamics) -> Result<(), Error> {
    linkfit_io::atomic::write_atomic(path, |w| write_to(w, fit, d))
}
