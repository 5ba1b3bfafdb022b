//! Events from the force platforms: a foot strikes a plate when the plate's vertical force
//! rises through the threshold (20 N by default), and leaves it when the force falls back
//! below.
//!
//! The vertical force is read at the analog rate (the platform decoded as
//! [`crate::dynamics::plates`] does, zero baseline subtracted, not low-passed: a filter would
//! move the crossing earlier), and each crossing is placed between its two analog samples by
//! linear interpolation, so an event's time has the analog rate's resolution. A contact is a run
//! of loaded samples (runs less than 10 ms apart are one run); runs shorter than 0.1 s are
//! knocks, not steps. A contact loaded at the trial's first sample has no strike in the trial,
//! one loaded at its last no foot off.
//!
//! Which foot: in every frame of the contact, the distance on the plate's surface from the
//! centre of pressure to each foot's outline (the convex hull of its markers projected on the
//! surface, 0 inside: [`crate::dynamics::assign::distance_to_hull`]); the contact is the foot's
//! whose median distance is smallest, if at most 0.1 m and the other foot's is not (both feet
//! on one plate: neither strike can be told from the other's off, and the contact gives no
//! event). A centre of pressure that lies more than 5 cm off the plate's surface (a file whose
//! moments are in other units than it states puts it metres away) is not trusted: the contact
//! is then the foot's whose markers are over the plate (within 2 cm of its outline) in at least
//! 80 % of the contact's frames while the other foot's are in less than half; else no event.

use nalgebra::Vector3;

use super::events::{side_name, EventKind, EventSource, GaitEvent};
use crate::dynamics::assign::distance_to_hull;
use crate::dynamics::plates::{plate_loads, plate_samples, PlateOptions};
use linkfit_data::model::Side;
use linkfit_data::trial::Trial;

/// Runs of loaded samples closer than this (s) are one contact.
pub const MERGE_S: f64 = 0.01;
/// Contacts shorter than this (s) are not steps.
pub const MIN_CONTACT_S: f64 = 0.1;
/// Largest median distance (m) from the centre of pressure to a foot's outline.
pub const MAX_COP_DISTANCE_M: f64 = 0.1;
/// A centre of pressure more than this (m, median over the contact) outside the plate's surface
/// is not trusted: the foot over the plate decides instead.
pub const MAX_COP_OFF_PLATE_M: f64 = 0.05;
/// A foot is over the plate when one of its markers lies within this (m) of the plate's
/// outline, on the surface.
pub const OVER_PLATE_MARGIN_M: f64 = 0.02;

/// One foot's outline: per marker, its trajectory (m, lab).
pub struct FootOutline<'a> {
    /// The side.
    pub side: Side,
    /// Marker trajectories, per frame.
    pub markers: Vec<&'a [Option<Vector3<f64>>]>,
}

/// A contact of a plate and what became of it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlateContact {
    /// The platform, 1-based.
    pub plate: usize,
    /// Strike time (s from the trial's first frame), if inside the trial.
    pub strike_s: Option<f64>,
    /// Foot-off time (s), if inside the trial.
    pub off_s: Option<f64>,
    /// The foot, when decided.
    pub side: Option<Side>,
    /// How it was decided, or why no event came of it.
    pub decision: String,
}

/// The plate events of `trial` (all plates but those in `ignore`, 0-based) and every contact.
/// A plate that cannot be decoded gives a note, not an error.
pub fn plate_events(
    trial: &Trial,
    feet: &[FootOutline<'_>],
    threshold_n: f64,
    ignore: &[usize],
) -> (Vec<GaitEvent>, Vec<PlateContact>, Vec<String>) {
    let mut events = Vec::new();
    let mut contacts = Vec::new();
    let mut notes = Vec::new();
    let rate = trial.point_rate_hz;
    let n_frames = trial.n_frames();
    for plate in 0..trial.force_platforms.len() {
        if ignore.contains(&plate) {
            continue;
        }
        let samples = match plate_samples(trial, plate, true, threshold_n) {
            Ok(s) => s,
            Err(e) => {
                notes.push(format!("no events from force platform {}: {e}", plate + 1));
                continue;
            }
        };
        let Some(analog_rate) = trial.analog.as_ref().map(|a| a.rate_hz) else {
            continue;
        };
        let up = samples.geometry.normal_up();
        let v: Vec<f64> = samples.force.iter().map(|f| f.dot(&up)).collect();
        let n = v.len();
        // Runs of loaded samples, merged across short drops.
        let merge = (MERGE_S * analog_rate).ceil() as usize;
        let mut runs: Vec<(usize, usize)> = Vec::new();
        let mut i = 0;
        while i < n {
            if v[i] < threshold_n {
                i += 1;
                continue;
            }
            let s = i;
            while i < n && v[i] >= threshold_n {
                i += 1;
            }
            match runs.last_mut() {
                Some(last) if s - last.1 <= merge => last.1 = i - 1,
                _ => runs.push((s, i - 1)),
            }
        }
        let loads = match plate_loads(
            trial,
            plate,
            &PlateOptions {
                threshold_n,
                baseline: true,
                lowpass: None,
            },
        ) {
            Ok(l) => l,
            Err(e) => {
                notes.push(format!("no events from force platform {}: {e}", plate + 1));
                continue;
            }
        };
        let g = loads.geometry;
        let axes_t = g.axes.transpose();
        let on_plate = |p: &Vector3<f64>| {
            let d = axes_t * (p - g.centre);
            [d.x, d.y]
        };
        for (s, e) in runs {
            if ((e - s + 1) as f64) < MIN_CONTACT_S * analog_rate {
                continue;
            }
            let strike_s = (s > 0).then(|| {
                let (a, b) = (v[s - 1], v[s]);
                (s as f64 - 1.0 + ((threshold_n - a) / (b - a)).clamp(0.0, 1.0)) / analog_rate
            });
            let off_s = (e + 1 < n).then(|| {
                let (a, b) = (v[e], v[e + 1]);
                (e as f64 + ((a - threshold_n) / (a - b)).clamp(0.0, 1.0)) / analog_rate
            });
            // Frames of the contact: the analog samples' frames (sample t·apf is frame t).
            let apf = (analog_rate / rate).round().max(1.0);
            let f0 = ((s as f64 / apf).ceil() as usize).min(n_frames.saturating_sub(1));
            let f1 = ((e as f64 / apf).floor() as usize).min(n_frames.saturating_sub(1));
            let mut dist: Vec<(Side, f64)> = Vec::new();
            for foot in feet {
                let mut d: Vec<f64> = Vec::new();
                for t in f0..=f1.max(f0) {
                    let Some(cop) = loads.cop.get(t).copied().flatten() else {
                        continue;
                    };
                    let pts: Vec<[f64; 2]> = foot
                        .markers
                        .iter()
                        .filter_map(|m| m.get(t).copied().flatten())
                        .map(|p| on_plate(&p))
                        .collect();
                    if pts.len() >= 2 {
                        d.push(distance_to_hull(on_plate(&cop), &pts));
                    }
                }
                if !d.is_empty() {
                    d.sort_by(f64::total_cmp);
                    dist.push((foot.side, d[d.len() / 2]));
                }
            }
            dist.sort_by(|a, b| a.1.total_cmp(&b.1));
            let mut c = PlateContact {
                plate: plate + 1,
                strike_s,
                off_s,
                side: None,
                decision: String::new(),
            };
            // A centre of pressure off the plate's surface cannot be trusted (moments in other
            // units than the file states, a wrong origin): the foot is the one over the plate.
            let [hx, hy] = g.half_size;
            let off_rect = |q: [f64; 2]| {
                let dx = (q[0].abs() - hx).max(0.0);
                let dy = (q[1].abs() - hy).max(0.0);
                (dx * dx + dy * dy).sqrt()
            };
            let mut cop_off: Vec<f64> = (f0..=f1.max(f0))
                .filter_map(|t| loads.cop.get(t).copied().flatten())
                .map(|p| off_rect(on_plate(&p)))
                .collect();
            cop_off.sort_by(f64::total_cmp);
            let cop_off = cop_off.get(cop_off.len() / 2).copied();
            if cop_off.is_some_and(|d| d > MAX_COP_OFF_PLATE_M) {
                let over: Vec<(Side, f64)> = feet
                    .iter()
                    .filter_map(|foot| {
                        let (mut seen, mut on) = (0usize, 0usize);
                        for t in f0..=f1.max(f0) {
                            let pts: Vec<[f64; 2]> = foot
                                .markers
                                .iter()
                                .filter_map(|m| m.get(t).copied().flatten())
                                .map(|p| on_plate(&p))
                                .collect();
                            if pts.is_empty() {
                                continue;
                            }
                            seen += 1;
                            if pts.iter().any(|q| off_rect(*q) <= OVER_PLATE_MARGIN_M) {
                                on += 1;
                            }
                        }
                        (seen > 0).then(|| (foot.side, on as f64 / seen as f64))
                    })
                    .collect();
                let on: Vec<&(Side, f64)> = over.iter().filter(|(_, f)| *f >= 0.8).collect();
                let partly = over.iter().filter(|(_, f)| *f >= 0.5).count();
                let off_mm = cop_off.unwrap_or(0.0) * 1e3;
                match on.as_slice() {
                    [(side, f)] if partly == 1 => {
                        c.side = Some(*side);
                        c.decision = format!(
                            "{} foot: the centre of pressure lies a median {off_mm:.0} mm off the plate (its moments may be in other units than the file states), and the {} foot's markers are over the plate in {:.0} % of the contact's frames, the other's in less than half",
                            side_name(*side),
                            side_name(*side),
                            f * 100.0
                        );
                    }
                    _ => {
                        c.decision = format!(
                            "the centre of pressure lies a median {off_mm:.0} mm off the plate, and no one foot is over the plate throughout the contact ({}): which foot is unknown",
                            over.iter()
                                .map(|(s, f)| format!("{} {:.0} % of the frames", side_name(*s), f * 100.0))
                                .collect::<Vec<_>>()
                                .join(", ")
                        );
                    }
                }
                dist.clear();
            }
            match dist.as_slice() {
                [] if c.side.is_some() || !c.decision.is_empty() => {}
                [] => {
                    c.decision =
                        "no foot's markers are seen during the contact: which foot is unknown"
                            .into()
                }
                [(side, d), rest @ ..] if *d <= MAX_COP_DISTANCE_M => {
                    if let Some((other, od)) = rest.first().filter(|(_, od)| *od <= MAX_COP_DISTANCE_M) {
                        c.decision = format!(
                            "touched by both feet (the centre of pressure a median {:.0} mm from the {} foot's outline and {:.0} mm from the {}'s): no event",
                            d * 1e3,
                            side_name(*side),
                            od * 1e3,
                            side_name(*other)
                        );
                    } else {
                        c.side = Some(*side);
                        c.decision = format!(
                            "{} foot: the centre of pressure a median {:.0} mm from its outline{}",
                            side_name(*side),
                            d * 1e3,
                            rest.first()
                                .map(|(o, od)| format!(", {:.0} mm from the {} foot's", od * 1e3, side_name(*o)))
                                .unwrap_or_default()
                        );
                    }
                }
                [(side, d), ..] => {
                    c.decision = format!(
                        "no foot over it: the closest, the {} foot, is a median {:.0} mm from the centre of pressure",
                        side_name(*side),
                        d * 1e3
                    )
                }
            }
            if let Some(side) = c.side {
                let label = |what: &str| {
                    format!("plate {}: vertical force {what} {threshold_n} N", plate + 1)
                };
                if let Some(t) = strike_s {
                    events.push(GaitEvent::at(
                        side,
                        EventKind::FootStrike,
                        t,
                        rate,
                        EventSource::Plate(plate + 1),
                        label("rises through"),
                    ));
                }
                if let Some(t) = off_s {
                    events.push(GaitEvent::at(
                        side,
                        EventKind::FootOff,
                        t,
                        rate,
                        EventSource::Plate(plate + 1),
                        label("falls below"),
                    ));
                }
            }
            contacts.push(c);
        }
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    (events, contacts, notes)
}
