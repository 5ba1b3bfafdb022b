//! `linkfit convert IN OUT`: C3D or TRC in; C3D, TRC or CSV out, chosen by OUT's extension.
//!
//! Refuses an output that is the input (same path, symbolic or hard link), an output that is a
//! directory, and unknown extensions, before reading anything.

use std::path::{Path, PathBuf};

use linkfit::io::{self, FileKind};
use linkfit::Trial;

/// Arguments of `linkfit convert`.
#[derive(clap::Args)]
pub struct Args {
    /// The input file (.c3d or .trc).
    pub input: PathBuf,
    /// The output file (.c3d, .trc or .csv); replaced if it exists.
    pub output: PathBuf,
}

/// Runs `linkfit convert`.
pub fn run(args: Args) -> anyhow::Result<()> {
    check_input(&args.input)?;
    FileKind::from_path(&args.input)?;
    let out_kind = FileKind::from_path(&args.output)?;
    if args.output.is_dir() {
        anyhow::bail!(
            "{}: is a directory; give an output file name",
            args.output.display()
        );
    }
    if let Some(dir) = args.output.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(
                io::Error::new(&args.output, io::ErrorKind::NoFolder(dir.to_path_buf())).into(),
            );
        }
    }
    if same_file(&args.input, &args.output) {
        anyhow::bail!(
            "{}: the output is the input file; refusing to overwrite it",
            args.output.display()
        );
    }
    let (trial, warnings) = read_input(&args.input)?;
    for w in &warnings {
        eprintln!("warning: {}: {w}", args.input.display());
    }
    io::write_trial(&args.output, &trial)?;
    let kind = match out_kind {
        FileKind::C3d => "C3D",
        FileKind::Trc => "TRC",
        FileKind::Csv => "CSV",
    };
    let unit = if out_kind == FileKind::Csv {
        "m".to_string()
    } else {
        trial.units.to_string()
    };
    crate::inspect::print_stdout(&format!(
        "wrote {} ({kind}, {unit}): {} markers × {} frames at {} Hz\n",
        args.output.display(),
        trial.markers.n_markers(),
        trial.n_frames(),
        trial.point_rate_hz
    ))
}

/// Checks that `path` names an existing file (not a directory), with a clear message.
fn check_input(path: &Path) -> anyhow::Result<()> {
    match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            anyhow::bail!("{}: no such file", path.display())
        }
        Err(e) => anyhow::bail!("{}: {e}", path.display()),
        Ok(m) if m.is_dir() => anyhow::bail!("{}: is a directory, not a file", path.display()),
        Ok(_) => Ok(()),
    }
}

/// Reads a C3D or TRC file, with the reader's warnings.
pub fn read_input(path: &Path) -> anyhow::Result<(Trial, Vec<String>)> {
    let rec = read_recording(path)?;
    Ok((rec.trial, rec.warnings))
}

/// Reads a C3D or TRC file: the trial, its format's detail and the reader's warnings.
pub fn read_recording(path: &Path) -> anyhow::Result<io::Recording> {
    check_input(path)?;
    // The reader of `linkfit fit`, so that one cause gets one message in every command.
    Ok(linkfit::pipeline::read_recording(path)?)
}

/// Whether `a` and `b` name the same file (after resolving links; by device and inode on Unix).
fn same_file(a: &Path, b: &Path) -> bool {
    let (Ok(ca), Ok(cb)) = (a.canonicalize(), b.canonicalize()) else {
        return false;
    };
    if ca == cb {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (std::fs::metadata(&ca), std::fs::metadata(&cb)) {
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
    }
    false
}
