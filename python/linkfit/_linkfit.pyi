"""Type stubs of the extension module ``linkfit._linkfit`` (the Rust bindings).

Units: positions in metres in the lab (global) frame, angles in degrees, times in seconds,
rates in Hz. NaN marks a missing value, never zero.
"""

import os
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]
_F64 = npt.NDArray[np.float64]
_Event = Union[Tuple[str, str, float], Mapping[str, Any]]

__version__: str

class Trial:
    """A recording: marker positions as a NumPy array, with its analog data, plates, events."""

    @staticmethod
    def from_arrays(
        points: _F64,
        labels: Sequence[str],
        rate: float,
        first_frame: int = 1,
        events: Optional[Sequence[_Event]] = None,
        source: str = "",
        analog: Optional[_F64] = None,
        analog_labels: Optional[Sequence[str]] = None,
        analog_rate: Optional[float] = None,
        analog_units: Optional[Sequence[str]] = None,
        analog_descriptions: Optional[Sequence[str]] = None,
        force_platforms: Optional[Sequence[Mapping[str, Any]]] = None,
        units: Literal["mm", "cm", "m"] = "mm",
    ) -> "Trial":
        """A trial from a ``(frames, markers, 3)`` float64 array in metres (NaN for missing),
        with analog channels ``(samples, channels)`` float64 and force platforms (dicts as
        ``Trial.force_platforms`` returns them) when given."""
    @property
    def points(self) -> _F64:
        """``(frames, markers, 3)`` float64, metres, lab frame, NaN where missing (no copy)."""
    @property
    def labels(self) -> List[str]:
        """The marker labels, in the order of the points' second axis."""
    @property
    def rate(self) -> float:
        """The point rate, Hz."""
    @property
    def first_frame(self) -> int:
        """The number of the first frame, as the file counts it."""
    @property
    def frames(self) -> int:
        """Number of frames."""
    @property
    def source(self) -> str:
        """The file it was read from ('' for a trial made in memory)."""
    @property
    def units(self) -> str:
        """The file's length unit ('mm', 'm', ...); points are always metres."""
    @property
    def warnings(self) -> List[str]:
        """What the reader had to resolve in the file, one line each."""
    @property
    def analog(self) -> Optional[Dict[str, Any]]:
        """``rate``, ``labels``, ``units``, ``descriptions`` and ``values`` (samples, channels)."""
    @property
    def force_platforms(self) -> List[Dict[str, Any]]:
        """``type``, ``corners`` (4, 3) m, ``origin`` (3,) m, ``channels``, ``cal_matrix``, ``zero``."""
    @property
    def events(self) -> List[Dict[str, Any]]:
        """``label``, ``context``, ``time`` (s), in time order."""
    def __len__(self) -> int: ...
    def __repr__(self) -> str: ...
    def __reduce__(self) -> Tuple[Any, Tuple[Dict[str, Any]]]:
        """Pickled whole: points, labels, rate, events, analog, plates, C3D parameters."""

class Subject:
    """A calibrated subject: the subject file of ``linkfit calibrate``.

    Of a model with technical frames (clusters, landmarks, calibrated joint centres), or of a
    conventional model (``cgm1-lower-body``: ``conventional`` is True; its measurements with
    their sources, the static's foot offsets and its joint centres in the recipe's frames).
    """

    @staticmethod
    def read(path: _Path) -> "Subject":
        """Read a subject file (TOML) of either kind."""
    def write(self, path: _Path, force: bool = False) -> str:
        """Write the subject file atomically (refused over a file unless ``force``)."""
    def to_dict(self) -> Dict[str, Any]:
        """The subject file's content as its TOML keys name it (SI units)."""
    def to_toml(self) -> str:
        """The subject file's text."""
    @property
    def summary(self) -> Dict[str, Dict[str, Any]]:
        """Joint -> centres (m, technical frames), residual, condition, uncertainty, weak axes;
        of a conventional model, ``centres``."""
    @property
    def model(self) -> str:
        """The model the subject was calibrated with."""
    @property
    def conventional(self) -> bool:
        """Whether it is a conventional model's subject (measurements, no technical frames)."""
    @property
    def measurements(self) -> Optional[Dict[str, Dict[str, Any]]]:
        """Conventional: Plug-in Gait name -> ``value`` (SI: m, rad, kg, 1), ``unit``,
        ``source`` ('given' | 'file' | 'calibrated'), ``file``, ``group``; else None."""
    @property
    def static_offsets(self) -> Optional[Dict[str, float]]:
        """Conventional: ``L/RStaticPlantFlex``, ``L/RStaticRotOff`` -> rad; else None."""
    @property
    def centres(self) -> Optional[Dict[str, Dict[str, Any]]]:
        """Conventional: joint -> ``frame`` ('pelvis' | 'chord'), ``position_m`` (3, m),
        ``spread_m``, ``segment_length_m`` (None for the hip), as the static showed them;
        else None."""
    @property
    def flat_foot(self) -> Optional[bool]:
        """Conventional: the static calibration's flat-foot option; else None."""
    @property
    def asis_distance_m(self) -> Optional[float]:
        """Conventional: the static's mean inter-ASIS distance (m); else None."""
    @property
    def notes(self) -> List[str]:
        """Conventional: what the calibration read and found (``note:`` lines)."""
    @property
    def joints(self) -> List[str]:
        """The calibrated joints, in model order."""
    @property
    def segments(self) -> List[str]:
        """The segments with a technical frame, in model order."""
    @property
    def warnings(self) -> List[str]:
        """What the calibration warned about, one line each."""
    @property
    def path(self) -> Optional[str]:
        """The file it was read from or last written to, or None."""
    def __reduce__(self) -> Tuple[Any, Tuple[str, List[str], Optional[str], List[str]]]:
        """Pickled whole (the subject file's text, warnings, path and notes)."""
    def __eq__(self, other: object) -> bool: ...
    def __repr__(self) -> str: ...

class Fit:
    """A fitted trial: the results of ``linkfit fit`` as NumPy arrays."""

    @property
    def joint_centres(self) -> Dict[str, _F64]:
        """Joint name -> ``(frames, 3)`` float64, metres, lab frame, NaN where missing."""
    @property
    def poses(self) -> Dict[str, _F64]:
        """Segment name -> ``(frames, 4, 4)`` homogeneous transforms ``[[A, o], [0, 0, 0, 1]]``."""
    @property
    def angles(self) -> Dict[str, _F64]:
        """Joint name -> ``(frames, 3)`` Euler angles (phi, theta, psi), degrees."""
    @property
    def clinical(self) -> Dict[str, _F64]:
        """``<joint>_flexion`` ... -> ``(frames,)`` degrees (with anatomical frames)."""
    @property
    def vmarker_errors(self) -> Dict[str, _F64]:
        """Marker label -> ``(frames,)`` distance to its v-marker, metres (paper Eq. 8)."""
    @property
    def dynamics(self) -> Optional[Dict[str, Dict[str, Optional[_F64]]]]:
        """Joint -> ``force`` (N), ``moment`` (N·m), ``power`` (W), ``clinical_moment`` (N·m)."""
    @property
    def plug_in_gait(self) -> Optional[Dict[str, _F64]]:
        """A conventional model's outputs under Plug-in Gait's names (``LHJC``, ``LKneeAngles``,
        ``LHipMoment``, ``LHipForce``, ``LHipPower`` ...) -> ``(frames, 3)``; None otherwise."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The content of ``summary.json``."""
    @property
    def warnings(self) -> List[str]:
        """The reader's and the fit's warnings, one line each."""
    @property
    def notes(self) -> List[str]:
        """What the pipeline reports beside the fit, one line each."""
    @property
    def renamed_labels(self) -> List[Tuple[str, str]]:
        """``(file label, model name)`` pairs that the fit renamed."""
    @property
    def frames(self) -> int:
        """Number of frames."""
    @property
    def rate(self) -> float:
        """The point rate, Hz."""
    @property
    def first_frame(self) -> int:
        """The number of the first frame, as the file counts it."""
    @property
    def times(self) -> _F64:
        """``(frames,)`` seconds from the first frame."""
    @property
    def model(self) -> str:
        """The model's name."""
    @property
    def source(self) -> str:
        """The trial's file ('' for a trial made in memory)."""
    def text(self) -> str:
        """The text that ``linkfit fit`` prints for this fit."""
    def to_pandas(self) -> Any:
        """``angles.csv`` as a ``pandas.DataFrame`` (needs pandas)."""
    def _angle_table(self) -> Tuple[List[str], _F64]:
        """The columns of ``angles.csv`` and a ``(frames, columns)`` array."""
    def write(
        self,
        out_dir: _Path,
        report: bool = False,
        export: Optional[Sequence[Literal["mot", "c3d", "bvh", "sto", "all"]]] = None,
        skin: Optional[str] = None,
        force: bool = False,
    ) -> List[str]:
        """Write the output folder of ``linkfit fit``; returns the paths written."""
    def __reduce__(self) -> Tuple[Any, Tuple[Any, str, Dict[str, Any], str]]:
        """Pickled as its ``linkfit.fit`` call; unpickling fits again and checks the summary."""
    def __repr__(self) -> str: ...

def read(path: _Path) -> Trial:
    """Read a C3D or TRC file."""

def fit(
    trial: Union[Trial, _Path],
    model: str = "paper-right-leg",
    *,
    frames: Optional[Literal["triad", "cluster"]] = None,
    static: Optional[Union[Trial, _Path]] = None,
    map: Optional[_Path] = None,
    angles: Literal["xyz", "isb"] = "xyz",
    tentative: bool = False,
    fill_gaps: Optional[int] = None,
    lowpass: Optional[float] = None,
    cluster_tolerance_mm: Optional[float] = None,
    dynamics: bool = False,
    mass: Optional[float] = None,
    grf: Optional[_Path] = None,
    grf_setup: Optional[_Path] = None,
    plates: Optional[Mapping[int, str]] = None,
    moments_in: Literal["proximal", "distal", "jcs", "lab"] = "proximal",
    solver: Literal["per-segment", "global"] = "per-segment",
    compare_solvers: bool = False,
    max_iterations: Optional[int] = None,
    marker_positions: Literal["trial", "static"] = "trial",
    events: Literal["auto", "file", "plates", "kinematics", "none"] = "auto",
    event_threshold: Optional[float] = None,
    subject: Optional[Union[Subject, _Path]] = None,
    refit: bool = False,
    regression_prior: bool = False,
    subject_params: Optional[Mapping[str, float]] = None,
) -> Fit:
    """Fit ``model`` to ``trial`` as ``linkfit fit`` does (the GIL released while it runs)."""

def calibrate(
    model: str,
    static: Optional[_Path] = None,
    functional: Optional[Mapping[Union[str, Tuple[str, ...]], _Path]] = None,
    map: Optional[_Path] = None,
    frames: Optional[Literal["triad", "cluster"]] = None,
    cluster_tolerance_mm: Optional[float] = None,
    subject_params: Optional[Mapping[str, float]] = None,
) -> Subject:
    """Calibrate a subject from a static and functional trials, as ``linkfit calibrate``
    (a conventional model: from its static trial and ``subject_params``, Plug-in Gait names,
    lengths in mm, angles in degrees, mass in kg)."""

def skin(
    trial: Union[Trial, _Path],
    model: str,
    segment: str,
    markers: Optional[Sequence[str]] = None,
    amplitude: float = 0.01,
    frequency: Optional[float] = None,
    rank: bool = False,
    map: Optional[_Path] = None,
    static_trial: Optional[Union[Trial, _Path]] = None,
) -> Dict[str, Any]:
    """The skin-motion sensitivity of ``segment`` (use ``linkfit.skin``, which takes ``static``)."""

def simulate(
    frames: int = 1200,
    rate: float = 300.0,
    noise_mm: float = 0.0,
    artefact_mm: float = 0.0,
    gaps: int = 0,
    gap_frames: int = 30,
    seed: int = 1,
    yaw_deg: float = 0.0,
    contact: bool = False,
    mass: float = 75.0,
    plate_noise_n: float = 0.0,
) -> Tuple[Trial, Dict[str, Any]]:
    """A synthetic walk of ``paper-right-leg`` and its ground truth."""

def models() -> List[Dict[str, Any]]:
    """The built-in models."""

def _batch_plan(
    paths: Sequence[_Path], out: _Path, force: bool, extra_inputs: Sequence[_Path]
) -> Tuple[List[str], List[str], List[str]]:
    """The trials of ``paths``, their output folders under ``out`` (checked), and the files
    named more than once (planned once)."""

def _batch_trial(
    input: _Path, output: _Path, model: str, options: Optional[Mapping[str, Any]] = None
) -> Tuple[Dict[str, Any], Optional[bytes]]:
    """Fit one trial of a batch; its entry of ``batch.json`` and its gait cycles (bytes)."""

def _write_batch_summary(
    out: _Path,
    model: str,
    records: List[Dict[str, Any]],
    cycles: List[Optional[bytes]],
    seconds: float,
) -> Dict[str, Any]:
    """Write ``out/batch.json`` with the subjects' pooled cycles; returns its content."""

def _trial_from_state(state: Dict[str, Any]) -> Trial:
    """The inverse of ``Trial.__reduce__``."""

def _subject_from_state(
    toml: str, warnings: List[str], path: Optional[str], notes: List[str] = ...
) -> Subject:
    """The inverse of ``Subject.__reduce__``."""

def _fit_from_state(
    trial: Union[Trial, _Path], model: str, options: Dict[str, Any], summary: str
) -> Fit:
    """The inverse of ``Fit.__reduce__``: fits again, checking the summary."""

def _check_options(model: str, options: Optional[Mapping[str, Any]] = None) -> None:
    """Raise what a fit with ``model`` and ``options`` would raise before reading a trial."""
