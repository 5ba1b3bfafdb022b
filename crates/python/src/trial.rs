//! `linkfit.Trial`: a recording as NumPy arrays.
//!
//! The marker positions are one `(frames, markers, 3)` float64 array in metres (global, lab
//! frame), NaN for a missing sample: the layout of [`linkfit_data::Markers`] (frame-major,
//! `[x, y, z]` per marker), so the reader's buffer becomes the NumPy array without a copy, and
//! an array given to `Trial.from_arrays` that is already C-contiguous float64 is kept as
//! it is (also without a copy). A fit copies the array once into the trial it conditions and
//! fits (the fit fills gaps and filters in place; the caller's array is never written).

use std::sync::Arc;

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayDescrMethods, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use linkfit_data::trial::{Event, Format, Markers, MarkersError, Trial};
use linkfit_io::c3d::Parameters;

/// A recording (see the module documentation).
#[pyclass(module = "linkfit", name = "Trial", frozen)]
pub struct PyTrial {
    /// `(frames, markers, 3)` float64, metres, NaN missing, C-contiguous.
    points: Py<PyArray3<f64>>,
    labels: Vec<String>,
    /// Everything else of the trial (its markers empty).
    meta: Arc<Trial>,
    /// The C3D parameter section, for the fit (body mass) and the C3D export.
    pub c3d: Option<Arc<Parameters>>,
    /// What the reader had to resolve.
    pub warnings: Vec<String>,
}

impl PyTrial {
    /// The Python trial of a read or simulated trial: its marker buffer becomes the array.
    pub fn from_trial(
        py: Python<'_>,
        trial: Trial,
        c3d: Option<Parameters>,
        warnings: Vec<String>,
    ) -> PyResult<PyTrial> {
        let mut meta = trial;
        let empty = Markers::new(Vec::new(), 0).map_err(value_error)?;
        let markers = std::mem::replace(&mut meta.markers, empty);
        let (frames, labels) = (markers.n_frames(), markers.labels().to_vec());
        let flat = markers.into_raw_metres().into_flattened();
        let points = PyArray1::from_vec(py, flat).reshape([frames, labels.len(), 3])?;
        Ok(PyTrial {
            points: points.unbind(),
            labels,
            meta: Arc::new(meta),
            c3d: c3d.map(Arc::new),
            warnings,
        })
    }

    /// The trial for a fit: the points as they are now (copied; NaN and infinite components
    /// make a sample missing), with the rest of the recording.
    pub fn to_trial(&self, py: Python<'_>) -> PyResult<Trial> {
        let points = self.points.bind(py).readonly();
        let shape = points.shape();
        let (frames, n) = (shape[0], shape[1]);
        if n != self.labels.len() || shape[2] != 3 {
            return Err(PyValueError::new_err(format!(
                "the trial's points are {shape:?} but it has {} labels: an array of shape (frames, {}, 3) was expected",
                self.labels.len(),
                self.labels.len()
            )));
        }
        let xyz: Vec<[f64; 3]> = match points.as_slice() {
            Ok(s) => s.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
            Err(_) => {
                let a = points.as_array();
                let mut v = Vec::with_capacity(frames * n);
                for f in 0..frames {
                    for m in 0..n {
                        v.push([a[[f, m, 0]], a[[f, m, 1]], a[[f, m, 2]]]);
                    }
                }
                v
            }
        };
        let markers =
            Markers::from_raw_metres(self.labels.clone(), frames, xyz).map_err(value_error)?;
        Ok(Trial {
            markers,
            ..(*self.meta).clone()
        })
    }
}

fn value_error(e: MarkersError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

#[pymethods]
impl PyTrial {
    /// Trial.from_arrays(points, labels, rate, first_frame=1, events=None, source="")
    ///
    /// A trial from data that never was a file. `points`: a float64 NumPy array of shape
    /// `(frames, markers, 3)`, metres in the lab frame, NaN (or any non-finite component) for a
    /// missing sample; kept without a copy when C-contiguous. `labels`: one name per marker,
    /// distinct and non-empty. `rate`: the point rate in Hz (positive). `first_frame`: the
    /// number of the first frame. `events`: `(label, context, time_s)` tuples or dicts with
    /// those keys. `source`: a name for messages.
    ///
    /// Raises TypeError for an array that is not float64 (convert with
    /// `points.astype(numpy.float64)`), ValueError for a wrong shape, labels that do not match
    /// the markers, or a rate that is not a positive number.
    #[staticmethod]
    #[pyo3(signature = (points, labels, rate, first_frame = 1, events = None, source = String::new()))]
    fn from_arrays(
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        labels: Vec<String>,
        rate: f64,
        first_frame: u32,
        events: Option<&Bound<'_, PyAny>>,
        source: String,
    ) -> PyResult<PyTrial> {
        let arr = points.cast::<PyUntypedArray>().map_err(|_| {
            PyTypeError::new_err(format!(
                "points must be a NumPy array of shape (frames, markers, 3), float64, in metres; got {}",
                type_name(points)
            ))
        })?;
        let dtype = arr.dtype();
        if !dtype.is_equiv_to(&numpy::dtype::<f64>(py)) {
            return Err(PyTypeError::new_err(format!(
                "points must be float64 (metres); got dtype {}: convert with points.astype(numpy.float64)",
                dtype.str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into())
            )));
        }
        let shape = arr.shape().to_vec();
        if shape.len() != 3 || shape[2] != 3 {
            return Err(PyValueError::new_err(format!(
                "points must have shape (frames, markers, 3); got {}",
                shape_text(&shape)
            )));
        }
        if labels.len() != shape[1] {
            return Err(PyValueError::new_err(format!(
                "{} labels given for {} markers (points of shape {}): one label per marker",
                labels.len(),
                shape[1],
                shape_text(&shape)
            )));
        }
        let mut seen = std::collections::HashSet::new();
        for (i, l) in labels.iter().enumerate() {
            if l.trim().is_empty() {
                return Err(PyValueError::new_err(format!(
                    "label {i} is empty: every marker needs a name"
                )));
            }
            if !seen.insert(l.as_str()) {
                return Err(PyValueError::new_err(format!(
                    "label {l:?} is given twice: every marker needs its own name"
                )));
            }
        }
        if !(rate.is_finite() && rate > 0.0) {
            return Err(PyValueError::new_err(format!(
                "rate must be a positive number of frames per second (Hz); got {rate}"
            )));
        }
        let typed = arr.cast::<PyArray3<f64>>()?;
        // Kept as given when C-contiguous (no copy); otherwise a contiguous copy.
        let points = if typed.is_c_contiguous() {
            typed.clone()
        } else {
            let np = py.import("numpy")?;
            np.call_method1("ascontiguousarray", (typed,))?
                .cast_into::<PyArray3<f64>>()?
        };
        let events = match events {
            None => Vec::new(),
            Some(e) => parse_events(e)?,
        };
        let mut meta = Trial::from_markers(Markers::new(Vec::new(), 0).map_err(value_error)?, rate);
        meta.first_frame = first_frame;
        meta.source = source;
        meta.format = Format::Memory;
        meta.events = events;
        Ok(PyTrial {
            points: points.unbind(),
            labels,
            meta: Arc::new(meta),
            c3d: None,
            warnings: Vec::new(),
        })
    }

    /// The marker positions: a `(frames, markers, 3)` float64 array in metres (lab frame),
    /// NaN where a marker is missing. The trial's own array (no copy): changing it changes
    /// the trial that a later `linkfit.fit` fits.
    #[getter]
    fn points(&self, py: Python<'_>) -> Py<PyArray3<f64>> {
        self.points.clone_ref(py)
    }

    /// The marker labels, in the order of the points' second axis.
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.labels.clone()
    }

    /// The point rate, Hz.
    #[getter]
    fn rate(&self) -> f64 {
        self.meta.point_rate_hz
    }

    /// The number of the first frame, as the file counts it.
    #[getter]
    fn first_frame(&self) -> u32 {
        self.meta.first_frame
    }

    /// Number of frames.
    #[getter]
    fn frames(&self, py: Python<'_>) -> usize {
        self.points.bind(py).shape()[0]
    }

    /// The file it was read from ('' for a trial made in memory).
    #[getter]
    fn source(&self) -> String {
        self.meta.source.clone()
    }

    /// The file's length unit ('mm', 'm', ...); `points` are always metres.
    #[getter]
    fn units(&self) -> &'static str {
        self.meta.units.as_str()
    }

    /// What the reader had to resolve in the file (one line each), e.g. a frame count the
    /// data contradict.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// The analog data, or None: a dict with `rate` (Hz), `labels`, `units`, `descriptions`
    /// (one per channel) and `values`, a `(samples, channels)` float64 array in the channels'
    /// physical units (N, N·mm, V...).
    #[getter]
    fn analog<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(a) = &self.meta.analog else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("rate", a.rate_hz)?;
        let labels: Vec<&str> = a.channels.iter().map(|c| c.label.as_str()).collect();
        let units: Vec<&str> = a.channels.iter().map(|c| c.unit.as_str()).collect();
        let desc: Vec<&str> = a.channels.iter().map(|c| c.description.as_str()).collect();
        d.set_item("labels", labels)?;
        d.set_item("units", units)?;
        d.set_item("descriptions", desc)?;
        let (n, c) = (a.samples_per_channel(), a.channels.len());
        let mut v = vec![f64::NAN; n * c];
        for (j, ch) in a.channels.iter().enumerate() {
            for (i, x) in ch.values.iter().take(n).enumerate() {
                v[i * c + j] = *x;
            }
        }
        d.set_item("values", PyArray1::from_vec(py, v).reshape([n, c])?)?;
        Ok(Some(d))
    }

    /// The force platforms as the C3D describes them: a list of dicts with `type` (1–4),
    /// `corners` (4×3, m, lab frame), `origin` (3, m, platform frame), `channels` (0-based
    /// indices into `analog`'s channels, None where the file names none), `cal_matrix` (a
    /// type-4 platform's calibration matrix as a flat list, or None) and `zero` (the first and
    /// last frame of the zero baseline, or None).
    #[getter]
    fn force_platforms<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for p in &self.meta.force_platforms {
            let d = PyDict::new(py);
            d.set_item("type", p.kind)?;
            let corners: Vec<Vec<f64>> = p.corners.iter().map(|c| c.to_vec()).collect();
            d.set_item("corners", PyArray2::from_vec2(py, &corners)?)?;
            d.set_item("origin", PyArray1::from_slice(py, &p.origin))?;
            d.set_item("channels", p.channels.clone())?;
            d.set_item("cal_matrix", p.cal_matrix.clone())?;
            d.set_item("zero", p.zero.map(|z| (z[0], z[1])))?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The events, in time order: a list of dicts with `label`, `context` and `time` (s, on the
    /// recording's clock).
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for e in &self.meta.events {
            let d = PyDict::new(py);
            d.set_item("label", &e.label)?;
            d.set_item("context", &e.context)?;
            d.set_item("time", e.time_s)?;
            list.append(d)?;
        }
        Ok(list)
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.frames(py)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let name = if self.meta.source.is_empty() {
            "<in memory>".to_string()
        } else {
            self.meta.source.clone()
        };
        format!(
            "Trial({name}: {} frames at {} Hz, {} markers)",
            self.frames(py),
            self.meta.point_rate_hz,
            self.labels.len()
        )
    }
}

fn shape_text(shape: &[usize]) -> String {
    let parts: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
    if parts.len() == 1 {
        format!("({},)", parts[0])
    } else {
        format!("({})", parts.join(", "))
    }
}

/// Events from `(label, context, time_s)` tuples or dicts with `label`, `context`, `time`.
fn parse_events(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Event>> {
    let mut out = Vec::new();
    for item in obj.try_iter()? {
        let item = item?;
        let (label, context, time_s): (String, String, f64) = if let Ok(d) = item.cast::<PyDict>() {
            let get = |k: &str| {
                d.get_item(k)?.ok_or_else(|| {
                    PyValueError::new_err(format!("an event needs '{k}' (label, context, time)"))
                })
            };
            (
                get("label")?.extract()?,
                get("context")?.extract()?,
                get("time")?.extract()?,
            )
        } else {
            item.extract().map_err(|_| {
                PyTypeError::new_err(
                    "an event is a (label, context, time_s) tuple or a dict with those keys",
                )
            })?
        };
        if !time_s.is_finite() {
            return Err(PyValueError::new_err(format!(
                "event {label:?} has time {time_s}: a time in seconds is needed"
            )));
        }
        out.push(Event {
            label,
            context,
            time_s,
        });
    }
    out.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    Ok(out)
}
