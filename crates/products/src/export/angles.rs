//! The angles that the exports and the report share, per frame, in degrees: every joint's
//! angles and every link's posture in the lab. This is the one place where the `.mot` and the
//! report's angle plots choose what they show:
//!
//! - **with the kinematics of Step 3** ([`Kinematics`], present when the model has anatomical
//!   frames or the ISB sequence was asked for): a joint of known kind (hip, knee, ankle) has its
//!   three clinical angles, exactly those of the `angles.csv` clinical columns
//!   ([`linkfit_core::estimate::JointAngles::clinical`]: `flexion`, `adduction`,
//!   `internal_rotation`; ankles `dorsiflexion`, `inversion`, `internal_rotation`; signs in
//!   [`linkfit_core::estimate::angles`]); any other joint has the Euler angles `phi`, `theta`, `psi`
//!   of its anatomical relative posture in the kinematics' sequence; links have the Euler
//!   angles of their anatomical posture in the lab;
//! - **without it**: the x-y-z Euler angles ([`Sequence::Xyz`]) of the link postures of
//!   Steps 1–2 (the tentative frames' `A'`), of every joint's relative posture
//!   `A_parent^T A_child` and of every link in the lab, as in `angles.csv`: their zero is the
//!   posture in which the tentative frames line up, not the anatomical neutral posture.
//!
//! Nothing is recomputed that the kinematics hold: the clinical angles are converted from
//! radians and unwrapped, no more.
//!
//! Every component is unwrapped over time: moved by a multiple of 360° to within 180° of its
//! previous value (across gaps too), so that a rotation through ±180° is a continuous curve,
//! not a jump; the first and third Euler angles may therefore leave (-180°, 180°]. (The middle
//! angle lies in [-90°, 90°] and never moves.) The posture is unchanged by the unwrapping.

use linkfit_core::estimate::{EulerAngles, Fit, FrameKind, Kinematics, Sequence};
use nalgebra::{Matrix3, Vector3};

/// The Euler components' names.
pub const EULER_COMPONENTS: [&str; 3] = ["phi", "theta", "psi"];

/// One body's angles over the trial.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleTrack {
    /// The joint's or the segment's name.
    pub name: String,
    /// Whether the components are a joint's clinical angles or Euler angles.
    pub clinical: bool,
    /// The names of the three components, in order: [`EULER_COMPONENTS`], or the joint's
    /// clinical names (e.g. `flexion`, `adduction`, `internal_rotation`).
    pub components: [&'static str; 3],
    /// The three angles in degrees, per frame; `None` where a posture is missing. Euler
    /// angles: `(phi, theta, psi)` of the sequence of [`AngleSource::sequence`].
    pub deg: Vec<Option<[f64; 3]>>,
    /// Frames in which the Euler decomposition is within 1° of its singularity (`|theta| > 89°`:
    /// the first and third angles are ill-conditioned there).
    pub near_singular_frames: usize,
}

impl AngleTrack {
    /// The column names `<name>_<component>` (e.g. `knee_flexion`, `hip_phi`), as in
    /// `angles.csv`.
    pub fn columns(&self) -> [String; 3] {
        self.components.map(|c| format!("{}_{c}", self.name))
    }
}

/// What a fit's angles are of: a fit of Steps 1–2 with, when present, its Step 3.
#[derive(Debug, Clone, Copy)]
pub struct AngleSource<'a> {
    /// The fit (Steps 1–2).
    pub fit: &'a Fit,
    /// Its kinematics of Step 3, if any.
    pub kinematics: Option<&'a Kinematics>,
}

impl<'a> AngleSource<'a> {
    /// The angles of `fit`, and of `kinematics` when given.
    pub fn new(fit: &'a Fit, kinematics: Option<&'a Kinematics>) -> AngleSource<'a> {
        AngleSource { fit, kinematics }
    }

    /// Which frames the link postures and the angles are of: those of the kinematics, or the
    /// tentative (link) frames of Steps 1–2.
    pub fn frames(&self) -> FrameKind {
        self.kinematics.map_or(FrameKind::Tentative, |k| k.frames)
    }

    /// The Euler sequence of the Euler components (x-y-z without kinematics).
    pub fn sequence(&self) -> Sequence {
        self.kinematics.map_or(Sequence::Xyz, |k| k.sequence)
    }

    /// The frames in words for pages and headers: `anatomical (Step 3)` or `tentative (Step
    /// 1–2)`.
    pub fn frames_label(&self) -> &'static str {
        match self.frames() {
            FrameKind::Anatomical => "anatomical (Step 3)",
            FrameKind::Tentative => "tentative (Step 1–2)",
        }
    }

    /// One line saying what the joint angles are (for the `.mot` header and the report).
    pub fn describe(&self) -> String {
        let seq = match self.sequence() {
            Sequence::Xyz => "x-y-z Euler angles (Rx Ry Rz)",
            Sequence::Zxy => "ISB z-x-y Euler angles (Rz Rx Ry)",
        };
        match self.kinematics {
            Some(k) if k.joints.iter().any(|j| j.kind.is_some()) => format!(
                "clinical joint angles (flexion, adduction, internal rotation; ankle dorsiflexion, inversion, internal rotation) from the {seq} of the {} frames",
                self.frames_label()
            ),
            _ => format!(
                "{seq} of each joint's relative posture of the {} frames",
                self.frames_label()
            ),
        }
    }

    /// Every joint's angles, in the model's joint order (see the module documentation).
    pub fn joint_angles(&self) -> Vec<AngleTrack> {
        match self.kinematics {
            Some(k) => k
                .joints
                .iter()
                .map(|j| {
                    let near = j.euler.iter().flatten().filter(|e| e.near_singular).count();
                    match j.kind {
                        Some(kind) => track(
                            &j.name,
                            true,
                            linkfit_core::estimate::angles::clinical_names(kind),
                            (0..j.euler.len()).map(|t| j.clinical(t, k.sequence)),
                            near,
                        ),
                        None => track(
                            &j.name,
                            false,
                            EULER_COMPONENTS,
                            j.euler.iter().map(|e| e.map(|e| [e.phi, e.theta, e.psi])),
                            near,
                        ),
                    }
                })
                .collect(),
            None => self
                .fit
                .joints
                .iter()
                .map(|j| {
                    let (pa, ch) = (
                        &self.fit.segments[j.parent].link,
                        &self.fit.segments[j.child].link,
                    );
                    euler_track(
                        &j.name,
                        Sequence::Xyz,
                        pa.iter().zip(ch.iter()).map(|(u, l)| match (u, l) {
                            (Some(u), Some(l)) => Some(u.rotation.tr_mul(&l.rotation)),
                            _ => None,
                        }),
                    )
                })
                .collect(),
        }
    }

    /// Every link's Euler angles in the lab: its posture `A` (global; anatomical with the
    /// kinematics), in the model's segment order.
    ///
    /// The postures are taken relative to the lab's axes relabelled in the anatomical
    /// convention ([`lab_reference`]): y the lab's vertical axis, x its horizontal axis nearest
    /// the root segment's mean anterior direction, z = x × y. So a level pelvis facing along
    /// a lab axis reads about (0, 0, 0) whatever the lab calls up, and the angles read as the
    /// segment's obliquity (φ), rotation (θ) and tilt (ψ) in the lab.
    pub fn link_angles(&self) -> Vec<AngleTrack> {
        let (seq, postures): (Sequence, Vec<(&str, Postures)>) = match self.kinematics {
            Some(k) => (
                k.sequence,
                k.segments
                    .iter()
                    .map(|s| {
                        (
                            s.name.as_str(),
                            s.poses.iter().map(|p| p.map(|p| p.rotation)).collect(),
                        )
                    })
                    .collect(),
            ),
            None => (
                Sequence::Xyz,
                self.fit
                    .segments
                    .iter()
                    .map(|s| {
                        (
                            s.name.as_str(),
                            s.link.iter().map(|p| p.map(|p| p.rotation)).collect(),
                        )
                    })
                    .collect(),
            ),
        };
        let lab = postures
            .first()
            .map_or_else(Matrix3::identity, |(_, root)| lab_reference(root));
        postures
            .iter()
            .map(|(name, ps)| euler_track(name, seq, ps.iter().map(|a| a.map(|a| lab.tr_mul(&a)))))
            .collect()
    }
}

/// A segment's posture per frame, `None` where it has none.
type Postures = Vec<Option<Matrix3<f64>>>;

/// The lab's axes relabelled in the anatomical convention, as columns in lab coordinates: y the
/// lab axis (±x, ±y or ±z) nearest the mean of the root's y axes (proximal: up), x the
/// horizontal lab axis nearest the mean of its x axes (anterior), z = x × y. The identity when
/// the root has no posture.
pub fn lab_reference(root: &[Option<Matrix3<f64>>]) -> Matrix3<f64> {
    let (mut x, mut y) = (Vector3::zeros(), Vector3::zeros());
    for a in root.iter().flatten() {
        x += a.column(0);
        y += a.column(1);
    }
    if y.norm() == 0.0 {
        return Matrix3::identity();
    }
    let snap = |v: &Vector3<f64>, skip: Option<usize>| -> Vector3<f64> {
        let k = (0..3)
            .filter(|&k| Some(k) != skip)
            .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
            .unwrap_or(0);
        let mut e = Vector3::zeros();
        e[k] = if v[k] < 0.0 { -1.0 } else { 1.0 };
        e
    };
    let up = snap(&y, None);
    let vertical = (0..3).find(|&k| up[k] != 0.0);
    let forward = snap(&x, vertical);
    let right = forward.cross(&up);
    Matrix3::from_columns(&[forward, up, right])
}

/// The Euler angles of `postures` in `seq`.
fn euler_track(
    name: &str,
    seq: Sequence,
    postures: impl Iterator<Item = Option<nalgebra::Matrix3<f64>>>,
) -> AngleTrack {
    let mut near = 0;
    let rad: Vec<Option<[f64; 3]>> = postures
        .map(|a| {
            a.map(|a| {
                let e = EulerAngles::of(&a, seq);
                near += usize::from(e.near_singular);
                [e.phi, e.theta, e.psi]
            })
        })
        .collect();
    track(name, false, EULER_COMPONENTS, rad.into_iter(), near)
}

/// A track of angles given in radians, converted to degrees and unwrapped.
fn track(
    name: &str,
    clinical: bool,
    components: [&'static str; 3],
    rad: impl Iterator<Item = Option<[f64; 3]>>,
    near_singular_frames: usize,
) -> AngleTrack {
    let mut prev: Option<[f64; 3]> = None;
    let deg = rad
        .map(|a| {
            a.map(|a| {
                let mut d = a.map(f64::to_degrees);
                if let Some(p) = prev {
                    for k in 0..3 {
                        d[k] = unwrap_deg(d[k], p[k]);
                    }
                }
                prev = Some(d);
                d
            })
        })
        .collect();
    AngleTrack {
        name: name.to_string(),
        clinical,
        components,
        deg,
        near_singular_frames,
    }
}

/// `a` (degrees) moved by a multiple of 360 to lie within 180 of `prev`.
pub fn unwrap_deg(a: f64, prev: f64) -> f64 {
    a - 360.0 * ((a - prev) / 360.0).round()
}

#[cfg(test)]
mod tests {
    use super::*;
    use linkfit_core::estimate::euler::{rx, ry, rz};

    #[test]
    fn track_decomposes_xyz_in_degrees() {
        let a = rx(0.1) * ry(-0.2) * rz(0.3);
        let t = euler_track("hip", Sequence::Xyz, [Some(a), None].into_iter());
        let d = t.deg[0].unwrap();
        assert!((d[0] - 0.1f64.to_degrees()).abs() < 1e-9);
        assert!((d[1] + 0.2f64.to_degrees()).abs() < 1e-9);
        assert!((d[2] - 0.3f64.to_degrees()).abs() < 1e-9);
        assert_eq!(t.deg[1], None);
        assert_eq!(t.near_singular_frames, 0);
        assert_eq!(t.columns(), ["hip_phi", "hip_theta", "hip_psi"]);
    }

    #[test]
    fn angles_through_180_degrees_are_continuous() {
        let steps = [170.0f64, 179.0, -179.0, -170.0];
        let t = euler_track(
            "pelvis",
            Sequence::Xyz,
            steps
                .iter()
                .map(|&d| Some(rx(d.to_radians()) * rz(3.0f64.to_radians()))),
        );
        let phi: Vec<f64> = t.deg.iter().map(|d| d.unwrap()[0]).collect();
        for (got, want) in phi.iter().zip([170.0, 179.0, 181.0, 190.0]) {
            assert!((got - want).abs() < 1e-9, "{phi:?}");
        }
        assert_eq!(unwrap_deg(-179.0, 179.0), 181.0);
        assert_eq!(unwrap_deg(170.0, -540.0), -550.0);
    }
}
