//! Validation by virtual markers (paper Eq. 8).
//!
//! For a real marker i on link k, its v-marker is fixed in the link at
//! `v_i = mean_t A_k(t)^T (m_i(t) - O_k(t))` (m, link frame), i.e. at `O_k(t) + A_k(t) v_i` in
//! frame t. The error is the distance between the marker and its v-marker; it is summarised per
//! marker and per segment (mean, variance, SD, RMS, max), and kept as a time series.

use nalgebra::Vector3;

use super::frames::{sample, SegmentFrames};
use linkfit_data::trial::Trial;

/// Summary statistics of a distance (m) over frames.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ErrorStats {
    /// Frames counted.
    pub frames: usize,
    /// Mean (m).
    pub mean_m: f64,
    /// Variance (m², population: divided by the frames counted).
    pub variance_m2: f64,
    /// Standard deviation (m), the square root of the variance.
    pub sd_m: f64,
    /// Root mean square (m).
    pub rms_m: f64,
    /// Maximum (m).
    pub max_m: f64,
}

impl ErrorStats {
    /// Statistics of the present values.
    pub fn of(values: impl IntoIterator<Item = f64>) -> ErrorStats {
        let (mut n, mut s, mut s2, mut mx) = (0usize, 0.0, 0.0, 0.0f64);
        for v in values {
            n += 1;
            s += v;
            s2 += v * v;
            mx = mx.max(v);
        }
        if n == 0 {
            return ErrorStats::default();
        }
        let mean = s / n as f64;
        let ms = s2 / n as f64;
        let var = (ms - mean * mean).max(0.0);
        ErrorStats {
            frames: n,
            mean_m: mean,
            variance_m2: var,
            sd_m: var.sqrt(),
            rms_m: ms.sqrt(),
            max_m: mx,
        }
    }

    /// Statistics of the finite values of `values` (in m); all zero when there is none.
    pub fn from_values(values: &[Option<f64>]) -> ErrorStats {
        let finite = || values.iter().flatten().copied().filter(|v| v.is_finite());
        let n = finite().count();
        if n == 0 {
            return ErrorStats::default();
        }
        let nf = n as f64;
        let mean = finite().sum::<f64>() / nf;
        let variance = finite().map(|v| (v - mean) * (v - mean)).sum::<f64>() / nf;
        let rms = (finite().map(|v| v * v).sum::<f64>() / nf).sqrt();
        let max = finite().fold(f64::NEG_INFINITY, f64::max);
        ErrorStats {
            frames: n,
            mean_m: mean,
            variance_m2: variance,
            sd_m: variance.sqrt(),
            rms_m: rms,
            max_m: max,
        }
    }
}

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
        link.poses.get(t)?.as_ref().map(|p| p.transform(&v))
    }
}

/// Computes the v-marker of marker `marker` (trial index) on a link with poses `link`.
pub fn vmarker(trial: &Trial, marker: usize, segment: usize, link: &SegmentFrames) -> VMarker {
    let n = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    let label = trial.markers.labels()[marker].clone();
    let mut sum = Vector3::zeros();
    let mut count = 0usize;
    for (t, pose) in link.poses.iter().enumerate() {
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
            errors: vec![None; link.poses.len()],
            stats: ErrorStats::default(),
        };
    }
    let v = sum / count as f64;
    let errors: Vec<Option<f64>> = link
        .poses
        .iter()
        .enumerate()
        .map(|(t, pose)| {
            let m = sample(&raw[t * n..(t + 1) * n], marker)?;
            pose.as_ref().map(|p| (m - p.transform(&v)).norm())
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
                Some(Pose {
                    origin: Vector3::zeros(),
                    rotation: Matrix3::identity(),
                });
                frames
            ],
            missing: vec![],
        };
        let v = vmarker(&trial, 0, 0, &link);
        assert!((v.local.unwrap() - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
        assert!((v.stats.mean_m - 0.01).abs() < 1e-15);
        assert!(v.stats.sd_m < 1e-9);
    }
}
