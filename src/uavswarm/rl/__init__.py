"""Reinforcement-learning interfaces to the cruise-and-cluster task.

* :class:`SwarmParallelEnv` -- a PettingZoo ``ParallelEnv`` (one swarm, agents ``uav_i``);
* :class:`SwarmVectorEnv` -- many swarms at once, batch-first arrays (NumPy only);
* :class:`CentralisedSwarmEnv` -- a Gymnasium single-agent wrapper (the whole swarm's command);
* :func:`paper_policy` -- the paper's controller acting through the observations, and
  :func:`rollout` / :func:`rollout_run` to compare it with ``uavswarm run``.

The PettingZoo and Gymnasium classes need the optional extra ``rl`` (``pip install
uavswarm[rl]``); they are imported on first use, so :mod:`uavswarm.rewards` and the vector
environment work without it.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_WHERE = {
    "SwarmParallelEnv": "uavswarm.rl.env",
    "make_env": "uavswarm.rl.env",
    "SwarmVectorEnv": "uavswarm.rl.vector",
    "CentralisedSwarmEnv": "uavswarm.rl.wrappers",
    "paper_policy": "uavswarm.rl.policy",
    "PaperPolicy": "uavswarm.rl.policy",
    "rollout": "uavswarm.rl.policy",
    "rollout_run": "uavswarm.rl.policy",
    "reward_terms": "uavswarm.rewards",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    if name in _WHERE:
        return getattr(import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'uavswarm.rl' has no attribute {name!r}")
