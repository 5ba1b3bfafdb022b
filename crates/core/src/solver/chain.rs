//! The chain the global solver fits: links in a tree, the joint between each link and its
//! parent (with its joint vectors and type), and the markers fixed in the links.
//!
//! Everything is constant over a trial and expressed in the links' own frames (metres): the
//! joint vectors `r_un` (the joint's centre in the parent's link frame) and `r_ln` (in the
//! child's), hinge and universal axes (unit vectors), and every marker's position in its link
//! (for a trial fitted by Steps 1–2, the v-marker positions of Eq. 8). Where they come from is
//! the caller's business: [`super::global`] takes them from a per-segment fit, a subject file
//! can give them too.

use nalgebra::{Matrix3, Vector3};

use super::so3;
use crate::estimate::frames::Pose;

/// How a link may rotate relative to its parent. The joint's centre (`r_un`, `r_ln`) is a
/// point fixed in both links in every case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointType {
    /// Three rotational degrees of freedom (a ball joint).
    Spherical,
    /// One: rotation about an axis fixed in both links, `axis_parent` in the parent's link
    /// frame, `axis_child` in the child's (unit vectors; the relative posture `Q` always has
    /// `Q axis_child = axis_parent`).
    Hinge {
        /// The axis in the parent's link frame (unit).
        axis_parent: Vector3<f64>,
        /// The same axis in the child's link frame (unit).
        axis_child: Vector3<f64>,
    },
    /// Two: rotation about an axis fixed in the parent (`axis_parent`), then about one fixed in
    /// the child (`axis_child`), as in a Hooke (Cardan) joint; the angle between the two axes
    /// stays what the starting posture has (`axis_parent · Q axis_child` is constant).
    Universal {
        /// The first axis, fixed in the parent's link frame (unit).
        axis_parent: Vector3<f64>,
        /// The second axis, fixed in the child's link frame (unit).
        axis_child: Vector3<f64>,
    },
}

impl JointType {
    /// Degrees of freedom: 3, 1 or 2.
    pub fn dof(&self) -> usize {
        match self {
            JointType::Spherical => 3,
            JointType::Hinge { .. } => 1,
            JointType::Universal { .. } => 2,
        }
    }

    /// `spherical`, `hinge` or `universal`.
    pub fn name(&self) -> &'static str {
        match self {
            JointType::Spherical => "spherical",
            JointType::Hinge { .. } => "hinge",
            JointType::Universal { .. } => "universal",
        }
    }

    /// The relative posture nearest to `q` that the joint allows (`q` itself for a spherical
    /// joint): for a hinge, `q` turned by the smallest rotation that takes `q axis_child` onto
    /// `axis_parent`; for a universal joint, by the smallest rotation that gives the axes the
    /// angle `cos_between` (`axis_parent · q axis_child` after projection).
    pub fn project(&self, q: &Matrix3<f64>, cos_between: f64) -> Matrix3<f64> {
        match self {
            JointType::Spherical => *q,
            JointType::Hinge {
                axis_parent,
                axis_child,
            } => so3::minimal_rotation(&(q * axis_child), axis_parent) * q,
            JointType::Universal {
                axis_parent,
                axis_child,
            } => {
                let b = q * axis_child;
                let c = cos_between.clamp(-1.0, 1.0);
                // The unit vector with a · b' = c nearest to b, in the plane of a and b.
                let perp = b - axis_parent * axis_parent.dot(&b);
                let perp = if perp.norm() < 1e-12 {
                    let p = if axis_parent.x.abs() < 0.9 {
                        Vector3::x()
                    } else {
                        Vector3::y()
                    };
                    (p - axis_parent * axis_parent.dot(&p)).normalize()
                } else {
                    perp.normalize()
                };
                let target = axis_parent * c + perp * (1.0 - c * c).max(0.0).sqrt();
                so3::minimal_rotation(&b, &target) * q
            }
        }
    }
}

/// One link of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainLink {
    /// Its name (the model's segment name), for messages.
    pub name: String,
    /// Index of its parent link (lower than its own), `None` for the root (link 0): the root
    /// has a free pose, six degrees of freedom.
    pub parent: Option<usize>,
    /// The joint to its parent (ignored for the root).
    pub joint: JointType,
    /// For a universal joint, `axis_parent · Q axis_child`, the cosine of the fixed angle
    /// between its axes (0 for perpendicular axes); unused otherwise.
    pub cos_between: f64,
    /// `r_un`: the joint's centre in the parent's link frame (m).
    pub r_parent: Vector3<f64>,
    /// `r_ln`: the joint's centre in this link's frame (m).
    pub r_child: Vector3<f64>,
}

/// A marker fixed in a link.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainMarker {
    /// Its name, for messages.
    pub name: String,
    /// Index of its link.
    pub link: usize,
    /// Its position in the link's frame (m).
    pub local: Vector3<f64>,
    /// Its weight in the least squares (> 0; 1 by default). Only ratios matter.
    pub weight: f64,
}

/// Why a chain cannot be solved: each names the link or marker and what to do.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChainError {
    /// The chain has no link.
    #[error("the chain has no link")]
    Empty,
    /// Link 0 must be the only root, and every parent must come before its child.
    #[error("link {link}: {msg}")]
    Structure {
        /// The link.
        link: String,
        /// What is wrong.
        msg: String,
    },
    /// A joint's type cannot be solved as given.
    #[error("joint of link {link} ({joint_type}): {msg}")]
    UnsolvableJoint {
        /// The child link.
        link: String,
        /// `spherical`, `hinge`, `universal`.
        joint_type: &'static str,
        /// What is wrong and what to do.
        msg: String,
    },
    /// A marker is not usable.
    #[error("marker {marker}: {msg}")]
    Marker {
        /// The marker.
        marker: String,
        /// What is wrong.
        msg: String,
    },
    /// A vector of the geometry is not finite.
    #[error("link {link}: {what} is not finite")]
    NotFinite {
        /// The link.
        link: String,
        /// Which vector.
        what: &'static str,
    },
}

/// One degree of freedom of the chain, in the order of the solver's unknowns: the root's three
/// translations and three rotations, then each link's joint rotations, links in order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Dof {
    /// Root translation along global axis k (m).
    RootTranslation(usize),
    /// Root rotation about its own axis k (rad): `R0 ← R0 exp(δ e_k)`.
    RootRotation(usize),
    /// Spherical joint of link `l`, about the child's axis k: `Q ← Q exp(δ e_k)`.
    ChildAxis(usize, usize),
    /// Rotation of link `l` about its joint's axis fixed in the parent: `Q ← exp(δ â) Q`.
    ParentFixed(usize),
    /// Rotation of link `l` about its joint's axis fixed in the child: `Q ← Q exp(δ â)`.
    ChildFixed(usize),
}

/// A checked chain: links, markers, and the solver's layout of unknowns.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    links: Vec<ChainLink>,
    markers: Vec<ChainMarker>,
    /// The unknowns, in order.
    pub(crate) dofs: Vec<Dof>,
    /// Per link, the range of its own DOFs in `dofs` (the root's six for link 0).
    pub(crate) own_dofs: Vec<std::ops::Range<usize>>,
    /// Per link, the indices of every DOF that moves it (its own and its ancestors'), ascending.
    pub(crate) moving_dofs: Vec<Vec<usize>>,
}

impl Chain {
    /// Checks and builds a chain. Axes are normalised; an axis of zero length, a parent after
    /// its child, a second root, a marker on no link, a weight that is not a positive number,
    /// or a universal joint whose axes are parallel are errors.
    pub fn new(mut links: Vec<ChainLink>, markers: Vec<ChainMarker>) -> Result<Chain, ChainError> {
        if links.is_empty() {
            return Err(ChainError::Empty);
        }
        for (i, l) in links.iter_mut().enumerate() {
            let structure = |msg: String| ChainError::Structure {
                link: l.name.clone(),
                msg,
            };
            match (i, l.parent) {
                (0, None) => {}
                (0, Some(_)) => return Err(structure("the first link must be the root".into())),
                (_, None) => {
                    return Err(structure(
                        "a second root: every link but the first needs a parent".into(),
                    ))
                }
                (_, Some(p)) if p >= i => {
                    return Err(structure(format!(
                        "its parent (link {p}) must come before it"
                    )))
                }
                _ => {}
            }
            let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
            if !finite(&l.r_parent) {
                return Err(ChainError::NotFinite {
                    link: l.name.clone(),
                    what: "r_un (the joint in the parent's frame)",
                });
            }
            if !finite(&l.r_child) {
                return Err(ChainError::NotFinite {
                    link: l.name.clone(),
                    what: "r_ln (the joint in the link's frame)",
                });
            }
            if i == 0 {
                continue;
            }
            let jt = l.joint.name();
            let unsolvable = |msg: String| ChainError::UnsolvableJoint {
                link: l.name.clone(),
                joint_type: jt,
                msg,
            };
            let unit = |v: &Vector3<f64>, which: &str| -> Result<Vector3<f64>, ChainError> {
                let n = v.norm();
                if !(n.is_finite() && n > 1e-9) {
                    return Err(unsolvable(format!(
                        "its {which} axis has no direction ({:.3e}, {:.3e}, {:.3e}); give two distinct points or calibrate it",
                        v.x, v.y, v.z
                    )));
                }
                Ok(v / n)
            };
            match &mut l.joint {
                JointType::Spherical => {}
                JointType::Hinge {
                    axis_parent,
                    axis_child,
                } => {
                    *axis_parent = unit(axis_parent, "parent-side")?;
                    *axis_child = unit(axis_child, "child-side")?;
                }
                JointType::Universal {
                    axis_parent,
                    axis_child,
                } => {
                    *axis_parent = unit(axis_parent, "first (parent)")?;
                    *axis_child = unit(axis_child, "second (child)")?;
                    // Within 10° of each other the two rotations are nearly the same one, and
                    // the frame's problem is ill-conditioned.
                    if !(l.cos_between.is_finite() && l.cos_between.abs() < 0.985) {
                        return Err(unsolvable(format!(
                            "its two axes are only {:.1} deg apart: a universal joint needs two distinct axes, at least 10 deg apart (declare a hinge instead)",
                            l.cos_between.clamp(-1.0, 1.0).acos().to_degrees()
                        )));
                    }
                }
            }
        }
        for m in &markers {
            if m.link >= links.len() {
                return Err(ChainError::Marker {
                    marker: m.name.clone(),
                    msg: format!("its link {} is not in the chain", m.link),
                });
            }
            if !(m.weight.is_finite() && m.weight > 0.0) {
                return Err(ChainError::Marker {
                    marker: m.name.clone(),
                    msg: format!("weight {} is not a positive number", m.weight),
                });
            }
            if !m.local.iter().all(|x| x.is_finite()) {
                return Err(ChainError::Marker {
                    marker: m.name.clone(),
                    msg: "its position in the link is not finite".into(),
                });
            }
        }
        let mut dofs = Vec::new();
        let mut own_dofs = Vec::with_capacity(links.len());
        for (i, l) in links.iter().enumerate() {
            let start = dofs.len();
            if i == 0 {
                dofs.extend((0..3).map(Dof::RootTranslation));
                dofs.extend((0..3).map(Dof::RootRotation));
            } else {
                match l.joint {
                    JointType::Spherical => dofs.extend((0..3).map(|k| Dof::ChildAxis(i, k))),
                    JointType::Hinge { .. } => dofs.push(Dof::ParentFixed(i)),
                    JointType::Universal { .. } => {
                        dofs.push(Dof::ParentFixed(i));
                        dofs.push(Dof::ChildFixed(i));
                    }
                }
            }
            own_dofs.push(start..dofs.len());
        }
        let mut moving_dofs: Vec<Vec<usize>> = Vec::with_capacity(links.len());
        for (i, l) in links.iter().enumerate() {
            let mut v = match l.parent {
                Some(p) => moving_dofs[p].clone(),
                None => Vec::new(),
            };
            v.extend(own_dofs[i].clone());
            moving_dofs.push(v);
        }
        Ok(Chain {
            links,
            markers,
            dofs,
            own_dofs,
            moving_dofs,
        })
    }

    /// The links, root first.
    pub fn links(&self) -> &[ChainLink] {
        &self.links
    }

    /// The markers, in the order the solver expects their positions.
    pub fn markers(&self) -> &[ChainMarker] {
        &self.markers
    }

    /// Number of unknowns per frame: 6 for the root plus each joint's degrees of freedom.
    pub fn n_dof(&self) -> usize {
        self.dofs.len()
    }

    /// Link poses (global, m) of a state: the root's pose, then for each link
    /// `A_l = A_u Q_l` and `O_l = O_u + A_u r_un - A_l r_ln` (Eq. 5 with the joint's rotation),
    /// so every joint stays connected and every link keeps its length.
    pub fn link_poses(&self, state: &ChainState, out: &mut [Pose]) {
        out[0] = state.root;
        for (i, l) in self.links.iter().enumerate().skip(1) {
            let p = out[l.parent.unwrap_or(0)];
            let a = p.rotation * state.joints[i];
            out[i] = Pose {
                origin: p.origin + p.rotation * l.r_parent - a * l.r_child,
                rotation: a,
            };
        }
    }

    /// The state whose link postures are nearest to `poses` (one per link, global; `None`
    /// where unknown, filled from `fallback`'s relative posture): the root's pose as given,
    /// each joint's relative posture `A_parentᵀ A_child` projected onto what its type allows.
    /// Link origins other than the root's are not used (the chain's geometry fixes them).
    pub fn state_from_poses(&self, poses: &[Option<Pose>], fallback: &ChainState) -> ChainState {
        let mut s = fallback.clone();
        if let Some(Some(r)) = poses.first() {
            s.root = *r;
        }
        for (i, l) in self.links.iter().enumerate().skip(1) {
            let p = l.parent.unwrap_or(0);
            if let (Some(Some(u)), Some(Some(c))) = (poses.get(p), poses.get(i)) {
                let q = so3::reorthonormalise(&u.rotation.tr_mul(&c.rotation));
                s.joints[i] = l.joint.project(&q, l.cos_between);
            }
        }
        s
    }

    /// The state with the root at `root` and every joint's relative posture `q[l]` projected
    /// onto its type (`q[0]` unused).
    pub fn state(&self, root: Pose, q: &[Matrix3<f64>]) -> ChainState {
        let mut joints = vec![Matrix3::identity(); self.links.len()];
        for (i, l) in self.links.iter().enumerate().skip(1) {
            if let Some(m) = q.get(i) {
                joints[i] = l.joint.project(&so3::reorthonormalise(m), l.cos_between);
            }
        }
        ChainState { root, joints }
    }
}

/// The unknowns of one frame: the root link's pose and every joint's relative posture
/// `Q_l = A_parentᵀ A_l` (a rotation matrix, always one its joint type allows).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainState {
    /// The root's link pose (global, m).
    pub root: Pose,
    /// Per link, `Q_l` (identity and unused for the root).
    pub joints: Vec<Matrix3<f64>>,
}
