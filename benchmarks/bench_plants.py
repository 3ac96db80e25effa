"""Cost of the vehicle models: wall seconds per simulated second of the paper mission on the
point mass (``mission_hybrid``), ``lagged``, ``quad`` and ``rotorpy`` plants, side by side in one
process, N = 10, 20, 1000 (issue 11).

    .venv/bin/python -m benchmarks.bench_plants [--out bench-results]

Two numbers per case: the whole run (``run_scenario``: controllers, pair field, plant, record)
and the plant alone (``plant.advance`` from the same start with a zero command).  Each case runs
once untimed first (numba compilation, rotorpy import), then the timed run from ``t = 0``: the
first seconds of the cruise stage.  rotorpy at N = 1000 is timed over fewer simulated seconds
(its cost per UAV-step is constant, so the rate is an estimate of a longer run).  N = 1000 starts
from a square wide enough to place 1000 UAVs 2 m apart.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from benchmarks.common import machine, markdown_table, print_table, write_json
from uavswarm.config import load_scenario
from uavswarm.placement import side_for
from uavswarm.sim.mission import plant_of, run_scenario

PLANTS = ("mission_hybrid", "lagged", "quad", "rotorpy")
SIZES = (10, 20, 1000)


def sim_seconds(plant: str, n: int, quick: bool) -> float:
    if plant == "rotorpy":
        return 0.25 if n >= 1000 else 1.0
    return (1.0 if n >= 1000 else 2.0) if quick else (2.0 if n >= 1000 else 5.0)


def scenario(plant: str, n: int, duration: float):
    sets = [f"plant.name={plant}", f"n_agents={n}", f"time.duration={duration}"]
    if n > 200:
        sets.append(f"initial.side={1.03 * side_for(n, 2, 2.0):.1f}")
    return load_scenario(preset="paper-mission", overrides=sets)


def time_case(plant: str, n: int, quick: bool) -> dict[str, float]:
    dur = sim_seconds(plant, n, quick)
    run_scenario(scenario(plant, n, 0.1))  # compile / import
    cfg = scenario(plant, n, dur)
    t0 = time.perf_counter()
    run_scenario(cfg)
    whole = (time.perf_counter() - t0) / dur
    pl = plant_of(cfg)
    rng = np.random.default_rng(0)
    p0 = rng.uniform(0, 60, (1, n, 2))
    x = pl.init({"p": p0, "v": np.zeros_like(p0), "theta": np.zeros((1, n))})
    u = (np.zeros((1, n, 2)), np.zeros((1, n, 2)), np.zeros(1, int))
    d = np.zeros((1, n, pl.n_d))
    steps = round(dur / cfg.time.Tc)
    t0 = time.perf_counter()
    for _ in range(steps):
        x = pl.advance(x, u, d, cfg.time.Tc)
    plant_only = (time.perf_counter() - t0) / dur
    return {"plant": plant, "n": n, "sim_s": dur, "whole_run_s_per_sim_s": whole,
            "plant_s_per_sim_s": plant_only}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("bench-results"))
    ap.add_argument("--quick", action="store_true", help="fewer simulated seconds")
    args = ap.parse_args()
    rows = []
    for n in SIZES:
        for plant in PLANTS:
            r = time_case(plant, n, args.quick)
            rows.append(r)
            print(f"N={n:5d} {plant:15s} whole {r['whole_run_s_per_sim_s']:.4g} s/s, plant "
                  f"{r['plant_s_per_sim_s']:.4g} s/s ({r['sim_s']} s simulated)", flush=True)
    by = {(r["plant"], r["n"]): r for r in rows}
    cols = ["N", *[f"{p} whole / plant" for p in PLANTS], "rotorpy / quad (whole)"]
    table = []
    for n in SIZES:
        cells = [f"{by[p, n]['whole_run_s_per_sim_s']:.3g} / {by[p, n]['plant_s_per_sim_s']:.3g}"
                 for p in PLANTS]
        ratio = by["rotorpy", n]["whole_run_s_per_sim_s"] / by["quad", n]["whole_run_s_per_sim_s"]
        table.append([n, *cells, f"{ratio:.0f}x"])
    print_table("wall seconds per simulated second (paper mission, cruise stage)", cols, table)
    print(markdown_table(cols, table))
    write_json(args.out, "bench_plants", {"machine": machine(), "rows": rows})


if __name__ == "__main__":
    main()
