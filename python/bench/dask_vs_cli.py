"""Dask against the command line on a folder of trials: same records, and the time of each.

    python python/bench/dask_vs_cli.py DATA_FOLDER [--model paper-right-leg] [--workers 2]

Runs `linkfit fit FOLDER --out A` (rayon, one thread per core) and `linkfit.dask.fit_many`
on a LocalCluster of N single-threaded worker processes (started before the clock), compares
their batch.json records (inputs, output folders, ok/failed, errors, frames) and prints both
wall times. The `linkfit` binary is LINKFIT_BIN or target/release/linkfit.
"""

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import linkfit.dask

ROOT = Path(__file__).resolve().parents[2]


def strip(records, out):
    rows = []
    for r in records:
        r = dict(r)
        r.pop("seconds")
        r["output"] = os.path.relpath(r["output"], out)
        rows.append(r)
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("folder")
    ap.add_argument("--model", default="paper-right-leg")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--frames", default=None)
    a = ap.parse_args()
    # Absolute, as the workers see the trials (the records name them so).
    a.folder = os.path.abspath(a.folder)
    from dask.distributed import Client, LocalCluster

    binary = os.environ.get("LINKFIT_BIN", str(ROOT / "target" / "release" / "linkfit"))
    opts = {"frames": a.frames} if a.frames else {}
    extra = ["--frames", a.frames] if a.frames else []
    with tempfile.TemporaryDirectory() as tmp:
        cli_out, dask_out = Path(tmp) / "cli", Path(tmp) / "dask"
        t0 = time.perf_counter()
        subprocess.run([binary, "fit", a.folder, "--model", a.model, *extra, "--quiet",
                        "--out", str(cli_out)], capture_output=True)
        t_cli = time.perf_counter() - t0
        ref = json.loads((cli_out / "batch.json").read_text())
        with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster, Client(cluster) as client:
            client.run(lambda: __import__("linkfit"))  # workers import linkfit before the clock
            t0 = time.perf_counter()
            records = linkfit.dask.fit_many(a.folder, model=a.model, out=dask_out,
                                            client=client, **opts)
            t_dask = time.perf_counter() - t0
        same = strip(records, dask_out) == strip(ref["trials"], cli_out)
        ok = sum(r["status"] == "ok" for r in records)
        print(f"{len(records)} trials ({ok} fitted, {len(records) - ok} failed); "
              f"records equal to the CLI's: {same}")
        print(f"CLI batch (rayon, {os.cpu_count()} threads): {t_cli:.2f} s")
        print(f"Dask LocalCluster ({a.workers} worker processes x 1 thread): {t_dask:.2f} s")
        if not same:
            raise SystemExit("the records differ")


if __name__ == "__main__":
    main()
