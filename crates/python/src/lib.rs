//! # linkfit-python — linkfit for Python
//!
//! The extension module `linkfit._linkfit` behind the `linkfit` Python package (its Python
//! side, `linkfit.dask` and the type stubs are in the repository's `python/` folder; maturin
//! builds both from `pyproject.toml`). A thin layer: every function here calls the library
//! ([`linkfit_app::pipeline`], [`linkfit_app::batch`], [`linkfit_core`]) that the command line
//! calls, so Python and `linkfit fit` give the same numbers, files and messages.
//!
//! - [`trial`]: `linkfit.read` and `linkfit.Trial`, a recording as NumPy arrays (metres, NaN
//!   for missing);
//! - [`fit`](mod@fit): `linkfit.fit` and `linkfit.Fit`;
//! - [`subject`]: `linkfit.calibrate` and `linkfit.Subject`, the subject file of
//!   `linkfit calibrate`;
//! - [`cycles_state`]: a trial's gait cycles as bytes, from a Dask worker to the client that
//!   pools them;
//! - [`errors`]: linkfit's errors as Python exceptions.
//!
//! `Trial`, `Fit` and `Subject` pickle: a trial whole, a subject as its file's text, a fit as
//! the call that made it (fitted again on unpickling, and checked against its summary).
//!
//! Long work (reading, fitting, writing) runs with the GIL released, so Python threads (and
//! Dask's threaded workers) fit trials in parallel.

use std::path::PathBuf;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use linkfit_app::batch;
use linkfit_core::simulate::{simulate as simulate_walk, SimOptions};

pub mod cycles_state;
pub mod errors;
pub mod fit;
pub mod subject;
pub mod trial;

use fit::{Options, PyFit};
use trial::PyTrial;

/// read(path) -> Trial
///
/// Reads a C3D or TRC file: marker positions in metres (NaN for missing samples, the file's
/// units and `POINT:SCALE` honoured), labels, rate, first frame, analog channels, force
/// platforms and events. Raises `linkfit.TrialNotFoundError` (a `FileNotFoundError`) for a
/// missing file and `linkfit.ReadError` for one that is not a trial or is damaged, with the
/// message of `linkfit`.
#[pyfunction]
fn read(py: Python<'_>, path: PathBuf) -> PyResult<PyTrial> {
    let rec = py
        .detach(|| linkfit_app::pipeline::read_recording(&path))
        .map_err(|e| errors::io(py, &e))?;
    PyTrial::from_trial(py, rec.trial, rec.c3d, rec.warnings)
}

/// fit(trial, model="paper-right-leg", **options) -> Fit
///
/// Fits `model` (a built-in's name, see `models()`, or a model file) to `trial` (a
/// `linkfit.Trial` or a trial file's path) as `linkfit fit` does: label renaming, static
/// calibration, conditioning, Steps 1–3, v-markers, and inverse dynamics when asked. Options
/// (all keyword, all optional): `frames` ('triad' | 'cluster'), `static` (a path or a Trial),
/// `map` (a label map file), `angles` ('xyz' | 'isb'), `tentative` (bool), `fill_gaps`
/// (frames), `lowpass` (Hz), `cluster_tolerance_mm`, `dynamics` (bool) with `mass` (kg),
/// `grf`, `grf_setup`, `plates` ({plate: side}), `moments_in` ('proximal' | 'distal' | 'jcs' |
/// 'lab'); the global solver: `solver` ('per-segment' | 'global'), `compare_solvers` (bool),
/// `max_iterations` (per frame), `marker_positions` ('trial' | 'static'); gait cycles: `events`
/// ('auto' | 'file' | 'plates' | 'kinematics' | 'none'), `event_threshold` (N); subject
/// calibration: `subject` (a subject file, or a `linkfit.Subject` read from or written to one:
/// segments framed by its clusters, its calibrated centres), `refit` (bool: refine those centres
/// with this trial, the file as the prior), `regression_prior` (bool); the conventional model's
/// measurements: `subject_params` (a dict `{"LLegLength": 880.0, ...}` of Plug-in Gait names,
/// lengths in mm, angles in degrees, mass in kg, over the C3D's PROCESSING values). The GIL is
/// released while it runs. The Fit keeps the trial it was given (for pickling).
#[pyfunction(name = "fit")]
#[pyo3(signature = (trial, model = "paper-right-leg", **options))]
fn fit_trial(
    py: Python<'_>,
    trial: &Bound<'_, PyAny>,
    model: &str,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyFit> {
    let opts = Options::parse(py, model, options)?;
    let input = fit::input_of(py, trial)?;
    let fitted = py
        .detach(|| fit::run(input, &opts))
        .map_err(|e| e.into_py(py))?;
    // Files by their absolute paths, so that a pickled fit unpickles in another directory.
    let absolute = |obj: &Bound<'_, PyAny>| -> PyResult<Option<String>> {
        if obj.cast::<PyTrial>().is_ok() || obj.cast::<subject::PySubject>().is_ok() {
            return Ok(None);
        }
        Ok(obj
            .extract::<PathBuf>()
            .ok()
            .and_then(|p| std::path::absolute(p).ok())
            .map(|p| p.display().to_string()))
    };
    let input = match absolute(trial)? {
        Some(p) => p.into_pyobject(py)?.into_any().unbind(),
        None => trial.clone().unbind(),
    };
    let copy = match options {
        Some(d) => {
            let c = d.copy()?;
            for key in ["static", "map", "grf", "grf_setup", "subject"] {
                if let Some(v) = c.get_item(key)? {
                    if let Some(p) = absolute(&v)? {
                        c.set_item(key, p)?;
                    }
                }
            }
            Some(c.unbind())
        }
        None => None,
    };
    let model_path = std::path::Path::new(model);
    let model = match model_path
        .is_file()
        .then(|| std::path::absolute(model_path))
    {
        Some(Ok(p)) => p.display().to_string(),
        _ => model.to_string(),
    };
    let origin = fit::Origin {
        input,
        model,
        options: copy,
    };
    Ok(PyFit {
        inner: std::sync::Arc::new(fitted),
        origin: Some(origin),
    })
}

/// _fit_from_state(trial, model, options, summary) -> Fit
///
/// The inverse of `Fit.__reduce__`: fits again, and raises ValueError when the summary is not
/// the pickled one (an input changed or is missing).
#[pyfunction]
fn _fit_from_state(
    py: Python<'_>,
    trial: &Bound<'_, PyAny>,
    model: &str,
    options: &Bound<'_, PyDict>,
    summary: &str,
) -> PyResult<PyFit> {
    let f = fit_trial(py, trial, model, Some(options))?;
    let again = serde_json::to_string(&linkfit_app::pipeline::summary_json(&f.inner))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    if again != summary {
        let version = |text: &str| {
            serde_json::from_str::<serde_json::Value>(text)
                .ok()
                .and_then(|v| {
                    v.get("linkfit_version")
                        .and_then(|v| v.as_str())
                        .map(String::from)
                })
        };
        if let (Some(was), Some(now)) = (version(summary), version(&again)) {
            if was != now {
                return Err(PyValueError::new_err(format!(
                    "unpickling a linkfit.Fit: it was made by linkfit {was}, this is linkfit {now}; fit the trial again with this version"
                )));
            }
        }
        let what = if trial.cast::<PyTrial>().is_ok() {
            "the trial in memory".to_string()
        } else {
            format!("the trial file {}", trial.str()?)
        };
        return Err(PyValueError::new_err(format!(
            "unpickling a linkfit.Fit: fitting {what} again with model {model} gives another summary than the one pickled; an input (the trial, its static trial, subject file, label map or force files) changed since the fit"
        )));
    }
    Ok(f)
}

/// skin(trial, model, segment, markers=None, amplitude=0.01, frequency=None, rank=False,
///      map=None, static=None) -> dict
///
/// The skin-motion sensitivity of `segment` (the paper's Sec. III-B, Fig. 4), as
/// `linkfit skin`: each of the segment frame's markers (or `markers`) displaced by
/// `amplitude * sin(2 pi f t)` (m; `frequency` Hz, default one cycle over the trial) along each
/// local axis, and the Euler-angle differences of the posture. Returns the content of
/// `skin.json` (grid of maxima and sensitivities in degrees, and the marker-placement
/// `ranking` of the segment, or of every segment with `rank=True`), with `time` (s) and
/// `series`: a dict `'<marker>_<axis>'` → `(frames, 3)` array of (phi, theta, psi) differences
/// in degrees, NaN where undefined.
#[pyfunction]
#[pyo3(signature = (trial, model, segment, markers = None, amplitude = 0.01, frequency = None, rank = false, map = None, static_trial = None))]
#[allow(clippy::too_many_arguments)]
fn skin<'py>(
    py: Python<'py>,
    trial: &Bound<'py, PyAny>,
    model: &str,
    segment: String,
    markers: Option<Vec<String>>,
    amplitude: f64,
    frequency: Option<f64>,
    rank: bool,
    map: Option<&Bound<'py, PyAny>>,
    static_trial: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    use linkfit_core::skin::{
        analyse_fitted, local_frames, rank_model, rank_segment, RankOptions, SkinError, SkinOptions,
    };
    let kw = PyDict::new(py);
    if let Some(m) = map {
        kw.set_item("map", m)?;
    }
    if let Some(s) = static_trial {
        kw.set_item("static", s)?;
    }
    let opts = Options::parse(py, model, Some(&kw))?;
    let input = fit::input_of(py, trial)?;
    enum Failure {
        Fit(fit::Failure),
        Skin(SkinError),
    }
    let sopts = SkinOptions {
        amplitude_m: amplitude,
        frequency_hz: frequency,
        ..SkinOptions::default()
    };
    let out = py.detach(|| {
        let fitted = fit::run(input, &opts).map_err(Failure::Fit)?;
        let (trial, model) = (&fitted.trial, &fitted.model);
        let analysis =
            analyse_fitted(&fitted, &segment, markers.as_deref(), &sopts).map_err(Failure::Skin)?;
        let seg = model
            .segment_index(&segment)
            .ok_or_else(|| SkinError::UnknownSegment {
                model: model.name.clone(),
                segment: segment.clone(),
                known: model.segments.iter().map(|s| s.name.clone()).collect(),
            })
            .map_err(Failure::Skin)?;
        let locals = local_frames(model, fitted.kinematics.as_ref());
        let ranking = if rank {
            rank_model(trial, model, &locals, &RankOptions::default())
        } else {
            rank_segment(trial, model, seg, &locals[seg], &RankOptions::default()).map(|r| vec![r])
        }
        .map_err(Failure::Skin)?;
        let json = linkfit_products::skin::output::summary_json(&analysis, &ranking);
        Ok((analysis, json))
    });
    let (analysis, json) = match out {
        Ok(v) => v,
        Err(Failure::Fit(e)) => return Err(e.into_py(py)),
        Err(Failure::Skin(e)) => {
            return Err(errors::raise(py, errors::Kind::Fit, errors::advised(&e)))
        }
    };
    let text = serde_json::to_string(&json).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let d = py.import("json")?.call_method1("loads", (text,))?;
    d.set_item("time", PyArray1::from_vec(py, analysis.time_s.clone()))?;
    let series = PyDict::new(py);
    for c in &analysis.cells {
        let n = c.errors_deg.len();
        let flat: Vec<f64> = c
            .errors_deg
            .iter()
            .flat_map(|e| e.unwrap_or([f64::NAN; 3]))
            .collect();
        series.set_item(
            format!("{}_{}", c.marker, c.axis.as_str()),
            PyArray1::from_vec(py, flat).reshape([n, 3])?,
        )?;
    }
    d.set_item("series", series)?;
    Ok(d)
}

/// simulate(frames=1200, rate=300.0, noise_mm=0.0, artefact_mm=0.0, gaps=0, gap_frames=30,
///          seed=1, yaw_deg=0.0, contact=False, mass=75.0, plate_noise_n=0.0) -> (Trial, dict)
///
/// A synthetic walk of `paper-right-leg` with known geometry, as `linkfit simulate`: the trial
/// (markers under the paper's names) and its ground truth (the JSON that `--truth` writes;
/// with `contact=True` also stepping on force platforms, and the truth's `contact`).
#[pyfunction]
#[pyo3(signature = (frames = 1200, rate = 300.0, noise_mm = 0.0, artefact_mm = 0.0, gaps = 0, gap_frames = 30, seed = 1, yaw_deg = 0.0, contact = false, mass = 75.0, plate_noise_n = 0.0))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    frames: usize,
    rate: f64,
    noise_mm: f64,
    artefact_mm: f64,
    gaps: usize,
    gap_frames: usize,
    seed: u64,
    yaw_deg: f64,
    contact: bool,
    mass: f64,
    plate_noise_n: f64,
) -> PyResult<(PyTrial, Bound<'_, PyAny>)> {
    use linkfit_core::simulate::contact::{simulate_contact, ContactOptions};
    let opts = SimOptions {
        frames,
        rate_hz: rate,
        seed,
        noise_sd_m: noise_mm * 1e-3,
        artefact_m: artefact_mm * 1e-3,
        gaps,
        gap_frames,
        yaw_deg,
        ..SimOptions::default()
    };
    let made = py.detach(|| -> Result<_, String> {
        if contact {
            let c = simulate_contact(&ContactOptions {
                walk: opts.clone(),
                body_mass_kg: mass,
                channel_noise_n: plate_noise_n,
                ..Default::default()
            })
            .map_err(|e| errors::message(&e))?;
            let mut truth = serde_json::to_value(&c.walk).map_err(|e| e.to_string())?;
            if let Some(o) = truth.as_object_mut() {
                o.insert(
                    "contact".into(),
                    serde_json::to_value(&c.contact).map_err(|e| e.to_string())?,
                );
            }
            Ok((c.trial, truth.to_string()))
        } else {
            let sim = simulate_walk(&opts).map_err(|e| errors::message(&e))?;
            let truth = serde_json::to_string(&sim.truth).map_err(|e| e.to_string())?;
            Ok((sim.trial, truth))
        }
    });
    let (trial, truth) = made.map_err(PyValueError::new_err)?;
    let truth = py.import("json")?.call_method1("loads", (truth,))?;
    Ok((PyTrial::from_trial(py, trial, None, Vec::new())?, truth))
}

/// models() -> list[dict]
///
/// The built-in models, as `linkfit models` lists them: dicts with `name`, `description`,
/// `segments` (`name`, `parent`, `markers`, `frame`: 'triad' or 'cluster') and `joints`
/// (`name`, `parent`, `child`) and `toml`, the model as shipped.
#[pyfunction]
fn models(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    use linkfit_data::model::{builtin, FrameMethod};
    let list = PyList::empty(py);
    for name in builtin::names() {
        let m = linkfit_data::model::load(name).map_err(|e| errors::model(py, &e))?;
        let d = PyDict::new(py);
        d.set_item("name", &m.name)?;
        d.set_item("description", &m.description)?;
        let segs = PyList::empty(py);
        for s in &m.segments {
            let sd = PyDict::new(py);
            sd.set_item("name", &s.name)?;
            sd.set_item("parent", s.parent.map(|p| m.segments[p].name.clone()))?;
            sd.set_item("markers", s.markers.clone())?;
            sd.set_item(
                "frame",
                match &s.frame {
                    FrameMethod::Triad(_) => "triad",
                    FrameMethod::Cluster => "cluster",
                },
            )?;
            segs.append(sd)?;
        }
        d.set_item("segments", segs)?;
        let joints = PyList::empty(py);
        for j in &m.joints {
            let jd = PyDict::new(py);
            jd.set_item("name", &j.name)?;
            jd.set_item("parent", &m.segments[j.parent].name)?;
            jd.set_item("child", &m.segments[j.child].name)?;
            joints.append(jd)?;
        }
        d.set_item("joints", joints)?;
        d.set_item("toml", builtin::source(name))?;
        list.append(d)?;
    }
    Ok(list)
}

/// _batch_plan(paths, out, force, extra_inputs) -> (inputs, folders, repeated)
///
/// The trials that `paths` name (files, folders searched recursively, `@list` files), with
/// their output folders under `out`, after `out` was checked (never an input nor holding one;
/// refused when not empty unless `force`, which removes only linkfit's earlier outputs): the
/// first half of `linkfit fit DIR... --out OUT`. A file named more than once is planned once
/// and listed in `repeated`.
#[pyfunction]
fn _batch_plan(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    out: PathBuf,
    force: bool,
    extra_inputs: Vec<PathBuf>,
) -> PyResult<(Vec<String>, Vec<String>, Vec<String>)> {
    let plan = py.detach(|| -> Result<_, batch::BatchError> {
        let (inputs, repeated) = batch::collect_inputs_with_repeats(&paths)?;
        let mut all = inputs.clone();
        all.extend(extra_inputs);
        batch::prepare_output(&out, &all, force)?;
        let folders = batch::output_folders(&inputs, &out);
        Ok((inputs, folders, repeated))
    });
    let (inputs, folders, repeated) = plan.map_err(|e| errors::batch(py, &e))?;
    let text = |v: Vec<PathBuf>| v.into_iter().map(|p| p.display().to_string()).collect();
    Ok((text(inputs), text(folders), text(repeated)))
}

/// _batch_trial(input, output, model, options) -> (dict, bytes | None)
///
/// Fits one trial into its output folder as a batch of `linkfit fit` does, and returns its
/// entry of `batch.json` (`input`, `output`, `status`, `error` when failed, `frames`,
/// `seconds`) and its gait cycles for pooling (bytes, or None without cycles). A failed trial
/// is an entry, not an exception.
#[pyfunction]
#[pyo3(signature = (input, output, model, options = None))]
fn _batch_trial<'py>(
    py: Python<'py>,
    input: PathBuf,
    output: PathBuf,
    model: &str,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Bound<'py, PyAny>, Option<Bound<'py, pyo3::types::PyBytes>>)> {
    let opts = Options::parse(py, model, options)?;
    fit::batch_record(py, input, output, &opts)
}

/// _check_options(model, options)
///
/// Raises what a fit with `model` and `options` would raise before reading any trial: a model
/// that cannot be loaded, an unknown option or value.
#[pyfunction]
#[pyo3(signature = (model, options = None))]
fn _check_options(
    py: Python<'_>,
    model: &str,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    Options::parse(py, model, options)?;
    linkfit_data::model::load(model).map_err(|e| errors::model(py, &e))?;
    Ok(())
}

/// _write_batch_summary(out, model, records, cycles, seconds) -> dict
///
/// Writes `out/batch.json` of the records (in input order), atomically, with the gait cycles of
/// each subject folder pooled from `cycles` (one entry per record, as `_batch_trial` returns
/// them) as `linkfit fit DIR...` pools them; returns the content of `batch.json`.
#[pyfunction]
fn _write_batch_summary<'py>(
    py: Python<'py>,
    out: PathBuf,
    model: &str,
    records: &Bound<'py, PyList>,
    cycles: &Bound<'py, PyList>,
    seconds: f64,
) -> PyResult<Bound<'py, PyAny>> {
    fit::write_batch_summary(py, out, model, records, cycles, seconds)
}

/// The extension module.
#[pymodule]
fn _linkfit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyTrial>()?;
    m.add_class::<PyFit>()?;
    m.add_class::<subject::PySubject>()?;
    m.add_function(wrap_pyfunction!(subject::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(subject::_subject_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(trial::_trial_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(_fit_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(fit_trial, m)?)?;
    m.add_function(wrap_pyfunction!(skin, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(models, m)?)?;
    m.add_function(wrap_pyfunction!(_batch_plan, m)?)?;
    m.add_function(wrap_pyfunction!(_batch_trial, m)?)?;
    m.add_function(wrap_pyfunction!(_write_batch_summary, m)?)?;
    m.add_function(wrap_pyfunction!(_check_options, m)?)?;
    Ok(())
}
