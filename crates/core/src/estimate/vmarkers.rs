//! Validation by virtual markers (paper Eq. 8).
//!
//! For a real marker i on link k, its v-marker is fixed in the link at
//! `v_i = mean_t A_k(t)^T (m_i(t) - O_k(t))` (m, link frame), i.e. at `O_k(t) + A_k(t) v_i` in
//! frame t. The error is the distance between the marker and its v-marker; it is summarised per
//! marker and per segment (mean, variance, SD, RMS, max), and kept as a time series.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::fit::SegmentFit;
use super::frames::SegmentFrames;
use super::points::sample;
use super::stats::ErrorStats;
use linkfit_data::model::Model;
use linkfit_data::trial::Trial;

/// The v-marker of one real marker.
#[derive(Debug, Clone, PartialEq)]
pub struct VMarker {
    /// The marker's label (the model's name).
    pub label: String,
    /// The segment (index into the model's segments) it belongs to.
    pub segment: usize,
    /// Its fixed position in the link frame (m); `None` if the marker and the link were never
    /// present together.
    pub local: Option<Vector3<f64>>,
    /// Per frame, the distance (m) between the marker and its v-marker (`None` where either
    /// is missing).
    pub errors: Vec<Option<f64>>,
    /// Statistics of `errors`.
    pub stats: ErrorStats,
}

impl VMarker {
    /// The v-marker's global position (m) in frame `t`, given the link poses of its segment.
    pub fn position(&self, link: &SegmentFrames, t: usize) -> Option<Vector3<f64>> {
        let v = self.local?;
        link.pose(t).map(|p| p.transform(&v))
    }
}

/// Computes the v-marker of marker `marker` (trial index) on a link with poses `link`.
pub fn vmarker(trial: &Trial, marker: usize, segment: usize, link: &SegmentFrames) -> VMarker {
    let n = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    let label = trial.markers.labels()[marker].clone();
    let mut sum = Vector3::zeros();
    let mut count = 0usize;
    for (t, pose) in link.iter().enumerate() {
        if let (Some(p), Some(m)) = (pose, sample(&raw[t * n..(t + 1) * n], marker)) {
            sum += p.local(&m);
            count += 1;
        }
    }
    if count == 0 {
        return VMarker {
            label,
            segment,
            local: None,
            errors: vec![None; link.len()],
            stats: ErrorStats::default(),
        };
    }
    let v = sum / count as f64;
    let errors: Vec<Option<f64>> = link
        .iter()
        .enumerate()
        .map(|(t, pose)| {
            let m = sample(&raw[t * n..(t + 1) * n], marker)?;
            pose.map(|p| (m - p.transform(&v)).norm())
        })
        .collect();
    let stats = ErrorStats::of(errors.iter().flatten().copied());
    VMarker {
        label,
        segment,
        local: Some(v),
        errors,
        stats,
    }
}

/// Statistics pooled over several v-markers (all their present per-frame errors).
pub fn pooled(vmarkers: &[&VMarker]) -> ErrorStats {
    ErrorStats::of(
        vmarkers
            .iter()
            .flat_map(|v| v.errors.iter().flatten().copied()),
    )
}

/// V-markers of every marker of every segment, and per-segment pooled statistics.
pub fn compute_vmarkers(
    trial: &Trial,
    model: &Model,
    segments: &[SegmentFit],
    parallel: bool,
) -> (Vec<VMarker>, Vec<ErrorStats>) {
    let jobs: Vec<(usize, usize)> = model
        .segments
        .iter()
        .enumerate()
        .flat_map(|(s, seg)| {
            seg.markers
                .iter()
                .filter_map(move |m| trial.markers.index_of(m).map(|i| (s, i)))
        })
        .collect();
    let one = |&(s, i): &(usize, usize)| vmarker(trial, i, s, &segments[s].link);
    let vms: Vec<VMarker> = if parallel {
        jobs.par_iter().map(one).collect()
    } else {
        jobs.iter().map(one).collect()
    };
    let stats = (0..model.segments.len())
        .map(|s| pooled(&vms.iter().filter(|v| v.segment == s).collect::<Vec<_>>()))
        .collect();
    (vms, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::frames::Pose;
    use linkfit_data::trial::Markers;
    use nalgebra::Matrix3;

    #[test]
    fn stats_of_known_values() {
        let s = ErrorStats::of([1.0, 2.0, 3.0, 4.0]);
        assert_eq!(s.frames, 4);
        assert!((s.mean_m - 2.5).abs() < 1e-15);
        assert!((s.variance_m2 - 1.25).abs() < 1e-15);
        assert!((s.rms_m - 7.5f64.sqrt()).abs() < 1e-15);
        assert_eq!(s.max_m, 4.0);
    }

    #[test]
    fn marker_sliding_along_x_gives_known_errors() {
        // Link at rest at the origin; the marker sits at x = 0.1 +/- 0.01 alternately:
        // the v-marker is at the mean x = 0.1, every error is 0.01.
        let frames = 4;
        let samples = (0..frames).map(|t| {
            Some(Vector3::new(
                0.1 + if t % 2 == 0 { 0.01 } else { -0.01 },
                0.0,
                0.0,
            ))
        });
        let trial = Trial::from_markers(
            Markers::from_samples(vec!["M".into()], frames, samples).unwrap(),
            100.0,
        );
        let link = SegmentFrames {
            poses: vec![
                Ok(Pose {
                    origin: Vector3::zeros(),
                    rotation: Matrix3::identity(),
                });
                frames
            ],
        };
        let v = vmarker(&trial, 0, 0, &link);
        assert!((v.local.unwrap() - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
        assert!((v.stats.mean_m - 0.01).abs() < 1e-15);
        assert!(v.stats.sd_m < 1e-9);
    }
}
