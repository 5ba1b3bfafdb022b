//! CSV output of marker trajectories, for spreadsheets, pandas and MATLAB.
//!
//! One header row, then one row per frame:
//!
//! ```text
//! frame,time_s,R.ASIS_x,R.ASIS_y,R.ASIS_z,L.ASIS_x,...
//! 1,0,0.59688123,1.04468286,0.11856002,0.60453339,...
//! 2,0.0166666666667,,,,0.60516235,...
//! ```
//!
//! - `frame` is the file's frame number ([`Trial::first_frame`] + i); `time_s` is `i / rate`,
//!   the time from the start of the trial in seconds, as [`Trial::time_s`] counts it.
//! - Positions are in metres in the global frame, whatever the input file's unit; a missing
//!   sample is three empty cells.
//! - Numbers have 12 significant digits (as the TRC writer writes them). Header cells that
//!   contain a comma, a double quote or a line break are quoted (RFC 4180, quotes doubled).
//! - Line endings are `\n`; the file is written atomically.

use crate::atomic::CHUNK;
use std::io::Write;
use std::path::Path;

use super::atomic::write_atomic;
use super::number::{push_significant, push_u64};
use super::{Error, ErrorKind};
use linkfit_data::trial::Trial;

/// Writes `trial`'s marker trajectories as CSV at `path` (see the module documentation).
pub fn write(path: &Path, trial: &Trial) -> Result<(), Error> {
    if !(trial.point_rate_hz.is_finite() && trial.point_rate_hz > 0.0) {
        return Err(Error::new(
            path,
            ErrorKind::Unwritable(format!(
                "the point rate {} Hz is not a positive number",
                trial.point_rate_hz
            )),
        ));
    }
    write_atomic(path, |w| write_to(w, trial))
}

/// Writes `trial`'s marker trajectories as CSV text to `w`.
pub fn write_to<W: Write>(w: &mut W, trial: &Trial) -> std::io::Result<()> {
    let m = &trial.markers;
    let n_markers = m.n_markers();
    let mut buf: Vec<u8> = Vec::with_capacity(2 * CHUNK);
    buf.extend_from_slice(b"frame,time_s");
    for label in m.labels() {
        for axis in ["x", "y", "z"] {
            buf.push(b',');
            push_field(&mut buf, &format!("{label}_{axis}"));
        }
    }
    buf.push(b'\n');
    let raw = m.raw_metres();
    w.write_all(&buf)?;
    crate::rows::write_rows(w, m.n_frames(), |f, buf| {
        push_u64(buf, u64::from(trial.first_frame) + f as u64);
        buf.push(b',');
        push_significant(buf, f as f64 / trial.point_rate_hz);
        for p in &raw[f * n_markers..(f + 1) * n_markers] {
            if p[0].is_nan() {
                buf.extend_from_slice(b",,,");
            } else {
                for &c in p {
                    buf.push(b',');
                    push_significant(buf, c);
                }
            }
        }
        buf.push(b'\n');
    })
}

/// Appends a CSV field, quoted when it must be.
fn push_field(buf: &mut Vec<u8>, s: &str) {
    if s.contains([',', '"', '\n', '\r']) {
        buf.push(b'"');
        buf.extend_from_slice(s.replace('"', "\"\"").as_bytes());
        buf.push(b'"');
    } else {
        buf.extend_from_slice(s.as_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use linkfit_data::trial::{LengthUnit, Markers};
    use nalgebra::Vector3;

    #[test]
    fn rows_in_metres_with_empty_cells_and_quoted_labels() {
        let mut m = Markers::new(vec!["A".into(), "B,\"2\"".into()], 3).unwrap();
        m.set(0, 0, Some(Vector3::new(0.1, -0.25, 1.0)));
        m.set(1, 1, Some(Vector3::new(1e-4, 0.0, -2.5)));
        let mut t = Trial::from_markers(m, 200.0);
        t.first_frame = 10;
        t.units = LengthUnit::Mm; // the file's unit does not change the CSV: metres
        let mut out = Vec::new();
        write_to(&mut out, &t).unwrap();
        let text = String::from_utf8(out).unwrap();
        let want =
            "frame,time_s,A_x,A_y,A_z,\"B,\"\"2\"\"_x\",\"B,\"\"2\"\"_y\",\"B,\"\"2\"\"_z\"\n\
                    10,0,0.1,-0.25,1,,,\n\
                    11,0.005,,,,1e-4,0,-2.5\n\
                    12,0.01,,,,,,\n";
        assert_eq!(text, want);
    }

    #[test]
    fn refuses_a_bad_rate() {
        let t = Trial::from_markers(Markers::new(vec!["A".into()], 1).unwrap(), 0.0);
        let p = std::env::temp_dir().join(format!("linkfit-csv-{}.csv", std::process::id()));
        let e = write(&p, &t).unwrap_err();
        assert!(e.to_string().contains("point rate"), "{e}");
        assert!(!p.exists());
    }
}
