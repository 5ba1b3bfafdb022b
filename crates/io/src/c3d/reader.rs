//! Decoding a whole C3D file held in memory into a [`Trial`].
//!
//! The parameters win over the header where the two disagree (POINT:USED, POINT:FRAMES,
//! POINT:RATE, POINT:SCALE, ANALOG:USED, ANALOG:RATE), as ezc3d does; the header gives the
//! first frame, the start of the data and, when the EVENT group is absent, the events.
//! Every count is checked against the file's real size before anything is allocated. When the
//! header's scale factor and POINT:SCALE disagree on integer data (every coordinate depends on
//! which is right), that is an error.
//!
//! **The number of frames.** POINT:FRAMES is a 16-bit integer in most files, so a trial of more
//! than 65535 frames (ten minutes at 200 Hz is 120,000) states its count elsewhere: Vicon in
//! TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD (each two 16-bit words, low first, forming a
//! 32-bit frame number; count = end − start + 1), C3Dserver in POINT:LONG_FRAMES (a float, or
//! an integer), other writers (linkfit's before) as a float POINT:FRAMES. All are read; the
//! count comes from POINT:FRAMES unless it is absent, zero or 65535 (all its bits), and then
//! from the long counts. It is checked against the data section: a section too short for it
//! keeps the complete frames it holds, or the largest other count it holds (as ezc3d keeps the
//! complete frames; none at all is an error). Every count that disagrees with the one read is a
//! warning naming both numbers ([`read_bytes_recording`], [`crate::Recording`]), and so is a
//! count of 65535 with no long count beside it when the data section holds more frames than
//! that and its padding to a 512-byte block: never a silent cut. (More data than the count says
//! is otherwise common and not reported: whole padding blocks, trailing records.)

use std::path::Path;

use super::header::{Header, Processor, BLOCK};
use super::parameters::{ParamData, Parameters};
use crate::{Error, ErrorKind, Recording};
use linkfit_data::trial::{
    Analog, AnalogChannel, Event, ForcePlatform, Format, LengthUnit, Markers, Trial,
};

/// How the numbers of the data section are stored.
#[derive(Debug, Clone, Copy)]
struct Layout {
    processor: Processor,
    float: bool,
    n_points: usize,
    n_analog: usize,
    samples_per_frame: usize,
    frame_bytes: usize,
}

/// Parses a C3D file from its bytes; `name` is only used in messages and as the trial's source.
pub fn read_bytes(bytes: &[u8], name: &Path) -> Result<Trial, Error> {
    read_bytes_with_parameters(bytes, name).map(|(trial, _)| trial)
}

/// [`read_bytes`], also returning the parameter section as read (for a writer that preserves
/// it: see [`super::write_with_parameters`]).
pub fn read_bytes_with_parameters(bytes: &[u8], name: &Path) -> Result<(Trial, Parameters), Error> {
    read_bytes_recording(bytes, name).map(|r| (r.trial, r.c3d.unwrap_or_default()))
}

/// [`read_bytes`], with the parameter section and the reader's warnings: a frame count that
/// the data section contradicts, counts that disagree (see the module documentation).
pub fn read_bytes_recording(bytes: &[u8], name: &Path) -> Result<Recording, Error> {
    let bad = |msg: String| Error::malformed(name, msg);
    if bytes.is_empty() {
        return Err(bad("the file is empty".into()));
    }
    // A file that is not a C3D at all (a PNG, text, a TRC renamed .c3d) says what it is; the
    // checks below are for C3D files that are damaged.
    match crate::sniff::sniff(&bytes[..bytes.len().min(BLOCK * 256)]) {
        crate::sniff::Content::C3d(_) => {}
        found => {
            return Err(Error::new(
                name,
                crate::ErrorKind::WrongFormat {
                    expected: "C3D",
                    found,
                },
            ))
        }
    }
    if bytes.len() < BLOCK {
        return Err(bad(format!(
            "the file is {} bytes long, shorter than a C3D header (512 bytes)",
            bytes.len()
        )));
    }
    if bytes[1] != 0x50 {
        return Err(bad(format!(
            "not a C3D file: its second byte is 0x{:02x}, where C3D has 0x50",
            bytes[1]
        )));
    }
    let pblock = bytes[0] as usize;
    if pblock < 2 {
        return Err(bad(format!(
            "the header puts the parameter section at block {pblock} (it must follow the header)"
        )));
    }
    let pstart = (pblock - 1) * BLOCK;
    let preamble = bytes.get(pstart..pstart + 4).ok_or_else(|| {
        bad(format!(
            "the parameter section should start at byte {pstart}, past the end of the file \
             ({} bytes)",
            bytes.len()
        ))
    })?;
    let processor = Processor::from_code(preamble[3]).ok_or_else(|| {
        bad(format!(
            "unknown processor type {} in the parameter section (expected 84 Intel, 85 DEC or \
             86 SGI/MIPS)",
            preamble[3]
        ))
    })?;
    let mut hblock = [0u8; BLOCK];
    hblock.copy_from_slice(&bytes[..BLOCK]);
    let header = Header::parse(&hblock, processor);
    let data_at = (header.data_start_block as usize).saturating_sub(1) * BLOCK;
    let section_end = if data_at > pstart {
        data_at
    } else {
        bytes.len()
    };
    let params = Parameters::parse(bytes, pstart + 4, section_end, processor).map_err(|e| {
        bad(format!(
            "bad parameter section at byte {}: {}",
            e.offset, e.message
        ))
    })?;
    let d = decode(bytes, name, &header, params, processor)?;
    Ok(Recording {
        trial: d.trial,
        c3d: Some(d.parameters),
        warnings: d.warnings,
    })
}

fn decode(
    bytes: &[u8],
    name: &Path,
    header: &Header,
    params: Parameters,
    processor: Processor,
) -> Result<Decoded, Error> {
    let bad = |msg: String| Error::malformed(name, msg);

    let n_points = params
        .get_count("POINT", "USED")
        .unwrap_or(header.points as usize);
    let point_rate = match params.get_float("POINT", "RATE") {
        Some(r) if r.is_finite() && r > 0.0 => r,
        _ => header.rate as f64,
    };
    if !(point_rate.is_finite() && point_rate > 0.0) {
        return Err(bad(format!(
            "the point rate is {point_rate} Hz (POINT:RATE and the header)"
        )));
    }
    let scale = match params.get_float("POINT", "SCALE") {
        Some(s) if s.is_finite() && s != 0.0 => s,
        _ => header.scale as f64,
    };
    if !scale.is_finite() {
        return Err(bad(format!("the point scale factor is {scale}")));
    }
    let float = scale < 0.0;
    let h = header.scale as f64;
    if h != 0.0 && h.is_finite() && (h < 0.0) != float {
        return Err(bad(format!(
            "the header's scale factor ({h}) and POINT:SCALE ({scale}) disagree on whether the \
             data are integers or floats"
        )));
    }
    if !float && h != 0.0 && h.is_finite() && (h - scale).abs() > 1e-4 * scale.abs() {
        return Err(bad(format!(
            "the header's scale factor ({h}) and POINT:SCALE ({scale}) disagree, and every \
             coordinate of this integer-stored file depends on which one is right"
        )));
    }

    // Analog channels and samples per point frame.
    let n_analog = params.get_count("ANALOG", "USED").unwrap_or_else(|| {
        header
            .analog_values_per_frame
            .checked_div(header.analog_samples_per_frame)
            .unwrap_or(0) as usize
    });
    let samples_per_frame = if n_analog == 0 {
        0
    } else {
        match params.get_float("ANALOG", "RATE") {
            Some(ar) if ar.is_finite() && ar > 0.0 => {
                let ratio = ar / point_rate;
                if (ratio - ratio.round()).abs() < 1e-6 * ratio.max(1.0) {
                    ratio.round() as usize
                } else {
                    ratio.trunc() as usize
                }
            }
            _ => header.analog_samples_per_frame as usize,
        }
    };
    if n_points > 65535 || n_analog > 65535 || samples_per_frame > 65535 {
        return Err(bad(format!(
            "impossible counts: {n_points} points, {n_analog} analog channels, \
             {samples_per_frame} analog samples per frame"
        )));
    }
    let word = if float { 4 } else { 2 };
    let frame_bytes = (4 * n_points + n_analog * samples_per_frame) * word;
    let layout = Layout {
        processor,
        float,
        n_points,
        n_analog,
        samples_per_frame,
        frame_bytes,
    };

    let data_block = if header.data_start_block > 0 {
        header.data_start_block as usize
    } else {
        params.get_count("POINT", "DATA_START").unwrap_or(0)
    };
    if data_block < 2 {
        return Err(bad(format!(
            "the data section starts at block {data_block} (the header is block 1)"
        )));
    }
    let data_start = (data_block - 1) * BLOCK;
    let data_bytes = bytes.len().saturating_sub(data_start);
    let FrameCount {
        frames: n_frames,
        warnings,
    } = frame_count(&params, header, data_bytes, frame_bytes).map_err(bad)?;

    let units = point_units(&params).map_err(|u| {
        Error::new(
            name,
            ErrorKind::Unsupported(format!("POINT:UNITS {u:?} is not a length unit")),
        )
    })?;
    let to_m = units.to_metres();

    let labels = numbered_labels(
        params.get_strings_continued("POINT", "LABELS"),
        n_points,
        "unlabeled_point_",
    );
    let data = &bytes[data_start.min(bytes.len())..];
    let xyz = decode_points(data, &layout, n_frames, scale, to_m);
    // Every decoded sample is finite or the all-NaN missing sentinel: no checking pass.
    let markers = Markers::from_raw_metres_finite(labels, n_frames, xyz)
        .map_err(|e| Error::malformed(name, format!("POINT data: {e}")))?;

    let analog = if n_analog > 0 {
        Some(decode_analog(data, &layout, n_frames, &params, point_rate))
    } else {
        None
    };
    let n_channels = analog.as_ref().map_or(0, |a| a.channels.len());
    let force_platforms = force_platforms(&params, to_m, n_channels);
    let events = events(&params, header);

    // The header's first frame has 16 bits; Vicon (and linkfit's writer) put larger ones in
    // TRIAL:ACTUAL_START_FIELD as two 16-bit halves, low first.
    let mut first_frame = header.first_frame as u32;
    if let Some(v) = params.get_ints("TRIAL", "ACTUAL_START_FIELD") {
        if let [lo, hi, ..] = v[..] {
            let start = (lo as u16 as u32) | ((hi as u16 as u32) << 16);
            if start > 65535 {
                first_frame = start;
            }
        }
    }

    let trial = Trial {
        source: name.display().to_string(),
        format: Format::C3d,
        point_rate_hz: point_rate,
        first_frame,
        units,
        markers,
        analog,
        force_platforms,
        events,
    };
    Ok(Decoded {
        trial,
        parameters: params,
        warnings,
    })
}

/// A decoded file: the trial, its parameter section, and what the reader had to resolve.
pub(crate) struct Decoded {
    pub(crate) trial: Trial,
    pub(crate) parameters: Parameters,
    pub(crate) warnings: Vec<String>,
}

/// One statement in the file of how many frames it holds.
#[derive(Debug, Clone, PartialEq)]
struct Claim {
    /// Where the count is, for messages (`POINT:FRAMES`).
    source: &'static str,
    /// What it says, beyond the count, for messages (`frames 1 to 200000`); may be empty.
    detail: String,
    frames: usize,
    /// A 16-bit count at its largest value (65535): a long trial's count written where it does
    /// not fit, a lower bound rather than a disagreement.
    saturated: bool,
}

impl Claim {
    /// `POINT:FRAMES`, `TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD (frames 1 to 200000)`.
    fn describe(&self) -> String {
        if self.detail.is_empty() {
            self.source.to_string()
        } else {
            format!("{} ({})", self.source, self.detail)
        }
    }
}

/// The number of frames to read and what was said on the way.
#[derive(Debug, Clone, PartialEq)]
struct FrameCount {
    frames: usize,
    warnings: Vec<String>,
}

/// The source of the header's frame range.
const HEADER: &str = "the header";

/// The largest value of a 16-bit count.
const U16_MAX: usize = 65535;

/// A 32-bit number stored as two 16-bit words, low first (TRIAL:ACTUAL_START_FIELD,
/// ACTUAL_END_FIELD as Vicon writes them); a single word is the number itself.
fn two_words(params: &Parameters, group: &str, name: &str) -> Option<u64> {
    let v = params.get_ints(group, name)?;
    match v[..] {
        [lo, hi, ..] => Some(u64::from(lo as u16) | (u64::from(hi as u16) << 16)),
        [lo] => Some(u64::from(lo as u16)),
        [] => None,
    }
}

/// Every count of frames the file states, the one to read first:
/// - POINT:FRAMES, an integer (16 bits, read unsigned) or a float (linkfit's writer and others
///   store a long count so);
/// - TRIAL:ACTUAL_END_FIELD − ACTUAL_START_FIELD + 1, each two 16-bit words forming a 32-bit
///   number (Vicon);
/// - POINT:LONG_FRAMES, a float or an integer (C3Dserver; two 16-bit words are read as one
///   32-bit number, as the TRIAL fields);
/// - the header's first and last frame (16 bits each), when POINT:FRAMES is absent or zero.
///
/// POINT:FRAMES comes first unless it is absent, zero, or an integer at 65535 (all its 16
/// bits allow), in which case the long counts come first (TRIAL before LONG_FRAMES).
fn frame_claims(params: &Parameters, header: &Header) -> Vec<Claim> {
    let point = params.get("POINT", "FRAMES").and_then(|p| {
        let float = matches!(p.data, ParamData::Float(_));
        p.count_value().map(|n| Claim {
            source: "POINT:FRAMES",
            detail: if float {
                "a float".to_string()
            } else {
                String::new()
            },
            frames: n,
            saturated: !float && n == U16_MAX,
        })
    });
    let mut long = Vec::new();
    if let (Some(start), Some(end)) = (
        two_words(params, "TRIAL", "ACTUAL_START_FIELD"),
        two_words(params, "TRIAL", "ACTUAL_END_FIELD"),
    ) {
        if end >= start {
            long.push(Claim {
                source: "TRIAL:ACTUAL_START_FIELD/ACTUAL_END_FIELD",
                detail: format!("frames {start} to {end}"),
                frames: (end - start + 1) as usize,
                saturated: false,
            });
        }
    }
    let long_frames = params
        .get("POINT", "LONG_FRAMES")
        .and_then(|p| match &p.data {
            ParamData::Int(v) if v.len() >= 2 => two_words(params, "POINT", "LONG_FRAMES"),
            _ => p.count_value().map(|n| n as u64),
        });
    if let Some(n) = long_frames.filter(|&n| n > 0) {
        long.push(Claim {
            source: "POINT:LONG_FRAMES",
            detail: String::new(),
            frames: n as usize,
            saturated: false,
        });
    }
    let mut out = Vec::new();
    match point {
        Some(p) if p.frames > 0 && !p.saturated => {
            out.push(p);
            out.extend(long);
        }
        Some(p) if p.saturated => {
            out.extend(long);
            out.push(p);
        }
        _ => {
            out.extend(long);
            let (first, last) = (header.first_frame as usize, header.last_frame as usize);
            out.push(Claim {
                source: HEADER,
                detail: format!("frames {first} to {last}"),
                frames: if last >= first { last - first + 1 } else { 0 },
                saturated: last == U16_MAX,
            });
        }
    }
    out
}

/// How many frames to read, from the file's claims ([`frame_claims`]) checked against the size
/// of the data section (`data_bytes` bytes of `frame_bytes`-byte frames):
/// - the first claim, when the data section holds that many complete frames;
/// - else the largest other claim it holds, or else every complete frame it holds (a short
///   data section keeps its complete frames, as ezc3d does), with a warning naming both
///   numbers; none at all is an error;
/// - a claim that disagrees with the count read is a warning naming both (a 16-bit count at
///   65535 below a longer count is not a disagreement: it is how long trials are written), and
///   so is a count of 65535 read for want of another while the data section holds more
///   complete frames than that and its padding to a 512-byte block.
fn frame_count(
    params: &Parameters,
    header: &Header,
    data_bytes: usize,
    frame_bytes: usize,
) -> Result<FrameCount, String> {
    let claims = frame_claims(params, header);
    let Some(first) = claims.first() else {
        return Ok(FrameCount {
            frames: 0,
            warnings: Vec::new(),
        });
    };
    let mut warnings = Vec::new();
    // Nothing is stored per frame: no claim can take memory, so the first is kept.
    let Some(available) = data_bytes.checked_div(frame_bytes) else {
        return Ok(FrameCount {
            frames: first.frames,
            warnings,
        });
    };
    let (frames, chosen) = if first.frames <= available {
        (first.frames, Some(first))
    } else {
        let other = claims[1..]
            .iter()
            .filter(|c| c.frames > 0 && c.frames <= available && !c.saturated)
            .max_by_key(|c| c.frames);
        if available == 0 {
            return Err(format!(
                "{} says {} frames, but the data section holds no complete frame of \
                 {frame_bytes} bytes (truncated file or wrong counts)",
                first.describe(),
                first.frames
            ));
        }
        let frames = other.map_or(available, |c| c.frames);
        warnings.push(format!(
            "{} says {} frames, but the data section holds only {available} complete frames \
             of {frame_bytes} bytes: reading {frames}{}",
            first.describe(),
            first.frames,
            match other {
                Some(c) => format!(", as {} says", c.describe()),
                None => " (the file is cut short, or the count is wrong)".into(),
            }
        ));
        (frames, other)
    };
    for c in &claims {
        let is_chosen = chosen.is_some_and(|k| std::ptr::eq(k, c));
        // A 16-bit count at 65535 below the count read is how long trials are written.
        let lower_bound = c.saturated && frames >= c.frames;
        // The first claim beyond the data section was named above.
        let named = std::ptr::eq(c, first) && first.frames > available;
        if is_chosen || lower_bound || named || c.frames == frames || c.source == HEADER {
            continue;
        }
        let read = match chosen {
            Some(k) => format!("{} says {frames}", k.describe()),
            None => format!("the data section holds {frames}"),
        };
        warnings.push(format!(
            "{} says {} frames, {read}: reading {frames}",
            c.describe(),
            c.frames
        ));
    }
    // A count at 65535 with more frames after them: a long trial whose writer stored its count
    // nowhere else. (Data after the frames is otherwise common: whole padding blocks,
    // trailing records.)
    let padding = (BLOCK - 1) / frame_bytes.max(1);
    if let Some(c) = chosen.filter(|c| c.saturated) {
        if available > frames.saturating_add(padding) {
            warnings.push(format!(
                "{} is 65535, the largest 16-bit count, and no other parameter states the \
                 number of frames, but the data section holds {available} complete frames of \
                 {frame_bytes} bytes: reading {frames} (the trial may be longer)",
                c.source
            ));
        }
    }
    Ok(FrameCount { frames, warnings })
}

/// POINT:UNITS as a length unit: missing or empty means millimetres; 4-character truncations
/// (`mete`) are accepted. Returns the text when it names no length unit.
fn point_units(params: &Parameters) -> Result<LengthUnit, String> {
    let Some(s) = params
        .get_strings("POINT", "UNITS")
        .and_then(|v| v.into_iter().next())
    else {
        return Ok(LengthUnit::Mm);
    };
    let t = s.trim().to_ascii_lowercase();
    if t.is_empty() {
        return Ok(LengthUnit::Mm);
    }
    if let Some(u) = LengthUnit::parse(&t) {
        return Ok(u);
    }
    for (prefix, u) in [
        ("milli", LengthUnit::Mm),
        ("centi", LengthUnit::Cm),
        ("met", LengthUnit::M),
    ] {
        if t.len() >= 3 && (prefix.starts_with(&t) || t.starts_with(prefix)) {
            return Ok(u);
        }
    }
    Err(s)
}

/// `n` labels: the file's, then `prefix{i}` (0-based index) for points or channels it leaves
/// unnamed.
fn numbered_labels(from_file: Option<Vec<String>>, n: usize, prefix: &str) -> Vec<String> {
    let mut labels = from_file.unwrap_or_default();
    labels.truncate(n);
    for i in labels.len()..n {
        labels.push(format!("{prefix}{i}"));
    }
    labels
}

const MISSING: [f64; 3] = [f64::NAN; 3];

/// Points of every frame, frame-major, in metres, NaN where the residual word is negative.
///
/// Frames are independent, so large files are decoded in parallel (rayon) over frames: the work
/// is bound by writing three f64 per sample, and one core cannot write fast enough.
fn decode_points(data: &[u8], l: &Layout, n_frames: usize, scale: f64, to_m: f64) -> Vec<[f64; 3]> {
    let np = l.n_points;
    if np == 0 || n_frames == 0 {
        return Vec::new();
    }
    let pt_bytes = if l.float { 16 } else { 8 };
    let k = scale.abs() * to_m;
    // A float sample is present when its residual's sign bit is clear and its three
    // coordinates are finite (a NaN or infinite coordinate is no position).
    let finite = |p: [f64; 3], valid: bool| (p, valid && p.iter().all(|v| v.is_finite()));
    match (l.float, l.processor) {
        (true, Processor::Intel) => fill(data, l, n_frames, 16, |c| {
            let v = |o: usize| f32::from_le_bytes([c[o], c[o + 1], c[o + 2], c[o + 3]]) as f64;
            finite([v(0) * to_m, v(4) * to_m, v(8) * to_m], c[15] & 0x80 == 0)
        }),
        (true, p) => fill(data, l, n_frames, 16, |c| {
            let v = |o: usize| p.f32([c[o], c[o + 1], c[o + 2], c[o + 3]]) as f64;
            let valid = !p.f32_sign([c[12], c[13], c[14], c[15]]);
            finite([v(0) * to_m, v(4) * to_m, v(8) * to_m], valid)
        }),
        (false, Processor::Mips) => fill(data, l, n_frames, pt_bytes, |c| {
            let v = |o: usize| i16::from_be_bytes([c[o], c[o + 1]]) as f64;
            finite([v(0) * k, v(2) * k, v(4) * k], c[6] & 0x80 == 0)
        }),
        (false, _) => fill(data, l, n_frames, pt_bytes, |c| {
            let v = |o: usize| i16::from_le_bytes([c[o], c[o + 1]]) as f64;
            finite([v(0) * k, v(2) * k, v(4) * k], c[7] & 0x80 == 0)
        }),
    }
}

/// Below this many bytes of point data a file is decoded on the calling thread.
const PARALLEL_DECODE_BYTES: usize = 8 << 20;

#[inline(always)]
fn fill<F>(data: &[u8], l: &Layout, n_frames: usize, pt_bytes: usize, point: F) -> Vec<[f64; 3]>
where
    F: Fn(&[u8]) -> ([f64; 3], bool) + Sync,
{
    use rayon::prelude::*;
    let np = l.n_points;
    let decode_frame = |dst: &mut [[f64; 3]], frame: &[u8]| {
        for (d, c) in dst
            .iter_mut()
            .zip(frame[..np * pt_bytes].chunks_exact(pt_bytes))
        {
            let (p, valid) = point(c);
            *d = if valid { p } else { MISSING };
        }
    };
    // Zeroed memory comes from the allocator untouched (no pass of its own); every sample of
    // the frames `data` holds is then written once, by the decoding. `data` holds `n_frames`
    // complete frames (checked by the caller); should it not, the frames beyond it are set
    // missing rather than left at zero or panicking in `Markers`.
    let mut out = vec![[0.0f64; 3]; np * n_frames];
    let held = (data.len() / l.frame_bytes.max(1)).min(n_frames);
    let frames = data.chunks_exact(l.frame_bytes).take(held);
    if np * pt_bytes * n_frames < PARALLEL_DECODE_BYTES {
        for (dst, frame) in out.chunks_mut(np).zip(frames) {
            decode_frame(dst, frame);
        }
    } else {
        out[..held * np]
            .par_chunks_mut(np)
            .zip(data.par_chunks_exact(l.frame_bytes))
            .for_each(|(dst, frame)| decode_frame(dst, frame));
    }
    for d in &mut out[held * np..] {
        *d = MISSING;
    }
    out
}

/// Analog channels in physical units: `(raw - |OFFSET|) * SCALE * GEN_SCALE`, with a missing
/// GEN_SCALE, SCALE or OFFSET value taken as 1, 1 and 0.
fn decode_analog(
    data: &[u8],
    l: &Layout,
    n_frames: usize,
    params: &Parameters,
    point_rate: f64,
) -> Analog {
    let na = l.n_analog;
    let spf = l.samples_per_frame;
    let gen = params
        .get_float("ANALOG", "GEN_SCALE")
        .filter(|g| g.is_finite())
        .unwrap_or(1.0);
    let scales = params
        .get_floats_continued("ANALOG", "SCALE")
        .unwrap_or_default();
    let offsets = params
        .get_floats_continued("ANALOG", "OFFSET")
        .unwrap_or_default();
    let unsigned = params
        .get_strings("ANALOG", "FORMAT")
        .and_then(|v| v.into_iter().next())
        .is_some_and(|f| f.trim().eq_ignore_ascii_case("UNSIGNED"));
    let k: Vec<f64> = (0..na)
        .map(|c| {
            scales
                .get(c)
                .copied()
                .filter(|s| s.is_finite())
                .unwrap_or(1.0)
                * gen
        })
        .collect();
    let off: Vec<f64> = (0..na)
        .map(|c| offsets.get(c).map_or(0.0, |o| o.abs()))
        .collect();
    let labels = numbered_labels(
        params.get_strings_continued("ANALOG", "LABELS"),
        na,
        "unlabeled_analog_",
    );
    let units = params
        .get_strings_continued("ANALOG", "UNITS")
        .unwrap_or_default();
    let descriptions = params
        .get_strings_continued("ANALOG", "DESCRIPTIONS")
        .unwrap_or_default();
    let n_samples = n_frames * spf;
    let mut values: Vec<Vec<f64>> = (0..na).map(|_| Vec::with_capacity(n_samples)).collect();
    let word = if l.float { 4 } else { 2 };
    let point_bytes = l.n_points * 4 * word;
    // A frame of no bytes (no points and no analog samples per frame) holds no samples.
    let frames = data
        .chunks_exact(l.frame_bytes.max(1))
        .take(if l.frame_bytes == 0 { 0 } else { n_frames })
        .map(|f| &f[point_bytes..]);
    let p = l.processor;
    match (l.float, p, unsigned) {
        (true, Processor::Intel, _) => fill_analog(frames, &mut values, &off, &k, 4, |v| {
            f32::from_le_bytes([v[0], v[1], v[2], v[3]]) as f64
        }),
        (true, _, _) => fill_analog(frames, &mut values, &off, &k, 4, |v| {
            p.f32([v[0], v[1], v[2], v[3]]) as f64
        }),
        (false, _, true) => fill_analog(frames, &mut values, &off, &k, 2, |v| {
            p.u16([v[0], v[1]]) as f64
        }),
        (false, _, false) => fill_analog(frames, &mut values, &off, &k, 2, |v| {
            p.i16([v[0], v[1]]) as f64
        }),
    }
    for v in values.iter_mut() {
        v.resize(n_samples, f64::NAN);
    }
    let channels = values
        .into_iter()
        .zip(labels)
        .enumerate()
        .map(|(c, (values, label))| AnalogChannel {
            label,
            unit: units.get(c).cloned().unwrap_or_default(),
            description: descriptions.get(c).cloned().unwrap_or_default(),
            values,
        })
        .collect();
    Analog {
        rate_hz: point_rate * spf as f64,
        channels,
    }
}

#[inline(always)]
fn fill_analog<'a, F>(
    frames: impl Iterator<Item = &'a [u8]>,
    values: &mut [Vec<f64>],
    off: &[f64],
    k: &[f64],
    word: usize,
    raw: F,
) where
    F: Fn(&[u8]) -> f64,
{
    let na = values.len();
    for frame in frames {
        for sub in frame.chunks_exact(na * word) {
            for (((c, v), o), k) in sub
                .chunks_exact(word)
                .zip(values.iter_mut())
                .zip(off)
                .zip(k)
            {
                v.push((raw(c) - o) * k);
            }
        }
    }
}

/// FORCE_PLATFORM: one platform per USED (or per TYPE value when USED is absent).
fn force_platforms(params: &Parameters, to_m: f64, n_channels: usize) -> Vec<ForcePlatform> {
    let Some(g) = params.group("FORCE_PLATFORM") else {
        return Vec::new();
    };
    let types = params
        .get_ints("FORCE_PLATFORM", "TYPE")
        .or_else(|| {
            params
                .get_floats("FORCE_PLATFORM", "TYPE")
                .map(|v| v.iter().map(|&x| x as i32).collect())
        })
        .unwrap_or_default();
    // USED counts the platforms; one beyond what TYPE lists has an unknown type (0).
    let n = params
        .get_count("FORCE_PLATFORM", "USED")
        .unwrap_or(types.len());
    let corners = params
        .get_floats("FORCE_PLATFORM", "CORNERS")
        .unwrap_or_default();
    let origin = params
        .get_floats("FORCE_PLATFORM", "ORIGIN")
        .unwrap_or_default();
    let channel_param = g.get("CHANNEL");
    let channels = channel_param
        .and_then(|p| p.ints_value())
        .unwrap_or_default();
    let per = channel_param
        .and_then(|p| p.dimensions.first().copied())
        .filter(|&d| d > 0)
        .unwrap_or(if n > 0 { channels.len() / n.max(1) } else { 0 });
    // ZERO: one baseline range (file frame numbers) for every platform.
    let zero = params
        .get_ints("FORCE_PLATFORM", "ZERO")
        .or_else(|| {
            params
                .get_floats("FORCE_PLATFORM", "ZERO")
                .map(|v| v.iter().map(|&x| x as i32).collect())
        })
        .and_then(|z| match z[..] {
            [a, b, ..] if a >= 1 && b >= a => Some([a as u32, b as u32]),
            _ => None,
        });
    let cal = g.get("CAL_MATRIX");
    let cal_values = cal.and_then(|p| p.floats_value()).unwrap_or_default();
    let cal_size = cal.map_or(0, |p| {
        p.dimensions.first().copied().unwrap_or(0) * p.dimensions.get(1).copied().unwrap_or(0)
    });
    (0..n)
        .map(|i| {
            let mut c = [[0.0; 3]; 4];
            for (j, corner) in c.iter_mut().enumerate() {
                for (a, v) in corner.iter_mut().enumerate() {
                    *v = corners.get(i * 12 + j * 3 + a).copied().unwrap_or(0.0) * to_m;
                }
            }
            let mut o = [0.0; 3];
            for (a, v) in o.iter_mut().enumerate() {
                *v = origin.get(i * 3 + a).copied().unwrap_or(0.0) * to_m;
            }
            let chans = (0..per)
                .map(|j| {
                    channels
                        .get(i * per + j)
                        .and_then(|&ch| usize::try_from(ch).ok())
                        .filter(|&ch| ch >= 1 && ch <= n_channels)
                        .map(|ch| ch - 1)
                })
                .collect();
            let cal_matrix = (cal_size > 0)
                .then(|| cal_values.get(i * cal_size..(i + 1) * cal_size))
                .flatten()
                .map(|s| s.to_vec());
            ForcePlatform {
                kind: types.get(i).copied().unwrap_or(0),
                corners: c,
                origin: o,
                channels: chans,
                cal_matrix,
                zero,
            }
        })
        .collect()
}

/// Events from EVENT:TIMES (`[minutes, seconds]` pairs), LABELS and CONTEXTS, or from the
/// header when there is no EVENT group; sorted by time (stable).
fn events(params: &Parameters, header: &Header) -> Vec<Event> {
    let mut events: Vec<Event> = match params.group("EVENT") {
        Some(g) => {
            let times = g.get("TIMES");
            // `[2, n]` as the format says; a one-dimensional `[2n]` (some Vicon files) holds
            // the same pairs.
            let rows = times
                .filter(|t| t.dimensions.len() >= 2)
                .and_then(|t| t.dimensions.first().copied())
                .unwrap_or(2)
                .max(1);
            let tv = times.and_then(|t| t.floats_value()).unwrap_or_default();
            let n = params
                .get_count("EVENT", "USED")
                .unwrap_or(tv.len() / rows)
                .min(tv.len() / rows);
            let labels = params.get_strings("EVENT", "LABELS").unwrap_or_default();
            let contexts = params.get_strings("EVENT", "CONTEXTS").unwrap_or_default();
            (0..n)
                .map(|i| {
                    let time_s = if rows >= 2 {
                        60.0 * tv[i * rows] + tv[i * rows + 1]
                    } else {
                        tv[i]
                    };
                    Event {
                        label: labels.get(i).cloned().unwrap_or_default(),
                        context: contexts.get(i).cloned().unwrap_or_default(),
                        time_s,
                    }
                })
                .collect()
        }
        None => header
            .events
            .iter()
            .map(|e| Event {
                label: e.label.clone(),
                context: String::new(),
                time_s: e.time_s,
            })
            .collect(),
    };
    events.retain(|e| e.time_s.is_finite());
    events.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    events
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::c3d::{Parameter, Parameters};

    /// A C3D file in the numbers of `p`: parameters `ps` (POINT:DATA_START is set here) and
    /// the data section `data`.
    fn file(p: Processor, mut header: Header, mut ps: Parameters, data: &[u8]) -> Vec<u8> {
        ps.group_mut("POINT").set(Parameter::int("DATA_START", 0));
        let blocks = ps.to_bytes(p).unwrap().len() / BLOCK;
        header.data_start_block = (2 + blocks) as u16;
        ps.group_mut("POINT")
            .set(Parameter::int("DATA_START", header.data_start_block as i16));
        let mut out = header.to_bytes(p).to_vec();
        out.extend(ps.to_bytes(p).unwrap());
        out.extend_from_slice(data);
        out
    }

    fn header(points: u16, frames: u16, scale: f32) -> Header {
        Header {
            parameter_block: 2,
            points,
            analog_values_per_frame: 0,
            first_frame: 10,
            last_frame: 10 + frames - 1,
            max_gap: 0,
            scale,
            data_start_block: 0,
            analog_samples_per_frame: 0,
            rate: 50.0,
            events: Vec::new(),
        }
    }

    fn point_params(labels: &[&str], frames: usize, scale: f32) -> Parameters {
        let mut ps = Parameters::default();
        let g = ps.group_mut("POINT");
        g.set(Parameter::int("USED", labels.len() as i16));
        g.set(Parameter::int("FRAMES", frames as i16));
        g.set(Parameter::float("SCALE", scale));
        g.set(Parameter::float("RATE", 50.0));
        g.set(Parameter::strings("LABELS", labels));
        g.set(Parameter::string("UNITS", "mm"));
        ps
    }

    /// Two markers, two frames, in mm; marker 1 is missing in frame 0.
    const TRUTH: [[Option<[f32; 3]>; 2]; 2] = [
        [Some([100.0, -250.5, 1000.0]), None],
        [Some([101.5, -249.0, 999.0]), Some([-3000.0, 0.0, 12.5])],
    ];

    fn encode_points(p: Processor, float: bool, scale: f32) -> Vec<u8> {
        let mut data = Vec::new();
        for frame in TRUTH {
            for pt in frame {
                let (xyz, missing) = match pt {
                    Some(v) => (v, false),
                    None => ([0.0; 3], true),
                };
                if float {
                    for v in xyz {
                        data.extend(p.f32_bytes(v));
                    }
                    data.extend(p.f32_bytes(if missing { -1.0 } else { 0.25 }));
                } else {
                    for v in xyz {
                        data.extend(p.i16_bytes((v / scale).round() as i16));
                    }
                    // Residual word: cameras in the high byte, residual in the low byte.
                    let w: i16 = if missing { -1 } else { 0x0305 };
                    data.extend(p.i16_bytes(w));
                }
            }
        }
        data
    }

    #[test]
    fn every_processor_and_storage_decodes_the_same_metres() {
        for p in [Processor::Intel, Processor::Dec, Processor::Mips] {
            for float in [true, false] {
                let scale = if float { -0.5 } else { 0.5 };
                let bytes = file(
                    p,
                    header(2, 2, scale),
                    point_params(&["A", "B"], 2, scale),
                    &encode_points(p, float, 0.5),
                );
                let t = read_bytes(&bytes, Path::new("synthetic.c3d")).unwrap();
                assert_eq!(t.markers.labels(), ["A", "B"]);
                assert_eq!(t.first_frame, 10);
                assert_eq!(t.point_rate_hz, 50.0);
                for (f, frame) in TRUTH.iter().enumerate() {
                    for (m, pt) in frame.iter().enumerate() {
                        let got = t.markers.get(f, m);
                        match pt {
                            None => assert_eq!(got, None, "{p:?} float {float}"),
                            Some(v) => {
                                let g = got.unwrap();
                                for a in 0..3 {
                                    assert!(
                                        (g[a] - v[a] as f64 * 1e-3).abs() < 1e-9,
                                        "{p:?} float {float}: {g:?} vs {v:?}"
                                    );
                                }
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn validity_is_the_sign_of_the_whole_residual_word() {
        // Integer storage: 0x00FF (residual byte 255, no cameras) is a valid point; 0x8000 and
        // 0xFF00 are not. Float storage: -0.0 has its sign bit set and is invalid.
        let mut data = Vec::new();
        for w in [0x00FFu16, 0x8000, 0xFF00, 0x0001] {
            data.extend([1, 0, 2, 0, 3, 0]);
            data.extend(w.to_le_bytes());
        }
        let labels = ["A", "B", "C", "D"];
        let bytes = file(
            Processor::Intel,
            header(4, 1, 1.0),
            point_params(&labels, 1, 1.0),
            &data,
        );
        let t = read_bytes(&bytes, Path::new("x.c3d")).unwrap();
        let present: Vec<bool> = (0..4).map(|m| t.markers.is_present(0, m)).collect();
        assert_eq!(present, [true, false, false, true]);

        let mut data = Vec::new();
        for r in [0.0f32, -0.0, -1.0, 7.0] {
            for v in [1.0f32, 2.0, 3.0, r] {
                data.extend(v.to_le_bytes());
            }
        }
        let bytes = file(
            Processor::Intel,
            header(4, 1, -1.0),
            point_params(&labels, 1, -1.0),
            &data,
        );
        let t = read_bytes(&bytes, Path::new("x.c3d")).unwrap();
        let present: Vec<bool> = (0..4).map(|m| t.markers.is_present(0, m)).collect();
        assert_eq!(present, [true, false, false, true]);
    }

    #[test]
    fn labels2_continue_labels_and_missing_labels_are_named() {
        let first: Vec<String> = (0..255).map(|i| format!("M{i}")).collect();
        let mut ps = point_params(&[], 1, -1.0);
        let g = ps.group_mut("POINT");
        g.set(Parameter::int("USED", 258));
        g.set(Parameter::strings("LABELS", &first));
        g.set(Parameter::strings("LABELS2", &["X255", "X256"]));
        let data = vec![0u8; 258 * 16];
        let bytes = file(Processor::Intel, header(258, 1, -1.0), ps, &data);
        let t = read_bytes(&bytes, Path::new("x.c3d")).unwrap();
        let l = t.markers.labels();
        assert_eq!(l.len(), 258);
        assert_eq!(l[254], "M254");
        assert_eq!(l[255], "X255");
        assert_eq!(l[256], "X256");
        assert_eq!(l[257], "unlabeled_point_257");
    }

    #[test]
    fn missing_and_zero_dimension_optional_parameters_are_defaults() {
        // No UNITS (mm), zero-dimension DESCRIPTIONS and ANALOG:OFFSET, no GEN_SCALE: the
        // analog value is raw × SCALE.
        let mut ps = point_params(&["A"], 1, -1.0);
        let g = ps.group_mut("POINT");
        g.remove("UNITS");
        g.set(Parameter::new(
            "DESCRIPTIONS",
            vec![0, 0],
            crate::c3d::ParamData::Char(vec![]),
        ));
        let a = ps.group_mut("ANALOG");
        a.set(Parameter::int("USED", 2));
        a.set(Parameter::float("RATE", 100.0));
        a.set(Parameter::floats("SCALE", vec![1], vec![0.5]));
        a.set(Parameter::new(
            "OFFSET",
            vec![0],
            crate::c3d::ParamData::Int(vec![]),
        ));
        let mut data = Vec::new();
        for v in [1000.0f32, 2000.0, 3000.0, 0.0] {
            data.extend(v.to_le_bytes());
        }
        for v in [4.0f32, 6.0, 8.0, 10.0] {
            data.extend(v.to_le_bytes());
        }
        let bytes = file(Processor::Intel, header(1, 1, -1.0), ps, &data);
        let t = read_bytes(&bytes, Path::new("x.c3d")).unwrap();
        assert_eq!(t.units, LengthUnit::Mm);
        assert_eq!(t.markers.get(0, 0).unwrap().x, 1.0);
        let an = t.analog.unwrap();
        assert_eq!(an.rate_hz, 100.0);
        // Channel 0 has SCALE 0.5; channel 1 has none (1).
        assert_eq!(an.channels[0].values, vec![2.0, 4.0]);
        assert_eq!(an.channels[1].values, vec![6.0, 10.0]);
    }

    #[test]
    fn analog_offsets_gen_scale_and_unsigned_integers() {
        let mut ps = point_params(&[], 1, 1.0);
        ps.group_mut("POINT").set(Parameter::int("USED", 0));
        let a = ps.group_mut("ANALOG");
        a.set(Parameter::int("USED", 1));
        a.set(Parameter::float("RATE", 50.0));
        a.set(Parameter::float("GEN_SCALE", 2.0));
        a.set(Parameter::floats("SCALE", vec![1], vec![0.25]));
        a.set(Parameter::ints("OFFSET", vec![-2048]));
        a.set(Parameter::string("FORMAT", "UNSIGNED"));
        let data = 40000u16.to_le_bytes();
        let bytes = file(Processor::Intel, header(0, 1, 1.0), ps, &data);
        let t = read_bytes(&bytes, Path::new("x.c3d")).unwrap();
        // (40000 - |-2048|) × 0.25 × 2
        assert_eq!(t.analog.unwrap().channels[0].values, vec![18976.0]);
    }

    #[test]
    fn event_times_are_minutes_and_seconds_and_header_events_stand_in() {
        let mut ps = point_params(&["A"], 1, -1.0);
        let e = ps.group_mut("EVENT");
        e.set(Parameter::int("USED", 2));
        e.set(Parameter::floats(
            "TIMES",
            vec![2, 2],
            vec![1.0, 2.5, 0.0, 3.25],
        ));
        e.set(Parameter::strings("LABELS", &["Foot Strike", "Foot Off"]));
        e.set(Parameter::strings("CONTEXTS", &["Left", "Right"]));
        let data = vec![0u8; 16];
        let bytes = file(Processor::Intel, header(1, 1, -1.0), ps, &data);
        let t = read_bytes(&bytes, Path::new("x.c3d")).unwrap();
        let got: Vec<(&str, &str, f64)> = t
            .events
            .iter()
            .map(|e| (e.label.as_str(), e.context.as_str(), e.time_s))
            .collect();
        assert_eq!(
            got,
            [("Foot Off", "Right", 3.25), ("Foot Strike", "Left", 62.5)]
        );

        let mut h = header(1, 1, -1.0);
        h.events = vec![super::super::header::HeaderEvent {
            label: "RHS".into(),
            time_s: 0.5,
            display: true,
        }];
        let bytes = file(Processor::Intel, h, point_params(&["A"], 1, -1.0), &data);
        let t = read_bytes(&bytes, Path::new("x.c3d")).unwrap();
        assert_eq!(t.events.len(), 1);
        assert_eq!(
            (t.events[0].label.as_str(), t.events[0].time_s),
            ("RHS", 0.5)
        );
    }

    #[test]
    fn frame_counts_are_checked_against_the_file() {
        // 10^9 frames claimed (POINT:FRAMES as a float) in a file of a few blocks: an error.
        let mut ps = point_params(&["A"], 1, -1.0);
        ps.group_mut("POINT").set(Parameter::float("FRAMES", 1.0e9));
        let bytes = file(Processor::Intel, header(1, 1, -1.0), ps, &[]);
        let e = read_bytes(&bytes, Path::new("huge.c3d")).unwrap_err();
        assert!(e.to_string().contains("huge.c3d"), "{e}");
        assert!(e.to_string().contains("no complete frame"), "{e}");
        // A short data section keeps its complete frames, as ezc3d does.
        let ps = point_params(&["A"], 5, -1.0);
        let bytes = file(Processor::Intel, header(1, 5, -1.0), ps, &[0u8; 16 * 3 + 7]);
        assert_eq!(
            read_bytes(&bytes, Path::new("x.c3d")).unwrap().n_frames(),
            3
        );
    }

    #[test]
    fn garbage_is_an_error_naming_the_file() {
        for bytes in [
            &b""[..],
            &[0u8; 100][..],
            &[0x02, 0x50, 0, 0][..],
            &vec![0x02u8; 2048][..],
        ] {
            let e = read_bytes(bytes, Path::new("bad.c3d")).unwrap_err();
            assert!(e.to_string().starts_with("bad.c3d: "), "{e}");
        }
        let mut bytes = vec![0u8; 1536];
        bytes[0] = 2;
        bytes[1] = 0x50;
        bytes[512 + 3] = 84;
        assert!(read_bytes(&bytes, Path::new("empty-params.c3d")).is_err());
    }
}
