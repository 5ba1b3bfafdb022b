//! Gap detection: where each marker is missing.
//!
//! A gap is a maximal run of consecutive frames in which a marker is missing. Frames are the
//! 0-based indices of [`Markers`] (frame `i` is file frame `Trial::first_frame + i`).

use linkfit_data::trial::Markers;

/// Where a gap lies in the trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GapKind {
    /// Valid samples on both sides: the only kind that can be filled by interpolation.
    Interior,
    /// Starts at frame 0 (the marker appears later).
    Start,
    /// Ends at the last frame (the marker disappears for good).
    End,
    /// The marker is missing in every frame.
    Whole,
}

/// A maximal run of missing frames of one marker: frames `start .. start + len`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Gap {
    /// First missing frame (0-based index into the trial's frames).
    pub start: usize,
    /// Number of missing frames (at least 1).
    pub len: usize,
    /// Whether the gap is interior or touches an end of the trial.
    pub kind: GapKind,
}

impl Gap {
    /// One past the last missing frame.
    pub fn end(&self) -> usize {
        self.start + self.len
    }
}

/// A half-open range of frames `start..end` (0-based), as reports list them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct FrameRange {
    /// First frame.
    pub start: usize,
    /// One past the last frame.
    pub end: usize,
}

impl FrameRange {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// Whether the range holds no frame.
    pub fn is_empty(&self) -> bool {
        self.end <= self.start
    }
}

/// The gaps of one marker, in frame order. A marker never present has one [`GapKind::Whole`]
/// gap; a trial without frames has no gaps. `marker` out of range gives no gaps.
pub fn gaps(markers: &Markers, marker: usize) -> Vec<Gap> {
    if marker >= markers.n_markers() {
        return Vec::new();
    }
    gaps_of(markers.n_frames(), |f| markers.is_present(f, marker))
}

/// The gaps of a presence sequence of `n` frames.
pub(crate) fn gaps_of(n: usize, present: impl Fn(usize) -> bool) -> Vec<Gap> {
    let mut out = Vec::new();
    let mut f = 0;
    while f < n {
        if present(f) {
            f += 1;
            continue;
        }
        let start = f;
        while f < n && !present(f) {
            f += 1;
        }
        let kind = match (start == 0, f == n) {
            (true, true) => GapKind::Whole,
            (true, false) => GapKind::Start,
            (false, true) => GapKind::End,
            (false, false) => GapKind::Interior,
        };
        out.push(Gap {
            start,
            len: f - start,
            kind,
        });
    }
    out
}

/// The contiguous runs of valid samples of a presence sequence of `n` frames.
pub(crate) fn runs_of(n: usize, present: impl Fn(usize) -> bool) -> Vec<FrameRange> {
    let mut out = Vec::new();
    let mut f = 0;
    while f < n {
        if !present(f) {
            f += 1;
            continue;
        }
        let start = f;
        while f < n && present(f) {
            f += 1;
        }
        out.push(FrameRange { start, end: f });
    }
    out
}

/// Every marker's trajectory as its own contiguous column (`cols[marker][frame]`, NaN for
/// missing), read in one sequential pass over the frame-major array: processing a marker
/// then touches only its own samples, not every frame's cache line.
pub(crate) fn columns(markers: &Markers) -> Vec<Vec<[f64; 3]>> {
    let nm = markers.n_markers();
    let mut cols: Vec<Vec<[f64; 3]>> = (0..nm)
        .map(|_| Vec::with_capacity(markers.n_frames()))
        .collect();
    if nm == 0 {
        return cols;
    }
    for frame in markers.raw_metres().chunks_exact(nm) {
        for (col, p) in cols.iter_mut().zip(frame) {
            col.push(*p);
        }
    }
    cols
}

/// Writes columns made by [`columns`] back, frame by frame (NaN becomes missing).
pub(crate) fn write_columns(markers: &mut Markers, cols: &[Vec<[f64; 3]>]) {
    for f in 0..markers.n_frames() {
        for (m, col) in cols.iter().enumerate() {
            let p = col[f];
            markers.set(f, m, Some(nalgebra::Vector3::from(p)));
        }
    }
}

/// Whether a column sample is present.
#[inline]
pub(crate) fn present(p: &[f64; 3]) -> bool {
    !p[0].is_nan()
}

/// The contiguous runs of valid samples of one marker, in frame order.
pub fn valid_runs(markers: &Markers, marker: usize) -> Vec<FrameRange> {
    if marker >= markers.n_markers() {
        return Vec::new();
    }
    runs_of(markers.n_frames(), |f| markers.is_present(f, marker))
}

/// The gaps of one marker, with its label and counts.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MarkerGaps {
    /// The marker's label.
    pub label: String,
    /// Frames in which it is missing.
    pub missing_frames: usize,
    /// Its gaps, in frame order.
    pub gaps: Vec<Gap>,
}

/// The gaps of every marker of a trial (for `inspect` and the fit summary).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GapReport {
    /// Frames in the trial.
    pub n_frames: usize,
    /// One entry per marker, in file order.
    pub markers: Vec<MarkerGaps>,
}

impl GapReport {
    /// Total missing samples over all markers.
    pub fn missing_samples(&self) -> usize {
        self.markers.iter().map(|m| m.missing_frames).sum()
    }
}

/// The gaps of every marker.
pub fn gap_report(markers: &Markers) -> GapReport {
    GapReport {
        n_frames: markers.n_frames(),
        markers: (0..markers.n_markers())
            .map(|m| {
                let gaps = gaps(markers, m);
                MarkerGaps {
                    label: markers.labels()[m].clone(),
                    missing_frames: gaps.iter().map(|g| g.len).sum(),
                    gaps,
                }
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(present: &[bool]) -> Vec<(usize, usize, GapKind)> {
        gaps_of(present.len(), |f| present[f])
            .into_iter()
            .map(|g| (g.start, g.len, g.kind))
            .collect()
    }

    #[test]
    fn gaps_are_maximal_runs_with_their_kind() {
        let t = true;
        let f = false;
        assert_eq!(
            kinds(&[f, f, t, f, t, t, f, f, f, t, f]),
            vec![
                (0, 2, GapKind::Start),
                (3, 1, GapKind::Interior),
                (6, 3, GapKind::Interior),
                (10, 1, GapKind::End)
            ]
        );
        assert_eq!(kinds(&[f, f, f]), vec![(0, 3, GapKind::Whole)]);
        assert_eq!(kinds(&[t, t]), vec![]);
        assert_eq!(kinds(&[]), vec![]);
        let p = [f, t, t, f, t];
        assert_eq!(
            runs_of(p.len(), |i| p[i]),
            vec![
                FrameRange { start: 1, end: 3 },
                FrameRange { start: 4, end: 5 }
            ]
        );
    }
}
