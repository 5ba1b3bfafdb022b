"""Shared set-up of the Python tests.

The tests check the Python package against the ``linkfit`` command line (an independent path
through the same library: its files and messages), against the established C3D readers'
reference (``reference/c3d-peer-reference.json``) and against simulated ground truth.

What they need: the shared recordings (``LINKFIT_DATA``, default ``../shared/data`` beside the
checkout) and the ``linkfit`` binary (``LINKFIT_BIN``, default ``target/release/linkfit`` or
``target/debug/linkfit`` of the checkout, whichever is newer). A test that lacks one says so on
the terminal (stderr, not captured) and skips; with ``LINKFIT_REQUIRE_ALL=1`` (CI) it fails.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def need(ok, what, request=None):
    """Skip visibly (fail under LINKFIT_REQUIRE_ALL=1) unless ``ok``."""
    if ok:
        return
    name = os.environ.get("PYTEST_CURRENT_TEST", "").split(" ")[0]
    if os.environ.get("LINKFIT_REQUIRE_ALL") == "1":
        pytest.fail(f"{name}: needs {what} (LINKFIT_REQUIRE_ALL=1 forbids skipping)")
    sys.__stderr__.write(f"\nSKIPPED {name}: needs {what}\n")
    sys.__stderr__.flush()
    pytest.skip(f"needs {what}")


@pytest.fixture(scope="session")
def data_dir():
    d = Path(os.environ.get("LINKFIT_DATA", ROOT.parent / "shared" / "data"))
    need(d.is_dir(), f"the shared recordings, {d} is absent (set LINKFIT_DATA to the data folder)")
    return d


@pytest.fixture(scope="session")
def qualisys(data_dir):
    p = data_dir / "ezc3d-testFiles" / "Qualisys.c3d"
    need(p.is_file(), f"{p}")
    return p


def _find_bin():
    env = os.environ.get("LINKFIT_BIN")
    if env:
        return Path(env)
    found = [ROOT / "target" / k / "linkfit" for k in ("release", "debug")]
    found = [p for p in found if p.is_file()]
    return max(found, key=lambda p: p.stat().st_mtime) if found else None


@pytest.fixture(scope="session")
def cli():
    """Runs the ``linkfit`` command line; returns (exit code, stdout, stderr)."""
    b = _find_bin()
    need(
        b is not None and b.is_file(),
        "the linkfit binary (cargo build --release, or set LINKFIT_BIN)",
    )

    def run(*args, check=True):
        r = subprocess.run(
            [str(b), *map(str, args)], capture_output=True, text=True, timeout=600
        )
        if check and r.returncode != 0:
            raise AssertionError(f"linkfit {' '.join(map(str, args))} failed:\n{r.stderr}")
        return r.returncode, r.stdout, r.stderr

    return run


@pytest.fixture(scope="session")
def cli_qualisys(cli, qualisys, tmp_path_factory):
    """``linkfit fit Qualisys.c3d --model paper-right-leg``: its output folder."""
    out = tmp_path_factory.mktemp("cli") / "qualisys"
    cli("fit", qualisys, "--model", "paper-right-leg", "--out", out)
    return out


def read_trc(path):
    """A TRC file of linkfit's as (labels, frames numbers, (frames, markers, 3) array in mm)."""
    lines = Path(path).read_text().splitlines()
    labels = [x for x in lines[3].split("\t")[2:] if x]
    rows = [l.split("\t") for l in lines[6:] if l.strip()]
    frames = np.array([int(r[0]) for r in rows])
    vals = np.array(
        [[float(x) if x != "" else np.nan for x in r[2 : 2 + 3 * len(labels)]] for r in rows]
    )
    return labels, frames, vals.reshape(len(rows), len(labels), 3)


def read_csv(path):
    """A CSV file of linkfit's as (header, (rows, columns) float array, NaN for empty fields)."""
    lines = Path(path).read_text().splitlines()
    head = lines[0].split(",")
    vals = np.array(
        [[float(x) if x != "" else np.nan for x in l.split(",")] for l in lines[1:]]
    )
    return head, vals


def load_json(path):
    return json.loads(Path(path).read_text())
