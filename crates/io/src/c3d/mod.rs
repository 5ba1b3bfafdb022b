//! C3D reader and writer.
//!
//! The format (c3d.org): a 512-byte header, a parameter section of named groups of typed
//! parameters, and a data section of frames, each holding every point (x, y, z and a residual
//! word) and then the analog samples of that frame, as 16-bit integers (scaled by POINT:SCALE)
//! or 32-bit floats (POINT:SCALE negative), in the byte order and float format of the
//! processor type named by the parameter section (Intel, DEC or SGI/MIPS).
//!
//! - [`read`] / [`read_bytes`] decode a file into a [`Trial`]: positions in metres
//!   (POINT:UNITS honoured, millimetres by default), a point whose residual word is negative
//!   is missing, analog channels in physical units, force platforms, events;
//!   [`read_with_parameters`] also returns the parameter section ([`Parameters`]), which is the
//!   format's own detail and so stays here, beside the trial, never inside it.
//! - [`write`](fn@write) writes a trial as an Intel, float-storage C3D; [`write_with_parameters`] keeps
//!   the parameters the trial was read with and rewrites those that describe the data.
//!
//! The reference for every choice left open by the format is ezc3d (what it reads in the
//! corpus under `../shared/data`; see `tests/c3d_peer.rs`).

mod header;
mod parameters;
mod reader;
mod writer;

use std::path::Path;

pub use header::{dec_f32, dec_f32_bytes, Header, HeaderEvent, Processor};
pub use parameters::{Group, ParamData, Parameter, Parameters, ParseError};
pub use reader::{read_bytes, read_bytes_recording, read_bytes_with_parameters};
pub use writer::{to_bytes, write, write_with_parameters};

use super::{Error, ErrorKind, Recording};
use linkfit_data::trial::Trial;

/// Reads a C3D file (the whole file is read at once, then decoded).
pub fn read(path: &Path) -> Result<Trial, Error> {
    read_with_parameters(path).map(|(trial, _)| trial)
}

/// Reads a C3D file and its parameter section.
pub fn read_with_parameters(path: &Path) -> Result<(Trial, Parameters), Error> {
    read_recording(path).map(|r| (r.trial, r.c3d.unwrap_or_default()))
}

/// Reads a C3D file and returns, with the trial, the reader's warnings (see
/// [`read_recording`]), as [`crate::trc::read_with_warnings`] does for TRC.
pub fn read_with_warnings(path: &Path) -> Result<(Trial, Vec<String>), Error> {
    read_recording(path).map(|r| (r.trial, r.warnings))
}

/// Reads a C3D file: the trial, its parameter section, and one warning per thing the reader had
/// to resolve (a frame count that the data section contradicts, counts that disagree).
pub fn read_recording(path: &Path) -> Result<Recording, Error> {
    let meta = std::fs::metadata(path).map_err(|e| Error::new(path, ErrorKind::Os(e)))?;
    if meta.is_dir() {
        return Err(Error::new(
            path,
            ErrorKind::Os(std::io::Error::other("is a directory, not a C3D file")),
        ));
    }
    let bytes = std::fs::read(path).map_err(|e| Error::new(path, ErrorKind::Os(e)))?;
    read_bytes_recording(&bytes, path)
}
