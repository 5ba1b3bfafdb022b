//! Simulated contact: the walking leg of [`super::simulate`] stepping on force platforms with a
//! prescribed ground reaction, and a subject standing still on two platforms — with the joint
//! moments that these loads and the body's own motion require, computed here independently of
//! the inverse-dynamics code (`crate::dynamics`), so that it can be checked against them.
//!
//! # The walk ([`simulate_contact`])
//! The right leg of [`super::simulate`], with masses: the segments have the inertial parameters
//! that the built-in `paper-right-leg` declares (de Leva 1996 men's thigh from the hip to the
//! knee centre and shank from the knee to the ankle centre; Dempster/Winter foot from the ankle
//! centre to MTP2), for a body of [`ContactOptions::body_mass_kg`], their principal axes along
//! the segment's line and its anatomical z axis made orthogonal to it (docs/method.md's frames from
//! the true landmarks). Its kinematics are evaluated here in closed form, with exact first and
//! second time derivatives (forward-mode differentiation of the same motion formulas), and
//! checked against the walk's own poses.
//!
//! Each [`PlateSpec`] puts a platform (0.6 m along the walking direction × 0.4 m, its surface
//! on the floor) under the `stance`-th right stance (stance k: phase `k ≤ t / cycle ≤ k + 0.6`),
//! centred on the stance's mean centre of pressure. During the stance (`s` from 0 to 1) the
//! ground reaction is prescribed, with `W` the body weight:
//! vertical `W (0.12 + sin πs + 0.2 sin 3πs)`, antero-posterior `−0.18 W sin 2πs`,
//! medio-lateral `0.04 W sin πs` (to the left), free moment `3 sin 2πs` N·m about the vertical,
//! centre of pressure on the floor under the foot's heel–toe line (CT to mid(MTP2, MTP5)),
//! moving from the heel (s = 0) to the toe (s = 1). It is written into the platform's analog
//! channels as its type stores it (types 1–4; channels are the reaction on the subject in plate
//! axes, N and N·mm; type 2 and 4 with an `ORIGIN` stored z-positive as Qualisys and Vicon do,
//! type 4 through a full calibration matrix, type 3 through the eight Kistler channels), sampled
//! at [`ContactOptions::analog_per_frame`] × the point rate, with optional white noise and a DC
//! offset (with `FORCE_PLATFORM:ZERO` over the first 20 frames).
//!
//! The truth ([`ContactTruth`]) holds the ground reaction per frame, the segments' inertial
//! parameters in their bone frames, their exact states, and per joint the force and moment that
//! the proximal segment exerts on the distal one (lab frame, about the joint centre), from the
//! balance of the whole distal subsystem D (not link by link):
//!
//! ```text
//! F_j = Σ_D m_i (a_i − g) − F_grf
//! M_j = Σ_D [I_i α_i + ω_i × I_i ω_i + (c_i − r_j) × m_i (a_i − g)] − (P − r_j) × F_grf − T n
//! ```
//!
//! # Standing ([`simulate_standing`])
//! Both legs of `paper-lower-body` standing still, feet flat on two type-2 platforms; the
//! platforms carry the whole body weight (55 % on the right), centres of pressure at 40 % of
//! each foot's heel–toe line, no free moment. The truth is the static solution.

use nalgebra::{Matrix3, Vector3};

use super::{simulate, Rng, SimError, SimOptions, Simulation};
use crate::estimate::euler::{rx, ry, rz};
use linkfit_data::trial::{Analog, AnalogChannel, ForcePlatform, Markers, Trial};

/// Standard gravity (m/s²).
const G: f64 = 9.80665;

/// A ground reaction at an instant: force on the subject (N), centre of pressure (m) and free
/// moment about the vertical (N·m), lab frame.
type Load = (Vector3<f64>, Vector3<f64>, f64);

/// A value with its first and second time derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
struct J {
    v: f64,
    d: f64,
    dd: f64,
}

impl J {
    fn c(v: f64) -> J {
        J { v, d: 0.0, dd: 0.0 }
    }
    fn sin(self) -> J {
        let (s, c) = self.v.sin_cos();
        J {
            v: s,
            d: c * self.d,
            dd: -s * self.d * self.d + c * self.dd,
        }
    }
    fn cos(self) -> J {
        let (s, c) = self.v.sin_cos();
        J {
            v: c,
            d: -s * self.d,
            dd: -c * self.d * self.d - s * self.dd,
        }
    }
    fn exp(self) -> J {
        let e = self.v.exp();
        J {
            v: e,
            d: e * self.d,
            dd: e * (self.d * self.d + self.dd),
        }
    }
    fn k(self, k: f64) -> J {
        J {
            v: self.v * k,
            d: self.d * k,
            dd: self.dd * k,
        }
    }
}

impl std::ops::Add for J {
    type Output = J;
    fn add(self, o: J) -> J {
        J {
            v: self.v + o.v,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
}

impl std::ops::Sub for J {
    type Output = J;
    fn sub(self, o: J) -> J {
        self + o.k(-1.0)
    }
}

impl std::ops::Mul for J {
    type Output = J;
    fn mul(self, o: J) -> J {
        J {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
            dd: self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd,
        }
    }
}

/// A rotation (or any matrix) with its first and second time derivatives.
#[derive(Debug, Clone, Copy)]
struct MJ {
    v: Matrix3<f64>,
    d: Matrix3<f64>,
    dd: Matrix3<f64>,
}

impl MJ {
    fn c(v: Matrix3<f64>) -> MJ {
        MJ {
            v,
            d: Matrix3::zeros(),
            dd: Matrix3::zeros(),
        }
    }
    fn mul(&self, o: &MJ) -> MJ {
        MJ {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
            dd: self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd,
        }
    }
    fn apply(&self, x: &Vector3<f64>) -> VJ {
        VJ {
            v: self.v * x,
            d: self.d * x,
            dd: self.dd * x,
        }
    }
}

/// A vector with its first and second time derivatives.
#[derive(Debug, Clone, Copy)]
struct VJ {
    v: Vector3<f64>,
    d: Vector3<f64>,
    dd: Vector3<f64>,
}

impl VJ {
    fn add(&self, o: &VJ) -> VJ {
        VJ {
            v: self.v + o.v,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
}

/// `R(a)` about axis `k` (0 x, 1 y, 2 z) with derivatives: `Ṙ = R [e_k]× ȧ`,
/// `R̈ = R ([e_k]× ä + [e_k]×² ȧ²)`.
fn rot(k: usize, a: J) -> MJ {
    let r = match k {
        0 => rx(a.v),
        1 => ry(a.v),
        _ => rz(a.v),
    };
    let mut e = Vector3::zeros();
    e[k] = 1.0;
    let s = e.cross_matrix();
    MJ {
        v: r,
        d: r * s * a.d,
        dd: r * (s * a.dd + s * s * (a.d * a.d)),
    }
}

fn xyz(a: [J; 3]) -> MJ {
    rot(0, a[0]).mul(&rot(1, a[1])).mul(&rot(2, a[2]))
}

fn bump(phi: J, mu: f64, kappa: f64) -> J {
    ((phi - J::c(mu)).cos() - J::c(1.0)).k(kappa).exp()
}

/// The walk's joint angles at phase `phi` (the formulas of [`super::simulate`]).
fn angles(phi: J) -> [[J; 3]; 4] {
    let d = f64::to_radians;
    let tau = std::f64::consts::TAU;
    let s = |a: f64, p: f64| (phi + J::c(p)).sin().k(a);
    let pelvis = [s(d(4.0), 0.0), s(d(5.0), 1.2), (phi.k(2.0)).sin().k(d(2.0))];
    let hip = [
        s(d(8.0), 0.5),
        s(d(10.0), 1.0),
        J::c(d(5.0)) + phi.cos().k(d(25.0)),
    ];
    let knee_flex = J::c(d(2.0))
        + bump(phi, 0.15 * tau, 8.0).k(d(14.0))
        + bump(phi, 0.72 * tau, 10.0).k(d(58.0));
    let knee = [s(d(3.0), 0.8), s(d(6.0), 2.0), knee_flex.k(-1.0)];
    let ankle = [s(d(6.0), 0.3), s(d(5.0), 1.3), s(d(15.0), 2.0)];
    [pelvis, hip, knee, ankle]
}

/// Exact bone kinematics of the walk at time `t`: per segment (pelvis, thigh, shank, foot) the
/// origin and posture with derivatives.
struct Walk {
    opts: SimOptions,
    z0: f64,
    hip: Vector3<f64>,
    knee: Vector3<f64>,
    ankle: Vector3<f64>,
}

impl Walk {
    fn bones(&self, t: f64) -> [(VJ, MJ); 4] {
        let o = &self.opts;
        let tt = J {
            v: t,
            d: 1.0,
            dd: 0.0,
        };
        let phi = tt.k(std::f64::consts::TAU / o.cycle_s);
        let ang = angles(phi);
        let yaw = MJ::c(rz(o.yaw_deg.to_radians()));
        let upright = MJ::c(Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0));
        let x = tt.k(o.speed_m_s);
        let y = phi.sin().k(0.02);
        let z = J::c(self.z0) + phi.k(2.0).cos().k(0.02);
        let o_local = VJ {
            v: Vector3::new(x.v, y.v, z.v),
            d: Vector3::new(x.d, y.d, z.d),
            dd: Vector3::new(x.dd, y.dd, z.dd),
        };
        let o_p = VJ {
            v: yaw.v * o_local.v,
            d: yaw.v * o_local.d,
            dd: yaw.v * o_local.dd,
        };
        let a_p = yaw.mul(&upright).mul(&xyz(ang[0]));
        let a_t = a_p.mul(&xyz(ang[1]));
        let o_t = o_p.add(&a_p.apply(&self.hip));
        let a_s = a_t.mul(&xyz(ang[2]));
        let o_s = o_t.add(&a_t.apply(&self.knee));
        let a_f = a_s.mul(&xyz(ang[3]));
        let o_f = o_s.add(&a_s.apply(&self.ankle));
        [(o_p, a_p), (o_t, a_t), (o_s, a_s), (o_f, a_f)]
    }
}

/// A segment's inertial parameters in its bone frame.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InertiaTruth {
    /// Segment name.
    pub segment: String,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass in the bone frame (m).
    pub com_m: [f64; 3],
    /// Inertia tensor about the centre of mass in the bone frame (kg·m²), row-major.
    pub inertia_kg_m2: [[f64; 3]; 3],
}

impl InertiaTruth {
    fn tensor(&self) -> Matrix3<f64> {
        Matrix3::from_fn(|i, j| self.inertia_kg_m2[i][j])
    }
}

/// Exact state of a segment (lab frame): the bone frame's posture, centre of mass and its
/// acceleration, angular velocity and acceleration.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StateTruth {
    /// Posture, row-major.
    pub rotation: [[f64; 3]; 3],
    /// Bone origin (m).
    pub origin_m: [f64; 3],
    /// Centre of mass (m).
    pub com_m: [f64; 3],
    /// Centre of mass acceleration (m/s²).
    pub com_acc_m_s2: [f64; 3],
    /// Angular velocity (rad/s).
    pub omega_rad_s: [f64; 3],
    /// Angular acceleration (rad/s²).
    pub alpha_rad_s2: [f64; 3],
}

/// A simulated platform.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PlateTruth {
    /// Its C3D type.
    pub kind: i32,
    /// Corners c1…c4 (m, lab), as written.
    pub corners: [[f64; 3]; 4],
    /// The stance it is under (walk), or the foot it carries (standing).
    pub label: String,
    /// The ground reaction force on the subject (N, lab) per frame (zero when unloaded).
    pub force_n: Vec<[f64; 3]>,
    /// The centre of pressure (m, lab) per frame, `None` when unloaded.
    pub cop_m: Vec<Option<[f64; 3]>>,
    /// The free moment about the upward vertical (N·m) per frame, `None` when unloaded.
    pub free_moment_nm: Vec<Option<f64>>,
}

/// The joint loads the motion and the prescribed ground reactions require.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct JointLoadTruth {
    /// Joint name.
    pub joint: String,
    /// Force on the distal segment from the proximal one (N, lab) per frame.
    pub force_n: Vec<[f64; 3]>,
    /// Moment about the joint centre on the distal segment from the proximal one (N·m, lab)
    /// per frame.
    pub moment_nm: Vec<[f64; 3]>,
}

/// The truth of a simulation with contact (see the module documentation).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ContactTruth {
    /// Body mass (kg).
    pub body_mass_kg: f64,
    /// Gravity (m/s², lab).
    pub gravity_m_s2: [f64; 3],
    /// Segments' inertial parameters, in the model's order.
    pub inertia: Vec<InertiaTruth>,
    /// Per segment, per frame, the exact state.
    pub states: Vec<Vec<StateTruth>>,
    /// Per joint, its centre per frame (m, lab).
    pub joint_centres_m: Vec<Vec<[f64; 3]>>,
    /// The platforms and their loads.
    pub plates: Vec<PlateTruth>,
    /// Per joint, the loads.
    pub joints: Vec<JointLoadTruth>,
}

/// A platform of a simulated walk: its type and the right stance (1, 2, …; stance k starts at
/// `t = k · cycle`) it is under.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PlateSpec {
    /// C3D type, 1 to 4.
    pub kind: i32,
    /// Which right stance.
    pub stance: usize,
}

/// Options of [`simulate_contact`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ContactOptions {
    /// The walk.
    pub walk: SimOptions,
    /// Body mass (kg).
    pub body_mass_kg: f64,
    /// The platforms (default: a type 2 under stance 1 and a type 4 under stance 2).
    pub plates: Vec<PlateSpec>,
    /// Analog samples per frame.
    pub analog_per_frame: usize,
    /// Standard deviation of white noise on each force channel (N; moment channels get it
    /// × 0.1 m).
    pub channel_noise_n: f64,
    /// A DC offset added to every force channel (N; moment channels × 0.1 m), removed by the
    /// `FORCE_PLATFORM:ZERO` baseline over the first 20 frames.
    pub channel_offset_n: f64,
}

impl Default for ContactOptions {
    fn default() -> Self {
        ContactOptions {
            walk: SimOptions::default(),
            body_mass_kg: 75.0,
            plates: vec![
                PlateSpec { kind: 2, stance: 1 },
                PlateSpec { kind: 4, stance: 2 },
            ],
            analog_per_frame: 4,
            channel_noise_n: 0.0,
            channel_offset_n: 0.0,
        }
    }
}

/// A simulated walk with contact: the trial (markers, analog channels, platforms), the walk's
/// truth and the contact's.
#[derive(Debug, Clone)]
pub struct ContactSimulation {
    /// The trial.
    pub trial: Trial,
    /// The walk's truth (poses, markers, centres…).
    pub walk: super::Truth,
    /// The contact's truth.
    pub contact: ContactTruth,
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn rows(a: &Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| a[(i, j)]))
}

fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// de Leva / Dempster parameters in a bone frame: mass fraction, COM fraction from `from`,
/// radii (sagittal, transverse, longitudinal) and the anatomical z direction (bone frame).
#[allow(clippy::too_many_arguments)]
fn table_inertia(
    name: &str,
    body_mass: f64,
    fraction: f64,
    com: f64,
    r: [f64; 3],
    from: Vector3<f64>,
    to: Vector3<f64>,
    anat_z: Vector3<f64>,
) -> InertiaTruth {
    let l = (to - from).norm();
    let u = (to - from) / l;
    let w = (anat_z - u * u.dot(&anat_z)).normalize();
    let v = u.cross(&w);
    let m = fraction * body_mass;
    let i = (w * w.transpose() * (r[0] * r[0])
        + v * v.transpose() * (r[1] * r[1])
        + u * u.transpose() * (r[2] * r[2]))
        * (m * l * l);
    InertiaTruth {
        segment: name.to_string(),
        mass_kg: m,
        com_m: arr(&(from + (to - from) * com)),
        inertia_kg_m2: rows(&i),
    }
}

/// The inertial parameters of the walk's thigh, shank and foot (bone frames) as
/// `paper-right-leg` declares them; the pelvis has none.
fn leg_inertia(walk: &super::Truth, body_mass: f64) -> Vec<InertiaTruth> {
    let marker = |s: usize, n: &str| -> Vector3<f64> {
        walk.segments[s]
            .markers
            .iter()
            .find(|m| m.name == n)
            .map(|m| Vector3::from(m.local_m))
            .unwrap_or_else(Vector3::zeros)
    };
    let knee = Vector3::from(walk.joints[1].in_parent_m);
    let ankle = Vector3::from(walk.joints[2].in_parent_m);
    // Anatomical z axes (docs/method.md's table): thigh orth(LE − ME) to y = HJC − mid(LE, ME),
    // shank orth(LM − MM) to y = KJC − mid(LM, MM), foot orth(MTP5 − MTP2) to
    // x = mid(MTP2, MTP5) − CT.
    let orth = |v: Vector3<f64>, axis: Vector3<f64>| {
        let a = axis.normalize();
        (v - a * a.dot(&v)).normalize()
    };
    let (le, me) = (marker(1, "LE"), marker(1, "ME"));
    let thigh_z = orth(le - me, -(le + me) / 2.0);
    let (lm, mm) = (marker(2, "LM"), marker(2, "MM"));
    let shank_z = orth(lm - mm, -(lm + mm) / 2.0);
    let (ct, m2, m5) = (marker(3, "CT"), marker(3, "MTP2"), marker(3, "MTP5"));
    let foot_z = orth(m5 - m2, (m2 + m5) / 2.0 - ct);
    let _ = ankle;
    let foot_dw = 0.475;
    vec![
        InertiaTruth {
            segment: "pelvis".into(),
            mass_kg: 0.0,
            com_m: [0.0; 3],
            inertia_kg_m2: [[0.0; 3]; 3],
        },
        table_inertia(
            "thigh",
            body_mass,
            0.1416,
            0.4095,
            [0.329, 0.329, 0.149],
            Vector3::zeros(),
            knee,
            thigh_z,
        ),
        table_inertia(
            "shank",
            body_mass,
            0.0433,
            0.4395,
            [0.251, 0.246, 0.102],
            Vector3::zeros(),
            Vector3::from(walk.joints[2].in_parent_m),
            shank_z,
        ),
        table_inertia(
            "foot",
            body_mass,
            0.0145,
            0.5,
            [foot_dw, foot_dw * 0.245 / 0.257, foot_dw * 0.124 / 0.257],
            Vector3::zeros(),
            m2,
            foot_z,
        ),
    ]
}

/// How a platform stores a load, and the inverse: channel values (N; N·mm; mm) from the ground
/// reaction on the subject `f`, its centre of pressure `p` and free moment `tz` (about the
/// upward vertical), in the lab.
struct Encoder {
    kind: i32,
    centre: Vector3<f64>,
    axes: Matrix3<f64>,
    /// The true vector from the sensor origin to the surface centre (plate axes, m).
    r: Vector3<f64>,
    /// Type 3: a, b, az0 (m).
    ab: [f64; 3],
    /// Type 4: the calibration matrix and its inverse.
    cal: nalgebra::Matrix6<f64>,
    cal_inv: nalgebra::Matrix6<f64>,
}

impl Encoder {
    fn new(kind: i32, centre: Vector3<f64>, axes: Matrix3<f64>) -> Encoder {
        let mut cal = nalgebra::Matrix6::identity();
        for i in 0..6 {
            for j in 0..6 {
                cal[(i, j)] = if i == j {
                    [500.0, 510.0, 1000.0, 740.0, 735.0, 390.0][i]
                } else {
                    // Cross-talk, a few per cent.
                    5.0 * ((i * 7 + j * 3) % 5) as f64 - 8.0
                };
            }
        }
        let cal_inv = cal
            .try_inverse()
            .unwrap_or_else(nalgebra::Matrix6::identity);
        Encoder {
            kind,
            centre,
            axes,
            r: Vector3::new(0.0015, -0.0008, -0.036),
            ab: [0.21, 0.13, -0.045],
            cal,
            cal_inv,
        }
    }

    /// `ORIGIN` as stored (m, plate axes).
    fn origin(&self) -> [f64; 3] {
        match self.kind {
            2 | 4 => arr(&-self.r), // z-positive, the calibration sheet's sign
            3 => [self.ab[0], self.ab[1], -self.ab[2]],
            _ => [0.0, 0.0, 0.0],
        }
    }

    fn channels(&self, f: &Vector3<f64>, p: &Vector3<f64>, tz: f64) -> Vec<f64> {
        let rt = self.axes.transpose();
        let fp = rt * f; // the reaction on the subject, plate axes
        let d = rt * (p - self.centre);
        let d = Vector3::new(d.x, d.y, 0.0);
        // Free moment about the upward vertical = −plate z.
        let ms = d.cross(&fp) + Vector3::new(0.0, 0.0, -tz);
        let mm = 1e3; // N·m → N·mm
        match self.kind {
            1 => vec![fp.x, fp.y, fp.z, d.x * 1e3, d.y * 1e3, -tz * mm],
            2 => {
                let mo = ms - fp.cross(&self.r);
                vec![fp.x, fp.y, fp.z, mo.x * mm, mo.y * mm, mo.z * mm]
            }
            4 => {
                let mo = ms - fp.cross(&self.r);
                let out = nalgebra::Vector6::new(fp.x, fp.y, fp.z, mo.x * mm, mo.y * mm, mo.z * mm);
                (self.cal_inv * out).iter().copied().collect()
            }
            _ => {
                let [a, b, az0] = self.ab;
                let m0 = ms - fp.cross(&Vector3::new(0.0, 0.0, az0));
                // Shear: split Fx, Fy and Mz evenly between the two terms of Mz.
                let dx = m0.z / (2.0 * b); // fx34 − fx12
                let dy = m0.z / (2.0 * a); // fy14 − fy23
                let fx12 = (fp.x - dx) / 2.0;
                let fx34 = (fp.x + dx) / 2.0;
                let fy14 = (fp.y + dy) / 2.0;
                let fy23 = (fp.y - dy) / 2.0;
                // Vertical: sum Fz, Mx = b (1 + 2 − 3 − 4), My = a (−1 + 2 + 3 − 4), and no
                // twist (1 − 2 + 3 − 4 = 0).
                let (s, p1, p2) = (fp.z, m0.x / b, m0.y / a);
                let fz1 = (s + p1 - p2) / 4.0;
                let fz2 = (s + p1 + p2) / 4.0;
                let fz3 = (s - p1 + p2) / 4.0;
                let fz4 = (s - p1 - p2) / 4.0;
                vec![fx12, fx34, fy14, fy23, fz1, fz2, fz3, fz4]
            }
        }
    }

    fn units(&self) -> Vec<&'static str> {
        match self.kind {
            1 => vec!["N", "N", "N", "mm", "mm", "Nmm"],
            2 => vec!["N", "N", "N", "Nmm", "Nmm", "Nmm"],
            4 => vec!["V"; 6],
            _ => vec!["N"; 8],
        }
    }

    /// A DC offset per channel in the channel's units, for `offset_n`.
    fn offset(&self, offset_n: f64, k: usize) -> f64 {
        match (self.kind, k) {
            (1, 3) | (1, 4) => 0.0,
            (1, 5) | (2, 3..=5) => offset_n * 100.0,
            (4, _) => offset_n / 500.0,
            _ => offset_n,
        }
    }

    fn noise_scale(&self, k: usize) -> f64 {
        match (self.kind, k) {
            (1, 3) | (1, 4) => 0.0,
            (1, 5) | (2, 3..=5) => 100.0,
            (4, _) => 1.0 / 500.0,
            _ => 1.0,
        }
    }
}

/// Corners c1…c4 (lab) of a plate of half sizes `hx` (along the plate x) and `hy` centred at
/// `c` with plate axes `axes`.
fn corners(c: &Vector3<f64>, axes: &Matrix3<f64>, hx: f64, hy: f64) -> [[f64; 3]; 4] {
    let x = axes.column(0).into_owned();
    let y = axes.column(1).into_owned();
    [
        arr(&(c + x * hx + y * hy)),
        arr(&(c - x * hx + y * hy)),
        arr(&(c - x * hx - y * hy)),
        arr(&(c + x * hx - y * hy)),
    ]
}

/// Adds the analog channels and platform of one encoder to a trial being built.
#[allow(clippy::too_many_arguments)]
fn add_plate(
    channels: &mut Vec<AnalogChannel>,
    platforms: &mut Vec<ForcePlatform>,
    enc: &Encoder,
    corners: [[f64; 3]; 4],
    loads: &dyn Fn(f64) -> Option<Load>,
    n_samples: usize,
    analog_rate: f64,
    noise: &mut Rng,
    noise_n: f64,
    offset_n: f64,
) {
    let units = enc.units();
    let k = units.len();
    let mut values = vec![Vec::with_capacity(n_samples); k];
    for i in 0..n_samples {
        let t = i as f64 / analog_rate;
        let v = match loads(t) {
            Some((f, p, tz)) => enc.channels(&f, &p, tz),
            None => vec![0.0; k],
        };
        for (c, x) in v.into_iter().enumerate() {
            let n = if noise_n > 0.0 {
                noise.normal() * noise_n * enc.noise_scale(c)
            } else {
                0.0
            };
            values[c].push(x + enc.offset(offset_n, c) + n);
        }
    }
    let first = channels.len();
    let p = platforms.len() + 1;
    for (c, (v, u)) in values.into_iter().zip(units).enumerate() {
        channels.push(AnalogChannel {
            label: format!("FP{p}_{}", c + 1),
            unit: u.to_string(),
            description: format!("simulated type-{} platform {p}", enc.kind),
            values: v,
        });
    }
    platforms.push(ForcePlatform {
        kind: enc.kind,
        corners,
        origin: enc.origin(),
        channels: (first..first + k).map(Some).collect(),
        cal_matrix: (enc.kind == 4).then(|| enc.cal.as_slice().to_vec()),
        zero: (offset_n != 0.0).then_some([1, 20]),
    });
}

/// Simulates the walk with contact (see the module documentation).
pub fn simulate_contact(opts: &ContactOptions) -> Result<ContactSimulation, SimError> {
    let bad = |m: String| Err(SimError::InvalidOption(m));
    if !(opts.body_mass_kg.is_finite() && opts.body_mass_kg > 1.0) {
        return bad(format!(
            "body mass must be a positive number of kg, not {}",
            opts.body_mass_kg
        ));
    }
    if opts.analog_per_frame == 0 || opts.analog_per_frame > 100 {
        return bad(format!(
            "analog samples per frame must be 1 to 100, not {}",
            opts.analog_per_frame
        ));
    }
    if !(opts.channel_noise_n.is_finite()
        && opts.channel_noise_n >= 0.0
        && opts.channel_offset_n.is_finite())
    {
        return bad("channel noise and offset must be finite (noise ≥ 0)".into());
    }
    // With `walk.truth_per_frame = false` (long trials), the per-frame truth (states, loads)
    // is left empty; the trial is the same.
    let keep = opts.walk.truth_per_frame;
    let Simulation { mut trial, truth } = simulate(&opts.walk)?;
    let first_pose = simulate(&SimOptions {
        frames: 1,
        truth_per_frame: true,
        gaps: 0,
        ..opts.walk.clone()
    })?
    .truth;
    let wo = &opts.walk;
    let n = wo.frames;
    let rate = wo.rate_hz;
    let t_end = n as f64 / rate;
    for p in &opts.plates {
        if !(1..=4).contains(&p.kind) {
            return bad(format!("plate type {} is not 1 to 4", p.kind));
        }
        let t0 = p.stance as f64 * wo.cycle_s;
        if p.stance == 0 || t0 + 0.6 * wo.cycle_s >= t_end {
            return bad(format!(
                "stance {} (from {t0:.2} s) does not lie within the trial's {t_end:.2} s",
                p.stance
            ));
        }
    }
    let walk = Walk {
        opts: wo.clone(),
        z0: first_pose.segments[0].origin_m[0][2] - 0.02,
        hip: Vector3::from(truth.joints[0].in_parent_m),
        knee: Vector3::from(truth.joints[1].in_parent_m),
        ankle: Vector3::from(truth.joints[2].in_parent_m),
    };
    let inertia = leg_inertia(&truth, opts.body_mass_kg);
    let weight = opts.body_mass_kg * G;
    let yaw = rz(wo.yaw_deg.to_radians());
    let forward = yaw * Vector3::x();
    let left = yaw * Vector3::y();
    let up = Vector3::z();
    let foot_point = |t: f64, s: f64| -> Vector3<f64> {
        let b = walk.bones(t);
        let (o, a) = (b[3].0.v, b[3].1.v);
        let m = |name: &str| {
            truth.segments[3]
                .markers
                .iter()
                .find(|m| m.name == name)
                .map(|m| Vector3::from(m.local_m))
                .unwrap_or_else(Vector3::zeros)
        };
        let heel = m("CT");
        let toe = (m("MTP2") + m("MTP5")) / 2.0;
        let p = o + a * (heel + (toe - heel) * s);
        Vector3::new(p.x, p.y, 0.0)
    };
    // The prescribed load of stance k at time t.
    let stance_load = |k: usize, t: f64| -> Option<(Vector3<f64>, Vector3<f64>, f64)> {
        let t0 = k as f64 * wo.cycle_s;
        let s = (t - t0) / (0.6 * wo.cycle_s);
        if !(0.0..=1.0).contains(&s) {
            return None;
        }
        let pi = std::f64::consts::PI;
        let fv = weight * (0.12 + (pi * s).sin() + 0.2 * (3.0 * pi * s).sin());
        let fap = -0.18 * weight * (2.0 * pi * s).sin();
        let fml = 0.04 * weight * (pi * s).sin();
        let f = up * fv + forward * fap + left * fml;
        Some((f, foot_point(t, s), 3.0 * (2.0 * pi * s).sin()))
    };

    // Platforms.
    let apf = opts.analog_per_frame;
    let analog_rate = rate * apf as f64;
    let n_samples = n * apf;
    let mut channels = Vec::new();
    let mut platforms = Vec::new();
    let mut plate_truth = Vec::new();
    let mut noise = Rng::new(wo.seed, 11);
    for spec in &opts.plates {
        let k = spec.stance;
        let t0 = k as f64 * wo.cycle_s;
        let mut c = Vector3::zeros();
        for i in 0..=20 {
            c += foot_point(t0 + 0.6 * wo.cycle_s * i as f64 / 20.0, i as f64 / 20.0);
        }
        let c = c / 21.0;
        // Plate x across the walk (to the left), y along it, z down: as Qualisys mounts them.
        let axes = Matrix3::from_columns(&[left, forward, -up]);
        let enc = Encoder::new(spec.kind, c, axes);
        let cs = corners(&c, &axes, 0.2, 0.3);
        let load = |t: f64| stance_load(k, t);
        add_plate(
            &mut channels,
            &mut platforms,
            &enc,
            cs,
            &load,
            n_samples,
            analog_rate,
            &mut noise,
            opts.channel_noise_n,
            opts.channel_offset_n,
        );
        let mut force = Vec::with_capacity(n);
        let mut cop = Vec::with_capacity(n);
        let mut free = Vec::with_capacity(n);
        for f in 0..if keep { n } else { 0 } {
            match load(f as f64 / rate) {
                Some((fo, p, tz)) => {
                    force.push(arr(&fo));
                    cop.push(Some(arr(&p)));
                    free.push(Some(tz));
                }
                None => {
                    force.push([0.0; 3]);
                    cop.push(None);
                    free.push(None);
                }
            }
        }
        plate_truth.push(PlateTruth {
            kind: spec.kind,
            corners: cs,
            label: format!("right stance {k}"),
            force_n: force,
            cop_m: cop,
            free_moment_nm: free,
        });
    }
    trial.analog = Some(Analog {
        rate_hz: analog_rate,
        channels,
    });
    trial.force_platforms = platforms;
    trial.source = format!("simulated paper-right-leg with contact (seed {})", wo.seed);

    // Exact states and joint loads.
    let g = -up * G;
    let cap = if keep { n } else { 0 };
    let mut states: Vec<Vec<StateTruth>> = (0..4).map(|_| Vec::with_capacity(cap)).collect();
    let mut centres: Vec<Vec<[f64; 3]>> = (0..3).map(|_| Vec::with_capacity(cap)).collect();
    let mut joints: Vec<JointLoadTruth> = ["hip", "knee", "ankle"]
        .iter()
        .map(|j| JointLoadTruth {
            joint: j.to_string(),
            force_n: Vec::with_capacity(n),
            moment_nm: Vec::with_capacity(n),
        })
        .collect();
    let locals = [walk.hip, walk.knee, walk.ankle];
    for f in 0..if keep { n } else { 0 } {
        let t = f as f64 / rate;
        let bones = walk.bones(t);
        let mut st = [(
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            Vector3::zeros(),
            Matrix3::zeros(),
        ); 4];
        for (s, (o, a)) in bones.iter().enumerate() {
            let c_local = Vector3::from(inertia[s].com_m);
            let c = o.add(&a.apply(&c_local));
            let omega = vee(&(a.d * a.v.transpose()));
            let alpha = vee(&(a.dd * a.v.transpose()));
            let i_lab = a.v * inertia[s].tensor() * a.v.transpose();
            st[s] = (c.v, c.dd, omega, alpha, i_lab);
            states[s].push(StateTruth {
                rotation: rows(&a.v),
                origin_m: arr(&o.v),
                com_m: arr(&c.v),
                com_acc_m_s2: arr(&c.dd),
                omega_rad_s: arr(&omega),
                alpha_rad_s2: arr(&alpha),
            });
        }
        // The ground reaction on the foot in this frame.
        let mut grf: Option<(Vector3<f64>, Vector3<f64>, f64)> = None;
        for spec in &opts.plates {
            if let Some(l) = stance_load(spec.stance, t) {
                grf = Some(l);
            }
        }
        for j in 0..3 {
            // Joint j joins bone j (parent) and bone j + 1; its distal subsystem is j + 1…3.
            let rj = bones[j].0.v + bones[j].1.v * locals[j];
            centres[j].push(arr(&rj));
            let mut force = Vector3::zeros();
            let mut moment = Vector3::zeros();
            for (s, &(c, acc, w, al, i_lab)) in st.iter().enumerate().skip(j + 1) {
                let m = inertia[s].mass_kg;
                let fi = (acc - g) * m;
                force += fi;
                moment += i_lab * al + w.cross(&(i_lab * w)) + (c - rj).cross(&fi);
            }
            if let Some((fg, p, tz)) = grf {
                force -= fg;
                moment -= (p - rj).cross(&fg) + up * tz;
            }
            joints[j].force_n.push(arr(&force));
            joints[j].moment_nm.push(arr(&moment));
        }
    }
    let contact = ContactTruth {
        body_mass_kg: opts.body_mass_kg,
        gravity_m_s2: arr(&g),
        inertia,
        states,
        joint_centres_m: centres,
        plates: plate_truth,
        joints,
    };
    Ok(ContactSimulation {
        trial,
        walk: truth,
        contact,
    })
}

/// Options of [`simulate_standing`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StandingOptions {
    /// Frames.
    pub frames: usize,
    /// Point rate (Hz).
    pub rate_hz: f64,
    /// Analog samples per frame.
    pub analog_per_frame: usize,
    /// Body mass (kg).
    pub body_mass_kg: f64,
    /// White noise on each force channel (N; moment channels × 0.1 m).
    pub channel_noise_n: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for StandingOptions {
    fn default() -> Self {
        StandingOptions {
            frames: 400,
            rate_hz: 100.0,
            analog_per_frame: 10,
            body_mass_kg: 75.0,
            channel_noise_n: 1.0,
            seed: 1,
        }
    }
}

/// A still subject: the trial, and the truth with the segments of `paper-lower-body` in its
/// order (pelvis, r_thigh, r_shank, r_foot, l_thigh, l_shank, l_foot) and its joints (r_hip,
/// r_knee, r_ankle, l_hip, l_knee, l_ankle).
#[derive(Debug, Clone)]
pub struct StandingSimulation {
    /// The trial: markers under `paper-lower-body`'s names, two type-2 platforms.
    pub trial: Trial,
    /// Bone poses per segment (constant): origin (m) and posture, lab.
    pub poses: Vec<(Vector3<f64>, Matrix3<f64>)>,
    /// The truth (states constant, loads static).
    pub truth: ContactTruth,
}

/// Simulates a subject standing still on two platforms (see the module documentation).
pub fn simulate_standing(opts: &StandingOptions) -> Result<StandingSimulation, SimError> {
    let bad = |m: String| Err(SimError::InvalidOption(m));
    if opts.frames < 10 || !(opts.rate_hz.is_finite() && opts.rate_hz > 0.0) {
        return bad("standing: at least 10 frames at a positive rate".into());
    }
    if !(opts.body_mass_kg.is_finite() && opts.body_mass_kg > 1.0) || opts.analog_per_frame == 0 {
        return bad("standing: a positive body mass and analog rate".into());
    }
    // The walk's right-leg geometry, mirrored for the left leg (z → −z in the bone frames).
    let w = simulate(&SimOptions {
        frames: 1,
        ..SimOptions::default()
    })?
    .truth;
    let mirror = |v: [f64; 3]| Vector3::new(v[0], v[1], -v[2]);
    let hip_r = Vector3::from(w.joints[0].in_parent_m);
    let knee = Vector3::from(w.joints[1].in_parent_m);
    let ankle = Vector3::from(w.joints[2].in_parent_m);
    let d = f64::to_radians;
    // Posture: upright facing +X (bone x = X, y = Z, z = −Y), a little hip and knee flexion.
    let upright = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let a_p = upright * rz(d(3.0));
    let leg = |side: f64| {
        // Hips abducted 8° (feet about 0.4 m apart, one on each platform), the knees
        // bringing the shanks back to vertical.
        let a_t = a_p * rz(d(-3.0) + d(8.0)) * rx(-side * d(8.0));
        let a_s = a_t * rz(d(-10.0)) * rx(side * d(8.0));
        let a_f = a_s * rz(d(2.0));
        (a_t, a_s, a_f)
    };
    let (rt, rs, rf) = leg(1.0);
    let (lt, ls, lf) = leg(-1.0);
    let hip_l = Vector3::new(hip_r.x, hip_r.y, -hip_r.z);
    let mut poses = vec![(Vector3::zeros(), a_p); 7];
    let chain =
        |o_p: Vector3<f64>, hip: Vector3<f64>, a: (Matrix3<f64>, Matrix3<f64>, Matrix3<f64>)| {
            let o_t = o_p + a_p * hip;
            let o_s = o_t + a.0 * knee;
            let o_f = o_s + a.1 * ankle;
            [(o_t, a.0), (o_s, a.1), (o_f, a.2)]
        };
    let rl = chain(Vector3::zeros(), hip_r, (rt, rs, rf));
    let ll = chain(Vector3::zeros(), hip_l, (lt, ls, lf));
    poses[1..4].copy_from_slice(&rl);
    poses[4..7].copy_from_slice(&ll);
    // Markers, by segment, with the paper-lower-body names.
    let mut markers: Vec<(String, usize, Vector3<f64>)> = Vec::new();
    for m in &w.segments[0].markers {
        markers.push((m.name.clone(), 0, Vector3::from(m.local_m)));
    }
    for (side, base, f) in [("r", 1, false), ("l", 4, true)] {
        for s in 1..4 {
            for m in &w.segments[s].markers {
                let local = if f {
                    mirror(m.local_m)
                } else {
                    Vector3::from(m.local_m)
                };
                markers.push((format!("{side}-{}", m.name), base + s - 1, local));
            }
        }
    }
    // Lift the body so that the lowest foot marker is 12 mm above the floor.
    let lowest = markers
        .iter()
        .filter(|m| m.1 == 3 || m.1 == 6)
        .map(|m| (poses[m.1].0 + poses[m.1].1 * m.2).z)
        .fold(f64::INFINITY, f64::min);
    let lift = Vector3::new(0.0, 0.0, 0.012 - lowest);
    for p in poses.iter_mut() {
        p.0 += lift;
    }
    let n = opts.frames;
    let labels: Vec<String> = markers.iter().map(|m| m.0.clone()).collect();
    let xyz: Vec<[f64; 3]> = (0..n)
        .flat_map(|_| {
            markers
                .iter()
                .map(|m| arr(&(poses[m.1].0 + poses[m.1].1 * m.2)))
                .collect::<Vec<_>>()
        })
        .collect();
    let marker_set = Markers::from_raw_metres(labels, n, xyz)
        .map_err(|e| SimError::InvalidOption(format!("{n} frames: {e}")))?;
    let mut trial = Trial::from_markers(marker_set, opts.rate_hz);
    trial.source = "simulated standing paper-lower-body".into();

    // Inertial parameters of both legs (the right leg's, mirrored for the left).
    let right = leg_inertia(&w, opts.body_mass_kg);
    let mut inertia = vec![right[0].clone()];
    for (side, f) in [("r", false), ("l", true)] {
        for r in &right[1..] {
            let mut i = r.clone();
            i.segment = format!("{side}_{}", r.segment);
            if f {
                let s = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
                i.com_m = arr(&mirror(r.com_m));
                i.inertia_kg_m2 = rows(&(s * r.tensor() * s));
            }
            inertia.push(i);
        }
    }

    // Loads: 55 % of the weight on the right foot, COP at 40 % from heel to toe.
    let weight = opts.body_mass_kg * G;
    let heel_toe = |foot: usize, side: &str| {
        let m = |name: &str| {
            let k = markers
                .iter()
                .position(|m| m.0 == format!("{side}-{name}"))
                .unwrap_or(0);
            poses[foot].0 + poses[foot].1 * markers[k].2
        };
        let p = m("CT") + ((m("MTP2") + m("MTP5")) / 2.0 - m("CT")) * 0.4;
        Vector3::new(p.x, p.y, 0.0)
    };
    let cops = [heel_toe(3, "r"), heel_toe(6, "l")];
    let fv = [0.55 * weight, 0.45 * weight];
    let up = Vector3::z();
    let apf = opts.analog_per_frame;
    let analog_rate = opts.rate_hz * apf as f64;
    let mut channels = Vec::new();
    let mut platforms = Vec::new();
    let mut plate_truth = Vec::new();
    let mut noise = Rng::new(opts.seed, 12);
    for (k, label) in ["r_foot", "l_foot"].iter().enumerate() {
        let c = Vector3::new(cops[k].x - 0.05, cops[k].y, 0.0);
        let axes = Matrix3::from_columns(&[Vector3::y(), Vector3::x(), -up]);
        let enc = Encoder::new(2, c, axes);
        let cs = corners(&c, &axes, 0.18, 0.3);
        let (f, p) = (up * fv[k], cops[k]);
        let load = |_t: f64| Some((f, p, 0.0));
        add_plate(
            &mut channels,
            &mut platforms,
            &enc,
            cs,
            &load,
            n * apf,
            analog_rate,
            &mut noise,
            opts.channel_noise_n,
            0.0,
        );
        plate_truth.push(PlateTruth {
            kind: 2,
            corners: cs,
            label: label.to_string(),
            force_n: vec![arr(&f); n],
            cop_m: vec![Some(arr(&p)); n],
            free_moment_nm: vec![Some(0.0); n],
        });
    }
    trial.analog = Some(Analog {
        rate_hz: analog_rate,
        channels,
    });
    trial.force_platforms = platforms;

    // Static loads: joint j of leg k, distal subsystem from its child to the foot.
    let g = -up * G;
    let mut joints = Vec::new();
    let mut centres = Vec::new();
    let local = [hip_r, knee, ankle];
    for (k, side) in ["r", "l"].iter().enumerate() {
        let base = 1 + 3 * k;
        for (j, name) in ["hip", "knee", "ankle"].iter().enumerate() {
            let parent = if j == 0 { 0 } else { base + j - 1 };
            let r_local = if j == 0 && k == 1 { hip_l } else { local[j] };
            let rj = poses[parent].0 + poses[parent].1 * r_local;
            let mut force = -fv[k] * up;
            let mut moment = -(cops[k] - rj).cross(&(up * fv[k]));
            for s in base + j..base + 3 {
                let c = poses[s].0 + poses[s].1 * Vector3::from(inertia[s].com_m);
                let fi = -g * inertia[s].mass_kg;
                force += fi;
                moment += (c - rj).cross(&fi);
            }
            centres.push(vec![arr(&rj); n]);
            joints.push(JointLoadTruth {
                joint: format!("{side}_{name}"),
                force_n: vec![arr(&force); n],
                moment_nm: vec![arr(&moment); n],
            });
        }
    }
    let states = (0..7)
        .map(|s| {
            let (o, a) = poses[s];
            let c = o + a * Vector3::from(inertia[s].com_m);
            vec![
                StateTruth {
                    rotation: rows(&a),
                    origin_m: arr(&o),
                    com_m: arr(&c),
                    com_acc_m_s2: [0.0; 3],
                    omega_rad_s: [0.0; 3],
                    alpha_rad_s2: [0.0; 3],
                };
                n
            ]
        })
        .collect();
    Ok(StandingSimulation {
        trial,
        poses,
        truth: ContactTruth {
            body_mass_kg: opts.body_mass_kg,
            gravity_m_s2: arr(&g),
            inertia,
            states,
            joint_centres_m: centres,
            plates: plate_truth,
            joints,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closed_form_walk_is_the_simulated_walk() {
        let opts = ContactOptions {
            walk: SimOptions {
                yaw_deg: 25.0,
                ..SimOptions::default()
            },
            ..ContactOptions::default()
        };
        let sim = simulate_contact(&opts).unwrap();
        for f in (0..opts.walk.frames).step_by(37) {
            for s in 0..4 {
                let (o, a) = sim.walk.pose(s, f).unwrap();
                let st = &sim.contact.states[s][f];
                let a2 = Matrix3::from_fn(|i, j| st.rotation[i][j]);
                assert!((a - a2).norm() < 1e-12, "segment {s} frame {f}");
                assert!((o - Vector3::from(st.origin_m)).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn exact_derivatives_agree_with_differences_of_the_closed_form() {
        let walk = Walk {
            opts: SimOptions::default(),
            z0: 0.9,
            hip: Vector3::new(-0.05, -0.08, 0.08),
            knee: Vector3::new(0.0, -0.42, 0.0),
            ankle: Vector3::new(0.0, -0.42, 0.0),
        };
        let h = 1e-5;
        for &t in &[0.1, 0.77, 1.3] {
            let (b0, bm, bp) = (walk.bones(t), walk.bones(t - h), walk.bones(t + h));
            for s in 0..4 {
                let d = (bp[s].1.v - bm[s].1.v) / (2.0 * h);
                let dd = (bp[s].1.v - 2.0 * b0[s].1.v + bm[s].1.v) / (h * h);
                assert!((d - b0[s].1.d).norm() < 1e-5, "{s} {t}");
                assert!((dd - b0[s].1.dd).norm() < 1e-3, "{s} {t}");
                let od = (bp[s].0.v - bm[s].0.v) / (2.0 * h);
                assert!((od - b0[s].0.d).norm() < 1e-6);
            }
        }
    }
}
