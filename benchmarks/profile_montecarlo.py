"""Where the batched Monte-Carlo's time goes: cProfile of one ``run_scenario`` of the clustering
stage, 1000 seeds × 20 UAVs, 5 s (benchmark 2's case), after a warm-up; then the engine run
alone (from the same starts, as benchmark 2 times it) with the compiled kernels wrapped in
timers, per control period: lane kernel, RK4 kernel, the sample cache's comparison and copy,
and the rest (the engine's Python glue), in float64 and float32.

    .venv/bin/python -m benchmarks.profile_montecarlo [--seeds 1000] [--top 15]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time

from uavswarm.config import load_scenario
from uavswarm.sim.mission import run_scenario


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
    _kernel_split(cfg, seeds)


KERNELS = ("cluster_sample_lanes", "unicycle_rk4_lanes", "same_contents", "copy_into")


def _kernel_split(cfg, seeds: list[int], repeats: int = 3) -> None:
    """ms per control period in each compiled kernel of :data:`KERNELS` and in the rest."""
    from benchmarks.bench_montecarlo import _cfg, _engine_run
    from uavswarm import kernels

    x0 = run_scenario(cfg, seeds=seeds).result.x[:, 0]
    spent: dict[str, float] = {}
    originals = {name: getattr(kernels, name) for name in KERNELS}
    # patched in the package and in the defining module (pairs.py imports the cache's kernels
    # from uavswarm.kernels.cache at call time)
    homes = [(name, (kernels, sys.modules[fn.__module__]))
             for name, fn in originals.items()]

    def timed(name, fn):
        def call(*a):
            t0 = time.perf_counter()
            out = fn(*a)
            spent[name] = spent.get(name, 0.0) + time.perf_counter() - t0
            return out
        return call

    try:
        for name, mods in homes:
            for mod in mods:
                setattr(mod, name, timed(name, originals[name]))
        for prec in ("float64", "float32"):
            c = _cfg(cfg.time.duration, "auto", prec)
            _engine_run(c, x0)  # warm-up
            for _ in range(repeats):
                spent.clear()
                t0 = time.perf_counter()
                _engine_run(c, x0)
                total = time.perf_counter() - t0
                per = 1e3 / cfg.n_steps
                parts = ", ".join(f"{k} {v * per:.2f}" for k, v in spent.items())
                print(f"{prec}: {total * per:.2f} ms per control period: {parts}, rest "
                      f"{(total - sum(spent.values())) * per:.2f}")
    finally:
        for name, mods in homes:
            for mod in mods:
                setattr(mod, name, originals[name])


if __name__ == "__main__":
    main()
