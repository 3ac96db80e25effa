"""Scenario -> simulation: initial states, stage wiring and the cruise -> cluster mission.

The mission runs the cruise stage (double integrators) until every UAV is within
``r_switch`` of ``p_O`` (or every ``|s|`` is below a threshold), then hands each batch member
over to the clustering stage (unicycles) with ``(p, v) -> (p, θ = atan2(v_y, v_x))``.  The batch
members switch independently: the hybrid plant carries ``[x, y, v_x, v_y, θ]`` and each member's
stage selects which model moves it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from uavswarm.config import ConfigError, Scenario
from uavswarm.control.apf import ApfController
from uavswarm.control.baselines import baselines
from uavswarm.control.cluster import ClusterController
from uavswarm.control.cruise import CruiseController
from uavswarm.engine import Disturbance, Gust, SimResult, StreamRecorder, simulate
from uavswarm.fields import PiecewiseAffine, make_schedule
from uavswarm.pairs import PairField
from uavswarm.placement import placement_error
from uavswarm.plants import Edit, Plant, make_plant

Array = np.ndarray


# ------------------------------------------------------------------------------ building blocks
def schedule_of(cfg: Scenario) -> PiecewiseAffine:
    f = cfg.field
    return make_schedule(f.schedule, eta0=f.eta0, d_s=f.d_s, d0=f.d0, n=f.n_segments,
                         rule=f.rule, table=f.table)


def pair_field_of(cfg: Scenario) -> PairField:
    return PairField(schedule_of(cfg), backend=cfg.field.backend)


def seed_streams(seed: int, disturbance: bool = True
                 ) -> tuple[np.random.Generator, np.random.Generator | None]:
    """Independent streams for the initial state and the disturbances of one run (the second is
    ``None`` with ``disturbance=False``: a run without noise never draws from it, and making a
    generator costs about as much as a 20-UAV initial state)."""
    a, b = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(a), np.random.default_rng(b) if disturbance else None


def spaced_uniform(rng: np.random.Generator, n: int, center: Array, side: float,
                   min_spacing: float, max_rounds: int = 200) -> Array:
    """``n`` points uniform in a cube of side ``side`` about ``center``, redrawn until every
    pair is at least ``min_spacing`` apart.  Raises :class:`ConfigError` at once if ``n``
    exceeds :func:`uavswarm.placement.max_spaced_uniform` (no redrawing can succeed), else
    after ``max_rounds``."""
    dim = center.size
    if (msg := placement_error(n, dim, side, min_spacing)) is not None:
        raise ConfigError(msg)
    p = center + side * (rng.random((n, dim)) - 0.5)
    if min_spacing <= 0 or n < 2:
        return p
    small = n <= 256
    if small:
        from uavswarm.kernels import too_close_later

        mask = np.empty(n, dtype=np.bool_)
    for _ in range(max_rounds):
        if small:  # compiled all-pairs check: a k-d tree costs more than it saves here
            too_close_later(p, float(min_spacing), mask)
            redo = np.flatnonzero(mask)
        else:
            pairs = cKDTree(p).query_pairs(min_spacing, output_type="ndarray")
            redo = np.unique(pairs[:, 1]) if pairs.size else pairs[:0, 0]
        if redo.size == 0:
            return p
        p[redo] = center + side * (rng.random((redo.size, dim)) - 0.5)
    raise ConfigError(f"cannot place {n} UAVs {min_spacing} m apart in a {side} m square: lower "
                      "initial.min_spacing or raise initial.side")


def initial_conditions(cfg: Scenario, rng: np.random.Generator) -> dict[str, Array]:
    """Positions, velocities and headings of one run, from its initial-state stream."""
    ini = cfg.initial
    n, dim = cfg.n_agents, cfg.dim
    p = spaced_uniform(rng, n, np.asarray(ini.center, float), ini.side, ini.min_spacing)
    direction = rng.normal(size=(n, dim))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    v = ini.speed * direction
    if dim == 2:
        if ini.heading == "random":
            theta = rng.uniform(-np.pi, np.pi, n)
        elif ini.heading == "target":
            rel = np.asarray(cfg.field.p_o) - p
            theta = np.arctan2(rel[:, 1], rel[:, 0])
        else:
            theta = np.arctan2(v[:, 1], v[:, 0]) if ini.speed > 0 else rng.uniform(-np.pi,
                                                                                    np.pi, n)
    else:
        theta = np.zeros(n)
    return {"p": p, "v": v, "theta": theta}


def _gusts(cfg: Scenario) -> tuple[Gust, ...]:
    return tuple(Gust(g.t, None if g.dv is None else tuple(g.dv),
                      None if g.dp is None else tuple(g.dp),
                      None if g.agents is None else tuple(g.agents))
                 for g in cfg.disturbance.gusts)


def disturbance_of(cfg: Scenario, plant: Plant) -> Disturbance:
    """The scenario's disturbances in the units of ``plant``'s channels: accelerations for a
    plant commanded by acceleration, drift velocities for a unicycle, both for the hybrid."""
    dc = cfg.disturbance
    acc = list(dc.wind_accel) if dc.wind_accel is not None else [0.0] * cfg.dim
    drift = list(dc.wind_drift) if dc.wind_drift is not None else [0.0, 0.0]
    if plant.command == "acceleration":
        wind, std = acc, dc.accel_noise_std
    elif plant.command == "unicycle":
        wind, std = drift, dc.drift_noise_std
    else:
        wind = acc + drift
        std = (dc.accel_noise_std,) * 2 + (dc.drift_noise_std,) * 2
    return Disturbance(wind=tuple(wind), input_noise_std=std, gusts=_gusts(cfg),
                       position_noise_std=dc.position_noise_std)


def cruise_controller(cfg: Scenario, field: PairField) -> CruiseController:
    c = cfg.cruise
    return CruiseController(field=field, p_o=np.asarray(cfg.field.p_o, float), k_a=cfg.field.k_a,
                            c=c.c, law=c.law, law_params=c.law_kwargs(), a_max=c.a_max,
                            v_cruise=c.v_cruise, omega_f=c.omega_f, zeta=c.zeta,
                            a_ref_fraction=c.a_ref_fraction,
                            variant=c.variant, Tc=cfg.time.Tc)


def cluster_controller(cfg: Scenario, field: PairField) -> ClusterController:
    c = cfg.cluster
    return ClusterController(field=field, p_o=np.asarray(cfg.field.p_o, float),
                             k_a=cfg.field.k_a, k=c.k, k_omega=c.k_omega, v_max=c.v_max,
                             omega_max=c.omega_max, v_nonneg=c.v_nonneg, form=c.form,
                             theta_rate=c.theta_rate, force_deadband=c.force_deadband,
                             d_s=cfg.field.d_s, Tc=cfg.time.Tc)


def double_integrator_controller(cfg: Scenario, field: PairField) -> Any:
    """The controller of a double-integrator stage: cruise SMC, plain APF, or a baseline."""
    p_o = np.asarray(cfg.field.p_o, float)
    if cfg.stage == "cruise":
        return cruise_controller(cfg, field)
    if cfg.stage == "apf":
        return ApfController(field, p_o, cfg.field.k_a, cfg.apf.damping, cfg.apf.a_max)
    entry = baselines[cfg.baseline.name]
    return entry.make(entry.params(**cfg.baseline.params), field, p_o, cfg.field.k_a)


# ------------------------------------------------------------------------------ running
@dataclass
class Run:
    """A finished batch of runs of one scenario."""

    cfg: Scenario
    seeds: list[int]
    result: SimResult
    stage_names: tuple[str, ...]
    switch_time: Array  # (B,), NaN if the member never switched (or single stage)
    plant: Plant
    backend: str = ""  # the pair backend the run used (chosen once, at its start)


CRUISE_SIGNALS = ("s", "a_cmd", "u", "p_ref", "p_des")
CLUSTER_SIGNALS_VEC = ("force",)
CLUSTER_SIGNALS_SCALAR = ("alpha_r", "v_cmd", "omega_cmd")


STAGE_PLANTS = {"cruise": "double_integrator", "apf": "double_integrator",
                "baseline": "double_integrator", "cluster": "unicycle",
                "mission": "mission_hybrid"}
"""The plant a stage flies when ``plant.name = "auto"``."""

STAGE_COMMANDS = {"cruise": "acceleration", "apf": "acceleration", "baseline": "acceleration",
                  "cluster": "unicycle", "mission": "hybrid"}
"""The command each stage's controller produces (a plant must take it)."""


def plant_of(cfg: Scenario) -> Plant:
    """The plant of ``cfg`` from the :data:`~uavswarm.plants.plants` registry
    (``[plant] name``, ``"auto"`` = the stage's default, and ``params``)."""
    name = STAGE_PLANTS[cfg.stage] if cfg.plant.name == "auto" else cfg.plant.name
    try:
        plant = make_plant(name, cfg.dim, cfg.time.n_sub, cfg.plant.params)
    except KeyError as e:
        raise ConfigError(f"plant.name: {e.args[0]}") from None
    except (TypeError, ValueError) as e:
        raise ConfigError(f"plant.params: plant {name!r} rejects them ({e})") from None
    want = STAGE_COMMANDS[cfg.stage]
    if plant.command != want:
        raise ConfigError(f"plant.name = {name!r} takes {plant.command} commands, but stage "
                          f"{cfg.stage!r} gives {want} commands; pick a plant that takes them")
    return plant


def run_scenario(cfg: Scenario, seeds: list[int] | None = None, plant: Plant | None = None,
                 progress: Any = None, stream_to: str | Path | None = None) -> Run:
    """Simulate ``cfg`` for each seed (one batch; default ``[cfg.seed]``) on ``plant`` (default:
    :func:`plant_of` looks it up from ``cfg.plant``).

    With ``stream_to``, the full record streams to a Zarr group there while only every
    ``output.keep_every``-th recorded sample stays in memory (``run.result``, used for the
    summary metrics and plots)."""
    seeds = [cfg.seed] if seeds is None else list(seeds)
    plant = plant_of(cfg) if plant is None else plant
    disturbance = disturbance_of(cfg, plant)
    noisy = disturbance.is_random
    streams = [seed_streams(s, noisy) for s in seeds]
    ics = [initial_conditions(cfg, init) for init, _ in streams]
    rngs = [dist for _, dist in streams if dist is not None]
    p0 = np.stack([ic["p"] for ic in ics])
    v0 = np.stack([ic["v"] for ic in ics])
    th0 = np.stack([ic["theta"] for ic in ics])
    field = pair_field_of(cfg).fixed_for(p0)  # the backend is chosen once per run
    b = len(seeds)
    x0 = plant.init({"p": p0, "v": v0, "theta": th0})
    common = dict(Tc=cfg.time.Tc, n_steps=cfg.n_steps, rngs=rngs,
                  disturbance=disturbance, min_distance=field.min_distance,
                  d_s=cfg.field.d_s, record_every=cfg.time.record_every, progress=progress,
                  recorder=None if stream_to is None else
                  StreamRecorder(stream_to, keep_every=cfg.output.keep_every))
    switch_time = np.full(b, np.nan)
    if plant.command == "acceleration":
        ctrl = double_integrator_controller(cfg, field)

        def step(cs: dict, t: float, x: Array) -> tuple[Any, dict, dict]:
            return ctrl.step(cs, t, plant.positions(x), plant.velocities(x))

        res = simulate(plant, step, ctrl.init(p0, v0), x0, **common)
        return Run(cfg, seeds, res, (cfg.stage,), switch_time, plant, field.backend)
    if plant.command == "unicycle":
        ctrl_c = cluster_controller(cfg, field)

        def step_c(cs: dict, t: float, x: Array) -> tuple[Any, dict, dict]:
            return ctrl_c.step(cs, t, plant.positions(x), plant.headings(x))

        res = simulate(plant, step_c, ctrl_c.init(p0, th0), x0, **common)
        return Run(cfg, seeds, res, ("cluster",), switch_time, plant, field.backend)
    return _run_mission(cfg, seeds, plant, field, p0, v0, th0, x0, common, switch_time)


def switch_due(mode: str, p: Array, v: Array, s: Array, p_o: Array, r_switch: float,
               s_threshold: float) -> Array:
    """Per batch member (``p, v, s``: ``(B, N, 2)``): has the cruise ended under rule ``mode``?

    * ``"radius"`` -- arrival: every UAV is within ``r_switch`` of ``p_O``,
      ``max_i |p_i - p_O| ≤ r_switch``;
    * ``"sliding"`` -- the sliding-mode cruise has come to rest at its equilibrium: every UAV
      is inside the quasi-sliding band *and* stopped, ``max_{i,axis} |s_i| < s_threshold`` and
      ``max_i |v_i| < s_threshold``.  ``|s|`` alone is small during the whole approach (the
      UAVs slide along the moving reference), so on its own it does not say the cruise is over;
    * ``"either"`` -- the first of the two.
    """
    in_radius = np.all(np.linalg.norm(p - p_o, axis=-1) <= r_switch, axis=-1)
    in_band = np.all(np.abs(s) < s_threshold, axis=(-1, -2))
    at_rest = np.all(np.linalg.norm(v, axis=-1) < s_threshold, axis=-1)
    sliding = in_band & at_rest
    rules = {"radius": in_radius, "sliding": sliding, "either": in_radius | sliding}
    return rules[mode]


def _run_mission(cfg: Scenario, seeds: list[int], plant: Plant, field: PairField, p0: Array,
                 v0: Array, th0: Array, x0: Array, common: dict, switch_time: Array) -> Run:
    cruise = cruise_controller(cfg, field)
    cluster = cluster_controller(cfg, field)
    p_o = np.asarray(cfg.field.p_o, float)
    b, n, _ = p0.shape
    r_sw, s_th, mode = cfg.r_switch, cfg.mission.s_threshold, cfg.mission.switch
    nan_v = np.full((b, n, 2), np.nan)
    nan_s = np.full((b, n), np.nan)

    def pre_sample(k: int, t: float, x: Array, cs: dict) -> tuple[Array, dict]:
        stage = cs["stage"]
        if np.all(stage == 1):
            return x, cs
        go = switch_due(mode, x[..., :2], x[..., 2:4], cs["last_s"], p_o, r_sw, s_th)
        go = go & (stage == 0) & (k > 0)
        if not np.any(go):
            return x, cs
        v = plant.velocities(x[go])
        speed = np.linalg.norm(v, axis=-1)
        rel = p_o - plant.positions(x[go])
        theta = np.where(speed > 1e-9, np.arctan2(v[..., 1], v[..., 0]),
                         np.arctan2(rel[..., 1], rel[..., 0]))
        x = plant.apply_edit(x, Edit(heading=theta, members=go))
        new_stage = stage.copy()
        new_stage[go] = 1
        switch_time[go] = t
        return x, {**cs, "stage": new_stage, "cluster": cluster.reset(cs["cluster"], go)}

    def step(cs: dict, t: float, x: Array) -> tuple[Any, dict, dict]:
        stage = cs["stage"]
        p, v, th = plant.positions(x), plant.velocities(x), plant.headings(x)
        sig: dict[str, Array] = {}
        a = np.zeros((b, n, 2))
        vw = np.zeros((b, n, 2))
        cs = dict(cs)
        in_cruise = (stage == 0)[:, None, None]
        if np.any(stage == 0):
            a, cs["cruise"], sc = cruise.step(cs["cruise"], t, p, v)
            for key in CRUISE_SIGNALS:
                sig[key] = np.where(in_cruise, sc[key], np.nan)
            sig["V"] = np.where(stage == 0, sc["V"], np.nan)
            cs["last_s"] = sc["s"]
        else:
            for key in CRUISE_SIGNALS:
                sig[key] = nan_v
            sig["V"] = np.full(b, np.nan)
        if np.any(stage == 1):
            vw, cs["cluster"], sl = cluster.step(cs["cluster"], t, p, th)
            sig["force"] = np.where(in_cruise, np.nan, sl["force"])
            for key in CLUSTER_SIGNALS_SCALAR:
                sig[key] = np.where(in_cruise[..., 0], np.nan, sl[key])
        else:
            sig["force"] = nan_v
            for key in CLUSTER_SIGNALS_SCALAR:
                sig[key] = nan_s
        sig["stage"] = stage.copy()
        return (a, vw, stage.copy()), cs, sig

    cs0 = {"stage": np.zeros(b, dtype=int), "cruise": cruise.init(p0, v0),
           "cluster": cluster.init(p0, th0), "last_s": np.full((b, n, 2), np.inf)}
    res = simulate(plant, step, cs0, x0, pre_sample=pre_sample, **common)
    return Run(cfg, seeds, res, ("cruise", "cluster"), switch_time, plant, field.backend)


def velocities_of(run: Run) -> Array:
    """Velocity vectors ``(B, T, N, 2|3)`` of every recorded sample: the plant's recorded
    ``velocity`` extra where it records one, else its velocity columns."""
    if "velocity" in run.result.signals:
        return run.result.signals["velocity"]
    return run.plant.velocities(run.result.x)
