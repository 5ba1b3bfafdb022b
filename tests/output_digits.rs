//! The output folder's tables are byte for byte what linkfit wrote before its fast number
//! formatter: the largest files of real fits (`poses.csv`, `angles.csv`, `joint_centres.trc`,
//! `vmarkers.trc`) are written again here by the writers as they were (the code below, kept
//! as it was) with the plain formatter the fast one replaced (`linkfit::io::number::reference`),
//! and must equal the files the library writes.
//! Every other table goes through the same two functions, which the formatter's own tests hold
//! to the plain ones on tens of millions of values.

mod common;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use linkfit::estimate::{EulerAngles, Fit, SegmentFrames, Sequence};
use linkfit::io::number::reference::{push_fixed, push_significant};
use linkfit::model::FrameChoice;
use linkfit::request::{AngleSequence, SolverChoice};
use linkfit::FitRequest;

/// `poses.csv` as it was written: frame, time, then per link origin (6 decimals) and posture
/// (9 decimals, row-major), empty fields without a pose.
fn oracle_poses(fit: &Fit, links: &[(&str, &SegmentFrames)]) -> Vec<u8> {
    let mut head = String::from("frame,time_s");
    for (name, _) in links {
        for c in ["ox", "oy", "oz"] {
            let _ = write!(head, ",{name}_{c}");
        }
        for i in 1..=3 {
            for j in 1..=3 {
                let _ = write!(head, ",{name}_r{i}{j}");
            }
        }
    }
    head.push('\n');
    let mut buf = head.into_bytes();
    for t in 0..fit.n_frames {
        frame_time(&mut buf, fit, t);
        for (_, link) in links {
            match link.pose(t) {
                Some(p) => {
                    for k in 0..3 {
                        buf.push(b',');
                        push_fixed(&mut buf, p.origin[k], 6);
                    }
                    for i in 0..3 {
                        for j in 0..3 {
                            buf.push(b',');
                            push_fixed(&mut buf, p.rotation[(i, j)], 9);
                        }
                    }
                }
                None => buf.extend_from_slice(&[b','; 12]),
            }
        }
        buf.push(b'\n');
    }
    buf
}

fn frame_time(buf: &mut Vec<u8>, fit: &Fit, t: usize) {
    let _ = write!(Bytes(buf), "{}", fit.first_frame as u64 + t as u64);
    buf.push(b',');
    push_fixed(buf, fit.time_s(t), 6);
}

/// `fmt::Write` over a byte vector.
struct Bytes<'a>(&'a mut Vec<u8>);

impl std::fmt::Write for Bytes<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.0.extend_from_slice(s.as_bytes());
        Ok(())
    }
}

/// `angles.csv` of a fit without Step 3, as it was written: x-y-z angles of every link and
/// joint, degrees, 6 decimals.
fn oracle_angles(fit: &Fit) -> Vec<u8> {
    let mut head = String::from("frame,time_s");
    for name in fit
        .segments
        .iter()
        .map(|s| &s.name)
        .chain(fit.joints.iter().map(|j| &j.name))
    {
        for a in ["phi", "theta", "psi"] {
            let _ = write!(head, ",{name}_{a}");
        }
    }
    head.push('\n');
    let mut buf = head.into_bytes();
    let deg = 180.0 / std::f64::consts::PI;
    for t in 0..fit.n_frames {
        frame_time(&mut buf, fit, t);
        let segs = fit
            .segments
            .iter()
            .map(|s| s.link.pose(t).map(|p| p.rotation));
        let joints = fit.joints.iter().map(|j| {
            match (
                fit.segments[j.parent].link.pose(t),
                fit.segments[j.child].link.pose(t),
            ) {
                (Some(u), Some(l)) => Some(u.rotation.tr_mul(&l.rotation)),
                _ => None,
            }
        });
        for a in segs.chain(joints) {
            match a {
                Some(a) => {
                    let e = EulerAngles::of(&a, Sequence::Xyz);
                    for v in [e.phi, e.theta, e.psi] {
                        buf.push(b',');
                        push_fixed(&mut buf, v * deg, 6);
                    }
                }
                None => buf.extend_from_slice(b",,,"),
            }
        }
        buf.push(b'\n');
    }
    buf
}

/// A TRC file of computed trajectories (mm, 12 significant digits), as it was written.
fn oracle_trc(fit: &Fit, file_name: &str, labels: &[String], rows: &[Vec<[f64; 3]>]) -> Vec<u8> {
    let rate = fit.point_rate_hz;
    let n = fit.n_frames;
    let mut buf = Vec::new();
    buf.extend_from_slice(b"PathFileType\t4\t(X/Y/Z)\t");
    buf.extend_from_slice(file_name.as_bytes());
    buf.extend_from_slice(
        b"\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\t\
          OrigDataStartFrame\tOrigNumFrames\n",
    );
    for v in [rate, rate] {
        push_significant(&mut buf, v);
        buf.push(b'\t');
    }
    let _ = write!(Bytes(&mut buf), "{n}\t{}\tmm\t", labels.len());
    push_significant(&mut buf, rate);
    let _ = writeln!(Bytes(&mut buf), "\t{}\t{n}", fit.first_frame);
    buf.extend_from_slice(b"Frame#\tTime");
    for label in labels {
        buf.push(b'\t');
        buf.extend_from_slice(label.as_bytes());
        buf.extend_from_slice(b"\t\t");
    }
    buf.extend_from_slice(b"\n\t");
    for k in 1..=labels.len() {
        let _ = write!(Bytes(&mut buf), "\tX{k}\tY{k}\tZ{k}");
    }
    buf.extend_from_slice(b"\n\n");
    for (f, row) in rows.iter().enumerate() {
        let _ = write!(
            Bytes(&mut buf),
            "{}\t",
            u64::from(fit.first_frame) + f as u64
        );
        push_significant(&mut buf, f as f64 / rate);
        for p in row {
            if !(p[0].is_finite() && p[1].is_finite() && p[2].is_finite()) {
                buf.extend_from_slice(b"\t\t\t");
            } else {
                for c in p {
                    buf.push(b'\t');
                    push_significant(&mut buf, c * 1000.0);
                }
            }
        }
        buf.push(b'\n');
    }
    buf
}

fn xyz(p: Option<nalgebra::Vector3<f64>>) -> [f64; 3] {
    p.map_or([f64::NAN; 3], |p| [p.x, p.y, p.z])
}

/// Fits `req`, writes its output folder into `dir` and compares the four tables with the
/// oracle's.
fn check(label: &str, req: &FitRequest, dir: &Path) {
    let _ = std::fs::remove_dir_all(dir);
    let fitted = linkfit::pipeline::run(req).unwrap_or_else(|e| panic!("{label}: {e}"));
    linkfit::pipeline::write_outputs(dir, &fitted).unwrap();
    let fit = &fitted.fit;
    let links: Vec<(&str, &SegmentFrames)> = fit
        .segments
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let poses = fitted
                .kinematics
                .as_ref()
                .and_then(|k| k.segments.get(i))
                .map_or(&s.link, |k| &k.poses);
            (s.name.as_str(), poses)
        })
        .collect();
    let centres: Vec<Vec<[f64; 3]>> = (0..fit.n_frames)
        .map(|t| {
            fit.joints
                .iter()
                .map(|j| xyz(j.centres.get(t).copied().flatten()))
                .collect()
        })
        .collect();
    let vmarkers: Vec<Vec<[f64; 3]>> = (0..fit.n_frames)
        .map(|t| {
            fit.vmarkers
                .iter()
                .map(|v| xyz(v.position(&fit.segments[v.segment].link, t)))
                .collect()
        })
        .collect();
    let joint_names: Vec<String> = fit.joints.iter().map(|j| j.name.clone()).collect();
    let vmarker_labels: Vec<String> = fit.vmarkers.iter().map(|v| v.label.clone()).collect();
    let mut expected = vec![
        ("poses.csv", oracle_poses(fit, &links)),
        (
            "joint_centres.trc",
            oracle_trc(fit, "joint_centres.trc", &joint_names, &centres),
        ),
        (
            "vmarkers.trc",
            oracle_trc(fit, "vmarkers.trc", &vmarker_labels, &vmarkers),
        ),
    ];
    // Without Step 3, angles.csv is the links' and joints' tentative angles.
    if fitted.kinematics.is_none() {
        expected.push(("angles.csv", oracle_angles(fit)));
    }
    for (name, want) in expected {
        let got = std::fs::read(dir.join(name)).unwrap();
        assert!(want.len() > 1000, "{label} {name}: {} bytes", want.len());
        if got != want {
            let line = got
                .split(|&c| c == b'\n')
                .zip(want.split(|&c| c == b'\n'))
                .position(|(a, b)| a != b);
            panic!("{label} {name}: differs from the oracle's, first at line {line:?}");
        }
    }
}

fn request(trial: &Path, model: &str) -> FitRequest {
    FitRequest {
        trial: trial.display().to_string(),
        model: model.into(),
        ..FitRequest::default()
    }
}

#[test]
fn output_tables_are_those_of_the_plain_formatter() {
    let Some(qualisys) = common::need::data_file("ezc3d-testFiles/Qualisys.c3d") else {
        return;
    };
    let Some(movement) = common::need::data_file("pyCGM/SampleData/Test_Files/Movement_trial.c3d")
    else {
        return;
    };
    let tmp: PathBuf =
        std::env::temp_dir().join(format!("linkfit-output-digits-{}", std::process::id()));
    let cases = [
        ("Qualisys, Step 3", request(&qualisys, "paper-right-leg")),
        (
            "Qualisys, tentative cluster frames, ISB angles",
            FitRequest {
                frames: Some(FrameChoice::Cluster),
                tentative: true,
                angles: AngleSequence::Isb,
                ..request(&qualisys, "paper-right-leg")
            },
        ),
        (
            "Qualisys, global solver, filled and low-passed",
            FitRequest {
                solver: SolverChoice::Global,
                fill_gaps: Some(10),
                lowpass_hz: Some(6.0),
                tentative: true,
                ..request(&qualisys, "paper-right-leg")
            },
        ),
        (
            "Movement_trial, conventional model",
            request(&movement, "cgm1-lower-body"),
        ),
    ];
    for (k, (label, req)) in cases.iter().enumerate() {
        check(label, req, &tmp.join(k.to_string()));
    }
    std::fs::remove_dir_all(&tmp).ok();
}

/// A long simulated walk (gaps, noise, skin artefact), its rows many blocks of the writers'
/// parallel formatting: on one thread and on three, the tables are the oracle's, byte for byte.
#[test]
fn tables_of_a_long_fit_do_not_depend_on_the_threads() {
    let tmp: PathBuf =
        std::env::temp_dir().join(format!("linkfit-output-threads-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let sim = linkfit::simulate::simulate(&linkfit::simulate::SimOptions {
        frames: 23 * linkfit::io::rows::BLOCK_FRAMES + 7,
        artefact_m: 0.01,
        noise_sd_m: 0.001,
        gaps: 12,
        truth_per_frame: false,
        ..linkfit::simulate::SimOptions::default()
    })
    .unwrap();
    let trial = tmp.join("walk.c3d");
    linkfit::io::write_trial(&trial, &sim.trial).unwrap();
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            check(
                &format!("simulated walk on {threads} threads"),
                &FitRequest {
                    tentative: true,
                    ..request(&trial, "paper-right-leg")
                },
                &tmp.join(format!("out-{threads}")),
            )
        });
    }
    std::fs::remove_dir_all(&tmp).ok();
}
