//! Step 1 of the paper in one frame: the tentative frame of a segment from its markers.
//!
//! Two ways to make a tentative frame from a segment's markers (positions in metres, global
//! frame):
//! - the paper's **triad** ([`triad_frame`]): origin at the centroid of three points, `x'`
//!   towards the triangle's incenter, `z'` normal to its plane, `y' = z' × x'`;
//! - the least-squares **cluster** fit ([`ClusterReference`], [`cluster_pose`]; Söderkvist &
//!   Wedin 1993 / Kabsch, by SVD) of all the segment's markers present to a reference shape
//!   taken from the trial itself.
//!
//! A frame that cannot be made is missing, with a [`MissingReason`]. A segment's frames over a
//! trial are one array, [`SegmentFrames`] (a pose or a reason per frame), made by
//! [`super::tentative`].

use nalgebra::{Matrix3, Vector3};

use super::points::sample;
use super::rotation::{nearest_rotation, RotationError};
use linkfit_data::trial::Trial;

/// Relative size below which a triangle counts as numerically degenerate in a single frame:
/// twice its area below `1e-9` × perimeter², or its incenter–centroid distance below `1e-9` ×
/// perimeter. These only guard against undefined directions; the model check
/// ([`triangle_shape`]) warns much earlier about triangles that are merely fragile.
const DEGENERATE_REL: f64 = 1e-9;

/// Number of complete frames (evenly spread over the trial) used to build a cluster's
/// reference shape. The mean shape converges long before; more only costs time.
const REFERENCE_SAMPLE: usize = 2000;

/// A link pose or a tentative frame: a point with local coordinates `r` (m) is at
/// `origin + rotation * r` in the global frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Origin in the global frame, metres.
    pub origin: Vector3<f64>,
    /// Posture `A = [e_x e_y e_z]`: columns are the frame's unit axes in global coordinates.
    pub rotation: Matrix3<f64>,
}

impl Pose {
    /// The global position (m) of a point with local coordinates `r` (m).
    #[inline]
    pub fn transform(&self, r: &Vector3<f64>) -> Vector3<f64> {
        self.origin + self.rotation * r
    }

    /// Local coordinates (m) of the global point `p` (m): `A^T (p - o)`.
    #[inline]
    pub fn local(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.tr_mul(&(p - self.origin))
    }
}

/// Why a segment has no frame (tentative frame or link pose) in some frame of the trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MissingReason {
    /// A marker the frame needs is missing (index into the trial's marker labels).
    MarkerMissing(usize),
    /// The triad's points (or the cluster's present markers) are collinear or coincide.
    Collinear,
    /// The triad's incenter coincides with its centroid (equilateral), so `x'` is undefined.
    Equilateral,
    /// Fewer than three of the cluster's markers are present (the number present).
    TooFewClusterMarkers(usize),
    /// The parent link has no pose in this frame, so the chain cannot be connected (link poses
    /// only, see [`crate::estimate::chain`]).
    ParentLinkMissing,
    /// The global solver: the markers present in this frame do not fix the link's pose (too
    /// few of them on it and the links it joins, or in line with its joint), see
    /// [`crate::solver`].
    NotFixed,
    /// The global solver did not converge in this frame, see [`crate::solver`].
    NotConverged,
    /// The cluster's markers are a mirror image of its reference shape (two labels swapped?)
    /// and the shape is symmetric about an axis, so no rotation fits better than another
    /// ([`super::rotation::RotationError::Ambiguous`]).
    MirroredCluster,
    /// The markers' coordinates are too large to compute with (their products overflow).
    OutOfRange,
}

impl MissingReason {
    /// A sentence naming the cause, with marker labels taken from `labels` (the trial's).
    pub fn describe(&self, labels: &[String]) -> String {
        match *self {
            MissingReason::MarkerMissing(i) => format!(
                "marker {} missing",
                labels.get(i).map_or("?", |s| s.as_str())
            ),
            MissingReason::Collinear => "degenerate triangle (collinear markers)".into(),
            MissingReason::Equilateral => {
                "degenerate triangle (equilateral: incenter = centroid)".into()
            }
            MissingReason::TooFewClusterMarkers(n) => {
                format!("fewer than 3 cluster markers present ({n})")
            }
            MissingReason::ParentLinkMissing => "parent link missing".into(),
            MissingReason::NotFixed => {
                "too few markers present to fix the segment in the global solve".into()
            }
            MissingReason::NotConverged => "the global solver did not converge".into(),
            MissingReason::MirroredCluster => {
                "cluster markers mirror the reference shape (two labels swapped?)".into()
            }
            MissingReason::OutOfRange => "marker coordinates too large to compute with".into(),
        }
    }
}

/// The tentative frames (or link poses) of one segment over a trial: per frame, the pose
/// (global, m) or why the segment has none there.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SegmentFrames {
    /// Per frame of the trial, in order: the pose, or the reason it is missing.
    pub poses: Vec<Result<Pose, MissingReason>>,
}

impl SegmentFrames {
    /// Frames in the trial.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether the trial has no frames.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The pose in frame `t`, if the segment has one there (`None` past the end too).
    #[inline]
    pub fn pose(&self, t: usize) -> Option<&Pose> {
        self.poses.get(t)?.as_ref().ok()
    }

    /// Per frame, the pose or `None`.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = Option<&Pose>> + '_ {
        self.poses.iter().map(|p| p.as_ref().ok())
    }

    /// Number of frames with a pose.
    pub fn present(&self) -> usize {
        self.poses.iter().filter(|p| p.is_ok()).count()
    }

    /// `(frame, reason)` for every frame without a pose, in frame order.
    pub fn missing(&self) -> impl Iterator<Item = (usize, MissingReason)> + '_ {
        self.poses
            .iter()
            .enumerate()
            .filter_map(|(t, p)| p.as_ref().err().map(|r| (t, *r)))
    }

    /// Number of frames without a pose.
    pub fn n_missing(&self) -> usize {
        self.len() - self.present()
    }

    /// The same frames with every pose passed through `f` (the reasons kept).
    pub fn map(&self, f: impl Fn(&Pose) -> Pose) -> SegmentFrames {
        self.poses
            .iter()
            .map(|p| p.as_ref().map(&f).map_err(|r| *r))
            .collect()
    }
}

impl FromIterator<Result<Pose, MissingReason>> for SegmentFrames {
    fn from_iter<I: IntoIterator<Item = Result<Pose, MissingReason>>>(iter: I) -> Self {
        SegmentFrames {
            poses: iter.into_iter().collect(),
        }
    }
}

/// The paper's triad frame of three points (global, metres): centroid, unit direction to the
/// incenter, unit normal `(p2 - p1) × (p3 - p1)`, and `y' = z' × x'`.
///
/// Errors with [`MissingReason::Collinear`] or [`MissingReason::Equilateral`] when the frame is
/// numerically undefined.
#[inline]
pub fn triad_frame(
    p1: &Vector3<f64>,
    p2: &Vector3<f64>,
    p3: &Vector3<f64>,
) -> Result<Pose, MissingReason> {
    let a = (p2 - p3).norm();
    let b = (p1 - p3).norm();
    let c = (p1 - p2).norm();
    let s = a + b + c;
    let normal = (p2 - p1).cross(&(p3 - p1));
    let nn = normal.norm();
    if s.is_nan() || s <= 0.0 || nn <= DEGENERATE_REL * s * s {
        return Err(MissingReason::Collinear);
    }
    let centroid = (p1 + p2 + p3) / 3.0;
    let incenter = (p1 * a + p2 * b + p3 * c) / s;
    let d = incenter - centroid;
    // x' is the part of d in the plane (d lies in it up to rounding).
    let z = normal / nn;
    let d = d - z * z.dot(&d);
    let dn = d.norm();
    if dn <= DEGENERATE_REL * s {
        return Err(MissingReason::Equilateral);
    }
    let x = d / dn;
    let y = z.cross(&x);
    Ok(Pose {
        origin: centroid,
        rotation: Matrix3::from_columns(&[x, y, z]),
    })
}

/// The incenter of a triangle (global, metres): `(a p1 + b p2 + c p3) / (a + b + c)` with
/// `a, b, c` the lengths of the sides opposite `p1, p2, p3`. `None` when all points coincide.
pub fn incenter(p1: &Vector3<f64>, p2: &Vector3<f64>, p3: &Vector3<f64>) -> Option<Vector3<f64>> {
    let a = (p2 - p3).norm();
    let b = (p1 - p3).norm();
    let c = (p1 - p2).norm();
    let s = a + b + c;
    (s > 0.0).then(|| (p1 * a + p2 * b + p3 * c) / s)
}

/// How close a triangle is to the two degenerate cases of the triad, from its side lengths (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleShape {
    /// Distance (m) between the incenter and the centroid: `x'` is the direction between them.
    pub incenter_centroid_m: f64,
    /// Smallest altitude (m): how far the triangle is from a line; `z'` depends on it.
    pub min_altitude_m: f64,
}

/// The mean side lengths of triangles (m): added one by one, as a triad's mean triangle over
/// a trial.
#[derive(Debug, Clone, Copy, Default)]
pub struct MeanSides {
    sums: [f64; 3],
    count: usize,
}

impl MeanSides {
    /// Adds the triangle `p1, p2, p3` (m).
    #[inline]
    pub fn add(&mut self, p1: &Vector3<f64>, p2: &Vector3<f64>, p3: &Vector3<f64>) {
        self.sums[0] += (p2 - p3).norm();
        self.sums[1] += (p1 - p3).norm();
        self.sums[2] += (p1 - p2).norm();
        self.count += 1;
    }

    /// The mean side lengths `[a, b, c]` (m; `a` opposite the first point); `None` when no
    /// triangle was added.
    pub fn mean(&self) -> Option<[f64; 3]> {
        let k = self.count as f64;
        (self.count > 0).then(|| self.sums.map(|s| s / k))
    }
}

/// The shape of the triangle with side lengths `a, b, c` (m; `a` opposite the first point).
/// `None` if the lengths violate the triangle inequality beyond rounding.
pub fn triangle_shape(a: f64, b: f64, c: f64) -> Option<TriangleShape> {
    if !(a > 0.0 && b > 0.0 && c > 0.0) {
        return None;
    }
    // Place p1 at the origin, p2 on x at distance c, p3 at distance b from p1, a from p2.
    let x3 = (b * b + c * c - a * a) / (2.0 * c);
    let h2 = b * b - x3 * x3;
    if h2 < -1e-12 * b * b {
        return None;
    }
    let h = h2.max(0.0).sqrt();
    let p1 = Vector3::zeros();
    let p2 = Vector3::new(c, 0.0, 0.0);
    let p3 = Vector3::new(x3, h, 0.0);
    let centroid = (p1 + p2 + p3) / 3.0;
    let inc = incenter(&p1, &p2, &p3)?;
    let twice_area = c * h;
    let longest = a.max(b).max(c);
    Some(TriangleShape {
        incenter_centroid_m: (inc - centroid).norm(),
        min_altitude_m: twice_area / longest,
    })
}

/// The reference shape of a marker cluster, in its own frame (metres): the mean shape over the
/// trial after rigid alignment (generalised Procrustes, a few iterations), centred on its
/// centroid, with the axes of the global frame at the first complete frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ClusterReference {
    /// Trial marker indices of the cluster's markers.
    pub markers: Vec<usize>,
    /// Their reference positions (m, cluster frame), centroid at the origin.
    pub shape: Vec<Vector3<f64>>,
}

impl ClusterReference {
    /// Builds the reference of markers `markers` (trial indices, at least three) from the
    /// frames where all of them are present. `None` if no frame has them all, or if their mean
    /// shape is collinear.
    pub fn from_trial(trial: &Trial, markers: &[usize]) -> Option<ClusterReference> {
        let n = trial.markers.n_markers();
        let raw = trial.markers.raw_metres();
        if n == 0 || markers.len() < 3 {
            return None;
        }
        let complete: Vec<usize> = (0..trial.n_frames())
            .filter(|&t| markers.iter().all(|&m| !raw[t * n + m][0].is_nan()))
            .collect();
        if complete.is_empty() {
            return None;
        }
        let step = complete.len().div_ceil(REFERENCE_SAMPLE);
        let sampled: Vec<usize> = complete.iter().step_by(step.max(1)).copied().collect();
        let gather = |t: usize| -> Vec<Vector3<f64>> {
            markers
                .iter()
                .map(|&m| {
                    let p = raw[t * n + m];
                    Vector3::new(p[0], p[1], p[2])
                })
                .collect()
        };
        let mut shape = centred(&gather(sampled[0]));
        let all: Vec<usize> = (0..markers.len()).collect();
        for _ in 0..3 {
            let mut acc = vec![Vector3::zeros(); markers.len()];
            let mut count = 0usize;
            for &t in &sampled {
                let p = gather(t);
                if let Ok(pose) = kabsch(&shape, &p, &all) {
                    for (a, q) in acc.iter_mut().zip(&p) {
                        *a += pose.local(q);
                    }
                    count += 1;
                }
            }
            if count == 0 {
                return None;
            }
            shape = centred(&acc.iter().map(|a| a / count as f64).collect::<Vec<_>>());
        }
        let reference = ClusterReference {
            markers: markers.to_vec(),
            shape,
        };
        // A collinear mean shape defines no rotation.
        kabsch(&reference.shape, &reference.shape, &all).ok()?;
        Some(reference)
    }
}

fn centred(p: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let c = p.iter().sum::<Vector3<f64>>() / p.len().max(1) as f64;
    p.iter().map(|q| q - c).collect()
}

/// Least-squares rigid fit (Kabsch / Söderkvist–Wedin, by SVD): the pose `(o, A)` minimising
/// `sum_i |o + A q_i - p_i|^2` over the indices `use_idx`, with `q` reference coordinates (m,
/// cluster frame) and `p` measured positions (m, global). `A` is a proper rotation (det +1).
/// Errors with [`MissingReason::TooFewClusterMarkers`] below three points and
/// [`MissingReason::Collinear`] when the points are (numerically) on a line.
pub fn kabsch(
    q: &[Vector3<f64>],
    p: &[Vector3<f64>],
    use_idx: &[usize],
) -> Result<Pose, MissingReason> {
    if use_idx.len() < 3 {
        return Err(MissingReason::TooFewClusterMarkers(use_idx.len()));
    }
    let k = use_idx.len() as f64;
    let mut cq = Vector3::zeros();
    let mut cp = Vector3::zeros();
    for &i in use_idx {
        cq += q[i];
        cp += p[i];
    }
    cq /= k;
    cp /= k;
    let mut h = Matrix3::zeros();
    for &i in use_idx {
        h += (p[i] - cp) * (q[i] - cq).transpose();
    }
    match nearest_rotation(&h) {
        Ok(a) => Ok(Pose {
            origin: cp - a * cq,
            rotation: a,
        }),
        Err(RotationError::RankDeficient) => Err(MissingReason::Collinear),
        Err(RotationError::Ambiguous) => Err(MissingReason::MirroredCluster),
        Err(RotationError::NonFinite | RotationError::NoConvergence) => {
            Err(MissingReason::OutOfRange)
        }
    }
}

/// The tentative frame (global, m) of a cluster segment against `reference` in one frame's
/// markers (`frame[i]` is marker `i`, NaN marking a missing sample, as
/// [`linkfit_data::trial::Markers::raw_metres`]): the least-squares fit ([`kabsch`]) of the
/// markers present when at least three are. `scratch` holds the present markers' positions
/// (reused across frames; its contents on entry do not matter).
pub fn cluster_pose(
    reference: &ClusterReference,
    frame: &[[f64; 3]],
    scratch: &mut ClusterScratch,
) -> Result<Pose, MissingReason> {
    let k = reference.markers.len();
    scratch.p.resize(k, Vector3::zeros());
    scratch.present.clear();
    let mut first_absent = None;
    for (j, &m) in reference.markers.iter().enumerate() {
        match sample(frame, m) {
            Some(v) => {
                scratch.p[j] = v;
                scratch.present.push(j);
            }
            None => {
                first_absent.get_or_insert(m);
            }
        }
    }
    if scratch.present.len() < 3 {
        return Err(match first_absent {
            Some(m) if k == 3 => MissingReason::MarkerMissing(m),
            _ => MissingReason::TooFewClusterMarkers(scratch.present.len()),
        });
    }
    kabsch(&reference.shape, &scratch.p, &scratch.present)
}

/// Working memory of [`cluster_pose`], so that fitting a cluster in every frame of a trial
/// allocates once.
#[derive(Debug, Clone, Default)]
pub struct ClusterScratch {
    p: Vec<Vector3<f64>>,
    present: Vec<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn incenter_of_a_3_4_5_triangle() {
        // Right triangle with legs 3 (x) and 4 (y): inradius (3 + 4 - 5) / 2 = 1, so the
        // incenter is at (1, 1).
        let p1 = Vector3::new(0.0, 0.0, 0.0);
        let p2 = Vector3::new(3.0, 0.0, 0.0);
        let p3 = Vector3::new(0.0, 4.0, 0.0);
        let i = incenter(&p1, &p2, &p3).unwrap();
        assert!((i - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-15);
        let f = triad_frame(&p1, &p2, &p3).unwrap();
        let c = Vector3::new(1.0, 4.0 / 3.0, 0.0);
        assert!((f.origin - c).norm() < 1e-15);
        // x' from centroid (1, 4/3) to incenter (1, 1): -y.
        assert!((f.rotation.column(0) - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
        assert!((f.rotation.column(2) - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
        assert!((f.rotation.column(1) - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-15);
        assert!((f.rotation.determinant() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn degenerate_triangles_have_no_frame() {
        let p1 = Vector3::new(0.0, 0.0, 0.0);
        let p2 = Vector3::new(1.0, 0.0, 0.0);
        assert_eq!(
            triad_frame(&p1, &p2, &Vector3::new(2.0, 0.0, 0.0)),
            Err(MissingReason::Collinear)
        );
        assert_eq!(triad_frame(&p1, &p1, &p1), Err(MissingReason::Collinear));
        let p3 = Vector3::new(0.5, 3f64.sqrt() / 2.0, 0.0);
        assert_eq!(triad_frame(&p1, &p2, &p3), Err(MissingReason::Equilateral));
    }

    #[test]
    fn triangle_shape_of_known_triangles() {
        // 3-4-5: centroid (1, 4/3), incenter (1, 1): 1/3 apart; smallest altitude 12/5.
        let s = triangle_shape(5.0, 4.0, 3.0).unwrap();
        assert!((s.incenter_centroid_m - 1.0 / 3.0).abs() < 1e-12);
        assert!((s.min_altitude_m - 2.4).abs() < 1e-12);
        let e = triangle_shape(1.0, 1.0, 1.0).unwrap();
        assert!(e.incenter_centroid_m < 1e-12);
        let line = triangle_shape(2.0, 1.0, 1.0).unwrap();
        assert!(line.min_altitude_m < 1e-6);
        assert!(triangle_shape(5.0, 1.0, 1.0).is_none());
    }

    #[test]
    fn kabsch_recovers_a_known_rotation() {
        let rot = Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner();
        let o = Vector3::new(0.1, -0.2, 0.9);
        let q = vec![
            Vector3::new(0.05, 0.0, 0.0),
            Vector3::new(0.0, 0.12, 0.01),
            Vector3::new(-0.04, -0.03, 0.0),
            Vector3::new(0.01, 0.02, 0.07),
        ];
        let p: Vec<_> = q.iter().map(|v| o + rot * v).collect();
        let pose = kabsch(&q, &p, &[0, 1, 2, 3]).unwrap();
        assert!((pose.rotation - rot).norm() < 1e-12);
        assert!((pose.origin - o).norm() < 1e-12);
        // Three points (a planar set: rank-2 covariance) still give the proper rotation.
        let pose3 = kabsch(&q, &p, &[0, 1, 3]).unwrap();
        assert!((pose3.rotation - rot).norm() < 1e-12);
        assert!((pose3.rotation.determinant() - 1.0).abs() < 1e-12);
        assert_eq!(
            kabsch(&q, &p, &[0, 1]),
            Err(MissingReason::TooFewClusterMarkers(2))
        );
        let line: Vec<_> = (0..3).map(|i| Vector3::new(i as f64, 0.0, 0.0)).collect();
        assert_eq!(
            kabsch(&line, &line, &[0, 1, 2]),
            Err(MissingReason::Collinear)
        );
    }
}
