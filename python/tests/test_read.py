"""linkfit.read and linkfit.Trial against the established readers and the command line."""

import numpy as np
import pytest

import linkfit
from conftest import load_json, need, read_trc


def test_read_agrees_with_the_peer_readers(data_dir, qualisys):
    ref_path = data_dir / "reference" / "c3d-peer-reference.json"
    need(ref_path.is_file(), f"{ref_path}")
    ref = load_json(ref_path)["ezc3d-testFiles/Qualisys.c3d"]
    t = linkfit.read(qualisys)
    assert t.points.shape == (ref["frames"], ref["points"], 3)
    assert t.points.dtype == np.float64 and t.points.flags["C_CONTIGUOUS"]
    assert t.labels == ref["labels"]
    assert t.rate == ref["point_rate_hz"]
    assert len(t) == ref["frames"]
    valid = (~np.isnan(t.points[:, :, 0])).sum(axis=0)
    assert valid.tolist() == ref["valid_frames_per_marker"]
    for s in ref["point_samples"]:
        # The peer's samples are in the file's unit (mm); ours are metres.
        got = t.points[s["frame"], s["marker"]] * 1e3
        assert np.allclose(got, s["xyz"], atol=1e-3), (s, got)
    a = t.analog
    assert a["rate"] == ref["analog_rate_hz"]
    assert a["labels"] == ref["analog_labels"]
    assert a["values"].shape == (ref["analog_samples_per_channel"], ref["analog_channels"])
    for s in ref["analog_samples"]:
        assert a["values"][s["sample"], s["channel"]] == pytest.approx(s["value"], abs=1e-5)
    assert [p["type"] for p in t.force_platforms] == ref["force_platform_types"]
    assert [e["label"] for e in t.events] == ref["events"]
    # The reference's times are EVENT:TIMES laid out wrongly by the script that made it (see
    # tests/c3d_peer.rs): its non-zero values are some of the true times.
    ours = np.array([e["time"] for e in t.events])
    for x in ref["event_times_s"]:
        if x != 0.0:
            assert np.min(np.abs(ours - x)) < 1e-6, x


def test_read_agrees_with_inspect(cli, qualisys):
    import json

    _, out, _ = cli("inspect", qualisys, "--json")
    info = json.loads(out)
    t = linkfit.read(qualisys)
    assert t.first_frame == info["first_frame"]
    assert t.rate == info["point_rate_hz"]
    assert len(t) == info["frames"]
    assert t.units == info["units"]
    assert t.labels == [m["label"] for m in info["markers"]]
    valid = (~np.isnan(t.points[:, :, 0])).sum(axis=0)
    assert valid.tolist() == [m["valid_frames"] for m in info["markers"]]


def test_points_equal_the_command_lines_conversion(cli, qualisys, tmp_path):
    # `linkfit convert` writes the trial as TRC (mm, 12 significant digits).
    out = tmp_path / "q.trc"
    cli("convert", qualisys, out)
    labels, frames, mm = read_trc(out)
    t = linkfit.read(qualisys)
    assert labels == t.labels
    assert frames[0] == t.first_frame
    assert np.array_equal(np.isnan(mm), np.isnan(t.points))
    assert np.nanmax(np.abs(mm * 1e-3 - t.points)) < 1e-9


def test_points_are_the_trials_buffer_not_a_copy(qualisys):
    t = linkfit.read(qualisys)
    a, b = t.points, t.points
    assert a is b or np.shares_memory(a, b)
    # from_arrays keeps a C-contiguous float64 array as given.
    p = np.ascontiguousarray(a)
    t2 = linkfit.Trial.from_arrays(p, t.labels, t.rate, t.first_frame)
    assert np.shares_memory(t2.points, p)
    # A strided view is copied into a contiguous array (the layout a fit needs).
    v = np.asfortranarray(p)
    t3 = linkfit.Trial.from_arrays(v, t.labels, t.rate)
    assert t3.points.flags["C_CONTIGUOUS"] and np.array_equal(t3.points, p, equal_nan=True)


def test_read_reports_gaps_as_nan(cli, tmp_path):
    # A simulated trial with dropouts: the truth names them, the points are NaN exactly there.
    trial, truth = tmp_path / "sim.c3d", tmp_path / "truth.json"
    cli(
        "simulate", "--out", trial, "--truth", truth,
        "--frames", "400", "--gaps", "5", "--gap-frames", "12", "--seed", "7",
    )
    t = linkfit.read(trial)
    gaps = load_json(truth)["gaps"]
    assert gaps
    expected = np.zeros(t.points.shape[:2], bool)
    for g in gaps:
        m = t.labels.index(g["marker"])
        expected[g["start"] : g["start"] + g["frames"], m] = True
    assert np.array_equal(np.isnan(t.points[:, :, 0]), expected)
    assert np.array_equal(np.isnan(t.points).any(axis=2), np.isnan(t.points).all(axis=2))
