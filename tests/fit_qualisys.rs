//! The fit of the paper's right-leg model on the real `ezc3d-testFiles/Qualisys.c3d` walk
//! (IOR labels, renamed automatically).

mod common;

use linkfit::estimate::{fit, FitOptions, FrameChoice};
use linkfit::model::{builtin, labels};
use nalgebra::Vector3;

#[test]
fn qualisys_walk_fits_with_anatomical_centres() {
    let Some(path) = common::need::data_file("ezc3d-testFiles/Qualisys.c3d") else {
        return;
    };
    let mut trial = linkfit::io::read_trial(&path).unwrap();
    let model = builtin::paper_right_leg();
    labels::apply(&mut trial, &model, None).unwrap();
    for frames in [None, Some(FrameChoice::Cluster)] {
        let opts = FitOptions {
            frames,
            ..FitOptions::default()
        };
        let f = fit(&trial, &model, &opts).unwrap();
        let method = frames.map_or("triad", |c| c.as_str());
        assert_eq!(f.n_frames, 340);
        for s in &f.segments {
            assert_eq!(s.link.present(), 340, "{}", s.name);
        }
        let p = |name: &str, t: usize| {
            linkfit::estimate::fit::marker_position(&trial, name, t).unwrap()
        };
        // Knee centre within a few cm of mid(LE, ME).
        let knee = &f.joints[1];
        let knee_d: Vec<f64> = (0..340)
            .map(|t| (knee.centres[t].unwrap() - (p("LE", t) + p("ME", t)) / 2.0).norm())
            .collect();
        let knee_mean = knee_d.iter().sum::<f64>() / 340.0;
        // Hip: Harrington et al. 2007 in a pelvis frame built from the markers of each frame
        // (origin mid-ASIS, z to the right ASIS, x anterior, y up).
        let mut hip_local = Vector3::zeros();
        let mut harrington = Vector3::zeros();
        for t in 0..340 {
            let (ra, la, rp, lp) = (
                p("r-ASIS", t),
                p("l-ASIS", t),
                p("r-PSIS", t),
                p("l-PSIS", t),
            );
            let o = (ra + la) / 2.0;
            let z = (ra - la).normalize();
            let back = o - (rp + lp) / 2.0;
            let x = (back - z * z.dot(&back)).normalize();
            let y = z.cross(&x);
            let h = f.joints[0].centres[t].unwrap() - ra;
            hip_local += Vector3::new(x.dot(&h), y.dot(&h), z.dot(&h));
            let pw = (ra - la).norm() * 1e3;
            let pd = back.norm() * 1e3;
            // From mid-ASIS (mm): x = -0.24 PD - 9.9, y = -0.30 PW - 10.9, z = 0.33 PW + 7.3;
            // relative to the right ASIS subtract (0, 0, PW / 2).
            harrington += Vector3::new(
                -0.24 * pd - 9.9,
                -0.30 * pw - 10.9,
                0.33 * pw + 7.3 - pw / 2.0,
            ) * 1e-3;
        }
        hip_local /= 340.0;
        harrington /= 340.0;
        println!(
            "Qualisys {method}: knee centre {:.1} mm from mid(LE, ME) (mean)",
            knee_mean * 1e3
        );
        println!(
            "Qualisys {method}: hip from r-ASIS (cm; x anterior, y up, z right): fit ({:.1}, {:.1}, {:.1}), Harrington ({:.1}, {:.1}, {:.1})",
            hip_local.x * 100.0, hip_local.y * 100.0, hip_local.z * 100.0,
            harrington.x * 100.0, harrington.y * 100.0, harrington.z * 100.0
        );
        for j in &f.joints {
            println!("Qualisys {method}: {} residual {:.2} mm, condition {:.0?}, frames {}, undetermined {}", j.name, j.solution.residual_rms_m * 1e3, j.solution.condition, j.solution.frames_used, j.solution.undetermined.is_some());
        }
        for s in &f.segments {
            if let Some(l) = s.length_m {
                println!("Qualisys {method}: {} length {:.1} cm", s.name, l * 100.0);
            }
        }
        for v in &f.vmarkers {
            if ["GT", "TT", "MTP2"].contains(&v.label.as_str()) {
                println!("Qualisys {method}: v-marker {} {:.3} ± {:.3} cm (mean ± variance, cm²), SD {:.3} cm", v.label, v.stats.mean_m * 100.0, v.stats.variance_m2 * 1e4, v.stats.sd_m * 100.0);
            }
        }
        for w in &f.warnings {
            println!("Qualisys {method}: warning: {w}");
        }
        assert!(knee_mean < 0.04, "{knee_mean}");
        // A 1.7-s walk moves the hip mostly in flexion: when the fit says the hip is weakly
        // determined (it must say so), allow more; the paper's triad lands within 4 cm.
        let weak_hip = f.warnings.iter().any(|w| {
            matches!(w, linkfit::estimate::Warning::WeaklyDetermined { joint, .. } if joint == "hip")
        });
        let tol = if method == "triad" || !weak_hip {
            0.04
        } else {
            0.08
        };
        assert!(
            (hip_local - harrington).norm() < tol,
            "{hip_local:?} vs {harrington:?}"
        );
        let thigh = f.segments[1].length_m.unwrap();
        assert!((0.30..0.50).contains(&thigh), "{thigh}");
        for v in &f.vmarkers {
            assert!(v.stats.mean_m < 0.03, "{} {}", v.label, v.stats.mean_m);
        }
    }
}
