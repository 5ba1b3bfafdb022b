//! A trial through a conventional model (the conventional gait model, Plug-in Gait): its
//! subject measurements gathered from the files and the request, the static calibration, the
//! model on every frame, and the result as a [`Fitted`] like every other model's (link poses,
//! joint centres, anatomical frames, clinical angles) with Plug-in Gait's own outputs beside
//! it ([`Fitted::conventional`]).
//!
//! Measurements, first found wins: `--subject-param NAME=VALUE` (the request's
//! `subject_params`), the static trial's C3D `PROCESSING` group (or, in files of Vicon's older
//! software, the group named after the subject), the trial's. A value of 0 in a file is unset
//! (as Vicon writes it). Angles in those groups are radians when Vicon Nexus wrote the file and
//! degrees when Vicon Workstation or VCM did (`MANUFACTURER:SOFTWARE`, the `Marker Diameter`
//! parameter of Workstation, a subject-named group; failing all, any value beyond ±90°
//! means degrees). The foot offsets come from the static trial's calibration; without a static
//! trial, from the measurements (`LStaticPlantFlex`...), with a note — and when there are none,
//! the fit stops with [`ConventionalError::NoStatic`].

use linkfit_core::estimate::cgm::{
    self, CgmCalibration, CgmGeometry, CgmMarkerNames, CgmOutput, CgmSubject, FootMode, FootOffsets,
};
use linkfit_core::estimate::{
    AnatomicalSegment, FrameKind, JointAngles, JointSolution, Kinematics, Pose, SegmentFrames,
    Sequence,
};
use linkfit_core::estimate::{Fit, JointFit, SegmentFit};
use linkfit_data::model::conventional::ConventionalDef;
use linkfit_data::model::measurements::{Measurements, Quantity, Source, KNOWN};
use linkfit_data::model::{FrameChoice, Model};
use linkfit_data::subject::conventional::{
    ConventionalSubject, ConventionalSubjectFile, RecipeCentre,
};
use linkfit_data::trial::Trial;
use linkfit_data::FitRequest;
use linkfit_io::c3d::Parameters;
use nalgebra::Vector3;
use std::path::Path;

use crate::pipeline::{Fitted, PipelineError};

/// How the note begins that a file's own knee centres imply another marker diameter than the
/// fit's (the command line adds the flag that gives it).
pub const NOTE_MARKER_DIAMETER: &str = "conventional model: Vicon's femur origin (LFEO/RFEO) in";

/// Why a conventional model could not be fitted.
#[derive(Debug, thiserror::Error)]
pub enum ConventionalError {
    /// Markers of the recipe absent from a trial.
    #[error("{file}: {list}")]
    MissingMarkers {
        /// The trial.
        file: String,
        /// Each marker and what cannot be computed without it.
        list: String,
    },
    /// Measurements nobody gave.
    #[error("the conventional gait model needs {list}, not found in {searched} (C3D PROCESSING group): give each as a subject measurement (lengths in mm, angles in degrees)")]
    MissingMeasurements {
        /// Each measurement and what it is needed for.
        list: String,
        /// The files searched, in words: `the trial walk.c3d`, `the static trial s.c3d and
        /// the trial walk.c3d`.
        searched: String,
    },
    /// A `--subject-param` that cannot be used.
    #[error(transparent)]
    Param(#[from] linkfit_data::model::measurements::MeasurementError),
    /// The static trial (or the subject file) and the trial disagree: another subject's?
    #[error("the {} {reference} does not look like the same subject as {file}: {what}. Use the subject's own {} (or, if the files are right, give the measurement as a subject measurement)", .against.noun(), .against.own())]
    SubjectMismatch {
        /// What the trial was compared with.
        against: Reference,
        /// That file.
        reference: String,
        /// The trial.
        file: String,
        /// What disagrees, with both values.
        what: String,
    },
    /// No static trial and no foot offsets.
    #[error("{file}: the conventional gait model needs a static trial to calibrate the foot offsets (LStaticPlantFlex, RStaticPlantFlex, LStaticRotOff, RStaticRotOff), and the trial's PROCESSING does not hold them; give the static trial (or the offsets as subject measurements, in degrees)")]
    NoStatic {
        /// The trial.
        file: String,
    },
    /// The static calibration found no usable frame.
    #[error("static trial {file}: {why}")]
    Calibration {
        /// The static trial.
        file: String,
        /// What is wrong.
        why: String,
    },
    /// A measurement given with the request disagrees with the subject file's.
    #[error("subject file {subject}: {what}; give the subject's own value (or none), or calibrate the subject again with the new measurement")]
    SubjectDisagrees {
        /// The subject file.
        subject: String,
        /// The measurement, with both values.
        what: String,
    },
    /// A subject file lacks what the static calibration writes.
    #[error(
        "subject file {subject} holds no {what}: calibrate the subject again with its static trial"
    )]
    SubjectIncomplete {
        /// The subject file.
        subject: String,
        /// What it lacks.
        what: String,
    },
    /// A model's virtual points could not be computed.
    #[error(transparent)]
    VirtualPoint(#[from] linkfit_core::estimate::virtual_points::VirtualPointError),
    /// A request the model cannot honour.
    #[error("{0}")]
    Unsupported(String),
    /// A calibration request the conventional model cannot take (a functional trial, no
    /// static trial).
    #[error("{0}")]
    CalibrationTrials(String),
}

/// What a trial's measurements were compared with ([`ConventionalError::SubjectMismatch`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reference {
    /// The static trial of the fit.
    StaticTrial,
    /// The subject file of the fit.
    SubjectFile,
}

impl Reference {
    /// What it is, in a message.
    pub fn noun(self) -> &'static str {
        match self {
            Reference::StaticTrial => "static trial",
            Reference::SubjectFile => "subject file",
        }
    }

    /// The right one, in a message.
    fn own(self) -> &'static str {
        match self {
            Reference::StaticTrial => "static trial",
            Reference::SubjectFile => "subject file (calibrated from their static trial)",
        }
    }
}

/// The measurements of a C3D parameter section (SI units; module documentation), and the
/// angle unit decided, `rad` or `deg`.
pub fn c3d_measurements(params: &Parameters, file: &str) -> (Measurements, &'static str) {
    let mut out = Measurements::default();
    let mut groups = vec!["PROCESSING".to_string()];
    if let Some(names) = params.get_strings("SUBJECTS", "NAMES") {
        groups.extend(
            names
                .into_iter()
                .map(|n| n.trim().to_string())
                .filter(|n| !n.is_empty()),
        );
    }
    let has_leg = |g: &str| params.get(g, "LLegLength").is_some();
    let group = groups
        .iter()
        .find(|g| has_leg(g))
        .cloned()
        .or_else(|| params.group("PROCESSING").map(|_| "PROCESSING".to_string()));
    let Some(group) = group else {
        return (out, "rad");
    };
    let software = params
        .get_strings("MANUFACTURER", "SOFTWARE")
        .unwrap_or_default()
        .join(" ")
        .to_lowercase();
    let value = |n: &str| {
        params
            .get_floats(&group, n)
            .and_then(|v| v.first().copied())
            .filter(|v| v.is_finite() && *v != 0.0)
    };
    let angle_names: Vec<&str> = KNOWN
        .iter()
        .filter(|k| k.1 == Quantity::Angle)
        .map(|k| k.0)
        .collect();
    let unit = if software.contains("nexus") {
        "rad"
    } else if software.contains("workstation")
        || value("Marker Diameter").is_some()
        || group != "PROCESSING"
        || angle_names
            .iter()
            .filter_map(|n| value(n))
            .any(|v| v.abs() > std::f64::consts::FRAC_PI_2)
    {
        "deg"
    } else {
        "rad"
    };
    let src = Source::File {
        file: file.to_string(),
        group: group.clone(),
    };
    for (name, q, _) in KNOWN {
        let v = if *name == "MarkerDiameter" {
            value(name).or_else(|| value("Marker Diameter"))
        } else {
            value(name)
        };
        let Some(v) = v else { continue };
        let si = match q {
            Quantity::Length => v * 1e-3,
            Quantity::Angle if unit == "deg" => v.to_radians(),
            Quantity::Angle | Quantity::Mass | Quantity::Flag => v,
        };
        out.set(name, si, src.clone());
    }
    (out, unit)
}

const OFFSET_NAMES: [&str; 4] = [
    "LStaticPlantFlex",
    "RStaticPlantFlex",
    "LStaticRotOff",
    "RStaticRotOff",
];

/// Measurements two files of one subject share (a static trial of another subject differs).
const SUBJECT_NAMES: [&str; 8] = [
    "Bodymass",
    "Height",
    "LLegLength",
    "RLegLength",
    "LKneeWidth",
    "RKneeWidth",
    "LAnkleWidth",
    "RAnkleWidth",
];

/// The mean distance (m) between two markers over the frames with both.
fn mean_distance(trial: &Trial, a: usize, b: usize) -> Option<f64> {
    let (mut s, mut n) = (0.0, 0usize);
    for t in 0..trial.n_frames() {
        if let (Some(p), Some(q)) = (trial.markers.get(t, a), trial.markers.get(t, b)) {
            s += (p - q).norm();
            n += 1;
        }
    }
    (n > 0).then(|| s / n as f64)
}

fn names_of(def: &ConventionalDef) -> CgmMarkerNames {
    let r = |x: &str| def.marker(x);
    let p = |x: &str| [r(&format!("L{x}")), r(&format!("R{x}"))];
    CgmMarkerNames {
        asis: p("ASI"),
        psis: p("PSI"),
        sacrum: r("SACR"),
        thigh_wand: p("THI"),
        knee: p("KNE"),
        tibia_wand: p("TIB"),
        ankle: p("ANK"),
        toe: p("TOE"),
        heel: p("HEE"),
    }
}

/// The message of markers `m` missing: grouped by what the model loses without them, in the
/// order first met (a trial with no Plug-in Gait marker says so in five clauses, not thirteen).
fn missing_list(m: &[cgm::MissingMarker], static_trial: bool) -> String {
    let mut groups: Vec<(&str, Vec<&str>)> = Vec::new();
    for x in m {
        match groups.iter_mut().find(|(c, _)| *c == x.consequence) {
            Some((_, names)) => names.push(&x.name),
            None => groups.push((x.consequence, vec![&x.name])),
        }
    }
    let what: Vec<String> = groups
        .iter()
        .map(|(consequence, names)| match names.as_slice() {
            [one] => {
                format!(
                    "marker {one} is missing: without it the model cannot compute {consequence}"
                )
            }
            many => format!(
                "markers {} are missing: without them the model cannot compute {consequence}",
                many.join(", ")
            ),
        })
        .collect();
    let head = if static_trial {
        "the static trial lacks Plug-in Gait markers"
    } else {
        "the trial lacks Plug-in Gait markers"
    };
    let fix = if m.len() == 1 {
        "label it so, or map the lab's label to it with a label map"
    } else {
        "label them so, or map the lab's labels to them with a label map"
    };
    format!("{head}: {} ({fix})", what.join("; "))
}

/// What [`run`] fits: the trial and the static trial as the pipeline prepared them.
pub struct Inputs<'a> {
    /// The trial, labels renamed and conditioned.
    pub trial: Trial,
    /// The trial's C3D parameter section.
    pub params: Option<&'a Parameters>,
    /// The static trial (conditioned) with its C3D parameter section.
    pub static_trial: Option<(Trial, Option<Parameters>)>,
    /// What the conditioning found in the trial.
    pub conditioning: linkfit_core::condition::ConditionReport,
    /// `(file label, model marker)` for every label renamed to the model's names.
    pub renamed_labels: Vec<(String, String)>,
}

/// Fits the trial of `inputs` with the conventional model `model` (its
/// [`Model::conventional`] is `def`), adding to `notes`.
pub fn run(
    req: &FitRequest,
    model: Model,
    def: &ConventionalDef,
    inputs: Inputs<'_>,
    mut notes: Vec<String>,
) -> Result<Fitted, PipelineError> {
    let Inputs {
        trial,
        params,
        static_trial,
        conditioning,
        renamed_labels,
    } = inputs;
    use linkfit_data::SolverChoice;
    if req.solver == SolverChoice::Global || req.compare_solvers {
        return Err(ConventionalError::Unsupported(format!(
            "model {}: a conventional model places its segments from the markers of each frame; the global solver does not apply to it",
            model.name
        ))
        .into());
    }
    let file = trial.source.clone();
    let names = names_of(def);
    let mk = cgm::resolve_markers(trial.markers.labels(), &names).map_err(|m| {
        ConventionalError::MissingMarkers {
            file: file.clone(),
            list: missing_list(&m, false),
        }
    })?;
    // Plug-in Gait's recipe takes lab Z as up: a lab with another vertical runs turned.
    let turn = lab_turn(&trial, &mk, &mut notes);
    let turned = turn.map(|r| cgm::turned_trial(&trial, &r));
    let given = given_measurements(req)?;
    let trial_meas = params.map(|p| c3d_measurements(p, &file));
    let SubjectData {
        mut meas,
        mut sub,
        offsets,
        calibration,
        flat,
    } = match (&static_trial, &req.subject) {
        (Some((st, st_params)), _) => {
            let static_meas = st_params.as_ref().map(|p| c3d_measurements(p, &st.source));
            if let (Some((sm, _)), Some((tm, _))) = (&static_meas, &trial_meas) {
                agree(sm, tm, &given, (Reference::StaticTrial, &st.source), &file)?;
            }
            let d_trial = mean_distance(&trial, mk.asis[0], mk.asis[1]);
            let (data, _) = static_calibration(
                &given,
                static_meas.as_ref(),
                trial_meas.as_ref().map(|(m, u)| (m, *u)),
                st,
                def,
                d_trial.map(|d| (d, file.as_str())),
                &mut notes,
            )?;
            data
        }
        (None, Some(path)) => with_subject_file(
            Path::new(path),
            &model,
            def,
            &given,
            trial_meas.as_ref().map(|(m, u)| (m, *u)),
            &trial,
            &mk,
            &mut notes,
        )?,
        (None, None) => {
            let mut meas = given.clone();
            if let Some((tm, unit)) = &trial_meas {
                meas.fill_from(tm);
                if !tm.values.is_empty() {
                    notes.push(format!(
                        "conventional model: trial's parameters read with angles in {unit}"
                    ));
                }
            }
            let sub = subject_of(&meas, def, &[("trial", &file)])?;
            let flat = meas.get("FlatFoot").map_or(def.flat_foot, |v| v != 0.0);
            let o = FootOffsets::from_measurements(&meas)
                .ok_or_else(|| ConventionalError::NoStatic { file: file.clone() })?;
            notes.push(format!(
                "conventional model: no static trial: the foot offsets are {} (a file's values may be from another calibration than the one that made its stored angles)",
                meas.source("LStaticPlantFlex").map_or("given".into(), |s| s.to_string())
            ));
            SubjectData {
                meas,
                sub,
                offsets: o,
                calibration: None,
                flat,
            }
        }
    };
    let inter_asis = match (calibration, sub.inter_asis_m) {
        (Some(c), _) => c.inter_asis_m,
        (None, Some(d)) => d,
        (None, None) => {
            // No static: the trial's own mean ASIS distance.
            let d = mean_distance(&trial, mk.asis[0], mk.asis[1]).unwrap_or(0.0);
            meas.set("InterAsisDistance", d, Source::Calibrated(file.clone()));
            notes.push(format!(
                "conventional model: InterAsisDistance measured on the trial itself: {:.2} mm",
                d * 1e3
            ));
            d
        }
    };
    sub.inter_asis_m = Some(inter_asis);
    let geo = CgmGeometry::new(&sub, &def.hip, inter_asis);
    // The static trial itself: its own outputs as Plug-in Gait's static processing makes them
    // (the foot from toe to heel, the progression frame from the pelvis's facing).
    let is_static = static_trial
        .as_ref()
        .is_some_and(|(st, _)| same_file(&st.source, &file));
    let (mode, standing) = if is_static {
        notes.push("conventional model: the trial is the static trial: its outputs are Plug-in Gait's static processing's (the foot from the toe to the heel marker)".into());
        (
            FootMode::Static {
                flat_foot: [flat; 2],
                output: true,
            },
            true,
        )
    } else {
        (FootMode::Offsets(offsets), false)
    };
    let run = cgm::run_trial(
        turned.as_ref().unwrap_or(&trial),
        &mk,
        &sub,
        &geo,
        mode,
        standing,
    );
    let run = match turn {
        Some(r) => run.turned(&r.transpose()),
        None => run,
    };
    if let Some(md) = implied_marker_diameter(&trial, &mk, &sub) {
        if (md - sub.marker_diameter_m).abs() > 5e-4 {
            notes.push(format!(
                "{NOTE_MARKER_DIAMETER} {file} lies where a marker diameter of {:.1} mm puts the knee centre, this fit used {:.1} mm: to reproduce the file's own processing, give the measurement MarkerDiameter = {:.1} mm",
                md * 1e3,
                sub.marker_diameter_m * 1e3,
                md * 1e3
            ));
        }
    }
    let seq = match req.angles {
        linkfit_data::AngleSequence::Xyz => Sequence::Xyz,
        linkfit_data::AngleSequence::Isb => Sequence::Zxy,
    };
    let (fit, kinematics) = as_fit(&trial, &model, &run, seq);
    let measured_on = match (&static_trial, &req.subject) {
        (Some((st, _)), _) => format!("measurements with static trial {}", st.source),
        (None, Some(path)) => format!("measurements of subject file {path}"),
        (None, None) => "measurements given or in the trial".to_string(),
    };
    let centres = centre_sources(
        &trial,
        &model,
        &fit,
        &run,
        (&mk, &sub, &geo),
        &cgm::CentreErrors::default(),
        &measured_on,
    );
    let mut output = CgmOutput {
        run,
        measurements: meas,
        subject: sub,
        offsets,
        calibration,
        flat_foot: flat,
        moments: None,
        forces: None,
        powers: None,
    };
    let dynamics = match &req.dynamics {
        Some(d) => {
            let dy =
                crate::dynamics::run_dynamics(req, d, &trial, &model, &fit, &kinematics, params)?;
            for w in &dy.warnings {
                notes.push(format!("dynamics: {w}"));
            }
            if req.lowpass_hz.is_none() {
                notes.push(crate::pipeline::NOTE_DYNAMICS_UNFILTERED.into());
            }
            let k = pig_kinetics(&dy, &output.run);
            output.moments = Some(k.moments);
            output.forces = Some(k.forces);
            output.powers = Some(k.powers);
            Some(dy)
        }
        None => None,
    };
    let cycles = crate::pipeline::gait_cycles(
        req,
        &trial,
        &model,
        &fit,
        Some(&kinematics),
        dynamics.as_ref(),
        &mut notes,
    )?;
    Ok(Fitted {
        cycles,
        request: req.clone(),
        trial,
        model,
        fit,
        kinematics: Some(kinematics),
        global: None,
        compared: None,
        conditioning,
        notes,
        dynamics,
        read_warnings: Vec::new(),
        conventional: Some(output),
        calibration: None,
        centres,
        renamed_labels,
        input_files: Vec::new(),
    })
}

/// Plug-in Gait's kinetics of the joints of `dy` (in the model's joint order: l_hip, l_knee,
/// l_ankle, r_hip...), per side and joint.
struct PigKinetics {
    /// Moments, N·m/kg ([`cgm::pig_moment`]).
    moments: [[cgm::PigSeries; 3]; 2],
    /// Joint reaction forces, N/kg ([`cgm::pig_force`]).
    forces: [[cgm::PigSeries; 3]; 2],
    /// Joint powers, W/kg.
    powers: [[Vec<Option<f64>>; 3]; 2],
}

fn pig_kinetics(dy: &linkfit_core::dynamics::Dynamics, run: &cgm::CgmTrial) -> PigKinetics {
    let mut out = PigKinetics {
        moments: Default::default(),
        forces: Default::default(),
        powers: Default::default(),
    };
    let per_kg = 1.0 / dy.body_mass_kg;
    for (ji, j) in dy.joints.iter().enumerate().take(6) {
        let (side, k) = (ji / 3, ji % 3);
        let resolved = |f: &dyn Fn(
            &linkfit_core::dynamics::JointLoad,
            &nalgebra::Matrix3<f64>,
        ) -> [f64; 3]| {
            j.lab
                .iter()
                .zip(&run.frames)
                .map(|(l, fr)| {
                    let l = l.as_ref()?;
                    let r = cgm::distal_frame(fr, k, side)?;
                    Some(f(l, &r).map(|v| v * per_kg))
                })
                .collect()
        };
        out.moments[side][k] = resolved(&|l, r| cgm::pig_moment(&l.moment, r, k, side));
        out.forces[side][k] = resolved(&|l, r| cgm::pig_force(&l.force, r, k));
        out.powers[side][k] = j.power.iter().map(|p| p.map(|p| p * per_kg)).collect();
    }
    out
}

/// The marker diameter (m) that Vicon's own femur origins (`LFEO`, `RFEO`: its knee centres)
/// stored in `trial` imply: `2·|FEO − KNE| − knee width` (the chord keeps the centre at
/// (width + diameter) / 2 from the marker); the median over frames and sides, `None` without
/// them.
fn implied_marker_diameter(trial: &Trial, mk: &cgm::CgmMarkers, sub: &CgmSubject) -> Option<f64> {
    let mut v = Vec::new();
    for (i, side) in ["L", "R"].iter().enumerate() {
        let Some(feo) = cgm::find_marker(trial.markers.labels(), &format!("{side}FEO")) else {
            continue;
        };
        for t in 0..trial.n_frames() {
            if let (Some(a), Some(b)) =
                (trial.markers.get(t, feo), trial.markers.get(t, mk.knee[i]))
            {
                v.push(2.0 * (a - b).norm() - sub.knee_width_m[i]);
            }
        }
    }
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// Whether two trial sources name the same file.
fn same_file(a: &str, b: &str) -> bool {
    let canon = |p: &str| std::fs::canonicalize(p).ok();
    a == b || matches!((canon(a), canon(b)), (Some(x), Some(y)) if x == y)
}

/// Each joint centre of a run of the model with its source and uncertainty
/// (`summary.json`'s `centres`): the hips Davis's regression with its published error
/// ([`cgm::DAVIS_HIP_SD_M`] per axis), the knees and ankles the chord function with the error
/// it propagates from the calliper widths and the proximal centre ([`cgm::centre_covariances`]).
/// The covariance of each frame (lab) is turned into the parent segment's axes and averaged
/// over the frames where the centre exists; its principal axes and SDs are reported (parent's
/// link frame, linkfit's axes), the centre as its mean position in that frame.
/// `measured_on` says where the measurements came from (a static trial, a subject file).
fn centre_sources(
    trial: &Trial,
    model: &Model,
    fit: &Fit,
    run: &cgm::CgmTrial,
    (mk, sub, geo): (&cgm::CgmMarkers, &CgmSubject, &CgmGeometry),
    err: &cgm::CentreErrors,
    measured_on: &str,
) -> Vec<linkfit_core::subject::JointSource> {
    use linkfit_core::estimate::accumulator::Matrix6;
    use nalgebra::Matrix3;
    let mut sum: Vec<(Matrix3<f64>, usize)> = vec![(Matrix3::zeros(), 0); model.joints.len()];
    for (t, f) in run.frames.iter().enumerate() {
        let c = cgm::centre_covariances(|i| trial.markers.get(t, i), mk, sub, geo, f, err);
        for (ji, j) in model.joints.iter().enumerate() {
            let (side, k) = (ji / 3, ji % 3);
            let (Some(c), Some(p)) = (c[side][k], fit.segments[j.parent].link.pose(t)) else {
                continue;
            };
            let r = p.rotation;
            sum[ji].0 += r.transpose() * c * r;
            sum[ji].1 += 1;
        }
    }
    let mm = |sd: f64| sd * 1e3;
    model
        .joints
        .iter()
        .enumerate()
        .zip(&fit.joints)
        .filter(|((ji, _), _)| sum[*ji].1 > 0)
        .map(|((ji, j), jf)| {
            let (s, n) = sum[ji];
            let mut c6 = Matrix6::zeros();
            c6.fixed_view_mut::<3, 3>(0, 0).copy_from(&(s / n as f64));
            let (sd, axes) = linkfit_core::subject::uncertainty::principal(&c6);
            let source = match ji % 3 {
                0 => format!(
                    "regression (davis) from leg length and inter-ASIS distance ({measured_on}); published error {:.0} mm per axis (Mantovani et al. 2016)",
                    mm(err.hip_sd_m)
                ),
                1 => format!(
                    "chord (hip centre, thigh wand, knee marker, knee width); propagated from the hip's error and a calliper SD of {:.0} mm on the knee width ({measured_on})",
                    mm(err.knee_width_sd_m)
                ),
                _ => format!(
                    "chord (knee centre, tibia wand, ankle marker, ankle width); propagated from the knee's error and a calliper SD of {:.0} mm on the ankle width ({measured_on})",
                    mm(err.ankle_width_sd_m)
                ),
            };
            let r = jf.solution.r_parent;
            linkfit_core::subject::JointSource {
                joint: j.name.clone(),
                source,
                centre_parent_m: [r.x, r.y, r.z],
                uncertainty_sd_mm: sd.map(mm),
                uncertainty_axes_parent: axes.map(|a| [a.x, a.y, a.z]),
                this_trial_alone: None,
                frames_centre: None,
            }
        })
        .collect()
}

/// Link poses, joint centres and anatomical kinematics of a run of the model, in linkfit's
/// conventions (x anterior, y proximal, z right; origins at the proximal joint centre, the
/// pelvis at mid-ASIS). The shank is the tibia turned back by the torsion, as Vicon's tibia.
pub fn as_fit(
    trial: &Trial,
    model: &Model,
    run: &cgm::CgmTrial,
    seq: Sequence,
) -> (Fit, Kinematics) {
    let n = trial.n_frames();
    let missing = linkfit_core::estimate::MissingReason::ParentLinkMissing;
    let design = |p: Option<Pose>, origin: Option<Vector3<f64>>, foot: bool| {
        p.zip(origin).map(|(p, o)| Pose {
            origin: o,
            rotation: cgm::to_design_axes(&p.rotation, foot),
        })
    };
    let mut links: Vec<Vec<Option<Pose>>> = (0..7).map(|_| Vec::with_capacity(n)).collect();
    for f in &run.frames {
        links[0].push(f.pelvis.map(|p| Pose {
            origin: p.origin,
            rotation: cgm::to_design_axes(&p.rotation, false),
        }));
        for i in 0..2 {
            links[1 + 3 * i].push(design(f.thigh[i], f.hjc[i], false));
            links[2 + 3 * i].push(design(f.shank_prox[i], f.kjc[i], false));
            links[3 + 3 * i].push(design(f.foot[i], f.ajc[i], true));
        }
    }
    let frames: Vec<SegmentFrames> = links
        .into_iter()
        .map(|v| SegmentFrames {
            poses: v.into_iter().map(|p| p.ok_or(missing)).collect(),
        })
        .collect();
    // Thigh: mean |HJC − KJC|; shank: mean |KJC − AJC|.
    let mean_length = |i: usize, upper: bool| {
        let d: Vec<f64> = run
            .frames
            .iter()
            .filter_map(|f| {
                let (a, b) = if upper {
                    (f.hjc[i], f.kjc[i])
                } else {
                    (f.kjc[i], f.ajc[i])
                };
                a.zip(b).map(|(a, b)| (a - b).norm())
            })
            .collect();
        (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
    };
    let segments: Vec<SegmentFit> = model
        .segments
        .iter()
        .zip(&frames)
        .enumerate()
        .map(|(k, (s, f))| SegmentFit {
            name: s.name.clone(),
            method: FrameChoice::Recipe,
            link: f.clone(),
            length_m: match k {
                1 | 4 => mean_length(k / 4, true),
                2 | 5 => mean_length(k / 4, false),
                _ => None,
            },
        })
        .collect();
    let centres = |i: usize, k: usize| -> Vec<Option<Vector3<f64>>> {
        run.frames
            .iter()
            .map(|f| [f.hjc, f.kjc, f.ajc][k][i])
            .collect()
    };
    let mut joints = Vec::new();
    for (ji, j) in model.joints.iter().enumerate() {
        let (side, k) = (ji / 3, ji % 3);
        let c = centres(side, k);
        let local = |seg: usize| {
            let (mut s, mut n_used) = (Vector3::zeros(), 0u64);
            let mut all = Vec::new();
            for (t, p) in c.iter().enumerate() {
                if let (Some(p), Some(pose)) = (p, frames[seg].pose(t)) {
                    let l = pose.local(p);
                    s += l;
                    n_used += 1;
                    all.push(l);
                }
            }
            let mean = if n_used > 0 { s / n_used as f64 } else { s };
            let rms = if n_used > 0 {
                (all.iter().map(|l| (l - mean).norm_squared()).sum::<f64>() / n_used as f64).sqrt()
            } else {
                0.0
            };
            (mean, rms, n_used)
        };
        let (rp, rms_p, used) = local(j.parent);
        let (rc, rms_c, _) = local(j.child);
        joints.push(JointFit {
            name: j.name.clone(),
            parent: j.parent,
            child: j.child,
            solution: JointSolution {
                r_parent: rp,
                r_child: rc,
                residual_rms_m: rms_p.max(rms_c),
                singular_values: [0.0; 6],
                condition: None,
                frames_used: used,
                undetermined: None,
                weak: Vec::new(),
                centre_given: true,
            },
            centres: c,
        });
    }
    let mut vmarkers = Vec::new();
    let mut stats = Vec::new();
    for (s, seg) in model.segments.iter().enumerate() {
        let first = vmarkers.len();
        for m in &seg.markers {
            if let Some(i) = cgm::find_marker(trial.markers.labels(), m) {
                vmarkers.push(linkfit_core::estimate::vmarkers::vmarker(
                    trial, i, s, &frames[s],
                ));
            }
        }
        let refs: Vec<_> = vmarkers[first..].iter().collect();
        stats.push(linkfit_core::estimate::vmarkers::pooled(&refs));
    }
    let fit = Fit {
        model: model.name.clone(),
        source: trial.source.clone(),
        n_frames: n,
        point_rate_hz: trial.point_rate_hz,
        first_frame: trial.first_frame,
        labels: trial.markers.labels().to_vec(),
        segments,
        joints,
        vmarkers,
        segment_vmarker_stats: stats,
        warnings: Vec::new(),
    };
    let kin = Kinematics {
        progression: None,
        static_offsets: Vec::new(),
        frames: FrameKind::Anatomical,
        sequence: seq,
        segments: model
            .segments
            .iter()
            .zip(&frames)
            .map(|(s, f)| AnatomicalSegment {
                name: s.name.clone(),
                transform: None,
                poses: f.clone(),
            })
            .collect(),
        joints: model
            .joints
            .iter()
            .map(|j| JointAngles {
                name: j.name.clone(),
                kind: j.kind,
                side: j.side,
                euler: linkfit_core::estimate::angles::relative_angles(
                    &frames[j.parent],
                    &frames[j.child],
                    seq,
                ),
                convention: None,
            })
            .collect(),
        regressions: Vec::new(),
    };
    (fit, kin)
}

/// What a fit of the conventional model takes from the subject: the measurements (SI, with
/// their sources), the subject as the model uses them, the foot offsets, the static
/// calibration (when there was one, or a subject file holds one) and the flat-foot option.
struct SubjectData {
    meas: Measurements,
    sub: CgmSubject,
    offsets: FootOffsets,
    calibration: Option<CgmCalibration>,
    flat: bool,
}

/// The turn of `trial`'s lab to Z up ([`cgm::lab_up`], [`cgm::turn_to_z_up`]), with a note
/// saying so, when its vertical is another axis; `None` for a Z-up lab (or no pelvis to tell).
fn lab_turn(
    trial: &Trial,
    mk: &cgm::CgmMarkers,
    notes: &mut Vec<String>,
) -> Option<nalgebra::Matrix3<f64>> {
    let (up, off) = cgm::lab_up(trial, mk)?;
    let r = cgm::turn_to_z_up(&up)?;
    notes.push(format!(
        "conventional model: the lab's vertical in {} is {} (the pelvis's mean up axis lies {:.0}° from it): Plug-in Gait's recipe, which takes Z as up, ran in the lab turned to Z up, and its outputs are turned back",
        trial.source,
        axis_name(&up),
        off.to_degrees()
    ));
    Some(r)
}

/// The lab's vertical of `trial` for a model file's `level` points
/// ([`linkfit_core::estimate::vertical::lab_vertical`]; +Z when the trial cannot tell), with a
/// note when it is not +Z and the model has points that measure a height.
pub fn model_vertical(trial: &Trial, model: &Model, notes: &mut Vec<String>) -> Vector3<f64> {
    let Some((up, off)) = linkfit_core::estimate::vertical::lab_vertical(trial, model) else {
        return Vector3::z();
    };
    let uses = model.points.iter().any(|p| p.level.is_some()) || model.progression.is_some();
    if up != Vector3::z() && uses {
        notes.push(format!(
            "the lab's vertical in {} is {} (from the model's leaf segments to its root, {:.0}° off): its level points and progression frame measure height along it",
            trial.source,
            axis_name(&up),
            off.to_degrees()
        ));
    }
    up
}

/// A signed lab axis as the notes name it: `+Y`.
fn axis_name(axis: &Vector3<f64>) -> String {
    linkfit_core::estimate::vertical::nearest_axis(axis)
        .1
        .to_uppercase()
}

/// The request's `subject_params` as measurements (source: given).
fn given_measurements(req: &FitRequest) -> Result<Measurements, ConventionalError> {
    given_from(&req.subject_params)
}

fn given_from(params: &[String]) -> Result<Measurements, ConventionalError> {
    let mut meas = Measurements::default();
    for a in params {
        let (n, v) = Measurements::parse_assignment(a)?;
        meas.set(&n, v, Source::Given);
    }
    meas.check_plausible()?;
    Ok(meas)
}

/// The subject of `meas`, or the error naming every measurement missing and the files
/// `searched` (`(what, file)`: `("static trial", "s.c3d")`).
fn subject_of(
    meas: &Measurements,
    def: &ConventionalDef,
    searched: &[(&str, &str)],
) -> Result<CgmSubject, ConventionalError> {
    meas.check_plausible()?;
    CgmSubject::from_measurements(meas, def).map_err(|m| ConventionalError::MissingMeasurements {
        list: m
            .iter()
            .map(|x| format!("{} (for {})", x.name, x.needed_for))
            .collect::<Vec<_>>()
            .join(", "),
        searched: searched
            .iter()
            .map(|(what, file)| format!("the {what} {file}"))
            .collect::<Vec<_>>()
            .join(" and "),
    })
}

/// Whether the measurements of one subject's two sources agree (those of [`SUBJECT_NAMES`]
/// that are not given): body mass within 5 %, lengths within 2 % or 5 mm. `first` is the
/// static trial or the subject file, `file` the trial.
fn agree(
    a: &Measurements,
    b: &Measurements,
    given: &Measurements,
    (source, first): (Reference, &str),
    file: &str,
) -> Result<(), ConventionalError> {
    for n in SUBJECT_NAMES {
        if given.get(n).is_some() {
            continue;
        }
        if let (Some(x), Some(y)) = (a.get(n), b.get(n)) {
            let tol = if n == "Bodymass" {
                0.05 * y.abs().max(1.0)
            } else {
                0.005f64.max(0.02 * y.abs())
            };
            if (x - y).abs() > tol {
                return Err(ConventionalError::SubjectMismatch {
                    against: source,
                    reference: first.to_string(),
                    file: file.to_string(),
                    what: format!(
                        "{n} is {} in the {} and {} in the trial",
                        Measurements::display_value(n, x),
                        source.noun(),
                        Measurements::display_value(n, y)
                    ),
                });
            }
        }
    }
    Ok(())
}

/// The ASIS markers' mean distances of two trials agree within 20 mm (one pelvis).
fn same_pelvis(
    d_static: Option<f64>,
    d_trial: Option<(f64, &str)>,
    (source, static_file): (Reference, &str),
) -> Result<(), ConventionalError> {
    if let (Some(a), Some((b, file))) = (d_static, d_trial) {
        if (a - b).abs() > 0.02 {
            return Err(ConventionalError::SubjectMismatch {
                against: source,
                reference: static_file.to_string(),
                file: file.to_string(),
                what: format!(
                    "the ASIS markers are {:.1} mm apart in the {} and {:.1} mm in the trial",
                    a * 1e3,
                    source.noun(),
                    b * 1e3
                ),
            });
        }
    }
    Ok(())
}

/// What the static calibration found beyond [`SubjectData`]: the static's markers and mean
/// ASIS distance.
struct StaticFound {
    markers: cgm::CgmMarkers,
    asis_distance_m: Option<f64>,
}

/// Plug-in Gait's static calibration of `st`: the measurements given > the static's
/// `PROCESSING` (its foot offsets left out: the calibration measures them) > the trial's
/// (`trial_meas`, offsets and inter-ASIS distance left out), the subject, the foot offsets
/// and inter-ASIS distance it measures. `trial_asis` (the trial's mean ASIS distance and
/// file) refuses the static of another pelvis.
fn static_calibration(
    given: &Measurements,
    static_meas: Option<&(Measurements, &'static str)>,
    trial_meas: Option<(&Measurements, &'static str)>,
    st: &Trial,
    def: &ConventionalDef,
    trial_asis: Option<(f64, &str)>,
    notes: &mut Vec<String>,
) -> Result<(SubjectData, StaticFound), ConventionalError> {
    let mut meas = given.clone();
    if let Some((sm, unit)) = static_meas {
        let mut sm = sm.clone();
        for n in OFFSET_NAMES {
            sm.values.remove(n);
        }
        meas.fill_from(&sm);
        if !sm.values.is_empty() {
            notes.push(format!(
                "conventional model: static trial's parameters read with angles in {unit}"
            ));
        }
    }
    if let Some((tm, unit)) = trial_meas {
        let mut tm = tm.clone();
        for n in OFFSET_NAMES {
            tm.values.remove(n);
        }
        // The static's calibration measures the inter-ASIS distance unless given.
        tm.values.remove("InterAsisDistance");
        meas.fill_from(&tm);
        if !tm.values.is_empty() {
            notes.push(format!(
                "conventional model: trial's parameters read with angles in {unit}"
            ));
        }
    }
    let mut searched = vec![("static trial", st.source.as_str())];
    searched.extend(trial_asis.map(|(_, f)| ("trial", f)));
    let sub = subject_of(&meas, def, &searched)?;
    let flat = meas.get("FlatFoot").map_or(def.flat_foot, |v| v != 0.0);
    let names = names_of(def);
    let smk = cgm::resolve_markers(st.markers.labels(), &names).map_err(|m| {
        ConventionalError::MissingMarkers {
            file: st.source.clone(),
            list: missing_list(&m, true),
        }
    })?;
    if let Some(h) = smk.heel.iter().position(|h| h.is_none()) {
        return Err(ConventionalError::MissingMarkers {
            file: st.source.clone(),
            list: missing_list(
                &[cgm::MissingMarker {
                    name: names.heel[h].clone(),
                    consequence: cgm::consequence_of_missing("HEE"),
                }],
                true,
            ),
        });
    }
    // The same subject? The ASIS of one pelvis stay at one distance.
    let d_static = mean_distance(st, smk.asis[0], smk.asis[1]);
    same_pelvis(d_static, trial_asis, (Reference::StaticTrial, &st.source))?;
    let mut turn_notes = Vec::new();
    let st_turned = lab_turn(st, &smk, &mut turn_notes).map(|r| cgm::turned_trial(st, &r));
    notes.extend(turn_notes);
    let stz = st_turned.as_ref().unwrap_or(st);
    let c = cgm::calibrate(
        stz.n_frames(),
        |t, i| stz.markers.get(t, i),
        &smk,
        &sub,
        &def.hip,
        [flat; 2],
    )
    .map_err(|e| ConventionalError::Calibration {
        file: st.source.clone(),
        why: match e {
            e @ cgm::CgmCalibrationError::Degenerate { .. } => e.to_string(),
            cgm::CgmCalibrationError::NoCompleteFrame { never } => format!(
                "no frame has all the Plug-in Gait markers together{}",
                if never.is_empty() {
                    String::new()
                } else {
                    format!(
                        " ({} never present)",
                        never
                            .iter()
                            .filter_map(|&i| st.markers.labels().get(i))
                            .cloned()
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }
            ),
        },
    })?;
    let src = Source::Calibrated(st.source.clone());
    if c.inter_asis_measured {
        meas.set("InterAsisDistance", c.inter_asis_m, src.clone());
    }
    for (i, s) in ["L", "R"].iter().enumerate() {
        meas.set(
            &format!("{s}StaticPlantFlex"),
            c.offsets.plant_flex_rad[i],
            src.clone(),
        );
        meas.set(
            &format!("{s}StaticRotOff"),
            c.offsets.rot_off_rad[i],
            src.clone(),
        );
    }
    notes.push(format!(
        "conventional model: static calibration on {} frames of {} (flat foot {}): plantar flexion offsets L {:.3}° R {:.3}°, rotation offsets L {:.3}° R {:.3}°, inter-ASIS distance {:.2} mm",
        c.frames,
        st.source,
        if flat { "on" } else { "off" },
        c.offsets.plant_flex_rad[0].to_degrees(),
        c.offsets.plant_flex_rad[1].to_degrees(),
        c.offsets.rot_off_rad[0].to_degrees(),
        c.offsets.rot_off_rad[1].to_degrees(),
        c.inter_asis_m * 1e3
    ));
    Ok((
        SubjectData {
            meas,
            sub,
            offsets: c.offsets,
            calibration: Some(c),
            flat,
        },
        StaticFound {
            markers: smk,
            asis_distance_m: d_static,
        },
    ))
}

/// Why a measurement given with the request cannot be used with a subject file.
fn disagreement(path: &Path, name: &str, given: f64, file: f64) -> ConventionalError {
    ConventionalError::SubjectDisagrees {
        subject: path.display().to_string(),
        what: format!(
            "{name} is given as {} but the subject was calibrated with {}",
            Measurements::display_value(name, given),
            Measurements::display_value(name, file)
        ),
    }
}

/// The subject of a fit from a conventional model's subject file
/// ([`ConventionalSubjectFile`]): its measurements and static offsets, as the static
/// calibration that wrote it found them. A measurement given with the request must agree
/// with the file's (to 1e-9 of its SI value); the trial's `PROCESSING` (offsets and
/// inter-ASIS distance left out) fills what the file lacks, and must agree on the subject's
/// body measurements; the trial's ASIS markers must be as far apart as in the static.
#[allow(clippy::too_many_arguments)]
fn with_subject_file(
    path: &Path,
    model: &Model,
    def: &ConventionalDef,
    given: &Measurements,
    trial_meas: Option<(&Measurements, &'static str)>,
    trial: &Trial,
    mk: &cgm::CgmMarkers,
    notes: &mut Vec<String>,
) -> Result<SubjectData, PipelineError> {
    let f = ConventionalSubjectFile::load(path)?;
    f.check_model(&model.name, recipe_name(def), path)?;
    let c = &f.conventional;
    let from_file = c.measurements();
    for (n, (v, _)) in &given.values {
        if let Some(w) = from_file.get(n) {
            if (v - w).abs() > 1e-9 * w.abs().max(1.0) {
                return Err(disagreement(path, n, *v, w).into());
            }
        }
    }
    let subject_name = path.display().to_string();
    if let Some((tm, _)) = trial_meas {
        agree(
            &from_file,
            tm,
            given,
            (Reference::SubjectFile, &subject_name),
            &trial.source,
        )?;
    }
    same_pelvis(
        Some(c.asis_distance_m),
        mean_distance(trial, mk.asis[0], mk.asis[1]).map(|d| (d, trial.source.as_str())),
        (Reference::SubjectFile, &subject_name),
    )?;
    let mut meas = given.clone();
    meas.fill_from(&from_file);
    if let Some((tm, unit)) = trial_meas {
        let mut tm = tm.clone();
        for n in OFFSET_NAMES {
            tm.values.remove(n);
        }
        tm.values.remove("InterAsisDistance");
        let added: Vec<String> = tm
            .values
            .keys()
            .filter(|k| meas.get(k).is_none())
            .cloned()
            .collect();
        meas.fill_from(&tm);
        if !added.is_empty() {
            notes.push(format!(
                "conventional model: the trial's parameters (angles in {unit}) add {} to the subject file's measurements",
                added.join(", ")
            ));
        }
    }
    let sub = subject_of(
        &meas,
        def,
        &[("subject file", &subject_name), ("trial", &trial.source)],
    )?;
    let incomplete = |what: &str| ConventionalError::SubjectIncomplete {
        subject: subject_name.clone(),
        what: what.into(),
    };
    let offsets = FootOffsets::from_measurements(&from_file)
        .ok_or_else(|| incomplete("foot offsets (LStaticPlantFlex, RStaticPlantFlex)"))?;
    let inter_asis = from_file
        .get("InterAsisDistance")
        .ok_or_else(|| incomplete("InterAsisDistance"))?;
    let calibration = CgmCalibration {
        inter_asis_m: inter_asis,
        inter_asis_measured: matches!(
            meas.source("InterAsisDistance"),
            Some(Source::Calibrated(_))
        ),
        offsets,
        frames: c.frames_used,
    };
    notes.push(format!(
        "conventional model: subject file {} (static trial {}): plantar flexion offsets L {:.3}° R {:.3}°, rotation offsets L {:.3}° R {:.3}°, inter-ASIS distance {:.2} mm",
        path.display(),
        f.static_trial.source,
        offsets.plant_flex_rad[0].to_degrees(),
        offsets.plant_flex_rad[1].to_degrees(),
        offsets.rot_off_rad[0].to_degrees(),
        offsets.rot_off_rad[1].to_degrees(),
        inter_asis * 1e3
    ));
    Ok(SubjectData {
        meas,
        sub,
        offsets,
        calibration: Some(calibration),
        flat: c.flat_foot,
    })
}

fn recipe_name(def: &ConventionalDef) -> &'static str {
    match def.recipe {
        linkfit_data::model::conventional::Recipe::Cgm1 => "cgm1",
    }
}

/// The subject file of a conventional model from its static trial `st` (labels renamed,
/// conditioned; `st_params` its C3D parameters) and the measurements `subject_params`
/// (`NAME=VALUE`, as [`FitRequest::subject_params`]): the static calibration a fit with the
/// static trial runs, with every measurement used and the joint centres the static shows
/// (module documentation of [`linkfit_data::subject::conventional`]). Returns the file and
/// notes on what was read.
pub fn calibrate_subject(
    model: &Model,
    def: &ConventionalDef,
    st: &Trial,
    st_params: Option<&Parameters>,
    subject_params: &[String],
) -> Result<(ConventionalSubjectFile, Vec<String>), ConventionalError> {
    let mut notes = Vec::new();
    let given = given_from(subject_params)?;
    let static_meas = st_params.map(|p| c3d_measurements(p, &st.source));
    let (data, found) = static_calibration(
        &given,
        static_meas.as_ref(),
        None,
        st,
        def,
        None,
        &mut notes,
    )?;
    let c = data.calibration.expect("a static calibration");
    let mut sub = data.sub.clone();
    sub.inter_asis_m = Some(c.inter_asis_m);
    let geo = CgmGeometry::new(&sub, &def.hip, c.inter_asis_m);
    let mode = FootMode::Static {
        flat_foot: [data.flat; 2],
        output: false,
    };
    let frames = cgm::kinematics(st, &found.markers, &sub, &geo, mode);
    let centres = recipe_centres(st, &found.markers, &frames, &geo);
    let file = ConventionalSubjectFile {
        format: linkfit_data::subject::SUBJECT_FORMAT.into(),
        version: linkfit_data::subject::SUBJECT_VERSION,
        linkfit_version: env!("CARGO_PKG_VERSION").into(),
        model: model.name.clone(),
        static_trial: linkfit_data::subject::TrialUsed {
            source: st.source.clone(),
            frames: st.n_frames(),
        },
        conventional: ConventionalSubject {
            recipe: recipe_name(def).into(),
            flat_foot: data.flat,
            frames_used: c.frames,
            asis_distance_m: found.asis_distance_m.unwrap_or(c.inter_asis_m),
            measurements: ConventionalSubject::entries(&data.meas),
            centres,
        },
    };
    Ok((file, notes))
}

/// The joint centres of the static's frames in the recipe's frames: each hip in the pelvis
/// (Davis's, constant), each knee and ankle in the frame of its chord (origin the joint
/// marker, z towards the proximal centre, y normal to the plane of proximal centre, marker and
/// wand, x = y × z), mean and RMS spread, with the mean segment length.
fn recipe_centres(
    st: &Trial,
    mk: &cgm::CgmMarkers,
    frames: &[cgm::CgmFrame],
    geo: &CgmGeometry,
) -> Vec<RecipeCentre> {
    use nalgebra::Matrix3;
    let chord_frame = |m: Vector3<f64>, p: Vector3<f64>, w: Vector3<f64>| {
        let z = (p - m).try_normalize(1e-12)?;
        let y = z.cross(&(w - m)).try_normalize(1e-12)?;
        Some((m, Matrix3::from_columns(&[y.cross(&z), y, z])))
    };
    let mut out = Vec::new();
    for (i, p) in ["l", "r"].iter().enumerate() {
        out.push(RecipeCentre {
            joint: format!("{p}_hip"),
            frame: "pelvis".into(),
            position_m: [
                geo.hjc_pelvis[i].x,
                geo.hjc_pelvis[i].y,
                geo.hjc_pelvis[i].z,
            ],
            spread_m: 0.0,
            segment_length_m: None,
        });
        for (joint, marker, wand) in [
            ("knee", mk.knee[i], mk.thigh_wand[i]),
            ("ankle", mk.ankle[i], mk.tibia_wand[i]),
        ] {
            let mut local = Vec::new();
            let mut lengths = Vec::new();
            for (t, f) in frames.iter().enumerate() {
                let (centre, prox) = if joint == "knee" {
                    (f.kjc[i], f.hjc[i])
                } else {
                    (f.ajc[i], f.kjc[i])
                };
                let (Some(c), Some(pr), Some(m), Some(w)) = (
                    centre,
                    prox,
                    st.markers.get(t, marker),
                    st.markers.get(t, wand),
                ) else {
                    continue;
                };
                if let Some((o, r)) = chord_frame(m, pr, w) {
                    local.push(r.tr_mul(&(c - o)));
                    lengths.push((c - pr).norm());
                }
            }
            if local.is_empty() {
                continue;
            }
            let n = local.len() as f64;
            let mean = local.iter().sum::<Vector3<f64>>() / n;
            let spread = (local.iter().map(|l| (l - mean).norm_squared()).sum::<f64>() / n).sqrt();
            out.push(RecipeCentre {
                joint: format!("{p}_{joint}"),
                frame: "chord".into(),
                position_m: [mean.x, mean.y, mean.z],
                spread_m: spread,
                segment_length_m: Some(lengths.iter().sum::<f64>() / n),
            });
        }
    }
    out
}

/// The measurements a model file's machinery (virtual points, static offsets) reads, first
/// found wins: the request's, the static trial's C3D `PROCESSING` (or, with a subject file and
/// no static trial, the subject file's: [`subject_file_measurements`]), the trial's. Returns
/// those of the trial and, with a static trial (its source and parameters), the static trial's
/// own (the request's, then its `PROCESSING`). A static trial or subject file whose body
/// measurements disagree with the trial's `PROCESSING` (another subject's: body mass by more
/// than 5 %, a length by more than 2 % or 5 mm, not given) is refused naming the measurement
/// and both values, as for the built-in model.
pub fn model_measurements(
    req: &FitRequest,
    model: &Model,
    trial_source: &str,
    params: Option<&Parameters>,
    static_trial: Option<(&str, Option<&Parameters>)>,
    notes: &mut Vec<String>,
) -> Result<(Measurements, Option<Measurements>), PipelineError> {
    let given = given_measurements(req)?;
    // The trial's own PROCESSING, read once.
    let trial_meas = params.map(|p| c3d_measurements(p, trial_source));
    let mut meas = given.clone();
    let mut static_meas = None;
    if let Some((src, sp)) = static_trial {
        let mut sm = given.clone();
        if let Some(p) = sp {
            let (own, _) = c3d_measurements(p, src);
            // The same subject? Their body measurements agree (as for the built-in model).
            if let Some((tm, _)) = &trial_meas {
                agree(
                    &own,
                    tm,
                    &given,
                    (Reference::StaticTrial, src),
                    trial_source,
                )?;
            }
            sm.fill_from(&own);
        }
        sm.check_plausible().map_err(ConventionalError::from)?;
        meas = sm.clone();
        static_meas = Some(sm);
    } else if let (Some(path), None) = (&req.subject, &model.conventional) {
        meas = subject_file_measurements(Path::new(path), model, &given)?;
        if let Some((tm, unit)) = &trial_meas {
            agree(
                &meas,
                tm,
                &given,
                (Reference::SubjectFile, path),
                trial_source,
            )?;
            let used = model.point_measurements();
            let added: Vec<&str> = tm
                .values
                .keys()
                .map(String::as_str)
                .filter(|k| meas.get(k).is_none() && used.contains(k))
                .collect();
            if !added.is_empty() {
                notes.push(format!(
                    "model {}: the trial's parameters (angles in {unit}) add {} to the measurements of subject file {path}",
                    model.name,
                    added.join(", ")
                ));
            }
        }
    }
    if let Some((tm, _)) = &trial_meas {
        meas.fill_from(tm);
    }
    meas.check_plausible().map_err(ConventionalError::from)?;
    Ok((meas, static_meas))
}

/// The measurements of a fit of model file `model` with the subject file `path` (checked
/// against the model): those `given` with the request, then the file's. A given value that
/// differs from the file's (to 1e-9 of its SI value) is refused naming both: the file's are
/// those its static trial was calibrated with.
pub fn subject_file_measurements(
    path: &Path,
    model: &Model,
    given: &Measurements,
) -> Result<Measurements, PipelineError> {
    let s = linkfit_data::subject::Subject::load(path)?;
    s.check(model, path)?;
    let from_file = s.measurements();
    for (n, (v, _)) in &given.values {
        if let Some(w) = from_file.get(n) {
            if (v - w).abs() > 1e-9 * w.abs().max(1.0) {
                return Err(disagreement(path, n, *v, w).into());
            }
        }
    }
    let mut meas = given.clone();
    meas.fill_from(&from_file);
    Ok(meas)
}

/// The measurements a subject file of model file `model` holds: of `meas` (a static trial's,
/// as [`model_measurements`] reads them), those the virtual points read and those of the
/// static offsets the file does not hold (`offsets_held`: their segments).
pub fn measurements_to_keep(
    model: &Model,
    meas: &Measurements,
    offsets_held: &[&str],
) -> Measurements {
    let mut names = model.point_measurements();
    for s in &model.segments {
        if !offsets_held.contains(&s.name.as_str()) {
            names.extend(model.offset_measurements(&s.name));
        }
    }
    Measurements {
        values: meas
            .values
            .iter()
            .filter(|(k, _)| names.contains(&k.as_str()))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect(),
    }
}

/// Adds the virtual points of `model` ([`linkfit_data::model::virtual_points`]) to `trial` and
/// to the static trial, from the measurements of [`model_measurements`]; the points only a
/// static offset's reference uses ([`Model::static_only_points`]) to the static trial only.
/// Returns the trial's measurements.
pub fn add_virtual_points(
    req: &FitRequest,
    model: &Model,
    trial: &mut Trial,
    params: Option<&Parameters>,
    static_trial: Option<(&mut Trial, Option<&Parameters>)>,
    notes: &mut Vec<String>,
) -> Result<Measurements, PipelineError> {
    let static_src = static_trial
        .as_ref()
        .map(|(st, sp)| (st.source.clone(), *sp));
    let (meas, static_meas) = model_measurements(
        req,
        model,
        &trial.source,
        params,
        static_src.as_ref().map(|(s, p)| (s.as_str(), *p)),
        notes,
    )?;
    if let (Some((st, _)), Some(sm)) = (static_trial, &static_meas) {
        add_points_of_trial(st, model, sm, true, notes)?;
    }
    add_points_of_trial(trial, model, &meas, false, notes)?;
    Ok(meas)
}

/// Adds to `trial` the virtual points it computes ([`Model::points_of_trial`]; `is_static`:
/// the static trial) from `meas`, heights along its lab's vertical ([`model_vertical`]).
pub fn add_points_of_trial(
    trial: &mut Trial,
    model: &Model,
    meas: &Measurements,
    is_static: bool,
    notes: &mut Vec<String>,
) -> Result<(), ConventionalError> {
    let points = model.points_of_trial(is_static);
    let davis = linkfit_data::model::conventional::DavisDef::default();
    let up = model_vertical(trial, model, notes);
    notes.extend(
        linkfit_core::estimate::virtual_points::add_virtual_points_up(
            trial, &points, meas, &davis, &up,
        )?,
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_markers_are_grouped_by_what_is_lost() {
        let names = cgm::CgmMarkerNames::default();
        // None of Plug-in Gait's markers: one clause per part of the model, every marker named.
        let none = cgm::resolve_markers(&["A".to_string(), "B".to_string()], &names).unwrap_err();
        let text = missing_list(&none, false);
        assert!(text.starts_with("the trial lacks Plug-in Gait markers: markers LASI, RASI, "));
        assert_eq!(text.matches("are missing").count(), 4, "{text}");
        assert!(!text.contains("is missing"), "{text}");
        for m in &none {
            assert!(text.contains(&m.name), "{} not named: {text}", m.name);
        }
        assert!(text.ends_with("(label them so, or map the lab's labels to them with a label map)"));
        // One marker: in the singular.
        let one = [cgm::MissingMarker {
            name: "LKNE".into(),
            consequence: cgm::consequence_of_missing("KNE"),
        }];
        let text = missing_list(&one, true);
        assert!(
            text.starts_with(
                "the static trial lacks Plug-in Gait markers: marker LKNE is missing: without it"
            ),
            "{text}"
        );
        assert!(text.ends_with("(label it so, or map the lab's label to it with a label map)"));
    }
}
