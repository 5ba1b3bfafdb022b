//! Force platforms: from a trial's analog channels to the ground reaction in the lab frame.
//!
//! A C3D describes each platform in its `FORCE_PLATFORM` group ([`ForcePlatform`] in the
//! trial): a type, four corners in the lab, an `ORIGIN`, and the analog channels it is wired to
//! (`FORCE_PLATFORM:CHANNEL`; never the channels' labels, which may name other channels:
//! `Qualisys.c3d` labels its channels 1–6 `FP1_FX`…, its plates are wired to 58–69).
//!
//! # Plate frame (C3D specification)
//! Corners are numbered by the quadrants of the plate's own x-y plane (+x+y, −x+y, −x−y, +x−y),
//! so with corners c1…c4 in the lab: `x = unit(c1 − c2)`, `z = unit(x × (c1 − c4))`, `y = z × x`,
//! `R = [x y z]` (plate → lab). The surface centre S is the mean of the corners. In every plate
//! of the corpus the plate z axis points down, into the plate.
//!
//! # Channels per type, in plate axes
//! - **Type 1**: Fx, Fy, Fz, COPx, COPy (relative to S), Tz. Moment about S:
//!   `M = COP × F + (0, 0, Tz)`.
//! - **Type 2**: Fx, Fy, Fz, Mx, My, Mz about the sensor origin O. `ORIGIN` is the vector from O
//!   to S in plate axes, its z negative when O lies below the surface: `M_S = M_O + F × ORIGIN`.
//!   Several vendors store it the other way round (z positive, the calibration sheet's sign);
//!   as Visual3D, BTK and ezc3d do, a vector with z > 0 is negated whole.
//! - **Type 3** (Kistler, 8 channels): Fx12, Fx34, Fy14, Fy23, Fz1…Fz4, sensors at (±a, ±b) with
//!   `ORIGIN = (a, b, az0)`: `F = (Fx12 + Fx34, Fy14 + Fy23, ΣFz)`,
//!   `M₀ = (b (Fz1 + Fz2 − Fz3 − Fz4), a (−Fz1 + Fz2 + Fz3 − Fz4), b (Fx34 − Fx12) + a (Fy14 − Fy23))`,
//!   `M_S = M₀ + F × (0, 0, az0)`. A positive az0 is negated alone (a and b are half-distances,
//!   not an offset vector; negating them too, as ezc3d does, mirrors the centre of pressure).
//! - **Type 4**: as type 2 after `[F; M_O] = C · channels`, with C the 6 × 6 `CAL_MATRIX`
//!   stored column by column.
//!
//! Forces are in N; a moment channel's unit is its `ANALOG:UNITS` (`Nmm`, `Nm`), the
//! trial's length unit × N when it says nothing (and always for the moment rows of a type-4
//! calibration); a type-1 COP channel's unit is a length unit, the trial's when it says none. A
//! unit linkfit does not know (`ADC`, `V` on a scaled channel) is taken as those defaults, and
//! [`PlateLoads::notes`] says so.
//!
//! # What comes out
//! - **Baseline**: each channel's mean over the `FORCE_PLATFORM:ZERO` frames, when the file gives
//!   a range inside the trial, else over the unloaded samples (vertical force below the
//!   threshold, at least 50 ms from any loaded sample; at least 20 of them), is subtracted
//!   before anything else (type-1 COP channels excepted). [`PlateLoads::baseline`] says which.
//! - **Sign**: most systems store the reaction on the subject (vertical force opposite to the
//!   plate z), some the action on the plate. The ground reaction on the subject is `±R F`, with
//!   the sign that makes its component along the upward normal `n = −z` positive over the
//!   loaded samples ([`PlateLoads::stored_action`] says when the sign was turned).
//! - **Point rate**: the analog samples of each frame's sampling interval (centred on the
//!   frame's time; the two end samples weigh half when there is an even number of samples per
//!   frame) are averaged, so that the ground reaction is in step with the markers.
//! - **Filter**: the same zero-lag low-pass as the markers (the standard advice: one cut-off for
//!   kinematics and forces), on the force and the moment about S — never on the centre of
//!   pressure, which is undefined off the plate.
//! - **Centre of pressure and free moment**: where the vertical force `F·n` is at least the
//!   threshold (20 N by default), `COP = S + R (−My/Fz, Mx/Fz, 0)` and the free moment about `n`
//!   `T = (M_S − (COP − S) × F) · n`; below it both are missing, never a number.
//!
//! All vectors are in the lab frame: N, N·m, m.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::condition::Butterworth;
use linkfit_data::trial::{ForcePlatform, Trial};

/// Vertical force (N) below which a plate is unloaded, by default.
pub const DEFAULT_THRESHOLD_N: f64 = 20.0;

/// Options of [`plate_loads`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlateOptions {
    /// Vertical force (N) below which the plate is unloaded: no centre of pressure there.
    pub threshold_n: f64,
    /// Subtract the zero baseline (see the module documentation).
    pub baseline: bool,
    /// The markers' low-pass, applied at the point rate to force and moment (`None`: none).
    pub lowpass: Option<Butterworth>,
}

impl Default for PlateOptions {
    fn default() -> Self {
        PlateOptions {
            threshold_n: DEFAULT_THRESHOLD_N,
            baseline: true,
            lowpass: None,
        }
    }
}

/// Why a platform cannot be decoded. Each names the trial and the platform (1-based, as the
/// C3D numbers them) and says what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlateError {
    /// A type other than 1–4.
    #[error("{source_name}: force platform {plate}: type {kind} is not one of the C3D specification's types 1-4: export the platform as type 2 or 4, or leave it out of the dynamics")]
    UnknownType {
        /// The trial.
        source_name: String,
        /// The platform, 1-based.
        plate: usize,
        /// Its type.
        kind: i32,
    },
    /// A channel the type needs is not wired to an analog channel.
    #[error("{source_name}: force platform {plate}: its {which} channel (entry {entry} of FORCE_PLATFORM:CHANNEL) {why} (the file has {n_analog} analog channels); fix the C3D's FORCE_PLATFORM:CHANNEL, or leave the plate out of the dynamics")]
    MissingChannel {
        /// The trial.
        source_name: String,
        /// The platform, 1-based.
        plate: usize,
        /// The channel's role (`Fz`, `My`, `Fz3`…).
        which: &'static str,
        /// Its 1-based entry in the platform's CHANNEL list.
        entry: usize,
        /// What is wrong with it.
        why: String,
        /// Analog channels in the file.
        n_analog: usize,
    },
    /// A type-4 platform's calibration matrix is not 6 × 6.
    #[error("{source_name}: force platform {plate}: a type-4 platform needs a 6 x 6 FORCE_PLATFORM:CAL_MATRIX (36 values), the file gives {values}")]
    CalMatrix {
        /// The trial.
        source_name: String,
        /// The platform, 1-based.
        plate: usize,
        /// Values the file gives.
        values: usize,
    },
    /// The corners do not make a plate.
    #[error("{source_name}: force platform {plate}: its FORCE_PLATFORM:CORNERS do not span a rectangle ({what})")]
    Corners {
        /// The trial.
        source_name: String,
        /// The platform, 1-based.
        plate: usize,
        /// What is wrong.
        what: String,
    },
    /// No analog data for the platform, or analog data that does not fit the frames.
    #[error("{source_name}: force platform {plate}: {what}")]
    Analog {
        /// The trial.
        source_name: String,
        /// The platform, 1-based.
        plate: usize,
        /// What is wrong.
        what: String,
    },
}

/// The plate's geometry in the lab frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateGeometry {
    /// Corners c1…c4 (m, lab).
    pub corners: [Vector3<f64>; 4],
    /// Surface centre S, the mean of the corners (m, lab).
    pub centre: Vector3<f64>,
    /// Plate axes in the lab: columns x, y, z (z into the plate).
    pub axes: Matrix3<f64>,
    /// Half sizes along the plate x and y axes (m).
    pub half_size: [f64; 2],
}

impl PlateGeometry {
    /// The geometry from the corners (m, lab), or why there is none.
    pub fn from_corners(c: &[[f64; 3]; 4]) -> Result<PlateGeometry, String> {
        let c: [Vector3<f64>; 4] = std::array::from_fn(|i| Vector3::from(c[i]));
        let ex = c[0] - c[1];
        let ey = c[0] - c[3];
        if ex.norm() < 1e-3 || ey.norm() < 1e-3 {
            return Err(format!(
                "sides of {:.1} and {:.1} mm",
                ex.norm() * 1e3,
                ey.norm() * 1e3
            ));
        }
        let x = ex.normalize();
        let z = x.cross(&ey);
        if z.norm() < 1e-3 * ey.norm() {
            return Err("corners 1, 2 and 4 are in a line".into());
        }
        let z = z.normalize();
        let y = z.cross(&x);
        let centre = (c[0] + c[1] + c[2] + c[3]) / 4.0;
        Ok(PlateGeometry {
            corners: c,
            centre,
            axes: Matrix3::from_columns(&[x, y, z]),
            half_size: [ex.norm() / 2.0, ey.norm() / 2.0],
        })
    }

    /// The upward normal of the surface (`−z`, m-free unit vector, lab).
    pub fn normal_up(&self) -> Vector3<f64> {
        -self.axes.column(2).into_owned()
    }

    /// Whether the lab point `p` lies over the plate, `margin_m` beyond its edges allowed.
    pub fn contains(&self, p: &Vector3<f64>, margin_m: f64) -> bool {
        let d = self.axes.transpose() * (p - self.centre);
        d.x.abs() <= self.half_size[0] + margin_m && d.y.abs() <= self.half_size[1] + margin_m
    }

    /// How far (m) the lab point `p`, projected on the surface, lies outside the plate (0 inside).
    pub fn outside_by(&self, p: &Vector3<f64>) -> f64 {
        let d = self.axes.transpose() * (p - self.centre);
        let ox = (d.x.abs() - self.half_size[0]).max(0.0);
        let oy = (d.y.abs() - self.half_size[1]).max(0.0);
        (ox * ox + oy * oy).sqrt()
    }
}

/// Where a plate's zero baseline came from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "source", rename_all = "snake_case")]
pub enum Baseline {
    /// Not subtracted (switched off, or too few unloaded samples).
    None,
    /// `FORCE_PLATFORM:ZERO`, frames of the file's numbering, inclusive.
    Zero {
        /// First frame.
        first_frame: u32,
        /// Last frame.
        last_frame: u32,
    },
    /// The unloaded analog samples.
    Unloaded {
        /// How many.
        samples: usize,
    },
}

/// The ground reaction of one platform, per analog sample, before the point rate (what a C3D
/// reader such as ezc3d reports): for comparisons and for the point-rate decoding.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateSamples {
    /// The geometry.
    pub geometry: PlateGeometry,
    /// Ground reaction force on the subject (N, lab), per analog sample.
    pub force: Vec<Vector3<f64>>,
    /// Its moment about the surface centre S (N·m, lab), per analog sample.
    pub moment: Vec<Vector3<f64>>,
    /// The baseline subtracted.
    pub baseline: Baseline,
    /// Whether the channels store the action on the plate (so the sign was turned).
    pub stored_action: bool,
    /// What the decoder assumed (a channel unit it does not know).
    pub notes: Vec<String>,
}

/// The ground reaction of one platform at the point rate: see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateLoads {
    /// The platform, 0-based index into [`Trial::force_platforms`].
    pub plate: usize,
    /// Its C3D type.
    pub kind: i32,
    /// The geometry.
    pub geometry: PlateGeometry,
    /// Ground reaction force on the subject (N, lab), per frame.
    pub force: Vec<Vector3<f64>>,
    /// Its moment about the surface centre S (N·m, lab), per frame.
    pub moment: Vec<Vector3<f64>>,
    /// Centre of pressure (m, lab) on the surface; missing below the threshold.
    pub cop: Vec<Option<Vector3<f64>>>,
    /// Free moment about the upward normal (N·m); missing below the threshold.
    pub free_moment: Vec<Option<f64>>,
    /// The threshold used (N).
    pub threshold_n: f64,
    /// The baseline subtracted.
    pub baseline: Baseline,
    /// Whether the channels store the action on the plate (so the sign was turned).
    pub stored_action: bool,
    /// What the decoder assumed (a channel unit it does not know).
    pub notes: Vec<String>,
}

impl PlateLoads {
    /// Whether frame `t` is loaded (vertical force at least the threshold).
    pub fn loaded(&self, t: usize) -> bool {
        self.cop.get(t).is_some_and(|c| c.is_some())
    }

    /// The vertical force `F · n` (N) in frame `t`.
    pub fn vertical(&self, t: usize) -> f64 {
        self.force[t].dot(&self.geometry.normal_up())
    }

    /// Runs of consecutive loaded frames, `(first, last)` inclusive.
    pub fn contacts(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut start = None;
        for t in 0..self.cop.len() {
            match (self.loaded(t), start) {
                (true, None) => start = Some(t),
                (false, Some(s)) => {
                    out.push((s, t - 1));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            out.push((s, self.cop.len() - 1));
        }
        out
    }
}

/// Channel roles per type, in CHANNEL order.
fn roles(kind: i32) -> &'static [&'static str] {
    match kind {
        1 => &["Fx", "Fy", "Fz", "COPx", "COPy", "Tz"],
        2 | 4 => &["Fx", "Fy", "Fz", "Mx", "My", "Mz"],
        3 => &["Fx12", "Fx34", "Fy14", "Fy23", "Fz1", "Fz2", "Fz3", "Fz4"],
        _ => &[],
    }
}

/// What a channel's values are.
#[derive(Clone, Copy, PartialEq)]
enum Quantity {
    Force,
    Moment,
    Length,
}

fn unit_scale(unit: &str, q: Quantity, length_m: f64) -> Option<f64> {
    let u: String = unit
        .trim()
        .trim_matches('\0')
        .chars()
        .filter(|c| !matches!(c, ' ' | '.' | '*' | '·' | '-'))
        .collect::<String>()
        .to_ascii_lowercase();
    match q {
        Quantity::Force => match u.as_str() {
            "" | "n" => Some(1.0),
            "kn" => Some(1e3),
            _ => None,
        },
        Quantity::Moment => match u.as_str() {
            "" => Some(length_m),
            "nm" => Some(1.0),
            "nmm" => Some(1e-3),
            "ncm" => Some(1e-2),
            "knm" => Some(1e3),
            _ => None,
        },
        Quantity::Length => match u.as_str() {
            "" => Some(length_m),
            "m" => Some(1.0),
            "mm" => Some(1e-3),
            "cm" => Some(1e-2),
            _ => None,
        },
    }
}

/// The plate's channels as slices of physical values, with their unit scale to SI.
struct Wired<'a> {
    values: Vec<&'a [f64]>,
    scale: Vec<f64>,
    notes: Vec<String>,
}

fn wire<'a>(trial: &'a Trial, plate: usize, p: &ForcePlatform) -> Result<Wired<'a>, PlateError> {
    let source = trial.source_name();
    let n_analog = trial.analog.as_ref().map_or(0, |a| a.channels.len());
    let roles = roles(p.kind);
    let mut values = Vec::with_capacity(roles.len());
    let mut scale = Vec::with_capacity(roles.len());
    let mut notes = Vec::new();
    let analog = trial.analog.as_ref();
    for (k, &which) in roles.iter().enumerate() {
        let missing = |why: String| PlateError::MissingChannel {
            source_name: source.clone(),
            plate: plate + 1,
            which,
            entry: k + 1,
            why,
            n_analog,
        };
        let ch = match p.channels.get(k) {
            None => {
                return Err(missing(format!(
                "is not given (CHANNEL lists {} channels for a type-{} platform, which needs {})",
                p.channels.len(),
                p.kind,
                roles.len()
            )))
            }
            Some(None) => return Err(missing("is 0 or names no analog channel".into())),
            Some(Some(c)) => *c,
        };
        let Some(c) = analog.and_then(|a| a.channels.get(ch)) else {
            return Err(missing(format!("names analog channel {}", ch + 1)));
        };
        let q = match (p.kind, k) {
            (1, 3) | (1, 4) => Quantity::Length,
            (1, 5) => Quantity::Moment,
            (2, 3..=5) => Quantity::Moment,
            (4, _) => Quantity::Force, // scaled by the calibration matrix below
            _ => Quantity::Force,
        };
        let s = if p.kind == 4 {
            Some(1.0)
        } else {
            unit_scale(&c.unit, q, trial.units.to_metres())
        };
        let s = match s {
            Some(s) => s,
            None => {
                let (what, assumed) = match q {
                    Quantity::Force => ("force", "N".to_string()),
                    Quantity::Moment => ("moment", format!("N·{}", trial.units)),
                    Quantity::Length => ("length", trial.units.to_string()),
                };
                notes.push(format!(
                    "analog channel {} ({:?}, the plate's {which}) says its unit is {:?}, not a {what} unit: taken as {assumed}",
                    ch + 1,
                    c.label,
                    c.unit
                ));
                unit_scale("", q, trial.units.to_metres()).unwrap_or(1.0)
            }
        };
        values.push(c.values.as_slice());
        scale.push(s);
    }
    Ok(Wired {
        values,
        scale,
        notes,
    })
}

/// The decoder of one plate type: channel values (SI, baseline removed) → force and moment about
/// S, plate axes.
enum Decoder {
    Type1,
    Type2 {
        origin: Vector3<f64>,
    },
    Type3 {
        a: f64,
        b: f64,
        az0: f64,
    },
    Type4 {
        cal: Box<Matrix6<f64>>,
        origin: Vector3<f64>,
        moment_scale: f64,
    },
}

impl Decoder {
    #[inline]
    fn decode(&self, v: &[f64]) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Decoder::Type1 => {
                let f = Vector3::new(v[0], v[1], v[2]);
                let cop = Vector3::new(v[3], v[4], 0.0);
                let mut m = cop.cross(&f);
                m.z += v[5];
                (f, m)
            }
            Decoder::Type2 { origin } => {
                let f = Vector3::new(v[0], v[1], v[2]);
                let m = Vector3::new(v[3], v[4], v[5]) + f.cross(origin);
                (f, m)
            }
            Decoder::Type3 { a, b, az0 } => {
                let f = Vector3::new(v[0] + v[1], v[2] + v[3], v[4] + v[5] + v[6] + v[7]);
                let m0 = Vector3::new(
                    b * (v[4] + v[5] - v[6] - v[7]),
                    a * (-v[4] + v[5] + v[6] - v[7]),
                    b * (v[1] - v[0]) + a * (v[2] - v[3]),
                );
                (f, m0 + f.cross(&Vector3::new(0.0, 0.0, *az0)))
            }
            Decoder::Type4 {
                cal,
                origin,
                moment_scale,
            } => {
                let out = **cal * Vector6::from_column_slice(&v[..6]);
                let f = Vector3::new(out[0], out[1], out[2]);
                let m = Vector3::new(out[3], out[4], out[5]) * *moment_scale + f.cross(origin);
                (f, m)
            }
        }
    }
}

fn decoder(trial: &Trial, plate: usize, p: &ForcePlatform) -> Result<Decoder, PlateError> {
    let o = Vector3::from(p.origin);
    // Types 2 and 4: the vector from the sensor origin to the surface centre has z ≤ 0.
    let origin = if o.z > 0.0 { -o } else { o };
    Ok(match p.kind {
        1 => Decoder::Type1,
        2 => Decoder::Type2 { origin },
        3 => Decoder::Type3 {
            a: o.x,
            b: o.y,
            az0: -o.z.abs(),
        },
        4 => {
            let values = p.cal_matrix.as_deref().unwrap_or(&[]);
            if values.len() != 36 {
                return Err(PlateError::CalMatrix {
                    source_name: trial.source_name(),
                    plate: plate + 1,
                    values: values.len(),
                });
            }
            // Stored column by column: value k is row k % 6, column k / 6.
            let cal = Box::new(Matrix6::from_column_slice(values));
            Decoder::Type4 {
                cal,
                origin,
                moment_scale: trial.units.to_metres(),
            }
        }
        kind => {
            return Err(PlateError::UnknownType {
                source_name: trial.source_name(),
                plate: plate + 1,
                kind,
            })
        }
    })
}

/// Analog samples per frame, checked against the trial.
fn samples_per_frame(trial: &Trial, plate: usize) -> Result<usize, PlateError> {
    let err = |what: String| PlateError::Analog {
        source_name: trial.source_name(),
        plate: plate + 1,
        what,
    };
    let Some(a) = trial.analog.as_ref().filter(|a| !a.channels.is_empty()) else {
        return Err(err("the trial has no analog channels for it".into()));
    };
    let ratio = a.rate_hz / trial.point_rate_hz;
    let apf = ratio.round();
    if !(apf >= 1.0 && (ratio - apf).abs() < 1e-6 * apf) {
        return Err(err(format!(
            "the analog rate {} Hz is not a whole multiple of the point rate {} Hz",
            a.rate_hz, trial.point_rate_hz
        )));
    }
    let apf = apf as usize;
    let n = a.samples_per_channel();
    if n < trial.n_frames() * apf {
        return Err(err(format!(
            "the analog channels hold {n} samples, {} frames × {apf} need {}",
            trial.n_frames(),
            trial.n_frames() * apf
        )));
    }
    Ok(apf)
}

/// Decodes platform `plate` (0-based) of `trial` at the analog rate: see the module
/// documentation. With `baseline`, the zero baseline is subtracted; `threshold_n` decides which
/// samples are loaded (for the baseline and the sign).
pub fn plate_samples(
    trial: &Trial,
    plate: usize,
    baseline: bool,
    threshold_n: f64,
) -> Result<PlateSamples, PlateError> {
    let p = trial
        .force_platforms
        .get(plate)
        .ok_or_else(|| PlateError::Analog {
            source_name: trial.source_name(),
            plate: plate + 1,
            what: format!(
                "the trial has {} force platforms",
                trial.force_platforms.len()
            ),
        })?;
    let dec = decoder(trial, plate, p)?;
    let geometry = PlateGeometry::from_corners(&p.corners).map_err(|what| PlateError::Corners {
        source_name: trial.source_name(),
        plate: plate + 1,
        what,
    })?;
    let apf = samples_per_frame(trial, plate)?;
    let wired = wire(trial, plate, p)?;
    let n = trial.n_frames() * apf;
    let k = wired.values.len();
    let mut row = vec![0.0; k];
    let mut offsets = vec![0.0; k];
    let r = geometry.axes;
    let up_plate = -Vector3::z(); // the upward normal in plate axes
    let decode_at = |i: usize, offsets: &[f64], row: &mut [f64]| {
        for c in 0..k {
            row[c] = (wired.values[c][i] - offsets[c]) * wired.scale[c];
        }
        dec.decode(row)
    };

    // Baseline.
    let mut base = Baseline::None;
    if baseline {
        let zero_range = p.zero.and_then(|[a, b]| {
            let first = a.checked_sub(trial.first_frame)? as usize;
            let last = b.checked_sub(trial.first_frame)? as usize;
            (last < trial.n_frames()).then_some((first * apf, (last + 1) * apf, a, b))
        });
        let is_offset = |c: usize| !(p.kind == 1 && (c == 3 || c == 4));
        if let Some((s0, s1, a, b)) = zero_range {
            for (c, o) in offsets.iter_mut().enumerate() {
                if is_offset(c) {
                    *o = wired.values[c][s0..s1].iter().sum::<f64>() / (s1 - s0) as f64;
                }
            }
            base = Baseline::Zero {
                first_frame: a,
                last_frame: b,
            };
        } else {
            // Unloaded samples, at least 50 ms from any loaded one.
            let loaded: Vec<bool> = (0..n)
                .map(|i| {
                    let (f, _) = decode_at(i, &offsets, &mut row);
                    f.dot(&up_plate).abs() >= threshold_n
                })
                .collect();
            let guard = ((0.05 * trial.point_rate_hz * apf as f64).ceil() as usize).max(1);
            let mut far = vec![true; n];
            let mut last_loaded: Option<usize> = None;
            for i in 0..n {
                if loaded[i] {
                    last_loaded = Some(i);
                }
                if last_loaded.is_some_and(|l| i - l <= guard) {
                    far[i] = false;
                }
            }
            let mut next_loaded: Option<usize> = None;
            for i in (0..n).rev() {
                if loaded[i] {
                    next_loaded = Some(i);
                }
                if next_loaded.is_some_and(|l| l - i <= guard) {
                    far[i] = false;
                }
            }
            let count = far.iter().filter(|&&f| f).count();
            if count >= 20 {
                for (c, o) in offsets.iter_mut().enumerate() {
                    if is_offset(c) {
                        let s: f64 = (0..n).filter(|&i| far[i]).map(|i| wired.values[c][i]).sum();
                        *o = s / count as f64;
                    }
                }
                base = Baseline::Unloaded { samples: count };
            }
        }
    }

    let mut force = Vec::with_capacity(n);
    let mut moment = Vec::with_capacity(n);
    let mut vertical_sum = 0.0;
    for i in 0..n {
        let (f, m) = decode_at(i, &offsets, &mut row);
        let v = f.dot(&up_plate);
        if v.abs() >= threshold_n {
            vertical_sum += v;
        }
        force.push(r * f);
        moment.push(r * m);
    }
    let stored_action = vertical_sum < 0.0;
    if stored_action {
        for (f, m) in force.iter_mut().zip(moment.iter_mut()) {
            *f = -*f;
            *m = -*m;
        }
    }
    Ok(PlateSamples {
        geometry,
        force,
        moment,
        baseline: base,
        stored_action,
        notes: wired.notes,
    })
}

/// Averages analog samples over each frame's sampling interval, centred on the frame's time
/// (sample `t · apf`): `apf` samples with equal weights when `apf` is odd, `apf + 1` with the
/// two end samples at half weight when it is even; truncated (and renormalised) at the ends.
pub fn to_point_rate(x: &[Vector3<f64>], apf: usize, n_frames: usize) -> Vec<Vector3<f64>> {
    let n = x.len();
    (0..n_frames)
        .map(|t| {
            let c = (t * apf) as isize;
            let h = (apf / 2) as isize;
            let mut sum = Vector3::zeros();
            let mut w = 0.0;
            for i in (c - h)..=(c + h) {
                if i < 0 || i as usize >= n {
                    continue;
                }
                let wi = if apf % 2 == 0 && (i == c - h || i == c + h) {
                    0.5
                } else {
                    1.0
                };
                sum += x[i as usize] * wi;
                w += wi;
            }
            sum / w
        })
        .collect()
}

/// The ground reaction of platform `plate` (0-based) at the point rate: see the module
/// documentation.
pub fn plate_loads(
    trial: &Trial,
    plate: usize,
    opts: &PlateOptions,
) -> Result<PlateLoads, PlateError> {
    let s = plate_samples(trial, plate, opts.baseline, opts.threshold_n)?;
    let apf = samples_per_frame(trial, plate)?;
    let n = trial.n_frames();
    let mut force = to_point_rate(&s.force, apf, n);
    let mut moment = to_point_rate(&s.moment, apf, n);
    if let Some(filter) = &opts.lowpass {
        lowpass_vectors(&mut force, filter);
        lowpass_vectors(&mut moment, filter);
    }
    let g = s.geometry;
    let up = g.normal_up();
    let rt = g.axes.transpose();
    let mut cop = Vec::with_capacity(n);
    let mut free_moment = Vec::with_capacity(n);
    for (f, m) in force.iter().zip(&moment) {
        if f.dot(&up) >= opts.threshold_n {
            let fp = rt * f;
            let mp = rt * m;
            let d = Vector3::new(-mp.y / fp.z, mp.x / fp.z, 0.0);
            let p = g.centre + g.axes * d;
            let t = (m - (p - g.centre).cross(f)).dot(&up);
            cop.push(Some(p));
            free_moment.push(Some(t));
        } else {
            cop.push(None);
            free_moment.push(None);
        }
    }
    Ok(PlateLoads {
        plate,
        kind: trial.force_platforms[plate].kind,
        geometry: g,
        force,
        moment,
        cop,
        free_moment,
        threshold_n: opts.threshold_n,
        baseline: s.baseline,
        stored_action: s.stored_action,
        notes: s.notes,
    })
}

/// Zero-lag low-pass of each component of a complete series (no gaps in analog data).
///
/// A ground reaction is exactly constant (zero) between contacts, where the filter's state
/// would decay into subnormal numbers, which the processor computes a hundred times slower. A
/// ramp is added before filtering and taken off after: the zero-lag filter passes a ramp
/// unchanged (unit gain, symmetric response; the odd reflection at the ends extends it), so the
/// result is the same to rounding, and the state never decays.
pub fn lowpass_vectors(x: &mut [Vector3<f64>], filter: &Butterworth) {
    let pad = filter.default_pad_len();
    let ramp = |i: usize| i as f64 * 1e-3;
    for c in 0..3 {
        let mut col: Vec<f64> = x.iter().enumerate().map(|(i, v)| v[c] + ramp(i)).collect();
        if filter.filtfilt(&mut col, pad) {
            for (i, (v, y)) in x.iter_mut().zip(col).enumerate() {
                v[c] = y - ramp(i);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_give_the_specification_axes() {
        // Qualisys.c3d plate 1: x = lab +y, y = lab +x, z = lab −z.
        let g = PlateGeometry::from_corners(&[
            [0.508, 0.464, 0.0],
            [0.508, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, 0.464, 0.0],
        ])
        .unwrap();
        assert!((g.axes.column(0) - Vector3::y()).norm() < 1e-12);
        assert!((g.axes.column(1) - Vector3::x()).norm() < 1e-12);
        assert!((g.axes.column(2) + Vector3::z()).norm() < 1e-12);
        assert!((g.centre - Vector3::new(0.254, 0.232, 0.0)).norm() < 1e-12);
        assert_eq!(g.normal_up(), Vector3::z());
        assert!(g.contains(&Vector3::new(0.5, 0.46, 0.3), 0.0));
        assert!((g.outside_by(&Vector3::new(0.6, 0.232, 0.0)) - 0.092).abs() < 1e-12);
    }

    #[test]
    fn centred_average_is_in_step_with_the_frames() {
        // A ramp sampled 4× per frame: the centred average at frame t is the ramp at t.
        let x: Vec<Vector3<f64>> = (0..40)
            .map(|i| Vector3::new(i as f64 / 4.0, 0.0, 0.0))
            .collect();
        let y = to_point_rate(&x, 4, 10);
        for (t, v) in y.iter().enumerate().skip(1).take(8) {
            assert!((v.x - t as f64).abs() < 1e-12, "{t}: {}", v.x);
        }
        let y = to_point_rate(&x[..30], 3, 10);
        assert!((y[5].x - 15.0 / 4.0).abs() < 1e-12);
    }

    #[test]
    fn units_are_read_as_files_write_them() {
        assert_eq!(unit_scale("Nmm", Quantity::Moment, 1e-3), Some(1e-3));
        assert_eq!(unit_scale("N.m", Quantity::Moment, 1e-3), Some(1.0));
        assert_eq!(unit_scale("", Quantity::Moment, 1e-3), Some(1e-3));
        assert_eq!(unit_scale(" N ", Quantity::Force, 1e-3), Some(1.0));
        assert_eq!(unit_scale("V", Quantity::Force, 1e-3), None);
        assert_eq!(unit_scale("mm", Quantity::Length, 1.0), Some(1e-3));
    }
}
