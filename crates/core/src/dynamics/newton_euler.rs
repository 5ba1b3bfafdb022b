//! Newton–Euler from the ground up on the model's tree.
//!
//! Every segment but the root has a proximal joint. For segment `s` with proximal joint `j` at
//! `r_j`, distal joints `k` at `r_k` (its children), mass `m`, centre of mass `c` with
//! acceleration `a`, angular velocity `ω` and acceleration `α`, inertia tensor `I = A I_local Aᵀ`
//! about `c`, an external wrench `(F_e, M_e)` (moment about the lab origin) and gravity `g`:
//!
//! ```text
//! F_j = m (a − g) + Σ_k F_k − F_e
//! M_j = I α + ω × I ω − (r_j − c) × F_j + Σ_k [M_k + (r_k − c) × F_k] − (M_e − c × F_e)
//! ```
//!
//! `(F_j, M_j)` is the joint reaction force and the net joint moment (about the joint centre)
//! that the proximal segment exerts on the distal one: the internal, net muscle moment acting on
//! the distal segment (docs/method.md). The distal segments are solved first (model order reversed:
//! foot → shank → thigh), each joint's load entering its parent's equation with the opposite
//! sign. All vectors are in the lab frame: N, N·m, m.
//!
//! A frame in which a segment has no state (no pose, or no derivative), or its external load is
//! unknown (a contact excluded from the plates), has no load at its proximal joint, nor at any
//! joint above it. Frames are independent, so cost is linear in frames and segments; the loop
//! allocates nothing per frame.

use nalgebra::{Matrix3, Vector3};

use super::motion::BodyState;

/// A force and its moment about the lab origin (N, N·m, lab).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Force (N).
    pub force: Vector3<f64>,
    /// Moment about the lab origin (N·m).
    pub moment: Vector3<f64>,
}

impl Wrench {
    /// No load.
    pub fn zero() -> Wrench {
        Wrench::default()
    }

    /// Force `f` applied at `p` with a free torque `t` (N, m, N·m; lab).
    pub fn at_point(f: Vector3<f64>, p: Vector3<f64>, t: Vector3<f64>) -> Wrench {
        Wrench {
            force: f,
            moment: p.cross(&f) + t,
        }
    }
}

impl std::ops::AddAssign for Wrench {
    fn add_assign(&mut self, o: Wrench) {
        self.force += o.force;
        self.moment += o.moment;
    }
}

/// The load across a joint: force and moment (about the joint centre) exerted on the distal
/// segment by the proximal one (N, N·m, lab).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLoad {
    /// Joint reaction force (N).
    pub force: Vector3<f64>,
    /// Net joint moment about the joint centre (N·m).
    pub moment: Vector3<f64>,
}

/// One segment for Newton–Euler.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The joint to its parent (`None` for the root, which is not solved).
    pub proximal_joint: Option<usize>,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Inertia tensor about the centre of mass in the segment's frame (kg·m²).
    pub inertia_local: Matrix3<f64>,
}

/// The tree and the data Newton–Euler runs on, per frame. Slices are per segment (in the
/// model's order: parents before children) or per joint.
pub struct Inputs<'a> {
    /// The segments.
    pub bodies: &'a [Body],
    /// Per joint, its parent segment.
    pub joint_parent: &'a [usize],
    /// Per segment, its states per frame.
    pub states: &'a [Vec<Option<BodyState>>],
    /// Per joint, its centre per frame (m, lab).
    pub centres: &'a [Vec<Option<Vector3<f64>>>],
    /// Per segment, its external wrench per frame (`None`: unknown).
    pub external: &'a [Vec<Option<Wrench>>],
    /// Gravity (m/s², lab).
    pub gravity: Vector3<f64>,
}

/// Joint loads per joint per frame (see the module documentation). `n_frames` frames.
pub fn joint_loads(inp: &Inputs, n_frames: usize) -> Vec<Vec<Option<JointLoad>>> {
    let n_joints = inp.joint_parent.len();
    let n_seg = inp.bodies.len();
    let mut out: Vec<Vec<Option<JointLoad>>> = (0..n_joints)
        .map(|_| Vec::with_capacity(n_frames))
        .collect();
    let mut work = Workspace::new(n_seg, n_joints);
    let mut states = vec![None; n_seg];
    let mut centres = vec![None; n_joints];
    let mut external = vec![None; n_seg];
    for t in 0..n_frames {
        for s in 0..n_seg {
            states[s] = inp.states[s][t];
            external[s] = inp.external[s][t];
        }
        for (c, all) in centres.iter_mut().zip(inp.centres) {
            *c = all[t];
        }
        frame_loads(
            inp.bodies,
            inp.joint_parent,
            &states,
            &centres,
            &external,
            &inp.gravity,
            &mut work,
        );
        for (o, l) in out.iter_mut().zip(&work.loads) {
            o.push(*l);
        }
    }
    out
}

/// Work space of [`frame_loads`], reused from frame to frame.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// The joint loads of the last frame solved, per joint.
    pub loads: Vec<Option<JointLoad>>,
    child_sum: Vec<Wrench>,
    child_missing: Vec<bool>,
}

impl Workspace {
    /// For `n_seg` segments and `n_joints` joints.
    pub fn new(n_seg: usize, n_joints: usize) -> Workspace {
        Workspace {
            loads: vec![None; n_joints],
            child_sum: vec![Wrench::zero(); n_seg],
            child_missing: vec![false; n_seg],
        }
    }
}

/// The joint loads of one frame into `work.loads`: per segment its state and external
/// wrench (`None`: unknown), per joint its centre (m, lab).
#[inline]
pub fn frame_loads(
    bodies: &[Body],
    joint_parent: &[usize],
    states: &[Option<BodyState>],
    centres: &[Option<Vector3<f64>>],
    external: &[Option<Wrench>],
    gravity: &Vector3<f64>,
    work: &mut Workspace,
) {
    // Per segment, the sum over its children of (F_k, M_k + r_k × F_k), i.e. the children's
    // loads as a wrench about the origin, and whether any is missing.
    work.child_sum.iter_mut().for_each(|w| *w = Wrench::zero());
    work.child_missing.iter_mut().for_each(|m| *m = false);
    for s in (0..bodies.len()).rev() {
        let b = &bodies[s];
        let Some(j) = b.proximal_joint else { continue };
        let load = if work.child_missing[s] {
            None
        } else {
            match (
                states[s].as_ref(),
                centres[j].as_ref(),
                external[s].as_ref(),
            ) {
                (Some(st), Some(rj), Some(ext)) => {
                    Some(solve(b, st, rj, &work.child_sum[s], ext, gravity))
                }
                _ => None,
            }
        };
        work.loads[j] = load;
        let p = joint_parent[j];
        match (load, centres[j]) {
            (Some(l), Some(rj)) => {
                work.child_sum[p].force += l.force;
                work.child_sum[p].moment += l.moment + rj.cross(&l.force);
            }
            _ => work.child_missing[p] = true,
        }
    }
}

/// One segment's proximal joint load. `children` holds Σ_k F_k and Σ_k (M_k + r_k × F_k).
#[inline]
fn solve(
    b: &Body,
    st: &BodyState,
    rj: &Vector3<f64>,
    children: &Wrench,
    ext: &Wrench,
    g: &Vector3<f64>,
) -> JointLoad {
    let a = &st.rotation;
    let wl = a.tr_mul(&st.omega);
    let al = a.tr_mul(&st.alpha);
    let i = &b.inertia_local;
    let h = a * (i * al + wl.cross(&(i * wl)));
    let c = st.com;
    let f = (st.com_acc - g) * b.mass_kg + children.force - ext.force;
    // Σ_k [M_k + (r_k − c) × F_k] = Σ_k (M_k + r_k × F_k) − c × Σ_k F_k
    let kids = children.moment - c.cross(&children.force);
    let m = h - (rj - c).cross(&f) + kids - (ext.moment - c.cross(&ext.force));
    JointLoad {
        force: f,
        moment: m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A uniform rod hanging still from a pivot: the pivot force holds its weight and the
    /// moment is that of its weight about the pivot.
    #[test]
    fn a_still_horizontal_rod_needs_its_weight_times_half_its_length() {
        let m = 2.0;
        let l = 0.8;
        let bodies = [
            Body {
                proximal_joint: None,
                mass_kg: 0.0,
                inertia_local: Matrix3::zeros(),
            },
            Body {
                proximal_joint: Some(0),
                mass_kg: m,
                inertia_local: Matrix3::from_diagonal(&Vector3::new(0.0, 1.0, 1.0))
                    * (m * l * l / 12.0),
            },
        ];
        let st = BodyState {
            rotation: Matrix3::identity(),
            com: Vector3::new(l / 2.0, 0.0, 1.0),
            com_acc: Vector3::zeros(),
            omega: Vector3::zeros(),
            alpha: Vector3::zeros(),
        };
        let g = Vector3::new(0.0, 0.0, -9.81);
        let states = vec![vec![None], vec![Some(st)]];
        let centres = vec![vec![Some(Vector3::new(0.0, 0.0, 1.0))]];
        let external = vec![vec![Some(Wrench::zero())], vec![Some(Wrench::zero())]];
        let loads = joint_loads(
            &Inputs {
                bodies: &bodies,
                joint_parent: &[0],
                states: &states,
                centres: &centres,
                external: &external,
                gravity: g,
            },
            1,
        );
        let l0 = loads[0][0].unwrap();
        assert!((l0.force - Vector3::new(0.0, 0.0, m * 9.81)).norm() < 1e-12);
        // The weight at x = l/2 pulls the rod's free end down: a moment −m g l/2 about +y…
        // (r × F = (l/2, 0, 0) × (0, 0, −m g) = (0, m g l/2, 0)); the joint holds it with the
        // opposite moment.
        assert!((l0.moment - Vector3::new(0.0, -m * 9.81 * l / 2.0, 0.0)).norm() < 1e-12);
    }
}
