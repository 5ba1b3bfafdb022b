//! Readers and writers: C3D, TRC and CSV in, C3D, TRC and CSV out.
//!
//! Every reader returns a [`Trial`]; every writer takes one. Readers do no estimation, and
//! nothing outside this module knows a file format. Errors are values that name the file and
//! what is wrong in it ([`Error`]); no input, however malformed, makes a reader panic, hang or
//! allocate without bound.
//!
//! Writers never leave half a file behind: they write to a temporary file in the destination's
//! folder and rename it into place ([`atomic::write_atomic`]).

pub mod atomic;
pub mod c3d;
pub mod csv;
pub mod digest;
pub mod grf;
pub mod number;
pub mod rows;
pub mod sniff;
pub mod trc;

use std::path::{Path, PathBuf};

use linkfit_data::trial::Trial;

/// What went wrong reading or writing a file.
#[derive(Debug, thiserror::Error)]
pub enum ErrorKind {
    /// The operating system refused (missing file, permission, a directory...).
    #[error("{0}")]
    Os(#[from] std::io::Error),
    /// The content is not what the format says it should be.
    #[error("{0}")]
    Malformed(String),
    /// A valid file using a feature that linkfit does not handle.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The file name's extension names no format linkfit reads or writes.
    #[error("unknown file type {0:?} (expected .c3d, .trc or .csv)")]
    UnknownExtension(String),
    /// A file given as a trial that is neither C3D nor TRC.
    #[error(
        "not a trial file (linkfit fits .c3d and .trc files; convert other formats to one of \
         them first)"
    )]
    NotATrial,
    /// The trial cannot be written in this format (e.g. no frames, a bad rate).
    #[error("cannot write: {0}")]
    Unwritable(String),
    /// The file is not in the format its extension names: what it looks like instead.
    #[error("{}", wrong_format(expected, found))]
    WrongFormat {
        /// The format the extension names ("C3D", "TRC").
        expected: &'static str,
        /// What the file's first bytes look like.
        found: sniff::Content,
    },
    /// A folder given as a fit's output folder holds no `summary.json` (or does not exist).
    #[error("not a linkfit output folder (it holds no summary.json): fit a trial into it first")]
    NotAnOutputFolder,
    /// The folder a file is to be written in does not exist.
    #[error("the folder {} does not exist (create it first, or write somewhere else)", .0.display())]
    NoFolder(PathBuf),
}

/// "not a C3D file (it starts like a PNG image)"; for a trial of the other format, the rename
/// that fixes it.
fn wrong_format(expected: &str, found: &sniff::Content) -> String {
    use sniff::Content;
    match found {
        Content::C3d(_) if expected != "C3D" => format!(
            "not a {expected} file: it looks like {} (rename it .c3d)",
            found.describe()
        ),
        Content::Trc if expected != "TRC" => format!(
            "not a {expected} file: it looks like {} (rename it .trc)",
            found.describe()
        ),
        _ => format!(
            "not a {expected} file (it starts like {})",
            found.describe()
        ),
    }
}

/// An I/O error naming the file it concerns.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct Error {
    /// The file.
    pub path: PathBuf,
    /// What is wrong.
    pub kind: ErrorKind,
}

impl Error {
    /// An error about `path`.
    pub fn new(path: impl Into<PathBuf>, kind: ErrorKind) -> Error {
        Error {
            path: path.into(),
            kind,
        }
    }

    /// A "malformed content" error about `path`.
    pub fn malformed(path: impl Into<PathBuf>, msg: impl Into<String>) -> Error {
        Error::new(path, ErrorKind::Malformed(msg.into()))
    }
}

/// File formats by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileKind {
    /// `.c3d`
    C3d,
    /// `.trc`
    Trc,
    /// `.csv` (write only)
    Csv,
}

impl FileKind {
    /// The format named by `path`'s extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<FileKind, Error> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "c3d" => Ok(FileKind::C3d),
            "trc" => Ok(FileKind::Trc),
            "csv" => Ok(FileKind::Csv),
            _ => Err(Error::new(path, ErrorKind::UnknownExtension(ext))),
        }
    }
}

/// Whether `path` names a trial file by its extension (`.c3d` or `.trc`, any case).
pub fn is_trial_file(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("c3d") || e.eq_ignore_ascii_case("trc"))
}

/// A trial as read from a file, with what is particular to its format: the C3D parameter
/// section (so that a C3D writer can preserve it). Everything after the readers speaks
/// [`Trial`]; the format's detail stays here, beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The trial.
    pub trial: Trial,
    /// The C3D parameter section, when the file was a C3D.
    pub c3d: Option<c3d::Parameters>,
    /// What the reader had to resolve, one line each: a header or a count that the data
    /// contradict, a frame count read from another parameter than the usual one... Empty for
    /// a file that says what it holds.
    pub warnings: Vec<String>,
}

/// Reads a trial, its format's detail and the reader's warnings from a C3D or TRC file, chosen
/// by extension.
pub fn read(path: impl AsRef<Path>) -> Result<Recording, Error> {
    let path = path.as_ref();
    match FileKind::from_path(path)? {
        FileKind::C3d => c3d::read_recording(path),
        FileKind::Trc => trc::read_with_warnings(path).map(|(trial, warnings)| Recording {
            trial,
            c3d: None,
            warnings,
        }),
        FileKind::Csv => Err(Error::new(
            path,
            ErrorKind::Unsupported("CSV is an output format; read C3D or TRC".into()),
        )),
    }
}

/// Reads a trial from a C3D or TRC file, chosen by extension.
pub fn read_trial(path: impl AsRef<Path>) -> Result<Trial, Error> {
    let path = path.as_ref();
    match FileKind::from_path(path)? {
        FileKind::C3d => c3d::read(path),
        FileKind::Trc => trc::read(path),
        FileKind::Csv => Err(Error::new(
            path,
            ErrorKind::Unsupported("CSV is an output format; read C3D or TRC".into()),
        )),
    }
}

/// Writes a trial as C3D, TRC or CSV, chosen by `path`'s extension, atomically.
pub fn write_trial(path: impl AsRef<Path>, trial: &Trial) -> Result<(), Error> {
    write_with_parameters(path, trial, None)
}

/// [`write_trial`], keeping a C3D parameter section when writing C3D (see
/// [`c3d::write_with_parameters`]).
pub fn write_with_parameters(
    path: impl AsRef<Path>,
    trial: &Trial,
    c3d_parameters: Option<&c3d::Parameters>,
) -> Result<(), Error> {
    let path = path.as_ref();
    match FileKind::from_path(path)? {
        FileKind::C3d => c3d::write_with_parameters(path, trial, c3d_parameters),
        FileKind::Trc => trc::write(path, trial),
        FileKind::Csv => csv::write(path, trial),
    }
}
