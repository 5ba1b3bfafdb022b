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
    // One job gives one v-marker; the fallback is never taken.
    vmarkers_of(trial, &[(segment, marker, link)], false)
        .pop()
        .unwrap_or_else(|| VMarker {
            label: String::new(),
            segment,
            local: None,
            errors: Vec::new(),
            stats: ErrorStats::default(),
        })
}

/// Frames per block of the error pass of [`vmarkers_of`] when it runs in parallel.
const BLOCK: usize = 1 << 14;

/// The v-markers of `jobs` (segment index, marker's trial index, the segment's link poses),
/// in their order.
///
/// Both passes go through the trial frame by frame with every v-marker at once, so that each
/// frame's markers and poses are read from memory once per pass, not once per v-marker (a
/// trial of a million frames is hundreds of megabytes: going through it once per marker was
/// most of a fit's time). The sums of the first pass (the fixed positions) run in frame order
/// for each v-marker, and the statistics too, so the numbers do not depend on `parallel`,
/// which spreads the second pass (the per-frame errors) over blocks of frames.
pub fn vmarkers_of(
    trial: &Trial,
    jobs: &[(usize, usize, &SegmentFrames)],
    parallel: bool,
) -> Vec<VMarker> {
    let n = trial.markers.n_markers();
    let raw = trial.markers.raw_metres();
    let frames = jobs.iter().map(|j| j.2.len()).max().unwrap_or(0);
    let row = |t: usize| raw.get(t * n..(t + 1) * n).unwrap_or(&[]);
    let at = |frame: &[[f64; 3]], i: usize| frame.get(i).and_then(|_| sample(frame, i));
    // Pass 1: the fixed positions, means of the marker in link coordinates.
    let mut sums = vec![(Vector3::zeros(), 0usize); jobs.len()];
    for t in 0..frames {
        let frame = row(t);
        for ((_, marker, link), (sum, count)) in jobs.iter().zip(&mut sums) {
            if let (Some(p), Some(m)) = (link.pose(t), at(frame, *marker)) {
                *sum += p.local(&m);
                *count += 1;
            }
        }
    }
    let locals: Vec<Option<Vector3<f64>>> = sums
        .iter()
        .map(|&(sum, count)| (count > 0).then(|| sum / count as f64))
        .collect();
    // Pass 2: the per-frame errors of `jobs` (fixed positions `locals`), frames `first..`
    // into `out` (one slice per job).
    let errors_into = |jobs: &[(usize, usize, &SegmentFrames)],
                       locals: &[Option<Vector3<f64>>],
                       first: usize,
                       out: &mut [&mut [Option<f64>]]| {
        let len = out.first().map_or(0, |o| o.len());
        for k in 0..len {
            let t = first + k;
            let frame = row(t);
            for (((_, marker, link), local), o) in jobs.iter().zip(locals).zip(out.iter_mut()) {
                o[k] = match (local, link.pose(t), at(frame, *marker)) {
                    (Some(v), Some(p), Some(m)) => Some((m - p.transform(v)).norm()),
                    _ => None,
                };
            }
        }
    };
    let mut errors: Vec<Vec<Option<f64>>> = jobs.iter().map(|j| vec![None; j.2.len()]).collect();
    if jobs.iter().any(|j| j.2.len() != frames) {
        // Links of different lengths (not from one fit): one v-marker at a time.
        for (j, e) in errors.iter_mut().enumerate() {
            errors_into(&jobs[j..=j], &locals[j..=j], 0, &mut [e.as_mut_slice()]);
        }
    } else if parallel && frames > BLOCK {
        // Block b of every v-marker's errors, together.
        let mut blocks: Vec<Vec<&mut [Option<f64>]>> = Vec::new();
        for e in &mut errors {
            for (b, chunk) in e.chunks_mut(BLOCK).enumerate() {
                if blocks.len() <= b {
                    blocks.push(Vec::with_capacity(jobs.len()));
                }
                blocks[b].push(chunk);
            }
        }
        blocks
            .into_par_iter()
            .enumerate()
            .for_each(|(b, mut out)| errors_into(jobs, &locals, b * BLOCK, &mut out));
    } else {
        let mut out: Vec<&mut [Option<f64>]> =
            errors.iter_mut().map(|e| e.as_mut_slice()).collect();
        errors_into(jobs, &locals, 0, &mut out);
    }
    let labels = trial.markers.labels();
    jobs.iter()
        .zip(locals)
        .zip(errors)
        .map(|((&(segment, marker, _), local), errors)| {
            let stats = if local.is_some() {
                ErrorStats::of(errors.iter().flatten().copied())
            } else {
                ErrorStats::default()
            };
            VMarker {
                label: labels.get(marker).cloned().unwrap_or_default(),
                segment,
                local,
                errors,
                stats,
            }
        })
        .collect()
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
    let jobs: Vec<(usize, usize, &SegmentFrames)> = model
        .segments
        .iter()
        .zip(segments)
        .enumerate()
        .flat_map(|(s, (seg, fit))| {
            seg.markers
                .iter()
                .filter_map(move |m| trial.markers.index_of(m).map(|i| (s, i, &fit.link)))
        })
        .collect();
    let vms = vmarkers_of(trial, &jobs, parallel);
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

    /// A trial of `frames` frames and `n` markers with gaps, and per segment a link with
    /// missing frames; numbers from a xorshift, rotations from unit quaternions (independent
    /// of the code under test).
    fn random_case(frames: usize, n: usize) -> (Trial, Vec<SegmentFrames>) {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut samples = Vec::with_capacity(frames * n);
        for _ in 0..frames * n {
            let p = Vector3::new(next(), next(), next());
            samples.push((next() > -0.4).then_some(p));
        }
        let labels = (0..n).map(|i| format!("M{i}")).collect();
        let trial = Trial::from_markers(
            Markers::from_samples(labels, frames, samples).unwrap(),
            100.0,
        );
        let links = (0..2)
            .map(|_| SegmentFrames {
                poses: (0..frames)
                    .map(|_| {
                        let (w, x, y, z) = (next(), next(), next(), next());
                        let q = nalgebra::UnitQuaternion::from_quaternion(
                            nalgebra::Quaternion::new(w, x, y, z),
                        );
                        let pose = Pose {
                            origin: Vector3::new(next(), next(), next()),
                            rotation: q.to_rotation_matrix().into_inner(),
                        };
                        if next() > -0.45 {
                            Ok(pose)
                        } else {
                            Err(crate::estimate::frames::MissingReason::Collinear)
                        }
                    })
                    .collect(),
            })
            .collect();
        (trial, links)
    }

    #[test]
    fn all_vmarkers_at_once_equal_one_at_a_time_and_do_not_depend_on_threads() {
        // More frames than a block of the parallel pass, and a last block cut short.
        let frames = 2 * BLOCK + 123;
        let (trial, links) = random_case(frames, 5);
        let jobs: Vec<(usize, usize, &SegmentFrames)> = vec![
            (0, 0, &links[0]),
            (0, 3, &links[0]),
            (1, 1, &links[1]),
            (1, 4, &links[1]),
        ];
        let seq = vmarkers_of(&trial, &jobs, false);
        let par = vmarkers_of(&trial, &jobs, true);
        // Bit for bit: the sums run in frame order either way.
        assert_eq!(seq, par);
        let raw = trial.markers.raw_metres();
        for (v, &(s, m, link)) in seq.iter().zip(&jobs) {
            // Straight from Eq. 8, one marker at a time.
            let (mut sum, mut count) = (Vector3::zeros(), 0);
            for t in 0..frames {
                let x = raw[t * 5 + m];
                if let (Ok(p), false) = (&link.poses[t], x[0].is_nan()) {
                    sum += p.rotation.transpose() * (Vector3::from(x) - p.origin);
                    count += 1;
                }
            }
            let local = sum / count as f64;
            assert_eq!(v.local, Some(local));
            assert_eq!((v.segment, v.label.as_str()), (s, format!("M{m}").as_str()));
            assert_eq!(v.errors.len(), frames);
            let mut present = 0;
            for t in 0..frames {
                let x = raw[t * 5 + m];
                let want = match (&link.poses[t], x[0].is_nan()) {
                    (Ok(p), false) => {
                        Some((Vector3::from(x) - (p.origin + p.rotation * local)).norm())
                    }
                    _ => None,
                };
                present += usize::from(want.is_some());
                assert_eq!(v.errors[t], want, "frame {t}");
            }
            assert_eq!(v.stats.frames, present);
            // One at a time, through the single v-marker's function: the same.
            assert_eq!(&vmarker(&trial, m, s, link), v);
        }
    }

    #[test]
    fn links_shorter_or_longer_than_the_trial_do_not_panic() {
        let (trial, links) = random_case(50, 3);
        let short = SegmentFrames {
            poses: links[0].poses[..20].to_vec(),
        };
        let mut long = links[1].clone();
        long.poses.extend(links[1].poses[..30].iter().cloned());
        for parallel in [false, true] {
            let v = vmarkers_of(&trial, &[(0, 0, &short), (1, 2, &long)], parallel);
            assert_eq!(v[0].errors.len(), 20);
            assert_eq!(v[1].errors.len(), 80);
            // Beyond the trial's frames there is no marker: no error.
            assert!(v[1].errors[50..].iter().all(Option::is_none));
            assert_eq!(v[0], vmarker(&trial, 0, 0, &short));
        }
    }
}
