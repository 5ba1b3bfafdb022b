//! The sums of Step 2's least squares (paper Eq. 3) for one joint, accumulated in one pass over
//! the frames where both tentative frames exist, mergeable across threads; [`super::joints`]
//! solves them.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::frames::Pose;

/// The 6x6 normal matrix of Eq. 3.
pub type Matrix6 = SMatrix<f64, 6, 6>;
/// A stacked pair of joint vectors `[r_un; r_ln]` (m), or Eq. 3's right-hand side.
pub type Vector6 = SVector<f64, 6>;

/// The sums of Eq. 3's normal equations over the frames seen so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAccumulator {
    /// Frames accumulated.
    pub n: u64,
    /// `sum A_u'^T A_l'`.
    pub s: Matrix3<f64>,
    /// `sum A_u'^T b` with `b = o_l' - o_u'` (m).
    pub gu: Vector3<f64>,
    /// `sum A_l'^T b` (m).
    pub gl: Vector3<f64>,
    /// `sum |b|^2` (m²).
    pub bb: f64,
    /// Frames in which the prior point was present.
    pub n_prior: u64,
    /// `sum A_u'^T (p - o_u')`: the prior point in u's tentative frame (m), summed.
    pub prior_u: Vector3<f64>,
    /// `sum A_l'^T (p - o_l')`: the prior point in l's tentative frame (m), summed.
    pub prior_l: Vector3<f64>,
}

impl Default for JointAccumulator {
    fn default() -> Self {
        JointAccumulator {
            n: 0,
            s: Matrix3::zeros(),
            gu: Vector3::zeros(),
            gl: Vector3::zeros(),
            bb: 0.0,
            n_prior: 0,
            prior_u: Vector3::zeros(),
            prior_l: Vector3::zeros(),
        }
    }
}

impl JointAccumulator {
    /// Adds one frame: the parent's and the child's tentative frames (global, m).
    #[inline]
    pub fn add(&mut self, u: &Pose, l: &Pose) {
        let b = l.origin - u.origin;
        self.n += 1;
        self.s += u.rotation.tr_mul(&l.rotation);
        self.gu += u.rotation.tr_mul(&b);
        self.gl += l.rotation.tr_mul(&b);
        self.bb += b.norm_squared();
    }

    /// Adds the prior point `p` (global, m) of a frame where both frames exist.
    #[inline]
    pub fn add_prior(&mut self, u: &Pose, l: &Pose, p: &Vector3<f64>) {
        self.n_prior += 1;
        self.prior_u += u.local(p);
        self.prior_l += l.local(p);
    }

    /// The sums of two disjoint sets of frames.
    pub fn merge(mut self, o: &JointAccumulator) -> JointAccumulator {
        self.n += o.n;
        self.s += o.s;
        self.gu += o.gu;
        self.gl += o.gl;
        self.bb += o.bb;
        self.n_prior += o.n_prior;
        self.prior_u += o.prior_u;
        self.prior_l += o.prior_l;
        self
    }

    /// The normal matrix `N = sum M^T M` (M = [A_u' -A_l']) and right-hand side `sum M^T b`.
    pub fn normal_equations(&self) -> (Matrix6, Vector6) {
        let n = self.n as f64;
        let mut m = Matrix6::zeros();
        for i in 0..3 {
            m[(i, i)] = n;
            m[(i + 3, i + 3)] = n;
            for j in 0..3 {
                m[(i, j + 3)] = -self.s[(i, j)];
                m[(j + 3, i)] = -self.s[(i, j)];
            }
        }
        let mut rhs = Vector6::zeros();
        for i in 0..3 {
            rhs[i] = self.gu[i];
            rhs[i + 3] = -self.gl[i];
        }
        (m, rhs)
    }

    /// Mean squared Eq.-3 residual (m²) of the joint vectors `x = [r_un; r_ln]`, from the sums:
    /// `(x^T N x - 2 x^T g + sum |b|^2) / n`. Rounding limits it to about `1e-16 |b|²`: an RMS
    /// below about 1e-8 m reads as "zero".
    pub fn mean_square_residual(&self, x: &Vector6) -> f64 {
        if self.n == 0 {
            return 0.0;
        }
        let (m, g) = self.normal_equations();
        let ssr = (x.dot(&(m * x)) - 2.0 * x.dot(&g) + self.bb).max(0.0);
        ssr / self.n as f64
    }
}
