//! Levenberg–Marquardt on the chain, frame by frame.
//!
//! The cost of a frame is `Σ_i w_i |O_l(i) + A_l(i) v_i − m_i|²` over the markers present
//! (`v_i` the marker's position in its link, `m_i` the measured one, global, m). The unknowns
//! are the root's pose and each joint's relative posture; an iteration linearises the marker
//! positions in increments that are rotation vectors restricted to each joint's axes (a
//! spherical joint: any rotation vector in the child's frame; a hinge: a multiple of its axis;
//! a universal joint: one multiple of each axis) plus the root's translation. The Jacobian is
//! analytic: an increment δ about a global axis `w` through the joint's centre `c` moves every
//! marker below the joint by `δ w × (x − c)`; a root translation moves all of them by `δ`.
//! The damped normal equations `(JᵀWJ + λ (diag(JᵀWJ) + μ)) δ = −JᵀW r` are solved by
//! Cholesky; a step is kept when it lowers the cost (then λ shrinks), otherwise λ grows. A
//! frame has converged when the largest increment is below [`SolverOptions::step_tolerance`]
//! (rad or m).
//!
//! Frames are solved in order, each starting from the previous frame's solution when that one
//! converged (warm start), otherwise from the cold start the caller supplies (the per-segment
//! chain of Steps 1–2), otherwise from the whole chain in its reference posture fitted rigidly
//! to the markers present. A warm start that does not converge is retried cold.
//!
//! After a frame is solved, whether each link's pose is fixed by the markers present is read
//! from the information matrix `JᵀWJ` (see [`SolverOptions::min_lever_arm_m`]): a link that
//! some combination of increments can move without moving a present marker, or whose rotation
//! is only weakly determined, has no pose in that frame ([`MissingReason::NotFixed`]), never
//! an extrapolated one. That depends on which markers are present, not on the posture, so it is
//! computed once per pattern of present markers.

use std::collections::HashMap;

use nalgebra::{DMatrix, Matrix3, Vector3};

use super::chain::{Chain, ChainState, Dof, JointType};
use super::so3;
use crate::estimate::frames::{kabsch, MissingReason, Pose};

/// Options of [`solve_frames`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Most Levenberg–Marquardt steps (tried steps, kept or not) in a frame. Default 50.
    pub max_iterations: u32,
    /// A frame has converged when its largest increment is below this (rad for rotations, m
    /// for the root's translation); that last increment is applied. Default 1e-5 (a marker half
    /// a metre from the joint moves by 5 µm): Gauss–Newton leaves after a step of size `ε` an
    /// error of about `ε²` (exact markers: quadratic convergence, so rigid data are solved to
    /// rounding) plus `ε` times its linear rate, the ratio of the marker residuals to the
    /// markers' lever arms (about 0.01–0.02 with millimetres of noise on levers of decimetres),
    /// so the solution is within about 2e-7 rad and 2e-7 m of the optimum, far below what marker
    /// noise moves it by.
    pub step_tolerance: f64,
    /// A link counts as fixed by the markers present when its rotation's standard deviation,
    /// per unit of marker noise (rad per m), is at most `1 / min_lever_arm_m`: markers spread
    /// this far from the axes they must fix. Default 0.02 m (2.9° per mm of noise).
    pub min_lever_arm_m: f64,
    /// ... and its origin's standard deviation per unit of marker noise at most this.
    /// Default 10 (10 mm per mm).
    pub max_origin_sd_ratio: f64,
    /// Start each frame from the previous frame's solution when it converged. Default true;
    /// false starts every frame cold.
    pub warm_start: bool,
}

impl Default for SolverOptions {
    fn default() -> Self {
        SolverOptions {
            max_iterations: 50,
            step_tolerance: 1e-5,
            min_lever_arm_m: 0.02,
            max_origin_sd_ratio: 10.0,
            warm_start: true,
        }
    }
}

/// Where a frame's iterations started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Start {
    /// The previous frame's solution.
    Warm,
    /// The caller's cold start (the per-segment chain).
    Cold,
    /// The chain in its reference posture, fitted rigidly to the markers present.
    Rigid,
}

/// How a frame's solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FrameStatus {
    /// The increments fell below the tolerance.
    Converged,
    /// [`SolverOptions::max_iterations`] steps did not converge.
    MaxIterations,
    /// No step lowered the cost any more (λ grew without bound) before the increments were
    /// small: the cost is flat or not smooth there.
    Stalled,
    /// Fewer than three markers are present in the frame: nothing can be solved.
    TooFewMarkers,
}

impl FrameStatus {
    /// Whether the frame has a solution.
    pub fn converged(self) -> bool {
        self == FrameStatus::Converged
    }

    /// A sentence for messages.
    pub fn describe(self, opts: &SolverOptions) -> String {
        match self {
            FrameStatus::Converged => "converged".into(),
            FrameStatus::MaxIterations => format!(
                "did not converge in {} iterations (raise the iteration limit or check the markers of this frame)",
                opts.max_iterations
            ),
            FrameStatus::Stalled => "stalled: no step lowered the cost".into(),
            FrameStatus::TooFewMarkers => "fewer than 3 markers present".into(),
        }
    }
}

/// What happened in one frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FrameReport {
    /// How the solve ended.
    pub status: FrameStatus,
    /// Levenberg–Marquardt steps tried (in all attempts).
    pub iterations: u32,
    /// Where the kept attempt started.
    pub start: Start,
    /// Whether a warm start failed and the frame was solved again cold.
    pub retried: bool,
    /// Markers present and used.
    pub markers_used: u32,
    /// Root mean square of the distances (m) between the present markers and their model
    /// positions, unweighted; `None` without a solution.
    pub rms_m: Option<f64>,
}

/// The marker observations of a trial, in the chain's marker order: `raw[t * stride +
/// columns[i]]` is chain marker `i` in frame `t` (global, m; NaN in x when missing), as the
/// raw array of a [`linkfit_data::trial::Markers`].
#[derive(Debug, Clone, Copy)]
pub struct Observations<'a> {
    /// Frames × columns, row-major.
    pub raw: &'a [[f64; 3]],
    /// Columns per frame.
    pub stride: usize,
    /// Per chain marker, its column.
    pub columns: &'a [usize],
}

impl Observations<'_> {
    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.raw.len().checked_div(self.stride).unwrap_or(0)
    }

    #[inline]
    fn get(&self, t: usize, i: usize) -> Option<Vector3<f64>> {
        let p = self.raw[t * self.stride + self.columns[i]];
        (!p[0].is_nan() && !p[1].is_nan() && !p[2].is_nan()).then(|| Vector3::new(p[0], p[1], p[2]))
    }
}

/// A cold start: the link pose (global, m) of link `l` in frame `t`, if known (the
/// per-segment chain's; only the root's origin and the postures are used).
pub type ColdStart<'a> = dyn Fn(usize, usize) -> Option<Pose> + Sync + 'a;

/// The solution over a trial.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSolution {
    /// Per link, per frame, its pose (global, m) or why it has none.
    pub links: Vec<Vec<Result<Pose, MissingReason>>>,
    /// Per frame, what happened.
    pub frames: Vec<FrameReport>,
    /// `residuals[t * n_markers + i]`: distance (m) between chain marker `i` and its model
    /// position in frame `t`; NaN where the marker is missing or the frame has no solution
    /// (read it with [`ChainSolution::residual`]).
    residuals: Vec<f64>,
    n_markers: usize,
}

impl ChainSolution {
    /// The distance (m) between chain marker `i` and its model position in frame `t`: `None`
    /// where the marker is missing or the frame has no solution.
    pub fn residual(&self, t: usize, i: usize) -> Option<f64> {
        let v = *self.residuals.get(t * self.n_markers + i)?;
        (!v.is_nan()).then_some(v)
    }

    /// Number of chain markers.
    pub fn n_markers(&self) -> usize {
        self.n_markers
    }
}

/// Scratch space of one trial's solve: no allocation per frame.
struct Workspace {
    n: usize,
    h: Vec<f64>,
    g: Vec<f64>,
    a: Vec<f64>,
    delta: Vec<f64>,
    poses: Vec<Pose>,
    axes: Vec<Vector3<f64>>,
    pivots: Vec<Vector3<f64>>,
    cols: Vec<Vector3<f64>>,
    obs: Vec<Vector3<f64>>,
    present: Vec<usize>,
    trial: ChainState,
}

impl Workspace {
    fn new(chain: &Chain) -> Workspace {
        let n = chain.n_dof();
        let nl = chain.links().len();
        let nm = chain.markers().len();
        Workspace {
            n,
            h: vec![0.0; n * n],
            g: vec![0.0; n],
            a: vec![0.0; n * n],
            delta: vec![0.0; n],
            poses: vec![identity_pose(); nl],
            axes: vec![Vector3::zeros(); n],
            pivots: vec![Vector3::zeros(); n],
            cols: vec![Vector3::zeros(); n],
            obs: vec![Vector3::zeros(); nm],
            present: Vec::with_capacity(nm),
            trial: ChainState {
                root: identity_pose(),
                joints: vec![Matrix3::identity(); nl],
            },
        }
    }
}

fn identity_pose() -> Pose {
    Pose {
        origin: Vector3::zeros(),
        rotation: Matrix3::identity(),
    }
}

/// The weighted sum of squared distances (m²) of the present markers in `state`; the link
/// poses are left in `poses`.
fn cost(
    chain: &Chain,
    state: &ChainState,
    obs: &[Vector3<f64>],
    present: &[usize],
    poses: &mut [Pose],
) -> f64 {
    chain.link_poses(state, poses);
    let mut c = 0.0;
    for &i in present {
        let m = &chain.markers()[i];
        let x = poses[m.link].transform(&m.local);
        c += m.weight * (x - obs[i]).norm_squared();
    }
    c
}

/// Global axis and pivot of every DOF at the link poses `poses` of `state`.
fn dof_axes(
    chain: &Chain,
    state: &ChainState,
    poses: &[Pose],
    axes: &mut [Vector3<f64>],
    pivots: &mut [Vector3<f64>],
) {
    for (k, d) in chain.dofs.iter().enumerate() {
        let (w, c) = match *d {
            Dof::RootTranslation(j) => (Vector3::ith(j, 1.0), Vector3::zeros()),
            Dof::RootRotation(j) => (
                state.root.rotation.column(j).into_owned(),
                state.root.origin,
            ),
            Dof::ChildAxis(l, j) => (
                poses[l].rotation.column(j).into_owned(),
                centre(chain, poses, l),
            ),
            Dof::ParentFixed(l) => {
                let p = chain.links()[l].parent.unwrap_or(0);
                let a = match chain.links()[l].joint {
                    JointType::Hinge { axis_parent, .. }
                    | JointType::Universal { axis_parent, .. } => axis_parent,
                    JointType::Spherical => Vector3::x(),
                };
                (poses[p].rotation * a, centre(chain, poses, l))
            }
            Dof::ChildFixed(l) => {
                let a = match chain.links()[l].joint {
                    JointType::Universal { axis_child, .. }
                    | JointType::Hinge { axis_child, .. } => axis_child,
                    JointType::Spherical => Vector3::x(),
                };
                (poses[l].rotation * a, centre(chain, poses, l))
            }
        };
        axes[k] = w;
        pivots[k] = c;
    }
}

#[inline]
fn centre(chain: &Chain, poses: &[Pose], l: usize) -> Vector3<f64> {
    poses[l].transform(&chain.links()[l].r_child)
}

/// The Jacobian column of DOF `k` for a marker at `x` (global, m).
#[inline]
fn column(d: Dof, w: &Vector3<f64>, c: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    match d {
        Dof::RootTranslation(_) => *w,
        _ => w.cross(&(x - c)),
    }
}

/// `JᵀWJ` (upper triangle and mirrored) and `JᵀW r` at `state`, whose link poses are in
/// `ws.poses`.
fn normal_equations(chain: &Chain, state: &ChainState, ws: &mut Workspace) {
    let n = ws.n;
    dof_axes(chain, state, &ws.poses, &mut ws.axes, &mut ws.pivots);
    ws.h.iter_mut().for_each(|v| *v = 0.0);
    ws.g.iter_mut().for_each(|v| *v = 0.0);
    for &i in &ws.present {
        let m = &chain.markers()[i];
        let x = ws.poses[m.link].transform(&m.local);
        let r = x - ws.obs[i];
        let w = m.weight;
        // Every link moves with the root's translations, DOFs 0–2, whose columns are the unit
        // vectors: their rows of JᵀWJ are w·I and w times the other columns, done apart.
        let moving = &chain.moving_dofs[m.link];
        for k in 0..3 {
            ws.g[k] += w * r[k];
            ws.h[k * n + k] += w;
        }
        for (a, &k) in moving.iter().enumerate().skip(3) {
            ws.cols[a] = column(chain.dofs[k], &ws.axes[k], &ws.pivots[k], &x);
        }
        for (a, &ka) in moving.iter().enumerate().skip(3) {
            let ca = ws.cols[a] * w;
            ws.g[ka] += ca.dot(&r);
            let row = &mut ws.h[ka * n..ka * n + n];
            row[0] += ca.x;
            row[1] += ca.y;
            row[2] += ca.z;
            for (b, &kb) in moving[..=a].iter().enumerate().skip(3) {
                row[kb] += ca.dot(&ws.cols[b]);
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            ws.h[j * n + i] = ws.h[i * n + j];
        }
    }
}

/// Solves `(H + λ (diag H + μ)) δ = −g` by Cholesky into `ws.delta`; false when the damped
/// matrix is not positive definite.
fn damped_step(ws: &mut Workspace, lambda: f64, mu: f64) -> bool {
    let n = ws.n;
    ws.a.copy_from_slice(&ws.h);
    for i in 0..n {
        ws.a[i * n + i] += lambda * (ws.h[i * n + i] + mu);
    }
    // In-place Cholesky, lower triangle: a = L Lᵀ.
    for j in 0..n {
        let mut d = ws.a[j * n + j];
        for k in 0..j {
            d -= ws.a[j * n + k] * ws.a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        ws.a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = ws.a[i * n + j];
            for k in 0..j {
                s -= ws.a[i * n + k] * ws.a[j * n + k];
            }
            ws.a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = -ws.g[i];
        for k in 0..i {
            s -= ws.a[i * n + k] * ws.delta[k];
        }
        ws.delta[i] = s / ws.a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = ws.delta[i];
        for k in i + 1..n {
            s -= ws.a[k * n + i] * ws.delta[k];
        }
        ws.delta[i] = s / ws.a[i * n + i];
    }
    ws.delta.iter().all(|v| v.is_finite())
}

/// `out = state ⊕ delta`: the root translated and turned, each joint turned about its axes.
fn apply(chain: &Chain, state: &ChainState, delta: &[f64], out: &mut ChainState) {
    let root = &state.root;
    out.root.origin = root.origin + Vector3::new(delta[0], delta[1], delta[2]);
    out.root.rotation = root.rotation * so3::exp(&Vector3::new(delta[3], delta[4], delta[5]));
    for (l, link) in chain.links().iter().enumerate().skip(1) {
        let r = chain.own_dofs[l].clone();
        let q = &state.joints[l];
        out.joints[l] = match link.joint {
            JointType::Spherical => {
                q * so3::exp(&Vector3::new(
                    delta[r.start],
                    delta[r.start + 1],
                    delta[r.start + 2],
                ))
            }
            JointType::Hinge { axis_parent, .. } => {
                so3::axis_angle(&axis_parent, delta[r.start]) * q
            }
            JointType::Universal {
                axis_parent,
                axis_child,
            } => {
                so3::axis_angle(&axis_parent, delta[r.start])
                    * q
                    * so3::axis_angle(&axis_child, delta[r.start + 1])
            }
        };
    }
}

/// Levenberg–Marquardt from `state` (updated in place). Returns the status and steps tried.
fn iterate(
    chain: &Chain,
    state: &mut ChainState,
    ws: &mut Workspace,
    opts: &SolverOptions,
) -> (FrameStatus, u32) {
    let mut poses = std::mem::take(&mut ws.poses);
    let mut c = cost(chain, state, &ws.obs, &ws.present, &mut poses);
    ws.poses = poses;
    let mut lambda = 1e-6;
    let mut iterations = 0u32;
    let mut fresh = false; // whether ws.h is for `state`
    while iterations < opts.max_iterations {
        if !fresh {
            normal_equations(chain, state, ws);
            fresh = true;
        }
        let n = ws.n;
        let trace: f64 = (0..n).map(|i| ws.h[i * n + i]).sum();
        let mu = 1e-9 * trace / n as f64 + 1e-300;
        iterations += 1;
        if !damped_step(ws, lambda, mu) {
            lambda *= 10.0;
            if lambda > 1e10 {
                return (FrameStatus::Stalled, iterations);
            }
            continue;
        }
        let step = ws.delta.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut trial = std::mem::replace(
            &mut ws.trial,
            ChainState {
                root: identity_pose(),
                joints: Vec::new(),
            },
        );
        apply(chain, state, &ws.delta, &mut trial);
        if step < opts.step_tolerance {
            std::mem::swap(state, &mut trial);
            ws.trial = trial;
            return (FrameStatus::Converged, iterations);
        }
        let mut poses = std::mem::take(&mut ws.poses);
        let ct = cost(chain, &trial, &ws.obs, &ws.present, &mut poses);
        if ct <= c {
            std::mem::swap(state, &mut trial);
            ws.poses = poses;
            c = ct;
            lambda = (lambda * 0.1).max(1e-12);
            fresh = false;
        } else {
            // `ws.poses` now holds the rejected trial's poses; the normal equations of `state`
            // are still valid and are rebuilt only after a kept step, from that step's poses.
            ws.poses = poses;
            lambda *= 10.0;
            if lambda > 1e10 {
                ws.trial = trial;
                return (FrameStatus::Stalled, iterations);
            }
        }
        ws.trial = trial;
    }
    (FrameStatus::MaxIterations, iterations)
}

/// Whether each link is fixed by the present markers, from `JᵀWJ` at `state`.
fn fixed_links(
    chain: &Chain,
    state: &ChainState,
    ws: &mut Workspace,
    mean_weight: f64,
    opts: &SolverOptions,
) -> Vec<bool> {
    let n = ws.n;
    chain.link_poses(state, &mut ws.poses);
    normal_equations(chain, state, ws);
    let h = DMatrix::from_row_slice(n, n, &ws.h);
    let eig = h.symmetric_eigen();
    let lmax = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(*v));
    let null_tol = 1e-12 * lmax;
    let nl = chain.links().len();
    let mut out = vec![true; nl];
    if lmax.is_nan() || lmax <= 0.0 {
        return vec![false; nl];
    }
    for (l, fixed) in out.iter_mut().enumerate() {
        let o = ws.poses[l].origin;
        // Ω: rotation of the link per unit DOF, V: motion of its origin.
        let mut rot_var = 0.0;
        let mut org_var = 0.0;
        for (i, lam) in eig.eigenvalues.iter().enumerate() {
            let v = eig.eigenvectors.column(i);
            let mut om = Vector3::zeros();
            let mut vo = Vector3::zeros();
            for &k in &chain.moving_dofs[l] {
                let c = column(chain.dofs[k], &ws.axes[k], &ws.pivots[k], &o);
                vo += c * v[k];
                if !matches!(chain.dofs[k], Dof::RootTranslation(_)) {
                    om += ws.axes[k] * v[k];
                }
            }
            if *lam <= null_tol {
                if om.norm() > 1e-6 || vo.norm() > 1e-6 {
                    *fixed = false;
                }
            } else {
                rot_var += om.norm_squared() / lam;
                org_var += vo.norm_squared() / lam;
            }
        }
        let rot_sd = (rot_var * mean_weight).sqrt();
        let org_sd = (org_var * mean_weight).sqrt();
        if rot_sd * opts.min_lever_arm_m > 1.0 || org_sd > opts.max_origin_sd_ratio {
            *fixed = false;
        }
    }
    out
}

/// The state of the chain in `reference` posture fitted rigidly to the present markers, or
/// `None` when fewer than three present markers are not in a line.
fn rigid_start(chain: &Chain, reference: &ChainState, ws: &mut Workspace) -> Option<ChainState> {
    let mut s = reference.clone();
    s.root = identity_pose();
    chain.link_poses(&s, &mut ws.poses);
    let q: Vec<Vector3<f64>> = chain
        .markers()
        .iter()
        .map(|m| ws.poses[m.link].transform(&m.local))
        .collect();
    let t = kabsch(&q, &ws.obs, &ws.present).ok()?;
    s.root = t;
    Some(s)
}

/// Solves every frame of `obs` (see the module documentation). `reference` is the chain's
/// reference posture (its root pose is not used): the fallback for links that the cold start
/// does not give and for the rigid start.
pub fn solve_frames(
    chain: &Chain,
    obs: &Observations<'_>,
    cold: Option<&ColdStart<'_>>,
    reference: &ChainState,
    opts: &SolverOptions,
) -> ChainSolution {
    let nf = obs.n_frames();
    let nl = chain.links().len();
    let nm = chain.markers().len();
    let mut ws = Workspace::new(chain);
    let mean_weight = if nm == 0 {
        1.0
    } else {
        chain.markers().iter().map(|m| m.weight).sum::<f64>() / nm as f64
    };
    let mut links: Vec<Vec<Result<Pose, MissingReason>>> =
        (0..nl).map(|_| Vec::with_capacity(nf)).collect();
    let mut frames = Vec::with_capacity(nf);
    let mut residuals = vec![f64::NAN; nf * nm];
    let words = nm.div_ceil(64).max(1);
    let mut mask = vec![0u64; words];
    let mut last_mask: Vec<u64> = Vec::new();
    let mut last_fixed: Vec<bool> = Vec::new();
    let mut cache: HashMap<Vec<u64>, Vec<bool>> = HashMap::new();
    let mut prev: Option<ChainState> = None;
    let mut cold_poses: Vec<Option<Pose>> = vec![None; nl];
    for t in 0..nf {
        ws.present.clear();
        mask.iter_mut().for_each(|w| *w = 0);
        for i in 0..nm {
            if let Some(p) = obs.get(t, i) {
                ws.obs[i] = p;
                ws.present.push(i);
                mask[i / 64] |= 1 << (i % 64);
            }
        }
        let markers_used = ws.present.len() as u32;
        if ws.present.len() < 3 {
            for l in links.iter_mut() {
                l.push(Err(MissingReason::NotFixed));
            }
            frames.push(FrameReport {
                status: FrameStatus::TooFewMarkers,
                iterations: 0,
                start: Start::Rigid,
                retried: false,
                markers_used,
                rms_m: None,
            });
            prev = None;
            continue;
        }
        let cold_state = |ws: &mut Workspace,
                          prev: &Option<ChainState>,
                          cold_poses: &mut Vec<Option<Pose>>|
         -> Option<(ChainState, Start)> {
            let fallback = prev.as_ref().unwrap_or(reference);
            if let Some(f) = cold {
                for (l, p) in cold_poses.iter_mut().enumerate() {
                    *p = f(t, l);
                }
                if cold_poses[0].is_some() {
                    return Some((chain.state_from_poses(cold_poses, fallback), Start::Cold));
                }
            }
            rigid_start(chain, fallback, ws).map(|s| (s, Start::Rigid))
        };
        let first = match (prev.take(), opts.warm_start) {
            // The previous frame's state is moved, not copied: no allocation per frame.
            (Some(p), true) => Some((p, Start::Warm)),
            (p, _) => {
                prev = p;
                cold_state(&mut ws, &prev, &mut cold_poses)
            }
        };
        let Some((mut state, mut start)) = first else {
            for l in links.iter_mut() {
                l.push(Err(MissingReason::NotFixed));
            }
            frames.push(FrameReport {
                status: FrameStatus::TooFewMarkers,
                iterations: 0,
                start: Start::Rigid,
                retried: false,
                markers_used,
                rms_m: None,
            });
            prev = None;
            continue;
        };
        let (mut status, mut iterations) = iterate(chain, &mut state, &mut ws, opts);
        let mut retried = false;
        if !status.converged() && start == Start::Warm {
            if let Some((mut s2, st2)) = cold_state(&mut ws, &None, &mut cold_poses) {
                retried = true;
                let (status2, it2) = iterate(chain, &mut s2, &mut ws, opts);
                iterations += it2;
                if status2.converged() {
                    state = s2;
                    status = status2;
                    start = st2;
                }
            }
        }
        if !status.converged() {
            for l in links.iter_mut() {
                l.push(Err(MissingReason::NotConverged));
            }
            frames.push(FrameReport {
                status,
                iterations,
                start,
                retried,
                markers_used,
                rms_m: None,
            });
            prev = None;
            continue;
        }
        if mask != last_mask {
            let fixed = match cache.get(&mask) {
                Some(f) => f.clone(),
                None => {
                    let f = fixed_links(chain, &state, &mut ws, mean_weight, opts);
                    cache.insert(mask.clone(), f.clone());
                    f
                }
            };
            last_mask.clone_from(&mask);
            last_fixed = fixed;
        }
        chain.link_poses(&state, &mut ws.poses);
        for (l, out) in links.iter_mut().enumerate() {
            out.push(if last_fixed[l] {
                Ok(ws.poses[l])
            } else {
                Err(MissingReason::NotFixed)
            });
        }
        let mut ss = 0.0;
        for &i in &ws.present {
            let m = &chain.markers()[i];
            let d = (ws.poses[m.link].transform(&m.local) - ws.obs[i]).norm();
            if last_fixed[m.link] {
                residuals[t * nm + i] = d;
            }
            ss += d * d;
        }
        frames.push(FrameReport {
            status,
            iterations,
            start,
            retried,
            markers_used,
            rms_m: Some((ss / ws.present.len() as f64).sqrt()),
        });
        prev = Some(state);
    }
    ChainSolution {
        links,
        frames,
        residuals,
        n_markers: nm,
    }
}

/// Whether each link would be fixed with every chain marker present, the chain in `state`:
/// a link that is not can never be solved (see [`SolverOptions::min_lever_arm_m`]).
pub fn fixed_links_at(chain: &Chain, state: &ChainState, opts: &SolverOptions) -> Vec<bool> {
    let nm = chain.markers().len();
    let nl = chain.links().len();
    if nm == 0 {
        return vec![false; nl];
    }
    let mut ws = Workspace::new(chain);
    chain.link_poses(state, &mut ws.poses);
    for (i, m) in chain.markers().iter().enumerate() {
        ws.obs[i] = ws.poses[m.link].transform(&m.local);
        ws.present.push(i);
    }
    let mean_weight = chain.markers().iter().map(|m| m.weight).sum::<f64>() / nm as f64;
    fixed_links(chain, state, &mut ws, mean_weight, opts)
}
