"""Whole ``uavswarm run`` commands at N = 10⁵: wall time and peak memory of the process, with the
summary (exact ``C``, ``C̄``), the trajectory file and the plots, as a user runs them.

    .venv/bin/python -m benchmarks.bench_whole_run [--n 100000] [--duration 2.0]

Each preset runs twice in a fresh subprocess (the first fills the numba cache); the second is
reported.  The start square is widened to ``initial.side`` so that N UAVs fit 2 m apart.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from benchmarks.common import print_table
from uavswarm.placement import side_for

PRESETS = ("paper-cruise", "paper-cluster", "paper-mission")


def _side(n: int) -> float:
    """A start square 3 % wider than the one that fits ``n`` UAVs 2 m apart comfortably."""
    return 1.03 * side_for(n, 2, 2.0)

_CHILD = """
import resource, subprocess, sys, time
t0 = time.perf_counter()
p = subprocess.run(sys.argv[1:], capture_output=True, text=True)
wall = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
print(p.returncode, wall, peak)
if p.returncode:
    print(p.stderr[-2000:], file=sys.stderr)
"""


def _one(preset: str, n: int, duration: float, side: float, out: Path) -> tuple[float, float]:
    cli = [str(Path(sys.executable).with_name("uavswarm")), "run", "--preset", preset,
           "--set", f"n_agents={n}", "--set", f"initial.side={side:.0f}",
           "--set", f"time.duration={duration}", "--set", "time.record_every=10",
           "--out", str(out), "--quiet"]
    proc = subprocess.run([sys.executable, "-c", _CHILD, *cli], capture_output=True, text=True,
                          check=True)
    rc, wall, peak = proc.stdout.split()
    if int(rc) != 0:
        raise RuntimeError(f"{preset} failed: {proc.stderr}")
    return float(wall), float(peak)


def run(n: int = 100_000, duration: float = 2.0) -> dict[str, Any]:
    side = _side(n)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for preset in PRESETS:
            _one(preset, n, duration, side, Path(tmp) / f"{preset}-warm")
            wall, peak = _one(preset, n, duration, side, Path(tmp) / preset)
            files = sorted(p.name for p in (Path(tmp) / preset).iterdir())
            rows.append([preset, n, duration, round(side), wall, peak, ", ".join(files)])
    cols = ["preset", "N", "simulated s", "initial.side m", "wall s", "peak RSS MB", "wrote"]
    print_table(f"Whole `uavswarm run` commands at N = {n} (warm numba cache)", cols, rows)
    return {"columns": cols, "table": rows}


def phases(n: int = 100_000, duration: float = 2.0, preset: str = "paper-mission") -> None:
    """Where one run's time goes, in this process (run it after :func:`run` for warm caches)."""
    from uavswarm.config import load_scenario
    from uavswarm.io.trajectory import to_dataset
    from uavswarm.sim.mission import initial_conditions, run_scenario, seed_streams
    from uavswarm.sim.summary import summarize
    from uavswarm.viz.plots import save_run_plots

    cfg = load_scenario(preset=preset, overrides=[
        f"n_agents={n}", f"initial.side={_side(n):.0f}",
        f"time.duration={duration}", "time.record_every=10"])
    t = [time.perf_counter()]
    initial_conditions(cfg, seed_streams(cfg.seed)[0])
    t.append(time.perf_counter())
    res = run_scenario(cfg)
    t.append(time.perf_counter())
    summarize(res)
    t.append(time.perf_counter())
    with tempfile.TemporaryDirectory() as tmp:
        save_run_plots(to_dataset(res), Path(tmp))
    t.append(time.perf_counter())
    rows = [["spaced start (alone)", t[1] - t[0]],
            [f"run_scenario ({cfg.n_steps} control samples, start included)", t[2] - t[1]],
            ["summary (exact C, C̄ and the rest)", t[3] - t[2]], ["plots", t[4] - t[3]]]
    print_table(f"{preset}, N = {n}: seconds per phase", ["phase", "s"], rows)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--duration", type=float, default=2.0)
    args = ap.parse_args(argv)
    run(args.n, args.duration)
    phases(args.n, args.duration)


if __name__ == "__main__":
    main()
