"""Benchmark 3: peak resident memory (``VmHWM``) of a short clustering-stage run at N = 1e5
(paper density) with decimated recording, through ``uavswarm.sim.mission.run_scenario``, in a fresh
subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from typing import Any

from benchmarks.common import print_table

CHILD = r"""
import json, sys, time

def hwm_mb():  # peak RSS of this process image (VmHWM; ru_maxrss survives exec on Linux)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024

import numpy as np
from uavswarm.config import load_scenario
from uavswarm.sim.mission import run_scenario
n, steps = int(sys.argv[1]), int(sys.argv[2])
rss0 = hwm_mb()
side = 2.5 * n ** 0.5
cfg = load_scenario(preset="paper-cluster", overrides=[
    f"n_agents={n}", f"initial.side={side}", "initial.min_spacing=1.0",
    f"time.duration={steps * 0.05}", "time.record_every=10"])
t0 = time.perf_counter()
run = run_scenario(cfg)
dt = time.perf_counter() - t0
rss = hwm_mb()
res = run.result
rec = res.x.nbytes + sum(v.nbytes for v in res.signals.values())
print(json.dumps({"n": n, "steps": cfg.n_steps, "record_every": 10, "run_s": dt,
                  "rss_after_imports_mb": rss0, "peak_rss_mb": rss,
                  "recorded_mb": rec / 2**20, "recorded_samples": int(res.t.size),
                  "min_distance": float(res.min_distance.min())}))
"""


def run(quick: bool = False) -> dict[str, Any]:
    n = 20_000 if quick else 100_000
    steps = 10 if quick else 40
    proc = subprocess.run([sys.executable, "-c", CHILD, str(n), str(steps)], check=True,
                          capture_output=True, text=True)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    cols = ["N", "steps", "record_every", "recorded samples", "recorded MB",
            "RSS after imports MB", "peak RSS MB", "run s"]
    rows = [[out["n"], out["steps"], out["record_every"], out["recorded_samples"],
             out["recorded_mb"], out["rss_after_imports_mb"], out["peak_rss_mb"],
             out["run_s"]]]
    print_table("Benchmark 3: peak memory of a clustering-stage run (subprocess, VmHWM)",
                cols, rows)
    out.update({"columns": cols, "table": rows, "under_1GB": out["peak_rss_mb"] < 1024})
    return out
