//! The angle conventions pinned by matrices worked out by hand, not computed: the x-y-z sequence
//! `Rx(φ) Ry(θ) Rz(ψ)` and the ISB z-x-y sequence `Rz(φ) Rx(θ) Ry(ψ)` at 30°, 45°, 60° (whose
//! sines and cosines are exact surds), the elementary rotations' signs, and the clinical angles
//! of relative postures built from a description of the movement (the thigh swings forward, the
//! shank backward, the knee moves towards the midline, the toes come up).

use approx::assert_abs_diff_eq;
use linkfit::estimate::angles::clinical_angles;
use linkfit::estimate::euler::{rx, ry, rz, EulerAngles, Sequence};
use linkfit::model::{JointKind, Side};
use nalgebra::{Matrix3, Vector3};

const R2: f64 = std::f64::consts::SQRT_2;

fn r3() -> f64 {
    3f64.sqrt()
}

fn r6() -> f64 {
    6f64.sqrt()
}

fn deg(a: f64) -> f64 {
    a.to_radians()
}

/// `Rx(30°) Ry(45°) Rz(60°)`, multiplied out by hand from the closed form of the product.
fn xyz_30_45_60() -> Matrix3<f64> {
    let (r3, r6) = (r3(), r6());
    Matrix3::new(
        R2 / 4.0,
        -r6 / 4.0,
        R2 / 2.0,
        R2 / 8.0 + 3.0 / 4.0,
        -r6 / 8.0 + r3 / 4.0,
        -R2 / 4.0,
        -r6 / 8.0 + r3 / 4.0,
        3.0 * R2 / 8.0 + 1.0 / 4.0,
        r6 / 4.0,
    )
}

/// `Rz(30°) Rx(45°) Ry(60°)`, by hand.
fn zxy_30_45_60() -> Matrix3<f64> {
    let (r3, r6) = (r3(), r6());
    Matrix3::new(
        r3 / 4.0 - r6 / 8.0,
        -R2 / 4.0,
        3.0 / 4.0 + R2 / 8.0,
        1.0 / 4.0 + 3.0 * R2 / 8.0,
        r6 / 4.0,
        r3 / 4.0 - r6 / 8.0,
        -r6 / 4.0,
        R2 / 2.0,
        R2 / 4.0,
    )
}

#[test]
fn elementary_rotations_turn_right_handedly() {
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    // A quarter turn about x takes y to z, about y takes z to x, about z takes x to y.
    assert_abs_diff_eq!(rx(deg(90.0)) * y, z, epsilon = 1e-15);
    assert_abs_diff_eq!(ry(deg(90.0)) * z, x, epsilon = 1e-15);
    assert_abs_diff_eq!(rz(deg(90.0)) * x, y, epsilon = 1e-15);
    let (c, s) = (r3() / 2.0, 0.5);
    assert_abs_diff_eq!(
        rx(deg(30.0)),
        Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        epsilon = 1e-15
    );
    assert_abs_diff_eq!(
        ry(deg(30.0)),
        Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        epsilon = 1e-15
    );
    assert_abs_diff_eq!(
        rz(deg(30.0)),
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
        epsilon = 1e-15
    );
}

#[test]
fn xyz_is_rx_ry_rz_with_rotating_axes() {
    let m = xyz_30_45_60();
    let e = EulerAngles::of(&m, Sequence::Xyz);
    assert_abs_diff_eq!(e.phi, deg(30.0), epsilon = 1e-14);
    assert_abs_diff_eq!(e.theta, deg(45.0), epsilon = 1e-14);
    assert_abs_diff_eq!(e.psi, deg(60.0), epsilon = 1e-14);
    assert!(!e.near_singular);
    assert_abs_diff_eq!(e.matrix(Sequence::Xyz), m, epsilon = 1e-15);
    // Rotating axes: first 30° about x, then 45° about the turned y (Rx y), then 60° about the
    // twice-turned z. A rotation about a turned axis u = Q e is Q R Qᵀ, so the composite
    // (Q2 Rz Q2ᵀ)(Q1 Ry Q1ᵀ) Rx with Q1 = Rx, Q2 = Rx Ry reduces to Rx Ry Rz.
    let q1 = rx(deg(30.0));
    let q2 = q1 * ry(deg(45.0));
    let composite =
        q2 * rz(deg(60.0)) * q2.transpose() * (q1 * ry(deg(45.0)) * q1.transpose()) * q1;
    assert_abs_diff_eq!(composite, m, epsilon = 1e-15);
    // The other sequence reads the same matrix differently.
    let other = EulerAngles::of(&m, Sequence::Zxy);
    assert!((other.phi - deg(30.0)).abs() > 0.1);
}

#[test]
fn isb_zxy_is_rz_rx_ry() {
    let m = zxy_30_45_60();
    let e = EulerAngles::of(&m, Sequence::Zxy);
    assert_abs_diff_eq!(e.phi, deg(30.0), epsilon = 1e-14);
    assert_abs_diff_eq!(e.theta, deg(45.0), epsilon = 1e-14);
    assert_abs_diff_eq!(e.psi, deg(60.0), epsilon = 1e-14);
    assert_abs_diff_eq!(e.matrix(Sequence::Zxy), m, epsilon = 1e-15);
}

#[test]
fn at_ninety_degrees_the_posture_survives_and_the_case_is_reported() {
    // Rx(20°) Ry(90°) Rz(0): the first and third axes coincide; only φ + ψ is defined.
    let m = rx(deg(20.0)) * ry(deg(90.0));
    let e = EulerAngles::of(&m, Sequence::Xyz);
    assert!(e.near_singular);
    assert!(e.phi.is_finite() && e.theta.is_finite() && e.psi.is_finite());
    assert_abs_diff_eq!(e.theta, deg(90.0), epsilon = 1e-7);
    assert_abs_diff_eq!(e.matrix(Sequence::Xyz), m, epsilon = 1e-7);
}

/// The relative posture `A_parentᵀ A_child` whose child axes (in the parent's frame: x
/// anterior, y proximal, z to the right) are `x` and `y`; `z = x × y`.
fn posture(x: Vector3<f64>, y: Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[x, y, x.cross(&y)])
}

fn clinical_deg(kind: JointKind, side: Side, m: &Matrix3<f64>) -> [[f64; 3]; 2] {
    [Sequence::Xyz, Sequence::Zxy]
        .map(|seq| clinical_angles(kind, side, seq, &EulerAngles::of(m, seq)).map(f64::to_degrees))
}

#[test]
fn clinical_angles_have_the_signs_of_the_movements() {
    let (c, s) = (r3() / 2.0, 0.5);
    // Hip flexion 30°: the thigh's distal end (−y) swings anterior, so its y tilts posterior.
    let hip_flexed = posture(Vector3::new(c, s, 0.0), Vector3::new(-s, c, 0.0));
    // Knee flexion 30°: the shank's distal end swings posterior, so its y tilts anterior.
    let knee_flexed = posture(Vector3::new(c, -s, 0.0), Vector3::new(s, c, 0.0));
    // Right hip adduction 30°: the knee moves medially, to the left (−z): y tilts to +z.
    let adducted = posture(Vector3::x(), Vector3::new(0.0, c, s));
    // Right hip internal rotation 30°: the front of the thigh (x) turns medially (−z).
    let internal = posture(Vector3::new(c, 0.0, -s), Vector3::y());
    // Ankle dorsiflexion 30°: the foot's x (towards the toes) tilts up (+y).
    let dorsiflexed = posture(Vector3::new(c, s, 0.0), Vector3::new(-s, c, 0.0));
    for (kind, side, m, want) in [
        (JointKind::Hip, Side::Right, hip_flexed, [30.0, 0.0, 0.0]),
        (JointKind::Knee, Side::Right, knee_flexed, [30.0, 0.0, 0.0]),
        (JointKind::Hip, Side::Right, adducted, [0.0, 30.0, 0.0]),
        (JointKind::Hip, Side::Right, internal, [0.0, 0.0, 30.0]),
        (JointKind::Ankle, Side::Right, dorsiflexed, [30.0, 0.0, 0.0]),
        // On the left the midline is to the right (+z): the same posture is abduction and
        // external rotation there.
        (JointKind::Hip, Side::Left, adducted, [0.0, -30.0, 0.0]),
        (JointKind::Hip, Side::Left, internal, [0.0, 0.0, -30.0]),
        (JointKind::Hip, Side::Left, hip_flexed, [30.0, 0.0, 0.0]),
    ] {
        for got in clinical_deg(kind, side, &m) {
            for k in 0..3 {
                assert_abs_diff_eq!(got[k], want[k], epsilon = 1e-12);
            }
        }
    }
}
