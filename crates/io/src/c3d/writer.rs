//! Writing a [`Trial`] as C3D: Intel processor type, float storage (POINT:SCALE negative),
//! residual 0.0 for a present point and -1.0 for a missing one (written as 0, 0, 0).
//!
//! The parameters the trial was read with, when given ([`write_with_parameters`]), are kept; those that
//! describe the data are rewritten so that the file is self-consistent: POINT (USED, FRAMES,
//! LONG_FRAMES, LABELS, LABELS2..., DESCRIPTIONS..., SCALE, RATE, UNITS, DATA_START), ANALOG (USED,
//! LABELS..., DESCRIPTIONS..., UNITS..., SCALE... = 1, OFFSET... = 0, GEN_SCALE = 1, RATE,
//! FORMAT), EVENT (USED, TIMES, LABELS, CONTEXTS), FORCE_PLATFORM (USED, TYPE, CORNERS, ORIGIN,
//! CHANNEL, CAL_MATRIX) and TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD. Lists longer than 255
//! entries continue in `LABELS2`, `LABELS3`... as ezc3d and Vicon write them. A trial made in
//! memory gets a minimal parameter section (POINT, ANALOG, FORCE_PLATFORM, and EVENT when it
//! has events). Points are written in the trial's `units`; analog values as floats in
//! physical units.
//!
//! A trial longer than 65535 frames is written as Vicon and C3Dserver write one: POINT:FRAMES
//! = 65535, the count in POINT:LONG_FRAMES (a float) and the frame range in
//! TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD, so that a reader that knows either convention
//! reads it whole (py-c3d 0.6 takes the TRIAL range, ezc3d 1.7.2 LONG_FRAMES). A float
//! POINT:FRAMES, which linkfit wrote before and still reads, makes ezc3d refuse the file.

use std::io::Write;
use std::path::Path;

use super::header::{Header, BLOCK};
use super::parameters::{ParamData, Parameter, Parameters};
use crate::{atomic::write_atomic, Error, ErrorKind};
use linkfit_data::trial::Trial;

/// Most entries in one parameter dimension.
const MAX_DIM: usize = 255;

/// Writes `trial` to `path` as C3D, atomically, with a minimal parameter section.
pub fn write(path: &Path, trial: &Trial) -> Result<(), Error> {
    write_with_parameters(path, trial, None)
}

/// Writes `trial` to `path` as C3D, atomically, keeping the parameter section `parameters`
/// (the one the trial was read with) and rewriting what describes the data.
pub fn write_with_parameters(
    path: &Path,
    trial: &Trial,
    parameters: Option<&Parameters>,
) -> Result<(), Error> {
    let plan =
        Plan::new(trial, parameters).map_err(|m| Error::new(path, ErrorKind::Unwritable(m)))?;
    write_atomic(path, |w| plan.write_to(w, trial))
}

/// The whole file as bytes (for tests and in-memory use), keeping `parameters` when given.
pub fn to_bytes(trial: &Trial, parameters: Option<&Parameters>) -> Result<Vec<u8>, String> {
    let plan = Plan::new(trial, parameters)?;
    let mut out = Vec::with_capacity(plan.head.len() + plan.frame_bytes * trial.n_frames());
    plan.write_to(&mut out, trial).map_err(|e| e.to_string())?;
    Ok(out)
}

/// Header and parameter bytes, and what the frames need.
struct Plan {
    head: Vec<u8>,
    samples_per_frame: usize,
    from_m: f64,
    frame_bytes: usize,
}

impl Plan {
    fn new(trial: &Trial, parameters: Option<&Parameters>) -> Result<Plan, String> {
        let n_frames = trial.n_frames();
        let n_markers = trial.markers.n_markers();
        if !(trial.point_rate_hz.is_finite() && trial.point_rate_hz > 0.0) {
            return Err(format!("the point rate is {} Hz", trial.point_rate_hz));
        }
        if n_markers > 65535 {
            return Err(format!("{n_markers} markers (C3D holds at most 65535)"));
        }
        beyond_float_range(trial)?;
        let (n_analog, spf) = match &trial.analog {
            Some(a) if !a.channels.is_empty() => {
                let ratio = a.rate_hz / trial.point_rate_hz;
                let spf = ratio.round();
                if !(spf >= 1.0 && (ratio - spf).abs() < 1e-6 * spf) {
                    return Err(format!(
                        "the analog rate {} Hz is not a whole multiple of the point rate {} Hz",
                        a.rate_hz, trial.point_rate_hz
                    ));
                }
                let spf = spf as usize;
                for c in &a.channels {
                    if c.values.len() != n_frames * spf {
                        return Err(format!(
                            "analog channel {:?} has {} samples where {} frames × {} need {}",
                            c.label,
                            c.values.len(),
                            n_frames,
                            spf,
                            n_frames * spf
                        ));
                    }
                }
                (a.channels.len(), spf)
            }
            _ => (0, 0),
        };
        if n_analog > 65535 || spf > 65535 {
            return Err(format!(
                "{n_analog} analog channels × {spf} samples per frame do not fit C3D"
            ));
        }
        let from_m = 1.0 / trial.units.to_metres();
        let mut ps = parameters.cloned().unwrap_or_default();
        let old_scale = ps
            .get_float("POINT", "SCALE")
            .filter(|s| s.is_finite() && *s != 0.0)
            .map_or(0.1, f64::abs);
        let scale = -(old_scale as f32);
        set_point(&mut ps, trial, scale);
        set_analog(&mut ps, trial, n_analog, spf);
        set_events(&mut ps, trial);
        set_force_platforms(&mut ps, trial, from_m);
        set_trial_range(&mut ps, trial);

        // DATA_START depends on the size of the section that holds it: write it twice.
        ps.group_mut("POINT").set(Parameter::int("DATA_START", 0));
        let mut section = ps.to_intel_bytes()?;
        let data_block = 2 + section.len() / BLOCK;
        ps.group_mut("POINT")
            .set(Parameter::int("DATA_START", data_block as u16 as i16));
        section = ps.to_intel_bytes()?;
        if 2 + section.len() / BLOCK != data_block || data_block > 65535 {
            return Err("the parameter section does not fit".into());
        }
        let first = trial.first_frame.min(65535) as u16;
        let last = (trial.first_frame as u64 + n_frames.max(1) as u64 - 1).min(65535) as u16;
        let header = Header {
            parameter_block: 2,
            points: n_markers as u16,
            analog_values_per_frame: (n_analog * spf).min(65535) as u16,
            first_frame: first,
            last_frame: if n_frames == 0 { first } else { last },
            max_gap: 0,
            scale,
            data_start_block: data_block as u16,
            analog_samples_per_frame: spf as u16,
            rate: trial.point_rate_hz as f32,
            events: Vec::new(),
        };
        let mut head = header.to_intel_bytes().to_vec();
        head.extend_from_slice(&section);
        Ok(Plan {
            head,
            samples_per_frame: spf,
            from_m,
            frame_bytes: (4 * n_markers + n_analog * spf) * 4,
        })
    }

    fn write_to(&self, w: &mut impl Write, trial: &Trial) -> std::io::Result<()> {
        w.write_all(&self.head)?;
        let n = trial.markers.n_markers();
        let raw = trial.markers.raw_metres();
        let channels = trial.analog.as_ref().map_or(&[][..], |a| &a.channels[..]);
        let spf = self.samples_per_frame;
        let mut buf = Vec::with_capacity(self.frame_bytes);
        for f in 0..trial.n_frames() {
            buf.clear();
            for p in &raw[f * n..(f + 1) * n] {
                if p.iter().all(|v| v.is_finite()) {
                    for v in p {
                        buf.extend_from_slice(&((v * self.from_m) as f32).to_le_bytes());
                    }
                    buf.extend_from_slice(&0.0f32.to_le_bytes());
                } else {
                    buf.extend_from_slice(&[0u8; 12]);
                    buf.extend_from_slice(&(-1.0f32).to_le_bytes());
                }
            }
            for s in 0..spf {
                for c in channels {
                    buf.extend_from_slice(&(c.values[f * spf + s] as f32).to_le_bytes());
                }
            }
            w.write_all(&buf)?;
        }
        // Pad the data section to a whole block, as C3D readers expect.
        let total = self.head.len() + self.frame_bytes * trial.n_frames();
        let pad = (BLOCK - total % BLOCK) % BLOCK;
        w.write_all(&vec![0u8; pad])
    }
}

/// A count as C3D stores it in an int16 (values above 32767 as their unsigned bits).
fn count_param(name: &str, n: usize) -> Parameter {
    if n <= 65535 {
        Parameter::int(name, n as u16 as i16)
    } else {
        Parameter::float(name, n as f32)
    }
}

/// POINT:FRAMES, and POINT:LONG_FRAMES when the trial is long or the parameters had it: a
/// trial of more than 65535 frames gets POINT:FRAMES = 65535 (an integer at all its 16 bits,
/// as Vicon writes it; a float there makes ezc3d refuse the file) and its count in
/// POINT:LONG_FRAMES (a float, as C3Dserver writes it), besides the frame range in
/// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD ([`set_trial_range`]).
fn set_frame_count(g: &mut super::parameters::Group, n: usize) {
    g.set(count_param("FRAMES", n.min(65535)));
    let had_long = g
        .get("LONG_FRAMES")
        .map(|p| matches!(p.data, ParamData::Int(_)));
    match had_long {
        Some(true) if n <= 32767 => g.set(Parameter::int("LONG_FRAMES", n as i16)),
        Some(_) => g.set(Parameter::float("LONG_FRAMES", n as f32)),
        None if n > 65535 => g.set(Parameter::float("LONG_FRAMES", n as f32)),
        None => {}
    }
}

/// Removes `BASE`, `BASE2`, `BASE3`... and writes `values` split 255 to a parameter.
fn set_split<T: Clone>(
    ps: &mut Parameters,
    group: &str,
    base: &str,
    values: &[T],
    make: impl Fn(&str, &[T]) -> Parameter,
) {
    set_split_by(ps, group, base, values, MAX_DIM, make)
}

/// Like [`set_split`], `chunk` values to a parameter.
fn set_split_by<T: Clone>(
    ps: &mut Parameters,
    group: &str,
    base: &str,
    values: &[T],
    chunk: usize,
    make: impl Fn(&str, &[T]) -> Parameter,
) {
    let g = ps.group_mut(group);
    let mut kept_description = String::new();
    if let Some(p) = g.get(base) {
        kept_description = p.description.clone();
    }
    g.remove(base);
    let mut i = 2;
    while g.get(&format!("{base}{i}")).is_some() {
        g.remove(&format!("{base}{i}"));
        i += 1;
    }
    let chunks: Vec<&[T]> = if values.is_empty() {
        vec![&values[..0]]
    } else {
        values.chunks(chunk).collect()
    };
    for (k, chunk) in chunks.into_iter().enumerate() {
        let name = if k == 0 {
            base.to_string()
        } else {
            format!("{base}{}", k + 1)
        };
        let mut p = make(&name, chunk);
        if k == 0 {
            p.description = kept_description.clone();
        }
        g.set(p);
    }
}

fn strings_param(name: &str, v: &[String]) -> Parameter {
    Parameter::strings(name, v)
}

/// The file's strings `BASE...` padded or cut to `n` entries.
fn resized(ps: &Parameters, group: &str, base: &str, n: usize) -> Vec<String> {
    let mut v = ps.get_strings_continued(group, base).unwrap_or_default();
    v.resize(n, String::new());
    v
}

fn set_point(ps: &mut Parameters, trial: &Trial, scale: f32) {
    let labels = trial.markers.labels().to_vec();
    let n = labels.len();
    let descriptions = resized(ps, "POINT", "DESCRIPTIONS", n);
    set_split(ps, "POINT", "LABELS", &labels, strings_param);
    set_split(ps, "POINT", "DESCRIPTIONS", &descriptions, strings_param);
    let g = ps.group_mut("POINT");
    g.set(count_param("USED", n));
    set_frame_count(g, trial.n_frames());
    g.set(Parameter::float("SCALE", scale));
    g.set(Parameter::float("RATE", trial.point_rate_hz as f32));
    g.set(Parameter::string("UNITS", trial.units.as_str()));
}

fn set_analog(ps: &mut Parameters, trial: &Trial, n: usize, spf: usize) {
    let empty = Vec::new();
    let channels = trial
        .analog
        .as_ref()
        .map_or(&empty, |a| &a.channels)
        .as_slice();
    let labels: Vec<String> = channels.iter().map(|c| c.label.clone()).collect();
    let units: Vec<String> = channels.iter().map(|c| c.unit.clone()).collect();
    let descriptions: Vec<String> = channels.iter().map(|c| c.description.clone()).collect();
    set_split(ps, "ANALOG", "LABELS", &labels, strings_param);
    set_split(ps, "ANALOG", "DESCRIPTIONS", &descriptions, strings_param);
    set_split(ps, "ANALOG", "UNITS", &units, strings_param);
    set_split(ps, "ANALOG", "SCALE", &vec![1.0f32; n], |name, v| {
        Parameter::floats(name, vec![v.len()], v.to_vec())
    });
    set_split(ps, "ANALOG", "OFFSET", &vec![0i16; n], |name, v| {
        Parameter::ints(name, v.to_vec())
    });
    let g = ps.group_mut("ANALOG");
    g.set(count_param("USED", n));
    g.set(Parameter::float("GEN_SCALE", 1.0));
    // No channels: rate 0, as the header's 0 samples per frame says (py-c3d refuses a file
    // whose ANALOG:RATE / POINT:RATE differs from the header's samples per frame).
    let rate = if n > 0 {
        trial.point_rate_hz * spf as f64
    } else {
        0.0
    };
    g.set(Parameter::float("RATE", rate as f32));
    g.set(Parameter::string("FORMAT", "SIGNED"));
    g.remove("BITS");
    g.set(Parameter::int("BITS", 16));
}

fn set_events(ps: &mut Parameters, trial: &Trial) {
    let n = trial.events.len();
    if n == 0 {
        ps.remove_group("EVENT");
        return;
    }
    let old_n = ps.get_count("EVENT", "USED");
    let g = ps.group_mut("EVENT");
    if old_n != Some(n) {
        // Per-event parameters of another number of events no longer describe these.
        g.parameters.clear();
    }
    let mut times = Vec::with_capacity(2 * n);
    for e in &trial.events {
        let minutes = (e.time_s / 60.0).floor();
        times.push(minutes as f32);
        times.push((e.time_s - 60.0 * minutes) as f32);
    }
    let labels: Vec<String> = trial.events.iter().map(|e| e.label.clone()).collect();
    let contexts: Vec<String> = trial.events.iter().map(|e| e.context.clone()).collect();
    set_split(ps, "EVENT", "LABELS", &labels, strings_param);
    set_split(ps, "EVENT", "CONTEXTS", &contexts, strings_param);
    set_split_by(ps, "EVENT", "TIMES", &times, 2 * MAX_DIM, |name, v| {
        Parameter::floats(name, vec![2, v.len() / 2], v.to_vec())
    });
    let g = ps.group_mut("EVENT");
    g.set(count_param("USED", n));
}

fn set_force_platforms(ps: &mut Parameters, trial: &Trial, from_m: f64) {
    let fps = &trial.force_platforms;
    let n = fps.len();
    let g = ps.group_mut("FORCE_PLATFORM");
    g.set(count_param("USED", n));
    for name in ["TYPE", "CORNERS", "ORIGIN", "CHANNEL", "CAL_MATRIX"] {
        if n == 0 {
            g.remove(name);
        }
    }
    if n == 0 {
        return;
    }
    g.set(Parameter::ints(
        "TYPE",
        fps.iter().map(|p| p.kind as i16).collect(),
    ));
    let mut corners = Vec::with_capacity(12 * n);
    let mut origin = Vec::with_capacity(3 * n);
    for p in fps {
        corners.extend(p.corners.iter().flatten().map(|v| (v * from_m) as f32));
        origin.extend(p.origin.iter().map(|v| (v * from_m) as f32));
    }
    g.set(Parameter::floats("CORNERS", vec![3, 4, n], corners));
    if let Some([a, b]) = fps.iter().find_map(|p| p.zero) {
        let z = |v: u32| v.min(32767) as i16;
        g.set(Parameter::ints("ZERO", vec![z(a), z(b)]));
    }
    g.set(Parameter::floats("ORIGIN", vec![3, n], origin));
    let per = fps.iter().map(|p| p.channels.len()).max().unwrap_or(0);
    let mut channels = Vec::with_capacity(per * n);
    for p in fps {
        for j in 0..per {
            let c = p.channels.get(j).copied().flatten();
            channels.push(c.map_or(0, |c| (c + 1).min(32767) as i16));
        }
    }
    g.set(Parameter::new(
        "CHANNEL",
        vec![per, n],
        ParamData::Int(channels),
    ));
    let cal_len = fps
        .iter()
        .filter_map(|p| p.cal_matrix.as_ref().map(Vec::len))
        .max()
        .unwrap_or(0);
    let side = (cal_len as f64).sqrt().round() as usize;
    if cal_len > 0 && side * side == cal_len && side <= MAX_DIM {
        let mut cal = Vec::with_capacity(cal_len * n);
        for p in fps {
            match &p.cal_matrix {
                Some(m) if m.len() == cal_len => cal.extend(m.iter().map(|&v| v as f32)),
                _ => cal.extend(std::iter::repeat_n(0.0f32, cal_len)),
            }
        }
        g.set(Parameter::floats("CAL_MATRIX", vec![side, side, n], cal));
    } else {
        g.remove("CAL_MATRIX");
    }
}

/// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (two 16-bit halves, low first) are updated
/// when present, and added when the frame numbers or the frame count do not fit 16 bits.
fn set_trial_range(ps: &mut Parameters, trial: &Trial) {
    let first = trial.first_frame as u64;
    let last = first + trial.n_frames().max(1) as u64 - 1;
    let present = ps.get("TRIAL", "ACTUAL_START_FIELD").is_some()
        || ps.get("TRIAL", "ACTUAL_END_FIELD").is_some();
    if !present && last <= 65535 && trial.n_frames() <= 65535 {
        return;
    }
    let halves = |v: u64| {
        vec![
            (v & 0xffff) as u16 as i16,
            ((v >> 16) & 0xffff) as u16 as i16,
        ]
    };
    let g = ps.group_mut("TRIAL");
    g.set(Parameter::ints("ACTUAL_START_FIELD", halves(first)));
    g.set(Parameter::ints("ACTUAL_END_FIELD", halves(last)));
}

/// An error naming the first sample that C3D's 32-bit floats cannot hold (it would be written
/// as an infinity): a marker coordinate in the trial's units, or an analog value.
fn beyond_float_range(trial: &Trial) -> Result<(), String> {
    let from_m = 1.0 / trial.units.to_metres();
    let too_big = |v: f64| v.is_finite() && v.abs() > f64::from(f32::MAX);
    let n = trial.markers.n_markers().max(1);
    let far = trial
        .markers
        .raw_metres()
        .iter()
        .enumerate()
        .find_map(|(i, p)| {
            p.iter()
                .map(|v| v * from_m)
                .find(|v| too_big(*v))
                .map(|v| (i, v))
        });
    if let Some((i, v)) = far {
        let label = trial
            .markers
            .labels()
            .get(i % n)
            .map_or("?", |s| s.as_str());
        return Err(format!(
            "marker {label} in frame {} is at {v:e} {}, beyond the range of C3D's 32-bit floats",
            u64::from(trial.first_frame) + (i / n) as u64,
            trial.units
        ));
    }
    for c in trial.analog.iter().flat_map(|a| &a.channels) {
        if let Some(v) = c.values.iter().find(|v| too_big(**v)) {
            return Err(format!(
                "analog channel {:?} holds {v:e}, beyond the range of C3D's 32-bit floats",
                c.label
            ));
        }
    }
    Ok(())
}
