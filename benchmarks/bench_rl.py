"""Benchmark: RL-environment throughput, ``uavswarm.rl.SwarmVectorEnv`` against VMAS.

Both step ``B`` environments of ``N`` agents with uniformly random actions, side by side in one
process, for batch sizes ``B = 1 .. 1024``:

* uavswarm: the ``paper-cruise`` task (double integrators, 4 RK4 substeps per control period,
  observations of the 8 nearest neighbours within ``d_0``, the five reward terms), and the
  ``paper-mission`` task (hybrid plant, hand-off check);
* VMAS ``navigation`` (holonomic agents to goals, 2 physics substeps) with its defaults (12-ray
  lidar per agent, agent-agent contact forces; up to ``B = 256``, seconds per step beyond)
  and with ``collisions=False`` (neither).

    python -m benchmarks.bench_rl [--quick] [--agents N]

Timed: ``step`` calls only (16 action sets drawn beforehand, cycled; collisions do not end
uavswarm's episodes here, as in VMAS), median of three timed blocks after a warm-up block (each
block at least 3 steps and 0.3 s); ``env-steps/s = B · steps/s``, ``agent-steps/s = N ·`` that.
VMAS rows appear when ``vmas`` (and CPU ``torch``) import: ``make bench-extra``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from benchmarks.common import machine, markdown_table, print_table, write_json
from uavswarm.config import load_scenario
from uavswarm.rl.vector import SwarmVectorEnv

BATCHES = (1, 4, 16, 64, 256, 1024)
QUICK_BATCHES = (1, 16, 256)
BLOCKS = 3


LIDAR_MAX_BATCH = 256
"""VMAS with lidar and contacts runs up to this batch (it takes seconds per step beyond)."""


def _median_rate(step: Any, min_steps: int = 3, min_time: float = 0.3) -> float:
    """Steps per second: the median over :data:`BLOCKS` timed blocks, each at least
    ``min_steps`` steps and ``min_time`` seconds, after a warm-up block."""
    step(min_steps)  # warm-up (numba compilation, caches)
    rates = []
    for _ in range(BLOCKS):
        done, t0 = 0, time.perf_counter()
        while done < min_steps or time.perf_counter() - t0 < min_time:
            step(1)
            done += 1
        rates.append(done / (time.perf_counter() - t0))
    return float(np.median(rates))


def _cycled_rate(step: Any, actions: Any) -> float:
    """:func:`_median_rate` of ``step(actions[i])``, cycling through the action sets."""
    count = [0]

    def run(k: int) -> None:
        for _ in range(k):
            step(actions[count[0] % len(actions)])
            count[0] += 1

    return _median_rate(run)


def uavswarm_rate(preset: str, b: int, n: int, n_steps: int = 16) -> float:
    """Vector-env steps per second (each step advances all ``b`` swarms)."""
    cfg = load_scenario(preset=preset, overrides=[f"n_agents={n}", "time.duration=1e6",
                                               "rl.terminate_on_collision=false"])
    env = SwarmVectorEnv(cfg, b, autoreset=True)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(env.action_low, env.action_high, (n_steps, b, n, env.action_size))

    return _cycled_rate(env.step, acts)


def vmas_rate(b: int, n: int, collisions: bool, n_steps: int = 16) -> float | None:
    try:
        import torch
        import vmas
    except Exception:  # optional extra
        return None
    env = vmas.make_env("navigation", num_envs=b, device="cpu", continuous_actions=True,
                        seed=0, n_agents=n, collisions=collisions)
    env.reset()
    gen = torch.Generator().manual_seed(0)
    acts = [[2 * torch.rand((b, 2), generator=gen) - 1 for _ in range(n)]
            for _ in range(n_steps)]

    return _cycled_rate(env.step, acts)


def run(quick: bool = False, n: int = 20) -> dict[str, Any]:
    try:
        import torch

        torch.set_num_threads(2)
        versions = {"torch": torch.__version__, "torch_cuda": torch.version.cuda}
        import vmas

        versions["vmas"] = vmas.__version__
    except Exception as e:
        versions = {"vmas": None, "reason": f"{type(e).__name__}: {e}"}
    batches = QUICK_BATCHES if quick else BATCHES
    impls: list[tuple[str, Any]] = [
        ("uavswarm paper-cruise", lambda b: uavswarm_rate("paper-cruise", b, n)),
        ("uavswarm paper-mission", lambda b: uavswarm_rate("paper-mission", b, n)),
    ]
    if versions.get("vmas"):
        impls += [
            (f"VMAS {versions['vmas']} navigation (lidar, contacts)",
             lambda b: vmas_rate(b, n, True) if b <= LIDAR_MAX_BATCH else None),
            (f"VMAS {versions['vmas']} navigation (collisions=False)",
             lambda b: vmas_rate(b, n, False)),
        ]
    rows: list[list[Any]] = []
    results = []
    for b in batches:
        for name, fn in impls:
            rate = fn(b)
            if rate is None:
                continue
            results.append({"impl": name, "batch": b, "agents": n, "steps_per_s": rate,
                            "env_steps_per_s": rate * b, "agent_steps_per_s": rate * b * n})
            rows.append([name, n, b, rate, rate * b, rate * b * n])
    cols = ["implementation", "agents", "batch", "steps/s", "env-steps/s", "agent-steps/s"]
    print_table(f"RL environment throughput, {n} agents, random actions", cols, rows)
    ratios = []
    for b in batches:
        by = {r["impl"]: r["env_steps_per_s"] for r in results if r["batch"] == b}
        ours = by["uavswarm paper-cruise"]
        ratio = {name: ours / v for name, v in by.items() if name.startswith("VMAS")}
        ratios.append({"batch": b, "uavswarm_cruise_over": ratio})
    return {"agents": n, "versions": versions, "columns": cols, "table": rows,
            "results": results, "ratios": ratios, "markdown": markdown_table(cols, rows)}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--agents", type=int, default=20)
    ap.add_argument("--out", default="bench-results")
    args = ap.parse_args(argv)
    info = machine()
    print(f"machine: {info['cpu']}, {info['cores']} cores, load {info['load_avg_1_5_15']}")
    out = run(args.quick, args.agents)
    from pathlib import Path

    write_json(Path(args.out), "rl", {"machine": info, "quick": args.quick, **out,
                                      "load_avg_end": machine()["load_avg_1_5_15"]})
    print(out["markdown"])


if __name__ == "__main__":
    main()
