"""Benchmark 6 (issue 17): a clustering-stage run of 10⁶ UAVs, 100 control samples, through
``uavswarm.sim.mission.run_scenario`` in a fresh subprocess: seconds per control sample (from the
run's progress callback, so the seeded start is timed apart) and peak resident memory
(``VmHWM``), with what the recording holds.  The start is uniform in a square of side
``2.5 m · √N`` (the paper's settled density) without a minimum spacing (``initial.min_spacing =
0``: the spaced draw of 10⁶ UAVs took 107 s of a loaded machine, and is not what is measured).

    .venv/bin/python -m benchmarks.bench_million [--n 1000000] [--steps 100] [--precision float64]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from typing import Any

from benchmarks.common import print_table

CHILD = r"""
import json, sys, time

def hwm_mb():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024

import numpy as np
from uavswarm.config import load_scenario
from uavswarm.sim.mission import run_scenario
n, steps, prec = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
rss0 = hwm_mb()
side = 2.5 * n ** 0.5  # the paper's settled spacing
cfg = load_scenario(preset="paper-cluster", overrides=[
    f"n_agents={n}", f"initial.side={side}", "initial.min_spacing=0.0",
    f"time.duration={steps * 0.05}", f"time.record_every={steps}", f'precision="{prec}"'])
stamps = {}
def progress(k):
    stamps[k] = time.perf_counter()
t0 = time.perf_counter()
run = run_scenario(cfg, progress=progress)
dt = time.perf_counter() - t0
rss = hwm_mb()
res = run.result
rec = res.x.nbytes + sum(v.nbytes for v in res.signals.values())
k_last = max(stamps)
print(json.dumps({"n": n, "steps": cfg.n_steps, "precision": prec, "run_s": dt,
                  "start_s": stamps[0] - t0, "per_sample_s": (stamps[k_last] - stamps[0]) / k_last,
                  "backend": run.backend,
                  "rss_after_imports_mb": rss0, "peak_rss_mb": rss,
                  "recorded_mb": rec / 2**20, "recorded_samples": int(res.t.size),
                  "min_distance": float(np.nanmin(res.min_distance)),
                  "collision_samples": int(res.events["violation_samples"].sum())}))
"""


def run(quick: bool = False, n: int | None = None, steps: int | None = None,
        precisions: tuple[str, ...] = ("float64",)) -> dict[str, Any]:
    n = n or (100_000 if quick else 1_000_000)
    steps = steps or (20 if quick else 100)
    rows, runs = [], []
    for prec in precisions:
        proc = subprocess.run([sys.executable, "-c", CHILD, str(n), str(steps), prec],
                              check=True, capture_output=True, text=True)
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        runs.append(r)
        rows.append([r["n"], r["precision"], r["steps"], r["backend"], r["start_s"],
                     r["per_sample_s"], r["run_s"], r["rss_after_imports_mb"], r["peak_rss_mb"],
                     r["peak_rss_mb"] * 2**20 / r["n"], r["recorded_mb"],
                     r["min_distance"]])
    cols = ["N", "precision", "control samples", "backend", "seeded start s", "s / sample",
            "run s", "RSS after imports MB", "peak RSS MB", "peak bytes / UAV", "recorded MB",
            "min distance m"]
    print_table(f"Benchmark 6: clustering stage, {n} UAVs, {steps} control samples "
                "(subprocess, VmHWM)", cols, rows)
    return {"runs": runs, "columns": cols, "table": rows}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--precision", nargs="+", default=["float64"])
    a = ap.parse_args(argv)
    run(n=a.n, steps=a.steps, precisions=tuple(a.precision))


if __name__ == "__main__":
    main()
