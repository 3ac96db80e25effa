"""Where the batched Monte-Carlo's time goes: cProfile of one ``run_scenario`` of the clustering
stage, 1000 seeds × 20 UAVs, 5 s (benchmark 2's case), after a warm-up.

    .venv/bin/python -m benchmarks.profile_montecarlo [--seeds 1000] [--top 15]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time

from uavswarm.config import load_scenario
from uavswarm.mission import run_scenario


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=1000, help="batch size (seeds)")
    ap.add_argument("--top", type=int, default=15, help="functions to list")
    args = ap.parse_args(argv)
    cfg = load_scenario(preset="paper-cluster",
                        overrides=["time.duration=5.0", "time.record_every=10"])
    seeds = list(range(args.seeds))
    run_scenario(cfg, seeds=seeds[:4])  # warm-up (numba)
    t0 = time.perf_counter()
    run_scenario(cfg, seeds=seeds)
    print(f"run_scenario, {args.seeds} seeds, {cfg.n_steps} steps: "
          f"{time.perf_counter() - t0:.3f} s unprofiled")
    prof = cProfile.Profile()
    prof.enable()
    run_scenario(cfg, seeds=seeds)
    prof.disable()
    pstats.Stats(prof).sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()
