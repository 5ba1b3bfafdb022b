"""linkfit.dask.fit_many on a two-worker LocalCluster against `linkfit fit DIR` (batch.json)."""

import os
from pathlib import Path

import pytest

import linkfit
import linkfit.dask
from conftest import load_json, need


def _distributed():
    try:
        from dask.distributed import Client, LocalCluster  # noqa: F401

        return True
    except ImportError:
        return False


def _relative(records, out):
    rows = []
    for r in records:
        r = dict(r)
        r.pop("seconds")
        r["output"] = os.path.relpath(r["output"], out)
        rows.append(r)
    return rows


def _pools(subjects, out):
    rows = []
    for p in subjects:
        p = dict(p)
        p["report"] = os.path.relpath(p["report"], out)
        rows.append(p)
    return rows


def test_fit_many_equals_the_command_line_batch(cli, data_dir, tmp_path):
    need(_distributed(), "dask.distributed (pip install 'dask[distributed]')")
    from dask.distributed import Client, LocalCluster

    # The whole corpus; absolute paths, as the workers see them (and the records name them).
    folder = data_dir.resolve()
    cli_out = tmp_path / "cli"
    code, _, err = cli("fit", folder, "--model", "paper-right-leg", "--frames", "cluster",
                       "--quiet", "--out", cli_out, check=False)
    assert code in (0, 1), err
    ref = load_json(cli_out / "batch.json")
    out = tmp_path / "dask"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        records = linkfit.dask.fit_many(str(folder), model="paper-right-leg", out=out,
                                        client=client, frames="cluster")
    assert _relative(records, out) == _relative(ref["trials"], cli_out)
    assert any(r["status"] == "ok" for r in records)
    assert any(r["status"] == "failed" for r in records)
    mine = load_json(out / "batch.json")
    assert (mine["ok"], mine["failed"], mine["model"]) == (ref["ok"], ref["failed"], ref["model"])
    assert _relative(mine["trials"], out) == _relative(ref["trials"], cli_out)
    # The subjects' pooled gait cycles, as the command line pools them: the same folders,
    # trials, cycle counts and parameter means and SDs, and the same pooled reports.
    assert ref["subjects"], "the corpus has subject folders whose trials give gait cycles"
    assert records.subjects == mine["subjects"] and records.summary == mine
    assert _pools(mine["subjects"], out) == _pools(ref["subjects"], cli_out)
    for a, b in zip(mine["subjects"], ref["subjects"]):
        assert Path(a["report"]).read_bytes() == Path(b["report"]).read_bytes()
    # The workers wrote the same output folders.
    for r, c in zip(records, ref["trials"]):
        if r["status"] == "ok":
            a, b = Path(r["output"]), Path(c["output"])
            assert sorted(p.name for p in a.iterdir()) == sorted(p.name for p in b.iterdir())
            assert (a / "poses.csv").read_bytes() == (b / "poses.csv").read_bytes()


def test_fit_many_checks_before_it_starts(data_dir, tmp_path):
    need(_distributed(), "dask.distributed (pip install 'dask[distributed]')")
    import linkfit.dask

    with pytest.raises(linkfit.ModelError):
        linkfit.dask.fit_many([data_dir / "ezc3d-testFiles"], model="nope", out=tmp_path / "o")
    with pytest.raises(TypeError, match="unexpected keyword"):
        linkfit.dask.fit_many([data_dir / "ezc3d-testFiles"], model="paper-right-leg",
                              out=tmp_path / "o", frame="cluster")
    with pytest.raises(linkfit.OutputError, match="contains the input"):
        linkfit.dask.fit_many([data_dir / "ezc3d-testFiles"], model="paper-right-leg",
                              out=data_dir)
    with pytest.raises(linkfit.ReadError, match="no .c3d or .trc"):
        linkfit.dask.fit_many([tmp_path], model="paper-right-leg", out=tmp_path / "o")


def test_fit_many_with_a_subject_equals_the_command_line_batch(cli, data_dir, tmp_path):
    need(_distributed(), "dask.distributed (pip install 'dask[distributed]')")
    from dask.distributed import Client, LocalCluster

    d = (data_dir / "BTKData" / "Input" / "C3DSamples" / "others").resolve()
    model = str(Path(__file__).resolve().parents[2] / "examples" / "models"
                / "btk-functional-lower-body.toml")
    for f in ("FunctionalStatic.c3d", "FunctionalLHip.c3d", "FunctionalWalk.c3d"):
        need((d / f).is_file(), f"{d / f}")
    subject = tmp_path / "subject.toml"
    cli("calibrate", "--model", model, "--static", d / "FunctionalStatic.c3d",
        "--functional", f"l_hip={d / 'FunctionalLHip.c3d'}", "--out", subject)
    listing = tmp_path / "trials.txt"
    listing.write_text(f"{d / 'FunctionalWalk.c3d'}\n")
    cli_out = tmp_path / "cli"
    cli("fit", f"@{listing}", "--model", model, "--subject", subject, "--refit", "--quiet",
        "--out", cli_out)
    ref = load_json(cli_out / "batch.json")
    out = tmp_path / "dask"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        records = linkfit.dask.fit_many(f"@{listing}", model=model, out=out, client=client,
                                        subject=linkfit.Subject.read(subject), refit=True)
    assert [r["status"] for r in records] == ["ok"]
    assert _relative(records, out) == _relative(ref["trials"], cli_out)
    a, b = Path(records[0]["output"]), Path(ref["trials"][0]["output"])
    assert load_json(a / "summary.json") == load_json(b / "summary.json")
    assert (a / "joint_centres.trc").read_bytes() == (b / "joint_centres.trc").read_bytes()
    with pytest.raises(ValueError, match="no file yet"):
        fresh = linkfit.calibrate(model=model, static=d / "FunctionalStatic.c3d")
        linkfit.dask.fit_many(f"@{listing}", model=model, out=tmp_path / "o", subject=fresh)


def test_fit_many_fits_a_trial_named_twice_once_and_warns(data_dir, tmp_path):
    need(_distributed(), "dask.distributed (pip install 'dask[distributed]')")
    from dask.distributed import Client, LocalCluster

    trial = data_dir / "ezc3d-testFiles" / "Qualisys.c3d"
    need(trial.is_file(), f"the recording {trial}")
    out = tmp_path / "twice"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        with pytest.warns(UserWarning, match="named more than once"):
            records = linkfit.dask.fit_many([trial, trial.parent / "." / trial.name],
                                            model="paper-right-leg", out=out, client=client)
    assert len(records) == 1
    assert records[0]["status"] == "ok"
