"""A Gymnasium single-agent view of one swarm: centralised control of all ``N`` UAVs.

The observation is every agent's observation stacked, ``(N · obs_size,)``; the action every
agent's command, ``(N · n_u,)``; the reward the mean of the agents' rewards.  Dynamics, spaces
and ends are those of :class:`~uavswarm.rl.vector.SwarmVectorEnv`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from uavswarm.config import Scenario
from uavswarm.rl.env import box, render_episode
from uavswarm.rl.vector import SwarmVectorEnv, scenario_from

Array = np.ndarray


class CentralisedSwarmEnv(gym.Env):
    """One controller for the whole swarm of ``cfg`` (scenario, TOML path or ``preset=``)."""

    # declared as gymnasium.Env declares it (an instance attribute, not a ClassVar)
    metadata: dict[str, Any] = {"render_modes": ["rgb_array"]}  # noqa: RUF012

    def __init__(self, cfg: Scenario | str | Path | None = None, *, preset: str | None = None,
                 overrides: list[str] | None = None, render_mode: str | None = None) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r}: use None or 'rgb_array'")
        self.render_mode = render_mode
        self.vector = SwarmVectorEnv(scenario_from(cfg, preset, overrides), 1,
                                     record=render_mode is not None)
        v, n = self.vector, self.vector.n_agents
        self.observation_space = box(np.tile(v.obs_low, n), np.tile(v.obs_high, n), np.float64)
        self.action_space = box(np.tile(v.action_low, n), np.tile(v.action_high, n), np.float32)

    @property
    def cfg(self) -> Scenario:
        return self.vector.cfg

    def reset(self, *, seed: int | None = None, options: dict | None = None
              ) -> tuple[Array, dict[str, Any]]:
        """New episode from ``seed`` (as ``uavswarm run``; default: the next unused seed)."""
        super().reset(seed=seed)
        obs, info = self.vector.reset(seed)
        return obs.reshape(-1), self._info(info)

    def step(self, action: Array) -> tuple[Array, float, bool, bool, dict[str, Any]]:
        obs, rew, term, trunc, info = self.vector.step(
            np.asarray(action, dtype=float).reshape(1, self.vector.n_agents, -1))
        return (obs.reshape(-1), float(rew.mean()), bool(term[0]), bool(trunc[0]),
                self._info(info))

    @staticmethod
    def _info(info: dict[str, Any]) -> dict[str, Any]:
        return {"stage": int(info["stage"][0]), "min_distance": float(info["min_distance"][0])}

    def render(self) -> Array | None:
        return None if self.render_mode is None else render_episode(self.vector)
