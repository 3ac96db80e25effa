"""Train PPO (stable-baselines3) on a small cruise task and compare it with the paper's policy.

    python examples/train_ppo.py [--steps 20000] [--seed 0]

Needs the optional extra ``train`` (stable-baselines3 on a CPU build of torch, see docs/rl.md).
The task: 4 double-integrator UAVs start 30 m from the target and have 10 s (200 control
periods) to get there; centralised control through :class:`uavswarm.rl.CentralisedSwarmEnv`
with the actions rescaled to ``[-1, 1]`` and the observations normalised (``VecNormalize``).
It prints the mean episode return over the same evaluation seeds of a uniformly random policy,
of PPO after ``--steps`` environment steps, and of the paper's controller.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

from uavswarm.rl.policy import paper_policy
from uavswarm.rl.wrappers import CentralisedSwarmEnv

TASK = ["n_agents=4", "stage=\"cruise\"", "initial.center=[30.0, 0.0]", "initial.side=10.0",
        "time.duration=10.0", "rl.k_neighbours=3"]
EVAL_SEEDS = range(1000, 1010)


def make_env() -> CentralisedSwarmEnv:
    return CentralisedSwarmEnv(preset="paper-cruise", overrides=TASK)


def episode_return(env: CentralisedSwarmEnv, act, seed: int) -> float:
    obs, _ = env.reset(seed=seed)
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(act(obs))
        total += r
        done = term or trunc
    return total


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000, help="PPO environment steps")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    # RescaleAction builds its [-1, 1] box from float64 bounds
    warnings.filterwarnings("ignore", message=".*precision lowered by casting.*")
    try:
        from gymnasium.wrappers import RescaleAction
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    except ImportError as e:
        print(f"error: {e}; install the extra: pip install -e '.[train]' (torch first, CPU "
              "build: see docs/rl.md)", file=sys.stderr)
        return 2

    venv = VecNormalize(DummyVecEnv([lambda: RescaleAction(make_env(), -1.0, 1.0)]),
                        norm_obs=True, norm_reward=True)
    model = PPO("MlpPolicy", venv, n_steps=1024, batch_size=256, learning_rate=3e-4,
                seed=args.seed, verbose=0, device="cpu")
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    train_s = time.perf_counter() - t0
    venv.training = False

    env = make_env()
    lo, hi = env.action_space.low, env.action_space.high
    rng = np.random.default_rng(args.seed)

    def ppo(obs: np.ndarray) -> np.ndarray:
        a, _ = model.predict(venv.normalize_obs(obs[None]), deterministic=True)
        return lo + (a[0] + 1.0) * 0.5 * (hi - lo)

    pol = paper_policy(env)
    n = env.vector.n_agents

    def paper(obs: np.ndarray) -> np.ndarray:
        return pol(obs.reshape(1, n, -1)).reshape(-1)

    def random(obs: np.ndarray) -> np.ndarray:
        return rng.uniform(lo, hi)

    print(f"PPO: {args.steps} steps in {train_s:.0f} s; mean return over seeds "
          f"{EVAL_SEEDS.start}..{EVAL_SEEDS.stop - 1}:")
    for name, act in (("random", random), ("PPO", ppo), ("paper policy", paper)):
        returns = []
        for s in EVAL_SEEDS:
            if name == "paper policy":
                pol.reset()
            returns.append(episode_return(env, act, s))
        print(f"  {name:13s} {np.mean(returns):9.2f}  (min {np.min(returns):.2f}, "
              f"max {np.max(returns):.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
