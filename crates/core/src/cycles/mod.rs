//! Gait cycles: events, time-normalised curves, spatio-temporal parameters — the view a gait
//! lab reads.
//!
//! A **gait cycle** (stride) of one side runs from a foot strike to the next foot strike of the
//! same foot. Clinicians read every variable over it normalised to 0–100 % of the cycle, the
//! left (red) and right (green) cycles overlaid with their mean ± SD, beside the
//! spatio-temporal parameters (cadence, speed, stride and step length and width, stance and
//! double support).
//!
//! The stages, each a plain function of plain data:
//!
//! 1. [`events`]: the events of the file (C3D `EVENT` group and header events, any vendor's
//!    labels), each with its source, and the check that they follow the order of a gait cycle;
//! 2. [`plates`]: events from the force platforms (vertical force through 20 N) and which foot
//!    made them;
//! 3. [`direction`] and [`kinematic`]: up and the walking direction from the pelvis, at any lab
//!    heading, and events from the heel and toe relative to the pelvis (Zeni et al. 2008);
//! 4. [`resample`]: every variable over every cycle at 101 points, mean and SD;
//! 5. [`spatiotemporal`]: the parameters of each cycle;
//! 6. [`pool`](mod@pool): the cycles of several trials of one subject together.
//!
//! [`gait_cycles`] chains them for one trial as [`CycleOptions::events`] says; [`GaitInput`]
//! holds what it needs beyond the trial (the pelvis, the feet, the variables), and
//! [`GaitInput::from_fit`] builds it from a fit. Nothing is guessed: an event outside the
//! trial, out of order, or from a contact of two feet is reported and not used; a cycle is only
//! made from two strikes of one foot with its foot off between and no event missing; a
//! variable with a gap in a cycle has no curve there.
//!
//! Times are seconds from the trial's first frame (frame 0 at 0 s, as in `angles.csv`); frames
//! are 0-based indices of the trial (writers add the file's first frame number). Angles are in
//! radians, moments in N·m, powers in W, lengths in metres, all in the lab frame.

pub mod direction;
pub mod events;
mod input;
pub mod kinematic;
pub mod plates;
pub mod pool;
pub mod resample;
pub mod spatiotemporal;

use nalgebra::Vector3;

pub use direction::{DirectionMethod, Progression};
pub use events::{EventKind, EventSource, GaitEvent, RejectedEvent};
pub use input::variable_side;
pub use kinematic::ZeniOptions;
pub use plates::PlateContact;
pub use pool::{pool, Pooled, PooledCycle, PooledSide};
pub use resample::POINTS;
pub use spatiotemporal::SpatioTemporal;

use events::{side_index, side_name};
use linkfit_data::model::Side;
use linkfit_data::trial::Trial;
use linkfit_data::EventChoice;

/// A marker's (or a mid-point's) trajectory, m, lab.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Its name (`r-CT`, `mid(R_MT_1, R_MT_5)`).
    pub name: String,
    /// Per frame, the position or `None` where missing.
    pub positions: Vec<Option<Vector3<f64>>>,
}

/// What the cycles need to know about one foot.
#[derive(Debug, Clone, PartialEq)]
pub struct FootInput {
    /// The side.
    pub side: Side,
    /// The foot segment's name, when the model has one.
    pub segment: Option<String>,
    /// The heel marker's trajectory (foot strikes, lengths).
    pub heel: Option<Trajectory>,
    /// The toe marker's trajectory (foot offs).
    pub toe: Option<Trajectory>,
    /// The foot segment's markers (its outline on a plate; without a declared heel or toe,
    /// the most posterior and most anterior of them stand in).
    pub markers: Vec<Trajectory>,
}

/// The unit of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Unit {
    /// An angle, rad (written in degrees).
    #[serde(rename = "deg")]
    Radian,
    /// A moment, N·m.
    #[serde(rename = "N.m")]
    NewtonMetre,
    /// A moment per body mass, N·m/kg.
    #[serde(rename = "N.m/kg")]
    NewtonMetrePerKg,
    /// A power, W.
    #[serde(rename = "W")]
    Watt,
}

/// A variable to resample over the cycles.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Its name: the column of `angles.csv` or `dynamics.csv` it comes from.
    pub name: String,
    /// Its unit.
    pub unit: Unit,
    /// The side it belongs to (a left knee angle is resampled over left cycles); `None` for
    /// the pelvis and other unsided segments, resampled over both sides' cycles.
    pub side: Option<Side>,
}

/// A variable's values per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The variable.
    pub variable: Variable,
    /// Per frame of the trial, in [`Series::variable`]'s unit; `None` where missing.
    pub values: Vec<Option<f64>>,
}

/// What [`gait_cycles`] needs beyond the trial.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitInput {
    /// The model's name, for messages.
    pub model: String,
    /// A point fixed in the pelvis per frame (m, lab): the root link's origin.
    pub pelvis: Vec<Option<Vector3<f64>>>,
    /// The pelvis's anterior axis per frame (unit, lab), when the model's anatomical frames
    /// give it (forward on a treadmill).
    pub pelvis_anterior: Option<Vec<Option<Vector3<f64>>>>,
    /// The feet the model has (none, one or two).
    pub feet: Vec<FootInput>,
    /// Why a side has no foot, for messages (`the model has no left foot segment …`).
    pub missing_feet: Vec<String>,
    /// The variables to resample.
    pub series: Vec<Series>,
}

/// Options of [`gait_cycles`].
#[derive(Debug, Clone, PartialEq)]
pub struct CycleOptions {
    /// Where the events come from.
    pub events: EventChoice,
    /// Vertical force (N) at which a plate is loaded.
    pub threshold_n: f64,
    /// Plates (0-based) to ignore.
    pub ignore_plates: Vec<usize>,
    /// The kinematic detector's options.
    pub zeni: ZeniOptions,
}

impl Default for CycleOptions {
    fn default() -> Self {
        CycleOptions {
            events: EventChoice::Auto,
            threshold_n: crate::dynamics::plates::DEFAULT_THRESHOLD_N,
            ignore_plates: Vec::new(),
            zeni: ZeniOptions::default(),
        }
    }
}

/// One gait cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// The side.
    pub side: Side,
    /// The foot strike that starts it.
    pub start: GaitEvent,
    /// The next foot strike of the same side.
    pub end: GaitEvent,
    /// Its foot off.
    pub foot_off: Option<GaitEvent>,
    /// Its spatio-temporal parameters.
    pub params: SpatioTemporal,
    /// Per variable of [`GaitCycles::variables`], its [`POINTS`] values over the cycle (in the
    /// variable's unit), or `None`: a variable of the other side, or one with a gap in the
    /// cycle.
    pub curves: Vec<Option<Vec<f64>>>,
}

/// The cycles of one side, with their means.
#[derive(Debug, Clone, PartialEq)]
pub struct SideCycles {
    /// The side.
    pub side: Side,
    /// Its cycles, in time order.
    pub cycles: Vec<Cycle>,
    /// Per variable, the mean curve over the cycles that have one.
    pub mean: Vec<Option<Vec<f64>>>,
    /// Per variable, the sample SD (two cycles or more).
    pub sd: Vec<Option<Vec<f64>>>,
    /// Per spatio-temporal parameter ([`spatiotemporal::NAMES`]), the mean over the cycles.
    pub params_mean: [Option<f64>; 10],
    /// Per parameter, the sample SD.
    pub params_sd: [Option<f64>; 10],
}

/// The gait cycles of a trial: see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitCycles {
    /// What was asked for.
    pub choice: EventChoice,
    /// The events used, in time order.
    pub events: Vec<GaitEvent>,
    /// The events not used, and why.
    pub rejected: Vec<RejectedEvent>,
    /// The plates' contacts, when plates were read.
    pub contacts: Vec<PlateContact>,
    /// The resampled variables.
    pub variables: Vec<Variable>,
    /// `[right, left]`.
    pub sides: [SideCycles; 2],
    /// Up and the walking direction, when the pelvis gave them.
    pub progression: Option<Progression>,
    /// What the user should know.
    pub notes: Vec<String>,
    /// The trial's point rate (Hz).
    pub rate_hz: f64,
    /// The file's number of frame 0.
    pub first_frame: u32,
}

impl GaitCycles {
    /// The cycles of `side`.
    pub fn side(&self, side: Side) -> &SideCycles {
        &self.sides[side_index(side)]
    }

    /// Index of the variable named `name`.
    pub fn variable(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// Every cycle, right then left.
    pub fn all_cycles(&self) -> impl Iterator<Item = &Cycle> {
        self.sides.iter().flat_map(|s| s.cycles.iter())
    }
}

/// Why there are no gait cycles. Each names the trial and says what was missing.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CycleError {
    /// No gait events from any source asked for.
    #[error("{source_name}: no gait events: {what}")]
    NoEvents {
        /// The trial.
        source_name: String,
        /// What was missing, source by source.
        what: String,
    },
    /// An option that cannot be used (a plate threshold that is not a positive force).
    #[error("{source_name}: {what}")]
    BadOption {
        /// The trial.
        source_name: String,
        /// The option and its value.
        what: String,
    },
    /// Events, but no complete cycle.
    #[error("{source_name}: the gait events make no gait cycle: {what}")]
    NoCycles {
        /// The trial.
        source_name: String,
        /// The events and what a cycle needs.
        what: String,
    },
}

/// The heel and toe trajectories of a foot: declared, or the most posterior and anterior of
/// its markers along the walking direction. `Err`: why there are none.
fn heel_and_toe<'a>(
    foot: &'a FootInput,
    pelvis: &[Option<Vector3<f64>>],
    prog: Option<&Progression>,
) -> Result<(&'a Trajectory, &'a Trajectory), String> {
    let side = side_name(foot.side);
    if let (Some(h), Some(t)) = (&foot.heel, &foot.toe) {
        return Ok((h, t));
    }
    let seg = foot.segment.as_deref().unwrap_or("foot");
    if foot.markers.len() < 2 {
        return Err(format!(
            "the {side} foot ({seg}) declares no heel and toe markers (heel = \"...\", toe = \"...\" on the foot segment) and has fewer than two markers to stand in for them"
        ));
    }
    let Some(prog) = prog else {
        return Err(format!(
            "the {side} foot ({seg}) declares no heel and toe markers, and without a walking direction none of its markers can stand in"
        ));
    };
    let along = |m: &Trajectory| -> Option<f64> {
        let (mut s, mut k) = (0.0, 0usize);
        for ((p, q), d) in m.positions.iter().zip(pelvis).zip(&prog.forward) {
            if let (Some(p), Some(q), Some(d)) = (p, q, d) {
                s += (p - q).dot(d);
                k += 1;
            }
        }
        (k > 0).then(|| s / k as f64)
    };
    let mut scored: Vec<(f64, &Trajectory)> = foot
        .markers
        .iter()
        .filter_map(|m| along(m).map(|a| (a, m)))
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (Some(first), Some(last)) = (scored.first(), scored.last()) else {
        return Err(format!(
            "the {side} foot's markers ({seg}) are never seen with the pelvis"
        ));
    };
    if scored.len() < 2 {
        return Err(format!(
            "the {side} foot ({seg}) declares no heel and toe markers and only one of its markers is seen"
        ));
    }
    Ok((
        foot.heel.as_ref().unwrap_or(first.1),
        foot.toe.as_ref().unwrap_or(last.1),
    ))
}

/// The events of every foot from the kinematics; `Err`: why none (per foot).
fn kinematic_events(
    input: &GaitInput,
    prog: Result<&Progression, &String>,
    rate: f64,
    opts: &ZeniOptions,
    notes: &mut Vec<String>,
) -> Result<Vec<GaitEvent>, String> {
    let prog = prog.map_err(|e| format!("no walking direction: {e}"))?;
    let mut out = Vec::new();
    let mut why = input.missing_feet.clone();
    if input.feet.is_empty() && why.is_empty() {
        why.push(format!("model {} has no foot segment (a segment below a joint with kind = \"ankle\") and declares no heel marker (heel = \"...\" on a foot segment)", input.model));
    }
    for foot in &input.feet {
        match heel_and_toe(foot, &input.pelvis, Some(prog)) {
            Ok((heel, toe)) => {
                if foot.heel.is_none() || foot.toe.is_none() {
                    notes.push(format!(
                        "the {} foot declares no {}: {} and {} stand in for heel and toe (the most posterior and anterior of its markers)",
                        side_name(foot.side),
                        match (&foot.heel, &foot.toe) {
                            (None, None) => "heel and toe markers",
                            (None, _) => "heel marker",
                            _ => "toe marker",
                        },
                        heel.name,
                        toe.name
                    ));
                }
                let signal = |m: &Trajectory| -> Vec<Option<f64>> {
                    m.positions
                        .iter()
                        .zip(&input.pelvis)
                        .zip(&prog.forward)
                        .map(|((p, q), d)| Some((p.as_ref()? - q.as_ref()?).dot(d.as_ref()?)))
                        .collect()
                };
                let ev = kinematic::zeni_events(foot.side, &signal(heel), &signal(toe), rate, opts);
                if ev.is_empty() {
                    why.push(format!(
                        "the {} heel ({}) and toe ({}) show no foot strike or foot off (no extremum standing out by {:.0} mm from the pelvis along the walking direction)",
                        side_name(foot.side),
                        heel.name,
                        toe.name,
                        opts.min_prominence_m * 1e3
                    ));
                }
                out.extend(ev);
            }
            Err(e) => why.push(e),
        }
    }
    if out.is_empty() {
        return Err(why.join("; "));
    }
    for w in why {
        notes.push(format!("kinematic events: {w}"));
    }
    Ok(out)
}

/// Plate events with the feet of `input` as outlines.
fn plate_events(
    trial: &Trial,
    input: &GaitInput,
    opts: &CycleOptions,
) -> (Vec<GaitEvent>, Vec<PlateContact>, Vec<String>) {
    let outlines: Vec<plates::FootOutline<'_>> = input
        .feet
        .iter()
        .map(|f| plates::FootOutline {
            side: f.side,
            markers: f
                .markers
                .iter()
                .chain(f.heel.iter())
                .chain(f.toe.iter())
                .map(|m| m.positions.as_slice())
                .collect(),
        })
        .collect();
    plates::plate_events(trial, &outlines, opts.threshold_n, &opts.ignore_plates)
}

/// Kinematic events of the same side and kind within this (s) of a plate event are replaced by
/// it.
const MERGE_WITH_PLATE_S: f64 = 0.2;

/// A cycle more than this many times the median stride time of the trial has an event missing.
const MAX_STRIDE_RATIO: f64 = 1.6;

/// The gait cycles of `trial` (see the module documentation).
pub fn gait_cycles(
    trial: &Trial,
    input: &GaitInput,
    opts: &CycleOptions,
) -> Result<GaitCycles, CycleError> {
    match cycles_from(trial, input, opts, true) {
        // Auto: the file's events make no cycle; detect them instead, and say why.
        Err(CycleError::NoCycles { what, .. })
            if opts.events == EventChoice::Auto
                && !events::file_events(trial).events.is_empty() =>
        {
            let mut c = cycles_from(trial, input, opts, false)?;
            c.notes.insert(
                0,
                format!("the file's gait events make no gait cycle ({what}): the events were detected instead"),
            );
            Ok(c)
        }
        r => r,
    }
}

/// [`gait_cycles`]; `use_file`: with [`EventChoice::Auto`], take the file's events when it
/// holds any (else detect them even then).
fn cycles_from(
    trial: &Trial,
    input: &GaitInput,
    opts: &CycleOptions,
    use_file: bool,
) -> Result<GaitCycles, CycleError> {
    let source = trial.source_name();
    if !(opts.threshold_n.is_finite() && opts.threshold_n > 0.0) {
        return Err(CycleError::BadOption {
            source_name: source,
            what: format!(
                "the plates' event threshold {} N is not a positive force (20 N is usual)",
                opts.threshold_n
            ),
        });
    }
    let rate = trial.point_rate_hz;
    let first_frame = trial.first_frame;
    let mut notes: Vec<String> = Vec::new();
    let no_events = |what: String| CycleError::NoEvents {
        source_name: source.clone(),
        what,
    };
    if opts.events == EventChoice::None {
        return Err(no_events("gait cycles are turned off".into()));
    }
    let file = events::file_events(trial);
    let heels: Vec<&[Option<Vector3<f64>>]> = input
        .feet
        .iter()
        .filter_map(|f| f.heel.as_ref().or(f.toe.as_ref()).or(f.markers.first()))
        .map(|t| t.positions.as_slice())
        .collect();
    let prog = direction::progression(
        &input.pelvis,
        &heels,
        input.pelvis_anterior.as_deref(),
        rate,
    );
    if let Ok(p) = &prog {
        notes.extend(p.notes.iter().cloned());
    }
    let describe_file = |f: &events::FileEvents| -> String {
        let mut s = if trial.events.is_empty() {
            "the file holds no events".to_string()
        } else if f.events.is_empty() && f.outside.is_empty() {
            format!(
                "the file's {} events are no foot strikes or foot offs of a known side ({})",
                trial.events.len(),
                f.ignored.join(", ")
            )
        } else {
            String::new()
        };
        if !f.outside.is_empty() {
            if !s.is_empty() {
                s.push_str("; ");
            }
            s.push_str(&format!(
                "the file's gait events are outside the trial: {}",
                f.outside
                    .iter()
                    .map(
                        |r| format!("{} {}", side_name(r.event.side), r.event.kind.words())
                            + " "
                            + &r.reason
                    )
                    .collect::<Vec<_>>()
                    .join("; ")
            ));
        }
        s
    };
    let describe_plates = |contacts: &[PlateContact], pnotes: &[String]| -> String {
        if trial.force_platforms.is_empty() {
            return "the trial has no force platforms".into();
        }
        let mut parts: Vec<String> = pnotes.to_vec();
        if contacts.is_empty() && pnotes.is_empty() {
            parts.push(format!(
                "no force platform is loaded above {} N for {:.1} s or more",
                opts.threshold_n,
                plates::MIN_CONTACT_S
            ));
        }
        for c in contacts.iter().filter(|c| c.side.is_none()) {
            parts.push(format!("plate {}: {}", c.plate, c.decision));
        }
        parts.join("; ")
    };
    let mut contacts = Vec::new();
    let mut rejected: Vec<RejectedEvent> = file.outside.clone();
    let found: Vec<GaitEvent> = match opts.events {
        EventChoice::None => unreachable!(),
        EventChoice::File => {
            if file.events.is_empty() {
                return Err(no_events(format!(
                    "{} (detect them from the plates or the kinematics instead)",
                    describe_file(&file)
                )));
            }
            file.events.clone()
        }
        EventChoice::Plates => {
            let (ev, c, pn) = plate_events(trial, input, opts);
            if ev.is_empty() {
                return Err(no_events(describe_plates(&c, &pn)));
            }
            notes.extend(pn);
            contacts = c;
            ev
        }
        EventChoice::Kinematics => {
            kinematic_events(input, prog.as_ref(), rate, &opts.zeni, &mut notes)
                .map_err(|e| no_events(format!("from the kinematics: {e}")))?
        }
        EventChoice::Auto => {
            if use_file && !file.events.is_empty() {
                file.events.clone()
            } else {
                let (pev, c, pn) = if trial.force_platforms.is_empty() {
                    (Vec::new(), Vec::new(), Vec::new())
                } else {
                    plate_events(trial, input, opts)
                };
                let plate_why = describe_plates(&c, &pn);
                contacts = c;
                let kin = kinematic_events(input, prog.as_ref(), rate, &opts.zeni, &mut notes);
                match (pev.is_empty(), kin) {
                    (true, Err(k)) => {
                        let f = describe_file(&file);
                        return Err(no_events(format!(
                            "{f}; {plate_why}; and from the kinematics: {k}"
                        )));
                    }
                    (true, Ok(k)) => {
                        if !trial.force_platforms.is_empty() {
                            notes.push(format!(
                                "no plate events ({plate_why}): kinematic events only"
                            ));
                        }
                        k
                    }
                    (false, Err(k)) => {
                        notes.extend(pn);
                        notes.push(format!("plate events only (from the kinematics: {k})"));
                        pev
                    }
                    (false, Ok(k)) => {
                        notes.extend(pn);
                        let mut all = pev.clone();
                        for e in k {
                            let replaced = pev.iter().any(|p| {
                                p.side == e.side
                                    && p.kind == e.kind
                                    && (p.time_s - e.time_s).abs() <= MERGE_WITH_PLATE_S
                            });
                            if !replaced {
                                all.push(e);
                            }
                        }
                        all.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
                        all
                    }
                }
            }
        }
    };
    if !file.ignored.is_empty() && file.events.iter().any(|_| true) {
        notes.push(format!(
            "file events that are not gait events, ignored: {}",
            file.ignored.join(", ")
        ));
    }
    let checked = events::validate(&found, rate, first_frame);
    rejected.extend(checked.rejected.iter().cloned());
    rejected.sort_by(|a, b| a.event.time_s.total_cmp(&b.event.time_s));

    // Candidate cycles: consecutive strikes of a side with exactly one foot off between, all
    // three used.
    let mut candidates: Vec<(Side, usize, usize, Option<usize>)> = Vec::new();
    for side in [Side::Right, Side::Left] {
        let list = &checked.sides[side_index(side)];
        let strikes: Vec<usize> = (0..list.len())
            .filter(|&i| list[i].0.kind == EventKind::FootStrike)
            .collect();
        for w in strikes.windows(2) {
            let (a, b) = (w[0], w[1]);
            let offs: Vec<usize> = (a + 1..b).collect();
            let all_used = list[a].1 && list[b].1 && offs.iter().all(|&i| list[i].1);
            if all_used && offs.len() == 1 {
                candidates.push((side, a, b, offs.first().copied()));
            }
        }
    }
    let mut strides: Vec<f64> = candidates
        .iter()
        .map(|&(s, a, b, _)| {
            let l = &checked.sides[side_index(s)];
            l[b].0.time_s - l[a].0.time_s
        })
        .collect();
    strides.sort_by(f64::total_cmp);
    let median = strides.get(strides.len() / 2).copied();
    let used_events: Vec<GaitEvent> = checked
        .sides
        .iter()
        .flat_map(|l| l.iter().filter(|(_, u)| *u).map(|(e, _)| e.clone()))
        .collect();
    let mut sides: [Vec<Cycle>; 2] = [Vec::new(), Vec::new()];
    let variables: Vec<Variable> = input.series.iter().map(|s| s.variable.clone()).collect();
    for (side, a, b, off) in candidates {
        let list = &checked.sides[side_index(side)];
        let (start, end) = (&list[a].0, &list[b].0);
        let stride = end.time_s - start.time_s;
        let other = match side {
            Side::Right => Side::Left,
            Side::Left => Side::Right,
        };
        let other_events: Vec<&GaitEvent> = used_events
            .iter()
            .filter(|e| e.side == other && e.time_s > start.time_s && e.time_s < end.time_s)
            .collect();
        let other_strikes = other_events
            .iter()
            .filter(|e| e.kind == EventKind::FootStrike)
            .count();
        if other_strikes >= 2 || median.is_some_and(|m| stride > MAX_STRIDE_RATIO * m) {
            notes.push(format!(
                "no {} cycle from frame {} to {}: it spans more than one stride ({:.3} s{}), an event is missing",
                side_name(side),
                start.frame + first_frame as i64,
                end.frame + first_frame as i64,
                stride,
                if other_strikes >= 2 {
                    format!(", {other_strikes} {} foot strikes within it", side_name(other))
                } else {
                    format!(" against a median stride of {:.3} s", median.unwrap_or(0.0))
                }
            ));
            continue;
        }
        let other_off = other_events
            .iter()
            .find(|e| e.kind == EventKind::FootOff)
            .map(|e| e.time_s);
        let other_strike = other_events
            .iter()
            .find(|e| e.kind == EventKind::FootStrike && other_off.is_some_and(|o| e.time_s > o))
            .map(|e| e.time_s);
        let foot_off = off.map(|i| list[i].0.clone());
        let times = spatiotemporal::CycleTimes {
            start: start.time_s,
            end: end.time_s,
            foot_off: foot_off.as_ref().map(|e| e.time_s),
            other_off,
            other_strike,
        };
        let heel_of = |s: Side| -> Option<&[Option<Vector3<f64>>]> {
            let f = input.feet.iter().find(|f| f.side == s)?;
            heel_and_toe(f, &input.pelvis, prog.as_ref().ok())
                .ok()
                .map(|(h, _)| h.positions.as_slice())
        };
        let params = match &prog {
            Ok(p) => spatiotemporal::parameters(&times, heel_of(side), heel_of(other), p, rate),
            Err(_) => {
                let dummy = Progression {
                    up: Vector3::z(),
                    up_axis: "+z".into(),
                    forward: Vec::new(),
                    method: DirectionMethod::PelvisAnterior { travel_m: 0.0 },
                    progresses: false,
                    notes: Vec::new(),
                };
                spatiotemporal::parameters(&times, None, None, &dummy, rate)
            }
        };
        let curves = input
            .series
            .iter()
            .map(|s| {
                if s.variable.side.is_some_and(|vs| vs != side) {
                    return None;
                }
                resample::time_normalise(
                    &s.values,
                    rate,
                    start.time_s,
                    end.time_s,
                    s.variable.unit == Unit::Radian,
                )
            })
            .collect();
        sides[side_index(side)].push(Cycle {
            side,
            start: start.clone(),
            end: end.clone(),
            foot_off,
            params,
            curves,
        });
    }
    if sides.iter().all(|s| s.is_empty()) {
        let list: Vec<String> = used_events
            .iter()
            .map(|e| e.describe(first_frame))
            .collect();
        let what = if used_events.is_empty() {
            "no event is left to use".to_string()
        } else if used_events.len() == 1 {
            format!("only one gait event ({})", list[0])
        } else {
            format!("{} gait events ({})", list.len(), list.join(", "))
        };
        let rej = if rejected.is_empty() {
            String::new()
        } else {
            format!(
                "; not used: {}",
                rejected
                    .iter()
                    .map(|r| format!("{}: {}", r.event.describe(first_frame), r.reason))
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        };
        return Err(CycleError::NoCycles {
            source_name: source,
            what: format!(
                "{what}{rej}; a cycle needs two foot strikes of one foot with its foot off between them"
            ),
        });
    }
    let [right, left] = sides;
    let sides = [
        side_stats(Side::Right, right, &variables),
        side_stats(Side::Left, left, &variables),
    ];
    Ok(GaitCycles {
        choice: opts.events,
        events: {
            let mut e = used_events;
            e.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
            e
        },
        rejected,
        contacts,
        variables,
        sides,
        progression: prog.ok(),
        notes,
        rate_hz: rate,
        first_frame,
    })
}

/// Means and SDs of one side's cycles; angles are first shifted by whole turns so that every
/// cycle starts within π of the first one.
fn side_stats(side: Side, mut cycles: Vec<Cycle>, variables: &[Variable]) -> SideCycles {
    let radian: Vec<bool> = variables.iter().map(|v| v.unit == Unit::Radian).collect();
    let params: Vec<SpatioTemporal> = cycles.iter().map(|c| c.params).collect();
    let params: Vec<&SpatioTemporal> = params.iter().collect();
    let mut curves: Vec<&mut Vec<Option<Vec<f64>>>> =
        cycles.iter_mut().map(|c| &mut c.curves).collect();
    let stats = resample::side_stats(&mut curves, &params, &radian);
    SideCycles {
        side,
        cycles,
        mean: stats.mean,
        sd: stats.sd,
        params_mean: stats.params_mean,
        params_sd: stats.params_sd,
    }
}
