//! A simulated walk on two legs with known cadence, stride length, foot strikes and joint
//! angles: the ground truth of the gait cycles ([`crate::cycles`]).
//!
//! [`simulate_walk`] builds a trial of the built-in `paper-lower-body` model (pelvis, both
//! thighs, shanks and feet, the paper's Table I markers per side: `r-GT`, `l-LE`…). Every bone
//! frame is placed so that the model's anatomical frames (DESIGN.md's table) coincide with it,
//! so the model's clinical joint angles are the simulation's own angle functions, which
//! [`WalkTruth::clinical`] evaluates at any time.
//!
//! # Motion
//! One stride every `cycle_s` seconds; the right leg's phase is `φ = 2π (t / cycle_s + phase0)`.
//! The pelvis (mid-ASIS) moves along the heading at `speed_m_s`, swaying ±2 cm sideways
//! (`sin φ`) and ±1.5 cm up and down (`cos 2φ`), and turns ±4° in obliquity (`sin φ`), ±5° in
//! rotation (`sin(φ + 1.2)`) and 2° in tilt (`sin 2φ`). The right hip flexes
//! `10° + 24° cos(φ − 0.3) + 3° cos(2φ − 1.2)`, the knee `5° + 12° b(0.13) + 55° b(0.66)` (two
//! smooth bumps `b(μ) = exp(κ (cos(φ − 2π μ) − 1))`, κ = 4 and 5: loading response and swing),
//! the ankle dorsiflexes `3° + 8° sin(φ − 0.3) + 6° sin(2φ − 2)`; every joint also turns about
//! its other two axes (a few degrees, one harmonic), so that every joint centre is determined.
//! The left leg is the mirror image of the right half a stride later: its angles at `t` are the
//! right's at `φ − π` with ab/adduction and rotation negated, its markers the right's mirrored
//! across the sagittal plane. The whole body half a stride later is therefore the mirror image
//! of the body now, moved forward by half a stride: the step length is exactly half the stride
//! length, and both sides have the same stance and double support.
//!
//! # Truth
//! - **Cadence** `120 / cycle_s` steps/min, **stride time** `cycle_s`, **speed** `speed_m_s`,
//!   **stride length** `speed_m_s · cycle_s`, **step length** half of it (by construction);
//! - **foot strikes** at the instants the heel (`CT`) is farthest forward of the pelvis (the
//!   centroid of its four markers) along the heading, **foot offs** where the toe (`MTP2`) is
//!   farthest back — the kinematic definition of Zeni et al. (2008); the feet of a simulation
//!   driven by joint angles do not plant, so this is the definition that exists. They are found
//!   on the closed-form motion (golden-section search on the continuous signal, to 1e-10 s),
//!   not on the sampled frames;
//! - **stance**, **double support** and **step width** from those instants and the heels'
//!   closed-form positions there.
//!
//! Lab frame: at `yaw_deg = 0`, X forward, Y left, Z up, floor Z = 0; the scene is turned by
//! `yaw_deg` about Z and starts at `start_m`. Metres, seconds, radians.

use nalgebra::{Matrix3, Vector3};

use super::rotation::{about_z, xyz};
use super::{Rng, SimError};
use linkfit_data::model::Side;
use linkfit_data::trial::{Event, Markers, Trial};

/// Options of [`simulate_walk`]. [`Default`] gives 5 s at 200 Hz, 1.25 m/s, 1.1 s strides.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WalkOptions {
    /// Frames (≥ 1).
    pub frames: usize,
    /// Point rate (Hz).
    pub rate_hz: f64,
    /// The file's number of the first frame.
    pub first_frame: u32,
    /// Walking speed (m/s).
    pub speed_m_s: f64,
    /// Stride time (s).
    pub cycle_s: f64,
    /// The right leg's phase at the first frame, in strides (0–1).
    pub phase0: f64,
    /// Heading: the walking direction's turn from +X about +Z (degrees).
    pub yaw_deg: f64,
    /// Where the pelvis starts (m, X and Y).
    pub start_m: [f64; 2],
    /// White noise on every marker coordinate (m, SD).
    pub noise_sd_m: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Store the true foot strikes and offs as the trial's events (as a C3D's `EVENT` group
    /// holds them: `Foot Strike` / `Foot Off`, context `Left` / `Right`, on the recording's
    /// clock).
    pub file_events: bool,
}

impl Default for WalkOptions {
    fn default() -> Self {
        WalkOptions {
            frames: 1000,
            rate_hz: 200.0,
            first_frame: 1,
            speed_m_s: 1.25,
            cycle_s: 1.1,
            phase0: 0.3,
            yaw_deg: 0.0,
            start_m: [0.0, 0.0],
            noise_sd_m: 0.0,
            seed: 1,
            file_events: false,
        }
    }
}

/// A true gait event.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TrueEvent {
    /// The foot.
    pub side: Side,
    /// `true` for a foot strike, `false` for a foot off.
    pub strike: bool,
    /// Seconds from the trial's first frame.
    pub time_s: f64,
}

/// The truth of a simulated walk (see the module documentation).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WalkTruth {
    /// The options it was made with.
    pub options: WalkOptions,
    /// Steps per minute.
    pub cadence_steps_per_min: f64,
    /// Stride time (s).
    pub stride_time_s: f64,
    /// Stride length (m).
    pub stride_length_m: f64,
    /// Step length (m).
    pub step_length_m: f64,
    /// Step width (m): the heels' distance across the heading at consecutive strikes.
    pub step_width_m: f64,
    /// Walking speed (m/s).
    pub speed_m_s: f64,
    /// Stance (% of the stride), both sides.
    pub stance_percent: f64,
    /// Double support, initial plus terminal (% of the stride).
    pub double_support_percent: f64,
    /// Every foot strike and foot off within the trial, in time order.
    pub events: Vec<TrueEvent>,
}

impl WalkTruth {
    /// The clinical angles (rad) `[flexion, adduction, internal rotation]` (ankle:
    /// dorsiflexion, inversion, internal rotation) of joint `joint` (`r_hip`, `l_knee`,
    /// `r_ankle`…) at `t` seconds from the first frame, from the closed form.
    pub fn clinical(&self, joint: &str, t: f64) -> Option<[f64; 3]> {
        let (side, kind) = joint.split_once('_')?;
        let k = match kind {
            "hip" => 0,
            "knee" => 1,
            "ankle" => 2,
            _ => return None,
        };
        let phi = match side {
            "r" => phase(&self.options, t),
            "l" => phase(&self.options, t) - std::f64::consts::PI,
            _ => return None,
        };
        // The right leg's Euler angles [about x, about y, about z]; clinically (right side):
        // flexion = about z (knee: minus it), adduction = about x, internal rotation = about y.
        // The left leg is the right mirrored half a stride later, and its clinical angles
        // mirror back: the same values at φ − π.
        let a = leg_angles(phi)[k];
        let flex = if k == 1 { -a[2] } else { a[2] };
        Some([flex, a[0], a[1]])
    }
}

/// A simulated walk and its truth.
#[derive(Debug, Clone)]
pub struct WalkSimulation {
    /// The trial, markers under `paper-lower-body`'s names.
    pub trial: Trial,
    /// What it was made from.
    pub truth: WalkTruth,
}

/// The right leg's phase (rad) at `t`.
fn phase(o: &WalkOptions, t: f64) -> f64 {
    std::f64::consts::TAU * (t / o.cycle_s + o.phase0)
}

fn bump(phi: f64, mu: f64, kappa: f64) -> f64 {
    (kappa * ((phi - std::f64::consts::TAU * mu).cos() - 1.0)).exp()
}

/// Pelvis angles (x-y-z, rad) relative to upright facing the heading.
fn pelvis_angles(phi: f64) -> [f64; 3] {
    let d = f64::to_radians;
    [
        d(4.0) * phi.sin(),
        d(5.0) * (phi + 1.2).sin(),
        d(2.0) * (2.0 * phi).sin(),
    ]
}

/// The right leg's joint angles (x-y-z Euler of child in parent, rad): hip, knee, ankle.
fn leg_angles(phi: f64) -> [[f64; 3]; 3] {
    let d = f64::to_radians;
    let hip = [
        d(2.0) + d(5.0) * (phi + 0.5).sin(),
        d(8.0) * (phi + 1.0).sin(),
        d(10.0) + d(24.0) * (phi - 0.3).cos() + d(3.0) * (2.0 * phi - 1.2).cos(),
    ];
    let knee_flex = d(5.0) + d(12.0) * bump(phi, 0.13, 4.0) + d(55.0) * bump(phi, 0.66, 5.0);
    let knee = [
        d(3.0) * (phi + 0.8).sin(),
        d(6.0) * (phi + 2.0).sin(),
        -knee_flex,
    ];
    let ankle = [
        d(5.0) * (phi + 0.3).sin(),
        d(4.0) * (phi + 1.3).sin(),
        d(3.0) + d(8.0) * (phi - 0.3).sin() + d(6.0) * (2.0 * phi - 2.0).sin(),
    ];
    [hip, knee, ankle]
}

/// Segment names in `paper-lower-body`.
const SEGMENTS: [&str; 7] = [
    "pelvis", "r_thigh", "r_shank", "r_foot", "l_thigh", "l_shank", "l_foot",
];

/// The right side's markers in their bones: `(bone 1–3 = thigh, shank, foot, name, position)`.
fn right_markers() -> Vec<(usize, &'static str, Vector3<f64>)> {
    let v = Vector3::new;
    let knee = v(0.0, -THIGH_M, 0.0);
    let ankle = v(0.0, -SHANK_M, 0.0);
    vec![
        (1, "GT", v(-0.005, -0.02, 0.08)),
        (1, "LE", knee + v(0.0, 0.0, 0.045)),
        (1, "ME", knee + v(0.0, 0.0, -0.045)),
        (2, "TT", v(0.04, -0.075, 0.008)),
        (2, "HF", v(-0.005, -0.06, 0.042)),
        (2, "LM", ankle + v(0.0, 0.0, 0.035)),
        (2, "MM", ankle + v(0.0, 0.0, -0.035)),
        (3, "CT", v(-0.06, -0.04, 0.0)),
        (3, "MTP2", v(0.13, -0.04, -0.02)),
        (3, "MTP5", v(0.13, -0.04, 0.02)),
    ]
}

const THIGH_M: f64 = 0.42;
const SHANK_M: f64 = 0.42;

/// Pelvis markers (mid-ASIS origin): r-ASIS, l-ASIS, r-PSIS, l-PSIS.
fn pelvis_markers() -> [(&'static str, Vector3<f64>); 4] {
    let v = Vector3::new;
    [
        ("r-ASIS", v(0.0, 0.0, 0.12)),
        ("l-ASIS", v(0.0, 0.0, -0.12)),
        ("r-PSIS", v(-0.15, 0.0, 0.045)),
        ("l-PSIS", v(-0.15, 0.0, -0.045)),
    ]
}

/// The right hip centre in the pelvis (Harrington et al. 2007 for a pelvic width of 240 mm and
/// depth 150 mm).
fn right_hip() -> Vector3<f64> {
    Vector3::new(-0.0459, -0.0829, 0.0865)
}

/// Mirror across the bone's sagittal plane (z → −z).
fn mirror(v: Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, v.y, -v.z)
}

/// Bone poses `(origin, posture)` in [`SEGMENTS`] order at time `t`, pelvis at height `z0`.
fn bones(o: &WalkOptions, t: f64, z0: f64) -> [(Vector3<f64>, Matrix3<f64>); 7] {
    let phi = phase(o, t);
    let heading = about_z(o.yaw_deg.to_radians());
    // Upright, facing +X: bone x = X, bone y = Z, bone z = −Y (the subject's right).
    let upright = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0);
    let start = Vector3::new(o.start_m[0], o.start_m[1], 0.0);
    let o_p = start
        + heading
            * Vector3::new(
                o.speed_m_s * t,
                0.02 * phi.sin(),
                z0 + 0.015 * (2.0 * phi).cos(),
            );
    let a_p = heading * upright * xyz(pelvis_angles(phi));
    let mut out = [(o_p, a_p); 7];
    for (k, (side_phi, m)) in [(phi, 1.0), (phi - std::f64::consts::PI, -1.0)]
        .into_iter()
        .enumerate()
    {
        let ang = leg_angles(side_phi).map(|a| [m * a[0], m * a[1], a[2]]);
        let hip = if m > 0.0 {
            right_hip()
        } else {
            mirror(right_hip())
        };
        let a_t = a_p * xyz(ang[0]);
        let o_t = o_p + a_p * hip;
        let a_s = a_t * xyz(ang[1]);
        let o_s = o_t + a_t * Vector3::new(0.0, -THIGH_M, 0.0);
        let a_f = a_s * xyz(ang[2]);
        let o_f = o_s + a_s * Vector3::new(0.0, -SHANK_M, 0.0);
        out[1 + 3 * k] = (o_t, a_t);
        out[2 + 3 * k] = (o_s, a_s);
        out[3 + 3 * k] = (o_f, a_f);
    }
    out
}

/// Every marker `(name, position)` at time `t`, in the trial's order.
fn markers_at(o: &WalkOptions, t: f64, z0: f64) -> Vec<(String, Vector3<f64>)> {
    let b = bones(o, t, z0);
    let mut out: Vec<(String, Vector3<f64>)> = pelvis_markers()
        .iter()
        .map(|(n, p)| (n.to_string(), b[0].0 + b[0].1 * p))
        .collect();
    for (k, prefix) in [(0usize, "r-"), (1, "l-")] {
        for (bone, name, local) in right_markers() {
            let local = if k == 0 { local } else { mirror(local) };
            let (og, a) = b[bone + 3 * k];
            out.push((format!("{prefix}{name}"), og + a * local));
        }
    }
    out
}

/// Zeni's signals of a side at `t`: `(heel − pelvis) · heading`, `(toe − pelvis) · heading`.
fn signals(o: &WalkOptions, t: f64, z0: f64, side: Side) -> (f64, f64) {
    let m = markers_at(o, t, z0);
    let get = |n: &str| {
        m.iter()
            .find(|(k, _)| k == n)
            .map(|(_, p)| *p)
            .unwrap_or_default()
    };
    let pelvis = (get("r-ASIS") + get("l-ASIS") + get("r-PSIS") + get("l-PSIS")) / 4.0;
    let fwd = about_z(o.yaw_deg.to_radians()) * Vector3::x();
    let p = match side {
        Side::Right => "r-",
        Side::Left => "l-",
    };
    (
        (get(&format!("{p}CT")) - pelvis).dot(&fwd),
        (get(&format!("{p}MTP2")) - pelvis).dot(&fwd),
    )
}

/// The maximum of `f` in `[a, b]` by golden-section search (unimodal there), to `tol`.
fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > tol {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    (a + b) / 2.0
}

fn check(o: &WalkOptions) -> Result<(), SimError> {
    let bad = |m: String| Err(SimError::InvalidOption(m));
    if o.frames == 0 {
        return bad("frames must be at least 1".into());
    }
    if !(o.rate_hz.is_finite() && o.rate_hz > 0.0) {
        return bad(format!(
            "rate must be a positive number of Hz, not {}",
            o.rate_hz
        ));
    }
    if !(o.cycle_s.is_finite() && o.cycle_s > 0.2) {
        return bad(format!(
            "a stride lasts more than 0.2 s, not {} s",
            o.cycle_s
        ));
    }
    if !(o.speed_m_s.is_finite() && o.speed_m_s > 0.0) {
        return bad(format!(
            "speed must be a positive number of m/s, not {}",
            o.speed_m_s
        ));
    }
    if !(o.noise_sd_m.is_finite() && o.noise_sd_m >= 0.0) {
        return bad(format!("noise SD must be ≥ 0 m, not {}", o.noise_sd_m));
    }
    if !(o.yaw_deg.is_finite() && o.phase0.is_finite() && o.start_m.iter().all(|v| v.is_finite())) {
        return bad("heading, phase and start must be finite".into());
    }
    Ok(())
}

/// Simulates the walk (see the module documentation).
pub fn simulate_walk(o: &WalkOptions) -> Result<WalkSimulation, SimError> {
    check(o)?;
    // Pelvis height: the lowest foot marker 10 mm above the floor over a stride.
    let mut lowest = f64::INFINITY;
    for k in 0..400 {
        let t = o.cycle_s * k as f64 / 400.0;
        for (name, p) in markers_at(o, t, 0.0) {
            if name.ends_with("CT") || name.contains("MTP") {
                lowest = lowest.min(p.z);
            }
        }
    }
    let z0 = 0.010 - lowest;
    let n = o.frames;
    let rate = o.rate_hz;
    let labels: Vec<String> = markers_at(o, 0.0, z0).into_iter().map(|(n, _)| n).collect();
    let mut rng = Rng::new(o.seed, 2);
    let mut xyz_out = Vec::with_capacity(n * labels.len());
    for f in 0..n {
        for (_, p) in markers_at(o, f as f64 / rate, z0) {
            let p = if o.noise_sd_m > 0.0 {
                p + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * o.noise_sd_m
            } else {
                p
            };
            xyz_out.push([p.x, p.y, p.z]);
        }
    }
    let markers = Markers::from_raw_metres(labels, n, xyz_out)
        .map_err(|e| SimError::InvalidOption(e.to_string()))?;

    // True events: extrema of the continuous signals over the trial.
    let duration = (n - 1) as f64 / rate;
    let step = 5e-4;
    let mut events = Vec::new();
    for side in [Side::Right, Side::Left] {
        for strike in [true, false] {
            let f = |t: f64| {
                let (h, toe) = signals(o, t, z0, side);
                if strike {
                    h
                } else {
                    -toe
                }
            };
            let m = (duration / step).ceil() as usize;
            let vals: Vec<f64> = (0..=m).map(|k| f(k as f64 * step)).collect();
            for k in 1..m {
                if vals[k] > vals[k - 1] && vals[k] >= vals[k + 1] {
                    let t = golden_max(f, (k - 1) as f64 * step, (k + 1) as f64 * step, 1e-10);
                    events.push(TrueEvent {
                        side,
                        strike,
                        time_s: t,
                    });
                }
            }
        }
    }
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    // Stance, double support and step width from one right stride.
    let next = |side: Side, strike: bool, after: f64| {
        events
            .iter()
            .find(|e| e.side == side && e.strike == strike && e.time_s > after)
            .map(|e| e.time_s)
    };
    let first_rs = next(Side::Right, true, 0.0);
    let (stance, double, width) = match first_rs {
        Some(rs) => {
            let ro = next(Side::Right, false, rs);
            let lo = next(Side::Left, false, rs);
            let ls = next(Side::Left, true, rs);
            let stance = ro.map(|ro| 100.0 * (ro - rs) / o.cycle_s);
            let double = lo
                .zip(ro)
                .zip(ls)
                .map(|((lo, ro), ls)| 100.0 * ((lo - rs) + (ro - (ls)).max(0.0)) / o.cycle_s);
            let width = ls.map(|ls| {
                let heel = |t: f64, name: &str| {
                    markers_at(o, t, z0)
                        .into_iter()
                        .find(|(k, _)| k == name)
                        .map(|(_, p)| p)
                        .unwrap_or_default()
                };
                let left = about_z(o.yaw_deg.to_radians()) * Vector3::y();
                (heel(ls, "l-CT") - heel(rs, "r-CT")).dot(&left).abs()
            });
            (stance, double, width)
        }
        None => (None, None, None),
    };
    let t_file = |t: f64| t + (o.first_frame.max(1) - 1) as f64 / rate;
    let mut trial = Trial::from_markers(markers, rate);
    trial.first_frame = o.first_frame;
    trial.source = format!("simulated walk (paper-lower-body, seed {})", o.seed);
    if o.file_events {
        trial.events = events
            .iter()
            .map(|e| Event {
                label: if e.strike { "Foot Strike" } else { "Foot Off" }.into(),
                context: match e.side {
                    Side::Right => "Right",
                    Side::Left => "Left",
                }
                .into(),
                time_s: t_file(e.time_s),
            })
            .collect();
    }
    let stride = o.speed_m_s * o.cycle_s;
    let truth = WalkTruth {
        options: o.clone(),
        cadence_steps_per_min: 120.0 / o.cycle_s,
        stride_time_s: o.cycle_s,
        stride_length_m: stride,
        step_length_m: stride / 2.0,
        step_width_m: width.unwrap_or(f64::NAN),
        speed_m_s: o.speed_m_s,
        stance_percent: stance.unwrap_or(f64::NAN),
        double_support_percent: double.unwrap_or(f64::NAN),
        events,
    };
    Ok(WalkSimulation { trial, truth })
}

/// Names of the segments, in the order of `paper-lower-body`'s file.
pub fn segment_names() -> [&'static str; 7] {
    SEGMENTS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_body_half_a_stride_later_is_the_mirror_image_moved_forward() {
        let o = WalkOptions::default();
        let (t, h) = (0.37, o.cycle_s / 2.0);
        let a = markers_at(&o, t, 0.9);
        let b = markers_at(&o, t + h, 0.9);
        for (name, p) in &a {
            let other = if let Some(r) = name.strip_prefix("r-") {
                format!("l-{r}")
            } else if let Some(l) = name.strip_prefix("l-") {
                format!("r-{l}")
            } else {
                unreachable!()
            };
            let q = b.iter().find(|(k, _)| *k == other).unwrap().1;
            let want = Vector3::new(p.x + o.speed_m_s * h, -p.y, p.z);
            assert!((q - want).norm() < 1e-12, "{name}: {q} {want}");
        }
    }

    #[test]
    fn events_alternate_and_stance_is_about_sixty_percent() {
        let s = simulate_walk(&WalkOptions::default()).unwrap();
        let t = &s.truth;
        assert!(
            (55.0..68.0).contains(&t.stance_percent),
            "{}",
            t.stance_percent
        );
        assert!(
            (8.0..30.0).contains(&t.double_support_percent),
            "{}",
            t.double_support_percent
        );
        assert!((0.1..0.3).contains(&t.step_width_m), "{}", t.step_width_m);
        for side in [Side::Right, Side::Left] {
            let e: Vec<&TrueEvent> = t.events.iter().filter(|e| e.side == side).collect();
            assert!(e.len() >= 8, "{e:?}");
            for w in e.windows(2) {
                assert_ne!(w[0].strike, w[1].strike);
            }
            let strikes: Vec<f64> = e.iter().filter(|e| e.strike).map(|e| e.time_s).collect();
            for w in strikes.windows(2) {
                assert!((w[1] - w[0] - 1.1).abs() < 1e-8, "{w:?}");
            }
        }
    }
}
