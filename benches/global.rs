//! Throughput of the global solver (`linkfit::solver`), one core, release mode:
//!
//! - the 4-segment right leg with the paper's 14 markers (pelvis free, spherical hip, hinge
//!   knee, universal ankle: 12 unknowns per frame);
//! - a 7-segment lower body with 30 markers (pelvis free; both legs with spherical hips, hinge
//!   knees, universal ankles: 18 unknowns);
//!
//! on trials synthesised here (walk-like motion on a treadmill, 1 mm Gaussian noise on every coordinate, so
//! that no frame is solved exactly), from 1,000 to 1,000,000 frames (linear in frames), warm
//! started, and the same with a cold start in every frame; then 8 trials at once over rayon's
//! threads (1 and 2); then OpenSim's Gait2354 walk: linkfit's per-segment fit plus the global
//! solver (`solve_global`, in memory), beside OpenSim 4.6's own IK tool on the same walk when
//! Python's `opensim` package is there (`LINKFIT_PYTHON` names the interpreter; the tool's run,
//! model and files included, as OpenSim users run it). Run with `cargo bench --bench global`.

use std::time::Instant;

#[path = "../tests/common/need.rs"]
mod need;

use linkfit::estimate::Pose;
use linkfit::solver::{
    solve_frames, Chain, ChainLink, ChainMarker, JointType, Observations, SolverOptions,
};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rayon::prelude::*;

fn rot(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).into_inner()
}

fn euler(x: f64, y: f64, z: f64) -> Matrix3<f64> {
    rot(Vector3::x(), x) * rot(Vector3::y(), y) * rot(Vector3::z(), z)
}

/// One leg's links after the pelvis: (joint, r_parent, r_child, markers).
fn leg(side: f64, parent_first: usize) -> Vec<(ChainLink, Vec<Vector3<f64>>)> {
    let v = Vector3::new;
    let p = parent_first;
    vec![
        (
            ChainLink {
                name: "thigh".into(),
                parent: Some(0),
                joint: JointType::Spherical,
                cos_between: 0.0,
                r_parent: v(-0.05, -0.08, 0.08 * side),
                r_child: v(0.0, 0.02, -0.01),
            },
            vec![
                v(-0.005, 0.0, 0.07 * side),
                v(-0.004, -0.38, 0.047 * side),
                v(0.002, -0.38, -0.044 * side),
            ],
        ),
        (
            ChainLink {
                name: "shank".into(),
                parent: Some(p),
                joint: JointType::Hinge {
                    axis_parent: Vector3::z(),
                    axis_child: Vector3::z(),
                },
                cos_between: 0.0,
                r_parent: v(0.01, -0.40, 0.0),
                r_child: v(-0.005, 0.03, 0.002),
            },
            vec![
                v(0.04, -0.05, 0.008),
                v(-0.005, -0.03, 0.042 * side),
                v(-0.01, -0.40, 0.035 * side),
                v(0.008, -0.39, -0.035 * side),
            ],
        ),
        (
            ChainLink {
                name: "foot".into(),
                parent: Some(p + 1),
                joint: JointType::Universal {
                    axis_parent: Vector3::z(),
                    axis_child: Vector3::x(),
                },
                cos_between: 0.0,
                r_parent: v(0.0, -0.39, 0.0),
                r_child: v(-0.03, 0.05, 0.0),
            },
            vec![
                v(-0.09, 0.01, -0.003),
                v(0.11, -0.005, -0.012),
                v(0.085, -0.005, 0.035 * side),
            ],
        ),
    ]
}

/// The chain and its markers: one leg (14 markers) or both (30).
fn chain(legs: usize) -> Chain {
    let v = Vector3::new;
    let mut links = vec![ChainLink {
        name: "pelvis".into(),
        parent: None,
        joint: JointType::Spherical,
        cos_between: 0.0,
        r_parent: Vector3::zeros(),
        r_child: Vector3::zeros(),
    }];
    let mut markers: Vec<(usize, Vector3<f64>)> = vec![
        (0, v(0.0, 0.0, 0.12)),
        (0, v(0.0, 0.0, -0.12)),
        (0, v(-0.15, 0.02, 0.045)),
        (0, v(-0.15, 0.02, -0.045)),
    ];
    for l in 0..legs {
        let first = links.len();
        for (link, ms) in leg(if l == 0 { 1.0 } else { -1.0 }, first) {
            let i = links.len();
            links.push(link);
            markers.extend(ms.into_iter().map(|m| (i, m)));
        }
    }
    let markers = markers
        .into_iter()
        .enumerate()
        .map(|(k, (link, local))| ChainMarker {
            name: format!("m{k}"),
            link,
            local,
            weight: 1.0,
        })
        .collect();
    Chain::new(links, markers).expect("chain")
}

/// Frames of markers for `chain`, walk-like, with 1 mm noise.
fn synthesise(chain: &Chain, frames: usize) -> Vec<[f64; 3]> {
    let mut seed = 0x2545_F491_4F6C_DD1Du64;
    let mut normal = move || {
        let mut u = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            ((seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    let links = chain.links();
    let mut raw = Vec::with_capacity(frames * chain.markers().len());
    let mut poses = vec![
        Pose {
            origin: Vector3::zeros(),
            rotation: Matrix3::identity()
        };
        links.len()
    ];
    for t in 0..frames {
        let w = t as f64 / 40.0;
        poses[0] = Pose {
            origin: Vector3::new(0.3 * (0.5 * w).sin(), 0.02 * w.sin(), 0.95),
            rotation: euler(0.07 * w.sin(), 0.1 * (w + 1.0).sin(), 0.05 * w.cos()),
        };
        for (i, l) in links.iter().enumerate().skip(1) {
            let ph = w + i as f64;
            let q = match l.joint {
                JointType::Spherical => {
                    euler(0.15 * ph.sin(), 0.2 * (ph + 0.5).cos(), 0.4 * ph.sin())
                }
                JointType::Hinge { axis_parent, .. } => rot(axis_parent, -0.6 * (1.0 - ph.cos())),
                JointType::Universal {
                    axis_parent,
                    axis_child,
                } => {
                    rot(axis_parent, 0.3 * (ph + 2.0).sin())
                        * rot(axis_child, 0.15 * (1.3 * ph).sin())
                }
            };
            let p = poses[l.parent.unwrap_or(0)];
            let a = p.rotation * q;
            poses[i] = Pose {
                origin: p.origin + p.rotation * l.r_parent - a * l.r_child,
                rotation: a,
            };
        }
        for m in chain.markers() {
            let x = poses[m.link].transform(&m.local);
            raw.push([
                x.x + 1e-3 * normal(),
                x.y + 1e-3 * normal(),
                x.z + 1e-3 * normal(),
            ]);
        }
    }
    raw
}

fn solve(chain: &Chain, raw: &[[f64; 3]], opts: &SolverOptions) -> (f64, f64) {
    let cols: Vec<usize> = (0..chain.markers().len()).collect();
    let obs = Observations {
        raw,
        stride: cols.len(),
        columns: &cols,
    };
    let reference = chain.state(
        Pose {
            origin: Vector3::zeros(),
            rotation: Matrix3::identity(),
        },
        &vec![Matrix3::identity(); chain.links().len()],
    );
    let t = Instant::now();
    let sol = solve_frames(chain, &obs, None, &reference, opts);
    let s = t.elapsed().as_secs_f64();
    let it = sol.frames.iter().map(|f| f.iterations as f64).sum::<f64>() / sol.frames.len() as f64;
    assert!(sol.frames.iter().all(|f| f.status.converged()));
    std::hint::black_box(&sol);
    (s, it)
}

fn main() {
    let warm = SolverOptions::default();
    let cold = SolverOptions {
        warm_start: false,
        ..SolverOptions::default()
    };
    println!("one core; frames/s (mean iterations per frame)");
    for (name, legs) in [("4 segments, 14 markers", 1), ("7 segments, 30 markers", 2)] {
        let c = chain(legs);
        println!("{name}: {} unknowns per frame", c.n_dof());
        for n in [1_000usize, 10_000, 100_000, 1_000_000] {
            let raw = synthesise(&c, n);
            let reps = (200_000 / n).clamp(1, 20);
            let mut best = (f64::INFINITY, 0.0);
            for _ in 0..reps {
                let r = solve(&c, &raw, &warm);
                if r.0 < best.0 {
                    best = r;
                }
            }
            let cold_r = if n <= 100_000 {
                Some(solve(&c, &raw, &cold))
            } else {
                None
            };
            println!(
                "  {n:>9} frames: warm {:>9.0} frames/s ({:.2} it){}",
                n as f64 / best.0,
                best.1,
                cold_r.map_or(String::new(), |(s, it)| format!(
                    ", rigid start every frame {:>9.0} frames/s ({it:.2} it)",
                    n as f64 / s
                ))
            );
        }
    }
    // Parallel over trials: 8 trials of 50,000 frames, the 7-segment chain.
    let c = chain(2);
    let trials: Vec<Vec<[f64; 3]>> = (0..8).map(|_| synthesise(&c, 50_000)).collect();
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let t = Instant::now();
        pool.install(|| {
            trials.par_iter().for_each(|raw| {
                solve(&c, raw, &warm);
            })
        });
        let s = t.elapsed().as_secs_f64();
        println!(
            "8 trials x 50,000 frames, 7 segments, {threads} thread(s): {:.0} frames/s",
            400_000.0 / s
        );
    }
    gait2354();
}

/// linkfit and OpenSim on the Gait2354 walk.
fn gait2354() {
    use linkfit::estimate::{fit, FitOptions};
    use linkfit::solver::{solve_global, GlobalOptions};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = need::data_root().join("opensim-models/Pipelines/Gait2354_Simbody");
    if !dir.exists() {
        println!("Gait2354: {} absent, skipped", dir.display());
        return;
    }
    let model_path = root.join("examples/models/gait2354-right-leg.toml");
    let model = linkfit::model::load_file(&model_path).expect("model");
    let mut trial = linkfit::io::read_trial(dir.join("subject01_walk1.trc")).expect("trial");
    linkfit::model::labels::apply(&mut trial, &model, None).expect("labels");
    let n = trial.n_frames();
    let opts = FitOptions {
        parallel: false,
        ..FitOptions::default()
    };
    let gopts = GlobalOptions {
        parallel: false,
        ..GlobalOptions::default()
    };
    let mut best = (f64::INFINITY, f64::INFINITY);
    for _ in 0..50 {
        let t = Instant::now();
        let chain = fit(&trial, &model, &opts).expect("fit");
        let t1 = Instant::now();
        let g = solve_global(&trial, &model, &chain, &gopts).expect("global");
        let t2 = Instant::now();
        std::hint::black_box(&g);
        best.0 = best.0.min((t1 - t).as_secs_f64());
        best.1 = best.1.min((t2 - t1).as_secs_f64());
    }
    println!(
        "Gait2354 walk, {n} frames, right leg, one core: per-segment fit {:.0} frames/s; global solver (axes, chain, solve, v-markers) {:.0} frames/s; both {:.0} frames/s",
        n as f64 / best.0,
        n as f64 / best.1,
        n as f64 / (best.0 + best.1)
    );
    let python = std::env::var("LINKFIT_PYTHON").unwrap_or_else(|_| "python3".into());
    let work = std::env::temp_dir().join(format!("linkfit-bench-ik-{}", std::process::id()));
    let out = work.join("ik.json");
    let script = root.join("tests/opensim/gait2354_ik.py");
    let r = std::process::Command::new(&python)
        .args([
            script.as_os_str(),
            dir.as_os_str(),
            work.as_os_str(),
            out.as_os_str(),
        ])
        .current_dir(std::env::temp_dir())
        .output();
    match r {
        Ok(o) if o.status.success() => {
            let text = std::fs::read_to_string(&out).unwrap_or_default();
            let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
            let s = v["seconds"].as_f64().unwrap_or(f64::NAN);
            let f = v["frames"].as_f64().unwrap_or(f64::NAN);
            println!(
                "Gait2354 walk, OpenSim 4.6 InverseKinematicsTool.run() (whole model, files included): {f} frames in {s:.2} s, {:.0} frames/s",
                f / s
            );
        }
        _ => println!("Gait2354: OpenSim not measured ({python} has no opensim package)"),
    }
    let _ = std::fs::remove_dir_all(&work);
}
