//! Step 2 of the paper: the constant joint vectors of every joint, by least squares (Eq. 3).
//!
//! For joint n between parent segment u and child segment l, the joint vectors `r_un` (the
//! centre in u's tentative frame, m) and `r_ln` (in l's, m) minimise, over the frames t where
//! both tentative frames exist,
//!
//! ```text
//! sum_t | (o_u'(t) + A_u'(t) r_un) - (o_l'(t) + A_l'(t) r_ln) |^2      (paper Eq. 3, read r_un)
//! ```
//!
//! i.e. `[A_u' -A_l'] [r_un; r_ln] = o_l' - o_u'` in the least-squares sense. The 6x6 normal
//! equations are accumulated in one pass ([`JointAccumulator`], mergeable across threads) and
//! solved by SVD ([`solve_joint`]), never a bare inverse. A direction along which the data do
//! not fix the centre (a knee that only flexes) is detected and fixed from the model's prior
//! point, or else from the midpoint of the two frames' origins, with a warning either way.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::frames::Pose;

type Matrix6 = SMatrix<f64, 6, 6>;
type Vector6 = SVector<f64, 6>;

/// Relative singular value (`sigma_k / sigma_max` of the 6x6 normal matrix) below which a
/// direction is undetermined, whatever the residual. For a relative motion that is mostly a
/// rotation about one axis, `sigma_k / sigma_max` is about a quarter of the mean square of the
/// rotation angle (rad) about the perpendicular axes, so 1e-4 means less than about 1.1° RMS
/// of such rotation: a residual of 1 mm would then move the centre by 5 cm or more along
/// the axis.
pub const UNDETERMINED_REL: f64 = 1e-4;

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

/// Where the free direction of an undetermined joint centre was taken from.
#[derive(Debug, Clone, PartialEq)]
pub enum FreeDirectionFix {
    /// The model's prior point (its name, e.g. `mid(LE, ME)`), averaged in both tentative
    /// frames over the trial.
    Prior(String),
    /// The midpoint of the two tentative frames' origins (minimum norm about it).
    OriginsMidpoint,
}

/// The free direction(s) of an undetermined joint centre.
#[derive(Debug, Clone, PartialEq)]
pub struct Undetermined {
    /// Unit direction of the free axis in the parent's tentative frame, one per free
    /// direction (the parent's part of the 6-vector's null direction, normalised).
    pub axes_parent: Vec<Vector3<f64>>,
    /// For each: the worst-case shift (m) of the centre along that direction that a
    /// perturbation as large as the observed residual could cause, `rms * sqrt(n / sigma)`
    /// (infinite when `sigma` is zero).
    pub shift_bound_m: Vec<f64>,
    /// What fixed it.
    pub fixed_by: FreeDirectionFix,
    /// Whether the model named a prior that could not be used (its markers absent).
    pub prior_unavailable: bool,
}

/// The solution of Eq. 3 for one joint, with its diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSolution {
    /// `r_un`: the centre in the parent's tentative frame (m).
    pub r_parent: Vector3<f64>,
    /// `r_ln`: the centre in the child's tentative frame (m).
    pub r_child: Vector3<f64>,
    /// RMS over the frames used of the Eq.-3 residual |j_u(t) - j_l(t)| (m): how far the two
    /// links come apart at the joint.
    pub residual_rms_m: f64,
    /// Singular values of the normal matrix divided by the frames used, descending
    /// (dimensionless; the largest is at most 2).
    pub singular_values: [f64; 6],
    /// `sigma_max / sigma_min`; `None` when `sigma_min` is zero.
    pub condition: Option<f64>,
    /// Frames in which both segments' tentative frames exist.
    pub frames_used: u64,
    /// `Some` when some direction was undetermined and fixed from a prior or the midpoint.
    pub undetermined: Option<Undetermined>,
    /// Directions kept from the data although weakly determined (no prior to fix them): unit
    /// axis in the parent's tentative frame and worst-case shift (m), as in [`Undetermined`].
    pub weak: Vec<(Vector3<f64>, f64)>,
    /// Whether the centre was given rather than estimated: a regression's centre used as a point
    /// of the child's triad (`joint(NAME)`), `r_un` and `r_ln` its mean in the two frames.
    pub centre_given: bool,
}

/// Solves Eq. 3 from its accumulated sums.
///
/// A direction `v_k` of the 6-vector (singular value `sigma_k` of `N`) is undetermined when
/// `sigma_k < UNDETERMINED_REL * sigma_max`. It is weakly determined when the worst-case shift
/// along it that a perturbation as large as the observed residual could cause,
/// `rms * sqrt(n / sigma_k)` (Cauchy–Schwarz on `v_k^T N^-1 sum M^T e`), exceeds `bound_m`
/// (m). Undetermined directions, and weak ones when the model names a prior point
/// (`prior_name`, accumulated in `acc`), are fixed by the projection of the prior (in both
/// frames, averaged over the trial) or else of the midpoint of the two frames' origins; weak
/// directions without a prior keep the data's solution and are listed in
/// [`JointSolution::weak`]. Returns `None` with no frames.
pub fn solve_joint(
    acc: &JointAccumulator,
    prior_name: Option<&str>,
    bound_m: f64,
) -> Option<JointSolution> {
    if acc.n == 0 {
        return None;
    }
    let n = acc.n as f64;
    let (m, g) = acc.normal_equations();
    // N is symmetric positive semi-definite: its SVD is its eigendecomposition (U = V,
    // singular values = eigenvalues). nalgebra's symmetric QR is markedly more accurate here
    // than its general SVD (which loses ~1e-4 relative on such 6x6 systems).
    let eig = (m / n).symmetric_eigen();
    let u = eig.eigenvectors;
    let sv = eig.eigenvalues.map(|e| e.max(0.0));
    let mut order: [usize; 6] = [0, 1, 2, 3, 4, 5];
    order.sort_by(|&a, &b| sv[b].total_cmp(&sv[a]));
    let sigma: [f64; 6] = order.map(|i| sv[i]);
    let smax = sigma[0];
    let g = g / n;
    let mn = m / n;
    // Informative part: x = sum over the kept directions of v (v.g) / sigma, refined twice
    // (x += N+ (g - N x)) so that rounding in the decomposition does not reach the answer.
    let solve = |keep: &dyn Fn(usize) -> bool| {
        let pinv = |r: &Vector6| {
            let mut x = Vector6::zeros();
            for (k, &i) in order.iter().enumerate() {
                if keep(k) {
                    let v = u.column(i);
                    x += v * (v.dot(r) / sigma[k]);
                }
            }
            x
        };
        let mut x = pinv(&g);
        for _ in 0..2 {
            x += pinv(&(g - mn * x));
        }
        x
    };
    let numerically_free = |k: usize| sigma[k].is_nan() || sigma[k] <= UNDETERMINED_REL * smax;
    let mut x = solve(&|k| !numerically_free(k));
    let rms = acc.mean_square_residual(&x).sqrt();
    let prior = (acc.n_prior > 0 && prior_name.is_some()).then(|| {
        let np = acc.n_prior as f64;
        stack(&(acc.prior_u / np), &(acc.prior_l / np))
    });
    let is_weak = |k: usize| !numerically_free(k) && rms / sigma[k].sqrt() > bound_m;
    let free: Vec<usize> = (0..6)
        .filter(|&k| numerically_free(k) || (is_weak(k) && prior.is_some()))
        .collect();
    let axis_of = |k: usize| {
        let v = u.column(order[k]);
        let vu = Vector3::new(v[0], v[1], v[2]);
        vu.try_normalize(1e-300).unwrap_or(vu)
    };
    let weak: Vec<(Vector3<f64>, f64)> = (0..6)
        .filter(|&k| is_weak(k) && !free.contains(&k))
        .map(|k| (axis_of(k), rms / sigma[k].sqrt()))
        .collect();
    let mut undetermined = None;
    if !free.is_empty() {
        x = solve(&|k| !free.contains(&k));
        let reference = prior.unwrap_or_else(|| {
            // Midpoint of the origins, in both frames: A_u^T (o_l - o_u) / 2 and
            // A_l^T (o_u - o_l) / 2, averaged: g / 2 in the stacked sign convention.
            stack(&(acc.gu / (2.0 * n)), &(-acc.gl / (2.0 * n)))
        });
        let mut axes_parent = Vec::new();
        let mut shift_bound_m = Vec::new();
        for &k in &free {
            let v = u.column(order[k]).into_owned();
            // x is orthogonal to the free directions, so this sets its component along v to
            // the reference's.
            x += v * v.dot(&reference);
            axes_parent.push(axis_of(k));
            shift_bound_m.push(rms / sigma[k].max(0.0).sqrt());
        }
        undetermined = Some(Undetermined {
            axes_parent,
            shift_bound_m,
            fixed_by: match (prior, prior_name) {
                (Some(_), Some(name)) => FreeDirectionFix::Prior(name.to_string()),
                _ => FreeDirectionFix::OriginsMidpoint,
            },
            prior_unavailable: prior_name.is_some() && acc.n_prior == 0,
        });
    }
    let rms = acc.mean_square_residual(&x).sqrt();
    let smin = sigma[5];
    Some(JointSolution {
        r_parent: Vector3::new(x[0], x[1], x[2]),
        r_child: Vector3::new(x[3], x[4], x[5]),
        residual_rms_m: rms,
        singular_values: sigma,
        condition: (smin > 0.0).then(|| smax / smin),
        frames_used: acc.n,
        undetermined,
        weak,
        centre_given: false,
    })
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6 {
    Vector6::new(a[0], a[1], a[2], b[0], b[1], b[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn rot(a: f64, b: f64, c: f64) -> Matrix3<f64> {
        Rotation3::from_euler_angles(a, b, c).into_inner()
    }

    /// Two links joined at `c` (global at rest); parent frames at `o_u` with posture `Ru`,
    /// child rotated by `Rl`: generate consistent frames for known joint vectors.
    fn frames(ru: Matrix3<f64>, rl: Matrix3<f64>, o_u: Vector3<f64>) -> (Pose, Pose) {
        let r_un = Vector3::new(0.02, -0.2, 0.01);
        let r_ln = Vector3::new(-0.01, 0.18, 0.03);
        let u = Pose {
            origin: o_u,
            rotation: ru,
        };
        let j = u.transform(&r_un);
        let l = Pose {
            origin: j - rl * r_ln,
            rotation: rl,
        };
        (u, l)
    }

    #[test]
    fn six_by_six_solve_recovers_known_joint_vectors() {
        let mut acc = JointAccumulator::default();
        for t in 0..50 {
            let s = t as f64 * 0.13;
            let ru = rot(0.1 * s.sin(), 0.2 * s.cos(), 0.05 * s);
            let rl = ru * rot(0.4 * (1.3 * s).sin(), 0.3 * (0.7 * s).cos(), 0.8 * s.sin());
            let (u, l) = frames(ru, rl, Vector3::new(s * 0.1, 0.9, 0.02 * s));
            acc.add(&u, &l);
        }
        let sol = solve_joint(&acc, None, 0.05).unwrap();
        assert!((sol.r_parent - Vector3::new(0.02, -0.2, 0.01)).norm() < 1e-12);
        assert!((sol.r_child - Vector3::new(-0.01, 0.18, 0.03)).norm() < 1e-12);
        assert!(sol.residual_rms_m < 1e-7);
        assert!(sol.undetermined.is_none());
        assert_eq!(sol.frames_used, 50);
        assert!(sol.singular_values[0] <= 2.0 + 1e-12);
        // Accumulating in two halves and merging gives the same sums.
        let mut a = JointAccumulator::default();
        let mut b = JointAccumulator::default();
        for t in 0..50 {
            let s = t as f64 * 0.13;
            let ru = rot(0.1 * s.sin(), 0.2 * s.cos(), 0.05 * s);
            let rl = ru * rot(0.4 * (1.3 * s).sin(), 0.3 * (0.7 * s).cos(), 0.8 * s.sin());
            let (u, l) = frames(ru, rl, Vector3::new(s * 0.1, 0.9, 0.02 * s));
            if t < 20 { &mut a } else { &mut b }.add(&u, &l);
        }
        let m = a.merge(&b);
        assert_eq!(m.n, acc.n);
        assert!((m.s - acc.s).norm() < 1e-12);
    }

    #[test]
    fn hinge_motion_leaves_the_axis_free_and_the_prior_fixes_it() {
        // Child rotates about the parent's z axis only: the centre is free along z.
        let mut acc = JointAccumulator::default();
        let ru = rot(0.0, 0.0, 0.0);
        let prior_global_offset = Vector3::new(0.0, 0.0, 0.015);
        for t in 0..40 {
            let rl = rot(0.0, 0.0, 0.02 * t as f64);
            let (u, l) = frames(ru, rl, Vector3::new(0.0, 1.0, 0.0));
            let true_centre = u.transform(&Vector3::new(0.02, -0.2, 0.01));
            acc.add(&u, &l);
            acc.add_prior(&u, &l, &(true_centre + prior_global_offset));
        }
        let sol = solve_joint(&acc, Some("mid(LE, ME)"), 0.05).unwrap();
        let und = sol.undetermined.clone().unwrap();
        assert_eq!(und.axes_parent.len(), 1);
        assert!(und.axes_parent[0].z.abs() > 1.0 - 1e-9);
        assert_eq!(und.fixed_by, FreeDirectionFix::Prior("mid(LE, ME)".into()));
        // Along the free axis the solution takes the prior (1.5 cm above the true centre).
        assert!((sol.r_parent - Vector3::new(0.02, -0.2, 0.025)).norm() < 1e-9);
        assert!(sol.residual_rms_m < 1e-7);
        // Without a prior: the midpoint of the origins fixes it, and is flagged as such.
        let mut acc2 = acc;
        acc2.n_prior = 0;
        let sol2 = solve_joint(&acc2, None, 0.05).unwrap();
        assert_eq!(
            sol2.undetermined.unwrap().fixed_by,
            FreeDirectionFix::OriginsMidpoint
        );
        // The parent origin is at z = 0 and the child's at z = 0.01 - 0.03 = -0.02 (parent
        // frame), so the centre is put at their midpoint, z = -0.01.
        assert!((sol2.r_parent - Vector3::new(0.02, -0.2, -0.01)).norm() < 1e-9);
    }
}
