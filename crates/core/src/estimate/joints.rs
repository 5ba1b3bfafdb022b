//! Step 2 of the paper for one joint: the constant joint vectors, by least squares (Eq. 3).
//!
//! For joint n between parent segment u and child segment l, the joint vectors `r_un` (the
//! centre in u's tentative frame, m) and `r_ln` (in l's, m) minimise, over the frames t where
//! both tentative frames exist,
//!
//! ```text
//! sum_t | (o_u'(t) + A_u'(t) r_un) - (o_l'(t) + A_l'(t) r_ln) |^2      (paper Eq. 3, read r_un)
//! ```
//!
//! i.e. `[A_u' -A_l'] [r_un; r_ln] = o_l' - o_u'` in the least-squares sense. The sums of the
//! 6x6 normal equations are accumulated in one pass ([`JointAccumulator`], mergeable across
//! threads) and solved here ([`solve_joint`]) by a rank-revealing decomposition, never a bare
//! inverse. A direction along which the data do not fix the centre (a knee that only flexes) is
//! detected and fixed from the model's prior point, or else from the midpoint of the two frames'
//! origins, with a warning either way.
//!
//! # The solve: one 3x3 SVD
//!
//! Divided by the frames used, the normal matrix is `N = [[I, −S̄], [−S̄ᵀ, I]]` with
//! `S̄ = mean_t A_u'(t)ᵀ A_l'(t)`, a mean of rotations (so `σ_i(S̄) <= 1`). With the SVD
//! `S̄ = U Σ Vᵀ`, `N [u_i; −v_i] = (1 + σ_i) [u_i; −v_i]` and `N [u_i; v_i] = (1 − σ_i) [u_i; v_i]`:
//! the eigenpairs of `N` are `1 ± σ_i` with unit vectors `[u_i; ∓v_i] / √2`, so the whole
//! decomposition is one 3x3 SVD of `S̄` ([`super::svd3`]; the structure SCoRE, Ehrig et al.
//! 2006, uses). A small eigenvalue `1 − σ_i` is a direction the relative motion hardly explores:
//! `σ_i` close to 1 means the two frames rotate together about `v_i`, the axis of a hinge. The
//! least-squares solution `x = Σ w_k (w_k · g) / λ_k` over the determined directions is then
//! refined twice (`x += N⁺ (g − N x)`), the residual `g − N x` computed with compensated
//! (twice-the-working-precision) dot products, so that the rounding of the decomposition does
//! not reach the answer.
//!
//! ## Precision, measured
//!
//! Against the exact solution of the same accumulated sums (double-double Gaussian elimination,
//! about 32 digits; it agrees with the constructed joint vectors to 1.5e-14 m or better on
//! noise-free data), over 20 random draws of each case (3 at 1e6 frames), largest error of the
//! six components of `[r_un; r_ln]` in metres, median / max:
//!
//! | case (smallest eigenvalue of `N`) | before: 6x6 symmetric eigen + 2 refinements | 6x6 eigen alone | 3x3 SVD alone | now: 3x3 SVD + compensated refinement | end to end |
//! |---|---|---|---|---|---|
//! | hip, 3-axis motion (1.1e-1) | 1.1e-16 / 4.2e-16 | 4.3e-16 / 9.0e-16 | 2.2e-16 / 6.4e-16 | 0 / 0 | 1.9e-15 |
//! | knee, 2° off the hinge axis (5.7e-4) | 1.6e-15 / 8.4e-15 | 3.0e-14 / 3.8e-8 | 7.1e-15 / 2.5e-14 | 0 / 0 | 5.1e-14 |
//! | knee, 1.5° off the hinge axis (3.2e-4) | 1.9e-15 / 1.2e-14 | 5.3e-14 / 4.2e-8 | 1.1e-14 / 4.4e-14 | 0 / 0 | 1.0e-13 |
//! | little motion, 3° about every axis (7.9e-4) | 2.0e-14 / 6.7e-14 | 7.2e-14 / 3.2e-13 | 5.1e-14 / 1.1e-13 | 0 / 0 | 3.5e-13 |
//! | joint 0.8 m from both origins, lab at 1 km (5.4e-2) | 1.2e-15 / 2.1e-15 | 4.6e-15 / 2.7e-14 | 2.1e-15 / 4.4e-15 | 0 / 0 | 1.5e-14 |
//! | knee 2°, joint 0.8 m away, lab at 1 km (5.7e-4) | 2.8e-14 / 6.2e-14 | 3.7e-13 / 3.9e-8 | 1.2e-13 / 3.7e-13 | 0 / 0 | 1.1e-12 |
//! | knee 2°, 1 mm noise (5.7e-4) | 1.4e-15 / 6.6e-15 | 3.2e-14 / 3.7e-8 | 7.9e-15 / 2.4e-14 | 0 / 0 | 7.3e-14 |
//! | knee 2°, 1e6 frames (4.8e-4) | 6.9e-16 / 3.4e-15 | 1.9e-14 / 6.7e-14 | 8.6e-15 / 1.9e-14 | 0 / 0 | 6.8e-13 |
//!
//! (0: equal to the exact solution rounded to f64, in every draw.) The 3x3 SVD is the more
//! precise decomposition, by up to six orders of magnitude in the worst draw; with the
//! compensated refinement the solve adds no error of its own. "End to end" is the error
//! against the exact least-squares solution of the frames themselves: the rounding of the f64
//! sums over the frames, the same for every solver, at most about a picometre.
//!
//! The 6x6 eigendecomposition was also wrong outright at times: nalgebra's symmetric
//! eigendecomposition can pair eigenvalues with the wrong eigenvectors (nalgebra issue #1109; on
//! means of rotations with 1e-3 rad of motion, 17 % of the 6x6 normal matrices). When it swapped
//! an undetermined direction with a determined one, the prior fixed the wrong direction: in 33
//! of 20,000 random hinge joints (one direction free, 0.1 mm noise) the centre moved by up to
//! 15 cm from the truth, the Eq.-3 residual up to 29 times the noise; and on a standing trial
//! (sample 26's `Standing_Hybrid_1`) the undetermined axes were reported beside each other's
//! shift bounds. `tests/step2_precision.rs` checks the solver against the same
//! double-double reference and on random hinge joints.

use nalgebra::{Matrix3, Vector3};

use super::accumulator::{JointAccumulator, Vector6};
use super::svd3::{svd3, Svd3};

/// Relative singular value (`sigma_k / sigma_max` of the 6x6 normal matrix) below which a
/// direction is undetermined, whatever the residual. For a relative motion that is mostly a
/// rotation about one axis, `sigma_k / sigma_max` is about a quarter of the mean square of the
/// rotation angle (rad) about the perpendicular axes, so 1e-4 means less than about 1.1° RMS
/// of such rotation: a residual of 1 mm would then move the centre by 5 cm or more along
/// the axis.
pub const UNDETERMINED_REL: f64 = 1e-4;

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
    /// direction (the parent's part of the 6-vector's null direction, normalised; its sign
    /// chosen so that its largest component is positive).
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
    let eig = Eigenpairs::of(acc);
    let (sigma, w) = (&eig.sigma, &eig.w);
    let smax = sigma[0];
    let numerically_free = |k: usize| sigma[k].is_nan() || sigma[k] <= UNDETERMINED_REL * smax;
    let mut x = eig.solve(acc, &|k| !numerically_free(k));
    let rms = acc.mean_square_residual(&x).sqrt();
    let prior = (acc.n_prior > 0 && prior_name.is_some()).then(|| {
        let np = acc.n_prior as f64;
        stack(&(acc.prior_u / np), &(acc.prior_l / np))
    });
    let is_weak = |k: usize| !numerically_free(k) && rms / sigma[k].sqrt() > bound_m;
    let free: Vec<usize> = (0..6)
        .filter(|&k| numerically_free(k) || (is_weak(k) && prior.is_some()))
        .collect();
    let weak: Vec<(Vector3<f64>, f64)> = (0..6)
        .filter(|&k| is_weak(k) && !free.contains(&k))
        .map(|k| (eig.axis_parent(k), rms / sigma[k].sqrt()))
        .collect();
    let mut undetermined = None;
    if !free.is_empty() {
        x = eig.solve(acc, &|k| !free.contains(&k));
        let reference = prior.unwrap_or_else(|| {
            // Midpoint of the origins, in both frames: A_u^T (o_l - o_u) / 2 and
            // A_l^T (o_u - o_l) / 2, averaged: g / 2 in the stacked sign convention.
            stack(&(acc.gu / (2.0 * n)), &(-acc.gl / (2.0 * n)))
        });
        let mut axes_parent = Vec::new();
        let mut shift_bound_m = Vec::new();
        for &k in &free {
            // x is orthogonal to the free directions, so this sets its component along w to
            // the reference's.
            x += w[k] * w[k].dot(&reference);
            axes_parent.push(eig.axis_parent(k));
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
        singular_values: *sigma,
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

/// The eigenpairs of a joint's normal matrix divided by its frames: eigenvalues `sigma`
/// descending, unit eigenvectors `w` (6-vectors `[parent; child]`).
struct Eigenpairs {
    sigma: [f64; 6],
    w: [Vector6; 6],
}

impl Eigenpairs {
    fn of(acc: &JointAccumulator) -> Eigenpairs {
        let (sigma, w) = normal_eigenpairs(&(acc.s / acc.n as f64));
        Eigenpairs { sigma, w }
    }

    /// The least-squares solution over the directions `k` with `keep(k)`:
    /// `x = sum_k w_k (w_k · g) / sigma_k`, refined twice (`x += N⁺ (g − N x)`, the residual
    /// compensated) so that rounding in the decomposition does not reach the answer.
    fn solve(&self, acc: &JointAccumulator, keep: &dyn Fn(usize) -> bool) -> Vector6 {
        let pinv = |r: &Vector6| {
            let mut x = Vector6::zeros();
            for k in (0..6).filter(|&k| keep(k)) {
                x += self.w[k] * (self.w[k].dot(r) / self.sigma[k]);
            }
            x
        };
        let mut x = pinv(&(acc.normal_equations().1 / acc.n as f64));
        for _ in 0..2 {
            x += pinv(&normal_residual(acc, &x));
        }
        x
    }

    /// Direction `k` as seen from the parent: the parent's part of `w_k`, normalised, its
    /// largest component positive (the sign of an eigenvector is arbitrary; this one does not
    /// depend on the decomposition's).
    fn axis_parent(&self, k: usize) -> Vector3<f64> {
        let w = &self.w[k];
        let vu = Vector3::new(w[0], w[1], w[2]);
        let a = vu.try_normalize(1e-300).unwrap_or(vu);
        if a[a.iamax()] < 0.0 {
            -a
        } else {
            a
        }
    }
}

/// The eigenpairs of the normal matrix `[[I, −S̄], [−S̄ᵀ, I]]`, eigenvalues descending (clamped
/// at 0) with unit eigenvectors, from the SVD `S̄ = U Σ Vᵀ` ([`svd3`], module documentation):
/// `1 + σ_i` with `[u_i; −v_i] / √2`, `1 − σ_i` with `[u_i; v_i] / √2`. With non-finite sums
/// every eigenvalue is NaN: every direction is then numerically free.
fn normal_eigenpairs(s_bar: &Matrix3<f64>) -> ([f64; 6], [Vector6; 6]) {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let Some(Svd3 { u, sigma: sv, v }) = svd3(s_bar) else {
        return ([f64::NAN; 6], std::array::from_fn(|k| Vector6::ith(k, 1.0)));
    };
    // σ descending: 1 + σ_0 ≥ 1 + σ_1 ≥ 1 + σ_2 ≥ 1 − σ_2 ≥ 1 − σ_1 ≥ 1 − σ_0.
    let (ui, vi) = (
        |i: usize| u.column(i).into_owned(),
        |i: usize| v.column(i).into_owned(),
    );
    let plus = |i: usize| ((1.0 + sv[i]).max(0.0), stack(&ui(i), &-vi(i)) * h);
    let minus = |i: usize| ((1.0 - sv[i]).max(0.0), stack(&ui(i), &vi(i)) * h);
    let pairs = [plus(0), plus(1), plus(2), minus(2), minus(1), minus(0)];
    (pairs.map(|p| p.0), pairs.map(|p| p.1))
}

/// The residual `(g − N x) / n` of the normal equations of `acc` at `x = [r_un; r_ln]`, each
/// component a compensated dot product (Ogita, Rump & Oishi 2005, Dot2: as if computed in twice
/// the working precision, then rounded once).
fn normal_residual(acc: &JointAccumulator, x: &Vector6) -> Vector6 {
    let n = acc.n as f64;
    let mut r = Vector6::zeros();
    for i in 0..3 {
        // (g − N x)_i = gu_i − n x_i + sum_j S_ij x_(3+j);
        // (g − N x)_(3+i) = −gl_i − n x_(3+i) + sum_j S_ji x_j.
        let top = [
            (acc.gu[i], 1.0),
            (-n, x[i]),
            (acc.s[(i, 0)], x[3]),
            (acc.s[(i, 1)], x[4]),
            (acc.s[(i, 2)], x[5]),
        ];
        let bottom = [
            (-acc.gl[i], 1.0),
            (-n, x[3 + i]),
            (acc.s[(0, i)], x[0]),
            (acc.s[(1, i)], x[1]),
            (acc.s[(2, i)], x[2]),
        ];
        r[i] = dot2(&top) / n;
        r[3 + i] = dot2(&bottom) / n;
    }
    r
}

/// `sum a_k b_k` with error-free products and sums (Dot2).
fn dot2(terms: &[(f64, f64)]) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for &(a, b) in terms {
        let p = a * b;
        let pe = a.mul_add(b, -p);
        let t = s + p;
        let z = t - s;
        let se = (s - (t - z)) + (p - z);
        s = t;
        c += pe + se;
    }
    s + c
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::frames::Pose;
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
