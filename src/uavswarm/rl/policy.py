"""The paper's controller as a policy on the RL environment, and rollouts that compare it with
``uavswarm run``.

:func:`paper_policy` returns a :class:`PaperPolicy`: the cruise SMC (equilibrium reference,
governor, reaching law, e.g. CL-RCO) and the clustering stage's velocity and angle laws of
:mod:`uavswarm.control` -- the same controller objects ``uavswarm run`` builds -- with each
agent's pair field evaluated on its observed neighbours (:class:`ObservedField`) instead of on
the whole swarm.  Where every UAV within ``d_0`` is observed (``rl.sensing_range ≥ field.d0``
and ``rl.k_neighbours`` at least the number of UAVs within ``d_0``, e.g. ``N - 1``) the forces
equal ``uavswarm run``'s up to summation-order rounding; fewer neighbours give a truncated
field (the decentralised controller of a UAV that senses only its K nearest).

:func:`rollout_run` rolls a policy out on a recording :class:`~uavswarm.rl.vector.SwarmVectorEnv`
and returns the result as a :class:`~uavswarm.sim.mission.Run`, so
:func:`~uavswarm.sim.summary.summarize`
gives the very metrics ``uavswarm run`` writes to ``metrics.json``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from uavswarm.config import Scenario
from uavswarm.fields import PiecewiseAffine, khatib_weight
from uavswarm.rl.observations import Layout
from uavswarm.rl.vector import SwarmVectorEnv
from uavswarm.sim.engine import SimResult
from uavswarm.sim.mission import (
    Run,
    controller_of,
    idle_signal,
    masked,
    schedule_of,
    stage_of,
)
from uavswarm.stages import CLUSTER_SIGNALS, CRUISE_SIGNALS, Stage, stage_names, stages

Array = np.ndarray


class ObservedField:
    """The pair field of :class:`uavswarm.pairs.PairField` evaluated on each agent's
    observed neighbours: ``F_rep,i = Σ_k η(d_k) f(d_k) (p_i - p_k)/d_k`` over the unmasked rows
    ``k`` of its observation (``d_k = ||p_k - p_i||``).  Set the observation with :meth:`see`
    before the controller asks."""

    def __init__(self, schedule: PiecewiseAffine) -> None:
        self.schedule = schedule
        self.dp: Array | None = None
        self.mask: Array | None = None

    @property
    def d0(self) -> float:
        return self.schedule.d0

    def see(self, dp: Array, mask: Array) -> None:
        """``dp (B, N, K, dim)`` = ``p_k - p_i`` and ``mask (B, N, K)`` of the observations."""
        self.dp, self.mask = dp, mask > 0.5

    def is_large(self, p: Array) -> bool:
        """Always the NumPy path of the controllers (the fused kernels ask the whole swarm)."""
        return False

    def _pairs(self) -> tuple[Array, Array, Array]:
        assert self.dp is not None and self.mask is not None, "call see() first"
        diff = -self.dp  # p_i - p_k, the sign of uavswarm.fields.pair_geometry
        d = np.sqrt(np.sum(diff**2, axis=-1))
        return diff, np.where(self.mask, d, np.inf), self.mask

    def repulsion(self, p: Array) -> Array:
        """Net repulsion on each agent from its observed neighbours, ``(B, N, dim)``."""
        diff, d, _ = self._pairs()
        w = khatib_weight(d, self.schedule)  # 0 on the masked rows (d = inf)
        return np.einsum("...ij,...ijk->...ik", w, diff)

    def neighbour_stats(self, p: Array) -> tuple[Array, Array]:
        """``(|R_i|, c_i)`` of the observed repelling set ``{k : d_k ≤ d_0}``."""
        _, d, mask = self._pairs()
        assert self.dp is not None  # _pairs checked it
        within = mask & (d <= self.d0)
        count = within.sum(axis=-1)
        mean_dp = np.einsum("...k,...kd->...d", within.astype(float), self.dp)
        centroid = np.where(count[..., None] > 0, p + mean_dp / np.maximum(count, 1)[..., None],
                            p)
        return count, centroid


class PaperPolicy:
    """The paper's controller acting on observations ``(B, N, obs_size)`` of ``env``'s layout;
    ``policy(obs) -> actions (B, N, n_u)``.  Its controller state (governor reference,
    super-twisting integrator, previous bearing) lives here; :meth:`reset` forgets it (call it
    with every ``env.reset``).  ``signals`` holds the controller's signals of the last call,
    as ``uavswarm run`` records them."""

    def __init__(self, env: SwarmVectorEnv) -> None:
        cfg = env.cfg
        self.cfg = cfg
        self.layout: Layout = env.layout
        self.task = cfg.stage
        self.p_o = np.asarray(cfg.field.p_o, float)
        self.Tc = cfg.time.Tc
        self.field = ObservedField(schedule_of(cfg))
        cruise, cluster = stages["cruise"], stages["cluster"]
        assert isinstance(cruise, Stage) and isinstance(cluster, Stage)  # stages, no missions
        self.cruise = (controller_of(cfg, cruise, self.field)
                       if self.task in ("cruise", "mission") else None)
        self.cluster = (controller_of(cfg, cluster, self.field)
                        if self.task in ("cluster", "mission") else None)
        self.reset()

    def reset(self) -> None:
        self.state: dict[str, Any] | None = None
        self.k = 0
        self.signals: dict[str, Array] = {}

    def __call__(self, obs: Array) -> Array:
        parts = self.layout.split(np.asarray(obs, dtype=float))
        p = parts["p_rel"] + self.p_o
        v = parts["v"]
        theta = (np.arctan2(parts["heading"][..., 1], parts["heading"][..., 0])
                 if "heading" in parts else None)
        self.field.see(parts["dp"], parts["mask"])
        t = self.k * self.Tc
        self.k += 1
        if self.task == "cruise":
            assert self.cruise is not None  # built for the cruise and mission tasks
            if self.state is None:
                self.state = self.cruise.init(p, v)
            a, self.state, self.signals = self.cruise.step(self.state, t, p, v)
            return a
        assert theta is not None  # the cluster and mission layouts observe headings
        if self.task == "cluster":
            assert self.cluster is not None  # built for the cluster and mission tasks
            if self.state is None:
                self.state = self.cluster.init(p, theta)
            vw, self.state, self.signals = self.cluster.step(self.state, t, p, theta)
            return vw
        return self._mission(t, p, v, theta, parts["stage"][..., 0].astype(int))

    def _mission(self, t: float, p: Array, v: Array, theta: Array, stage: Array) -> Array:
        """Cruise while a swarm's stage is 0, cluster once the environment handed it over
        (forgetting the previous bearing then), with the signals of ``uavswarm run``'s
        mission."""
        b, n, _ = p.shape
        assert self.cruise is not None and self.cluster is not None  # both built for a mission
        if self.state is None:
            self.state = {"cruise": self.cruise.init(p, v), "cluster": self.cluster.init(p, theta),
                          "stage": np.zeros(b, dtype=int)}
        cs = self.state
        switched = (stage == 1) & (cs["stage"] == 0)
        if np.any(switched):
            cs["cluster"] = self.cluster.reset(cs["cluster"], switched)
        cs["stage"] = stage
        sig: dict[str, Array] = {}
        a, vw = np.zeros((b, n, 2)), np.zeros((b, n, 2))
        legs = ((self.cruise, "cruise", CRUISE_SIGNALS, v), (self.cluster, "cluster",
                                                              CLUSTER_SIGNALS, theta))
        out = []
        for i, (ctrl, name, signals, reads) in enumerate(legs):
            active = stage == i
            u = (a, vw)[i]
            if np.any(active):  # as uavswarm run's mission: each stage on every member
                u, cs[name], sg = ctrl.step(cs[name], t, p, reads)
                sig.update({key: masked(active, sg[key], kind) for key, kind in signals.items()})
            else:
                sig.update({key: idle_signal(kind, b, n, 2) for key, kind in signals.items()})
            out.append(u)
        sig["stage"] = stage.copy()
        self.signals = sig
        return np.concatenate(out, axis=-1)


def paper_policy(env: Any) -> PaperPolicy:
    """The paper's controller for ``env`` (a :class:`SwarmVectorEnv`, or anything holding one
    as ``env.vector``: :class:`~uavswarm.rl.env.SwarmParallelEnv`,
    :class:`~uavswarm.rl.wrappers.CentralisedSwarmEnv`)."""
    return PaperPolicy(env if isinstance(env, SwarmVectorEnv) else env.vector)


def scenario_of(obj: Any) -> Scenario:
    """The scenario of a :class:`Scenario`, a vector environment or an environment holding one
    as ``.vector``."""
    if isinstance(obj, Scenario):
        return obj
    return (obj if isinstance(obj, SwarmVectorEnv) else obj.vector).cfg


def rollout(env: SwarmVectorEnv, policy: Callable[[Array], Array], seed: int | None = None
            ) -> tuple[Array, list[dict[str, Array]], list[Array]]:
    """Run one episode of every member of ``env`` under ``policy`` (reset first, if it has
    ``reset``); stops when every member's episode has ended.  Returns the per-step rewards
    ``(B, T-1, N)``, the policy's ``signals`` at every sample ``0 .. T-1`` (empty dicts for a
    policy without them) and its actions there (the last one is not applied); the states are
    in ``env.episode()`` when ``env.record``."""
    obs, _ = env.reset(seed)
    if hasattr(policy, "reset"):
        policy.reset()
    rewards, signals, actions = [], [], []
    done = np.zeros(env.num_envs, bool)
    while True:
        action = policy(obs)
        signals.append(dict(getattr(policy, "signals", {})))
        actions.append(np.asarray(action, dtype=float))
        if np.all(done):
            break
        obs, r, term, trunc, _ = env.step(action)
        rewards.append(r)
        done = done | term | trunc
    return np.stack(rewards, axis=1), signals, actions


def episode_run(env: SwarmVectorEnv, signals: dict[str, Array]) -> Run:
    """The recorded episode of ``env`` with ``signals`` ``{name: (B, T, ...)}`` as the
    :class:`~uavswarm.sim.mission.Run` of ``run_scenario``, sampled every ``time.record_every``
    control periods like it (the minimum distance at every sample)."""
    cfg = env.cfg
    ep = env.episode()
    n_t = ep.x.shape[1]
    every = cfg.time.record_every
    rec = [k for k in range(n_t) if k % every == 0 or k == n_t - 1]
    bad = ep.min_distance < cfg.field.d_s
    first = np.where(bad.any(axis=1), ep.t[np.argmax(bad, axis=1)], np.nan)
    broken = ~np.isfinite(ep.x).all(axis=(-1, -2))
    events = {"violation_samples": bad.sum(axis=1), "first_violation_time": first,
              "failed": broken.any(axis=1),
              "failure_time": np.where(broken.any(axis=1), ep.t[np.argmax(broken, axis=1)],
                                       np.nan)}
    res = SimResult(t=ep.t[rec], x=ep.x[:, rec], signals={k: v[:, rec] for k, v in
                                                          signals.items()},
                    min_distance=ep.min_distance, t_samples=ep.t, events=events)
    return Run(cfg, ep.seeds, res, stage_names(stage_of(cfg)), ep.switch_time, env.plant)


def rollout_run(cfg_or_env: Any, policy: Callable[[Any], Any] = paper_policy,
                seed: int | None = None, num_envs: int = 1) -> Run:
    """Roll ``policy(env)`` out on a recording vector environment of the scenario (or of the
    environment given, rebuilt with ``record=True``) and return the episode as the
    :class:`~uavswarm.sim.mission.Run` that ``run_scenario`` returns for seeds ``seed ..
    seed + num_envs - 1`` (default seed: the scenario's): the policy's signals, and the plant's
    recorded extras (a unicycle's velocity) from the command at each sample, as ``uavswarm
    run`` records them.  ``summarize(rollout_run(cfg))`` is then the paper policy's
    ``metrics.json``."""
    cfg = scenario_of(cfg_or_env)
    env = SwarmVectorEnv(cfg, num_envs, record=True)
    _, signals, actions = rollout(env, policy(env), cfg.seed if seed is None else seed)
    sig = {key: np.stack([s[key] for s in signals], axis=1) for key in signals[0]}
    if env.plant.extras:
        ep = env.episode()
        stage = ep.stage if ep.stage is not None else np.zeros(ep.x.shape[:2], int)
        extras = [env.plant.record_extras(ep.x[:, k], env.command(a, stage[:, k]))
                  for k, a in enumerate(actions)]
        sig.update({key: np.stack([e[key] for e in extras], axis=1) for key in extras[0]})
    return episode_run(env, sig)
