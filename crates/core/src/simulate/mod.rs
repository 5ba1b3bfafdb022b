//! Synthetic trials with known answers: a walking right leg of the `paper-right-leg` model.
//!
//! [`simulate`] builds a trial of the paper's four segments (pelvis, thigh, shank, foot) with the
//! paper's marker names, from an anatomically plausible adult (about 1.75 m tall) walking at
//! about 1.2 m/s, and returns with it the ground truth ([`Truth`]): every bone's pose in every
//! frame, every marker's position in its bone, every joint centre, the segment lengths, the joint
//! angles, and where the gaps are. Estimation can then be checked against the truth: exact
//! recovery without noise and artefact, and measured errors with them.
//!
//! # Frames and units
//!
//! Global (lab) frame: at `yaw_deg = 0`, X is the walking direction, Y points to the subject's
//! left, Z up; the floor is Z = 0. With a yaw, the whole scene is turned by that angle about Z.
//! Bone frames follow the anatomical convention of docs/method.md: x anterior, y proximal (along the
//! segment, towards the hip), z to the right. Origins: pelvis at mid-ASIS, thigh at the hip
//! centre, shank at the knee centre, foot at the ankle centre. A bone pose is `(o, A)`: a point
//! with bone coordinates `r` is at `o + A r`. Metres, seconds, radians throughout.
//!
//! # Geometry
//!
//! Pelvis: ASIS at ±12 cm lateral; PSIS 15 cm posterior, 2 cm higher, ±4.5 cm lateral (the
//! triangle r-ASIS, l-ASIS, mid-PSIS then has its incenter 7.7 mm from its centroid: the
//! paper's fragile triad). Hip centre by Harrington et al. (2007) from the pelvic width PW and
//! depth PD: `x = -0.24 PD - 9.9 mm`, `y = -0.30 PW - 10.9 mm`, `z = 0.33 PW + 7.3 mm`
//! (3.4 cm medial, 8.3 cm below, 4.6 cm posterior of r-ASIS). Thigh 42 cm from hip to knee
//! centre, GT 8 cm lateral and 2 cm below the hip centre, LE and ME about ±4.5 cm about the knee
//! centre (their midpoint 5 mm off it, as on a real knee). Shank 42 cm, TT and HF on its
//! proximal end, LM and MM ±3.5 cm about the ankle centre (LM lower and posterior). Foot: CT
//! 6 cm behind and 4 cm below the ankle centre, MTP2 and MTP5 14 and 11.5 cm in front of it.
//!
//! # Motion
//!
//! One gait cycle every `cycle_s` seconds, phase `φ = 2π t / cycle_s`. The pelvis (mid-ASIS)
//! moves forward at `speed_m_s` with ±2 cm lateral sway and ±2 cm vertical bounce, and rotates
//! ±4° (obliquity), ±5° (rotation), ±2° (tilt). Joint angles are x-y-z Euler angles of the
//! child's bone frame in the parent's (`A_parent^T A_child = Rx(φx) Ry(θ) Rz(ψ)`):
//! hip flexion 5 ± 25°, adduction ±8°, rotation ±10°; knee flexion 2–60° (loading bump and swing
//! peak), ab/adduction ±3°, rotation ±6°; ankle flexion ±15°, inversion ±6°, rotation ±5°.
//! Every joint thus rotates about three axes and every centre is determined. The pelvis height
//! is set so that the lowest foot marker just clears the floor (12 mm). The postures are built
//! from unit quaternions by this module's own code, not by the estimation's `euler` module, so
//! that a convention error there cannot hide in the truth.
//!
//! # Perturbations
//!
//! - **Skin-motion artefact** (`artefact_m` = a): each marker is displaced in its bone frame by
//!   `a (0.8 u1 sin(φ + p1) + 0.6 u2 sin(2φ + p2))`, with `u1 ⟂ u2` unit directions and phases
//!   `p1, p2` drawn from the seed: smooth, correlated with the gait cycle, at most `a` in size
//!   and `a/√2` RMS.
//! - **Noise** (`noise_sd_m`): independent Gaussian white noise on every coordinate.
//! - **Gaps** (`gaps` × `gap_frames`): dropouts of random markers at random places, missing
//!   (`None`) in the trial and listed in [`Truth::gaps`].
//!
//! Each comes from its own random stream of the seed, so changing one option leaves the others'
//! draws unchanged.

pub mod contact;
mod rng;
mod rotation;
pub mod walk;

use nalgebra::{Matrix3, Vector3};

use linkfit_data::trial::{Markers, Trial};
pub use rng::Rng;
use rotation::{about_z, xyz};

/// Options of [`simulate`]. [`Default`] gives a clean 4-second walk at 300 Hz.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimOptions {
    /// Number of frames (≥ 1).
    pub frames: usize,
    /// Point rate, Hz (the paper recorded at 300 Hz).
    pub rate_hz: f64,
    /// Seed of the random artefact, noise and gaps.
    pub seed: u64,
    /// Standard deviation of the white noise on every coordinate, m.
    pub noise_sd_m: f64,
    /// Skin-motion artefact amplitude, m (see the module documentation).
    pub artefact_m: f64,
    /// Number of marker dropouts.
    pub gaps: usize,
    /// Length of each dropout, frames.
    pub gap_frames: usize,
    /// Direction of walking: rotation of the whole scene about the vertical, degrees.
    pub yaw_deg: f64,
    /// Walking speed, m/s.
    pub speed_m_s: f64,
    /// Duration of one gait cycle (stride), s.
    pub cycle_s: f64,
    /// Whether [`Truth`] keeps per-frame poses, centres and angles (turn off for very long
    /// trials; the constant geometry is always kept).
    pub truth_per_frame: bool,
    /// What the subject does (see the module documentation): a walk (the default), standing
    /// still, a hip star arc, or knee flexion.
    pub motion: Motion,
}

/// What the simulated subject does: the trials of a calibration visit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Motion {
    /// Walking (the gait cycle of the module documentation).
    #[default]
    Walk,
    /// Standing still in the walk's posture at heel strike, upright: a static trial.
    Static,
    /// The hip's star arc: standing, the thigh swung out and back along eight directions of
    /// the sagittal and frontal planes (flexion 30°, extension 20°, ab/adduction 25°) with
    /// ±5° of rotation, then one circumduction; knee bent 10°.
    HipStar,
    /// Knee flexion: standing on the other leg, hip flexed 20°, the knee bent from 0° to 90°
    /// and back three times about the thigh's z axis alone (a pure hinge whose axis is z in
    /// both the thigh's and the shank's bone frames); ankle ±10°.
    KneeFlexion,
}

impl Motion {
    /// `walk`, `static`, `hip-star` or `knee-flexion`.
    pub fn as_str(self) -> &'static str {
        match self {
            Motion::Walk => "walk",
            Motion::Static => "static",
            Motion::HipStar => "hip-star",
            Motion::KneeFlexion => "knee-flexion",
        }
    }
}

impl Default for SimOptions {
    fn default() -> SimOptions {
        SimOptions {
            frames: 1200,
            rate_hz: 300.0,
            seed: 1,
            noise_sd_m: 0.0,
            artefact_m: 0.0,
            gaps: 0,
            gap_frames: 30,
            yaw_deg: 0.0,
            speed_m_s: 1.2,
            cycle_s: 1.1,
            truth_per_frame: true,
            motion: Motion::Walk,
        }
    }
}

/// Why a simulation could not be made.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// An option is out of its range.
    #[error("simulate: {0}")]
    InvalidOption(String),
}

/// A marker's constant position in its bone: the landmark it sits on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MarkerTruth {
    /// Marker name (the paper's).
    pub name: String,
    /// Position in the bone frame, m.
    pub local_m: [f64; 3],
}

/// The truth about one segment.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SegmentTruth {
    /// Segment name.
    pub name: String,
    /// Its markers (the anatomical landmarks), in the bone frame.
    pub markers: Vec<MarkerTruth>,
    /// Bone origin per frame, global, m.
    pub origin_m: Vec<[f64; 3]>,
    /// Bone posture `A` per frame (columns: the bone's axes in global coordinates), written
    /// row-major: `rotation[f][r][c] = A[(r, c)]`.
    pub rotation: Vec<[[f64; 3]; 3]>,
}

/// The truth about one joint.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointTruth {
    /// Joint name (`hip`, `knee`, `ankle`).
    pub name: String,
    /// Parent segment name.
    pub parent: String,
    /// Child segment name.
    pub child: String,
    /// The centre in the parent's bone frame, m (constant).
    pub in_parent_m: [f64; 3],
    /// The centre in the child's bone frame, m (constant).
    pub in_child_m: [f64; 3],
    /// The centre per frame, global, m.
    pub centre_m: Vec<[f64; 3]>,
    /// x-y-z Euler angles `[phi, theta, psi]` of `A_parent^T A_child` per frame, rad (phi
    /// about x, ab/adduction; theta about y, rotation; psi about z, flexion: positive psi is
    /// hip flexion, knee extension (knee flexion is negative psi) and ankle dorsiflexion).
    pub angles_rad: Vec<[f64; 3]>,
}

/// A segment's length: the distance between its proximal and distal joint centres.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SegmentLength {
    /// Segment name.
    pub segment: String,
    /// Proximal joint.
    pub proximal: String,
    /// Distal joint.
    pub distal: String,
    /// Length, m.
    pub length_m: f64,
}

/// A dropout: `marker` is missing in frames `start..start + frames`.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Gap {
    /// Marker name.
    pub marker: String,
    /// First missing frame (0-based).
    pub start: usize,
    /// Number of missing frames.
    pub frames: usize,
}

/// The ground truth of a simulated trial (serialisable as JSON for `linkfit simulate --truth`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Truth {
    /// The model the trial is of (`paper-right-leg`).
    pub model: String,
    /// The options it was made with.
    pub options: SimOptions,
    /// Global frame, in words.
    pub global_frame: String,
    /// Segments, in the model's order (pelvis, thigh, shank, foot).
    pub segments: Vec<SegmentTruth>,
    /// Joints (hip, knee, ankle).
    pub joints: Vec<JointTruth>,
    /// Lengths of the thigh (hip–knee) and shank (knee–ankle).
    pub segment_lengths: Vec<SegmentLength>,
    /// Marker dropouts, in the order they were drawn (they may overlap).
    pub gaps: Vec<Gap>,
}

impl Truth {
    /// Pose `(o, A)` of segment `seg` (index) in `frame`: global origin (m) and posture.
    /// `None` if out of range or not kept (`truth_per_frame = false`).
    pub fn pose(&self, seg: usize, frame: usize) -> Option<(Vector3<f64>, Matrix3<f64>)> {
        let s = self.segments.get(seg)?;
        let o = s.origin_m.get(frame)?;
        let r = s.rotation.get(frame)?;
        Some((Vector3::from(*o), Matrix3::from_fn(|i, j| r[i][j])))
    }

    /// Global position (m) in `frame` of the landmark under marker `name` (where the marker
    /// would be without artefact and noise).
    pub fn landmark(&self, name: &str, frame: usize) -> Option<Vector3<f64>> {
        let (si, m) = self
            .segments
            .iter()
            .enumerate()
            .find_map(|(i, s)| s.markers.iter().find(|m| m.name == name).map(|m| (i, m)))?;
        let (o, a) = self.pose(si, frame)?;
        Some(o + a * Vector3::from(m.local_m))
    }

    /// Whether marker `name` is inside one of the gaps in `frame`.
    pub fn in_gap(&self, name: &str, frame: usize) -> bool {
        self.gaps
            .iter()
            .any(|g| g.marker == name && (g.start..g.start + g.frames).contains(&frame))
    }
}

/// A simulated trial and its truth.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The trial: markers under the paper's names, metres, `units` = mm for writers.
    pub trial: Trial,
    /// What the trial was made from.
    pub truth: Truth,
}

/// Names, in trial order, of the simulated markers (those of `paper-right-leg`).
pub const MARKERS: [&str; 14] = [
    "r-ASIS", "l-ASIS", "r-PSIS", "l-PSIS", "GT", "LE", "ME", "TT", "HF", "LM", "MM", "CT", "MTP2",
    "MTP5",
];

const SEGMENTS: [&str; 4] = ["pelvis", "thigh", "shank", "foot"];

/// The constant geometry: markers per segment in the bone frames, and the joint offsets.
struct Body {
    /// `(segment index, name, bone-frame position)` per marker, in [`MARKERS`] order.
    markers: Vec<(usize, &'static str, Vector3<f64>)>,
    /// Hip centre in the pelvis frame.
    hip: Vector3<f64>,
    /// Knee centre in the thigh frame.
    knee: Vector3<f64>,
    /// Ankle centre in the shank frame.
    ankle: Vector3<f64>,
}

fn body() -> Body {
    let v = Vector3::new;
    // Pelvis: origin mid-ASIS.
    let r_asis = v(0.0, 0.0, 0.12);
    let l_asis = v(0.0, 0.0, -0.12);
    let r_psis = v(-0.15, 0.02, 0.045);
    let l_psis = v(-0.15, 0.02, -0.045);
    // Harrington et al. 2007, in mm, from pelvic width and depth in mm.
    let pw = (r_asis - l_asis).norm() * 1e3;
    let pd = ((r_psis + l_psis) / 2.0 - (r_asis + l_asis) / 2.0).norm() * 1e3;
    let hip = v(-0.24 * pd - 9.9, -0.30 * pw - 10.9, 0.33 * pw + 7.3) * 1e-3;
    let knee = v(0.0, -0.42, 0.0);
    let ankle = v(0.0, -0.42, 0.0);
    let markers = vec![
        (0, "r-ASIS", r_asis),
        (0, "l-ASIS", l_asis),
        (0, "r-PSIS", r_psis),
        (0, "l-PSIS", l_psis),
        (1, "GT", v(-0.005, -0.02, 0.08)),
        (1, "LE", knee + v(-0.004, 0.003, 0.047)),
        (1, "ME", knee + v(0.002, 0.006, -0.044)),
        (2, "TT", v(0.04, -0.075, 0.008)),
        (2, "HF", v(-0.005, -0.06, 0.042)),
        (2, "LM", ankle + v(-0.01, -0.008, 0.035)),
        (2, "MM", ankle + v(0.008, 0.006, -0.035)),
        (3, "CT", v(-0.06, -0.04, -0.003)),
        (3, "MTP2", v(0.14, -0.055, -0.012)),
        (3, "MTP5", v(0.115, -0.055, 0.035)),
    ];
    Body {
        markers,
        hip,
        knee,
        ankle,
    }
}

/// A periodic bump centred at phase `mu` (rad), 1 at its peak; `kappa` sets its narrowness.
fn bump(phi: f64, mu: f64, kappa: f64) -> f64 {
    (kappa * ((phi - mu).cos() - 1.0)).exp()
}

/// Joint angles (x-y-z Euler, rad) of `motion` at time `t` (s) of a trial of `duration` (s):
/// pelvis (relative to upright, facing +x), hip, knee, ankle.
fn motion_angles(motion: Motion, t: f64, duration: f64, cycle_s: f64) -> [[f64; 3]; 4] {
    let d = f64::to_radians;
    let tau = std::f64::consts::TAU;
    let u = if duration > 0.0 { t / duration } else { 0.0 };
    match motion {
        Motion::Walk => angles(tau * t / cycle_s),
        Motion::Static => [
            [0.0; 3],
            [0.0, 0.0, d(3.0)],
            [0.0, 0.0, -d(4.0)],
            [0.0, 0.0, d(2.0)],
        ],
        Motion::HipStar => {
            let rot = d(5.0) * (tau * 3.0 * u).sin();
            let hip = if u < 0.8 {
                let k = (u / 0.1).floor().min(7.0);
                let s = u / 0.1 - k;
                let a = (1.0 - (tau * s).cos()) / 2.0;
                let th = k * std::f64::consts::FRAC_PI_4;
                let flex = if th.cos() >= 0.0 { d(30.0) } else { d(20.0) };
                [d(25.0) * th.sin() * a, rot, flex * th.cos() * a]
            } else {
                let w = tau * (u - 0.8) / 0.2;
                let r = (w / 2.0).sin();
                [d(20.0) * w.sin() * r, rot, d(25.0) * w.cos() * r]
            };
            [[0.0; 3], hip, [0.0, 0.0, -d(10.0)], [0.0; 3]]
        }
        Motion::KneeFlexion => {
            let w = tau * 3.0 * u;
            [
                [0.0; 3],
                [0.0, 0.0, d(20.0)],
                [0.0, 0.0, -d(45.0) * (1.0 - w.cos())],
                [0.0, 0.0, d(10.0) * w.sin()],
            ]
        }
    }
}

/// Joint angles (x-y-z Euler, rad) at gait phase `phi`: pelvis (relative to upright, facing
/// +x), hip, knee, ankle.
fn angles(phi: f64) -> [[f64; 3]; 4] {
    let d = f64::to_radians;
    let tau = std::f64::consts::TAU;
    let pelvis = [
        d(4.0) * phi.sin(),
        d(5.0) * (phi + 1.2).sin(),
        d(2.0) * (2.0 * phi).sin(),
    ];
    let hip = [
        d(8.0) * (phi + 0.5).sin(),
        d(10.0) * (phi + 1.0).sin(),
        d(5.0) + d(25.0) * phi.cos(),
    ];
    let knee_flex =
        d(2.0) + d(14.0) * bump(phi, 0.15 * tau, 8.0) + d(58.0) * bump(phi, 0.72 * tau, 10.0);
    let knee = [
        d(3.0) * (phi + 0.8).sin(),
        d(6.0) * (phi + 2.0).sin(),
        -knee_flex,
    ];
    let ankle = [
        d(6.0) * (phi + 0.3).sin(),
        d(5.0) * (phi + 1.3).sin(),
        d(15.0) * (phi + 2.0).sin(),
    ];
    [pelvis, hip, knee, ankle]
}

/// A bone pose: global origin (m) and posture.
type Pose = (Vector3<f64>, Matrix3<f64>);

/// Bone poses at time `t` with the pelvis at height `z0` and the scene turned by `yaw`.
fn poses(
    b: &Body,
    t: f64,
    opts: &SimOptions,
    z0: f64,
    yaw: &Matrix3<f64>,
) -> ([Pose; 4], [[f64; 3]; 4]) {
    let phi = std::f64::consts::TAU * t / opts.cycle_s;
    let duration = opts.frames as f64 / opts.rate_hz;
    let ang = motion_angles(opts.motion, t, duration, opts.cycle_s);
    // Upright, facing +X: bone x = X, bone y = Z, bone z = -Y (the subject's right).
    let upright = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let o_p = yaw
        * match opts.motion {
            Motion::Walk => Vector3::new(
                opts.speed_m_s * t,
                0.02 * phi.sin(),
                z0 + 0.02 * (2.0 * phi).cos(),
            ),
            _ => Vector3::new(0.0, 0.0, z0),
        };
    let a_p = yaw * upright * xyz(ang[0]);
    let a_t = a_p * xyz(ang[1]);
    let o_t = o_p + a_p * b.hip;
    let a_s = a_t * xyz(ang[2]);
    let o_s = o_t + a_t * b.knee;
    let a_f = a_s * xyz(ang[3]);
    let o_f = o_s + a_s * b.ankle;
    ([(o_p, a_p), (o_t, a_t), (o_s, a_s), (o_f, a_f)], ang)
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn rows(a: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [
        [a[(0, 0)], a[(0, 1)], a[(0, 2)]],
        [a[(1, 0)], a[(1, 1)], a[(1, 2)]],
        [a[(2, 0)], a[(2, 1)], a[(2, 2)]],
    ]
}

/// A random unit vector (uniform on the sphere).
fn unit(r: &mut Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(r.normal(), r.normal(), r.normal());
        let n = v.norm();
        if n > 1e-6 {
            return v / n;
        }
    }
}

fn check(opts: &SimOptions) -> Result<(), SimError> {
    let bad = |m: String| Err(SimError::InvalidOption(m));
    if opts.frames == 0 {
        return bad("frames must be at least 1".into());
    }
    if !(opts.rate_hz.is_finite() && opts.rate_hz > 0.0) {
        return bad(format!(
            "rate must be a positive number of Hz, not {}",
            opts.rate_hz
        ));
    }
    if !(opts.noise_sd_m.is_finite() && opts.noise_sd_m >= 0.0) {
        return bad(format!("noise SD must be ≥ 0 m, not {}", opts.noise_sd_m));
    }
    if !(opts.artefact_m.is_finite() && opts.artefact_m >= 0.0) {
        return bad(format!(
            "artefact amplitude must be ≥ 0 m, not {}",
            opts.artefact_m
        ));
    }
    if opts.gaps > 0 && (opts.gap_frames == 0 || opts.gap_frames > opts.frames) {
        return bad(format!(
            "gap length must be between 1 and the number of frames ({}), not {}",
            opts.frames, opts.gap_frames
        ));
    }
    if !opts.yaw_deg.is_finite() {
        return bad(format!("yaw must be a finite angle, not {}", opts.yaw_deg));
    }
    if !opts.speed_m_s.is_finite() {
        return bad(format!("speed must be finite, not {}", opts.speed_m_s));
    }
    if !(opts.cycle_s.is_finite() && opts.cycle_s > 0.0) {
        return bad(format!(
            "gait cycle must be a positive duration, not {} s",
            opts.cycle_s
        ));
    }
    Ok(())
}

/// Streams of the seed, one per kind of randomness.
const STREAM_ARTEFACT: u64 = 1;
const STREAM_NOISE: u64 = 2;
const STREAM_GAPS: u64 = 3;

/// Simulates a walking trial of `paper-right-leg` (see the module documentation) and returns
/// it with its ground truth.
pub fn simulate(opts: &SimOptions) -> Result<Simulation, SimError> {
    check(opts)?;
    let b = body();
    let yaw = about_z(opts.yaw_deg.to_radians());
    let n = opts.frames;

    // Pelvis height: the lowest foot marker 12 mm above the floor over one cycle.
    let mut lowest = f64::INFINITY;
    let span = match opts.motion {
        Motion::Walk => opts.cycle_s,
        _ => n as f64 / opts.rate_hz,
    };
    for k in 0..400 {
        let t = span * k as f64 / 400.0;
        let (p, _) = poses(&b, t, opts, 0.0, &Matrix3::identity());
        for (seg, _, local) in b.markers.iter().filter(|m| m.0 == 3) {
            lowest = lowest.min((p[*seg].0 + p[*seg].1 * local).z);
        }
    }
    let z0 = 0.012 - lowest;

    // Artefact: per marker, two orthogonal directions and two phases.
    let mut ra = Rng::new(opts.seed, STREAM_ARTEFACT);
    let artefact: Vec<(Vector3<f64>, Vector3<f64>, f64, f64)> = b
        .markers
        .iter()
        .map(|_| {
            let u1 = unit(&mut ra);
            let w = unit(&mut ra);
            let mut u2 = w - u1 * u1.dot(&w);
            if u2.norm() < 1e-6 {
                u2 = u1.cross(&Vector3::x());
                if u2.norm() < 1e-6 {
                    u2 = u1.cross(&Vector3::y());
                }
            }
            let u2 = u2.normalize();
            let p1 = std::f64::consts::TAU * ra.uniform();
            let p2 = std::f64::consts::TAU * ra.uniform();
            (u1, u2, p1, p2)
        })
        .collect();

    // Gaps.
    let mut rg = Rng::new(opts.seed, STREAM_GAPS);
    let gaps: Vec<Gap> = (0..opts.gaps)
        .map(|_| {
            let m = rg.below(MARKERS.len() as u64) as usize;
            let start = rg.below((n - opts.gap_frames + 1) as u64) as usize;
            Gap {
                marker: MARKERS[m].to_string(),
                start,
                frames: opts.gap_frames,
            }
        })
        .collect();
    let mut missing = vec![false; n * MARKERS.len()];
    for g in &gaps {
        let m = MARKERS.iter().position(|x| *x == g.marker).unwrap_or(0);
        for f in g.start..g.start + g.frames {
            missing[f * MARKERS.len() + m] = true;
        }
    }

    let keep = opts.truth_per_frame;
    let mut seg_truth: Vec<SegmentTruth> = SEGMENTS
        .iter()
        .enumerate()
        .map(|(si, name)| SegmentTruth {
            name: name.to_string(),
            markers: b
                .markers
                .iter()
                .filter(|m| m.0 == si)
                .map(|(_, n, p)| MarkerTruth {
                    name: n.to_string(),
                    local_m: arr(p),
                })
                .collect(),
            origin_m: Vec::with_capacity(if keep { n } else { 0 }),
            rotation: Vec::with_capacity(if keep { n } else { 0 }),
        })
        .collect();
    let joint_defs = [
        ("hip", 0usize, b.hip),
        ("knee", 1, b.knee),
        ("ankle", 2, b.ankle),
    ];
    let mut joint_truth: Vec<JointTruth> = joint_defs
        .iter()
        .map(|(name, p, local)| JointTruth {
            name: name.to_string(),
            parent: SEGMENTS[*p].to_string(),
            child: SEGMENTS[p + 1].to_string(),
            in_parent_m: arr(local),
            in_child_m: [0.0; 3],
            centre_m: Vec::with_capacity(if keep { n } else { 0 }),
            angles_rad: Vec::with_capacity(if keep { n } else { 0 }),
        })
        .collect();

    let mut rn = Rng::new(opts.seed, STREAM_NOISE);
    let sd = opts.noise_sd_m;
    let a = opts.artefact_m;
    let mut xyz_out: Vec<[f64; 3]> = Vec::with_capacity(n * MARKERS.len());
    for f in 0..n {
        let t = f as f64 / opts.rate_hz;
        let phi = std::f64::consts::TAU * t / opts.cycle_s;
        let (p, ang) = poses(&b, t, opts, z0, &yaw);
        for (k, (seg, _, local)) in b.markers.iter().enumerate() {
            let (o, rot) = &p[*seg];
            let mut local = *local;
            if a > 0.0 {
                let (u1, u2, p1, p2) = &artefact[k];
                local += (u1 * (0.8 * (phi + p1).sin()) + u2 * (0.6 * (2.0 * phi + p2).sin())) * a;
            }
            let mut g = o + rot * local;
            if sd > 0.0 {
                g += Vector3::new(rn.normal(), rn.normal(), rn.normal()) * sd;
            }
            xyz_out.push(if missing[f * MARKERS.len() + k] {
                [f64::NAN; 3]
            } else {
                arr(&g)
            });
        }
        if keep {
            for (si, s) in seg_truth.iter_mut().enumerate() {
                s.origin_m.push(arr(&p[si].0));
                s.rotation.push(rows(&p[si].1));
            }
            for (ji, j) in joint_truth.iter_mut().enumerate() {
                let (o, rot) = &p[ji];
                j.centre_m.push(arr(&(o + rot * joint_defs[ji].2)));
                j.angles_rad.push(ang[ji + 1]);
            }
        }
    }
    let labels: Vec<String> = MARKERS.iter().map(|s| s.to_string()).collect();
    let markers = Markers::from_raw_metres(labels, n, xyz_out)
        .map_err(|e| SimError::InvalidOption(format!("{n} frames: {e}")))?;
    let mut trial = Trial::from_markers(markers, opts.rate_hz);
    trial.source = match opts.motion {
        Motion::Walk => format!("simulated paper-right-leg (seed {})", opts.seed),
        m => format!(
            "simulated paper-right-leg {} (seed {})",
            m.as_str(),
            opts.seed
        ),
    };

    let segment_lengths = vec![
        SegmentLength {
            segment: "thigh".into(),
            proximal: "hip".into(),
            distal: "knee".into(),
            length_m: b.knee.norm(),
        },
        SegmentLength {
            segment: "shank".into(),
            proximal: "knee".into(),
            distal: "ankle".into(),
            length_m: b.ankle.norm(),
        },
    ];
    let truth = Truth {
        model: "paper-right-leg".into(),
        options: opts.clone(),
        global_frame: format!(
            "metres; at yaw 0: X walking direction, Y left, Z up, floor Z = 0; turned by {} deg about Z",
            opts.yaw_deg
        ),
        segments: seg_truth,
        joints: joint_truth,
        segment_lengths,
        gaps,
    };
    Ok(Simulation { trial, truth })
}

#[cfg(test)]
mod tests {
    use super::*;
    use linkfit_data::model::builtin;

    #[test]
    fn markers_are_those_of_the_builtin_model_on_the_same_segments() {
        let m = builtin::paper_right_leg();
        let b = body();
        let model_markers: Vec<&str> = m
            .segments
            .iter()
            .flat_map(|s| s.markers.iter().map(|x| x.as_str()))
            .collect();
        assert_eq!(model_markers, MARKERS.to_vec());
        for (seg, name, _) in &b.markers {
            assert_eq!(m.segment_of_marker(name), Some(*seg), "{name}");
            assert_eq!(m.segments[*seg].name, SEGMENTS[*seg]);
        }
        for (j, (name, p)) in m.joints.iter().zip([("hip", 0), ("knee", 1), ("ankle", 2)]) {
            assert_eq!((j.name.as_str(), j.parent, j.child), (name, p, p + 1));
        }
    }

    #[test]
    fn harrington_hip_is_where_the_paper_issue_puts_it() {
        // About 3 cm medial, 8 cm below and 4-5 cm posterior of r-ASIS.
        let b = body();
        let d = b.hip - b.markers[0].2;
        assert!((-0.05..=-0.04).contains(&d.x), "{d}");
        assert!((-0.09..=-0.075).contains(&d.y), "{d}");
        assert!((-0.04..=-0.025).contains(&d.z), "{d}");
    }

    #[test]
    fn pelvis_triad_is_the_fragile_one() {
        let b = body();
        let (a, l) = (b.markers[0].2, b.markers[1].2);
        let c = (b.markers[2].2 + b.markers[3].2) / 2.0;
        let (la, lb, lc) = ((l - c).norm(), (a - c).norm(), (a - l).norm());
        let inc = (a * la + l * lb + c * lc) / (la + lb + lc);
        let d = (inc - (a + l + c) / 3.0).norm();
        assert!((0.006..0.009).contains(&d), "{d}");
    }

    #[test]
    fn euler_angles_compose_as_documented() {
        // Rx(a) Ry(b) Rz(c) applied to the z axis: the third column.
        let (a, b, c) = (0.3, -0.2, 0.7);
        let m = xyz([a, b, c]);
        let col = m.column(2);
        let expect = Vector3::new(b.sin(), -a.sin() * b.cos(), a.cos() * b.cos());
        assert!((col - expect).norm() < 1e-15);
        assert!((m.transpose() * m - Matrix3::identity()).norm() < 1e-15);
    }

    #[test]
    fn bad_options_are_errors() {
        for o in [
            SimOptions {
                frames: 0,
                ..Default::default()
            },
            SimOptions {
                rate_hz: 0.0,
                ..Default::default()
            },
            SimOptions {
                rate_hz: f64::NAN,
                ..Default::default()
            },
            SimOptions {
                noise_sd_m: -1.0,
                ..Default::default()
            },
            SimOptions {
                artefact_m: f64::INFINITY,
                ..Default::default()
            },
            SimOptions {
                gaps: 1,
                gap_frames: 0,
                ..Default::default()
            },
            SimOptions {
                gaps: 1,
                frames: 10,
                gap_frames: 11,
                ..Default::default()
            },
            SimOptions {
                cycle_s: 0.0,
                ..Default::default()
            },
        ] {
            assert!(simulate(&o).is_err(), "{o:?}");
        }
    }
}
