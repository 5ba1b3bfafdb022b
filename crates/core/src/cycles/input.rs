//! [`GaitInput`] from a fitted trial: the pelvis (the root link's origin and, with anatomical
//! frames, its anterior axis), the feet (the children of the model's ankle joints, with the
//! heel and toe markers they declare), and every variable of `angles.csv` and, with inverse
//! dynamics, every clinical moment and power of `dynamics.csv`, under the same names.

use nalgebra::Vector3;

use super::{FootInput, GaitInput, Series, Trajectory, Unit, Variable};
use crate::dynamics::Dynamics;
use crate::estimate::angles::clinical_names;
use crate::estimate::{EulerAngles, Fit, FrameKind, Kinematics, Pose, SegmentFrames, Sequence};
use linkfit_data::model::{JointKind, Model, Point, Side};
use linkfit_data::trial::Trial;

/// The poses of a segment, frame by frame.
fn poses(f: &SegmentFrames) -> impl Iterator<Item = Option<Pose>> + '_ {
    f.iter().map(|p| p.copied())
}

/// The side of segment `seg`: that of its proximal joint (`None` for the root).
pub fn variable_side(model: &Model, seg: usize) -> Option<Side> {
    model.joint_to_parent(seg).map(|j| model.joints[j].side)
}

/// A point's trajectory over the trial's markers (the mean of a `mid(...)`'s markers, present
/// where all are); `None` when a marker is not in the trial.
fn point_trajectory(trial: &Trial, p: &Point) -> Option<Trajectory> {
    let idx: Vec<usize> = p
        .markers()
        .iter()
        .map(|m| trial.markers.index_of(m))
        .collect::<Option<_>>()?;
    if idx.is_empty() {
        return None;
    }
    let positions = (0..trial.n_frames())
        .map(|t| {
            let mut s = Vector3::zeros();
            for &i in &idx {
                s += trial.markers.get(t, i)?;
            }
            Some(s / idx.len() as f64)
        })
        .collect();
    Some(Trajectory {
        name: p.to_string(),
        positions,
    })
}

fn side_word(side: Side) -> &'static str {
    match side {
        Side::Right => "right",
        Side::Left => "left",
    }
}

impl GaitInput {
    /// What the cycles need from a fitted trial: see the module documentation. `trial` is the
    /// trial as fitted (labels renamed, landmarks reconstructed); `kin` the Step-3 kinematics
    /// when there are any (else the link frames' angles of `angles.csv`).
    pub fn from_fit(
        trial: &Trial,
        model: &Model,
        fit: &Fit,
        kin: Option<&Kinematics>,
        dynamics: Option<&Dynamics>,
    ) -> GaitInput {
        let n = trial.n_frames();
        let pelvis: Vec<Option<Vector3<f64>>> = fit
            .segments
            .first()
            .map(|s| poses(&s.link).map(|p| p.map(|p| p.origin)).collect())
            .unwrap_or_else(|| vec![None; n]);
        let pelvis_anterior = kin.and_then(|k| {
            let root = k.segments.first()?;
            (k.frames == FrameKind::Anatomical && root.transform.is_some()).then(|| {
                poses(&root.poses)
                    .map(|p| p.map(|p| p.rotation.column(0).into_owned()))
                    .collect()
            })
        });

        // Feet: the children of ankle joints of each side, else segments declaring a heel.
        let mut feet = Vec::new();
        let mut missing_feet = Vec::new();
        for side in [Side::Right, Side::Left] {
            let foot = model
                .joints
                .iter()
                .find(|j| j.kind == Some(JointKind::Ankle) && j.side == side)
                .map(|j| j.child)
                .or_else(|| {
                    (0..model.segments.len()).find(|&s| {
                        let seg = &model.segments[s];
                        (seg.heel.is_some() || seg.toe.is_some())
                            && variable_side(model, s) == Some(side)
                    })
                });
            let Some(f) = foot else {
                missing_feet.push(format!(
                    "model {} has no {} foot (a segment below a joint with kind = \"ankle\", side = \"{}\") and no segment of that side declares a heel marker (heel = \"...\")",
                    model.name,
                    side_word(side),
                    side_word(side)
                ));
                continue;
            };
            let seg = &model.segments[f];
            let markers: Vec<Trajectory> = seg
                .markers
                .iter()
                .chain(&seg.landmarks)
                .filter_map(|m| point_trajectory(trial, &Point::Marker(m.clone())))
                .collect();
            feet.push(FootInput {
                side,
                segment: Some(seg.name.clone()),
                heel: seg.heel.as_ref().and_then(|p| point_trajectory(trial, p)),
                toe: seg.toe.as_ref().and_then(|p| point_trajectory(trial, p)),
                markers,
            });
        }
        // A one-legged model without sides keeps only feet that exist; a side no model joint
        // names is not reported missing when the model has no segment of that side at all.
        let has_side = |side: Side| model.joints.iter().any(|j| j.side == side);
        missing_feet.retain(|m| {
            (has_side(Side::Right) || !m.contains(" right foot "))
                && (has_side(Side::Left) || !m.contains(" left foot "))
        });

        let mut series = Vec::new();
        let angle = |name: String, side: Option<Side>, values: Vec<Option<f64>>| Series {
            variable: Variable {
                name,
                unit: Unit::Radian,
                side,
            },
            values,
        };
        let comps = ["phi", "theta", "psi"];
        match kin {
            Some(k) => {
                for (s, seg) in k.segments.iter().enumerate() {
                    let e: Vec<Option<EulerAngles>> = poses(&seg.poses)
                        .map(|p| p.map(|p| EulerAngles::of(&p.rotation, k.sequence)))
                        .collect();
                    for (c, comp) in comps.iter().enumerate() {
                        series.push(angle(
                            format!("{}_{comp}", seg.name),
                            variable_side(model, s),
                            e.iter()
                                .map(|e| e.map(|e| [e.phi, e.theta, e.psi][c]))
                                .collect(),
                        ));
                    }
                }
                for (j, ja) in k.joints.iter().enumerate() {
                    let side = model.joints.get(j).map(|x| x.side);
                    for (c, comp) in comps.iter().enumerate() {
                        series.push(angle(
                            format!("{}_{comp}", ja.name),
                            side,
                            ja.euler
                                .iter()
                                .map(|e| e.map(|e| [e.phi, e.theta, e.psi][c]))
                                .collect(),
                        ));
                    }
                }
                for (j, ja) in k.joints.iter().enumerate() {
                    if ja.kind.is_none() {
                        continue;
                    }
                    let side = model.joints.get(j).map(|x| x.side);
                    for (c, name) in ja.clinical_columns().into_iter().enumerate() {
                        series.push(angle(
                            name,
                            side,
                            (0..n)
                                .map(|t| ja.clinical(t, k.sequence).map(|v| v[c]))
                                .collect(),
                        ));
                    }
                }
            }
            None => {
                for (s, seg) in fit.segments.iter().enumerate() {
                    let e: Vec<Option<EulerAngles>> = poses(&seg.link)
                        .map(|p| p.map(|p| EulerAngles::of(&p.rotation, Sequence::Xyz)))
                        .collect();
                    for (c, comp) in comps.iter().enumerate() {
                        series.push(angle(
                            format!("{}_{comp}", seg.name),
                            variable_side(model, s),
                            e.iter()
                                .map(|e| e.map(|e| [e.phi, e.theta, e.psi][c]))
                                .collect(),
                        ));
                    }
                }
                for (j, jf) in fit.joints.iter().enumerate() {
                    let mj = &model.joints[j];
                    let (u, l) = (&fit.segments[mj.parent].link, &fit.segments[mj.child].link);
                    let e: Vec<Option<EulerAngles>> = poses(u)
                        .zip(poses(l))
                        .map(|(u, l)| {
                            Some(EulerAngles::of(
                                &u?.rotation.tr_mul(&l?.rotation),
                                Sequence::Xyz,
                            ))
                        })
                        .collect();
                    for (c, comp) in comps.iter().enumerate() {
                        series.push(angle(
                            format!("{}_{comp}", jf.name),
                            Some(mj.side),
                            e.iter()
                                .map(|e| e.map(|e| [e.phi, e.theta, e.psi][c]))
                                .collect(),
                        ));
                    }
                }
            }
        }
        if let Some(d) = dynamics {
            let per_kg = 1.0 / d.body_mass_kg;
            for jd in &d.joints {
                if let Some(kind) = jd.kind {
                    for (c, a) in clinical_names(kind).iter().enumerate() {
                        let name = format!("{}_{a}", jd.name);
                        let m: Vec<Option<f64>> =
                            jd.clinical.iter().map(|v| v.map(|v| v[c])).collect();
                        series.push(Series {
                            variable: Variable {
                                name: format!("{name}_moment"),
                                unit: Unit::NewtonMetre,
                                side: Some(jd.side),
                            },
                            values: m.clone(),
                        });
                        series.push(Series {
                            variable: Variable {
                                name: format!("{name}_moment_per_kg"),
                                unit: Unit::NewtonMetrePerKg,
                                side: Some(jd.side),
                            },
                            values: m.iter().map(|v| v.map(|v| v * per_kg)).collect(),
                        });
                    }
                }
                series.push(Series {
                    variable: Variable {
                        name: format!("{}_power", jd.name),
                        unit: Unit::Watt,
                        side: Some(jd.side),
                    },
                    values: jd.power.clone(),
                });
            }
        }
        GaitInput {
            model: model.name.clone(),
            pelvis,
            pelvis_anterior,
            feet,
            missing_feet,
            series,
        }
    }
}
