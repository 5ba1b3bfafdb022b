//! A fit request: everything that decides a fit of one trial, enough to redo it exactly. Output
//! folders record it (`summary.json`, key `input`) so that `linkfit report` and `linkfit export`
//! can redo the fit.

use std::path::Path;

use crate::model::FrameChoice;

/// Which Euler sequence the joint angles use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AngleSequence {
    /// x-y-z, the paper's (ab/adduction, rotation, flexion).
    #[default]
    Xyz,
    /// The ISB joint coordinate system's z-x-y (flexion, ab/adduction, rotation).
    Isb,
}

/// Which solver makes the link poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverChoice {
    /// The paper's: each segment's tentative frame on its own (Step 1), connected by the joint
    /// vectors of Step 2 (Eq. 4–6). The default, and the global solver's starting point.
    #[default]
    PerSegment,
    /// The whole chain fitted to all markers at once, per frame, with the model's joint types
    /// as constraints (`linkfit_core::solver`).
    Global,
}

impl SolverChoice {
    /// `per-segment` or `global`.
    pub fn as_str(self) -> &'static str {
        match self {
            SolverChoice::PerSegment => "per-segment",
            SolverChoice::Global => "global",
        }
    }

    /// The other one.
    pub fn other(self) -> SolverChoice {
        match self {
            SolverChoice::PerSegment => SolverChoice::Global,
            SolverChoice::Global => SolverChoice::PerSegment,
        }
    }
}

/// Where the global solver takes the markers' positions in their segments from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MarkerSource {
    /// Their mean over the trial (the v-marker positions of Eq. 8). The default.
    #[default]
    Trial,
    /// Each segment's marker cluster as it is in the static trial (`static`), placed onto the
    /// trial's means by a rigid fit.
    Static,
}

/// Everything that decides a fit of one trial: enough to redo it exactly.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitRequest {
    /// The trial file (C3D or TRC).
    pub trial: String,
    /// A built-in model's name or a model file's path.
    pub model: String,
    /// A label map file, if any.
    #[serde(default)]
    pub map: Option<String>,
    /// The tentative-frame method for every segment, overriding the model's.
    #[serde(default)]
    pub frames: Option<FrameChoice>,
    /// A static trial for landmark calibration (CAST), if any.
    #[serde(default, rename = "static")]
    pub static_trial: Option<String>,
    /// The Euler sequence of the joint angles.
    #[serde(default)]
    pub angles: AngleSequence,
    /// Keep the tentative frames even when the model has anatomical frames.
    #[serde(default)]
    pub tentative: bool,
    /// Fill interior gaps of at most this many frames by cubic spline (`None`: no filling).
    #[serde(default)]
    pub fill_gaps: Option<usize>,
    /// Zero-lag Butterworth low-pass of the markers at this cut-off, Hz (`None`: no filter).
    #[serde(default)]
    pub lowpass_hz: Option<f64>,
    /// Static calibration: how far (m) a cluster may differ from the static trial, both in the
    /// distance between two of its markers and in one marker's fit residual. `None`: 10 mm.
    #[serde(default)]
    pub cluster_tolerance_m: Option<f64>,
    /// Which solver makes the link poses (default the per-segment chain).
    #[serde(default)]
    pub solver: SolverChoice,
    /// Also run the other solver, so that the report can show both side by side.
    #[serde(default)]
    pub compare_solvers: bool,
    /// The global solver's limit of iterations per frame (`None`: its default, 50).
    #[serde(default)]
    pub max_iterations: Option<u32>,
    /// Where the global solver takes the markers' positions in their segments from.
    #[serde(default)]
    pub marker_positions: MarkerSource,
    /// Inverse dynamics, when asked for (`--dynamics`).
    #[serde(default)]
    pub dynamics: Option<DynamicsRequest>,
    /// Subject measurements for a conventional model (`--subject-param NAME=VALUE`: lengths in
    /// mm, angles in degrees, mass in kg; `crate::model::measurements`), over those of the
    /// files.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub subject_params: Vec<String>,
    /// A subject file (`linkfit calibrate`): technical frames, landmarks and calibrated joint
    /// centres for this trial (`--subject`).
    #[serde(default)]
    pub subject: Option<String>,
    /// With a subject file: refine its calibrated centres with this trial's Step 2, the file's
    /// values as the prior (`--refit`).
    #[serde(default)]
    pub refit: bool,
    /// Combine a weakly determined Step 2 with the model's hip regression, weighted by their
    /// uncertainties (`--regression-prior`).
    #[serde(default)]
    pub regression_prior: bool,
    /// Where the gait events of the cycles come from (`--events`).
    #[serde(default)]
    pub events: EventChoice,
    /// Vertical force (N) at which a force platform is loaded, for gait events from the plates
    /// (`--event-threshold`); `None`: 20 N.
    #[serde(default)]
    pub event_threshold_n: Option<f64>,
}

/// Where the gait events of the gait cycles come from (`--events`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EventChoice {
    /// The file's events when it holds gait events; else the force platforms for the steps on
    /// them and the kinematics for the others; no cycles (and a note) when none of these is
    /// possible.
    #[default]
    Auto,
    /// The file's events (C3D `EVENT` group and header events) only.
    File,
    /// The force platforms only.
    Plates,
    /// The kinematics only (Zeni et al. 2008).
    Kinematics,
    /// No gait cycles.
    None,
}

impl EventChoice {
    /// `auto`, `file`, `plates`, `kinematics` or `none`.
    pub fn as_str(self) -> &'static str {
        match self {
            EventChoice::Auto => "auto",
            EventChoice::File => "file",
            EventChoice::Plates => "plates",
            EventChoice::Kinematics => "kinematics",
            EventChoice::None => "none",
        }
    }
}

/// The frame in which `dynamics.csv` resolves joint forces and moments (`--moments-in`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MomentFrame {
    /// The proximal (parent) segment's anatomical frame (the default).
    #[default]
    Proximal,
    /// The distal (child) segment's anatomical frame.
    Distal,
    /// The joint coordinate system of the angle sequence: the three axes the joint angles
    /// rotate about (x: ab/adduction, y: rotation, z: flexion).
    Jcs,
    /// The lab (global) frame.
    Lab,
}

impl MomentFrame {
    /// `proximal`, `distal`, `jcs` or `lab`.
    pub fn as_str(self) -> &'static str {
        match self {
            MomentFrame::Proximal => "proximal",
            MomentFrame::Distal => "distal",
            MomentFrame::Jcs => "jcs",
            MomentFrame::Lab => "lab",
        }
    }
}

/// A manual foot–plate assignment (`--plate N=SIDE`): plate `plate` (1-based, as the C3D
/// numbers them) goes to `to`: `right`, `left`, a segment's name, or `none` (ignored).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PlateAssignment {
    /// The platform, 1-based.
    pub plate: usize,
    /// `right`, `left`, a segment's name, or `none`.
    pub to: String,
}

/// What inverse dynamics needs beyond the fit: see `linkfit_core::dynamics`.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct DynamicsRequest {
    /// Body mass (kg), `--mass`; without it the C3D's `PROCESSING:Bodymass` or
    /// `SUBJECTS`/`SUBJECT:WEIGHT` when present — never a guess.
    #[serde(default)]
    pub mass_kg: Option<f64>,
    /// An OpenSim external-loads data file (`.mot`/`.sto`), instead of the C3D's platforms.
    #[serde(default)]
    pub grf: Option<String>,
    /// The OpenSim `ExternalLoads` setup (`.xml`) saying which columns go to which body.
    #[serde(default)]
    pub grf_setup: Option<String>,
    /// Manual foot–plate assignments; plates not named are assigned automatically.
    #[serde(default)]
    pub plates: Vec<PlateAssignment>,
    /// The frame of the joint force and moment columns.
    #[serde(default)]
    pub moments_in: MomentFrame,
}

impl Default for FitRequest {
    fn default() -> FitRequest {
        FitRequest::new("", "")
    }
}

impl FitRequest {
    /// A request with the model's own choices for everything.
    pub fn new(trial: impl Into<String>, model: impl Into<String>) -> FitRequest {
        FitRequest {
            trial: trial.into(),
            model: model.into(),
            map: None,
            frames: None,
            static_trial: None,
            angles: AngleSequence::Xyz,
            tentative: false,
            cluster_tolerance_m: None,
            fill_gaps: None,
            lowpass_hz: None,
            solver: SolverChoice::PerSegment,
            compare_solvers: false,
            max_iterations: None,
            marker_positions: MarkerSource::Trial,
            dynamics: None,
            subject_params: Vec::new(),
            subject: None,
            refit: false,
            regression_prior: false,
            events: EventChoice::Auto,
            event_threshold_n: None,
        }
    }

    /// The same request with absolute file paths (so that it can be redone from any folder).
    /// A model name that is not an existing file stays as it is (a built-in).
    pub fn with_absolute_paths(&self) -> FitRequest {
        let abs = |p: &str| {
            std::path::absolute(p)
                .map(|a| a.display().to_string())
                .unwrap_or_else(|_| p.to_string())
        };
        FitRequest {
            trial: abs(&self.trial),
            model: if Path::new(&self.model).is_file() {
                abs(&self.model)
            } else {
                self.model.clone()
            },
            map: self.map.as_deref().map(abs),
            static_trial: self.static_trial.as_deref().map(abs),
            subject: self.subject.as_deref().map(abs),
            dynamics: self.dynamics.as_ref().map(|d| DynamicsRequest {
                grf: d.grf.as_deref().map(abs),
                grf_setup: d.grf_setup.as_deref().map(abs),
                ..d.clone()
            }),
            ..self.clone()
        }
    }
}

/// A file a fit read, as `summary.json` records it (`input_files`): enough to tell later that
/// it was replaced, even by a trial of the same length.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct InputFile {
    /// What the file was to the fit: `"trial"` or `"static"`.
    pub role: String,
    /// Its path, as given.
    pub path: String,
    /// Its size, bytes.
    pub bytes: u64,
    /// The SHA-256 of its content, lower-case hexadecimal (what `sha256sum` prints).
    pub sha256: String,
}
