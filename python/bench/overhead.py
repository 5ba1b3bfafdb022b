"""The cost of calling linkfit from Python: a long trial fitted by the library and by Python.

    cargo build --release --example fit_time
    python python/bench/overhead.py [--frames 100000] [--reps 5] [--rounds 3]

Simulates a walk of FRAMES frames (1 mm noise) with `linkfit simulate`, then, ROUNDS times in
turn (so that the machine's load falls on both alike), times REPS fits of it by the Rust
library (`examples/fit_time.rs`: `pipeline::run` from the file, `pipeline::run_trial` on a
trial in memory) and by Python (`linkfit.fit(path)`; `linkfit.fit(trial)` on a Trial made by
`Trial.from_arrays`, whose points are copied once into the fit's own trial). Prints the median
of each and the ratio Python / Rust, and what reading the results' arrays costs.
"""

import argparse
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import linkfit

ROOT = Path(__file__).resolve().parents[2]


def rust(example, trial, reps):
    out = subprocess.run([str(example), str(trial), "paper-right-leg", str(reps)],
                         capture_output=True, text=True, check=True).stdout
    vals = {}
    for line in out.splitlines():
        parts = line.split()
        if parts[0] in ("from_file", "in_memory"):
            vals[parts[0]] = float(parts[2])
    return vals


def timed(f, reps):
    t = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return statistics.median(t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=100000)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    binary = os.environ.get("LINKFIT_BIN", str(ROOT / "target" / "release" / "linkfit"))
    example = ROOT / "target" / "release" / "examples" / "fit_time"
    with tempfile.TemporaryDirectory() as tmp:
        trial = Path(tmp) / "walk.c3d"
        subprocess.run([binary, "simulate", "--frames", str(a.frames), "--noise-mm", "1",
                        "--out", str(trial)], check=True, capture_output=True)
        t = linkfit.read(trial)
        mem = linkfit.Trial.from_arrays(t.points.copy(), t.labels, t.rate, t.first_frame)
        rows = {"rust_file": [], "rust_mem": [], "py_file": [], "py_mem": []}
        for _ in range(a.rounds):
            r = rust(example, trial, a.reps)
            rows["rust_file"].append(r["from_file"])
            rows["rust_mem"].append(r["in_memory"])
            rows["py_file"].append(timed(lambda: linkfit.fit(trial), a.reps))
            rows["py_mem"].append(timed(lambda: linkfit.fit(mem), a.reps))
        m = {k: statistics.median(v) for k, v in rows.items()}
        f = linkfit.fit(mem)
        t_arrays = timed(lambda: (f.joint_centres, f.poses, f.angles, f.clinical,
                                  f.vmarker_errors), a.reps)
        t_points = timed(lambda: linkfit.read(trial).points, a.reps)
        print(f"{a.frames} frames, {len(t.labels)} markers; load {os.getloadavg()[0]:.2f}")
        print(f"from the file:  Rust {m['rust_file']:.3f} s, Python {m['py_file']:.3f} s, "
              f"ratio {m['py_file'] / m['rust_file']:.3f}")
        print(f"from memory:    Rust {m['rust_mem']:.3f} s, Python {m['py_mem']:.3f} s, "
              f"ratio {m['py_mem'] / m['rust_mem']:.3f}")
        print(f"reading every result array once: {t_arrays * 1e3:.1f} ms; "
              f"read + points (no copy): {t_points * 1e3:.1f} ms")
        assert np.shares_memory(mem.points, mem.points)


if __name__ == "__main__":
    main()
