//! Step 2's solve (`estimate::joints::solve_joint`) against answers built independently:
//!
//! - the exact solution of the same accumulated sums, by Gaussian elimination in double-double
//!   arithmetic (about 32 significant digits, written here from the error-free transformations
//!   TwoSum and TwoProduct), on ill-conditioned joints: a near-hinge knee, little motion, a joint
//!   far from both origins in a lab 1 km away, 1e6 frames;
//! - the constructed joint vectors (noise-free data) for the end-to-end error;
//! - random hinge joints with a prior: the free direction must be fixed by the prior and the
//!   Eq.-3 residual stay at the noise.
//!
//! Rotations are made here from axis and angle (Rodrigues), not by the library.

#![allow(clippy::needless_range_loop)]

mod common;

use common::lcg::Lcg;
use linkfit::estimate::accumulator::JointAccumulator;
use linkfit::estimate::joints::solve_joint;
use linkfit::estimate::Pose;
use nalgebra::{Matrix3, Vector3};

/// Double-double numbers: `hi + lo` with `|lo| <= ulp(hi) / 2`.
#[derive(Clone, Copy, Debug, Default)]
struct Dd {
    hi: f64,
    lo: f64,
}

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn fast(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd {
        hi: s,
        lo: b - (s - a),
    }
}

impl Dd {
    fn of(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }
    fn add(self, o: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, o.hi);
        let (t, f) = two_sum(self.lo, o.lo);
        let r = fast(s, e + t);
        fast(r.hi, r.lo + f)
    }
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
    fn sub(self, o: Dd) -> Dd {
        self.add(o.neg())
    }
    fn mul(self, o: Dd) -> Dd {
        let p = self.hi * o.hi;
        let e = self.hi.mul_add(o.hi, -p);
        fast(p, e + (self.hi * o.lo + self.lo * o.hi))
    }
    fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self.sub(o.mul(Dd::of(q1)));
        let q2 = r.hi / o.hi;
        let r = r.sub(o.mul(Dd::of(q2)));
        fast(q1, q2).add(Dd::of(r.hi / o.hi))
    }
    fn f64(self) -> f64 {
        self.hi + self.lo
    }
}

/// `A x = b` (6x6) by Gaussian elimination with partial pivoting, in double-double.
fn solve6(mut a: [[Dd; 6]; 6], mut b: [Dd; 6]) -> [f64; 6] {
    for k in 0..6 {
        let p = (k..6)
            .max_by(|&i, &j| a[i][k].hi.abs().total_cmp(&a[j][k].hi.abs()))
            .unwrap();
        a.swap(k, p);
        b.swap(k, p);
        for i in k + 1..6 {
            let f = a[i][k].div(a[k][k]);
            for j in k..6 {
                a[i][j] = a[i][j].sub(f.mul(a[k][j]));
            }
            b[i] = b[i].sub(f.mul(b[k]));
        }
    }
    let mut x = [Dd::default(); 6];
    for i in (0..6).rev() {
        let mut s = b[i];
        for j in i + 1..6 {
            s = s.sub(a[i][j].mul(x[j]));
        }
        x[i] = s.div(a[i][i]);
    }
    x.map(Dd::f64)
}

/// The exact minimiser of Eq. 3 given its sums `n`, `S = sum A_u^T A_l`, `gu = sum A_u^T b`,
/// `gl = sum A_l^T b`: `[[n I, -S], [-S^T, n I]] x = [gu; -gl]`.
fn exact(n: f64, s: &[[Dd; 3]; 3], gu: &[Dd; 3], gl: &[Dd; 3]) -> [f64; 6] {
    let mut a = [[Dd::default(); 6]; 6];
    let mut b = [Dd::default(); 6];
    for i in 0..3 {
        a[i][i] = Dd::of(n);
        a[i + 3][i + 3] = Dd::of(n);
        for j in 0..3 {
            a[i][j + 3] = s[i][j].neg();
            a[j + 3][i] = s[i][j].neg();
        }
        b[i] = gu[i];
        b[i + 3] = gl[i].neg();
    }
    solve6(a, b)
}

/// The exact solution of the f64 accumulator's own sums.
fn exact_of_sums(acc: &JointAccumulator) -> [f64; 6] {
    let s = std::array::from_fn(|i| std::array::from_fn(|j| Dd::of(acc.s[(i, j)])));
    let gu = std::array::from_fn(|i| Dd::of(acc.gu[i]));
    let gl = std::array::from_fn(|i| Dd::of(acc.gl[i]));
    exact(acc.n as f64, &s, &gu, &gl)
}

/// The exact least-squares solution of the frames (sums in double-double).
fn exact_of_frames(frames: &[(Pose, Pose)]) -> [f64; 6] {
    let mut s = [[Dd::default(); 3]; 3];
    let mut gu = [Dd::default(); 3];
    let mut gl = [Dd::default(); 3];
    for (u, l) in frames {
        let b: [Dd; 3] = std::array::from_fn(|k| Dd::of(l.origin[k]).sub(Dd::of(u.origin[k])));
        for i in 0..3 {
            for k in 0..3 {
                let (au, al) = (Dd::of(u.rotation[(k, i)]), Dd::of(l.rotation[(k, i)]));
                for j in 0..3 {
                    s[i][j] = s[i][j].add(au.mul(Dd::of(l.rotation[(k, j)])));
                }
                gu[i] = gu[i].add(au.mul(b[k]));
                gl[i] = gl[i].add(al.mul(b[k]));
            }
        }
    }
    exact(frames.len() as f64, &s, &gu, &gl)
}

/// Rotation by `angle` (rad) about the unit `axis` (Rodrigues).
fn axis_angle(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let k = Matrix3::new(
        0.0, -axis.z, axis.y, axis.z, 0.0, -axis.x, -axis.y, axis.x, 0.0,
    );
    Matrix3::identity() + k * angle.sin() + k * k * (1.0 - angle.cos())
}

fn rot_xyz(a: f64, b: f64, c: f64) -> Matrix3<f64> {
    axis_angle(Vector3::x(), a) * axis_angle(Vector3::y(), b) * axis_angle(Vector3::z(), c)
}

struct Case {
    name: &'static str,
    frames: usize,
    /// Flexion range about the hinge (deg), rotation off it (deg), parent sway (deg).
    flexion_deg: f64,
    off_axis_deg: f64,
    parent_deg: f64,
    r_un: [f64; 3],
    r_ln: [f64; 3],
    /// Distance of the lab origin (m) and marker noise on the child's origin (m).
    lab_m: f64,
    noise_m: f64,
}

/// Parent and child tentative frames joined at `r_un` / `r_ln`.
fn frames(c: &Case) -> Vec<(Pose, Pose)> {
    let mut rng = Lcg(2012);
    let d = std::f64::consts::PI / 180.0;
    (0..c.frames)
        .map(|t| {
            let s = t as f64 / c.frames as f64 * 40.0;
            let p = c.parent_deg * d;
            let ru = rot_xyz(
                p * (0.7 * s).sin(),
                p * (0.5 * s).cos(),
                p * (0.3 * s).sin() + 0.4,
            );
            let rel = rot_xyz(
                c.off_axis_deg * d * (1.3 * s).sin(),
                c.off_axis_deg * d * (0.9 * s + 1.0).cos(),
                c.flexion_deg * d * (0.5 + 0.5 * s.sin()),
            );
            let rl = ru * rel;
            let o_u = Vector3::new(
                c.lab_m + 0.3 * (0.1 * s).sin(),
                0.5 * c.lab_m + 0.9,
                0.25 * c.lab_m + 0.2 * s.cos(),
            );
            let o_l = o_u + ru * Vector3::from(c.r_un) - rl * Vector3::from(c.r_ln)
                + rng.vec() * c.noise_m;
            (
                Pose {
                    origin: o_u,
                    rotation: ru,
                },
                Pose {
                    origin: o_l,
                    rotation: rl,
                },
            )
        })
        .collect()
}

fn largest_difference(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_solve_equals_the_exact_solution_of_its_sums() {
    let knee = ([0.02, -0.20, 0.01], [-0.01, 0.18, 0.03]);
    let far = ([0.3, -0.7, 0.4], [-0.2, 0.6, 0.5]);
    let case = |name, frames, flexion_deg, off_axis_deg, (r_un, r_ln), lab_m, noise_m| Case {
        name,
        frames,
        flexion_deg,
        off_axis_deg,
        parent_deg: 10.0,
        r_un,
        r_ln,
        lab_m,
        noise_m,
    };
    let cases = [
        case(
            "hip, 3-axis motion",
            3000,
            60.0,
            30.0,
            ([0.07, -0.08, 0.09], [0.01, 0.2, 0.02]),
            1.0,
            0.0,
        ),
        case(
            "knee, 2 deg off the hinge axis",
            3000,
            70.0,
            2.0,
            knee,
            1.0,
            0.0,
        ),
        case(
            "knee, 1.5 deg off the hinge axis",
            3000,
            70.0,
            1.5,
            knee,
            1.0,
            0.0,
        ),
        Case {
            parent_deg: 2.0,
            ..case("little motion, 3 deg", 3000, 3.0, 3.0, knee, 1.0, 0.0)
        },
        case(
            "joint 0.8 m away, lab at 1 km",
            3000,
            60.0,
            20.0,
            far,
            1000.0,
            0.0,
        ),
        case(
            "knee 2 deg, joint 0.8 m away, lab 1 km",
            3000,
            70.0,
            2.0,
            far,
            1000.0,
            0.0,
        ),
        case("knee 2 deg, 1 mm noise", 3000, 70.0, 2.0, knee, 1.0, 0.001),
        case(
            "knee 2 deg, 1e6 frames",
            1_000_000,
            70.0,
            2.0,
            knee,
            1.0,
            0.0,
        ),
    ];
    eprintln!(
        "{:<40} {:>10} {:>10} {:>10}",
        "case", "lambda_min", "solve (m)", "end (m)"
    );
    for c in &cases {
        let fr = frames(c);
        let mut acc = JointAccumulator::default();
        for (u, l) in &fr {
            acc.add(u, l);
        }
        let sol = solve_joint(&acc, None, 0.05).expect("frames");
        assert!(sol.undetermined.is_none(), "{}", c.name);
        let x: [f64; 6] = std::array::from_fn(|k| {
            if k < 3 {
                sol.r_parent[k]
            } else {
                sol.r_child[k - 3]
            }
        });
        let solve_err = largest_difference(&x, &exact_of_sums(&acc));
        let end_err = largest_difference(&x, &exact_of_frames(&fr));
        eprintln!(
            "{:<40} {:>10.1e} {:>10.1e} {:>10.1e}",
            c.name, sol.singular_values[5], solve_err, end_err
        );
        assert!(solve_err <= 1e-16, "{}: {solve_err:e}", c.name);
        assert!(end_err <= 1e-11, "{}: {end_err:e}", c.name);
        if c.noise_m == 0.0 {
            let truth: [f64; 6] =
                std::array::from_fn(|k| if k < 3 { c.r_un[k] } else { c.r_ln[k - 3] });
            let e = largest_difference(&x, &truth);
            assert!(e <= 1e-11, "{}: {e:e} from the constructed vectors", c.name);
        }
    }
}

/// Rotation by the vector `v`: about `v / |v|` by `|v|` rad.
fn scaled_axis(v: Vector3<f64>) -> Matrix3<f64> {
    let angle = v.norm();
    if angle == 0.0 {
        Matrix3::identity()
    } else {
        axis_angle(v / angle, angle)
    }
}

#[test]
fn hinge_joints_take_the_free_direction_from_the_prior() {
    // A hinge flexing 0.05 to 1.2 rad, at most 1e-3 rad off its axis: one direction is free
    // (eigenvalue below 1e-6), the others determined (above 5e-4). The solver must find that
    // direction, fix it from the prior (a point 2.3 cm from the true centre), and keep the
    // Eq.-3 residual at the noise (0.1 mm). The 6x6 eigendecomposition used before failed this
    // in 33 of these joints: a determined direction fixed instead of the free one, the centre up
    // to 15 cm off and the residual up to 29 times the noise.
    let mut r = Lcg(99);
    let noise = 1e-4;
    let prior_offset = Vector3::new(0.01, -0.02, 0.005);
    for joint in 0..20_000 {
        let base = rot_xyz(r.signed() * 3.0, r.signed() * 1.5, r.signed() * 3.0);
        let axis = r.vec().normalize();
        let off = [1e-5, 1e-4, 1e-3][joint % 3] * r.signed().abs();
        let rom = 0.05 + 1.15 * r.signed().abs();
        let (r_un, r_ln) = (r.vec() * 0.2, r.vec() * 0.2);
        let mut acc = JointAccumulator::default();
        let n = 50 + joint % 50;
        for t in 0..n {
            let s = t as f64 / n as f64 * 6.0;
            let ru = base * scaled_axis(Vector3::new(0.1 * s.sin(), 0.05 * s.cos(), 0.02 * s));
            let rl = ru * scaled_axis(axis * rom * s.sin() + r.vec() * off);
            let u = Pose {
                origin: Vector3::new(0.1 * s, 1.0, 0.3),
                rotation: ru,
            };
            let l = Pose {
                origin: u.origin + ru * r_un - rl * r_ln + r.vec() * noise,
                rotation: rl,
            };
            acc.add(&u, &l);
            acc.add_prior(&u, &l, &(u.transform(&r_un) + prior_offset));
        }
        let sol = solve_joint(&acc, Some("prior"), 0.05).expect("frames");
        let free = sol.undetermined.as_ref().map_or(0, |u| u.axes_parent.len());
        assert_eq!(free, 1, "joint {joint}: {:?}", sol.singular_values);
        assert!(
            sol.residual_rms_m < 1.5 * noise,
            "joint {joint}: residual {:.2e} m",
            sol.residual_rms_m
        );
        let miss = (sol.r_parent - r_un).norm();
        assert!(
            miss <= prior_offset.norm() + 0.01,
            "joint {joint}: centre {miss:.3} m from the truth"
        );
    }
}
