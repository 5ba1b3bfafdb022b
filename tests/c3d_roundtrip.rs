//! C3D round trips: read → write → read is lossless (points within f32 precision, analog,
//! labels, rate, first frame, events, force platforms) on corpus files of several vendors and
//! processor types, and on a synthetic trial with more than 255 markers (LABELS2) built in
//! memory without parameters. The corpus part skips, saying so, when `../shared/data` is
//! absent.

mod common;

use std::path::{Path, PathBuf};

use linkfit::io::c3d;
use linkfit::trial::{Analog, AnalogChannel, Event, ForcePlatform, LengthUnit, Markers, Trial};
use nalgebra::Vector3;

fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("linkfit-c3d-rt-{}-{name}", std::process::id()))
}

/// Relative f32 precision of a value of magnitude `v` in the file's unit, in metres.
fn f32_tol(v: f64, to_m: f64) -> f64 {
    (v.abs() / to_m) * 1.2e-7 * to_m + 1e-12
}

fn assert_same(a: &Trial, b: &Trial, what: &str) {
    assert_eq!(a.markers.labels(), b.markers.labels(), "{what}: labels");
    assert_eq!(a.n_frames(), b.n_frames(), "{what}: frames");
    assert_eq!(a.first_frame, b.first_frame, "{what}: first frame");
    assert!(
        ((a.point_rate_hz - b.point_rate_hz) / a.point_rate_hz).abs() < 1e-7,
        "{what}: rate {} vs {}",
        a.point_rate_hz,
        b.point_rate_hz
    );
    assert_eq!(a.units, b.units, "{what}: units");
    let to_m = a.units.to_metres();
    for f in 0..a.n_frames() {
        for m in 0..a.markers.n_markers() {
            match (a.markers.get(f, m), b.markers.get(f, m)) {
                (None, None) => {}
                (Some(p), Some(q)) => {
                    for i in 0..3 {
                        assert!(
                            (p[i] - q[i]).abs() <= f32_tol(p[i], to_m),
                            "{what}: frame {f} marker {m}: {p:?} vs {q:?}"
                        );
                    }
                }
                (p, q) => panic!("{what}: frame {f} marker {m}: {p:?} vs {q:?}"),
            }
        }
    }
    match (&a.analog, &b.analog) {
        (None, None) => {}
        (Some(x), Some(y)) => {
            assert!(
                (x.rate_hz - y.rate_hz).abs() < 1e-6 * x.rate_hz,
                "{what}: analog rate"
            );
            assert_eq!(x.channels.len(), y.channels.len(), "{what}: channels");
            for (c, d) in x.channels.iter().zip(&y.channels) {
                assert_eq!(c.label, d.label, "{what}: channel label");
                assert_eq!(c.unit, d.unit, "{what}: channel unit");
                assert_eq!(c.values.len(), d.values.len(), "{what}: samples");
                for (u, v) in c.values.iter().zip(&d.values) {
                    assert!(
                        (u - v).abs() <= u.abs() * 1.2e-7 + 1e-30,
                        "{what}: {}: {u} vs {v}",
                        c.label
                    );
                }
            }
        }
        (x, y) => panic!("{what}: analog {:?} vs {:?}", x.is_some(), y.is_some()),
    }
    assert_eq!(a.events.len(), b.events.len(), "{what}: events");
    for (e, g) in a.events.iter().zip(&b.events) {
        assert_eq!((&e.label, &e.context), (&g.label, &g.context), "{what}");
        assert!((e.time_s - g.time_s).abs() < 1e-5, "{what}: {e:?} vs {g:?}");
    }
    assert_eq!(
        a.force_platforms.len(),
        b.force_platforms.len(),
        "{what}: force platforms"
    );
    for (p, q) in a.force_platforms.iter().zip(&b.force_platforms) {
        assert_eq!(p.kind, q.kind, "{what}");
        assert_eq!(p.channels, q.channels, "{what}");
        for (c, d) in p.corners.iter().flatten().zip(q.corners.iter().flatten()) {
            assert!((c - d).abs() <= f32_tol(*c, to_m), "{what}: corners");
        }
        for (c, d) in p.origin.iter().zip(&q.origin) {
            assert!((c - d).abs() <= f32_tol(*c, to_m), "{what}: origin");
        }
        match (&p.cal_matrix, &q.cal_matrix) {
            (Some(x), Some(y)) => {
                assert_eq!(x.len(), y.len(), "{what}: CAL_MATRIX");
                for (u, v) in x.iter().zip(y) {
                    assert!((u - v).abs() <= u.abs() * 1.2e-7, "{what}: CAL_MATRIX");
                }
            }
            (None, None) => {}
            (x, y) => panic!("{what}: CAL_MATRIX {x:?} vs {y:?}"),
        }
    }
}

fn round_trip(t: &Trial, name: &str) -> Trial {
    round_trip_with(t, None, name).0
}

/// Writes `t` with the parameter section `p` and reads it back with its parameters.
fn round_trip_with(t: &Trial, p: Option<&c3d::Parameters>, name: &str) -> (Trial, c3d::Parameters) {
    let out = temp_path(name);
    c3d::write_with_parameters(&out, t, p).unwrap();
    let back = c3d::read_with_parameters(&out).unwrap();
    std::fs::remove_file(&out).unwrap();
    back
}

#[test]
fn corpus_files_round_trip() {
    let Some(dir) = common::need::data_dir() else {
        return;
    };
    for rel in [
        "ezc3d-testFiles/Qualisys.c3d", // Qualisys, float, 2 plates
        "BTKData/Input/C3DSamples/PiG/PiG_Motion-FlatFoot-Full.c3d", // Vicon, 1-D EVENT:TIMES
        "BTKData/Input/C3DSamples/c3d.org/sample02/DEC_INT.C3D", // DEC, integer
        "BTKData/Input/C3DSamples/c3d.org/sample02/Dec_real.c3d", // DEC, float
        "BTKData/Input/C3DSamples/c3d.org/sample02/sgi_int.c3d", // SGI, integer
        "BTKData/Input/C3DSamples/c3d.org/sample01/Eb015sr.c3d", // SGI, float, header events
        "ezc3d-testFiles/Kistler.c3d",  // analog only
        "kineticstoolkit/data/c3d_test_suite/others/many_analogs.c3d", // 922 channels
        "c3dio/tests/c3d_org_samples/sample_27/kyowadengyo.c3d", // header/parameters disagree
        "kineticstoolkit/data/walk.c3d",
    ] {
        let path = dir.join(rel);
        let (a, pa) = c3d::read_with_parameters(&path).unwrap();
        let (b, pb) = round_trip_with(&a, Some(&pa), path.file_name().unwrap().to_str().unwrap());
        assert_same(&a, &b, rel);
        // Parameters that do not describe the data are preserved.
        for g in &pa.groups {
            if g.name.is_empty() {
                continue;
            }
            assert!(
                pb.group(&g.name).is_some() || g.name == "EVENT",
                "{rel}: group {}",
                g.name
            );
        }
        if let Some(s) = pa.get_strings("MANUFACTURER", "COMPANY") {
            assert_eq!(pb.get_strings("MANUFACTURER", "COMPANY"), Some(s), "{rel}");
        }
        // And the rewritten file is itself self-consistent: a second round trip is identical.
        let c = round_trip(&b, "second.c3d");
        assert_same(&b, &c, rel);
    }
}

/// A trial made in memory: 300 markers (LABELS2), 37 frames with a gap pattern, 3 analog
/// channels at 4 samples per frame, 2 events, 1 force platform.
fn synthetic() -> Trial {
    let n_markers = 300;
    let n_frames = 37;
    let labels: Vec<String> = (0..n_markers).map(|i| format!("Marker_{i:03}")).collect();
    let samples = (0..n_frames).flat_map(|f| {
        (0..n_markers).map(move |m| {
            ((f + m) % 7 != 0).then(|| {
                Vector3::new(
                    0.001 * m as f64 + 0.123456,
                    -1.5 + 0.01 * f as f64,
                    0.25 * ((f * m) as f64).sin(),
                )
            })
        })
    });
    let markers = Markers::from_samples(labels, n_frames, samples).unwrap();
    let mut t = Trial::from_markers(markers, 120.0);
    t.first_frame = 70_000; // beyond the header's 16 bits
    t.analog = Some(Analog {
        rate_hz: 480.0,
        channels: (0..3)
            .map(|c| AnalogChannel {
                label: format!("EMG{c}"),
                unit: "V".into(),
                description: String::new(),
                values: (0..n_frames * 4)
                    .map(|i| (i as f64 * 0.37 + c as f64).cos() * 1e-3)
                    .collect(),
            })
            .collect(),
    });
    t.events = vec![
        Event {
            label: "Foot Strike".into(),
            context: "Left".into(),
            time_s: 0.1,
        },
        Event {
            label: "Foot Off".into(),
            context: "Right".into(),
            time_s: 75.25,
        },
    ];
    t.force_platforms = vec![ForcePlatform {
        kind: 2,
        corners: [
            [0.6, 0.4, 0.0],
            [0.0, 0.4, 0.0],
            [0.0, 0.0, 0.0],
            [0.6, 0.0, 0.0],
        ],
        origin: [0.0, 0.0, -0.04],
        channels: vec![Some(0), Some(1), Some(2), None, None, None],
        cal_matrix: None,
        zero: None,
    }];
    t
}

#[test]
fn synthetic_trial_with_labels2_round_trips() {
    let t = synthetic();
    let (back, ps) = round_trip_with(&t, None, "synthetic.c3d");
    assert_same(&t, &back, "synthetic");
    assert_eq!(ps.get_strings("POINT", "LABELS").unwrap().len(), 255);
    assert_eq!(ps.get_strings("POINT", "LABELS2").unwrap().len(), 45);
    assert_eq!(ps.get_count("POINT", "USED"), Some(300));
    // The missing samples are written as residual -1.
    assert_eq!(back.markers.valid_frames(0), t.markers.valid_frames(0));
    // Points pushed later (computed points) are written too.
    let mut more = back.clone();
    let extra: Vec<Option<Vector3<f64>>> = (0..more.n_frames())
        .map(|f| Some(Vector3::new(f as f64, 0.0, 1.0)))
        .collect();
    more.markers.push_marker("HJC".into(), &extra).unwrap();
    let again = round_trip(&more, "pushed.c3d");
    assert_same(&more, &again, "pushed marker");
    assert_eq!(again.markers.index_of("HJC"), Some(300));
}

#[test]
fn other_units_are_written_in_the_trials_unit() {
    let mut t = synthetic();
    t.units = LengthUnit::M;
    let bytes = c3d::to_bytes(&t, None).unwrap();
    let back = c3d::read_bytes(&bytes, Path::new("m.c3d")).unwrap();
    assert_eq!(back.units, LengthUnit::M);
    assert_same(&t, &back, "metres");
}

#[test]
fn unwritable_trials_are_errors() {
    let mut t = synthetic();
    t.analog.as_mut().unwrap().rate_hz = 500.0; // not a multiple of 120 Hz
    let e = c3d::write(&temp_path("bad.c3d"), &t).unwrap_err();
    assert!(e.to_string().contains("bad.c3d"), "{e}");
    assert!(!temp_path("bad.c3d").exists());
    let mut t = synthetic();
    t.point_rate_hz = 0.0;
    assert!(c3d::to_bytes(&t, None).is_err());
}

/// A trial large enough (19 MB of point data) that the reader decodes it in parallel: every
/// sample, present or missing, comes back where it was.
#[test]
fn large_trial_decoded_in_parallel_round_trips() {
    use nalgebra::Vector3;
    let (n_markers, n_frames) = (40, 30_000);
    let labels: Vec<String> = (0..n_markers).map(|i| format!("M{i}")).collect();
    let samples = (0..n_frames * n_markers).map(|k| {
        let (f, m) = (k / n_markers, k % n_markers);
        // Every 97th sample missing; values distinct per frame and marker.
        (k % 97 != 0).then(|| {
            let t = f as f64 / 300.0;
            Vector3::new(t + m as f64 * 0.01, (t * 3.0).sin() + 1.0, m as f64 * 0.02)
        })
    });
    let markers = linkfit::Markers::from_samples(labels, n_frames, samples).unwrap();
    let trial = linkfit::Trial::from_markers(markers, 300.0);
    let dir = std::env::temp_dir().join(format!("linkfit-c3d-large-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("large.c3d");
    linkfit::io::c3d::write(&path, &trial).unwrap();
    let back = linkfit::io::c3d::read(&path).unwrap();
    assert_eq!(back.n_frames(), n_frames);
    for f in (0..n_frames).step_by(7) {
        for m in 0..n_markers {
            match (trial.markers.get(f, m), back.markers.get(f, m)) {
                (None, None) => {}
                // Float storage: f32 precision, relative.
                (Some(a), Some(b)) => {
                    assert!(
                        (a - b).norm() <= 1e-7 * a.norm().max(1.0),
                        "frame {f} marker {m}"
                    )
                }
                (a, b) => panic!("frame {f} marker {m}: {a:?} came back as {b:?}"),
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
