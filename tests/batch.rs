//! Whole archives: `linkfit::batch` and `linkfit fit` over many trials. Every trial gets its own
//! output folder, one bad file never stops the others, `batch.json` says what happened to each,
//! and the results do not depend on the number of threads.

use std::path::{Path, PathBuf};
use std::process::Command;

use linkfit::batch::{self, BatchOptions};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("linkfit-batch-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn walk(path: &Path, seed: u64) {
    let sim = linkfit::simulate::simulate(&linkfit::simulate::SimOptions {
        frames: 150,
        rate_hz: 100.0,
        seed,
        ..Default::default()
    })
    .unwrap();
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    linkfit::io::write_trial(path, &sim.trial).unwrap();
}

/// An archive: three good walks (two sharing a stem in different folders, one as TRC), a cut
/// C3D, a note that is not a trial, and an earlier output that must not be taken as a trial.
fn archive(d: &Path) -> PathBuf {
    let a = d.join("archive");
    walk(&a.join("s1/walk.c3d"), 1);
    walk(&a.join("s2/walk.c3d"), 2);
    walk(&a.join("s2/run.trc"), 3);
    let bytes = std::fs::read(a.join("s1/walk.c3d")).unwrap();
    // Cut inside the parameter section (a cut data section keeps its complete frames).
    std::fs::write(a.join("s2/cut.c3d"), &bytes[..700]).unwrap();
    std::fs::write(a.join("s1/notes.txt"), "not a trial").unwrap();
    walk(&a.join("old/joint_centres.trc"), 4);
    a
}

#[test]
fn a_folder_is_fitted_trial_by_trial_and_summed_up() {
    let d = scratch("folder");
    let a = archive(&d);
    let inputs = batch::collect_inputs(std::slice::from_ref(&a)).unwrap();
    let names: Vec<String> = inputs
        .iter()
        .map(|p| p.strip_prefix(&a).unwrap().display().to_string())
        .collect();
    assert_eq!(
        names,
        ["s1/walk.c3d", "s2/cut.c3d", "s2/run.trc", "s2/walk.c3d"]
    );
    let model = linkfit::model::load("paper-right-leg").unwrap();
    let out = d.join("out");
    batch::prepare_output(&out, &inputs, false).unwrap();
    let seen = std::sync::Mutex::new(Vec::new());
    let s = batch::fit_batch(&inputs, &model, &BatchOptions::default(), &out, |r| {
        seen.lock().unwrap().push(r.input.clone())
    })
    .unwrap();
    assert_eq!(
        seen.into_inner().unwrap().len(),
        4,
        "progress is called once per trial"
    );
    assert_eq!((s.ok, s.failed), (3, 1));
    let folders: Vec<String> = s
        .trials
        .iter()
        .map(|t| t.output.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(folders, ["walk", "cut", "run", "walk-2"]);
    for t in &s.trials {
        if t.is_ok() {
            assert_eq!(t.frames, 150);
            assert!(t.output.join("summary.json").is_file());
        } else {
            let e = t.error.as_deref().unwrap();
            assert!(e.contains("cut.c3d"), "{e}");
            assert!(!t.output.exists(), "a failed trial leaves no folder");
        }
    }
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("batch.json")).unwrap()).unwrap();
    assert_eq!(json["ok"], 3);
    assert_eq!(json["trials"][1]["status"], "failed");
    assert!(json["trials"][1]["error"]
        .as_str()
        .unwrap()
        .contains("cut.c3d"));
    assert_eq!(json["trials"][0]["frames"], 150);
    assert!(json["trials"][0]["seconds"].as_f64().unwrap() > 0.0);
    // A second run into the same folder is refused, then --force replaces it.
    let e = batch::prepare_output(&out, &inputs, false).unwrap_err();
    assert!(
        matches!(e, batch::BatchError::OutputNotEmpty { .. })
            && e.to_string().contains("replace linkfit's earlier outputs"),
        "{e}"
    );
    let removed = batch::prepare_output(&out, &inputs, true).unwrap();
    assert!(removed.iter().any(|p| p.ends_with("batch.json")));
    assert!(!out.join("walk").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let d = scratch("threads");
    let a = archive(&d);
    let inputs = batch::collect_inputs(&[a]).unwrap();
    let model = linkfit::model::load("paper-right-leg").unwrap();
    let mut poses = Vec::new();
    for threads in [1, 2] {
        let out = d.join(format!("out{threads}"));
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let s = pool
            .install(|| batch::fit_batch(&inputs, &model, &BatchOptions::default(), &out, |_| {}))
            .unwrap();
        assert_eq!((s.ok, s.failed), (3, 1));
        poses.push(
            ["walk", "run", "walk-2"]
                .map(|f| std::fs::read(out.join(f).join("poses.csv")).unwrap()),
        );
    }
    assert!(poses[0] == poses[1], "1 and 2 threads give different poses");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn list_files_name_trials_relative_to_the_list() {
    let d = scratch("list");
    let a = archive(&d);
    std::fs::write(
        a.join("trials.txt"),
        "# the two walks\ns1/walk.c3d\n\n  s2/walk.c3d  \n",
    )
    .unwrap();
    let arg = PathBuf::from(format!("@{}", a.join("trials.txt").display()));
    let inputs = batch::collect_inputs(&[arg, a.join("s2/run.trc")]).unwrap();
    assert_eq!(
        inputs,
        [
            a.join("s1/walk.c3d"),
            a.join("s2/walk.c3d"),
            a.join("s2/run.trc")
        ]
    );
    std::fs::write(a.join("empty.txt"), "# nothing\n").unwrap();
    let arg = PathBuf::from(format!("@{}", a.join("empty.txt").display()));
    let e = batch::collect_inputs(&[arg]).unwrap_err().to_string();
    assert!(
        e.contains("empty.txt") && e.contains("names no trial"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_command_fits_an_archive_and_exits_1_when_a_trial_failed() {
    let d = scratch("cli");
    let a = archive(&d);
    let out = d.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(["fit", "--model", "paper-right-leg", "--out"])
        .arg(&out)
        .arg(&a)
        .arg(d.join("missing.c3d"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(stdout.contains("5 trials: 3 fitted, 2 failed"), "{stdout}");
    assert!(
        err.contains("cut.c3d") && err.contains("missing.c3d"),
        "{err}"
    );
    assert!(err.contains("2 of 5 trials failed"), "{err}");
    // Standard error is not a terminal here: no progress bar.
    assert!(!err.contains("trials, "), "{err}");
    assert!(out.join("walk-2/summary.json").is_file());
    assert!(out.join("batch.json").is_file());
    // All good: exit 0.
    let o = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args([
            "fit",
            "--model",
            "paper-right-leg",
            "--quiet",
            "--jobs",
            "2",
            "--out",
        ])
        .arg(d.join("out-ok"))
        .arg(a.join("s1"))
        .arg(a.join("s2/run.trc"))
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_trial_named_twice_is_fitted_once_and_the_command_says_so() {
    let d = scratch("twice");
    let a = archive(&d);
    let walk = a.join("s1/walk.c3d");
    // By name, by another spelling of its path, and through its folder.
    let args = [walk.clone(), a.join("s1/../s1/./walk.c3d"), a.join("s1")];
    let (inputs, repeated) = batch::collect_inputs_with_repeats(&args).unwrap();
    assert_eq!(inputs, std::slice::from_ref(&walk));
    assert_eq!(repeated, std::slice::from_ref(&walk));
    assert_eq!(batch::collect_inputs(&args).unwrap(), inputs);
    // Distinct files are all kept, in order, nothing reported.
    let (inputs, repeated) =
        batch::collect_inputs_with_repeats(&[a.join("s2/run.trc"), walk.clone()]).unwrap();
    assert_eq!(inputs, [a.join("s2/run.trc"), walk.clone()]);
    assert!(repeated.is_empty());
    let out = d.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_linkfit"))
        .args(["fit", "--model", "paper-right-leg", "--out"])
        .arg(&out)
        .args(&args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(stdout.contains("1 trial: 1 fitted, 0 failed"), "{stdout}");
    assert!(
        err.contains(&format!(
            "note: {} is named more than once among the trials; it is fitted once",
            walk.display()
        )),
        "{err}"
    );
    assert!(out.join("walk/summary.json").is_file());
    assert!(!out.join("walk-2").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn one_folder_written_two_ways_is_one_subject() {
    let d = scratch("one-subject");
    let p = d.join("p");
    for (name, seed) in [("a.c3d", 5), ("b.c3d", 6)] {
        let sim = linkfit::simulate::simulate(&linkfit::simulate::SimOptions {
            frames: 1200,
            seed,
            ..Default::default()
        })
        .unwrap();
        std::fs::create_dir_all(&p).unwrap();
        linkfit::io::write_trial(p.join(name), &sim.trial).unwrap();
    }
    // From inside the folder, `a.c3d` (whose folder is written ``) and `./b.c3d` (`.`); from
    // outside, `p/a.c3d` and `p/../p/b.c3d`.
    let runs: [(&Path, [&str; 2]); 2] = [
        (&p, ["a.c3d", "./b.c3d"]),
        (&d, ["p/a.c3d", "p/../p/b.c3d"]),
    ];
    for (k, (dir, trials)) in runs.iter().enumerate() {
        let out = d.join(format!("out-{k}"));
        let o = Command::new(env!("CARGO_BIN_EXE_linkfit"))
            .current_dir(dir)
            .args(["fit", "--model", "paper-right-leg", "--out"])
            .arg(&out)
            .args(trials)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert_eq!(o.status.code(), Some(0), "{err}");
        let pools: Vec<&str> = stdout.lines().filter(|l| l.contains("pooled:")).collect();
        assert_eq!(pools.len(), 1, "{trials:?}: {stdout}");
        assert!(pools[0].contains("pooled: 2 trials"), "{stdout}");
        assert!(out.join("pooled-p/report.html").is_file(), "{stdout}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}
