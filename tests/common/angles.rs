//! Joint angles computed by the tests themselves, from the closed forms of the two Euler
//! sequences and from the clinical sign table of docs/method.md and the README — never by the
//! library's `EulerAngles::of` or `clinical_angles`, so that a convention error there shows.
//!
//! `Rx(φ) Ry(θ) Rz(ψ)` multiplied out is
//!
//! ```text
//! [ cθcψ             −cθsψ             sθ   ]
//! [ sφsθcψ + cφsψ    −sφsθsψ + cφcψ    −sφcθ ]
//! [ −cφsθcψ + sφsψ   cφsθsψ + sφcψ     cφcθ ]
//! ```
//!
//! so `θ = asin(r13)`, `φ = atan2(−r23, r33)`, `ψ = atan2(−r12, r11)`; and `Rz(φ) Rx(θ) Ry(ψ)` is
//!
//! ```text
//! [ cφcψ − sφsθsψ    −sφcθ    cφsψ + sφsθcψ ]
//! [ sφcψ + cφsθsψ    cφcθ     sφsψ − cφsθcψ ]
//! [ −cθsψ            sθ       cθcψ          ]
//! ```
//!
//! so `θ = asin(r32)`, `φ = atan2(−r12, r22)`, `ψ = atan2(−r31, r33)` (both away from |θ| = 90°).

use nalgebra::Matrix3;

/// `(φ, θ, ψ)` (rad) of `r = Rx(φ) Ry(θ) Rz(ψ)`.
pub fn xyz(r: &Matrix3<f64>) -> [f64; 3] {
    [
        (-r[(1, 2)]).atan2(r[(2, 2)]),
        r[(0, 2)].clamp(-1.0, 1.0).asin(),
        (-r[(0, 1)]).atan2(r[(0, 0)]),
    ]
}

/// `(φ, θ, ψ)` (rad) of `r = Rz(φ) Rx(θ) Ry(ψ)` (the ISB joint coordinate system's order).
pub fn zxy(r: &Matrix3<f64>) -> [f64; 3] {
    [
        (-r[(0, 1)]).atan2(r[(1, 1)]),
        r[(2, 1)].clamp(-1.0, 1.0).asin(),
        (-r[(2, 0)]).atan2(r[(2, 2)]),
    ]
}

/// The clinical `[flexion, adduction, internal rotation]` (rad; ankle: dorsiflexion, inversion,
/// internal rotation) of the relative posture `r = A_parentᵀ A_child`, by the README's table:
/// x-y-z: flexion `+ψ` (knee `−ψ`), adduction `+φ`, internal rotation `+θ`; ISB z-x-y: flexion
/// `+φ` (knee `−φ`), adduction `+θ`, internal rotation `+ψ`; a left joint negates adduction and
/// internal rotation.
pub fn clinical(r: &Matrix3<f64>, isb: bool, knee: bool, left: bool) -> [f64; 3] {
    let [flexion, adduction, rotation] = if isb {
        let [phi, theta, psi] = zxy(r);
        [phi, theta, psi]
    } else {
        let [phi, theta, psi] = xyz(r);
        [psi, phi, theta]
    };
    let side = if left { -1.0 } else { 1.0 };
    [
        if knee { -flexion } else { flexion },
        side * adduction,
        side * rotation,
    ]
}
