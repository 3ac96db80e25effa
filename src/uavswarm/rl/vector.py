"""Many swarms at once: the batched RL environment (NumPy arrays, batch first, no PettingZoo).

:class:`SwarmVectorEnv` steps ``B`` swarms of ``N`` agents of one scenario on the plants, pair
field and disturbances of :func:`uavswarm.sim.mission.run_scenario`, one control period per step:
the command is held while the plant takes ``time.n_sub`` RK4 substeps, and the sample-time
events (gusts, the cruise -> cluster hand-off, position-sensor noise) happen in the same order as
in :func:`uavswarm.sim.engine.simulate`, each member drawing from its own seeded streams.  So a
policy that issues the commands of the scenario's controller reproduces ``uavswarm run``.

Actions ``(B, N, n_u)``, clipped to the box :attr:`action_low` .. :attr:`action_high`:

* ``cruise`` (double integrators): the acceleration ``a (dim)``, ``|a_k| ≤ cruise.a_max``;
* ``cluster`` (unicycles): ``(v, ω)`` within ``cluster.v_max`` (``v ≥ 0`` with
  ``cluster.v_nonneg``) and ``cluster.omega_max``;
* ``mission``: ``(a_x, a_y, v, ω)``; a swarm in its cruise stage moves by ``a`` and ignores
  ``(v, ω)``, in its cluster stage the reverse.  The hand-off happens when every UAV is within
  ``mission.r_switch`` of ``p_O`` (the ``radius`` rule; the ``sliding`` rules need the
  controller's sliding variable, which is no part of the task).

Observations: :mod:`uavswarm.rl.observations`.  Rewards: :mod:`uavswarm.rewards`.
An episode ends (``terminated``) on a collision (two UAVs closer than ``field.d_s``, unless
``rl.terminate_on_collision = false``) or a non-finite state, and is truncated after
``time.duration``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm import metrics as M
from uavswarm.config import (
    ConfigError,
    Scenario,
    apply_overrides,
    build_scenario,
    load_scenario,
)
from uavswarm.control.cluster import heading_vector
from uavswarm.rewards import Transition, total_reward
from uavswarm.rl.observations import Layout, neighbour_rows, observe
from uavswarm.sim.engine import gust_edit
from uavswarm.sim.mission import (
    disturbance_of,
    gusts_of,
    initial_conditions,
    pair_field_of,
    plant_of,
    seed_streams,
)
from uavswarm.stages import heading_handoff

Array = np.ndarray

COMPILED_SENSING_MAX_N = 2048
"""Up to this many agents per swarm the neighbour rows come from one compiled all-pairs pass
(:func:`uavswarm.rl.kernels.sense`); above, from a k-d tree per swarm."""

STAGES = ("cruise", "cluster", "mission")
"""The scenario stages with an RL environment (the paper's task)."""


def scenario_from(cfg: Scenario | str | Path | None = None, preset: str | None = None,
                  overrides: list[str] | None = None) -> Scenario:
    """A scenario given as an object, a TOML path or a preset name, with ``key=value``
    overrides -- validated as by ``uavswarm run`` (a bad key is a one-line
    :class:`ConfigError`)."""
    if isinstance(cfg, Scenario):
        if not overrides:
            return cfg
        return build_scenario(apply_overrides(cfg.model_dump(), overrides),
                              f"scenario {cfg.name!r} with overrides")
    return load_scenario(cfg, preset, overrides or [])


def check_scenario(cfg: Scenario) -> None:
    """Raise :class:`ConfigError` for a scenario the environment cannot run."""
    if cfg.stage not in STAGES:
        raise ConfigError(f"stage = {cfg.stage!r}: the RL environment runs the paper's task; "
                          f"use stage = {', '.join(map(repr, STAGES))}")
    if cfg.stage == "mission" and cfg.mission.switch != "radius":
        raise ConfigError(f"mission.switch = {cfg.mission.switch!r}: the RL environment hands "
                          "over by position only; use mission.switch = 'radius'")


def action_box(cfg: Scenario) -> tuple[Array, Array]:
    """``(low, high)`` of one agent's command (see the module docstring)."""
    a = cfg.cruise.a_max
    c = cfg.cluster
    acc = (np.full(cfg.dim, -a), np.full(cfg.dim, a))
    uni = (np.array([0.0 if c.v_nonneg else -c.v_max, -c.omega_max]),
           np.array([c.v_max, c.omega_max]))
    if cfg.stage == "cruise":
        return acc
    if cfg.stage == "cluster":
        return uni
    return np.concatenate([acc[0], uni[0]]), np.concatenate([acc[1], uni[1]])


def finite(x: Array) -> Array:
    """``x`` with non-finite entries as 0 (checked first: the copy is rare)."""
    return x if np.isfinite(x).all() else np.nan_to_num(x, nan=0.0, posinf=0.0, neginf=0.0)


@dataclass
class Episode:
    """The samples of the current episodes (every control sample), ``(B, T, ...)``."""

    t: Array
    x: Array
    min_distance: Array
    velocity: Array
    stage: Array | None
    switch_time: Array
    seeds: list[int]


class SwarmVectorEnv:
    """``num_envs`` swarms of the scenario ``cfg`` stepped together.

    ``reset(seed)`` seeds member ``m`` with ``seed + m`` -- the seeds of ``uavswarm run --seeds
    num_envs`` -- and a later ``reset()`` goes on with the next unused seeds.  With
    ``autoreset``, a member whose episode ended starts a new one (next unused seed) inside
    :meth:`step`, whose ``info["final_observation"]`` then holds the last observation of the
    ended one.  With ``record``, every sample of the current episodes is kept
    (:meth:`episode`)."""

    def __init__(self, cfg: Scenario, num_envs: int = 1, *, autoreset: bool = False,
                 record: bool = False) -> None:
        check_scenario(cfg)
        if num_envs < 1:
            raise ValueError(f"num_envs = {num_envs}: need at least 1")
        self.cfg = cfg
        self.num_envs = num_envs
        self.n_agents = cfg.n_agents
        self.dim = cfg.dim
        self.autoreset = autoreset
        self.record = record
        self.p_o = np.asarray(cfg.field.p_o, float)
        self.ctx = cfg.stage_context()
        self.field = pair_field_of(cfg)
        self.plant: Any = plant_of(cfg)
        self.disturbance = disturbance_of(cfg, self.plant)
        self.gusts = sorted(gusts_of(cfg), key=lambda g: g.t)
        stage = cfg.stage
        self.layout = Layout(cfg.dim, cfg.rl.k_neighbours, heading=stage != "cruise",
                             stage=stage == "mission")
        self.sensing_range = (cfg.rl.sensing_range if cfg.rl.sensing_range is not None
                              else cfg.field.d0)
        self.action_low, self.action_high = action_box(cfg)
        self.action_scale = np.maximum(np.abs(self.action_low), np.abs(self.action_high))
        self.obs_low, self.obs_high = self.layout.bounds()
        self.reward_weights = dict(cfg.rl.reward)
        self.Tc, self.n_sub, self.n_steps = cfg.time.Tc, cfg.time.n_sub, cfg.n_steps
        n_d = self.plant.n_d
        wind = self.disturbance.wind
        self.d_const = np.broadcast_to(np.zeros(n_d) if wind is None else np.asarray(wind, float),
                                       (num_envs, cfg.n_agents, n_d))
        self.noise_std = np.broadcast_to(
            np.asarray(self.disturbance.input_noise_std, float), (n_d,))
        self._next_seed = cfg.seed
        self._episode: list[tuple[Array, Array, Array | None, Array]] = []
        self.x: Array | None = None

    # ------------------------------------------------------------------ sizes
    @property
    def obs_size(self) -> int:
        return self.layout.size

    @property
    def action_size(self) -> int:
        return self.action_low.size

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | None = None) -> tuple[Array, dict[str, Any]]:
        """Start every member's episode; returns ``(obs (B, N, obs_size), info)``."""
        b, n = self.num_envs, self.n_agents
        if seed is not None:
            self._next_seed = int(seed)
        self.x = np.empty((b, n, self.plant.n_x))
        self.k = np.zeros(b, dtype=int)
        self.stage = np.zeros(b, dtype=int)
        self.gust_i = np.zeros(b, dtype=int)
        self.u_prev = np.zeros((b, n, self.action_size))
        self.v_cmd = np.zeros((b, n))
        self.switch_time = np.full(b, np.nan)
        self.seeds = np.zeros(b, dtype=np.int64)
        self.rngs: list[np.random.Generator | None] = [None] * b
        self.p_meas = np.empty((b, n, self.dim))
        self.min_distance = np.empty(b)
        self._start(np.arange(b))
        obs = self._observe()
        if self.record:
            self._episode = [self._snapshot()]
        return obs, self._info(np.zeros(b, bool), np.zeros(b, bool))

    def _start(self, members: Array) -> None:
        """Draw new episodes for ``members`` from the next unused seeds and sample them."""
        assert self.x is not None  # allocated by reset()
        noisy = self.disturbance.is_random
        for m in members:
            s = self._next_seed
            self._next_seed += 1
            init, dist = seed_streams(s, noisy)
            ic = initial_conditions(self.cfg, init)
            self.x[m] = self.plant.init({key: val[None] for key, val in ic.items()})[0]
            self.seeds[m], self.rngs[m] = s, dist
            self.k[m] = self.stage[m] = self.gust_i[m] = 0
            self.u_prev[m] = 0.0
            self.v_cmd[m] = 0.0
            self.switch_time[m] = np.nan
        self._sample(members)

    def _rng(self, m: int) -> np.random.Generator:
        """Member ``m``'s disturbance stream (there is one whenever the disturbance is random)."""
        rng = self.rngs[m]
        assert rng is not None
        return rng

    # ------------------------------------------------------------------ sample-time events
    def _sample(self, members: Array) -> None:
        """Gusts due, the stage hand-off, the minimum distance and the measured positions of
        ``members`` at their current sample (the order of :func:`uavswarm.sim.engine.simulate`)."""
        assert self.x is not None  # allocated by reset()
        t = self.k * self.Tc
        if self.gusts:
            for m in members:
                while (self.gust_i[m] < len(self.gusts)
                       and self.gusts[self.gust_i[m]].t <= t[m] + 1e-12):
                    self.x[m:m + 1] = self.plant.apply_edit(
                        self.x[m:m + 1], gust_edit(self.gusts[self.gust_i[m]]))
                    self.gust_i[m] += 1
        if self.cfg.stage == "mission":
            self._hand_off(members, t)
        pos = self.plant.positions(self.x)
        std = self.disturbance.position_noise_std
        if std > 0:
            for m in members:
                self.p_meas[m] = pos[m] + std * self._rng(m).standard_normal(
                    (self.n_agents, self.dim))
        else:
            self.p_meas[members] = pos[members]
        self._sense(pos)
        bad = ~np.isfinite(pos).all(axis=(-1, -2))
        dmin = self.nearest.min(axis=-1) if self.n_agents > 1 else np.full(len(pos), np.inf)
        self.min_distance[members] = np.where(bad, np.nan, dmin)[members]

    def _sense(self, pos: Array) -> None:
        """The neighbour rows of the measured positions, and the nearest-neighbour distances
        and pair-distance sums of the true ones (compiled up to
        :data:`COMPILED_SENSING_MAX_N` agents)."""
        b, n, dim = pos.shape
        k, r = self.layout.k, self.sensing_range
        v = np.ascontiguousarray(self.velocities())
        if n > COMPILED_SENSING_MAX_N:
            self.rows = neighbour_rows(self.p_meas, v, k, r)
            self.nearest = M.nearest_neighbour_distance(pos)
            self.pair_sum = None
            return
        from uavswarm.rl.kernels import sense_auto as sense

        self.rows = np.empty((b, n, k, 2 * dim + 1))
        self.nearest, per_agent = np.empty((b, n)), np.empty((b, n))
        sense(np.ascontiguousarray(pos), v, float(r), k, self.rows, self.nearest, per_agent)
        if self.disturbance.position_noise_std > 0:
            sense(self.p_meas, v, float(r), k, self.rows, np.empty((b, n)), np.empty((b, n)))
        self.pair_sum = 0.5 * per_agent.sum(axis=-1)

    def _hand_off(self, members: Array, t: Array) -> None:
        """Members whose UAVs are all within ``r_switch`` of ``p_O`` (from the second sample on,
        as in ``uavswarm run``) switch to the cluster stage with ``θ = atan2(v_y, v_x)``
        (towards ``p_O`` when at rest)."""
        assert self.x is not None  # allocated by reset()
        sel = np.zeros(self.num_envs, bool)
        sel[members] = True
        dist = np.linalg.norm(self.x[..., :2] - self.p_o, axis=-1)
        go = (sel & (self.stage == 0) & (self.k > 0)
              & np.all(dist <= self.cfg.r_switch, axis=-1))
        if not np.any(go):
            return
        self.x = self.plant.apply_edit(self.x, heading_handoff(self.plant, self.x, go, self.ctx))
        self.stage[go] = 1
        self.switch_time[go] = t[go]

    # ------------------------------------------------------------------ observation
    def velocities(self) -> Array:
        """Velocities ``(B, N, dim)``: the double-integrator state, or ``v_cmd h(θ)`` of the
        command being held on a unicycle."""
        x = self.x
        assert x is not None, "call reset() first"
        if self.cfg.stage == "cruise":
            return x[..., self.dim:]
        if self.cfg.stage == "cluster":
            return self.v_cmd[..., None] * heading_vector(x[..., 2])
        uni = self.v_cmd[..., None] * heading_vector(x[..., 4])
        return np.where((self.stage == 0)[:, None, None], x[..., 2:4], uni)

    def headings(self) -> Array | None:
        """Headings ``(B, N)``: the unicycle's ``θ``; in the cruise stage of a mission the
        direction of the velocity."""
        x = self.x
        assert x is not None, "call reset() first"
        if self.cfg.stage == "cluster":
            return x[..., 2]
        if self.cfg.stage == "mission":
            return np.where((self.stage == 0)[:, None], np.arctan2(x[..., 3], x[..., 2]),
                            x[..., 4])
        return None

    def _observe(self) -> Array:
        obs = observe(self.layout, self.p_meas, self.velocities(), self.p_o,
                      self.sensing_range, self.headings(), self.stage, self.rows)
        return finite(obs)

    # ------------------------------------------------------------------ step
    def command(self, a: Array, stage: Array | None = None) -> Any:
        """The plant's command for actions ``a`` (a mission's: ``(a, (v, ω), stage)``, by
        default with the current stages)."""
        if self.cfg.stage == "mission":
            return a[..., :2], a[..., 2:4], (self.stage if stage is None else stage).copy()
        return a

    def _normalised(self, a: Array) -> Array:
        """The applied command over each channel's largest magnitude; a mission's unused
        channels (``(v, ω)`` in cruise, ``a`` in cluster) are 0."""
        u = a / self.action_scale
        if self.cfg.stage == "mission":
            cruise = (self.stage == 0)[:, None, None]
            u = np.where(cruise, np.concatenate([u[..., :2], 0 * u[..., 2:]], -1),
                         np.concatenate([0 * u[..., :2], u[..., 2:]], -1))
        return u

    def step(self, actions: Array) -> tuple[Array, Array, Array, Array, dict[str, Any]]:
        """Apply ``actions (B, N, n_u)`` for one control period; returns ``(obs, reward (B, N),
        terminated (B,), truncated (B,), info)``."""
        if self.x is None:
            raise RuntimeError("call reset() before step()")
        b, n = self.num_envs, self.n_agents
        a = np.clip(np.asarray(actions, dtype=float).reshape(b, n, self.action_size),
                    self.action_low, self.action_high)
        u_n = self._normalised(a)
        d = self.d_const
        if np.any(self.noise_std > 0):
            d = d + self.noise_std * np.stack([self._rng(m).standard_normal((n, self.plant.n_d))
                                               for m in range(b)])
        p_before = self.plant.positions(self.x).copy()
        with np.errstate(all="ignore"):
            self.x = self.plant.advance(self.x, self.command(a), d, self.Tc)
        if self.cfg.stage == "cluster":
            self.v_cmd = a[..., 0].copy()
        elif self.cfg.stage == "mission":
            self.v_cmd = a[..., 2].copy()
        self.k += 1
        everyone = np.arange(b)
        self._sample(everyone)
        nonfinite = ~np.isfinite(self.x).all(axis=(-1, -2))
        tr = Transition(p_before, self.plant.positions(self.x), self.p_o, u_n, self.u_prev,
                        self.nearest, self.cfg.field.d_s, self.pair_sum)
        reward, parts = total_reward(tr, self.reward_weights)
        self.u_prev = u_n
        collided = self.min_distance < self.cfg.field.d_s
        terminated = nonfinite | (collided & self.cfg.rl.terminate_on_collision)
        truncated = (self.k >= self.n_steps) & ~terminated
        obs = self._observe()
        if self.record:
            self._episode.append(self._snapshot())
        info = self._info(collided, nonfinite)
        info["reward_terms"] = parts
        done = terminated | truncated
        if self.autoreset and np.any(done):
            info["final_observation"] = obs
            info["final_seeds"] = self.seeds.copy()
            self._start(np.flatnonzero(done))
            obs = self._observe()
        return obs, reward, terminated, truncated, info

    def _info(self, collided: Array, nonfinite: Array) -> dict[str, Any]:
        return {"t": self.k * self.Tc, "stage": self.stage.copy(),
                "min_distance": self.min_distance.copy(), "collided": collided,
                "nonfinite": nonfinite, "seeds": self.seeds.copy()}

    # ------------------------------------------------------------------ record
    def _snapshot(self) -> tuple[Array, Array, Array, Array]:
        assert self.x is not None  # allocated by reset()
        return self.x.copy(), self.min_distance.copy(), self.velocities(), self.stage.copy()

    def episode(self) -> Episode:
        """Every sample of the current episodes (needs ``record=True``, no autoreset)."""
        if not self.record:
            raise RuntimeError("make the environment with record=True to keep its samples")
        x, dmin, vel, stage = zip(*self._episode, strict=True)
        t = np.arange(len(x)) * self.Tc
        return Episode(t=t, x=np.stack(x, 1), min_distance=np.stack(dmin, 1),
                       velocity=np.stack(vel, 1),
                       stage=np.stack(stage, 1) if self.cfg.stage == "mission" else None,
                       switch_time=self.switch_time.copy(),
                       seeds=[int(s) for s in self.seeds])
