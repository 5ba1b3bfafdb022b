//! TRC (Track Row Column) marker files, in OpenSim's conventions.
//!
//! A TRC file is text: three header lines, a label line, a coordinate sub-header, then one row
//! per frame:
//!
//! ```text
//! PathFileType  4  (X/Y/Z)  walk.trc
//! DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
//! 60.00     60.00       151        41          mm     60.00         1                   151
//! Frame#  Time  R.ASIS        L.ASIS        ...
//!               X1  Y1  Z1    X2  Y2  Z2    ...
//!
//! 1       0.000  596.88  1044.68  118.56  604.53  1031.05  -141.86  ...
//! ```
//!
//! # Reading
//!
//! Real files vary, and the reader takes them as they are:
//!
//! - Cells are separated by tabs, or by commas when line 1 has no tab (pyomeca's variant).
//!   Line endings may be LF, CRLF or CR; a UTF-8 byte-order mark is skipped; labels that are not
//!   UTF-8 are read as Latin-1.
//! - Line 2 names the header fields and line 3 gives their values; they are matched by name
//!   (empty cells ignored), so extra tabs between values and any field order are fine.
//!   `DataRate` is the point rate (`CameraRate` if `DataRate` is absent, with a warning).
//!   `Units` may be `mm`, `cm` or `m` (absent: mm, with a warning); positions in the
//!   [`Trial`] are metres and [`Trial::units`] keeps the file's unit.
//! - Labels are the non-empty cells of line 4 after `Frame#` and `Time`. When they all sit at the
//!   canonical columns (2, 5, 8, ...) a blank label keeps its place and the marker gets a
//!   generated name; otherwise (some OpenSim files shift the labels by one column) they are
//!   taken in order.
//! - Every line after line 4 whose first cell is not a number (the X1 Y1 Z1 sub-header, blank
//!   lines) is skipped until the first data row. After it, blank lines are skipped and every
//!   other line must be a data row.
//! - A missing coordinate is an empty cell or `NaN` in any case, with or without spaces. A sample
//!   is present only when its X, Y and Z are all numbers; a sample with one or two of them is
//!   missing (counted in a warning). A sample of exactly (0, 0, 0) is missing too, with a
//!   warning: older OpenSim exports wrote missing markers so (`test_walking.trc` against its
//!   C3D), and a real marker never sits exactly on the lab origin. Rows shorter than the
//!   header leave their trailing markers missing; trailing empty cells are ignored.
//! - **The data win over the header.** The frame count is the number of data rows, whatever
//!   `NumFrames` says; the marker count is the larger of the label count and the widest row
//!   (columns beyond the labels are markers named `Unlabel#N`, N their 1-based column index, as
//!   BTK names them). Each disagreement with the header is reported as a warning by
//!   [`read_with_warnings`], never silently.
//! - The first frame is the first row's `Frame#`. The `Time` column is checked against
//!   `DataRate` (a warning if they disagree by more than 1 %) but not used.
//! - Errors name the file and the line (and column for a bad number): an empty file, a header
//!   cut short, a row that is not numbers, a header that is not TRC. Memory is bounded by the
//!   file's size: no header value is trusted for an allocation.
//!
//! # Writing
//!
//! [`write`](fn@write) produces what OpenSim 4 (and Mokka/BTK) read: tab separated, `PathFileType 4`, the
//! 8-field header with DataRate = CameraRate = OrigDataRate = the trial's rate,
//! OrigDataStartFrame = the first frame, units = [`Trial::units`] (metres converted back), the
//! label line with each label followed by two empty cells, the `X1 Y1 Z1 ...` sub-header and a
//! blank line. `Frame#` counts from [`Trial::first_frame`]; `Time` is `i / rate`, the time from
//! the start of the trial, as OpenSim writes it when it exports a C3D file (its
//! `test_walking.trc`: frame 1 at 0 s) and as [`Trial::time_s`] counts. Missing samples are
//! empty cells: the original Motion Analysis convention, read as missing by OpenSim 4, BTK and
//! pyomeca alike (OpenSim also reads `NaN`, but older tools do not). Numbers are written with
//! 12 significant digits, trailing zeros dropped, so that TRC → TRC reproduces every value read
//! to about 1e-12 relative.

use crate::atomic::CHUNK;
use std::io::Write;
use std::path::Path;

use super::atomic::{stage, write_atomic, Staged};
use super::number::{push_significant, push_u64};
use super::{Error, ErrorKind};
use linkfit_data::trial::{Format, LengthUnit, Markers, Trial};

const MISSING: [f64; 3] = [f64::NAN; 3];

/// Reads a TRC file (see the module documentation). Positions come out in metres.
/// Warnings about header/data disagreements are dropped; use [`read_with_warnings`] to get them.
pub fn read(path: &Path) -> Result<Trial, Error> {
    read_with_warnings(path).map(|(trial, _)| trial)
}

/// Reads a TRC file and returns, with the trial, one warning per disagreement between the
/// header and the data, or per oddity the reader resolved (see the module documentation).
pub fn read_with_warnings(path: &Path) -> Result<(Trial, Vec<String>), Error> {
    let bytes = std::fs::read(path).map_err(|e| Error::new(path, ErrorKind::Os(e)))?;
    parse(&bytes, path)
}

/// Parses the bytes of a TRC file; `path` is used in messages and as the trial's source.
pub fn parse(bytes: &[u8], path: &Path) -> Result<(Trial, Vec<String>), Error> {
    Parser::new(bytes, path).run()
}

/// Writes `trial` as a TRC file at `path` (see the module documentation), atomically.
pub fn write(path: &Path, trial: &Trial) -> Result<(), Error> {
    let name = file_name_of(path);
    let layout = Layout::of_trial(trial, &name);
    layout
        .check()
        .map_err(|m| Error::new(path, ErrorKind::Unwritable(m)))?;
    write_atomic(path, |w| write_frames_to(w, &layout, trial_rows(trial)))
}

/// Writes `trial` as TRC text to `w`; `file_name` goes on line 1.
/// Fails with `InvalidInput` if the trial has no frames or no positive finite rate.
pub fn write_to<W: Write>(w: &mut W, trial: &Trial, file_name: &str) -> std::io::Result<()> {
    let layout = Layout::of_trial(trial, file_name);
    layout.check().map_err(std::io::Error::other)?;
    write_frames_to(w, &layout, trial_rows(trial))
}

/// What a TRC file says besides its rows: for writers whose points are computed frame by
/// frame ([`write_frames`]) rather than held in a [`Trial`].
#[derive(Debug, Clone, Copy)]
pub struct Layout<'a> {
    /// The file name written on line 1.
    pub file_name: &'a str,
    /// Point rate, Hz (`DataRate`, `CameraRate`, `OrigDataRate`).
    pub rate_hz: f64,
    /// The file's number of the first frame (`Frame#` of the first row).
    pub first_frame: u32,
    /// The unit the file is written in (positions are given in metres).
    pub units: LengthUnit,
    /// One label per point.
    pub labels: &'a [String],
    /// Rows.
    pub n_frames: usize,
}

impl<'a> Layout<'a> {
    /// The layout of `trial`'s file.
    pub fn of_trial(trial: &'a Trial, file_name: &'a str) -> Layout<'a> {
        Layout {
            file_name,
            rate_hz: trial.point_rate_hz,
            first_frame: trial.first_frame,
            units: trial.units,
            labels: trial.markers.labels(),
            n_frames: trial.n_frames(),
        }
    }

    fn check(&self) -> Result<(), String> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return Err(format!(
                "the point rate {} Hz is not a positive number",
                self.rate_hz
            ));
        }
        if self.n_frames == 0 {
            return Err("the trial has no frames".into());
        }
        Ok(())
    }
}

/// Writes a TRC file at `path` atomically (see the module documentation), whose rows
/// `row(frame, points)` fills: frame is 0-based, `points` has one entry per label, positions in
/// metres (global), any NaN component making a sample missing; `row` sets every entry (the
/// slice is reused from frame to frame). Nothing is allocated per frame; on a pool of several
/// threads the rows are formatted in blocks side by side ([`crate::rows`]), the same text.
pub fn write_frames<F>(path: &Path, layout: &Layout<'_>, row: F) -> Result<(), Error>
where
    F: Fn(usize, &mut [[f64; 3]]) + Sync,
{
    stage_frames(path, layout, row)?.commit()
}

/// [`write_frames`] but for the sync and the rename into place, which the returned
/// [`Staged`] does when committed (see [`crate::atomic::stage`]).
pub fn stage_frames<F>(path: &Path, layout: &Layout<'_>, row: F) -> Result<Staged, Error>
where
    F: Fn(usize, &mut [[f64; 3]]) + Sync,
{
    layout
        .check()
        .map_err(|m| Error::new(path, ErrorKind::Unwritable(m)))?;
    stage(path, |w| write_frames_to(w, layout, row))
}

fn file_name_of(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The rows of a trial, for [`write_frames_to`].
fn trial_rows(trial: &Trial) -> impl Fn(usize, &mut [[f64; 3]]) + Sync + '_ {
    let n = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    move |f, points| points.copy_from_slice(&raw[f * n..(f + 1) * n])
}

/// [`write_frames`] into `w` (not atomic: for a writer that is not a file, or a file the
/// caller finishes). Fails with `InvalidInput` if the layout has no frames or no positive
/// finite rate.
pub fn write_frames_into<W: Write, F>(w: &mut W, layout: &Layout<'_>, row: F) -> std::io::Result<()>
where
    F: Fn(usize, &mut [[f64; 3]]) + Sync,
{
    layout.check().map_err(std::io::Error::other)?;
    write_frames_to(w, layout, row)
}

/// [`write_frames`] into `w`.
fn write_frames_to<W: Write, F>(w: &mut W, layout: &Layout<'_>, row: F) -> std::io::Result<()>
where
    F: Fn(usize, &mut [[f64; 3]]) + Sync,
{
    let n_markers = layout.labels.len();
    let n_frames = layout.n_frames;
    let rate = layout.rate_hz;
    let per_metre = per_metre(layout.units);
    let mut buf: Vec<u8> = Vec::with_capacity(2 * CHUNK);

    buf.extend_from_slice(b"PathFileType\t4\t(X/Y/Z)\t");
    push_clean(&mut buf, layout.file_name);
    buf.extend_from_slice(
        b"\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t\
          OrigDataStartFrame\tOrigNumFrames\n",
    );
    for v in [rate, rate] {
        push_significant(&mut buf, v);
        buf.push(b'\t');
    }
    write!(
        buf,
        "{n_frames}\t{n_markers}\t{}\t",
        layout.units.as_str().to_ascii_lowercase()
    )?;
    push_significant(&mut buf, rate);
    writeln!(buf, "\t{}\t{n_frames}", layout.first_frame)?;
    buf.extend_from_slice(b"Frame#\tTime");
    for (k, label) in layout.labels.iter().enumerate() {
        buf.push(b'\t');
        if label.trim().is_empty() {
            write!(buf, "Unlabel#{}", k + 1)?;
        } else {
            push_clean(&mut buf, label);
        }
        buf.extend_from_slice(b"\t\t");
    }
    buf.extend_from_slice(b"\n\t");
    for k in 1..=n_markers {
        write!(buf, "\tX{k}\tY{k}\tZ{k}")?;
    }
    buf.extend_from_slice(b"\n\n");

    w.write_all(&buf)?;
    let first_frame = u64::from(layout.first_frame);
    crate::rows::write_rows_with(
        w,
        n_frames,
        || vec![MISSING; n_markers],
        |points, f, buf| {
            row(f, points);
            push_u64(buf, first_frame + f as u64);
            buf.push(b'\t');
            push_significant(buf, f as f64 / rate);
            for p in points.iter() {
                if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) {
                    buf.extend_from_slice(b"\t\t\t");
                } else {
                    for c in p {
                        buf.push(b'\t');
                        push_significant(buf, c * per_metre);
                    }
                }
            }
            buf.push(b'\n');
        },
    )
}

/// File units per metre (1000 for mm).
pub(crate) fn per_metre(unit: LengthUnit) -> f64 {
    match unit {
        LengthUnit::Mm => 1000.0,
        LengthUnit::Cm => 100.0,
        LengthUnit::M => 1.0,
    }
}

/// Appends `s` with tabs, commas and line breaks replaced by spaces (they would break the
/// table).
fn push_clean(buf: &mut Vec<u8>, s: &str) {
    for c in s.chars() {
        match c {
            '\t' | '\r' | '\n' => buf.push(b' '),
            _ => {
                let mut tmp = [0u8; 4];
                buf.extend_from_slice(c.encode_utf8(&mut tmp).as_bytes());
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Numbers

/// Exact powers of ten representable in f64 (10^0 ..= 10^22).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// A cell as a number: `Ok(None)` for a missing value (empty, `NaN` in any case),
/// `Err(())` for text that is not a number.
fn parse_cell(cell: &[u8]) -> Result<Option<f64>, ()> {
    let s = cell.trim_ascii();
    if s.is_empty() {
        return Ok(None);
    }
    if let Some(v) = fast_parse(s) {
        return Ok(Some(v));
    }
    let text = std::str::from_utf8(s).map_err(|_| ())?;
    match text.parse::<f64>() {
        Ok(v) if v.is_nan() => Ok(None),
        Ok(v) => Ok(Some(v)),
        Err(_) => {
            let t = text.trim_start_matches(['+', '-']);
            if t.eq_ignore_ascii_case("nan") {
                Ok(None)
            } else {
                Err(())
            }
        }
    }
}

/// Clinger's fast path: a decimal with at most 18 significant digits and a power of ten within
/// 10^±22 is exactly `mantissa * 10^e` or `mantissa / 10^-e`, one correctly rounded operation.
/// `None` hands the text to the standard parser.
#[inline]
fn fast_parse(s: &[u8]) -> Option<f64> {
    let mut i = 0;
    let neg = match s.first()? {
        b'-' => {
            i = 1;
            true
        }
        b'+' => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut mant: u64 = 0;
    let mut exp: i32 = 0;
    let mut any = false;
    while let Some(&c) = s.get(i) {
        if !c.is_ascii_digit() {
            break;
        }
        if mant >= 100_000_000_000_000_000 {
            return None;
        }
        mant = mant * 10 + u64::from(c - b'0');
        any = true;
        i += 1;
    }
    if s.get(i) == Some(&b'.') {
        i += 1;
        while let Some(&c) = s.get(i) {
            if !c.is_ascii_digit() {
                break;
            }
            if mant >= 100_000_000_000_000_000 {
                return None;
            }
            mant = mant * 10 + u64::from(c - b'0');
            exp -= 1;
            any = true;
            i += 1;
        }
    }
    if !any {
        return None;
    }
    if let Some(&c) = s.get(i) {
        if c | 0x20 != b'e' {
            return None;
        }
        i += 1;
        let eneg = match s.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        let mut e: i32 = 0;
        while let Some(&c) = s.get(i) {
            if !c.is_ascii_digit() || e > 1000 {
                return None;
            }
            e = e * 10 + i32::from(c - b'0');
            i += 1;
        }
        if i == start {
            return None;
        }
        exp += if eneg { -e } else { e };
    }
    if mant > 1 << 53 {
        return None;
    }
    let m = mant as f64;
    let v = if exp == 0 {
        m
    } else if (-22..0).contains(&exp) {
        m / POW10[(-exp) as usize]
    } else if (1..=22).contains(&exp) {
        m * POW10[exp as usize]
    } else if mant == 0 {
        0.0
    } else {
        return None;
    };
    Some(if neg { -v } else { v })
}

// ---------------------------------------------------------------------------------------------
// Reader

/// Lines of a byte buffer, numbered from 1, without their line ending.
struct Lines<'a> {
    rest: &'a [u8],
    eol: u8,
    number: usize,
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<(usize, &'a [u8])> {
        if self.rest.is_empty() {
            return None;
        }
        self.number += 1;
        let (mut line, rest) = match self.rest.iter().position(|&b| b == self.eol) {
            Some(i) => (&self.rest[..i], &self.rest[i + 1..]),
            None => (self.rest, &self.rest[self.rest.len()..]),
        };
        self.rest = rest;
        if let [head @ .., b'\r'] = line {
            line = head;
        }
        Some((self.number, line))
    }
}

/// Text of a header cell, trimmed; Latin-1 when it is not UTF-8.
fn text(cell: &[u8]) -> String {
    let cell = cell.trim_ascii();
    match std::str::from_utf8(cell) {
        Ok(s) => s.trim_matches('\0').trim().to_string(),
        Err(_) => cell.iter().map(|&b| b as char).collect(),
    }
}

/// At most 60 characters of a line, for messages.
fn excerpt(line: &[u8]) -> String {
    let t = text(line);
    if t.chars().count() > 60 {
        format!("{}…", t.chars().take(60).collect::<String>())
    } else {
        t
    }
}

/// A "malformed" error about `path` at `line`.
fn line_err(path: &Path, line: usize, msg: impl std::fmt::Display) -> Error {
    Error::malformed(path, format!("line {line}: {msg}"))
}

fn is_blank(line: &[u8], sep: u8) -> bool {
    line.iter().all(|&b| b == sep || b.is_ascii_whitespace())
}

/// The cells of a line, split at `sep`.
#[inline]
fn cells(line: &[u8], sep: u8) -> impl Iterator<Item = &[u8]> {
    line.split(move |&b| b == sep)
}

/// Lines 1–3 of a TRC file as read.
struct Header {
    /// The cell separator (tab, or comma when line 1 has commas and no tab).
    sep: u8,
    /// The point rate (Hz): DataRate, else CameraRate.
    rate: f64,
    /// The length unit of the data.
    units: LengthUnit,
    /// What NumFrames says, when it says it.
    frames: Option<u64>,
    /// What NumMarkers says, when it says it.
    markers: Option<u64>,
    /// The number of the line of header values (line 3, for messages).
    values_line: usize,
}

/// The header names of line 2 and their values on line 3.
struct HeaderCells<'a> {
    path: &'a Path,
    names: Vec<String>,
    values: Vec<String>,
    /// The number of the line of values.
    line: usize,
}

impl HeaderCells<'_> {
    /// The value under `name` (case-insensitive), if any.
    fn field(&self, name: &str) -> Option<&str> {
        self.names
            .iter()
            .position(|n| n.eq_ignore_ascii_case(name))
            .and_then(|i| self.values.get(i))
            .map(String::as_str)
    }

    /// The value under `name` as a positive number; an error when it is something else.
    fn positive(&self, name: &str) -> Result<Option<f64>, Error> {
        match self.field(name) {
            None => Ok(None),
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(Some(x)),
                _ => Err(line_err(
                    self.path,
                    self.line,
                    format!("{name} {v:?} is not a positive number"),
                )),
            },
        }
    }

    /// The value under `name` as a count (an integer, possibly written as a float), if it is one.
    fn count(&self, name: &str) -> Option<u64> {
        self.field(name).and_then(|v| {
            v.parse::<u64>().ok().or_else(|| {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.fract() == 0.0 && *x >= 0.0 && *x < 1e15)
                    .map(|x| x as u64)
            })
        })
    }
}

/// How many samples had something odd, and the first line where one did.
#[derive(Default)]
struct Tally {
    count: usize,
    first_line: usize,
}

impl Tally {
    fn add(&mut self, line: usize) {
        self.count += 1;
        if self.first_line == 0 {
            self.first_line = line;
        }
    }
}

/// The data rows as read: frame-major samples in the file's unit, and what the reader noticed.
struct Rows {
    /// `n_rows × stride` samples, missing ones NaN.
    data: Vec<[f64; 3]>,
    /// Samples per row in `data`.
    stride: usize,
    n_rows: usize,
    /// The most markers any row has data for.
    widest: usize,
    /// The first row's Frame#.
    first_frame: u32,
    /// `(line, expected, found)` at the first Frame# out of sequence.
    frame_jump: Option<(usize, u64, f64)>,
    /// Samples with only one or two of X, Y, Z.
    partial: Tally,
    /// Samples exactly (0, 0, 0).
    zeros: Tally,
    /// The first row's Time.
    first_time: Option<f64>,
    /// `(row, time)` of the last row with a Time.
    last_time: Option<(usize, f64)>,
}

struct Parser<'a> {
    bytes: &'a [u8],
    path: &'a Path,
    warnings: Vec<String>,
}

impl<'a> Parser<'a> {
    fn new(bytes: &'a [u8], path: &'a Path) -> Parser<'a> {
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        Parser {
            bytes,
            path,
            warnings: Vec::new(),
        }
    }

    fn run(mut self) -> Result<(Trial, Vec<String>), Error> {
        let bytes = self.bytes;
        if bytes.iter().all(|b| b.is_ascii_whitespace()) {
            return Err(Error::malformed(self.path, "empty file"));
        }
        // Not text at all (a C3D renamed .trc, an image...): say what it looks like, never
        // print its bytes.
        if let found @ (crate::sniff::Content::C3d(_)
        | crate::sniff::Content::Known(_)
        | crate::sniff::Content::Binary(_)) =
            crate::sniff::sniff(&bytes[..bytes.len().min(1 << 17)])
        {
            return Err(Error::new(
                self.path,
                ErrorKind::WrongFormat {
                    expected: "TRC",
                    found,
                },
            ));
        }
        let eol = if bytes.contains(&b'\n') { b'\n' } else { b'\r' };
        let mut lines = Lines {
            rest: bytes,
            eol,
            number: 0,
        };
        let header = self.header(&mut lines)?;
        let (labels_line, label_cells) = self.label_line(&mut lines, header.sep)?;
        let mut labels = self.labels(&label_cells, labels_line);
        let first = self.first_data_row(&mut lines, header.sep, labels_line)?;
        let mut rows = self.rows(first, lines, &header, labels.len())?;

        // Final marker count: labels plus unlabelled data columns.
        let n_markers = labels.len().max(rows.widest);
        if rows.stride != n_markers {
            rows.data = restride(&rows.data, rows.n_rows, rows.stride, n_markers);
            rows.stride = n_markers;
        }
        if n_markers > labels.len() {
            let first = labels.len() + 1;
            for k in labels.len()..n_markers {
                labels.push(format!("Unlabel#{}", k + 1));
            }
            self.warnings.push(format!(
                "{} marker(s) have data but no label on line {labels_line}; named Unlabel#{first}..Unlabel#{n_markers}",
                n_markers - first + 1
            ));
        }
        let named = label_cells.iter().skip(2).filter(|c| !c.is_empty()).count();
        self.check_rows(&header, &rows, n_markers, named);
        self.check_labels(&labels);
        self.into_trial(header, rows, labels)
    }

    /// Lines 1–3: `PathFileType`, the header names and their values.
    fn header(&mut self, lines: &mut Lines<'a>) -> Result<Header, Error> {
        let sep = self.path_file_type(lines)?;
        let cells = self.header_cells(lines, sep)?;
        let n3 = cells.line;
        let rate = match cells.positive("DataRate")? {
            Some(r) => r,
            None => match cells.positive("CameraRate")? {
                Some(r) => {
                    self.warnings.push(format!(
                        "line {n3}: no DataRate value; using CameraRate {r} Hz"
                    ));
                    r
                }
                None => {
                    return Err(line_err(
                        self.path,
                        n3,
                        "no DataRate value (the point rate)",
                    ))
                }
            },
        };
        let units = match cells.field("Units") {
            Some(u) => LengthUnit::parse(u).ok_or_else(|| {
                line_err(
                    self.path,
                    n3,
                    format!("Units {u:?} is not a length unit linkfit knows (mm, cm, m)"),
                )
            })?,
            None => {
                self.warnings
                    .push(format!("line {n3}: no Units value; assuming mm"));
                LengthUnit::Mm
            }
        };
        Ok(Header {
            sep,
            rate,
            units,
            frames: cells.count("NumFrames"),
            markers: cells.count("NumMarkers"),
            values_line: n3,
        })
    }

    /// Line 1: `PathFileType`. The cell separator: tab, or comma when the line has commas and
    /// no tab.
    fn path_file_type(&self, lines: &mut Lines<'a>) -> Result<u8, Error> {
        let (_, l1) = lines.next().unwrap_or((1, b""));
        if !text(l1).to_ascii_lowercase().starts_with("pathfiletype") {
            return Err(line_err(
                self.path,
                1,
                format!(
                    "not a TRC file: expected `PathFileType`, found {:?}",
                    excerpt(l1)
                ),
            ));
        }
        Ok(if l1.contains(&b'\t') {
            b'\t'
        } else if l1.contains(&b',') {
            b','
        } else {
            b'\t'
        })
    }

    /// Lines 2 and 3: the header names and their values.
    fn header_cells(&self, lines: &mut Lines<'a>, sep: u8) -> Result<HeaderCells<'a>, Error> {
        let path = self.path;
        let (n2, l2) = lines.next().ok_or_else(|| {
            line_err(path, 2, "file ends after line 1; expected the header names (DataRate, CameraRate, NumFrames, NumMarkers, Units, ...)")
        })?;
        let names: Vec<String> = cells(l2, sep).map(text).filter(|s| !s.is_empty()).collect();
        if !names.iter().any(|n| n.eq_ignore_ascii_case("DataRate")) {
            return Err(line_err(
                path,
                n2,
                format!(
                    "expected the header names (DataRate, CameraRate, NumFrames, NumMarkers, Units, ...), found {:?}",
                    excerpt(l2)
                ),
            ));
        }
        let (n3, l3) = lines.next().ok_or_else(|| {
            line_err(
                path,
                3,
                "file ends after line 2; expected the header values (DataRate, CameraRate, ...)",
            )
        })?;
        let values: Vec<String> = cells(l3, sep).map(text).filter(|s| !s.is_empty()).collect();
        Ok(HeaderCells {
            path,
            names,
            values,
            line: n3,
        })
    }

    /// Line 4: `Frame#`, `Time`, labels. Its number and its cells.
    fn label_line(&self, lines: &mut Lines<'a>, sep: u8) -> Result<(usize, Vec<String>), Error> {
        let (n4, l4) = lines.next().ok_or_else(|| {
            line_err(
                self.path,
                4,
                "file ends after line 3; expected the `Frame#  Time  labels...` line",
            )
        })?;
        let label_cells: Vec<String> = cells(l4, sep).map(text).collect();
        if !label_cells
            .first()
            .is_some_and(|c| c.to_ascii_lowercase().starts_with("frame"))
        {
            return Err(line_err(
                self.path,
                n4,
                format!(
                    "expected the `Frame#  Time  labels...` line, found {:?}",
                    excerpt(l4)
                ),
            ));
        }
        Ok((n4, label_cells))
    }

    /// Skips the sub-header and blank lines up to the first data row (a line whose first cell
    /// is a number).
    fn first_data_row(
        &self,
        lines: &mut Lines<'a>,
        sep: u8,
        labels_line: usize,
    ) -> Result<(usize, &'a [u8]), Error> {
        for (n, line) in lines.by_ref() {
            if is_blank(line, sep) {
                continue;
            }
            let first = cells(line, sep).next().unwrap_or(b"");
            if let Ok(Some(_)) = parse_cell(first) {
                return Ok((n, line));
            }
        }
        Err(line_err(
            self.path,
            lines.number.max(labels_line),
            "no data rows: the file ends in the header",
        ))
    }

    /// The data rows from `first` on, `labelled` samples per row to begin with (more when a row
    /// has data beyond its labels).
    fn rows(
        &self,
        first: (usize, &'a [u8]),
        lines: Lines<'a>,
        header: &Header,
        labelled: usize,
    ) -> Result<Rows, Error> {
        let (bytes, path, sep) = (self.bytes, self.path, header.sep);
        // Memory bound: the sample array may not exceed 64 bytes per byte of file (a full
        // row spends at least 3 bytes per 24-byte sample) plus 64 MiB.
        let limit_samples = (bytes.len().saturating_mul(64) + (64 << 20)) / 24;
        let remaining = bytes
            .len()
            .saturating_sub(first.1.as_ptr() as usize - bytes.as_ptr() as usize);
        let est_rows = remaining / (first.1.len() + 1) + 1;
        let est_rows = header
            .frames
            .map_or(est_rows, |h| est_rows.min(h as usize + 1));
        let mut r = Rows {
            data: Vec::with_capacity(est_rows.saturating_mul(labelled).min(limit_samples)),
            stride: labelled,
            n_rows: 0,
            widest: 0,
            first_frame: 0,
            frame_jump: None,
            partial: Tally::default(),
            zeros: Tally::default(),
            first_time: None,
            last_time: None,
        };
        let mut row: Vec<[f64; 3]> = Vec::with_capacity(labelled);
        for (n, line) in std::iter::once(first).chain(lines) {
            let mut it = cells(line, sep);
            let frame_cell = it.next().unwrap_or(b"");
            let frame = match parse_cell(frame_cell) {
                Ok(Some(f)) => f,
                _ if is_blank(line, sep) => continue,
                _ => {
                    return Err(line_err(
                        path,
                        n,
                        format!(
                            "expected a data row starting with a frame number, found {:?}",
                            excerpt(line)
                        ),
                    ))
                }
            };
            self.frame_number(&mut r, n, frame)?;
            let time = match it.next().map(parse_cell) {
                None | Some(Ok(None)) => None,
                Some(Ok(Some(t))) => Some(t),
                Some(Err(())) => {
                    return Err(line_err(path, n, "column 2: the Time cell is not a number"));
                }
            };
            if let Some(t) = time {
                if r.n_rows == 0 {
                    r.first_time = Some(t);
                } else {
                    r.last_time = Some((r.n_rows, t));
                }
            }
            let eff = self.samples(n, it, &mut row)?;
            r.widest = r.widest.max(eff);
            if eff > r.stride {
                let new_stride = eff.max(r.stride * 2);
                if (r.n_rows + 1).saturating_mul(new_stride) > limit_samples {
                    return Err(self.too_big(n, r.n_rows + 1, eff));
                }
                r.data = restride(&r.data, r.n_rows, r.stride, new_stride);
                r.stride = new_stride;
            }
            if (r.n_rows + 1).saturating_mul(r.stride) > limit_samples {
                return Err(self.too_big(n, r.n_rows + 1, r.stride));
            }
            for p in &mut row[..eff] {
                let present = p.iter().filter(|c| !c.is_nan()).count();
                if present == 3 && *p == [0.0; 3] {
                    r.zeros.add(n);
                    *p = MISSING;
                } else if present != 3 {
                    if present != 0 {
                        r.partial.add(n);
                    }
                    *p = MISSING;
                }
            }
            r.data.extend_from_slice(&row[..eff]);
            r.data.resize(r.data.len() + (r.stride - eff), MISSING);
            r.n_rows += 1;
        }
        Ok(r)
    }

    /// Checks a row's Frame#: the first is a frame number; the first out of sequence is noted.
    #[inline]
    fn frame_number(&self, r: &mut Rows, line: usize, frame: f64) -> Result<(), Error> {
        if r.n_rows == 0 {
            if !(frame >= 0.0 && frame <= f64::from(u32::MAX) && frame.fract() == 0.0) {
                return Err(line_err(
                    self.path,
                    line,
                    format!("first Frame# {frame} is not a frame number (0, 1, 2, ...)"),
                ));
            }
            r.first_frame = frame as u32;
        } else if r.frame_jump.is_none() {
            let expected = u64::from(r.first_frame) + r.n_rows as u64;
            if frame != expected as f64 {
                r.frame_jump = Some((line, expected, frame));
            }
        }
        Ok(())
    }

    /// The samples of a row (its cells after Frame# and Time, three per marker; an empty cell
    /// is NaN) into `row`. Returns how many markers the row has data for: `row[..k]` up to the
    /// last sample with a number.
    #[inline]
    fn samples<'c>(
        &self,
        line: usize,
        cells: impl Iterator<Item = &'c [u8]>,
        row: &mut Vec<[f64; 3]>,
    ) -> Result<usize, Error> {
        row.clear();
        let mut xyz = MISSING;
        let mut comp = 0;
        let mut eff = 0;
        for (c, cell) in cells.enumerate() {
            let v = parse_cell(cell).map_err(|()| {
                line_err(
                    self.path,
                    line,
                    format!("column {}: {:?} is not a number", c + 3, excerpt(cell)),
                )
            })?;
            if let Some(v) = v {
                xyz[comp] = v;
                eff = row.len() + 1;
            }
            comp += 1;
            if comp == 3 {
                row.push(xyz);
                xyz = MISSING;
                comp = 0;
            }
        }
        if comp > 0 {
            row.push(xyz);
        }
        Ok(eff)
    }

    /// Warnings where the data disagree with the header or were read with a fix: NumFrames,
    /// NumMarkers (`named`: the non-empty label cells), Frame# out of sequence, partial and
    /// (0, 0, 0) samples, a Time column at another rate.
    fn check_rows(&mut self, header: &Header, r: &Rows, n_markers: usize, named: usize) {
        let n3 = header.values_line;
        let n_rows = r.n_rows;
        if let Some(h) = header.frames {
            if h != n_rows as u64 {
                self.warnings.push(format!(
                    "line {n3}: NumFrames says {h} but the file has {n_rows} data rows; using the rows"
                ));
            }
        }
        if let Some(h) = header.markers {
            if h != n_markers as u64 {
                self.warnings.push(format!(
                    "line {n3}: NumMarkers says {h} but the file has {n_markers} markers ({named} labels, data for {}); using {n_markers}",
                    r.widest
                ));
            }
        }
        if let Some((n, expected, found)) = r.frame_jump {
            self.warnings.push(format!(
                "line {n}: Frame# {found} where {expected} was expected; rows are taken in file order as consecutive frames"
            ));
        }
        if r.partial.count > 0 {
            self.warnings.push(format!(
                "{} sample(s) have only one or two of X, Y, Z (first on line {}); read as missing",
                r.partial.count, r.partial.first_line
            ));
        }
        if r.zeros.count > 0 {
            self.warnings.push(format!(
                "{} sample(s) are exactly (0, 0, 0) (first on line {}); read as missing",
                r.zeros.count, r.zeros.first_line
            ));
        }
        if let (Some(t0), Some((i, t1))) = (r.first_time, r.last_time) {
            let dt = (t1 - t0) / i as f64;
            let rate = header.rate;
            if !(dt * rate - 1.0).abs().le(&0.01) {
                self.warnings.push(format!(
                    "the Time column advances {dt:.6} s per frame ({:.6} Hz) but DataRate is {rate} Hz; using DataRate",
                    1.0 / dt
                ));
            }
        }
    }

    /// A warning per label used twice.
    fn check_labels(&mut self, labels: &[String]) {
        for (i, l) in labels.iter().enumerate() {
            if let Some(j) = labels[..i].iter().position(|o| o == l) {
                self.warnings.push(format!(
                    "label {l:?} is used by markers {} and {}",
                    j + 1,
                    i + 1
                ));
            }
        }
    }

    /// The trial, positions converted to metres.
    fn into_trial(
        self,
        header: Header,
        mut rows: Rows,
        labels: Vec<String>,
    ) -> Result<(Trial, Vec<String>), Error> {
        if header.units != LengthUnit::M {
            let f = per_metre(header.units);
            for p in &mut rows.data {
                p[0] /= f;
                p[1] /= f;
                p[2] /= f;
            }
        }
        let markers = Markers::from_raw_metres(labels, rows.n_rows, rows.data)
            .map_err(|e| Error::malformed(self.path, format!("marker data: {e}")))?;
        let trial = Trial {
            source: self.path.display().to_string(),
            format: Format::Trc,
            point_rate_hz: header.rate,
            first_frame: rows.first_frame,
            units: header.units,
            markers,
            analog: None,
            force_platforms: Vec::new(),
            events: Vec::new(),
        };
        Ok((trial, self.warnings))
    }

    /// Labels of line 4 (its cells after `Frame#` and `Time`).
    fn labels(&mut self, cells: &[String], line: usize) -> Vec<String> {
        let named: Vec<(usize, &String)> = cells
            .iter()
            .enumerate()
            .skip(2)
            .filter(|(_, c)| !c.is_empty())
            .collect();
        let canonical = named.iter().all(|(i, _)| (i - 2) % 3 == 0);
        if !canonical {
            return named.into_iter().map(|(_, c)| c.clone()).collect();
        }
        let n = named.last().map_or(0, |(i, _)| (i - 2) / 3 + 1);
        let mut labels: Vec<String> = (0..n).map(|k| format!("Unlabel#{}", k + 1)).collect();
        for (i, c) in named {
            labels[(i - 2) / 3] = c.clone();
        }
        let blank = n - cells.iter().skip(2).filter(|c| !c.is_empty()).count();
        if blank > 0 {
            self.warnings.push(format!(
                "line {line}: {blank} marker(s) have a blank label; named Unlabel#N after their column"
            ));
        }
        labels
    }

    fn too_big(&self, line: usize, rows: usize, markers: usize) -> Error {
        line_err(
            self.path,

            line,
            format!(
                "{rows} rows × {markers} markers would need more memory than a file of {} bytes can justify",
                self.bytes.len()
            ),
        )
    }
}

/// Copies a frame-major array of `n_rows` rows from `old` to `new` samples per row
/// (padding with missing samples or dropping trailing ones, which are all missing).
fn restride(data: &[[f64; 3]], n_rows: usize, old: usize, new: usize) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(n_rows * new);
    for r in 0..n_rows {
        let src = &data[r * old..(r + 1) * old];
        let keep = old.min(new);
        out.extend_from_slice(&src[..keep]);
        out.resize(out.len() + (new - keep), MISSING);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn p() -> &'static Path {
        Path::new("test.trc")
    }

    fn read_str(s: &str) -> (Trial, Vec<String>) {
        match parse(s.as_bytes(), p()) {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        }
    }

    fn read_err(s: &str) -> String {
        match parse(s.as_bytes(), p()) {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        }
    }

    const HEAD: &str = "PathFileType\t4\t(X/Y/Z)\tx.trc\n\
        DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";

    fn close(a: Option<Vector3<f64>>, b: [f64; 3]) -> bool {
        a.is_some_and(|a| (0..3).all(|i| (a[i] - b[i]).abs() <= 1e-12 * b[i].abs().max(1.0)))
    }

    #[test]
    fn reads_opensim_example_with_blanks_and_nan_cases() {
        let s = format!(
            "{HEAD}100\t100\t3\t2\tm\t100\t1\t3\n\
             Frame#\tTime\tA\t\t\tB\t\t\n\
             \t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\
             \n\
             1\t0.01\t\t\t\t-0.152\t0.245\t-1.71\n\
             2\t0.02\t-0.273\t0.0745\t-1.57\tNan\tnan\t NAN \n\
             3\t0.03\t1e-2\t-2.5E+00\t.5\t1\t2\t3\n"
        );
        let (t, w) = read_str(&s);
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(t.markers.labels(), ["A", "B"]);
        assert_eq!(t.n_frames(), 3);
        assert_eq!(t.first_frame, 1);
        assert_eq!(t.units, LengthUnit::M);
        assert_eq!(t.point_rate_hz, 100.0);
        assert_eq!(t.markers.get(0, 0), None);
        assert!(close(t.markers.get(0, 1), [-0.152, 0.245, -1.71]));
        assert!(close(t.markers.get(1, 0), [-0.273, 0.0745, -1.57]));
        assert_eq!(t.markers.get(1, 1), None);
        assert!(close(t.markers.get(2, 0), [0.01, -2.5, 0.5]));
    }

    #[test]
    fn millimetres_crlf_and_comma_separated() {
        let tab = format!(
            "{HEAD}200\t200\t2\t1\tmm\t200\t7\t2\nFrame#\tTime\tM\t\t\n\t\tX1\tY1\tZ1\n\n\
             7\t0\t1000\t-250.5\t3\n8\t0.005\t1\t2\t3\n"
        )
        .replace('\n', "\r\n");
        let (t, w) = read_str(&tab);
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(t.units, LengthUnit::Mm);
        assert_eq!(t.first_frame, 7);
        assert!(close(t.markers.get(0, 0), [1.0, -0.2505, 0.003]));
        let comma = tab.replace('\t', ",");
        let (c, _) = read_str(&comma);
        assert_eq!(c.markers, t.markers);
        let cr_only = tab.replace("\r\n", "\r");
        let (c, _) = read_str(&cr_only);
        assert_eq!(c.markers, t.markers);
        let cm = tab.replace("\tmm\t", "\tcm\t").replace(",mm,", ",cm,");
        let (c, _) = read_str(&cm);
        assert!(close(c.markers.get(0, 0), [10.0, -2.505, 0.03]));
    }

    #[test]
    fn data_win_over_the_header_with_warnings() {
        // NumFrames 1000 and NumMarkers 5 are wrong; a third, unlabelled marker has data;
        // row 2 is short; one sample is partial; the header values have extra tabs; row 4 has
        // an all-zero sample (missing) next to a sample with zeros in it (present).
        let s = format!(
            "{HEAD}  100\t\t100\t\t1000\t\t5\t\tmm\t100\t1\t1000\t\t\n\
             Frame#\tTime\tA\t\t\tB\t\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\n\n\
             1\t0\t1\t2\t3\t4\t5\t6\t7\t8\t9\t\n\
             2\t0.01\t1\t2\n\
             3\t0.02\t1\t2\t3\t\t\t\t\t\t\t\t\t\n\
             4\t0.03\t0\t0\t0\t0\t0.0\t1\n"
        );
        let (t, w) = read_str(&s);
        assert_eq!(t.n_frames(), 4);
        assert_eq!(t.markers.labels(), ["A", "B", "Unlabel#3"]);
        assert_eq!(t.markers.get(3, 0), None, "(0, 0, 0) is missing");
        assert!(close(t.markers.get(3, 1), [0.0, 0.0, 0.001]));
        assert!(close(t.markers.get(0, 2), [0.007, 0.008, 0.009]));
        assert_eq!(t.markers.get(1, 0), None, "partial sample is missing");
        assert_eq!(t.markers.get(1, 1), None);
        assert_eq!(t.markers.get(2, 2), None);
        assert!(close(t.markers.get(2, 0), [0.001, 0.002, 0.003]));
        let all = w.join("\n");
        assert!(all.contains("NumFrames says 1000"), "{all}");
        assert!(all.contains("NumMarkers says 5"), "{all}");
        assert!(all.contains("Unlabel#3"), "{all}");
        assert!(all.contains("only one or two"), "{all}");
        assert!(
            all.contains("1 sample(s) are exactly (0, 0, 0) (first on line 10)"),
            "{all}"
        );
        assert_eq!(w.len(), 5, "{all}");
    }

    #[test]
    fn shifted_labels_are_taken_in_order() {
        // OpenSim's std_walking files: one extra empty cell, two tabs between labels.
        let s = format!(
            "{HEAD}250\t250\t1\t2\tmm\t250\t1\t1\nFrame#\tTime\t\tP\t\tQ\t\t\n\
             \t\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n1\t0\t1\t2\t3\t4\t5\t6\n"
        );
        let (t, _) = read_str(&s);
        assert_eq!(t.markers.labels(), ["P", "Q"]);
        assert!(close(t.markers.get(0, 1), [0.004, 0.005, 0.006]));
    }

    #[test]
    fn warns_on_time_rate_mismatch_and_frame_jumps() {
        let s = format!(
            "{HEAD}250\t250\t3\t1\tmm\t250\t1\t3\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n\n\
             1\t0\t1\t2\t3\n2\t0.04\t1\t2\t3\n4\t0.08\t1\t2\t3\n"
        );
        let (t, w) = read_str(&s);
        assert_eq!(t.point_rate_hz, 250.0);
        let all = w.join("\n");
        assert!(all.contains("Time column advances 0.040000 s"), "{all}");
        assert!(
            all.contains("line 9: Frame# 4 where 3 was expected"),
            "{all}"
        );
    }

    #[test]
    fn clear_errors_name_file_and_line() {
        assert_eq!(read_err(""), "test.trc: empty file");
        assert_eq!(read_err(" \n\t\r\n"), "test.trc: empty file");
        let e = read_err("PathFileType\t4\t(X/Y/Z)\tBTK\t\nDataRate\tCameraRate\n");
        assert!(
            e.starts_with("test.trc: line 3: file ends after line 2"),
            "{e}"
        );
        let e = read_err("hello\tworld\n");
        assert!(e.contains("line 1: not a TRC file"), "{e}");
        let e = read_err(&format!("{HEAD}100\t100\t1\t1\tmm\t100\t1\t1\n"));
        assert!(e.contains("line 4: file ends after line 3"), "{e}");
        let e = read_err(&format!(
            "{HEAD}100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n"
        ));
        assert!(e.contains("no data rows"), "{e}");
        let e = read_err(&format!(
            "{HEAD}100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n\n1\t0\t1\t2x\t3\n"
        ));
        assert_eq!(
            e, "test.trc: line 7: column 4: \"2x\" is not a number",
            "{e}"
        );
        let e = read_err(&format!(
            "{HEAD}100\t100\t1\t1\tinch\t100\t1\t1\nFrame#\tTime\tA\n"
        ));
        assert!(e.contains("line 3: Units \"inch\""), "{e}");
        let e = read_err(&format!(
            "{HEAD}zero\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\n"
        ));
        assert!(
            e.contains("line 3: DataRate \"zero\" is not a positive number"),
            "{e}"
        );
        let e = read_err(&format!(
            "{HEAD}100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\t3\nend of data\n"
        ));
        assert!(e.contains("line 7: expected a data row"), "{e}");
        let e = read_err(&format!(
            "{HEAD}100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\n1.5\t0\t1\t2\t3\n"
        ));
        assert!(e.contains("line 5: first Frame# 1.5"), "{e}");
    }

    #[test]
    fn header_claims_do_not_allocate() {
        let s = format!(
            "{HEAD}100\t100\t1000000000\t1000000000\tmm\t100\t1\t1000000000\nFrame#\tTime\tA\n1\t0\t1\t2\t3\n"
        );
        let (t, w) = read_str(&s);
        assert_eq!((t.n_frames(), t.markers.n_markers()), (1, 1));
        assert_eq!(w.len(), 2);
        // Many short rows plus one very wide row: refused, not allocated.
        let mut s = format!("{HEAD}100\t100\t1\t1\tmm\t100\t1\t1\nFrame#\tTime\tA\n");
        for i in 0..200_000 {
            s.push_str(&format!("{}\t0\n", i + 1));
        }
        s.push_str("200001\t0");
        s.push_str(&"\t1".repeat(3_000_000));
        s.push('\n');
        let e = read_err(&s);
        assert!(e.contains("would need more memory"), "{e}");
    }

    #[test]
    fn fast_parse_agrees_with_std() {
        let cases = [
            "0",
            "-0",
            "1",
            "246.329",
            "-29.647",
            "1e-2",
            "-2.73E-01",
            "1.77E+00",
            ".5",
            "5.",
            "+3.25",
            "0.000000001",
            "123456789012345678",
            "9007199254740993",
            "1e22",
            "1e23",
            "4.9e-324",
            "1.7976931348623157e308",
            "0.1",
            "0.30000000000000004",
            "1234.5678901234567",
            "00012.5000",
            "-1009.526917",
        ];
        for c in cases {
            let want: f64 = c.parse().unwrap();
            let got = parse_cell(c.as_bytes()).unwrap().unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "{c}");
        }
        // Pseudo-random decimals as TRC writers print them.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = (x % 4_000_000_000) as f64 / 1e6 - 2000.0;
            let s = format!("{v:.6}");
            let want: f64 = s.parse().unwrap();
            assert_eq!(
                parse_cell(s.as_bytes()).unwrap().unwrap().to_bits(),
                want.to_bits()
            );
        }
        for bad in ["x", "1.2.3", "1e", "--1", "e5", ".", "1,5"] {
            assert!(parse_cell(bad.as_bytes()).is_err(), "{bad}");
        }
        for nan in ["NaN", "nan", "NAN", "-nan", "  NaN", ""] {
            assert_eq!(parse_cell(nan.as_bytes()), Ok(None), "{nan:?}");
        }
    }

    #[test]
    fn numbers_are_written_with_twelve_significant_digits() {
        let s = |v: f64| {
            let mut b = Vec::new();
            push_significant(&mut b, v);
            String::from_utf8(b).unwrap()
        };
        assert_eq!(s(246.329), "246.329");
        assert_eq!(s(-0.0517), "-0.0517");
        assert_eq!(s(0.0), "0");
        assert_eq!(s(-0.0), "0");
        assert_eq!(s(1000.0), "1000");
        assert_eq!(s(0.001), "0.001");
        assert_eq!(s(0.246329 * 1000.0), "246.329");
        assert_eq!(s(1.0 / 3.0), "0.333333333333");
        assert_eq!(s(-1234.56789012345), "-1234.56789012");
        assert_eq!(s(1.5e-5), "1.5e-5");
        assert_eq!(s(-1e-7 * 1000.0), "-1e-4");
        assert_eq!(s(2e15), "2e15");
        let mut x: u64 = 12345;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x) % 1e6;
            if !v.is_finite() {
                continue;
            }
            let back: f64 = s(v).parse().unwrap();
            assert!(
                (back - v).abs() <= 5e-12 * v.abs(),
                "{v} written as {}",
                s(v)
            );
        }
    }

    #[test]
    fn write_then_read_round_trips() {
        let labels = vec!["A".to_string(), "B, with comma".to_string()];
        let mut m = Markers::new(labels, 4).unwrap();
        m.set(0, 0, Some(Vector3::new(0.246329, -0.029647, 1.5)));
        m.set(1, 1, Some(Vector3::new(-1e-7, 12.345678901234, 0.0)));
        m.set(3, 0, Some(Vector3::new(1.0 / 3.0, 2.0 / 3.0, -1.0)));
        let mut t = Trial::from_markers(m, 119.88012);
        t.first_frame = 23;
        for units in [LengthUnit::Mm, LengthUnit::M, LengthUnit::Cm] {
            t.units = units;
            let mut buf = Vec::new();
            write_to(&mut buf, &t, "x.trc").unwrap();
            let (r, w) = parse(&buf, p()).unwrap();
            assert!(w.is_empty(), "{w:?}");
            assert_eq!(r.units, units);
            assert_eq!(r.first_frame, 23);
            assert_eq!(r.point_rate_hz, 119.88012);
            assert_eq!(r.markers.labels(), t.markers.labels());
            for f in 0..4 {
                for k in 0..2 {
                    match (t.markers.get(f, k), r.markers.get(f, k)) {
                        (None, None) => {}
                        (Some(a), Some(b)) => {
                            assert!((a - b).norm() <= 1e-11 * a.norm().max(1e-3), "{a} {b}")
                        }
                        (a, b) => panic!("frame {f} marker {k}: {a:?} vs {b:?}"),
                    }
                }
            }
        }
        let text = {
            let mut buf = Vec::new();
            t.units = LengthUnit::Mm;
            write_to(&mut buf, &t, "x.trc").unwrap();
            String::from_utf8(buf).unwrap()
        };
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "PathFileType\t4\t(X/Y/Z)\tx.trc");
        assert_eq!(lines[2], "119.88012\t119.88012\t4\t2\tmm\t119.88012\t23\t4");
        assert_eq!(lines[3], "Frame#\tTime\tA\t\t\tB, with comma\t\t");
        assert_eq!(lines[4], "\t\tX1\tY1\tZ1\tX2\tY2\tZ2");
        assert_eq!(lines[5], "");
        assert_eq!(lines[6], "23\t0\t246.329\t-29.647\t1500\t\t\t");
        // 1 / 119.88012 is 0.00834166665832499973... exactly: 12 digits end in 2 (rounding
        // the scaled product, 834166665832.5, would give 3). 119.88012 Hz makes such near-ties.
        assert_eq!(
            lines[7],
            "24\t0.00834166665832\t\t\t\t-1e-4\t12345.6789012\t0"
        );
        // 2 / 119.88012 is 0.01668333331664999946... exactly (the scaled product rounds to
        // 166833333166.5, which is not the value).
        assert_eq!(lines[8], "25\t0.0166833333166\t\t\t\t\t\t");
    }

    #[test]
    fn refuses_to_write_empty_trials() {
        let t = Trial::from_markers(Markers::new(vec!["A".into()], 0).unwrap(), 100.0);
        assert!(write_to(&mut Vec::new(), &t, "x").is_err());
        let t = Trial::from_markers(Markers::new(vec!["A".into()], 1).unwrap(), f64::NAN);
        assert!(write_to(&mut Vec::new(), &t, "x").is_err());
    }
}
