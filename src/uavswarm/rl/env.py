"""The cruise-and-cluster task as a PettingZoo ``ParallelEnv``: one swarm, agents ``uav_i``.

A thin dictionary view of :class:`~uavswarm.rl.vector.SwarmVectorEnv` with one member: spaces,
dynamics, rewards and ends are documented there and in ``docs/rl.md``.  Every agent ends at the
same step (the episode is the swarm's), so ``agents`` is emptied at once.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from uavswarm.config import Scenario
from uavswarm.rl.vector import SwarmVectorEnv, scenario_from

Array = np.ndarray


def box(low: Array, high: Array, dtype: Any) -> spaces.Box:
    return spaces.Box(low=np.asarray(low, dtype), high=np.asarray(high, dtype), dtype=dtype)


def render_episode(venv: SwarmVectorEnv) -> Array:
    """The paths so far (:func:`uavswarm.viz.plots.plot_trajectories` of the recorded episode)
    as an RGB array ``(H, W, 3)``."""
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from uavswarm.io.trajectory import to_dataset
    from uavswarm.rl.policy import episode_run
    from uavswarm.viz.plots import plot_trajectories

    ep = venv.episode()
    sig = {"velocity": ep.velocity} if venv.plant.extras else {}
    if ep.stage is not None:
        sig["stage"] = ep.stage
    run = episode_run(venv, sig)
    fig = plot_trajectories(to_dataset(run))
    canvas = fig.canvas
    assert isinstance(canvas, FigureCanvasAgg)  # uavswarm.viz.plots selects the Agg backend
    canvas.draw()
    rgb = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return rgb


class SwarmParallelEnv(ParallelEnv):
    """PettingZoo parallel environment of one swarm of the scenario ``cfg`` (a
    :class:`Scenario`, a TOML path, or ``preset=`` a preset name; ``overrides`` as
    ``uavswarm run --set``).  ``render_mode="rgb_array"`` keeps the episode and draws its paths.
    """

    metadata: ClassVar[dict[str, Any]] = {"name": "uavswarm_v0", "render_modes": ["rgb_array"],
                                          "is_parallelizable": True}

    def __init__(self, cfg: Scenario | str | Path | None = None, *, preset: str | None = None,
                 overrides: list[str] | None = None, render_mode: str | None = None) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r}: use None or 'rgb_array'")
        scenario = scenario_from(cfg, preset, overrides)
        self.render_mode = render_mode
        self.vector = SwarmVectorEnv(scenario, 1, record=render_mode is not None)
        self.possible_agents = [f"uav_{i}" for i in range(scenario.n_agents)]
        self.agents: list[str] = []
        v = self.vector
        # one space object per agent, so that each is seeded on its own
        self.observation_spaces = {a: box(v.obs_low, v.obs_high, np.float64)
                                   for a in self.possible_agents}
        self.action_spaces = {a: box(v.action_low, v.action_high, np.float32)
                              for a in self.possible_agents}
        self.state_space = spaces.Box(-np.inf, np.inf, (scenario.n_agents * v.plant.n_x,),
                                      np.float64)

    @property
    def cfg(self) -> Scenario:
        return self.vector.cfg

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    def _dicts(self, obs: Array, info: dict[str, Any]) -> tuple[dict, dict]:
        stage, dmin = int(info["stage"][0]), float(info["min_distance"][0])
        return ({a: obs[0, i] for i, a in enumerate(self.possible_agents)},
                {a: {"stage": stage, "min_distance": dmin} for a in self.possible_agents})

    def reset(self, seed: int | None = None, options: dict | None = None
              ) -> tuple[dict[str, Array], dict[str, dict]]:
        """New episode; the initial state comes from ``seed`` as in ``uavswarm run`` (default:
        the scenario's seed, then the next unused ones)."""
        obs, info = self.vector.reset(seed)
        self.agents = list(self.possible_agents)
        return self._dicts(obs, info)

    def step(self, actions: dict[str, Array]) -> tuple[dict, dict, dict, dict, dict]:
        if not self.agents:
            raise RuntimeError("the episode has ended: call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {', '.join(missing[:5])}: every live agent acts")
        act = np.stack([np.asarray(actions[a], dtype=float) for a in self.possible_agents])
        obs, rew, term, trunc, info = self.vector.step(act[None])
        obs_d, info_d = self._dicts(obs, info)
        t, tr = bool(term[0]), bool(trunc[0])
        rew_d = {a: float(rew[0, i]) for i, a in enumerate(self.possible_agents)}
        term_d = dict.fromkeys(self.possible_agents, t)
        trunc_d = dict.fromkeys(self.possible_agents, tr)
        if t or tr:
            self.agents = []
        return obs_d, rew_d, term_d, trunc_d, info_d

    def state(self) -> Array:
        """The global state: every UAV's plant state, flattened (``[x, y, v_x, v_y]`` per UAV
        for double integrators, ``[x, y, θ]`` unicycles, ``[x, y, v_x, v_y, θ]`` mission)."""
        x = self.vector.x
        assert x is not None, "call reset() first"
        return np.nan_to_num(x[0].reshape(-1))

    def render(self) -> Array | None:
        if self.render_mode is None:
            return None
        return render_episode(self.vector)

    def close(self) -> None:
        pass


def make_env(cfg: Scenario | str | Path | None = None, *, preset: str | None = None,
             overrides: list[str] | None = None, render_mode: str | None = None
             ) -> SwarmParallelEnv:
    """:class:`SwarmParallelEnv` of a scenario, a TOML file or a preset."""
    return SwarmParallelEnv(cfg, preset=preset, overrides=overrides, render_mode=render_mode)
