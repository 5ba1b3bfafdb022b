//! Gait cycles pooled per subject folder in a batch: sample_26's five walks (c3d.org, the
//! clusters model with its standing trial) into one report and `batch.json`'s `subjects`, whose
//! means and SDs are recomputed here from the five trials' own `cycles.json`.

mod common;

use std::process::Command;

use serde_json::Value;

fn mean_sd(v: &[f64]) -> (f64, Option<f64>) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.len() > 1)
        .then(|| (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt());
    (m, sd)
}

#[test]
fn sample_26_walks_pooled_into_one_report() {
    let Some(dir) = common::need::data_file("c3dio/tests/c3d_org_samples/sample_26") else {
        return;
    };
    let walks: Vec<String> = (1..=5)
        .map(|i| {
            dir.join(format!("Walking_Hybrid_1_{i}.c3d"))
                .display()
                .to_string()
        })
        .collect();
    let out = std::env::temp_dir().join(format!("linkfit-cycles-batch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/models/sample26-lower-body.toml");
    let stat = dir.join("Standing_Hybrid_1.c3d");
    let mut args: Vec<String> = vec!["fit".into()];
    args.extend(walks.iter().cloned());
    for a in [
        "--model",
        model.to_str().unwrap(),
        "--static",
        stat.to_str().unwrap(),
        "--cluster-tolerance-mm",
        "20",
        "--fill-gaps",
        "10",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ] {
        args.push(a.into());
    }
    let run = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(&args)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(stdout.contains("pooled: 5 trials"), "{stdout}");
    let batch: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("batch.json")).unwrap()).unwrap();
    let subjects = batch["subjects"].as_array().unwrap();
    assert_eq!(subjects.len(), 1, "{subjects:?}");
    let s = &subjects[0];
    assert_eq!(s["trials"].as_array().unwrap().len(), 5);
    // The pooled means, recomputed from every trial's cycles.
    for side in ["right", "left"] {
        let mut per_param: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
        let mut n = 0;
        for i in 1..=5 {
            let c: Value = serde_json::from_str(
                &std::fs::read_to_string(out.join(format!("Walking_Hybrid_1_{i}/cycles.json")))
                    .unwrap(),
            )
            .unwrap();
            for cy in c[side]["cycles"].as_array().unwrap() {
                n += 1;
                for k in [
                    "stride_time_s",
                    "stride_length_m",
                    "speed_m_s",
                    "stance_percent",
                ] {
                    if let Some(x) = cy[k].as_f64() {
                        per_param.entry(k.into()).or_default().push(x);
                    }
                }
            }
        }
        assert_eq!(s[side]["cycles"].as_u64().unwrap() as usize, n, "{side}");
        for (k, v) in &per_param {
            let (m, sd) = mean_sd(v);
            let got = s[side]["mean"][k].as_f64().unwrap();
            assert!(
                (got - m).abs() < 1e-9 * m.abs().max(1.0),
                "{side} {k}: {got} vs {m}"
            );
            match sd {
                Some(sd) => assert!((s[side]["sd"][k].as_f64().unwrap() - sd).abs() < 1e-9),
                None => assert!(s[side]["sd"][k].is_null()),
            }
            eprintln!(
                "sample_26 pooled, {side}, {k}: {m:.3}{} over {} cycles",
                sd.map(|s| format!(" ± {s:.3}")).unwrap_or_default(),
                v.len()
            );
        }
    }
    let right = s["right"]["cycles"].as_u64().unwrap();
    assert!(right >= 5, "{right} right cycles");
    // Walking speed 1.5-1.7 m/s and 1.5-1.65 m strides (the single-trial figures in the README).
    let v = s["right"]["mean"]["speed_m_s"].as_f64().unwrap();
    assert!((1.5..1.7).contains(&v), "{v}");
    let report = std::fs::read_to_string(s["report"].as_str().unwrap()).unwrap();
    assert!(report.contains("5 walks pooled"));
    assert!(report.contains("id=\"gait\""));
    assert_eq!(
        report.matches("<svg class=\"plot\"").count(),
        9,
        "nine joint-plane plots"
    );
    assert!(report.contains("class=\"band\""));
    let _ = std::fs::remove_dir_all(&out);
}
