"""Roll the paper's controller out on the RL environment and compare its metrics with
``uavswarm run`` on the same scenario and seed.

    python examples/rl_paper_policy.py [--preset paper-mission] [--set key=value ...]

Every UAV observes all the others (``rl.k_neighbours = N - 1``), so the policy's pair field is
the whole swarm's; prints each metric of both and the largest relative difference.
"""

from __future__ import annotations

import argparse

import numpy as np

from uavswarm.config import load_scenario
from uavswarm.rl.policy import rollout_run
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="paper-mission")
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    cfg = load_scenario(preset=args.preset, overrides=args.overrides)
    cfg = load_scenario(preset=args.preset,
                        overrides=[*args.overrides, f"rl.k_neighbours={cfg.n_agents - 1}"])
    run = summarize(run_scenario(cfg))[0]
    env = summarize(rollout_run(cfg))[0]
    worst = 0.0
    print(f"{'metric':30s} {'uavswarm run':>22s} {'paper policy (env)':>22s}")
    for key, a in run.items():
        b = env[key]
        if not (np.isnan(a) and np.isnan(b)):
            worst = max(worst, 0.0 if a == b else abs(a - b) / max(abs(a), 1e-300))
        print(f"{key:30s} {a:22.15g} {b:22.15g}")
    print(f"{cfg.name}, N = {cfg.n_agents}, {cfg.time.duration:g} s, seed {cfg.seed}: largest "
          f"relative difference {worst:.2g}")


if __name__ == "__main__":
    main()
