//! Which foot is on which plate.
//!
//! A **contact** is a run of frames in which a ground reaction is loaded (its vertical force at
//! least the threshold). Each is given to one foot — a segment that is the child of an ankle
//! joint (`kind = "ankle"`), or every leaf segment when the model names no ankle — or excluded:
//!
//! - **automatic**: per frame of the contact, the distance on the surface from the centre of
//!   pressure to the foot's outline (the convex hull of its markers projected on the surface,
//!   0 inside); the contact goes to the foot whose median distance is smallest, if that is at
//!   most [`AssignOptions::max_cop_distance_m`]. None close enough: excluded ("no foot over
//!   it"), and no foot's load changes.
//! - **two feet**: when another foot is also down on the plate (a marker over the plate, within
//!   [`AssignOptions::down_m`] of its lowest height over the trial, and moving slower than
//!   [`AssignOptions::still_m_s`]: a foot swinging past is neither) in at least
//!   [`AssignOptions::min_frames`] frames, the plate measured both: excluded, and both feet's
//!   loads are unknown during the contact (their joint moments are missing there).
//! - **partly off**: when a marker of the assigned foot is down (as above) and lies more than
//!   [`AssignOptions::off_plate_m`] outside the plate in at least `min_frames` frames, part of
//!   the foot's load bypassed the plate: excluded, the foot's load unknown during the contact.
//! - **manual** (`--plate N=right`): every contact of plate N goes to that foot, unchecked;
//!   `N=none` ignores the plate.
//!
//! An external force of an OpenSim external-loads file is applied to the body its setup
//! names: a model segment of that name, else the foot of the side the name says (`calcn_r`,
//! `…_r`, `right` → right; `…_l`, `left` → left).

use nalgebra::Vector3;

use super::ground::{GroundReaction, ReactionSource};
use linkfit_data::model::{JointKind, Model, Side};
use linkfit_data::trial::Trial;

/// Options of [`assign_contacts`].
#[derive(Debug, Clone, PartialEq)]
pub struct AssignOptions {
    /// Largest median distance (m) from the centre of pressure to a foot's outline for the
    /// contact to be that foot's. Default 0.1 m.
    pub max_cop_distance_m: f64,
    /// A marker within this height (m) of its lowest over the trial is down (if also still).
    /// Default 0.03 m.
    pub down_m: f64,
    /// A down marker moves slower than this (m/s). Default 0.8 m/s.
    pub still_m_s: f64,
    /// A down marker farther than this (m) outside the plate's edge means the foot is partly
    /// off the plate. Default 0.03 m.
    pub off_plate_m: f64,
    /// Frames a condition must hold to flag a contact. Default 3.
    pub min_frames: usize,
}

impl Default for AssignOptions {
    fn default() -> Self {
        AssignOptions {
            max_cop_distance_m: 0.1,
            down_m: 0.03,
            still_m_s: 0.8,
            off_plate_m: 0.03,
            min_frames: 3,
        }
    }
}

/// How a contact was decided.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "how", rename_all = "snake_case")]
pub enum Decision {
    /// Given to the foot over its centre of pressure.
    Automatic {
        /// Median distance (m) from the centre of pressure to the foot's outline.
        median_distance_m: f64,
        /// The next-closest foot's median distance (m), if any.
        other_distance_m: Option<f64>,
    },
    /// Given by `--plate N=SIDE`.
    Manual,
    /// Applied to the body the external-loads setup names.
    Setup,
    /// Not used; `feet` (segment indices) have unknown loads during the contact.
    Excluded {
        /// Why.
        reason: String,
        /// The feet whose loads are unknown during the contact.
        feet: Vec<usize>,
    },
}

/// One contact and what became of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Index of the ground reaction.
    pub reaction: usize,
    /// First loaded frame (0-based).
    pub first: usize,
    /// Last loaded frame (0-based, inclusive).
    pub last: usize,
    /// The segment that receives the load.
    pub segment: Option<usize>,
    /// How.
    pub decision: Decision,
}

/// The feet of a model: children of ankle joints, or every leaf segment.
pub fn feet(model: &Model) -> Vec<usize> {
    let ankles: Vec<usize> = model
        .joints
        .iter()
        .filter(|j| j.kind == Some(JointKind::Ankle))
        .map(|j| j.child)
        .collect();
    if !ankles.is_empty() {
        return ankles;
    }
    (0..model.segments.len())
        .filter(|&s| model.segments.iter().all(|c| c.parent != Some(s)))
        .collect()
}

/// The foot of `side`: the child of the ankle joint of that side.
pub fn foot_of_side(model: &Model, side: Side) -> Option<usize> {
    model
        .joints
        .iter()
        .find(|j| j.kind == Some(JointKind::Ankle) && j.side == side)
        .map(|j| j.child)
}

/// Resolves a name given for a foot (`right`, `left`, a segment's name, an OpenSim body such
/// as `calcn_r`) to a segment, or `None`.
pub fn resolve_foot(model: &Model, name: &str) -> Option<usize> {
    if let Some(s) = model.segment_index(name) {
        return Some(s);
    }
    let n = name.trim().to_ascii_lowercase();
    let side = if n == "right" || n == "r" || n.ends_with("_r") || n.starts_with("r_") {
        Side::Right
    } else if n == "left" || n == "l" || n.ends_with("_l") || n.starts_with("l_") {
        Side::Left
    } else {
        return None;
    };
    foot_of_side(model, side).or_else(|| {
        // A one-legged model without sides: its only foot is the right one.
        let f = feet(model);
        (side == Side::Right && f.len() == 1).then(|| f[0])
    })
}

/// Marker indices (into the trial) of each segment's markers and landmarks present in it.
fn segment_markers(model: &Model, trial: &Trial, seg: usize) -> Vec<usize> {
    let s = &model.segments[seg];
    s.markers
        .iter()
        .chain(&s.landmarks)
        .filter_map(|m| trial.markers.index_of(m))
        .collect()
}

/// Distance (m) from `p` to the convex hull of `pts` (2-D), 0 inside.
pub fn distance_to_hull(p: [f64; 2], pts: &[[f64; 2]]) -> f64 {
    if pts.is_empty() {
        return f64::INFINITY;
    }
    let hull = convex_hull(pts);
    let seg_dist = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l2 = dx * dx + dy * dy;
        let u = if l2 > 0.0 {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        ((p[0] - a[0] - u * dx).powi(2) + (p[1] - a[1] - u * dy).powi(2)).sqrt()
    };
    if hull.len() == 1 {
        return seg_dist(hull[0], hull[0]);
    }
    if hull.len() >= 3 {
        let inside = (0..hull.len()).all(|i| {
            let a = hull[i];
            let b = hull[(i + 1) % hull.len()];
            (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
        });
        if inside {
            return 0.0;
        }
    }
    (0..hull.len())
        .map(|i| seg_dist(hull[i], hull[(i + 1) % hull.len()]))
        .fold(f64::INFINITY, f64::min)
}

/// Counter-clockwise convex hull (Andrew's monotone chain).
fn convex_hull(pts: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = pts.to_vec();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for &q in &p {
        while h.len() >= 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
            h.pop();
        }
        h.push(q);
    }
    let lower = h.len() + 1;
    for &q in p.iter().rev().skip(1) {
        while h.len() >= lower && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
            h.pop();
        }
        h.push(q);
    }
    h.pop();
    h
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

/// Decides every contact of every ground reaction (see the module documentation). `manual`
/// holds `(reaction index, segment or None for "ignore")` for the plates the user named.
pub fn assign_contacts(
    model: &Model,
    trial: &Trial,
    reactions: &[GroundReaction],
    manual: &[(usize, Option<usize>)],
    opts: &AssignOptions,
) -> Vec<Contact> {
    let feet = feet(model);
    let markers: Vec<Vec<usize>> = (0..model.segments.len())
        .map(|s| segment_markers(model, trial, s))
        .collect();
    let n = trial.n_frames();
    // Each foot marker's lowest height over the trial, along the first reaction's vertical
    // (computed once: it is a pass over the whole trial).
    let up0 = reactions.first().map_or(Vector3::z(), |r| r.up);
    let lowest_along_up: Vec<Vec<f64>> = (0..model.segments.len())
        .map(|s| {
            if !feet.contains(&s) {
                return Vec::new();
            }
            markers[s]
                .iter()
                .map(|&m| {
                    (0..n)
                        .filter_map(|t| trial.markers.get(t, m))
                        .map(|p| p.dot(&up0))
                        .fold(f64::INFINITY, f64::min)
                })
                .collect()
        })
        .collect();
    let mut out = Vec::new();
    for (ri, r) in reactions.iter().enumerate() {
        for (first, last) in r.contacts() {
            let mut contact = Contact {
                reaction: ri,
                first,
                last,
                segment: None,
                decision: Decision::Manual,
            };
            if let Some(&(_, to)) = manual.iter().find(|(i, _)| *i == ri) {
                contact.segment = to;
                if to.is_none() {
                    contact.decision = Decision::Excluded {
                        reason: "ignored (assigned to none)".into(),
                        feet: Vec::new(),
                    };
                }
                out.push(contact);
                continue;
            }
            let geometry = match &r.source {
                ReactionSource::File { body } => {
                    contact.segment =
                        resolve_foot(model, body).or_else(|| resolve_foot(model, &r.name));
                    contact.decision = match contact.segment {
                        Some(_) => Decision::Setup,
                        None => Decision::Excluded {
                            reason: format!(
                                "the setup applies it to {body}, which names no segment of the model and no side"
                            ),
                            feet: Vec::new(),
                        },
                    };
                    out.push(contact);
                    continue;
                }
                ReactionSource::Plate { geometry, .. } => *geometry,
            };
            let axes_t = geometry.axes.transpose();
            let on_plate = |p: &Vector3<f64>| {
                let d = axes_t * (p - geometry.centre);
                [d.x, d.y]
            };
            let height = |p: &Vector3<f64>| (p - geometry.centre).dot(&r.up);
            // Per foot: median distance of the COP to its outline.
            let mut dist: Vec<(usize, f64)> = Vec::new();
            for &f in &feet {
                let mut d = Vec::new();
                for t in first..=last {
                    let Some(cop) = r.cop[t] else { continue };
                    let pts: Vec<[f64; 2]> = markers[f]
                        .iter()
                        .filter_map(|&m| trial.markers.get(t, m))
                        .map(|p| on_plate(&p))
                        .collect();
                    if pts.len() >= 2 {
                        d.push(distance_to_hull(on_plate(&cop), &pts));
                    }
                }
                if let Some(m) = median(d) {
                    dist.push((f, m));
                }
            }
            dist.sort_by(|a, b| a.1.total_cmp(&b.1));
            let Some(&(best, best_d)) = dist.first() else {
                contact.decision = Decision::Excluded {
                    reason: "no foot's markers are present during the contact".into(),
                    feet: Vec::new(),
                };
                out.push(contact);
                continue;
            };
            if best_d > opts.max_cop_distance_m {
                contact.decision = Decision::Excluded {
                    reason: format!(
                        "no foot over it: the closest, {}, is a median {:.0} mm from the centre of pressure",
                        model.segments[best].name,
                        best_d * 1e3
                    ),
                    feet: Vec::new(),
                };
                out.push(contact);
                continue;
            }
            // Down markers of a foot over / off the plate, counted in frames.
            let speed = |m: usize, t: usize| -> Option<f64> {
                let a = trial.markers.get(t.saturating_sub(1), m)?;
                let b = trial.markers.get((t + 1).min(n - 1), m)?;
                let dt = ((t + 1).min(n - 1) - t.saturating_sub(1)) as f64 / trial.point_rate_hz;
                (dt > 0.0).then(|| (b - a).norm() / dt)
            };
            let surface = geometry.centre.dot(&r.up);
            let down_counts = |f: usize| -> (usize, usize) {
                // Heights above this plate's surface.
                let lowest: Vec<f64> = if (r.up - up0).norm() < 1e-9 {
                    lowest_along_up[f].iter().map(|h| h - surface).collect()
                } else {
                    markers[f]
                        .iter()
                        .map(|&m| {
                            (0..n)
                                .filter_map(|t| trial.markers.get(t, m))
                                .map(|p| height(&p))
                                .fold(f64::INFINITY, f64::min)
                        })
                        .collect()
                };
                let (mut over, mut off) = (0, 0);
                for t in first..=last {
                    let (mut o, mut x) = (false, false);
                    for (k, &m) in markers[f].iter().enumerate() {
                        let Some(p) = trial.markers.get(t, m) else {
                            continue;
                        };
                        if height(&p) > lowest[k] + opts.down_m
                            || speed(m, t).is_none_or(|v| v > opts.still_m_s)
                        {
                            continue;
                        }
                        let out_by = geometry.outside_by(&p);
                        if out_by == 0.0 {
                            o = true;
                        } else if out_by > opts.off_plate_m {
                            x = true;
                        }
                    }
                    over += o as usize;
                    off += x as usize;
                }
                (over, off)
            };
            let others: Vec<usize> = feet
                .iter()
                .copied()
                .filter(|&f| f != best && down_counts(f).0 >= opts.min_frames)
                .collect();
            let other_d = dist.get(1).map(|d| d.1);
            if let Some(&o) = others.first() {
                contact.decision = Decision::Excluded {
                    reason: format!(
                        "touched by two feet: {} and {}",
                        model.segments[best].name, model.segments[o].name
                    ),
                    feet: vec![best, o],
                };
            } else if down_counts(best).1 >= opts.min_frames {
                contact.decision = Decision::Excluded {
                    reason: format!(
                        "{} is partly off the plate (a marker down more than {:.0} mm beyond its edge)",
                        model.segments[best].name,
                        opts.off_plate_m * 1e3
                    ),
                    feet: vec![best],
                };
            } else {
                contact.segment = Some(best);
                contact.decision = Decision::Automatic {
                    median_distance_m: best_d,
                    other_distance_m: other_d,
                };
            }
            out.push(contact);
        }
    }
    out
}

/// Runs of frames `(foot, first, last)` in which a foot is on the ground but not on a plate:
/// one of its markers down (within [`AssignOptions::down_m`] of its lowest height over the
/// trial, and slower than [`AssignOptions::still_m_s`]) and none of its down markers over a
/// plate, while no contact is given to it. Its ground reaction is not measured there, so its
/// joint moments would be wrong: inverse dynamics leaves them missing. Only for platforms
/// (an external-loads file holds every contact).
pub fn feet_off_plates(
    model: &Model,
    trial: &Trial,
    reactions: &[GroundReaction],
    contacts: &[Contact],
    opts: &AssignOptions,
) -> Vec<(usize, usize, usize)> {
    let plates: Vec<&super::plates::PlateGeometry> =
        reactions.iter().filter_map(|r| r.geometry()).collect();
    if plates.is_empty() || plates.len() != reactions.len() {
        return Vec::new();
    }
    let up = reactions[0].up;
    let n = trial.n_frames();
    let mut out = Vec::new();
    for f in feet(model) {
        let ms = segment_markers(model, trial, f);
        let lowest: Vec<f64> = ms
            .iter()
            .map(|&m| {
                (0..n)
                    .filter_map(|t| trial.markers.get(t, m))
                    .map(|p| p.dot(&up))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let loaded = |t: usize| {
            contacts
                .iter()
                .any(|c| c.segment == Some(f) && (c.first..=c.last).contains(&t))
        };
        let off = |t: usize| -> bool {
            if loaded(t) {
                return false;
            }
            let mut down = false;
            for (k, &m) in ms.iter().enumerate() {
                let (Some(p), Some(a), Some(b)) = (
                    trial.markers.get(t, m),
                    trial.markers.get(t.saturating_sub(1), m),
                    trial.markers.get((t + 1).min(n - 1), m),
                ) else {
                    continue;
                };
                let dt = ((t + 1).min(n - 1) - t.saturating_sub(1)) as f64 / trial.point_rate_hz;
                let still = dt > 0.0 && (b - a).norm() / dt <= opts.still_m_s;
                if p.dot(&up) <= lowest[k] + opts.down_m && still {
                    if plates.iter().any(|g| g.contains(&p, 0.0)) {
                        return false;
                    }
                    down = true;
                }
            }
            down
        };
        let mut start = None;
        for t in 0..=n {
            let o = t < n && off(t);
            match (o, start) {
                (true, None) => start = Some(t),
                (false, Some(s)) => {
                    if t - s >= opts.min_frames {
                        out.push((f, s, t - 1));
                    }
                    start = None;
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_distance() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
        assert_eq!(distance_to_hull([0.5, 0.2], &sq), 0.0);
        assert!((distance_to_hull([2.0, 0.5], &sq) - 1.0).abs() < 1e-12);
        assert!((distance_to_hull([0.5, 2.0], &[[0.0, 0.0], [1.0, 0.0]]) - 2.0).abs() < 1e-12);
    }
}
