"""linkfit.fit and linkfit.Fit against the files and the text of `linkfit fit`."""

import math
from pathlib import Path
import threading

import numpy as np
import pytest

import linkfit
from conftest import load_json, need, read_csv, read_trc


def _has(module):
    import importlib.util

    return importlib.util.find_spec(module) is not None


def test_joint_centres_equal_the_command_lines(cli_qualisys, qualisys):
    f = linkfit.fit(qualisys, model="paper-right-leg")
    labels, frames, mm = read_trc(cli_qualisys / "joint_centres.trc")
    assert labels == list(f.joint_centres)
    assert frames[0] == f.first_frame and len(frames) == f.frames
    for k, name in enumerate(labels):
        got = f.joint_centres[name]
        assert got.shape == (f.frames, 3) and got.dtype == np.float64
        assert np.array_equal(np.isnan(got), np.isnan(mm[:, k]))
        # The TRC holds 12 significant digits of millimetres: half a unit of the last is at
        # most 5e-12 of the value (1e-12 m for a coordinate of 0.2 m).
        ref = mm[:, k] * 1e-3
        assert np.nanmax(np.abs(got - ref) - 5e-12 * np.abs(ref)) <= 1e-16, name


def test_summary_is_the_command_lines_summary_json(cli_qualisys, qualisys):
    f = linkfit.fit(qualisys, model="paper-right-leg")
    cli_summary = load_json(cli_qualisys / "summary.json")
    ours = f.summary
    # The request is recorded with absolute paths in both.
    assert ours == cli_summary
    knee = ours["joints"]["knee"]
    assert knee["r_parent_m"] == cli_summary["joints"]["knee"]["r_parent_m"]


def test_vmarker_statistics_equal_the_command_lines(cli, cli_qualisys, qualisys):
    f = linkfit.fit(qualisys, model="paper-right-leg")
    cli_v = load_json(cli_qualisys / "summary.json")["vmarkers"]
    # Recomputed here from the per-frame errors: the mean, SD and max of summary.json.
    for label, e in f.vmarker_errors.items():
        ok = e[~np.isnan(e)]
        s = cli_v[label]
        assert s["frames"] == len(ok)
        assert math.isclose(ok.mean(), s["mean_m"], rel_tol=1e-12)
        assert math.isclose(ok.max(), s["max_m"], rel_tol=1e-15)
        assert math.isclose(ok.std(), s["sd_m"], rel_tol=1e-9)
    # And the text table of `linkfit fit`, to its three decimals of centimetres.
    _, text, _ = cli("fit", qualisys, "--model", "paper-right-leg", "--out",
                     cli_qualisys.parent / "again")
    assert f.text() in text.replace("(--frames cluster)", '(frames="cluster")')
    assert text.startswith("renamed labels: " + ", ".join(f"{a} → {b}" for a, b in f.renamed_labels))
    rows = {l.split()[0]: l.split() for l in text.splitlines() if "±" in l and l.split()[0] != "all"}
    for label, s in f.summary["vmarkers"].items():
        r = rows[label]
        assert float(r[2]) == pytest.approx(s["mean_m"] * 100, abs=5e-4)
        assert float(r[4]) == pytest.approx(s["sd_m"] * 100, abs=5e-4)


def test_angles_and_poses_equal_the_command_lines_tables(cli_qualisys, qualisys):
    f = linkfit.fit(qualisys, model="paper-right-leg")
    head, vals = read_csv(cli_qualisys / "angles.csv")
    names, table = f._angle_table()
    assert names == head
    assert table.shape == vals.shape
    assert np.array_equal(np.isnan(table), np.isnan(vals))
    # angles.csv: 6 decimals of degrees.
    assert np.nanmax(np.abs(table - vals)) <= 5e-7 + 1e-9
    for j, a in f.angles.items():
        for k, c in enumerate(["phi", "theta", "psi"]):
            assert np.array_equal(a[:, k], table[:, names.index(f"{j}_{c}")], equal_nan=True)
    for c, a in f.clinical.items():
        assert np.array_equal(a, table[:, names.index(c)], equal_nan=True)
    assert set(f.clinical) == {
        f"{j}_{n}" for j in ("hip", "knee") for n in ("flexion", "adduction", "internal_rotation")
    } | {f"ankle_{n}" for n in ("dorsiflexion", "inversion", "internal_rotation")}
    head, vals = read_csv(cli_qualisys / "poses.csv")
    for seg, T in f.poses.items():
        assert T.shape == (f.frames, 4, 4)
        o = vals[:, [head.index(f"{seg}_o{c}") for c in "xyz"]]
        r = vals[:, [head.index(f"{seg}_r{i}{j}") for i in (1, 2, 3) for j in (1, 2, 3)]]
        assert np.nanmax(np.abs(T[:, :3, 3] - o)) <= 5e-7 + 1e-12  # 6 decimals of metres
        assert np.nanmax(np.abs(T[:, :3, :3].reshape(-1, 9) - r)) <= 5e-10 + 1e-15
        assert np.all(T[:, 3] == [0, 0, 0, 1])


def test_to_pandas_is_angles_csv(cli_qualisys, qualisys):
    need(_has("pandas"), "pandas (pip install pandas)")
    import pandas as pd
    f = linkfit.fit(qualisys, model="paper-right-leg")
    df = f.to_pandas()
    ref = pd.read_csv(cli_qualisys / "angles.csv")
    assert list(df.columns) == list(ref.columns)
    assert (df["frame"].to_numpy() == ref["frame"].to_numpy()).all()
    assert np.allclose(df.to_numpy(float), ref.to_numpy(float), atol=6e-7, equal_nan=True)


def test_a_trial_in_memory_fits_as_its_file(qualisys):
    t = linkfit.read(qualisys)
    from_file = linkfit.fit(qualisys, model="paper-right-leg", frames="cluster")
    same = linkfit.fit(t, model="paper-right-leg", frames="cluster")
    arrays = linkfit.Trial.from_arrays(
        t.points.copy(), t.labels, t.rate, first_frame=t.first_frame, source=t.source
    )
    mem = linkfit.fit(arrays, model="paper-right-leg", frames="cluster")
    for g in (same, mem):
        for j in from_file.joint_centres:
            assert np.array_equal(g.joint_centres[j], from_file.joint_centres[j], equal_nan=True)
        for s in from_file.poses:
            assert np.array_equal(g.poses[s], from_file.poses[s], equal_nan=True)
        assert g.summary["joints"] == from_file.summary["joints"]
        assert g.summary["vmarkers"] == from_file.summary["vmarkers"]


def test_nan_gaps_round_trip_through_arrays(cli, tmp_path):
    # The command line simulates a trial with dropouts and fits it; the same trial built from
    # arrays (NaN where the truth says) fits to the same numbers.
    trial, truth = tmp_path / "gappy.c3d", tmp_path / "truth.json"
    cli("simulate", "--out", trial, "--truth", truth, "--frames", "600", "--gaps", "6",
        "--gap-frames", "15", "--noise-mm", "1", "--seed", "11")
    out = tmp_path / "cli"
    cli("fit", trial, "--model", "paper-right-leg", "--fill-gaps", "10", "--out", out)
    t = linkfit.read(trial)
    pts = t.points.copy()
    assert np.isnan(pts).any()
    arrays = linkfit.Trial.from_arrays(pts, t.labels, t.rate, first_frame=t.first_frame)
    f = linkfit.fit(arrays, model="paper-right-leg", fill_gaps=10)
    labels, _, mm = read_trc(out / "joint_centres.trc")
    for k, name in enumerate(labels):
        assert np.array_equal(np.isnan(f.joint_centres[name]), np.isnan(mm[:, k]))
        ref = mm[:, k] * 1e-3
        assert np.nanmax(np.abs(f.joint_centres[name] - ref) - 5e-12 * np.abs(ref)) <= 1e-16
    cli_summary = load_json(out / "summary.json")
    ours = f.summary
    assert ours["vmarkers"] == cli_summary["vmarkers"]
    assert ours["missing_frames"] == cli_summary["missing_frames"]
    assert ours["conditioning"] == cli_summary["conditioning"]
    # The caller's array is never written (filling happens in the fit's own copy).
    assert np.array_equal(pts, t.points, equal_nan=True)


def test_a_partly_nan_sample_is_missing(qualisys):
    t = linkfit.read(qualisys)
    p = t.points.copy()
    gt = t.labels.index("R_FTC")
    p[100:110, gt, 0] = np.nan  # one component only: the whole sample is missing
    p[200, gt, 1] = np.inf
    f = linkfit.fit(linkfit.Trial.from_arrays(p, t.labels, t.rate), model="paper-right-leg")
    e = f.vmarker_errors["GT"]
    assert np.isnan(e[100:110]).all() and np.isnan(e[200]) and not np.isnan(e[99])
    assert np.isnan(f.poses["thigh"][100:110]).all()


def test_options_reach_the_fit(cli, qualisys, tmp_path):
    out = tmp_path / "isb"
    cli("fit", qualisys, "--model", "paper-right-leg", "--angles", "isb", "--lowpass", "6",
        "--fill-gaps", "5", "--tentative", "--out", out)
    f = linkfit.fit(qualisys, angles="isb", lowpass=6, fill_gaps=5, tentative=True)
    assert f.summary == load_json(out / "summary.json")
    head, vals = read_csv(out / "angles.csv")
    names, table = f._angle_table()
    assert names == head and np.nanmax(np.abs(table - vals)) <= 5e-7 + 1e-9


def test_dynamics_equal_the_command_lines(cli, qualisys, tmp_path):
    root = __import__("conftest").ROOT
    mp = root / "examples" / "maps" / "ior-lower-body.toml"
    out = tmp_path / "dyn"
    cli("fit", qualisys, "--model", "paper-lower-body", "--map", mp, "--frames", "cluster",
        "--lowpass", "6", "--dynamics", "--mass", "70", "--out", out)
    f = linkfit.fit(qualisys, model="paper-lower-body", map=mp, frames="cluster", lowpass=6,
                    dynamics=True, mass=70)
    assert f.summary == load_json(out / "summary.json")
    head, vals = read_csv(out / "dynamics.csv")
    assert f.dynamics, "no joints in the dynamics"
    for j, d in f.dynamics.items():
        for q, tol in (("force", 5e-4), ("moment", 5e-5)):
            ref = vals[:, [head.index(f"{j}_{q}_{c}") for c in "xyz"]]
            assert np.array_equal(np.isnan(d[q]), np.isnan(ref)), (j, q)
            assert np.nanmax(np.abs(d[q] - ref)) <= tol + 1e-9, (j, q)
        ref = vals[:, head.index(f"{j}_power")]
        assert np.nanmax(np.abs(d["power"] - ref)) <= 5e-5 + 1e-9
    assert linkfit.fit(qualisys).dynamics is None


def test_fits_release_the_gil():
    trial, _ = linkfit.simulate(frames=100000, noise_mm=1.0)
    done = threading.Event()
    ticks = []

    def work():
        linkfit.fit(trial, frames="cluster")
        done.set()

    th = threading.Thread(target=work)
    th.start()
    # This thread keeps running Python while the other fits: it could not with the GIL held.
    while not done.is_set():
        ticks.append(1)
        done.wait(0.001)
    th.join()
    assert len(ticks) > 20


def test_the_global_solver_equals_the_command_lines(cli, qualisys, tmp_path):
    ref = tmp_path / "cli"
    _, text, _ = cli("fit", qualisys, "--model", "paper-right-leg", "--solver", "global",
                     "--compare-solvers", "--max-iterations", "30", "--out", ref)
    f = linkfit.fit(qualisys, solver="global", compare_solvers=True, max_iterations=30)
    assert f.summary == load_json(ref / "summary.json")
    assert f.summary["solver"] and "compared_solver" in f.summary
    labels, _, mm = read_trc(ref / "joint_centres.trc")
    for k, name in enumerate(labels):
        r = mm[:, k] * 1e-3
        assert np.nanmax(np.abs(f.joint_centres[name] - r) - 5e-12 * np.abs(r)) <= 1e-16
    assert "global solver:" in f.text() and f.text().split("global solver:")[1].split("\n")[0] \
        in text
    out = tmp_path / "py"
    names = {Path(p).name for p in f.write(out)}
    assert "residuals.csv" in names
    for n in names:
        assert (out / n).read_bytes() == (ref / n).read_bytes() or n == "summary.json", n
    with pytest.raises(ValueError, match="per-segment, global"):
        linkfit.fit(qualisys, solver="globl")
    with pytest.raises(ValueError, match="at least 1"):
        linkfit.fit(qualisys, solver="global", max_iterations=0)


def test_gait_cycle_options_equal_the_command_lines(cli, qualisys, tmp_path):
    for events in ("none", "auto"):
        ref = tmp_path / events
        cli("fit", qualisys, "--model", "paper-right-leg", "--events", events, "--out", ref)
        f = linkfit.fit(qualisys, events=events)
        assert f.summary == load_json(ref / "summary.json"), events
    with pytest.raises(ValueError, match="auto, file, plates, kinematics, none"):
        linkfit.fit(qualisys, events="strikes")
