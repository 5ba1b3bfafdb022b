//! What a trial holds, at a glance: rate, frames, units, every marker with its valid frames
//! and gaps, analog channels, force platforms, events. This is `linkfit inspect`.
//!
//! [`inspect`] summarises a [`Trial`] into an [`Inspection`], whose JSON form (serde) is stable
//! for programs, and whose [`std::fmt::Display`] is an aligned table for people.
//!
//! **Gaps.** A gap is a maximal run of missing frames with a valid sample on both sides: the
//! frames an interpolation could fill. Missing frames before a marker's first valid sample or
//! after its last are not gaps; they show as `first_valid` / `last_valid`. A marker never
//! present has 0 valid frames, no gaps and no first/last valid frame. [`gaps`] gives the runs
//! themselves, for the stages that fill them.
//!
//! ```
//! use linkfit_data::{Markers, Trial};
//! use linkfit_products::inspect;
//! use nalgebra::Vector3;
//! let mut m = Markers::new(vec!["A".into()], 5).unwrap();
//! for f in [1, 4] {
//!     m.set(f, 0, Some(Vector3::new(0.0, 0.0, 1.0)));
//! }
//! assert_eq!(inspect::gaps(&m, 0), vec![2..4]);
//! let i = inspect::inspect(&Trial::from_markers(m, 100.0));
//! assert_eq!((i.markers[0].valid_frames, i.markers[0].gaps, i.markers[0].longest_gap), (2, 1, 2));
//! ```

use std::fmt;
use std::ops::Range;

use serde::Serialize;

use linkfit_data::trial::{Format, LengthUnit, Markers, Trial};
use linkfit_io::Recording;

/// The summary of a trial. Frame indices are 0-based positions in the trial (add
/// `first_frame` for the file's frame numbers); times are seconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inspection {
    /// Where the trial came from (the file as given; empty when made in memory).
    pub file: String,
    /// `"c3d"`, `"trc"` or `"memory"`.
    pub format: Format,
    /// Point (marker) rate, Hz.
    pub point_rate_hz: f64,
    /// The file's number of the first frame.
    pub first_frame: u32,
    /// Number of frames.
    pub frames: usize,
    /// Frames divided by the rate, seconds.
    pub duration_s: f64,
    /// The file's length unit (`"mm"`, `"cm"` or `"m"`); positions in linkfit are metres.
    pub units: LengthUnit,
    /// Every marker, in file order.
    pub markers: Vec<MarkerSummary>,
    /// Analog data, or `None` (JSON `null`) when the file has none.
    pub analog: Option<AnalogSummary>,
    /// Force platforms, in file order.
    pub force_platforms: Vec<ForcePlatformSummary>,
    /// Events, in the trial's order.
    pub events: Vec<EventSummary>,
    /// What the reader had to resolve (header/data disagreements...); empty from
    /// [`inspect`], filled by callers that read with warnings.
    pub warnings: Vec<String>,
}

/// One marker's presence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MarkerSummary {
    /// The label.
    pub label: String,
    /// Frames with a sample.
    pub valid_frames: usize,
    /// Number of gaps (runs of missing frames between valid samples).
    pub gaps: usize,
    /// Frames in the longest gap (0 without gaps).
    pub longest_gap: usize,
    /// The first frame with a sample, numbered as the file numbers its frames (from its
    /// first frame, as every output of linkfit does); `None` if never present.
    pub first_valid: Option<u64>,
    /// The last frame with a sample, numbered as the file does; `None` if never present.
    pub last_valid: Option<u64>,
}

/// Analog data at a glance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnalogSummary {
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// The channels, in file order.
    pub channels: Vec<ChannelSummary>,
    /// Samples per channel.
    pub samples_per_channel: usize,
}

/// One analog channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ChannelSummary {
    /// The label.
    pub label: String,
    /// The physical unit as the file states it, possibly empty.
    pub unit: String,
}

/// One force platform.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForcePlatformSummary {
    /// Platform type (1 to 4 in the C3D specification).
    #[serde(rename = "type")]
    pub kind: i32,
    /// 0-based indices into `analog.channels`; `None` (JSON `null`) for a channel the file does
    /// not map to an analog channel.
    pub channels: Vec<Option<usize>>,
}

/// One event.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventSummary {
    /// Label (`Foot Strike`...).
    pub label: String,
    /// Context (`Left`, `Right`, `General`), possibly empty.
    pub context: String,
    /// Time in seconds, as the file states it.
    pub time_s: f64,
}

/// Summarises `trial` (see the module documentation).
pub fn inspect(trial: &Trial) -> Inspection {
    inspect_with(trial, false).0
}

/// What `linkfit inspect` prints for a file read as `rec`: [`inspect`] with samples at exactly
/// (0, 0, 0) counted as missing (occlusions as some exporters write them, and as the fit takes
/// them), and as warnings what the reader said ([`linkfit_io::Recording::warnings`]) and how
/// many such samples there were.
pub fn inspect_recording(rec: &Recording) -> Inspection {
    let (mut i, zeros) = inspect_with(&rec.trial, true);
    i.warnings = rec.warnings.clone();
    if zeros > 0 {
        i.warnings.push(format!(
            "{zeros} samples at exactly (0, 0, 0) counted as missing (occlusions written as zeros)"
        ));
    }
    i
}

/// [`inspect`], taking samples at exactly (0, 0, 0) as missing when `zeros_as_missing`; also
/// returns how many there were.
fn inspect_with(trial: &Trial, zeros_as_missing: bool) -> (Inspection, usize) {
    let m = &trial.markers;
    let (presence, zeros) = presence(m, zeros_as_missing);
    let markers = presence
        .iter()
        .zip(m.labels())
        .map(|(p, label)| MarkerSummary {
            label: label.clone(),
            valid_frames: p.valid,
            gaps: p.gaps,
            longest_gap: p.longest_gap,
            first_valid: p.first.map(|f| u64::from(trial.first_frame) + f as u64),
            last_valid: p.last.map(|f| u64::from(trial.first_frame) + f as u64),
        })
        .collect();
    let inspection = Inspection {
        file: trial.source.clone(),
        format: trial.format,
        point_rate_hz: trial.point_rate_hz,
        first_frame: trial.first_frame,
        frames: trial.n_frames(),
        duration_s: trial.duration_s(),
        units: trial.units,
        markers,
        analog: trial.analog.as_ref().map(|a| AnalogSummary {
            rate_hz: a.rate_hz,
            channels: a
                .channels
                .iter()
                .map(|c| ChannelSummary {
                    label: c.label.clone(),
                    unit: c.unit.clone(),
                })
                .collect(),
            samples_per_channel: a.samples_per_channel(),
        }),
        force_platforms: trial
            .force_platforms
            .iter()
            .map(|p| ForcePlatformSummary {
                kind: p.kind,
                channels: p.channels.clone(),
            })
            .collect(),
        events: trial
            .events
            .iter()
            .map(|e| EventSummary {
                label: e.label.clone(),
                context: e.context.clone(),
                time_s: e.time_s,
            })
            .collect(),
        warnings: Vec::new(),
    };
    (inspection, zeros)
}

/// One marker's presence over a run of frames: what [`MarkerSummary`] reports, in a form two
/// consecutive runs merge into one ([`Presence::then`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Presence {
    valid: usize,
    first: Option<usize>,
    last: Option<usize>,
    gaps: usize,
    longest_gap: usize,
}

impl Presence {
    /// Frame `f` (after every frame seen so far) holds a sample.
    #[inline]
    fn present(&mut self, f: usize) {
        match self.last {
            Some(l) if f > l + 1 => {
                self.gaps += 1;
                self.longest_gap = self.longest_gap.max(f - l - 1);
            }
            None => self.first = Some(f),
            _ => {}
        }
        self.last = Some(f);
        self.valid += 1;
    }

    /// This run followed by `next` (whose frames all come after this one's).
    fn then(self, next: Presence) -> Presence {
        let between = match (self.last, next.first) {
            (Some(l), Some(f)) if f > l + 1 => Some(f - l - 1),
            _ => None,
        };
        Presence {
            valid: self.valid + next.valid,
            first: self.first.or(next.first),
            last: next.last.or(self.last),
            gaps: self.gaps + next.gaps + usize::from(between.is_some()),
            longest_gap: self
                .longest_gap
                .max(next.longest_gap)
                .max(between.unwrap_or(0)),
        }
    }
}

/// Frames per piece of [`presence`]'s work.
const CHUNK_FRAMES: usize = 4096;

/// Every marker's presence, in one pass over the frame-major samples (in pieces of frames in
/// parallel for long trials), and the number of samples at exactly (0, 0, 0) taken as missing
/// when `zeros_as_missing`.
fn presence(m: &Markers, zeros_as_missing: bool) -> (Vec<Presence>, usize) {
    use rayon::prelude::*;
    let nm = m.n_markers();
    if nm == 0 {
        return (Vec::new(), 0);
    }
    let raw = m.raw_metres();
    let piece = |(c, frames): (usize, &[[f64; 3]])| {
        let mut p = vec![Presence::default(); nm];
        let mut zeros = 0;
        for (k, frame) in frames.chunks_exact(nm).enumerate() {
            let f = c * CHUNK_FRAMES + k;
            for (p, s) in p.iter_mut().zip(frame) {
                if !s[0].is_nan() {
                    if zeros_as_missing && *s == [0.0; 3] {
                        zeros += 1;
                    } else {
                        p.present(f);
                    }
                }
            }
        }
        (p, zeros)
    };
    let pieces: Vec<(Vec<Presence>, usize)> = if m.n_frames() <= CHUNK_FRAMES {
        vec![piece((0, raw))]
    } else {
        raw.par_chunks(CHUNK_FRAMES * nm)
            .enumerate()
            .map(piece)
            .collect()
    };
    let mut total = vec![Presence::default(); nm];
    let mut zeros = 0;
    for (p, z) in pieces {
        for (t, p) in total.iter_mut().zip(p) {
            *t = t.then(p);
        }
        zeros += z;
    }
    (total, zeros)
}

/// The gaps of `marker`: maximal runs of missing frames (0-based frame ranges) with a valid
/// sample before and after. Missing runs at the start or end of the trial are not gaps.
/// Empty for a marker index out of range.
pub fn gaps(markers: &Markers, marker: usize) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    if marker >= markers.n_markers() {
        return out;
    }
    let mut last_valid: Option<usize> = None;
    for f in 0..markers.n_frames() {
        if markers.is_present(f, marker) {
            if let Some(l) = last_valid {
                if f > l + 1 {
                    out.push(l + 1..f);
                }
            }
            last_valid = Some(f);
        }
    }
    out
}

fn format_name(f: Format) -> &'static str {
    match f {
        Format::C3d => "C3D",
        Format::Trc => "TRC",
        Format::Memory => "memory",
    }
}

/// The aligned-table text form; its `first` and `last` columns are frame numbers as the file
/// counts them, as the JSON's `first_valid` / `last_valid`.
impl fmt::Display for Inspection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.file.is_empty() {
            writeln!(f, "file         {}", self.file)?;
        }
        writeln!(f, "format       {}", format_name(self.format))?;
        writeln!(f, "point rate   {} Hz", self.point_rate_hz)?;
        let last_frame = u64::from(self.first_frame) + (self.frames as u64).saturating_sub(1);
        writeln!(
            f,
            "frames       {} (numbered {} to {last_frame}, {:.3} s)",
            self.frames, self.first_frame, self.duration_s
        )?;
        writeln!(f, "units        {} (positions in linkfit: m)", self.units)?;

        let complete = self
            .markers
            .iter()
            .filter(|m| m.valid_frames == self.frames)
            .count();
        let absent = self.markers.iter().filter(|m| m.valid_frames == 0).count();
        writeln!(
            f,
            "markers      {} ({complete} complete, {absent} never present)",
            self.markers.len()
        )?;
        if !self.markers.is_empty() {
            let w_label = self
                .markers
                .iter()
                .map(|m| m.label.chars().count())
                .max()
                .unwrap_or(0)
                .clamp(5, 40);
            let w_num = self.markers.len().to_string().len().max(1);
            let w_frames = self.frames.to_string().len().max(5);
            writeln!(
                f,
                "  {:>w_num$}  {:<w_label$}  {:>w_frames$}  {:>6}  {:>4}  {:>w_frames$}  {:>w_frames$}  {:>w_frames$}",
                "#", "label", "valid", "%", "gaps", "longest", "first", "last",
                w_frames = w_frames.max(7)
            )?;
            for (i, m) in self.markers.iter().enumerate() {
                let pct = if self.frames == 0 {
                    0.0
                } else {
                    100.0 * m.valid_frames as f64 / self.frames as f64
                };
                let opt = |v: Option<u64>| v.map_or("-".to_string(), |v| v.to_string());
                writeln!(
                    f,
                    "  {:>w_num$}  {:<w_label$}  {:>w_frames$}  {:>6.1}  {:>4}  {:>w_frames$}  {:>w_frames$}  {:>w_frames$}",
                    i + 1,
                    m.label,
                    m.valid_frames,
                    pct,
                    m.gaps,
                    m.longest_gap,
                    opt(m.first_valid),
                    opt(m.last_valid),
                    w_frames = w_frames.max(7)
                )?;
            }
        }

        match &self.analog {
            None => writeln!(f, "analog       none")?,
            Some(a) => {
                writeln!(
                    f,
                    "analog       {} channels at {} Hz, {} samples each",
                    a.channels.len(),
                    a.rate_hz,
                    a.samples_per_channel
                )?;
                let names: Vec<String> = a
                    .channels
                    .iter()
                    .map(|c| {
                        if c.unit.is_empty() {
                            c.label.clone()
                        } else {
                            format!("{} [{}]", c.label, c.unit)
                        }
                    })
                    .collect();
                write_wrapped(f, &names, "             ")?;
            }
        }
        if self.force_platforms.is_empty() {
            writeln!(f, "platforms    none")?;
        } else {
            writeln!(f, "platforms    {}", self.force_platforms.len())?;
            for (i, p) in self.force_platforms.iter().enumerate() {
                let chans: Vec<String> = p
                    .channels
                    .iter()
                    .map(|c| match (c, &self.analog) {
                        (Some(c), Some(a)) => a
                            .channels
                            .get(*c)
                            .map_or_else(|| format!("#{}", c + 1), |ch| ch.label.clone()),
                        (Some(c), None) => format!("#{}", c + 1),
                        (None, _) => "-".into(),
                    })
                    .collect();
                writeln!(
                    f,
                    "  {:>2}  type {}, {} channels:",
                    i + 1,
                    p.kind,
                    chans.len()
                )?;
                write_wrapped(f, &chans, "             ")?;
            }
        }
        if self.events.is_empty() {
            writeln!(f, "events       none")?;
        } else {
            writeln!(f, "events       {}", self.events.len())?;
            let w = self
                .events
                .iter()
                .map(|e| e.context.chars().count())
                .max()
                .unwrap_or(0)
                .max(7);
            for e in &self.events {
                writeln!(f, "  {:>10.4} s  {:<w$}  {}", e.time_s, e.context, e.label)?;
            }
        }
        Ok(())
    }
}

/// Writes `items` separated by commas, wrapped before 100 columns, each line after `indent`.
fn write_wrapped(f: &mut fmt::Formatter<'_>, items: &[String], indent: &str) -> fmt::Result {
    let mut line = String::new();
    for (i, it) in items.iter().enumerate() {
        let piece = if i + 1 < items.len() {
            format!("{it}, ")
        } else {
            it.clone()
        };
        if !line.is_empty() && indent.len() + line.len() + piece.len() > 100 {
            writeln!(f, "{indent}{}", line.trim_end())?;
            line.clear();
        }
        line.push_str(&piece);
    }
    if !line.is_empty() {
        writeln!(f, "{indent}{}", line.trim_end())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use linkfit_data::trial::{Analog, AnalogChannel, Event, ForcePlatform};
    use nalgebra::Vector3;

    fn trial() -> Trial {
        // Marker A: present on frames 2, 3, 6, 9 of 0..12 -> gaps 4..6 and 7..9,
        // leading 0..2 and trailing 10..12 are not gaps. B: never present. C: complete.
        let mut m = Markers::new(vec!["A".into(), "B".into(), "C".into()], 12).unwrap();
        for f in [2, 3, 6, 9] {
            m.set(f, 0, Some(Vector3::new(1.0, 2.0, 3.0)));
        }
        for f in 0..12 {
            m.set(f, 2, Some(Vector3::zeros()));
        }
        let mut t = Trial::from_markers(m, 100.0);
        t.first_frame = 5;
        t
    }

    #[test]
    fn gaps_are_interior_missing_runs() {
        let t = trial();
        assert_eq!(gaps(&t.markers, 0), vec![4..6, 7..9]);
        assert_eq!(gaps(&t.markers, 1), Vec::<Range<usize>>::new());
        assert_eq!(gaps(&t.markers, 2), Vec::<Range<usize>>::new());
        assert_eq!(gaps(&t.markers, 3), Vec::<Range<usize>>::new());
        let i = inspect(&t);
        let a = &i.markers[0];
        assert_eq!((a.valid_frames, a.gaps, a.longest_gap), (4, 2, 2));
        assert_eq!((a.first_valid, a.last_valid), (Some(7), Some(14)));
        let b = &i.markers[1];
        assert_eq!((b.valid_frames, b.gaps, b.longest_gap), (0, 0, 0));
        assert_eq!((b.first_valid, b.last_valid), (None, None));
        assert_eq!(i.markers[2].valid_frames, 12);
        assert_eq!((i.frames, i.first_frame), (12, 5));
        assert!((i.duration_s - 0.12).abs() < 1e-12);
    }

    #[test]
    fn json_has_the_stable_fields() {
        let mut t = trial();
        t.analog = Some(Analog {
            rate_hz: 1000.0,
            channels: vec![AnalogChannel {
                label: "Fz1".into(),
                unit: "N".into(),
                description: String::new(),
                values: vec![0.0; 120],
            }],
        });
        t.force_platforms.push(ForcePlatform {
            kind: 2,
            corners: [[0.0; 3]; 4],
            origin: [0.0; 3],
            channels: vec![Some(0), None],
            cal_matrix: None,
            zero: None,
        });
        t.events.push(Event {
            label: "Foot Strike".into(),
            context: "Left".into(),
            time_s: 0.05,
        });
        let v: serde_json::Value = serde_json::to_value(inspect(&t)).unwrap();
        assert_eq!(v["format"], "memory");
        assert_eq!(v["point_rate_hz"], 100.0);
        assert_eq!(v["first_frame"], 5);
        assert_eq!(v["frames"], 12);
        assert_eq!(v["units"], "mm");
        assert_eq!(v["markers"][0]["label"], "A");
        assert_eq!(v["markers"][0]["gaps"], 2);
        assert_eq!(v["markers"][1]["first_valid"], serde_json::Value::Null);
        assert_eq!(v["analog"]["rate_hz"], 1000.0);
        assert_eq!(v["analog"]["channels"][0]["label"], "Fz1");
        assert_eq!(v["analog"]["channels"][0]["unit"], "N");
        assert_eq!(v["analog"]["samples_per_channel"], 120);
        assert_eq!(v["force_platforms"][0]["type"], 2);
        assert_eq!(
            v["force_platforms"][0]["channels"][1],
            serde_json::Value::Null
        );
        assert_eq!(v["events"][0]["context"], "Left");
        assert_eq!(v["events"][0]["time_s"], 0.05);
        assert!(v["warnings"].as_array().unwrap().is_empty());
        let text = inspect(&t).to_string();
        assert!(
            text.contains("platforms    1\n   1  type 2, 2 channels:\n             Fz1, -\n"),
            "{text}"
        );
        assert!(text.contains("Foot Strike"), "{text}");
        t.analog = None;
        assert_eq!(
            serde_json::to_value(inspect(&t)).unwrap()["analog"],
            serde_json::Value::Null
        );
    }

    #[test]
    fn text_is_an_aligned_table() {
        let text = inspect(&trial()).to_string();
        let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("  ")).collect();
        assert_eq!(rows.len(), 4, "{text}");
        let widths: Vec<usize> = rows.iter().map(|r| r.len()).collect();
        assert!(widths.iter().all(|&w| w == widths[0]), "{text}");
        assert!(
            rows[1].contains(" A ") && rows[1].ends_with("7       14"),
            "{text}"
        );
        assert!(
            text.contains("markers      3 (1 complete, 1 never present)"),
            "{text}"
        );
    }
}

#[cfg(test)]
mod presence_tests {
    use super::*;
    use nalgebra::Vector3;

    /// Presence by the definitions, marker by marker (independent of the one-pass merge).
    fn brute(
        m: &Markers,
        k: usize,
        zeros: bool,
    ) -> (usize, Option<usize>, Option<usize>, usize, usize) {
        let present: Vec<bool> = (0..m.n_frames())
            .map(|f| {
                m.get(f, k)
                    .is_some_and(|p| !(zeros && p == Vector3::zeros()))
            })
            .collect();
        let valid = present.iter().filter(|&&p| p).count();
        let first = present.iter().position(|&p| p);
        let last = present.iter().rposition(|&p| p);
        let (mut gaps, mut longest) = (0, 0);
        if let (Some(a), Some(b)) = (first, last) {
            let mut run = 0;
            for &p in &present[a..=b] {
                if p {
                    if run > 0 {
                        gaps += 1;
                        longest = longest.max(run);
                    }
                    run = 0;
                } else {
                    run += 1;
                }
            }
        }
        (valid, first, last, gaps, longest)
    }

    #[test]
    fn one_pass_in_pieces_equals_the_definitions() {
        // Longer than several pieces, with runs across piece boundaries.
        let n = 3 * CHUNK_FRAMES + 123;
        let mut m = Markers::new((0..4).map(|i| format!("M{i}")).collect(), n).unwrap();
        for f in 0..n {
            // M0: a gap straddling the first boundary; M1: present on one frame only;
            // M2: every third frame, zeros on every seventh; M3: never.
            if !(CHUNK_FRAMES - 10..CHUNK_FRAMES + 20).contains(&f) {
                m.set(f, 0, Some(Vector3::new(1.0, 0.0, 0.0)));
            }
            if f == 2 * CHUNK_FRAMES {
                m.set(f, 1, Some(Vector3::new(0.0, 1.0, 0.0)));
            }
            if f % 3 == 0 {
                let p = if f % 7 == 0 {
                    Vector3::zeros()
                } else {
                    Vector3::new(0.0, 0.0, 1.0)
                };
                m.set(f, 2, Some(p));
            }
        }
        for zeros in [false, true] {
            let (p, z) = presence(&m, zeros);
            for (k, p) in p.iter().enumerate() {
                let got = (p.valid, p.first, p.last, p.gaps, p.longest_gap);
                assert_eq!(got, brute(&m, k, zeros), "marker {k}, zeros {zeros}");
            }
            let want_zeros = if zeros {
                (0..n).filter(|f| f % 21 == 0).count()
            } else {
                0
            };
            assert_eq!(z, want_zeros);
        }
    }
}
