//! Summary statistics of a distance over frames: the v-marker errors of Eq. 8 and the figures
//! the report and the summary print (the paper prints mean ± variance).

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
