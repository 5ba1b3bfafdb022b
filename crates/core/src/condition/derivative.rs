//! Velocity and acceleration of marker trajectories by finite differences.
//!
//! Differences are taken within each contiguous run of valid samples, never across a gap; a
//! derivative is missing wherever its stencil would reach a missing sample.
//! - Inside a run: central differences, `v = (x[i+1] − x[i−1]) / (2 dt)` and
//!   `a = (x[i+1] − 2 x[i] + x[i−1]) / dt²` (second-order accurate; exact for quadratics).
//! - At the two ends of a run, per [`Ends`]: either one-sided differences of the same, second,
//!   order (`v = (−3 x0 + 4 x1 − x2) / (2 dt)`, `a = (2 x0 − 5 x1 + 4 x2 − x3) / dt²`, and
//!   their mirror images), or missing.
//! - A run too short for any second-order stencil (fewer than 3 samples for velocity; for
//!   acceleration fewer than 3, or fewer than 4 at the ends with [`Ends::OneSided`]) gives
//!   missing values there.
//!
//! Differentiation amplifies noise in proportion to frequency (twice for acceleration): filter
//! the positions first ([`super::Butterworth`]). Units: positions in metres give m/s and m/s².

use super::error::ConditionError;
use super::gaps::runs_of;
use linkfit_data::trial::Markers;
use nalgebra::Vector3;

/// What the derivative is at the first and last sample of each run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ends {
    /// Second-order one-sided differences (the default).
    #[default]
    OneSided,
    /// Missing: only central differences are reported.
    Missing,
}

type Samples = Vec<Option<Vector3<f64>>>;

fn check_rate(rate_hz: f64) -> Result<f64, ConditionError> {
    if rate_hz.is_finite() && rate_hz > 0.0 {
        Ok(1.0 / rate_hz)
    } else {
        Err(ConditionError::InvalidRate { rate_hz })
    }
}

/// Applies a finite-difference stencil to every contiguous run of present samples: `interior`
/// gives the value at an interior index `i` of the run's samples `x`, `ends` the values at the
/// run's first and last sample (or `None` to leave them missing). Runs shorter than
/// `min_len` stay missing.
fn per_run(
    samples: &[Option<Vector3<f64>>],
    min_len: usize,
    interior: impl Fn(&[Vector3<f64>], usize) -> Vector3<f64>,
    ends: impl Fn(&[Vector3<f64>]) -> Option<(Vector3<f64>, Vector3<f64>)>,
) -> Samples {
    let mut out = vec![None; samples.len()];
    for run in runs_of(samples.len(), |f| samples[f].is_some()) {
        let x: Vec<Vector3<f64>> = samples[run.start..run.end]
            .iter()
            .flatten()
            .copied()
            .collect();
        let n = x.len();
        if n < min_len {
            continue;
        }
        for i in 1..n - 1 {
            out[run.start + i] = Some(interior(&x, i));
        }
        if let Some((first, last)) = ends(&x) {
            out[run.start] = Some(first);
            out[run.end - 1] = Some(last);
        }
    }
    out
}

/// Velocity (units of `samples` per second, m/s for metres) of a trajectory sampled at
/// `rate_hz`, one value per sample. Error: a rate that is not positive and finite.
pub fn velocity(
    samples: &[Option<Vector3<f64>>],
    rate_hz: f64,
    ends: Ends,
) -> Result<Samples, ConditionError> {
    let dt = check_rate(rate_hz)?;
    Ok(per_run(
        samples,
        3,
        |x, i| (x[i + 1] - x[i - 1]) / (2.0 * dt),
        |x| {
            let n = x.len();
            (ends == Ends::OneSided).then(|| {
                (
                    (-3.0 * x[0] + 4.0 * x[1] - x[2]) / (2.0 * dt),
                    (3.0 * x[n - 1] - 4.0 * x[n - 2] + x[n - 3]) / (2.0 * dt),
                )
            })
        },
    ))
}

/// Acceleration (units of `samples` per second squared, m/s² for metres) of a trajectory
/// sampled at `rate_hz`, one value per sample. Error: a rate that is not positive and finite.
pub fn acceleration(
    samples: &[Option<Vector3<f64>>],
    rate_hz: f64,
    ends: Ends,
) -> Result<Samples, ConditionError> {
    let dt = check_rate(rate_hz)?;
    let dt2 = dt * dt;
    Ok(per_run(
        samples,
        3,
        |x, i| (x[i + 1] - 2.0 * x[i] + x[i - 1]) / dt2,
        |x| {
            let n = x.len();
            (ends == Ends::OneSided && n >= 4).then(|| {
                (
                    (2.0 * x[0] - 5.0 * x[1] + 4.0 * x[2] - x[3]) / dt2,
                    (2.0 * x[n - 1] - 5.0 * x[n - 2] + 4.0 * x[n - 3] - x[n - 4]) / dt2,
                )
            })
        },
    ))
}

/// Velocity (m/s, global frame) of one marker of a trial sampled at `rate_hz`, per frame.
/// `marker` out of range gives an empty vector.
pub fn marker_velocity(
    markers: &Markers,
    marker: usize,
    rate_hz: f64,
    ends: Ends,
) -> Result<Samples, ConditionError> {
    if marker >= markers.n_markers() {
        check_rate(rate_hz)?;
        return Ok(Vec::new());
    }
    let x: Samples = markers.trajectory(marker).collect();
    velocity(&x, rate_hz, ends)
}

/// Acceleration (m/s², global frame) of one marker of a trial sampled at `rate_hz`, per frame.
/// `marker` out of range gives an empty vector.
pub fn marker_acceleration(
    markers: &Markers,
    marker: usize,
    rate_hz: f64,
    ends: Ends,
) -> Result<Samples, ConditionError> {
    if marker >= markers.n_markers() {
        check_rate(rate_hz)?;
        return Ok(Vec::new());
    }
    let x: Samples = markers.trajectory(marker).collect();
    acceleration(&x, rate_hz, ends)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_on_polynomials_including_run_ends() {
        // Velocity stencils are exact for quadratics, acceleration stencils for cubics.
        let rate = 50.0;
        let q = |t: f64| Vector3::new(1.0 + 2.0 * t - 3.0 * t * t, t * t, -t);
        let dq = |t: f64| Vector3::new(2.0 - 6.0 * t, 2.0 * t, -1.0);
        let c = |t: f64| Vector3::new(t * t * t - t, 0.5 * t * t, 2.0);
        let ddc = |t: f64| Vector3::new(6.0 * t, 1.0, 0.0);
        let mut xq: Samples = (0..20).map(|i| Some(q(i as f64 / rate))).collect();
        let mut xc: Samples = (0..20).map(|i| Some(c(i as f64 / rate))).collect();
        xq[8] = None;
        xc[8] = None;
        let v = velocity(&xq, rate, Ends::OneSided).unwrap();
        let a = acceleration(&xc, rate, Ends::OneSided).unwrap();
        for i in 0..20 {
            let t = i as f64 / rate;
            if i == 8 {
                assert!(v[i].is_none() && a[i].is_none());
                continue;
            }
            assert!((v[i].unwrap() - dq(t)).norm() < 1e-9, "v at {i}");
            assert!((a[i].unwrap() - ddc(t)).norm() < 1e-6, "a at {i}");
        }
        let v = velocity(&xq, rate, Ends::Missing).unwrap();
        for i in [0, 7, 9, 19] {
            assert!(v[i].is_none(), "end {i} should be missing");
        }
        assert!(v[1].is_some() && v[10].is_some());
    }

    #[test]
    fn short_runs_and_bad_rates() {
        let p = Some(Vector3::new(1.0, 2.0, 3.0));
        let x = vec![p, p, None, p, p, p];
        let v = velocity(&x, 100.0, Ends::OneSided).unwrap();
        assert_eq!(v[0], None);
        assert_eq!(v[1], None);
        assert_eq!(v[3], Some(Vector3::zeros()));
        let a = acceleration(&x, 100.0, Ends::OneSided).unwrap();
        assert_eq!(
            a[3], None,
            "3-sample run: no second-order one-sided stencil"
        );
        assert_eq!(a[4], Some(Vector3::zeros()));
        assert!(matches!(
            velocity(&x, 0.0, Ends::OneSided),
            Err(ConditionError::InvalidRate { .. })
        ));
    }
}
