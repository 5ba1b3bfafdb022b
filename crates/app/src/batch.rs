//! Whole archives: fitting many trials at once, in parallel, each into its own output folder,
//! with a summary of what happened to every trial.
//!
//! - [`collect_inputs`] turns the command line's trial arguments into a list of trial files:
//!   a file is taken as is, a folder is searched recursively for `*.c3d` and `*.trc` (any
//!   case; files named like linkfit's own outputs, such as `joint_centres.trc`, are skipped),
//!   and `@list.txt` reads one path per line (blank lines and lines starting with `#`
//!   are skipped; relative paths are relative to the list's folder).
//! - [`output_folders`] names each trial's output folder after the file's stem, adding `-2`,
//!   `-3`... in input order when two trials share a stem (compared without case, so that the
//!   folders stay distinct on case-insensitive file systems).
//! - [`prepare_output`] keeps outputs safe: the output folder may not be an input file nor
//!   contain one; a folder that already holds files is refused unless `force`, and then only
//!   linkfit's own output files ([`KNOWN_OUTPUTS`], `batch.json` and trial folders holding only
//!   those) are removed before the run, so a new run's files are never mixed with an earlier
//!   run's. Files linkfit does not know are never deleted.
//! - [`fit_batch`] fits every trial on rayon's thread pool (every core, or the pool the caller
//!   installs), calls a progress callback after each trial, and writes `batch.json`
//!   ([`BatchSummary`]) atomically. One bad trial never stops the others: its error message is
//!   its entry in the summary.
//! - Gait cycles are pooled per subject folder (the folder that holds the trial files): every
//!   cycle of every trial of the folder that has cycles, their mean and SD curves and
//!   spatio-temporal parameters ([`linkfit_core::cycles::pool()`]), as a clinical report pools
//!   the strides of several walks. `batch.json` lists each subject's pooled means and SDs under
//!   `subjects`, and `OUT/pooled-<folder>/report.html` shows them (left and right cycles, mean
//!   ± SD, the spatio-temporal table).
//!
//! Inputs are only ever read.

use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;

use crate::pipeline::{FitRequest, PipelineError};
use linkfit_core::cycles::GaitCycles;
use linkfit_core::estimate::Fit;
use linkfit_data::model::labels::LabelMap;
use linkfit_data::Model;
use linkfit_io::{Error, ErrorKind};

/// The files a fit writes into its output folder, and the report and exports that may sit
/// beside them ([`linkfit_products::output::names`], the list the writers use).
/// [`prepare_output`] with `force` removes exactly these (and `batch.json`).
pub const KNOWN_OUTPUTS: &[&str] = &linkfit_products::output::names::ALL;

/// The name of the batch summary in the batch's output folder.
pub const SUMMARY_FILE: &str = "batch.json";

/// What a batch fit does besides fitting.
#[derive(Debug, Clone, Default)]
pub struct BatchOptions {
    /// The request every trial is fitted with; its `trial` is replaced by each input, and it is
    /// recorded (with that trial) in each output folder's `summary.json`.
    pub request: FitRequest,
    /// A label map applied to every trial.
    pub map: Option<LabelMap>,
    /// A static trial for landmark calibration, applied to every trial.
    pub static_trial: Option<linkfit_data::Trial>,
}

/// The outcome of one trial of a batch.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrialResult {
    /// The trial file, as given.
    pub input: PathBuf,
    /// Its output folder.
    pub output: PathBuf,
    /// `"ok"` or `"failed"`.
    pub status: &'static str,
    /// The error message when the trial failed (names the file and what to do).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The error itself, when reading or fitting the trial failed (not writing it), for a
    /// caller that adds its own advice (the command line names the flag to use).
    #[serde(skip)]
    pub cause: Option<Arc<PipelineError>>,
    /// Frames in the trial (0 when it could not be read).
    pub frames: usize,
    /// Wall time of this trial: read, fit and write (s).
    pub seconds: f64,
}

impl TrialResult {
    /// Whether the trial was fitted and written.
    pub fn is_ok(&self) -> bool {
        self.error.is_none()
    }
}

/// What `batch.json` holds: one entry per trial, in input order.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BatchSummary {
    /// The model fitted.
    pub model: String,
    /// Trials fitted and written.
    pub ok: usize,
    /// Trials that failed.
    pub failed: usize,
    /// Wall time of the whole batch (s).
    pub seconds: f64,
    /// One entry per trial.
    pub trials: Vec<TrialResult>,
    /// Gait cycles pooled per subject folder (folders whose trials gave cycles).
    pub subjects: Vec<SubjectPool>,
}

/// The gait cycles of one subject folder's trials, pooled (`batch.json`'s `subjects`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct SubjectPool {
    /// The folder holding the trial files.
    pub folder: PathBuf,
    /// The trials pooled (those of the folder that gave gait cycles), in input order.
    pub trials: Vec<PathBuf>,
    /// The pooled report (`OUT/pooled-<folder>/report.html`).
    pub report: PathBuf,
    /// Right side: cycles, and the mean and SD of each spatio-temporal parameter.
    pub right: PooledParams,
    /// Left side.
    pub left: PooledParams,
}

/// One side's pooled spatio-temporal parameters (names as in `cycles.json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct PooledParams {
    /// Cycles pooled.
    pub cycles: usize,
    /// Mean per parameter (`null` where no cycle measured it).
    pub mean: std::collections::BTreeMap<&'static str, Option<f64>>,
    /// Sample SD per parameter (`null` below two cycles).
    pub sd: std::collections::BTreeMap<&'static str, Option<f64>>,
}

impl PooledParams {
    fn of(s: &linkfit_core::cycles::PooledSide) -> PooledParams {
        let names = linkfit_core::cycles::spatiotemporal::NAMES;
        PooledParams {
            cycles: s.cycles.len(),
            mean: names.iter().copied().zip(s.params_mean).collect(),
            sd: names.iter().copied().zip(s.params_sd).collect(),
        }
    }
}

/// Why a batch could not start (a single trial's failure is not one of these: it is recorded in
/// the summary).
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// An input argument names nothing readable, or a folder or list holds no trial.
    #[error("{}: {msg}", path.display())]
    Input {
        /// The argument.
        path: PathBuf,
        /// What is wrong and what to do.
        msg: String,
    },
    /// The output folder is one of the inputs.
    #[error("{}: the output folder is the input file; the outputs need a folder of their own", path.display())]
    OutputIsInput {
        /// The output folder.
        path: PathBuf,
    },
    /// The output folder contains one of the inputs.
    #[error("{}: the output folder contains the input {}; the outputs need a folder outside the inputs (inputs are never written into)", path.display(), input.display())]
    OutputHoldsInput {
        /// The output folder.
        path: PathBuf,
        /// The input inside it.
        input: PathBuf,
    },
    /// The output folder is an existing file.
    #[error("{}: exists and is a file, not a folder; the outputs need a folder", path.display())]
    OutputIsFile {
        /// The output folder.
        path: PathBuf,
    },
    /// The output folder already holds files, and replacing linkfit's earlier outputs there was
    /// not asked for.
    #[error("{}: the output folder is not empty ({}); a new run's files would mix with these: replace linkfit's earlier outputs there, or choose another folder", path.display(), entries.join(", "))]
    OutputNotEmpty {
        /// The output folder.
        path: PathBuf,
        /// Some of what it holds (file names; the last entry may say how many more).
        entries: Vec<String>,
    },
    /// Reading or writing failed.
    #[error(transparent)]
    Io(#[from] Error),
}

/// The trial files named by command-line arguments: files as given, folders searched
/// recursively for `*.c3d` and `*.trc` (sorted by path), `@FILE` lists (see the module
/// documentation). A file named directly is kept whatever its extension (the reader then says
/// what is wrong with it); a folder or list that yields no trial is an error. A file named
/// more than once (twice, or by its folder and by name) is kept once, where it first comes
/// ([`collect_inputs_with_repeats`] says which).
pub fn collect_inputs(args: &[PathBuf]) -> Result<Vec<PathBuf>, BatchError> {
    collect_inputs_with_repeats(args).map(|(inputs, _)| inputs)
}

/// [`collect_inputs`], and the files it kept once although named more than once (as first
/// named), so that a caller can say so: a trial fitted twice would count its cycles twice in
/// its subject's pool.
pub fn collect_inputs_with_repeats(
    args: &[PathBuf],
) -> Result<(Vec<PathBuf>, Vec<PathBuf>), BatchError> {
    let all = named_inputs(args)?;
    // The same file by another path (`./a.c3d`, a folder and the file): compared as the file
    // system resolves them.
    let mut seen: HashMap<PathBuf, usize> = HashMap::new();
    let mut inputs: Vec<PathBuf> = Vec::with_capacity(all.len());
    let mut repeated: Vec<PathBuf> = Vec::new();
    for p in all {
        match seen.entry(resolved(&p)) {
            std::collections::hash_map::Entry::Occupied(first) => {
                let first = &inputs[*first.get()];
                if !repeated.contains(first) {
                    repeated.push(first.clone());
                }
            }
            std::collections::hash_map::Entry::Vacant(slot) => {
                slot.insert(inputs.len());
                inputs.push(p);
            }
        }
    }
    Ok((inputs, repeated))
}

/// Every trial file `args` names, in order, repeats included.
fn named_inputs(args: &[PathBuf]) -> Result<Vec<PathBuf>, BatchError> {
    let mut out = Vec::new();
    for arg in args {
        if let Some(list) = arg.to_str().and_then(|s| s.strip_prefix('@')) {
            let list = Path::new(list);
            let text = std::fs::read_to_string(list).map_err(|e| BatchError::Input {
                path: list.to_path_buf(),
                msg: format!("cannot read the list of trials: {e}"),
            })?;
            let base = list.parent().unwrap_or(Path::new(""));
            let before = out.len();
            for line in text.lines() {
                let l = line.trim();
                if l.is_empty() || l.starts_with('#') {
                    continue;
                }
                let p = Path::new(l);
                out.push(if p.is_absolute() {
                    p.to_path_buf()
                } else {
                    base.join(p)
                });
            }
            if out.len() == before {
                return Err(BatchError::Input {
                    path: list.to_path_buf(),
                    msg: "the list names no trial (one path per line; # starts a comment)".into(),
                });
            }
        } else if arg.is_dir() {
            let mut found = Vec::new();
            walk(arg, &mut found).map_err(|e| BatchError::Input {
                path: arg.clone(),
                msg: format!("cannot search the folder: {e}"),
            })?;
            if found.is_empty() {
                return Err(BatchError::Input {
                    path: arg.clone(),
                    msg: "the folder holds no .c3d or .trc file (searched recursively)".into(),
                });
            }
            found.sort();
            out.extend(found);
        } else {
            out.push(arg.clone());
        }
    }
    Ok(out)
}

fn walk(dir: &Path, found: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let ty = entry.file_type()?;
        let p = entry.path();
        if ty.is_dir() {
            walk(&p, found)?;
        } else if linkfit_io::is_trial_file(&p) && !is_known_output(&p) {
            found.push(p);
        }
    }
    Ok(())
}

/// Whether `p` is named like one of linkfit's own outputs (`joint_centres.trc`...): such files
/// are results of an earlier fit, not trials, and a folder search skips them.
fn is_known_output(p: &Path) -> bool {
    p.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| KNOWN_OUTPUTS.contains(&n))
}

/// The output folder of every trial under `out_dir`: the file's stem, then `-2`, `-3`... for
/// later trials whose stem (compared without case) is already taken.
pub fn output_folders(inputs: &[PathBuf], out_dir: &Path) -> Vec<PathBuf> {
    let mut taken: HashMap<String, usize> = HashMap::new();
    let mut used: std::collections::HashSet<String> = std::collections::HashSet::new();
    inputs
        .iter()
        .map(|p| {
            let stem = p
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .filter(|s| !s.is_empty() && s != "." && s != "..")
                .unwrap_or_else(|| "trial".into());
            let key = stem.to_lowercase();
            let n = taken.entry(key.clone()).or_insert(0);
            let mut name = stem.clone();
            loop {
                *n += 1;
                if *n > 1 {
                    name = format!("{stem}-{n}");
                }
                // `a-2.c3d` given beside two `a.c3d`: skip names already handed out.
                if used.insert(name.to_lowercase()) {
                    break;
                }
            }
            out_dir.join(name)
        })
        .collect()
}

/// `p` made absolute and free of `.` and `..`, following symbolic links as far as the path
/// exists; the empty path (the folder of a file named without one) is the current folder.
fn resolved(p: &Path) -> PathBuf {
    let p = if p.as_os_str().is_empty() {
        Path::new(".")
    } else {
        p
    };
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    // `.` and `..` lexically first, then the longest existing prefix canonicalised (symbolic
    // links), and the rest appended.
    let mut lexical = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::ParentDir => {
                lexical.pop();
            }
            Component::CurDir => {}
            other => lexical.push(other),
        }
    }
    let abs = lexical;
    let mut existing = abs.clone();
    let mut rest = Vec::new();
    while !existing.exists() {
        match (existing.file_name(), existing.parent()) {
            (Some(name), Some(parent)) => {
                rest.push(name.to_os_string());
                existing = parent.to_path_buf();
            }
            _ => break,
        }
    }
    let mut out = existing.canonicalize().unwrap_or(existing);
    for c in rest.into_iter().rev() {
        out.push(c);
    }
    out
}

/// Checks that `out_dir` is safe for a run over `inputs` and clears an earlier run's outputs, or says why it is unsafe:
/// - it may not be one of the inputs, nor contain one (inputs are never written over or
///   removed);
/// - it may not be an existing file;
/// - when it already holds anything: without `force`, an error that lists some of what it holds
///   ([`BatchError::OutputNotEmpty`]); with `force`, linkfit's own outputs of an
///   earlier run are removed ([`KNOWN_OUTPUTS`] and `batch.json` in it, and the same files in
///   its sub-folders, which are removed when that empties them); anything else is left.
///
/// Does not create the folder (the writers do). Returns the paths removed.
pub fn prepare_output(
    out_dir: &Path,
    inputs: &[PathBuf],
    force: bool,
) -> Result<Vec<PathBuf>, BatchError> {
    let path = || out_dir.to_path_buf();
    let out_abs = resolved(out_dir);
    for input in inputs {
        let in_abs = resolved(input);
        if in_abs == out_abs {
            return Err(BatchError::OutputIsInput { path: path() });
        }
        if in_abs.starts_with(&out_abs) {
            return Err(BatchError::OutputHoldsInput {
                path: path(),
                input: input.clone(),
            });
        }
    }
    if out_dir.exists() && !out_dir.is_dir() {
        return Err(BatchError::OutputIsFile { path: path() });
    }
    let mut removed = Vec::new();
    if out_dir.is_dir() {
        let entries = list_dir(out_dir)?;
        if !entries.is_empty() {
            if !force {
                let mut names: Vec<String> = entries
                    .iter()
                    .take(5)
                    .map(|p| p.file_name().unwrap_or_default().to_string_lossy().into())
                    .collect();
                if entries.len() > 5 {
                    names.push(format!("and {} more", entries.len() - 5));
                }
                return Err(BatchError::OutputNotEmpty {
                    path: path(),
                    entries: names,
                });
            }
            remove_known_outputs(out_dir, true, &mut removed)?;
        }
    }
    Ok(removed)
}

fn list_dir(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    let rd = std::fs::read_dir(dir).map_err(|e| Error::new(dir, ErrorKind::Os(e)))?;
    let mut v = Vec::new();
    for e in rd {
        v.push(e.map_err(|e| Error::new(dir, ErrorKind::Os(e)))?.path());
    }
    v.sort();
    Ok(v)
}

fn remove_known_outputs(dir: &Path, top: bool, removed: &mut Vec<PathBuf>) -> Result<(), Error> {
    for p in list_dir(dir)? {
        let name = p.file_name().unwrap_or_default().to_string_lossy();
        let meta = std::fs::symlink_metadata(&p).map_err(|e| Error::new(&p, ErrorKind::Os(e)))?;
        if meta.is_dir() {
            if top {
                remove_known_outputs(&p, false, removed)?;
                // A trial folder emptied of linkfit's files goes too; one holding other
                // files stays.
                if list_dir(&p)?.is_empty() {
                    std::fs::remove_dir(&p).map_err(|e| Error::new(&p, ErrorKind::Os(e)))?;
                    removed.push(p);
                }
            }
        } else if KNOWN_OUTPUTS.contains(&name.as_ref()) || (top && name == SUMMARY_FILE) {
            std::fs::remove_file(&p).map_err(|e| Error::new(&p, ErrorKind::Os(e)))?;
            removed.push(p);
        }
    }
    Ok(())
}

/// Reads, relabels, fits and writes one trial into `out` (created). Returns the fit, its gait
/// cycles and the paths written; the error message names the file and what is wrong.
pub fn fit_one(
    input: &Path,
    model: &Model,
    opts: &BatchOptions,
    out: &Path,
) -> Result<(Fit, Option<GaitCycles>, Vec<PathBuf>), TrialError> {
    let rec = crate::pipeline::read_recording(input).map_err(PipelineError::from)?;
    let req = FitRequest {
        trial: input.display().to_string(),
        ..opts.request.clone()
    };
    // A conventional model, and a model file's virtual points and static offsets, read the
    // subject's measurements from the static trial's C3D parameters too (each trial's own from
    // its file), as a fit of the trial alone does.
    let reads_measurements =
        model.conventional.is_some() || !model.points.is_empty() || model.has_static_offsets();
    let static_c3d = match (reads_measurements, &opts.static_trial, &req.static_trial) {
        (true, Some(_), Some(path)) => {
            crate::pipeline::read_recording(Path::new(path))
                .map_err(PipelineError::from)?
                .c3d
        }
        _ => None,
    };
    let mut fitted = crate::pipeline::run_trial_full(
        &req,
        model.clone(),
        opts.map.as_ref(),
        rec.trial,
        opts.static_trial.clone(),
        rec.c3d.as_ref(),
        static_c3d,
    )?;
    fitted.read_warnings = rec.warnings;
    let written = crate::pipeline::write_outputs(out, &fitted).map_err(|e| TrialError::Write {
        input: input.to_path_buf(),
        error: e.to_string(),
    })?;
    Ok((fitted.fit, fitted.cycles, written))
}

/// Why one trial of a batch failed.
#[derive(Debug, thiserror::Error)]
pub enum TrialError {
    /// Reading or fitting it.
    #[error(transparent)]
    Fit(#[from] PipelineError),
    /// Writing its outputs.
    #[error("writing the fit of {}: {error}", input.display())]
    Write {
        /// The trial file.
        input: PathBuf,
        /// What went wrong.
        error: String,
    },
}

/// Fits every trial of `inputs` with `model`, each into its folder of [`output_folders`] under
/// `out_dir`, in parallel on the current rayon pool; calls `progress` after each trial (from
/// the worker thread, in completion order); writes `out_dir/batch.json`. The output folder
/// must have been made ready with [`prepare_output`].
///
/// Fails only when `batch.json` cannot be written; a failed trial is recorded in the summary.
pub fn fit_batch<P>(
    inputs: &[PathBuf],
    model: &Model,
    opts: &BatchOptions,
    out_dir: &Path,
    progress: P,
) -> Result<BatchSummary, BatchError>
where
    P: Fn(&TrialResult) + Sync,
{
    let t0 = Instant::now();
    let folders = output_folders(inputs, out_dir);
    let (trials, cycles): (Vec<TrialResult>, Vec<Option<GaitCycles>>) = inputs
        .par_iter()
        .zip(folders.par_iter())
        .map(|(input, out)| {
            let (result, cycles) = trial_result(input, model, opts, out);
            progress(&result);
            (result, cycles)
        })
        .unzip();
    std::fs::create_dir_all(out_dir).map_err(|e| Error::new(out_dir, ErrorKind::Os(e)))?;
    let subjects = pool_subjects(inputs, &cycles, &folders, out_dir)?;
    let summary = BatchSummary::new(model, trials, subjects, t0.elapsed().as_secs_f64());
    write_summary(out_dir, &summary)?;
    Ok(summary)
}

/// Fits one trial of a batch into `out` ([`fit_one`]) and says what happened: the entry of
/// `batch.json` for it, and the trial's gait cycles when it has some (for the subjects' pools).
/// A failure is the entry's error message, never a panic or a lost batch.
pub fn trial_result(
    input: &Path,
    model: &Model,
    opts: &BatchOptions,
    out: &Path,
) -> (TrialResult, Option<GaitCycles>) {
    let t = Instant::now();
    let (frames, error, cause, cycles) = match fit_one(input, model, opts, out) {
        Ok((f, c, _)) => (f.n_frames, None, None, c),
        Err(TrialError::Fit(e)) => (0, Some(e.to_string()), Some(Arc::new(e)), None),
        Err(e) => (0, Some(e.to_string()), None, None),
    };
    let result = TrialResult {
        input: input.to_path_buf(),
        output: out.to_path_buf(),
        status: if error.is_none() { "ok" } else { "failed" },
        frames,
        error,
        cause,
        seconds: t.elapsed().as_secs_f64(),
    };
    (result, cycles)
}

impl BatchSummary {
    /// The summary of `trials` (in input order) fitted with `model` in `seconds` of wall time,
    /// with the subjects' pooled cycles.
    pub fn new(
        model: &Model,
        trials: Vec<TrialResult>,
        subjects: Vec<SubjectPool>,
        seconds: f64,
    ) -> BatchSummary {
        let ok = trials.iter().filter(|t| t.is_ok()).count();
        BatchSummary {
            model: model.name.clone(),
            ok,
            failed: trials.len() - ok,
            seconds,
            trials,
            subjects,
        }
    }
}

/// Writes `out_dir/batch.json` (atomically; the folder is created if needed).
pub fn write_summary(out_dir: &Path, summary: &BatchSummary) -> Result<(), BatchError> {
    std::fs::create_dir_all(out_dir).map_err(|e| Error::new(out_dir, ErrorKind::Os(e)))?;
    let path = out_dir.join(SUMMARY_FILE);
    let json = serde_json::to_vec_pretty(summary)
        .map_err(|e| Error::new(&path, ErrorKind::Unwritable(e.to_string())))?;
    linkfit_io::atomic::write_bytes_atomic(&path, &json)?;
    Ok(())
}

/// The gait cycles of each subject folder pooled, and each pool's report written into
/// `out_dir/pooled-<folder name>/report.html` (`-2`, `-3`… when that name is taken by a trial's
/// folder or another subject's). Folders in the order of their first trial. `cycles` has one
/// entry per input (`None` for a trial that failed or gave no cycle), `trial_folders` their
/// output folders ([`output_folders`]). [`fit_batch`] calls it; a front end that fits the
/// trials elsewhere (the Python bindings' Dask tasks) calls it with the cycles they return.
pub fn pool_subjects(
    inputs: &[PathBuf],
    cycles: &[Option<GaitCycles>],
    trial_folders: &[PathBuf],
    out_dir: &Path,
) -> Result<Vec<SubjectPool>, BatchError> {
    // One folder however it is written (`a`, `./a`, the current folder as `` or `.`): grouped
    // as the file system resolves it, named as first given.
    let mut groups: Vec<(PathBuf, PathBuf, Vec<usize>)> = Vec::new();
    for (i, (input, c)) in inputs.iter().zip(cycles).enumerate() {
        if c.is_none() {
            continue;
        }
        let folder = input.parent().map(Path::to_path_buf).unwrap_or_default();
        let key = resolved(&folder);
        match groups.iter_mut().find(|(k, ..)| *k == key) {
            Some((.., v)) => v.push(i),
            None => groups.push((key, folder, vec![i])),
        }
    }
    let mut taken: Vec<String> = trial_folders
        .iter()
        .filter_map(|f| f.file_name())
        .map(|n| n.to_string_lossy().to_lowercase())
        .collect();
    let mut out = Vec::new();
    for (key, folder, idx) in groups {
        let stem = key
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "trials".into());
        let base = format!("pooled-{stem}");
        let mut name = base.clone();
        let mut k = 2;
        while taken.contains(&name.to_lowercase()) {
            name = format!("{base}-{k}");
            k += 1;
        }
        taken.push(name.to_lowercase());
        let list: Vec<&GaitCycles> = idx.iter().filter_map(|&i| cycles[i].as_ref()).collect();
        let pooled = linkfit_core::cycles::pool(&list);
        let trials: Vec<PathBuf> = idx.iter().map(|&i| inputs[i].clone()).collect();
        let g = linkfit_products::report::gait::GaitReport::from_pooled(&pooled);
        let names: Vec<String> = trials
            .iter()
            .map(|t| {
                t.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            })
            .collect();
        let html = linkfit_products::report::gait::render_pooled_html(
            &format!("{stem}: {} walks pooled", trials.len()),
            &g,
            &names,
        );
        let dir = out_dir.join(&name);
        std::fs::create_dir_all(&dir).map_err(|e| Error::new(&dir, ErrorKind::Os(e)))?;
        let report = dir.join(linkfit_products::output::names::REPORT);
        linkfit_io::atomic::write_bytes_atomic(&report, html.as_bytes())?;
        out.push(SubjectPool {
            folder,
            trials,
            report,
            right: PooledParams::of(pooled.side(linkfit_data::model::Side::Right)),
            left: PooledParams::of(pooled.side(linkfit_data::model::Side::Left)),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_stems_get_numbered_folders_without_case_clashes() {
        let inputs: Vec<PathBuf> = [
            "a/walk.c3d",
            "b/walk.c3d",
            "c/WALK.trc",
            "d/walk-2.c3d",
            "run.trc",
        ]
        .iter()
        .map(PathBuf::from)
        .collect();
        let got = output_folders(&inputs, Path::new("out"));
        let names: Vec<String> = got
            .iter()
            .map(|p| p.strip_prefix("out").unwrap().display().to_string())
            .collect();
        assert_eq!(names, ["walk", "walk-2", "WALK-3", "walk-2-2", "run"]);
    }

    #[test]
    fn resolved_paths_drop_dot_dot_beyond_what_exists() {
        let base = std::env::temp_dir();
        let p = base.join("linkfit-no-such-dir/x/../y");
        assert_eq!(
            resolved(&p),
            resolved(&base).join("linkfit-no-such-dir").join("y")
        );
    }
}
