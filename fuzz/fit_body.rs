//! The body of the `fit` fuzz target: the whole pipeline after reading — label renaming,
//! conditioning, static calibration, Steps 1–3, v-markers, every output table, the exports, the
//! report page and the skin-motion analysis with its ranking — on a trial built from the fuzzer's
//! bytes. Shared by `fuzz_targets/fit.rs` (cargo-fuzz, coverage-guided) and by the in-suite loop
//! of `tests/fuzz_fit.rs` (`cargo test`, fixed seeds), so both run exactly this code.
//!
//! The bytes are not read as a file (the reader targets do that) but as edits of a plausible
//! trial, so that the fuzzer reaches the degenerate geometry the readers never produce:
//! - byte 0: the model (the paper's triads, its clusters, clusters with static landmarks, both
//!   legs); byte 1: options (cluster frames, ISB angles, tentative frames, gap filling, a low-pass
//!   cut-off, a static trial, the skin analysis); byte 2: frames (1–48); byte 3: the point rate
//!   and the cut-off, from lists that include 0, negative, NaN and extreme values;
//! - then 4-byte edits `(op, frame, marker, arg)`: a sample missing, moved onto another marker
//!   (coincident), onto the midpoint of two (collinear), set to a special value (0, ±1, 1e9,
//!   1e30, subnormals, 1e300, NaN, ∞ …), frozen at frame 0, a frame scaled or the whole trial
//!   offset, two markers swapped, a marker missing in every frame.
//!
//! A finding is a panic, a non-finite number in an output, a posture that is not a rotation, or
//! an error with an empty message. Anything else — a result or a clear error — is fine.

use std::sync::OnceLock;

use linkfit::estimate::{FrameChoice, Pose};
use linkfit::pipeline::{AngleSequence, FitRequest};
use linkfit::{Markers, Model, Trial};

/// Values that break arithmetic: zero, units, exact binary fractions, the extremes of f64.
const SPECIAL: [f64; 20] = [
    0.0,
    1.0,
    -1.0,
    0.0625,
    1e-3,
    1e9,
    -1e9,
    1e30,
    1e-310,
    5e-324,
    1e300,
    f64::MAX,
    f64::MIN_POSITIVE,
    1.5,
    0.1,
    f64::NAN,
    f64::INFINITY,
    -0.0,
    1e12,
    1e-12,
];

const RATES: [f64; 8] = [100.0, 100.0, 300.0, 1e-3, 1e9, 0.0, -50.0, f64::NAN];
const CUTOFFS: [f64; 8] = [6.0, 6.0, 20.0, 1e-9, 49.0, 0.0, -1.0, f64::NAN];

/// The models of byte 0.
fn models() -> &'static [Model; 4] {
    static MODELS: OnceLock<[Model; 4]> = OnceLock::new();
    MODELS.get_or_init(|| {
        let get = |n: &str| linkfit::model::load(n).unwrap();
        let landmarks = linkfit::model::builtin::source("paper-right-leg")
            .unwrap()
            .replace(
                r#"markers = ["TT", "HF", "LM", "MM"]
frame = { triad = ["TT", "LM", "MM"] }"#,
                r#"markers = ["TT", "HF", "LM"]
landmarks = ["MM"]
frame = "cluster""#,
            );
        let landmarks =
            linkfit::model::from_toml_str(&landmarks, std::path::Path::new("landmarks.toml"))
                .unwrap();
        [
            get("paper-right-leg"),
            get("paper-right-leg-cluster"),
            landmarks,
            get("paper-lower-body"),
        ]
    })
}

/// A simulated walk (48 frames, 100 Hz) with every marker any of the models names: the paper's
/// right leg, and the left leg mirrored across the sagittal plane under the left names.
fn base() -> &'static (Vec<String>, Vec<[f64; 3]>) {
    static BASE: OnceLock<(Vec<String>, Vec<[f64; 3]>)> = OnceLock::new();
    BASE.get_or_init(|| {
        let s = linkfit::simulate::simulate(&linkfit::simulate::SimOptions {
            frames: 48,
            rate_hz: 100.0,
            noise_sd_m: 0.0005,
            seed: 9,
            truth_per_frame: false,
            ..Default::default()
        })
        .unwrap();
        let t = &s.trial;
        let mut labels: Vec<String> = t.markers.labels().to_vec();
        let mut wanted: Vec<String> = Vec::new();
        for m in models().iter() {
            for seg in &m.segments {
                for name in seg.markers.iter().chain(&seg.landmarks) {
                    if !labels.contains(name) && !wanted.contains(name) {
                        wanted.push(name.clone());
                    }
                }
            }
        }
        // `r-X` is the right leg's `X`; `l-X` is it mirrored across the pelvis's sagittal plane.
        let twin = |name: &str| {
            let (bare, mirror) = match (name.strip_prefix("r-"), name.strip_prefix("l-")) {
                (Some(b), _) => (b, false),
                (_, Some(b)) => (b, true),
                _ => (name, false),
            };
            let k = labels
                .iter()
                .position(|l| l == bare || l.strip_prefix("r-") == Some(bare))?;
            Some((k, mirror))
        };
        let twins: Vec<Option<(usize, bool)>> = wanted.iter().map(|w| twin(w)).collect();
        let (ra, la) = (
            labels.iter().position(|l| l == "r-ASIS").unwrap(),
            labels.iter().position(|l| l == "l-ASIS").unwrap(),
        );
        labels.extend(wanted);
        let n0 = t.markers.n_markers();
        let mut xyz = Vec::with_capacity(labels.len() * t.n_frames());
        for f in 0..t.n_frames() {
            let row = &t.markers.raw_metres()[f * n0..(f + 1) * n0];
            xyz.extend_from_slice(row);
            let yc = (row[ra][1] + row[la][1]) / 2.0;
            for tw in &twins {
                xyz.push(match *tw {
                    Some((k, true)) => [row[k][0], 2.0 * yc - row[k][1], row[k][2]],
                    Some((k, false)) => row[k],
                    None => [0.1, 0.2 + 0.01 * f as f64, 0.9],
                });
            }
        }
        (labels, xyz)
    })
}

/// What one input did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Fitted, and every output was written and checked.
    Fitted,
    /// A clear error.
    Refused,
}

/// Runs the pipeline on the trial `data` describes; panics on a finding.
pub fn run(data: &[u8]) -> Outcome {
    let byte = |i: usize| data.get(i).copied().unwrap_or(0);
    let model = models()[byte(0) as usize % 4].clone();
    let flags = byte(1);
    let frames = 1 + byte(2) as usize % 48;
    let rate = RATES[byte(3) as usize % RATES.len()];
    let cutoff = CUTOFFS[(byte(3) >> 3) as usize % CUTOFFS.len()];
    let (labels, xyz) = base();
    let n = labels.len();
    let mut raw: Vec<[f64; 3]> = xyz[..frames * n].to_vec();
    for e in data.get(4..).unwrap_or(&[]).chunks_exact(4) {
        let (op, f, m, arg) = (e[0], e[1] as usize % frames, e[2] as usize % n, e[3]);
        let other = arg as usize % n;
        let special = SPECIAL[arg as usize % SPECIAL.len()];
        match op % 10 {
            0 => raw[f * n + m] = [f64::NAN; 3],
            1 => raw[f * n + m] = raw[f * n + other],
            2 => raw[f * n + m] = [special; 3],
            3 => raw[f * n + m][(op as usize >> 4) % 3] = special,
            4 => {
                let (a, b) = (raw[f * n + other], raw[f * n + (other + 1) % n]);
                raw[f * n + m] = [0, 1, 2].map(|k| (a[k] + b[k]) / 2.0);
            }
            5 => raw[f * n + m] = raw[m],
            6 => {
                for p in &mut raw[f * n..(f + 1) * n] {
                    *p = p.map(|v| v * special);
                }
            }
            7 => {
                for p in raw.iter_mut() {
                    p[(op as usize >> 4) % 3] += special;
                }
            }
            8 => raw.swap(f * n + m, f * n + other),
            _ => {
                for t in 0..frames {
                    raw[t * n + m] = [f64::NAN; 3];
                }
            }
        }
    }
    let mut trial = Trial::from_markers(
        Markers::from_raw_metres(labels.clone(), frames, raw).unwrap(),
        rate,
    );
    trial.source = "fuzz.trc".into();
    let static_trial = (flags & 0x20 != 0 || byte(0) % 4 == 2).then(|| {
        let mut s = trial.clone();
        s.source = "fuzz-static.trc".into();
        s
    });
    let req = FitRequest {
        frames: (flags & 1 != 0).then_some(FrameChoice::Cluster),
        angles: if flags & 2 != 0 {
            AngleSequence::Isb
        } else {
            AngleSequence::Xyz
        },
        tentative: flags & 4 != 0,
        fill_gaps: (flags & 8 != 0).then_some(5),
        lowpass_hz: (flags & 0x10 != 0).then_some(cutoff),
        static_trial: static_trial.as_ref().map(|_| "fuzz-static.trc".to_string()),
        ..FitRequest::new("fuzz.trc", model.name.clone())
    };
    direct(&trial, &model, req.frames);
    let fitted = match linkfit::pipeline::run_trial(&req, model, None, trial, static_trial) {
        Ok(f) => f,
        Err(e) => {
            if std::env::var_os("LINKFIT_FUZZ_VERBOSE").is_some() {
                eprintln!("refused: {e}");
            }
            assert!(
                !e.to_string().trim().is_empty(),
                "an error without a message"
            );
            return Outcome::Refused;
        }
    };
    check_fit(&fitted.fit);
    write_and_check(&fitted, flags);
    Outcome::Fitted
}

/// The estimation core on its own, without the pipeline's checks of rate and range: no panic on
/// any input, and finite results whenever the rate and the coordinates are in range.
fn direct(trial: &Trial, model: &Model, frames: Option<FrameChoice>) {
    let mut t = trial.clone();
    if linkfit::model::labels::apply(&mut t, model, None).is_err() {
        return;
    }
    let in_range = t.point_rate_hz.is_finite()
        && t.point_rate_hz > 0.0
        && t.markers.raw_metres().iter().all(|p| {
            p.iter()
                .all(|v| v.is_nan() || v.abs() <= linkfit::pipeline::MAX_COORDINATE_M)
        });
    let opts = linkfit::estimate::FitOptions {
        frames,
        ..Default::default()
    };
    if let Ok(fit) = linkfit::estimate::fit(&t, model, &opts) {
        if in_range {
            check_fit(&fit);
        }
        let _ = linkfit::estimate::anatomical_kinematics(&t, model, &fit, &Default::default());
    }
    if let Ok(cal) = linkfit::estimate::calibrate(&t, model) {
        let _ = cal.reconstruct(&mut t, &Default::default());
    }
}

fn finite(v: &nalgebra::Vector3<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

fn check_pose(what: &str, p: &Pose) {
    assert!(finite(&p.origin), "{what}: origin {}", p.origin);
    let r = &p.rotation;
    let err = (r.transpose() * r - nalgebra::Matrix3::identity()).amax();
    assert!(
        err < 1e-6 && (r.determinant() - 1.0).abs() < 1e-6,
        "{what}: posture is not a rotation: {r}"
    );
}

/// Every number of the fit is finite and every posture a rotation.
fn check_fit(fit: &linkfit::estimate::Fit) {
    for s in &fit.segments {
        assert_eq!(s.link.poses.len(), fit.n_frames, "{}: poses", s.name);
        for p in s.link.poses.iter().flatten() {
            check_pose(&s.name, p);
        }
        if let Some(l) = s.length_m {
            assert!(l.is_finite(), "{}: length {l}", s.name);
        }
    }
    for j in &fit.joints {
        let sol = &j.solution;
        assert!(
            finite(&sol.r_parent) && finite(&sol.r_child) && sol.residual_rms_m.is_finite(),
            "joint {}: {sol:?}",
            j.name
        );
        assert!(
            sol.singular_values.iter().all(|v| v.is_finite()),
            "joint {}",
            j.name
        );
        for c in j.centres.iter().flatten() {
            assert!(finite(c), "joint {}: centre {c}", j.name);
        }
    }
    for v in &fit.vmarkers {
        if let Some(l) = &v.local {
            assert!(finite(l), "v-marker {}: {l}", v.label);
        }
        let s = &v.stats;
        assert!(
            [s.mean_m, s.variance_m2, s.sd_m, s.rms_m, s.max_m]
                .iter()
                .all(|x| x.is_finite()),
            "v-marker {}: {s:?}",
            v.label
        );
    }
}

/// A non-finite token in text output (`NaN` is allowed only where `nan_ok`).
fn scan(what: &str, text: &[u8], nan_ok: bool) {
    let text = String::from_utf8_lossy(text);
    for tok in text.split(|c: char| c == ',' || c == '\t' || c.is_whitespace() || c == '"') {
        let t = tok.to_ascii_lowercase();
        let bad = matches!(
            t.as_str(),
            "inf" | "-inf" | "+inf" | "infinity" | "-infinity"
        ) || (t == "nan" && !nan_ok);
        if bad {
            let line = text.lines().find(|l| l.contains(tok)).unwrap_or("");
            panic!("{what}: {tok:?} in {:?}", &line[..line.len().min(300)]);
        }
    }
}

fn write_and_check(f: &linkfit::pipeline::Fitted, flags: u8) {
    let fit = &f.fit;
    let mut buf = Vec::new();
    let summary = serde_json::to_vec(&linkfit::output::summary_json(fit)).unwrap();
    scan("summary.json", &summary, false);
    match &f.kinematics {
        Some(k) => {
            let view = linkfit::output::fit_with_kinematic_poses(fit, k);
            for s in &view.segments {
                for p in s.link.poses.iter().flatten() {
                    check_pose(&format!("anatomical {}", s.name), p);
                }
            }
            linkfit::output::poses_csv(&view, &mut buf).unwrap();
            scan("poses.csv", &buf, false);
            buf.clear();
            linkfit::output::kinematics_angles_csv(fit, k, &mut buf).unwrap();
            scan("angles.csv", &buf, false);
            let step3 = serde_json::to_vec(&linkfit::output::step3_json(k)).unwrap();
            scan("step3", &step3, false);
        }
        None => {
            linkfit::output::poses_csv(fit, &mut buf).unwrap();
            scan("poses.csv", &buf, false);
            buf.clear();
            linkfit::output::angles_csv(fit, &mut buf).unwrap();
            scan("angles.csv", &buf, false);
        }
    }
    for t in [
        linkfit::output::joint_centre_trial(fit),
        linkfit::output::vmarker_trial(fit),
    ] {
        let t = t.unwrap();
        buf.clear();
        // A trial that cannot be written (a bad rate) is an error of the writer, not a finding.
        if linkfit::io::trc::write_to(&mut buf, &t, "fuzz.trc").is_ok() {
            scan("trc", &buf, false);
        }
    }
    buf.clear();
    linkfit::export::mot::write_to(&mut buf, fit, f.kinematics.as_ref()).unwrap();
    // angles.mot writes a missing angle as NaN, OpenSim's missing value.
    scan("angles.mot", &buf, true);
    buf.clear();
    if linkfit::export::bvh::write_to(&mut buf, fit, &Default::default()).is_ok() {
        scan("fit.bvh", &buf, false);
    }
    let mut data = linkfit::report::ReportData::from_fitted(f);
    if flags & 0x40 != 0 {
        let segment = f.model.segments[usize::from(flags >> 7)].name.clone();
        let opts = linkfit::skin::SkinOptions::default();
        if let Ok(a) = linkfit::skin::analyse_fitted(f, &segment, None, &opts) {
            data.skin = Some(linkfit::skin::output::report_grid(&a));
            buf.clear();
            linkfit::skin::output::write_csv(&mut buf, &a).unwrap();
            scan("skin.csv", &buf, false);
            scan(
                "skin.svg",
                linkfit::skin::svg::skin_svg(&a).as_bytes(),
                false,
            );
            let locals = linkfit::skin::local_frames(&f.model, f.kinematics.as_ref());
            if let Ok(r) =
                linkfit::skin::rank_model(&f.trial, &f.model, &locals, &Default::default())
            {
                let j = serde_json::to_vec(&linkfit::skin::output::summary_json(&a, &r)).unwrap();
                scan("skin.json", &j, false);
            }
        }
    }
    let html = linkfit::report::render_html(&data);
    let open = "<script type=\"application/json\" id=\"replay-data\">";
    let start = html.find(open).expect("the report has its replay data") + open.len();
    let end = start + html[start..].find("</script>").expect("closed replay data");
    serde_json::from_str::<serde_json::Value>(&html[start..end])
        .unwrap_or_else(|e| panic!("report replay data is not JSON: {e}"));
}
