//! Gait events: foot strikes and foot offs of each side, where they come from, and the check
//! that they follow the order of a gait cycle.
//!
//! An event is at a time (seconds from the trial's first frame, as `angles.csv` counts them,
//! to a fraction of a frame when its source measures one) and at the nearest frame. Its
//! [`EventSource`] says what found it: the file (the C3D `EVENT` group or header events), a
//! force platform, or the kinematics.
//!
//! # Events in files
//! Vicon writes `Foot Strike` / `Foot Off` with the context `Left` / `Right`; Qualisys `LHS`,
//! `RHS`, `LTO`, `RTO` without a context; others `Left Foot Strike`, `Heel Strike`, `Toe Off`,
//! `RFS`, `LFO`, `IC` (initial contact). [`parse_label`] reads all of them: the side from the
//! context when it names one, else from the label; the kind from the label. Other events
//! (`General` marks, `Left-FP`…) are not gait events and are listed as ignored. A C3D event's
//! time is on the recording's clock, where frame `f` of the file is at `(f − 1) / rate`; it is
//! turned into the trial's time by subtracting `(first_frame − 1) / rate`. An event more than
//! half a frame before the first frame or after the last is outside the trial: reported, not
//! used.
//!
//! # Order
//! Per side, foot strikes and foot offs alternate. [`validate`] sorts each side's events,
//! drops exact duplicates (same side and kind within half a frame), and rejects both events of
//! every pair of the same kind that has no event of the other kind between them (two foot
//! strikes without a foot off: one of them is wrong, and nothing says which). Rejected events
//! are reported with the reason, never used.

use linkfit_data::model::Side;
use linkfit_data::trial::Trial;

/// What happened: the foot touched the ground, or left it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// Initial contact (heel strike, foot strike).
    FootStrike,
    /// Toe off (foot off).
    FootOff,
}

impl EventKind {
    /// `foot_strike` or `foot_off`.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::FootStrike => "foot_strike",
            EventKind::FootOff => "foot_off",
        }
    }

    /// `foot strike` or `foot off`, for messages.
    pub fn words(self) -> &'static str {
        match self {
            EventKind::FootStrike => "foot strike",
            EventKind::FootOff => "foot off",
        }
    }
}

/// What found an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventSource {
    /// The trial's file (C3D `EVENT` group or header events).
    File,
    /// A force platform (1-based, as the C3D numbers them): its vertical force crossing the
    /// threshold.
    Plate(usize),
    /// The kinematics: heel and toe relative to the pelvis (Zeni et al. 2008).
    Kinematics,
}

impl EventSource {
    /// `file`, `plate N` or `kinematics`.
    pub fn name(self) -> String {
        match self {
            EventSource::File => "file".into(),
            EventSource::Plate(p) => format!("plate {p}"),
            EventSource::Kinematics => "kinematics".into(),
        }
    }
}

/// One gait event.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitEvent {
    /// The foot.
    pub side: Side,
    /// Strike or off.
    pub kind: EventKind,
    /// Seconds from the trial's first frame (frame 0 at 0 s); a fraction of a frame when the
    /// source resolves one.
    pub time_s: f64,
    /// The nearest frame: a 0-based index of the trial (outside `0..n_frames` only for events
    /// reported as outside the trial).
    pub frame: i64,
    /// What found it.
    pub source: EventSource,
    /// The file's label and context (`Foot Strike (Left)`), or what the detector saw.
    pub label: String,
}

impl GaitEvent {
    /// An event at `time_s` (s from the trial's first frame) of a trial sampled at `rate_hz`.
    pub fn at(
        side: Side,
        kind: EventKind,
        time_s: f64,
        rate_hz: f64,
        source: EventSource,
        label: String,
    ) -> GaitEvent {
        GaitEvent {
            side,
            kind,
            time_s,
            frame: (time_s * rate_hz).round() as i64,
            source,
            label,
        }
    }

    /// `left foot strike at frame 719 (file)`, with the frame in the file's numbering.
    pub fn describe(&self, first_frame: u32) -> String {
        format!(
            "{} {} at frame {} ({})",
            side_name(self.side),
            self.kind.words(),
            self.frame + first_frame as i64,
            self.source.name()
        )
    }
}

/// An event that is not used, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct RejectedEvent {
    /// The event.
    pub event: GaitEvent,
    /// Why it is not used.
    pub reason: String,
}

/// `left` or `right`.
pub fn side_name(side: Side) -> &'static str {
    match side {
        Side::Left => "left",
        Side::Right => "right",
    }
}

/// The side and kind of a file's event, from its label and context (see the module
/// documentation); `None` for an event that is not a foot strike or foot off of a known side.
pub fn parse_label(label: &str, context: &str) -> Option<(Side, EventKind)> {
    let norm = |s: &str| -> Vec<String> {
        let mut words = Vec::new();
        let mut cur = String::new();
        let mut prev_lower = false;
        for c in s.trim().trim_matches('\0').chars() {
            if c.is_alphanumeric() {
                // Split camel case (LeftFootStrike).
                if c.is_uppercase() && prev_lower && !cur.is_empty() {
                    words.push(std::mem::take(&mut cur));
                }
                prev_lower = c.is_lowercase();
                cur.extend(c.to_lowercase());
            } else {
                prev_lower = false;
                if !cur.is_empty() {
                    words.push(std::mem::take(&mut cur));
                }
            }
        }
        if !cur.is_empty() {
            words.push(cur);
        }
        words
    };
    let side_word = |w: &str| match w {
        "left" | "l" | "lt" => Some(Side::Left),
        "right" | "r" | "rt" => Some(Side::Right),
        _ => None,
    };
    let ctx = norm(context);
    let ctx_side = ctx.first().and_then(|w| side_word(w));
    let words = norm(label);
    let mut side = None;
    let mut kind = None;
    let strike_abbr = ["hs", "fs", "ic", "fc"];
    let off_abbr = ["to", "fo"];
    for (i, w) in words.iter().enumerate() {
        if let Some(s) = side_word(w) {
            side = side.or(Some(s));
            continue;
        }
        match w.as_str() {
            "strike" | "contact" | "heelstrike" | "footstrike" | "initialcontact" => {
                kind = Some(EventKind::FootStrike)
            }
            "off" | "toeoff" | "footoff" => kind = Some(EventKind::FootOff),
            "initial" if words.get(i + 1).is_some_and(|n| n == "contact") => {
                kind = Some(EventKind::FootStrike)
            }
            _ => {
                // LHS, RTO, RFS, LFO, LIC: a side letter and an abbreviation; or the
                // abbreviation alone.
                let (s, rest) = match w.chars().next() {
                    Some('l') if w.len() == 3 => (Some(Side::Left), &w[1..]),
                    Some('r') if w.len() == 3 => (Some(Side::Right), &w[1..]),
                    _ => (None, w.as_str()),
                };
                let k = if strike_abbr.contains(&rest) {
                    Some(EventKind::FootStrike)
                } else if off_abbr.contains(&rest) {
                    Some(EventKind::FootOff)
                } else {
                    None
                };
                if let Some(k) = k {
                    if s.is_some() || rest.len() == w.len() {
                        kind = Some(k);
                        side = side.or(s);
                    }
                }
            }
        }
    }
    Some((ctx_side.or(side)?, kind?))
}

/// A trial's events as its file states them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileEvents {
    /// Gait events inside the trial, in time order.
    pub events: Vec<GaitEvent>,
    /// Gait events outside the trial (not used).
    pub outside: Vec<RejectedEvent>,
    /// Labels of the events that are not gait events (`General: Left-FP at 2.82 s`).
    pub ignored: Vec<String>,
}

/// The gait events of `trial`'s file (see the module documentation).
pub fn file_events(trial: &Trial) -> FileEvents {
    let rate = trial.point_rate_hz;
    let t0 = (trial.first_frame.max(1) - 1) as f64 / rate;
    let n = trial.n_frames() as f64;
    let mut out = FileEvents::default();
    for e in &trial.events {
        let label = if e.context.trim().is_empty() {
            e.label.trim().to_string()
        } else {
            format!("{} ({})", e.label.trim(), e.context.trim())
        };
        let Some((side, kind)) = parse_label(&e.label, &e.context) else {
            out.ignored.push(format!("{label} at {:.3} s", e.time_s));
            continue;
        };
        if !e.time_s.is_finite() {
            out.ignored
                .push(format!("{label} at a time that is not a number"));
            continue;
        }
        let ev = GaitEvent::at(side, kind, e.time_s - t0, rate, EventSource::File, label);
        let f = ev.time_s * rate;
        if f < -0.5 || f > n - 0.5 {
            let first = trial.first_frame as i64;
            out.outside.push(RejectedEvent {
                reason: format!(
                    "at {:.3} s on the file's clock (frame {}), outside the trial (frames {}-{}, {:.3}-{:.3} s)",
                    e.time_s,
                    ev.frame + first,
                    first,
                    first + trial.n_frames() as i64 - 1,
                    t0,
                    t0 + (n - 1.0) / rate
                ),
                event: ev,
            });
        } else {
            out.events.push(ev);
        }
    }
    out.events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    out
}

/// Events checked against the order of a gait cycle.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CheckedEvents {
    /// Per side (`[right, left]`), every event kept after duplicates are dropped, in time
    /// order, with whether it is used.
    pub sides: [Vec<(GaitEvent, bool)>; 2],
    /// The events not used, with the reason.
    pub rejected: Vec<RejectedEvent>,
}

/// Index of a side in `[right, left]` arrays.
pub fn side_index(side: Side) -> usize {
    match side {
        Side::Right => 0,
        Side::Left => 1,
    }
}

/// Checks `events` against the order of a gait cycle (see the module documentation).
/// `first_frame` numbers frames in the messages.
pub fn validate(events: &[GaitEvent], rate_hz: f64, first_frame: u32) -> CheckedEvents {
    let mut out = CheckedEvents::default();
    for side in [Side::Right, Side::Left] {
        let mut list: Vec<GaitEvent> = events.iter().filter(|e| e.side == side).cloned().collect();
        list.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        // Duplicates.
        let mut kept: Vec<GaitEvent> = Vec::with_capacity(list.len());
        for e in list {
            if let Some(d) = kept
                .iter()
                .rev()
                .take_while(|k| (e.time_s - k.time_s) * rate_hz < 0.5)
                .find(|k| k.kind == e.kind)
            {
                out.rejected.push(RejectedEvent {
                    reason: format!("a duplicate of {}", d.describe(first_frame)),
                    event: e,
                });
                continue;
            }
            kept.push(e);
        }
        let mut used = vec![true; kept.len()];
        for i in 1..kept.len() {
            if kept[i].kind == kept[i - 1].kind {
                used[i] = false;
                used[i - 1] = false;
            }
        }
        for (i, e) in kept.iter().enumerate() {
            if used[i] {
                continue;
            }
            let other = [i.checked_sub(1), Some(i + 1)]
                .into_iter()
                .flatten()
                .filter_map(|j| kept.get(j))
                .find(|o| o.kind == e.kind)
                .map(|o| o.describe(first_frame))
                .unwrap_or_default();
            let between = match e.kind {
                EventKind::FootStrike => "foot off",
                EventKind::FootOff => "foot strike",
            };
            out.rejected.push(RejectedEvent {
                reason: format!(
                    "out of the order of a gait cycle: it and {other} are two {}s of the {} side without a {between} between them (one of them is wrong; neither is used)",
                    e.kind.words(),
                    side_name(side)
                ),
                event: e.clone(),
            });
        }
        out.sides[side_index(side)] = kept.into_iter().zip(used).collect();
    }
    out.rejected
        .sort_by(|a, b| a.event.time_s.total_cmp(&b.event.time_s));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_of_the_vendors_are_read() {
        use EventKind::*;
        use Side::*;
        for (label, ctx, want) in [
            ("Foot Strike", "Left", Some((Left, FootStrike))),
            ("Foot Off", "Right", Some((Right, FootOff))),
            ("foot strike", "Right", Some((Right, FootStrike))),
            ("LHS", "", Some((Left, FootStrike))),
            ("RTO", "", Some((Right, FootOff))),
            ("RFS", "", Some((Right, FootStrike))),
            ("LFO", "", Some((Left, FootOff))),
            ("Left Foot Strike", "", Some((Left, FootStrike))),
            ("Right Foot Off", "General", Some((Right, FootOff))),
            ("LeftFootStrike", "", Some((Left, FootStrike))),
            ("Heel Strike", "Left", Some((Left, FootStrike))),
            ("Toe Off", "Right", Some((Right, FootOff))),
            ("Initial Contact", "Left", Some((Left, FootStrike))),
            ("Left-FP", "General", None),
            ("right event", "", None),
            ("Foot Strike", "", None),
            ("Event", "Left", None),
            ("", "", None),
        ] {
            assert_eq!(parse_label(label, ctx), want, "{label:?} {ctx:?}");
        }
    }

    fn ev(side: Side, kind: EventKind, t: f64) -> GaitEvent {
        GaitEvent::at(side, kind, t, 100.0, EventSource::File, String::new())
    }

    #[test]
    fn two_strikes_without_an_off_are_rejected_both() {
        use EventKind::*;
        let e = vec![
            ev(Side::Right, FootStrike, 0.1),
            ev(Side::Right, FootOff, 0.7),
            ev(Side::Right, FootStrike, 1.2),
            ev(Side::Right, FootStrike, 1.5),
            ev(Side::Right, FootOff, 1.9),
            ev(Side::Right, FootStrike, 2.4),
            ev(Side::Right, FootStrike, 2.402),
        ];
        let c = validate(&e, 100.0, 1);
        let used: Vec<bool> = c.sides[0].iter().map(|(_, u)| *u).collect();
        assert_eq!(used, [true, true, false, false, true, true]);
        assert_eq!(c.rejected.len(), 3);
        assert!(
            c.rejected[0].reason.contains("without a foot off"),
            "{:?}",
            c.rejected
        );
        assert!(
            c.rejected[2].reason.contains("duplicate"),
            "{:?}",
            c.rejected
        );
    }
}
