//! The inverse-dynamics outputs of a fit: `dynamics.csv` and the `dynamics` object of
//! `summary.json` (inertial parameters, contacts, peaks with their timing).
//!
//! `dynamics.csv`: `frame,time_s`, then per joint `<joint>_force_x/_y/_z` (N) and
//! `<joint>_moment_x/_y/_z` (N·m) — the force and net moment the proximal segment exerts on the
//! distal one, about the joint centre, resolved in the frame of `--moments-in` (`proximal`,
//! `distal`, `jcs`, `lab`) — and `<joint>_power` (W); per ground reaction (`plate<N>` or
//! `grf_<name>`) `_force_x/_y/_z` (N, lab, on the subject), `_cop_x/_y/_z` (m, lab) and
//! `_free_moment` (N·m about the upward vertical); then the clinical columns, named as the
//! angles of `angles.csv` with `_moment` and `_moment_per_kg` appended (`knee_flexion_moment`,
//! N·m and N·m/kg): the internal moment, positive in the direction that increases the angle of
//! that name (a knee extensor moment is negative). Missing values are empty cells, never zero:
//! a centre of pressure below the load threshold, a frame without a pose or a derivative, a
//! contact excluded from the plates.

use linkfit_io::rows::write_rows;

use super::tables::push_frame_time;
use std::io::Write;

use serde_json::{json, Value};

use linkfit_core::dynamics::{Decision, Dynamics, ReactionSource};
use linkfit_core::estimate::angles::clinical_names;
use linkfit_core::estimate::Fit;
use linkfit_data::model::Model;
use linkfit_io::number::push_fixed;

const FORCE_DECIMALS: u32 = 3;
const MOMENT_DECIMALS: u32 = 4;
const POWER_DECIMALS: u32 = 4;
const COP_DECIMALS: u32 = 5;
const PER_KG_DECIMALS: u32 = 6;

/// The column prefix of ground reaction `r`: `plate<N>` or `grf_<name>`.
pub fn reaction_prefix(d: &Dynamics, r: usize) -> String {
    match &d.reactions[r].source {
        ReactionSource::Plate { index, .. } => format!("plate{}", index + 1),
        ReactionSource::File { .. } => format!("grf_{}", d.reactions[r].name),
    }
}

/// The clinical moment column names of joint `j` (without `_moment`): `<joint>_<angle>`.
pub fn clinical_columns(d: &Dynamics, j: usize) -> Vec<String> {
    let jd = &d.joints[j];
    jd.kind.map_or_else(Vec::new, |k| {
        clinical_names(k)
            .iter()
            .map(|n| format!("{}_{n}", jd.name))
            .collect()
    })
}

fn push_opt(buf: &mut Vec<u8>, x: Option<f64>, decimals: u32) {
    buf.push(b',');
    if let Some(x) = x {
        push_fixed(buf, x, decimals);
    }
}

/// Writes `dynamics.csv` (see the module documentation).
pub fn dynamics_csv(fit: &Fit, d: &Dynamics, w: &mut impl Write) -> std::io::Result<()> {
    let mut head = String::from("frame,time_s");
    for j in &d.joints {
        for q in ["force", "moment"] {
            for c in ["x", "y", "z"] {
                head.push_str(&format!(",{}_{q}_{c}", j.name));
            }
        }
        head.push_str(&format!(",{}_power", j.name));
    }
    for r in 0..d.reactions.len() {
        let p = reaction_prefix(d, r);
        for q in ["force", "cop"] {
            for c in ["x", "y", "z"] {
                head.push_str(&format!(",{p}_{q}_{c}"));
            }
        }
        head.push_str(&format!(",{p}_free_moment"));
    }
    for j in 0..d.joints.len() {
        for c in clinical_columns(d, j) {
            head.push_str(&format!(",{c}_moment,{c}_moment_per_kg"));
        }
    }
    head.push('\n');
    w.write_all(head.as_bytes())?;
    let per_kg = 1.0 / d.body_mass_kg;
    write_rows(w, fit.n_frames, |t, buf| {
        push_frame_time(buf, fit, t);
        for j in &d.joints {
            for (v, dec) in [
                (&j.force[t], FORCE_DECIMALS),
                (&j.moment[t], MOMENT_DECIMALS),
            ] {
                for k in 0..3 {
                    push_opt(buf, v.map(|v| v[k]), dec);
                }
            }
            push_opt(buf, j.power[t], POWER_DECIMALS);
        }
        for r in &d.reactions {
            for k in 0..3 {
                push_opt(buf, Some(r.force[t][k]), FORCE_DECIMALS);
            }
            for k in 0..3 {
                push_opt(buf, r.cop[t].map(|c| c[k]), COP_DECIMALS);
            }
            push_opt(buf, r.free_moment[t], MOMENT_DECIMALS);
        }
        for j in &d.joints {
            if j.kind.is_none() {
                continue;
            }
            for k in 0..3 {
                let m = j.clinical[t].map(|c| c[k]);
                push_opt(buf, m, MOMENT_DECIMALS);
                push_opt(buf, m.map(|m| m * per_kg), PER_KG_DECIMALS);
            }
        }
        buf.push(b'\n');
    })
}

/// Peak (largest positive and most negative) of a series with its frame, `(value, frame)`.
fn peaks(v: impl Iterator<Item = Option<f64>>) -> Option<((f64, usize), (f64, usize))> {
    let mut hi: Option<(f64, usize)> = None;
    let mut lo: Option<(f64, usize)> = None;
    for (t, x) in v.enumerate() {
        let Some(x) = x else { continue };
        if hi.is_none_or(|h| x > h.0) {
            hi = Some((x, t));
        }
        if lo.is_none_or(|l| x < l.0) {
            lo = Some((x, t));
        }
    }
    Some((hi?, lo?))
}

/// The `dynamics` object of `summary.json`: body mass and its source, gravity, the frame of the
/// force and moment columns, each segment's inertial parameters, each ground reaction (type,
/// baseline, stored sign) and contact (frames, foot, how decided), the weighing, and per joint
/// the peak clinical moments (N·m and N·m/kg, also per kg·m of leg length) and powers with
/// their frame and time, and the warnings.
pub fn dynamics_json(fit: &Fit, model: &Model, d: &Dynamics) -> Value {
    let time = |t: usize| fit.time_s(t);
    let frame = |t: usize| fit.first_frame as u64 + t as u64;
    let inertia: Vec<Value> = d
        .inertia
        .iter()
        .flatten()
        .map(|i| serde_json::to_value(i).unwrap_or(Value::Null))
        .collect();
    let reactions: Vec<Value> = d
        .reactions
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let mut v = json!({
                "name": r.name,
                "columns": reaction_prefix(d, k),
                "threshold_n": r.threshold_n,
                "up": [r.up.x, r.up.y, r.up.z],
                "contacts": r.contacts().len(),
            });
            if let ReactionSource::Plate {
                kind,
                baseline,
                stored_action,
                geometry,
                ..
            } = &r.source
            {
                v["type"] = json!(kind);
                v["baseline"] = serde_json::to_value(baseline).unwrap_or(Value::Null);
                v["stored_action_on_plate"] = json!(stored_action);
                v["centre_m"] = json!([geometry.centre.x, geometry.centre.y, geometry.centre.z]);
                v["corners_m"] = json!(geometry
                    .corners
                    .iter()
                    .map(|c| [c.x, c.y, c.z])
                    .collect::<Vec<_>>());
            }
            if let ReactionSource::File { body } = &r.source {
                v["applied_to_body"] = json!(body);
            }
            v
        })
        .collect();
    let contacts: Vec<Value> = d
        .contacts
        .iter()
        .map(|c| {
            let r = &d.reactions[c.reaction];
            let peak = (c.first..=c.last)
                .map(|t| r.vertical(t))
                .fold(f64::NEG_INFINITY, f64::max);
            json!({
                "reaction": r.name,
                "first_frame": frame(c.first),
                "last_frame": frame(c.last),
                "first_time_s": time(c.first),
                "last_time_s": time(c.last),
                "segment": c.segment.map(|s| model.segments[s].name.clone()),
                "decision": serde_json::to_value(&c.decision).unwrap_or(Value::Null),
                "used": !matches!(c.decision, Decision::Excluded { .. }),
                "peak_vertical_n": peak,
            })
        })
        .collect();
    let joints: Vec<Value> = d
        .joints
        .iter()
        .enumerate()
        .map(|(ji, j)| {
            let mut clinical = serde_json::Map::new();
            for (k, c) in clinical_columns(d, ji).iter().enumerate() {
                if let Some(((hi, th), (lo, tl))) = peaks(j.clinical.iter().map(|m| m.map(|m| m[k])))
                {
                    let norm = |x: f64| {
                        json!({
                            "n_m": x,
                            "n_m_per_kg": x / d.body_mass_kg,
                            "n_m_per_kg_m": j.leg_length_m.map(|l| x / (d.body_mass_kg * l)),
                        })
                    };
                    clinical.insert(
                        format!("{c}_moment"),
                        json!({
                            "max": norm(hi), "max_frame": frame(th), "max_time_s": time(th),
                            "min": norm(lo), "min_frame": frame(tl), "min_time_s": time(tl),
                        }),
                    );
                }
            }
            let power = peaks(j.power.iter().copied()).map(|((hi, th), (lo, tl))| {
                json!({
                    "max_w": hi, "max_w_per_kg": hi / d.body_mass_kg, "max_frame": frame(th), "max_time_s": time(th),
                    "min_w": lo, "min_w_per_kg": lo / d.body_mass_kg, "min_frame": frame(tl), "min_time_s": time(tl),
                })
            });
            let frames = j.lab.iter().filter(|l| l.is_some()).count();
            json!({
                "name": j.name,
                "frames": frames,
                "leg_length_m": j.leg_length_m,
                "peaks": clinical,
                "power": power,
            })
        })
        .collect();
    json!({
        "body_mass_kg": d.body_mass_kg,
        "body_mass_source": d.mass_source,
        "gravity_m_s2": [d.gravity.x, d.gravity.y, d.gravity.z],
        "moments_in": d.moments_in.as_str(),
        "sign_convention": "internal (net muscle) force and moment exerted on the distal segment by the proximal one, about the joint centre; clinical columns positive in the direction that increases the angle of the same name",
        "weighed": d.weighed.map(|(a, b, m)| json!({"first_frame": frame(a), "last_frame": frame(b), "mass_kg": m})),
        "inertia": inertia,
        "reactions": reactions,
        "contacts": contacts,
        "joints": joints,
        "warnings": d.warnings,
    })
}

/// A few lines for the terminal: mass, contacts and the sagittal peaks.
pub fn dynamics_text(model: &Model, d: &Dynamics, fit: &Fit) -> String {
    let mut s = format!(
        "\ninverse dynamics: body mass {:.1} kg ({}), moments in the {} frame\n",
        d.body_mass_kg,
        d.mass_source,
        d.moments_in.as_str()
    );
    for c in &d.contacts {
        let r = &d.reactions[c.reaction];
        let who = match (&c.decision, c.segment) {
            (Decision::Excluded { reason, .. }, _) => format!("excluded: {reason}"),
            (
                Decision::Automatic {
                    median_distance_m, ..
                },
                Some(seg),
            ) => format!(
                "{} (centre of pressure a median {:.0} mm from its outline)",
                model.segments[seg].name,
                median_distance_m * 1e3
            ),
            (_, Some(seg)) => model.segments[seg].name.clone(),
            (_, None) => "nobody".into(),
        };
        s.push_str(&format!(
            "  {} frames {}-{}: {who}\n",
            r.name,
            fit.first_frame as usize + c.first,
            fit.first_frame as usize + c.last
        ));
    }
    for (ji, j) in d.joints.iter().enumerate() {
        let cols = clinical_columns(d, ji);
        if let (Some(c), Some(((hi, _), (lo, _)))) = (
            cols.first(),
            peaks(j.clinical.iter().map(|m| m.map(|m| m[0]))),
        ) {
            s.push_str(&format!(
                "  {c}_moment: {:.1} to {:.1} N·m ({:.2} to {:.2} N·m/kg)\n",
                lo,
                hi,
                lo / d.body_mass_kg,
                hi / d.body_mass_kg
            ));
        }
    }
    for w in &d.warnings {
        s.push_str(&format!("  warning: {w}\n"));
    }
    s
}
