//! The output files of Step 3: `poses.csv` and `angles.csv` over the [`Kinematics`]
//! (anatomical frames, or the link frames with `--tentative`), with the clinical angle columns,
//! and the `step3` object of `summary.json`.

use linkfit_io::rows::write_rows;

use super::tables::push_frame_time;
use std::io::Write;

use serde_json::{json, Map, Value};

use linkfit_core::estimate::{EulerAngles, Fit, FrameKind, Kinematics, Sequence};
use linkfit_io::number::push_fixed;

/// Decimals of angles in degrees.
const DEG_DECIMALS: u32 = 6;

/// `xyz` or `isb`.
pub fn sequence_name(seq: Sequence) -> &'static str {
    match seq {
        Sequence::Xyz => "xyz",
        Sequence::Zxy => "isb",
    }
}

/// The fit with its link poses replaced by the kinematics' poses, for `poses.csv`.
pub fn fit_with_kinematic_poses(fit: &Fit, kin: &Kinematics) -> Fit {
    let mut view = fit.clone();
    for (s, k) in view.segments.iter_mut().zip(&kin.segments) {
        s.link = k.poses.clone();
    }
    view
}

/// Writes `angles.csv` of the kinematics: `frame,time_s`, `<seg>_phi,_theta,_psi` of every
/// segment's posture (global), `<joint>_phi,_theta,_psi` of every joint's relative posture, in
/// the kinematics' sequence (x-y-z: phi about x, theta about y, psi about z; ISB z-x-y: phi
/// about z, theta about x, psi about y), then the clinical columns of every joint with a kind
/// (`<joint>_flexion`, `_adduction`, `_internal_rotation`; ankles `_dorsiflexion`,
/// `_inversion`, `_internal_rotation`; signs in [`linkfit_core::estimate::angles`]), then the
/// angles relative to the model's progression frame (`<name>_x`, `_y`, `_z`). Degrees; missing
/// postures leave empty fields.
pub fn kinematics_angles_csv(
    fit: &Fit,
    kin: &Kinematics,
    w: &mut impl Write,
) -> std::io::Result<()> {
    let mut head = String::from("frame,time_s");
    for name in kin
        .segments
        .iter()
        .map(|s| &s.name)
        .chain(kin.joints.iter().map(|j| &j.name))
    {
        for a in ["phi", "theta", "psi"] {
            head.push_str(&format!(",{name}_{a}"));
        }
    }
    for j in &kin.joints {
        for c in j.clinical_columns() {
            head.push(',');
            head.push_str(&c);
        }
    }
    let progression = kin.progression.as_ref().map_or(&[][..], |p| &p.angles[..]);
    for a in progression {
        for c in ["x", "y", "z"] {
            head.push_str(&format!(",{}_{c}", a.name));
        }
    }
    head.push('\n');
    w.write_all(head.as_bytes())?;
    let deg = 180.0 / std::f64::consts::PI;
    let push3 = |buf: &mut Vec<u8>, v: Option<[f64; 3]>| match v {
        Some(v) => {
            for x in v {
                buf.push(b',');
                push_fixed(buf, x * deg, DEG_DECIMALS);
            }
        }
        None => buf.extend_from_slice(b",,,"),
    };
    write_rows(w, fit.n_frames, |t, buf| {
        push_frame_time(buf, fit, t);
        for s in &kin.segments {
            let e = s
                .poses
                .pose(t)
                .map(|p| EulerAngles::of(&p.rotation, kin.sequence));
            push3(buf, e.map(|e| [e.phi, e.theta, e.psi]));
        }
        for j in &kin.joints {
            push3(buf, j.euler[t].map(|e| [e.phi, e.theta, e.psi]));
        }
        for j in kin.joints.iter().filter(|j| j.kind.is_some()) {
            push3(buf, j.clinical(t, kin.sequence));
        }
        for a in progression {
            push3(buf, a.values[t]);
        }
        buf.push(b'\n');
    })
}

/// The `step3` object of `summary.json`: which frames (`"anatomical"` or `"tentative"`), the
/// angle sequence, every segment's tentative→anatomical transform (origin in m and posture rows,
/// in the link frame), and the hip regressions with their distance to Step 2's centre.
pub fn step3_json(kin: &Kinematics) -> Value {
    let mut transforms = Map::new();
    for s in &kin.segments {
        if let Some(tr) = &s.transform {
            let r = &tr.rotation;
            transforms.insert(
                s.name.clone(),
                json!({
                    "origin_m": [tr.origin.x, tr.origin.y, tr.origin.z],
                    "rotation_rows": [
                        [r[(0, 0)], r[(0, 1)], r[(0, 2)]],
                        [r[(1, 0)], r[(1, 1)], r[(1, 2)]],
                        [r[(2, 0)], r[(2, 1)], r[(2, 2)]],
                    ],
                }),
            );
        }
    }
    json!({
        "frames": match kin.frames {
            FrameKind::Anatomical => "anatomical",
            FrameKind::Tentative => "tentative",
        },
        "angles": sequence_name(kin.sequence),
        "anatomical_transforms": transforms,
        "hip_regressions": kin.regressions,
        "static_offsets": static_offsets_json(kin),
    })
}

/// The `step3.static_offsets` array: per segment with a static offset, its sequence, its three
/// angles (degrees; those not kept 0), where they came from (a static trial and the frames
/// used, or measurements) and the measurement values they amount to (degrees).
fn static_offsets_json(kin: &Kinematics) -> Value {
    use linkfit_core::estimate::static_offset::OffsetSource;
    kin.static_offsets
        .iter()
        .map(|o| {
            let source = match &o.source {
                OffsetSource::StaticTrial { file, frames } => {
                    json!({"static_trial": file, "frames": frames})
                }
                OffsetSource::Measurements(v) => {
                    let m: Map<String, Value> = v
                        .iter()
                        .map(|(n, x)| (n.clone(), json!(x.map(f64::to_degrees))))
                        .collect();
                    json!({ "measurements_deg": m })
                }
                OffsetSource::SubjectFile { file, frames } => {
                    json!({"subject_file": file, "frames": frames})
                }
            };
            let meas: Map<String, Value> = o
                .as_measurements
                .iter()
                .map(|(n, v)| (n.clone(), json!(v.to_degrees())))
                .collect();
            json!({
                "segment": o.segment,
                "sequence": o.sequence,
                "angles_deg": o.angles_rad.map(f64::to_degrees),
                "source": source,
                "as_measurements_deg": meas,
            })
        })
        .collect()
}
