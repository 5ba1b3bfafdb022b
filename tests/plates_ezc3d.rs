//! Force-platform decoding against ezc3d (pyomeca, the C3D library most labs' Python tools use):
//! per analog sample, the ground reaction force, its moment about the plate's surface centre and
//! the centre of pressure, on corpus files of types 2, 3 and 4. Skipped, with a message, where
//! Python or its `ezc3d` package is absent (`pip install ezc3d`; `.ci/run` installs it; the
//! interpreter is `LINKFIT_PYTHON`, default `python3`).
//!
//! Known differences, checked as such: ezc3d subtracts no baseline (linkfit is compared with
//! its baseline off), and for a type-3 platform whose `ORIGIN` z is positive ezc3d negates a and
//! b with az0, which mirrors its centre of pressure through the plate centre (c3dio sample_26:
//! linkfit's is under the foot, ezc3d's is not); the forces still agree there.

mod common;

use std::path::PathBuf;
use std::process::Command;

use linkfit::dynamics::plates::plate_samples;

const SCRIPT: &str = r#"
import json, sys
import ezc3d
out = []
for path in sys.argv[1:]:
    c = ezc3d.c3d(path, extract_forceplat_data=True)
    plates = []
    for p in c['data']['platform']:
        step = 5
        pick = lambda a: [[(float(x) if x == x else None) for x in row[::step]] for row in a]
        plates.append({'step': step, 'n': int(p['force'].shape[1]), 'force': pick(p['force']),
                       'moment': pick(p['moment']), 'cop': pick(p['center_of_pressure']),
                       'unit_moment': p['unit_moment'], 'unit_position': p['unit_position']})
    out.append(plates)
print(json.dumps(out))
"#;

/// (file, mirrored type-3 COP expected).
const FILES: [(&str, bool); 7] = [
    ("ezc3d-testFiles/Qualisys.c3d", false),
    (
        "BTKData/Input/C3DSamples/c3d.org/sample10/TYPE-2.C3D",
        false,
    ),
    (
        "BTKData/Input/C3DSamples/c3d.org/sample10/TYPE-4.C3D",
        false,
    ),
    ("BTKData/Input/C3DSamples/others/Gait.c3d", false),
    (
        "BTKData/Input/C3DSamples/others/ADemo1_rewrite_c3d_pc_float.c3d",
        false,
    ),
    ("kineticstoolkit/data/walk.c3d", false),
    (
        "c3dio/tests/c3d_org_samples/sample_26/Walking_Hybrid_1_1.c3d",
        true,
    ),
];

fn scale(unit: &str) -> f64 {
    match unit.trim() {
        "Nmm" | "N.mm" | "mm" => 1e-3,
        _ => 1.0,
    }
}

#[test]
fn linkfit_decodes_plates_as_ezc3d_does() {
    let Some(base) = common::need::data_dir() else {
        return;
    };
    let Some(python) = common::need::python_with("ezc3d", "ezc3d", None) else {
        return;
    };
    let paths: Vec<PathBuf> = FILES.iter().map(|(f, _)| base.join(f)).collect();
    let out = Command::new(&python)
        .arg("-c")
        .arg(SCRIPT)
        .args(&paths)
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let peer: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut compared = 0;
    for ((file, mirrored), (path, plates)) in
        FILES.iter().zip(paths.iter().zip(peer.as_array().unwrap()))
    {
        let trial = linkfit::io::read_trial(path).unwrap();
        for (i, p) in plates.as_array().unwrap().iter().enumerate() {
            let ours = plate_samples(&trial, i, false, 20.0).unwrap();
            let step = p["step"].as_u64().unwrap() as usize;
            let n = p["n"].as_u64().unwrap() as usize;
            assert_eq!(ours.force.len(), n, "{file} plate {}", i + 1);
            let col = |key: &str, c: usize, k: usize| p[key][c][k].as_f64().unwrap_or(f64::NAN);
            let (sm, sp) = (
                scale(p["unit_moment"].as_str().unwrap_or("")),
                scale(p["unit_position"].as_str().unwrap_or("")),
            );
            // ezc3d reports the channels' force as stored; linkfit the reaction on the subject.
            let sign = if ours.stored_action { -1.0 } else { 1.0 };
            let peak = ours.force.iter().map(|f| f.norm()).fold(0.0, f64::max);
            let (mut df, mut dm, mut dc, mut loaded) = (0.0f64, 0.0f64, 0.0f64, 0);
            for k in 0..n.div_ceil(step) {
                let s = k * step;
                let f = ours.force[s] * sign;
                let m = ours.moment[s] * sign;
                for c in 0..3 {
                    df = df.max((f[c] - col("force", c, k)).abs());
                    dm = dm.max((m[c] - col("moment", c, k) * sm).abs());
                }
                let up = ours.geometry.normal_up();
                if ours.force[s].dot(&up) > 0.2 * peak {
                    loaded += 1;
                    let g = &ours.geometry;
                    let fp = g.axes.transpose() * f;
                    let mp = g.axes.transpose() * m;
                    let cop =
                        g.centre + g.axes * nalgebra::Vector3::new(-mp.y / fp.z, mp.x / fp.z, 0.0);
                    let theirs = nalgebra::Vector3::new(
                        col("cop", 0, k),
                        col("cop", 1, k),
                        col("cop", 2, k),
                    ) * sp;
                    dc = dc.max((cop - theirs).norm());
                }
            }
            eprintln!(
                "{file} plate {} (type {}): force {df:.1e} N, moment {dm:.1e} N·m, COP {:.2} mm over {loaded} loaded samples",
                i + 1,
                trial.force_platforms[i].kind,
                dc * 1e3
            );
            assert!(
                df < 1e-6 * peak.max(1.0),
                "{file} plate {}: force {df}",
                i + 1
            );
            if *mirrored {
                // ezc3d's COP is the mirror image (moments differ); linkfit's lies under the
                // foot (tests/qualisys_dynamics.rs, and sample_26's Vicon feet).
                assert!(
                    loaded == 0 || dc > 0.05,
                    "{file}: expected ezc3d's mirrored COP"
                );
            } else {
                assert!(
                    dm < 1e-6 * (peak * 0.5).max(1.0),
                    "{file} plate {}: moment {dm}",
                    i + 1
                );
                assert!(dc < 1e-6, "{file} plate {}: COP {dc}", i + 1);
            }
            compared += 1;
        }
    }
    assert!(compared >= 12, "{compared} plates compared");
}
