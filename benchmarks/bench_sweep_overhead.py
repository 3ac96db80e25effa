"""Per-case overhead of the sweep machinery against running the same cases directly.

Side by side, in one process and one run:

* **direct** -- the same tasks (same configs, same seed batches) run in this process, one after
  the other: ``run_scenario(cfg, seeds)`` + ``summarize`` and nothing else;
* **sweep** -- ``run_sweep`` of the same sweep on an already started, warmed local cluster of
  ONE worker process (so both sides use one core): expansion, hashing, manifest, task
  submission, transfer of results, Parquet parts, progress, resume check.

Overhead = (sweep - direct) / direct, in wall time and in CPU time (this process -- client,
scheduler and nanny of the local cluster live here -- plus the worker processes, via psutil);
CPU time is the robust figure on a shared, loaded machine.  Both sides are repeated
``--repeat`` times interleaved and the best of each is kept.  Cluster start-up (a fixed cost
per command, not per case) is reported apart, and so is the wall time of the same sweep on
the default local cluster (one worker per core).

    .venv/bin/python benchmarks/bench_sweep_overhead.py                  # paper mission, 48 cases
    .venv/bin/python benchmarks/bench_sweep_overhead.py --preset paper-cluster \\
        --set n_agents=5 --set time.duration=2 --seeds 50                # tiny cases, worst case
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

import psutil

from uavswarm import sweep as sw
from uavswarm.config import Scenario
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize


def sweep_text(preset: str, sets: list[str], seeds: int, batch_size: int) -> str:
    grid = ('"cruise.law" = ["clrco", "power"]\n"field.schedule" = ["segmented", "fixed"]\n'
            if preset != "paper-cluster" else
            '"field.schedule" = ["segmented", "fixed"]\n"cluster.k" = [2.0, 5.0]\n')
    return (f'name = "bench"\nseeds = {seeds}\n[base]\npreset = "{preset}"\n'
            f"set = {json.dumps(sets)}\n[grid]\n{grid}"
            f"[execution]\nbatch_size = {batch_size}\n")


def cpu_seconds() -> float:
    """CPU time of this process and all its children (the local cluster's workers)."""
    me = psutil.Process()
    total = 0.0
    for p in [me, *me.children(recursive=True)]:
        try:
            t = p.cpu_times()
        except psutil.NoSuchProcess:
            continue
        total += t.user + t.system
    return total


def run_direct(sweep: sw.Sweep, n_workers: int) -> tuple[float, float]:
    c0, t0 = cpu_seconds(), time.perf_counter()
    n = 0
    for task in sw.plan_tasks(sweep, sweep.cases, n_workers):
        cfg = Scenario.model_validate(task["config"])
        rows = summarize(run_scenario(cfg, seeds=[s for _, s in task["cases"]]))
        n += len(rows)
    assert n == len(sweep)
    return time.perf_counter() - t0, cpu_seconds() - c0


def run_swept(sweep: sw.Sweep, client, root: Path) -> tuple[float, float]:
    out = Path(tempfile.mkdtemp(dir=root))
    c0, t0 = cpu_seconds(), time.perf_counter()
    rep = sw.run_sweep(sweep, out, client=client, progress=False)
    dt, dc = time.perf_counter() - t0, cpu_seconds() - c0
    assert rep.done == len(sweep), rep.line()
    shutil.rmtree(out)
    return dt, dc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-mission")
    ap.add_argument("--set", action="append", default=None, dest="sets",
                    help="base override (default for paper-mission: time.duration=30)")
    ap.add_argument("--seeds", type=int, default=12, help="seeds per grid point (4 points)")
    ap.add_argument("--batch-size", type=int, default=0, help="0: automatic")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--no-parallel", action="store_true",
                    help="skip the default-cluster wall-time run")
    ap.add_argument("--json", type=Path, default=None, help="also write the numbers here")
    a = ap.parse_args()
    sets = a.sets if a.sets is not None else (
        ["time.duration=30"] if a.preset == "paper-mission" else [])
    sweep = sw.parse_sweep(sweep_text(a.preset, sets, a.seeds, a.batch_size), "bench")
    n = len(sweep)
    root = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    warm = sw.parse_sweep(sweep_text(a.preset, sets, 1, 1), "warm")
    res: dict[str, object] = {"preset": a.preset, "set": sets, "cases": n}
    try:
        run_direct(warm, 1)  # imports and caches in this process
        t0 = time.perf_counter()
        with sw.open_client(workers=1) as client:
            res["cluster_start_s"] = time.perf_counter() - t0
            run_swept(warm, client, root)  # imports on the worker
            d_runs, s_runs = [], []
            for _ in range(a.repeat):
                d_runs.append(run_direct(sweep, 1))
                s_runs.append(run_swept(sweep, client, root))
        res["tasks"] = len(sw.plan_tasks(sweep, sweep.cases, 1))
        direct = [round(w, 3) for w, _ in d_runs]
        swept = [round(w, 3) for w, _ in s_runs]
        d_cpu = min(c for _, c in d_runs)
        s_cpu = min(c for _, c in s_runs)
        res["direct_s"], res["sweep_s"] = min(direct), min(swept)
        res["direct_cpu_s"], res["sweep_cpu_s"] = d_cpu, s_cpu
        res["direct_runs"], res["sweep_runs"] = d_runs, s_runs
        over = (min(swept) - min(direct)) / min(direct)
        over_cpu = (s_cpu - d_cpu) / d_cpu
        res["overhead_fraction_wall"] = over
        res["overhead_fraction_cpu"] = over_cpu
        res["overhead_per_case_ms_wall"] = 1e3 * (min(swept) - min(direct)) / n
        res["overhead_per_case_ms_cpu"] = 1e3 * (s_cpu - d_cpu) / n
        res["direct_per_case_ms"] = 1e3 * min(direct) / n
        if not a.no_parallel:
            t0 = time.perf_counter()
            with sw.open_client() as client:
                t1 = time.perf_counter()
                wall, _ = run_swept(sweep, client, root)
            res["default_workers"] = sw.default_workers()
            res["default_cluster_sweep_s"] = wall
            res["default_cluster_total_s"] = time.perf_counter() - t0
            res["default_cluster_start_s"] = t1 - t0
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print(f"{a.preset} {' '.join(sets)}: {n} cases in {res['tasks']} tasks (1 worker)")
    print(f"  direct (same batches, in process)  wall {res['direct_s']:8.2f} s  cpu "
          f"{d_cpu:8.2f} s   {res['direct_per_case_ms']:8.2f} ms/case   wall runs {direct}")
    print(f"  sweep  (1-worker local cluster)    wall {res['sweep_s']:8.2f} s  cpu "
          f"{s_cpu:8.2f} s   {1e3 * res['sweep_s'] / n:8.2f} ms/case   wall runs {swept}")
    print(f"  overhead: cpu {100 * over_cpu:+.1f} % ({res['overhead_per_case_ms_cpu']:+.2f} "
          f"ms/case), wall {100 * over:+.1f} % ({res['overhead_per_case_ms_wall']:+.2f} "
          f"ms/case); cluster start {res['cluster_start_s']:.1f} s (once per command)")
    if not a.no_parallel:
        print(f"  default cluster ({res['default_workers']} workers): sweep "
              f"{res['default_cluster_sweep_s']:.2f} s, with start/stop "
              f"{res['default_cluster_total_s']:.2f} s")
    if a.json:
        a.json.write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
