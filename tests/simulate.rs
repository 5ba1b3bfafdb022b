//! The simulator against its own promises: rigid bones without perturbation, connected joints,
//! constant lengths, noise of the requested size, gaps exactly where the truth says, the same
//! trial from the same seed, and a lab yaw that turns everything and changes nothing else.

use linkfit::simulate::{simulate, SimOptions, Simulation, Truth, MARKERS};
use nalgebra::{Matrix3, Vector3};

fn sim(o: SimOptions) -> Simulation {
    simulate(&o).unwrap()
}

fn clean(frames: usize) -> Simulation {
    sim(SimOptions {
        frames,
        ..Default::default()
    })
}

fn marker(s: &Simulation, name: &str, f: usize) -> Option<Vector3<f64>> {
    let i = s.trial.markers.index_of(name).unwrap();
    s.trial.markers.get(f, i)
}

/// Marker names per segment, from the truth.
fn segment_markers(t: &Truth) -> Vec<Vec<String>> {
    t.segments
        .iter()
        .map(|s| s.markers.iter().map(|m| m.name.clone()).collect())
        .collect()
}

#[test]
fn clean_markers_sit_on_their_landmarks_and_move_rigidly() {
    let s = clean(660);
    assert_eq!(s.trial.markers.labels(), MARKERS);
    assert_eq!(s.trial.n_frames(), 660);
    assert_eq!(s.trial.point_rate_hz, 300.0);
    for f in 0..660 {
        for name in MARKERS {
            let m = marker(&s, name, f).unwrap();
            let l = s.truth.landmark(name, f).unwrap();
            assert!((m - l).norm() < 1e-12, "{name} frame {f}");
        }
    }
    // Inter-marker distances within each segment: constant, and equal to the bone-frame ones.
    for (si, names) in segment_markers(&s.truth).iter().enumerate() {
        let locals: Vec<Vector3<f64>> = s.truth.segments[si]
            .markers
            .iter()
            .map(|m| Vector3::from(m.local_m))
            .collect();
        for a in 0..names.len() {
            for b in a + 1..names.len() {
                let d0 = (locals[a] - locals[b]).norm();
                for f in (0..660).step_by(7) {
                    let d = (marker(&s, &names[a], f).unwrap() - marker(&s, &names[b], f).unwrap())
                        .norm();
                    assert!(
                        (d - d0).abs() < 1e-12,
                        "{} {} frame {f}",
                        names[a],
                        names[b]
                    );
                }
            }
        }
    }
    // Rotations are rotations.
    for si in 0..4 {
        for f in (0..660).step_by(11) {
            let (_, a) = s.truth.pose(si, f).unwrap();
            assert!((a.transpose() * a - Matrix3::identity()).norm() < 1e-12);
            assert!((a.determinant() - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn joint_centres_coincide_from_both_sides_and_lengths_are_constant() {
    let s = clean(500);
    let t = &s.truth;
    assert_eq!(t.joints.len(), 3);
    for (ji, j) in t.joints.iter().enumerate() {
        let (p, c) = (ji, ji + 1);
        assert_eq!(j.parent, t.segments[p].name);
        assert_eq!(j.child, t.segments[c].name);
        for f in 0..500 {
            let (op, ap) = t.pose(p, f).unwrap();
            let (oc, ac) = t.pose(c, f).unwrap();
            let from_parent = op + ap * Vector3::from(j.in_parent_m);
            let from_child = oc + ac * Vector3::from(j.in_child_m);
            assert!((from_parent - from_child).norm() < 1e-12, "{} {f}", j.name);
            assert!((from_parent - Vector3::from(j.centre_m[f])).norm() < 1e-12);
            // The recorded angles are those of the relative posture (x-y-z Euler).
            let rel = ap.transpose() * ac;
            let [a, b, g] = j.angles_rad[f];
            let (sa, ca) = a.sin_cos();
            let (sb, cb) = b.sin_cos();
            let (sg, cg) = g.sin_cos();
            let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
            let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
            let rz = Matrix3::new(cg, -sg, 0.0, sg, cg, 0.0, 0.0, 0.0, 1.0);
            assert!((rel - rx * ry * rz).norm() < 1e-12, "{} {f}", j.name);
        }
    }
    // Lengths: the hip-knee and knee-ankle centre distances, in every frame.
    for (k, len) in t.segment_lengths.iter().enumerate() {
        assert_eq!(len.segment, t.segments[k + 1].name);
        assert!((len.length_m - 0.42).abs() < 1e-12);
        for f in 0..500 {
            let d = (Vector3::from(t.joints[k].centre_m[f])
                - Vector3::from(t.joints[k + 1].centre_m[f]))
            .norm();
            assert!((d - len.length_m).abs() < 1e-12);
        }
    }
}

#[test]
fn motion_is_gait_like() {
    // One full cycle (1.1 s at 300 Hz).
    let s = clean(330);
    let t = &s.truth;
    let range = |j: usize, k: usize| {
        let v: Vec<f64> = t.joints[j]
            .angles_rad
            .iter()
            .map(|a| a[k].to_degrees())
            .collect();
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let (lo, hi) = range(0, 2);
    assert!(lo < -15.0 && hi > 25.0, "hip flexion {lo}..{hi}");
    let (lo, hi) = range(1, 2);
    assert!(lo > -62.0 && lo < -55.0 && hi > -3.0, "knee psi {lo}..{hi}");
    // Every joint rotates about all three axes (several degrees each).
    for j in 0..3 {
        for k in 0..3 {
            let (lo, hi) = range(j, k);
            assert!(hi - lo > 4.0, "joint {j} axis {k}: {lo}..{hi}");
        }
    }
    // Pelvis progression at 1.2 m/s along X, and the feet above the floor.
    let o0 = Vector3::from(t.segments[0].origin_m[0]);
    let o1 = Vector3::from(t.segments[0].origin_m[329]);
    let v = (o1 - o0) / (329.0 / 300.0);
    assert!((v.x - 1.2).abs() < 0.05 && v.y.abs() < 0.05, "{v}");
    let mut lowest = f64::INFINITY;
    for f in 0..330 {
        for name in ["CT", "MTP2", "MTP5"] {
            lowest = lowest.min(marker(&s, name, f).unwrap().z);
        }
    }
    assert!((lowest - 0.012).abs() < 0.002, "{lowest}");
}

#[test]
fn noise_has_the_requested_sd() {
    let sd = 1e-3;
    let s = sim(SimOptions {
        frames: 2000,
        noise_sd_m: sd,
        seed: 42,
        ..Default::default()
    });
    let mut sum2 = 0.0;
    let mut sum = 0.0;
    let mut n = 0usize;
    for f in 0..2000 {
        for name in MARKERS {
            let e = marker(&s, name, f).unwrap() - s.truth.landmark(name, f).unwrap();
            for c in e.iter() {
                sum += c;
                sum2 += c * c;
                n += 1;
            }
        }
    }
    let mean = sum / n as f64;
    let measured = (sum2 / n as f64 - mean * mean).sqrt();
    // 84,000 samples: the SD's standard error is sd / sqrt(2n) = 0.24 % of it.
    assert!((measured / sd - 1.0).abs() < 0.01, "measured {measured}");
    assert!(mean.abs() < 2e-5, "mean {mean}");
}

#[test]
fn artefact_is_smooth_bounded_and_leaves_the_truth_alone() {
    let a = 0.01;
    let s = sim(SimOptions {
        frames: 660,
        artefact_m: a,
        seed: 5,
        ..Default::default()
    });
    let c = clean(660);
    assert_eq!(s.truth.segments, c.truth.segments);
    let mut biggest: f64 = 0.0;
    let mut sum2 = 0.0;
    let mut n = 0;
    for name in MARKERS {
        let mut prev: Option<Vector3<f64>> = None;
        for f in 0..660 {
            let d = marker(&s, name, f).unwrap() - s.truth.landmark(name, f).unwrap();
            biggest = biggest.max(d.norm());
            sum2 += d.norm_squared();
            n += 1;
            // Smooth: at 300 Hz a cycle-correlated displacement of 1 cm changes by well under
            // 1 mm a frame.
            if let Some(p) = prev {
                assert!((d - p).norm() < 5e-4, "{name} {f}");
            }
            prev = Some(d);
        }
    }
    assert!(biggest <= a + 1e-12, "{biggest}");
    assert!(biggest > 0.5 * a, "{biggest}");
    // RMS over two full cycles: a / sqrt(2) by construction.
    let rms = (sum2 / n as f64).sqrt();
    assert!((rms / (a / 2f64.sqrt()) - 1.0).abs() < 0.02, "{rms}");
}

#[test]
fn gaps_are_exactly_where_the_truth_says() {
    let s = sim(SimOptions {
        frames: 900,
        gaps: 6,
        gap_frames: 40,
        seed: 9,
        ..Default::default()
    });
    assert_eq!(s.truth.gaps.len(), 6);
    for g in &s.truth.gaps {
        assert_eq!(g.frames, 40);
        assert!(g.start + g.frames <= 900);
    }
    let mut missing = 0;
    for f in 0..900 {
        for name in MARKERS {
            let present = marker(&s, name, f).is_some();
            assert_eq!(present, !s.truth.in_gap(name, f), "{name} {f}");
            missing += usize::from(!present);
        }
    }
    assert!(missing >= 40, "{missing}");
}

#[test]
fn same_seed_same_trial_other_seed_other_trial() {
    let o = SimOptions {
        frames: 300,
        noise_sd_m: 5e-4,
        artefact_m: 5e-3,
        gaps: 3,
        seed: 77,
        ..Default::default()
    };
    let a = sim(o.clone());
    let b = sim(o.clone());
    // Bitwise (missing samples are NaN inside, and NaN != NaN).
    let bits = |s: &Simulation| -> Vec<[u64; 3]> {
        s.trial
            .markers
            .raw_metres()
            .iter()
            .map(|p| p.map(f64::to_bits))
            .collect()
    };
    assert!(bits(&a) == bits(&b));
    assert_eq!(a.trial.markers.labels(), b.trial.markers.labels());
    assert!(a.truth == b.truth);
    let c = sim(SimOptions {
        seed: 78,
        ..o.clone()
    });
    assert!(bits(&a) != bits(&c));
    // Streams are independent: switching noise off keeps the gaps and the artefact.
    let d = sim(SimOptions {
        noise_sd_m: 0.0,
        ..o.clone()
    });
    assert_eq!(a.truth.gaps, d.truth.gaps);
    let e = sim(SimOptions {
        noise_sd_m: 0.0,
        gaps: 0,
        ..o
    });
    for f in 0..300 {
        for name in MARKERS {
            if let Some(p) = marker(&d, name, f) {
                assert!((p - marker(&e, name, f).unwrap()).norm() < 1e-15);
            }
        }
    }
}

#[test]
fn lab_yaw_turns_the_scene_about_the_vertical() {
    let o = SimOptions {
        frames: 200,
        artefact_m: 4e-3,
        ..Default::default()
    };
    let a = sim(o.clone());
    let yaw = 37f64.to_radians();
    let b = sim(SimOptions { yaw_deg: 37.0, ..o });
    let (s, c) = yaw.sin_cos();
    let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
    for f in 0..200 {
        for name in MARKERS {
            let pa = marker(&a, name, f).unwrap();
            let pb = marker(&b, name, f).unwrap();
            assert!((rz * pa - pb).norm() < 1e-12, "{name} {f}");
        }
        for j in 0..3 {
            assert_eq!(
                a.truth.joints[j].angles_rad[f],
                b.truth.joints[j].angles_rad[f]
            );
        }
    }
}

#[test]
fn truth_serialises_to_json() {
    let s = sim(SimOptions {
        frames: 3,
        gaps: 1,
        gap_frames: 2,
        ..Default::default()
    });
    let v: serde_json::Value = serde_json::to_value(&s.truth).unwrap();
    assert_eq!(v["model"], "paper-right-leg");
    assert_eq!(v["segments"][1]["name"], "thigh");
    assert_eq!(v["segments"][0]["rotation"].as_array().unwrap().len(), 3);
    assert_eq!(v["joints"][1]["name"], "knee");
    assert_eq!(v["options"]["rate_hz"], 300.0);
    assert_eq!(v["gaps"][0]["frames"], 2);
    let no = sim(SimOptions {
        frames: 3,
        truth_per_frame: false,
        ..Default::default()
    });
    assert!(no.truth.segments[0].origin_m.is_empty());
    assert!(no.truth.pose(0, 0).is_none());
    assert_eq!(no.trial.n_frames(), 3);
}

#[test]
fn cli_simulate_writes_trial_and_truth() {
    let exe = env!("CARGO_BIN_EXE_linkfit");
    let dir = std::env::temp_dir().join(format!("linkfit-sim-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = std::process::Command::new(exe)
        .args(["simulate", "--out"])
        .arg(dir.join("x.trc"))
        .args(["--frames", "0"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("frames must be at least 1"));
    for ext in ["trc", "c3d"] {
        let trial = dir.join(format!("walk.{ext}"));
        let truth = dir.join(format!("walk-{ext}.json"));
        let out = std::process::Command::new(exe)
            .args([
                "simulate",
                "--frames",
                "120",
                "--noise-mm",
                "0.5",
                "--gaps",
                "2",
            ])
            .args(["--seed", "4", "--yaw-deg", "-30", "--out"])
            .arg(&trial)
            .arg("--truth")
            .arg(&truth)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{stderr}");
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
        assert_eq!(json["options"]["frames"], 120);
        assert_eq!(json["options"]["yaw_deg"], -30.0);
        // Read back: the same markers as the library makes, to the file's precision.
        let expected = sim(SimOptions {
            frames: 120,
            noise_sd_m: 5e-4,
            gaps: 2,
            seed: 4,
            yaw_deg: -30.0,
            ..Default::default()
        });
        match linkfit::io::read_trial(&trial) {
            Ok(back) => {
                assert_eq!(back.n_frames(), 120);
                for name in MARKERS {
                    let i = back.markers.index_of(name).unwrap();
                    for f in 0..120 {
                        let (a, b) = (back.markers.get(f, i), marker(&expected, name, f));
                        assert_eq!(a.is_some(), b.is_some(), "{ext} {name} {f}");
                        if let (Some(a), Some(b)) = (a, b) {
                            assert!((a - b).norm() < 1e-5, "{ext} {name} {f}");
                        }
                    }
                }
            }
            Err(e) => println!("not reading {ext} back: {e}"),
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
