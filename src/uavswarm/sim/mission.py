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
from uavswarm.control.base import Controller, require_controller
from uavswarm.faults import fault_events
from uavswarm.fields import PiecewiseAffine, make_schedule
from uavswarm.pairs import PairField
from uavswarm.placement import placement_error
from uavswarm.plants import Plant, plants
from uavswarm.sensing import SensingModel, View
from uavswarm.sim.engine import Disturbance, Gust, SimResult, StreamRecorder, simulate
from uavswarm.stages import (
    Mission,
    Stage,
    stage_names,
    stages,
)

Array = np.ndarray


# ------------------------------------------------------------------------------ building blocks
def schedule_of(cfg: Scenario) -> PiecewiseAffine:
    f = cfg.field
    return make_schedule(f.schedule, eta0=f.eta0, d_s=f.d_s, d0=f.d0, n=f.n_segments,
                         rule=f.rule, table=f.table)


def pair_field_of(cfg: Scenario) -> PairField:
    return PairField(schedule_of(cfg), backend=cfg.field.backend, precision=cfg.precision)


def seed_streams(seed: int, disturbance: bool = True
                 ) -> tuple[np.random.Generator, np.random.Generator | None]:
    """Independent streams for the initial state and the disturbances of one run (the second is
    ``None`` with ``disturbance=False``: a run without noise never draws from it, and making a
    generator costs about as much as a 20-UAV initial state)."""
    a, b = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(a), np.random.default_rng(b) if disturbance else None


def sensing_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The sensing and fault streams of one run: the third and fourth children of the run's
    seed (the first two, :func:`seed_streams`, are unchanged by them)."""
    s, f = np.random.SeedSequence(seed).spawn(4)[2:]
    return np.random.default_rng(s), np.random.default_rng(f)


VIEW_MAX_PAIRS = 20_000_000
"""Most ordered pairs ``B·N²`` a run with a sensing view may hold (each view array is
``B·N²·dim`` floats: 320 MB at this size in 2-D)."""


def sensing_of(cfg: Scenario) -> SensingModel | None:
    """The scenario's sensing model, or ``None`` when the controllers see every neighbour
    within ``d_0`` exactly and at once and nothing fails (then no view is built at all)."""
    sc = cfg.sensing
    model = SensingModel(cfg.field.d0 if sc.range is None else sc.range, sc.max_neighbours,
                         sc.noise_std, sc.delay_steps, sc.drop_prob)
    return None if model.is_ideal(cfg.field.d0) and not cfg.faults.any else model


def seeing(ctrl: Controller, view: View | None) -> Controller:
    """``ctrl`` reading its neighbours from ``view`` (itself when ``view`` is ``None``)."""
    return ctrl if view is None else ctrl.with_view(view)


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
        from uavswarm.kernels.allpairs import too_close_later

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


def gusts_of(cfg: Scenario) -> tuple[Gust, ...]:
    """The scenario's gusts as the engine's :class:`~uavswarm.sim.engine.Gust` events."""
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
    std: float | tuple[float, ...]
    if plant.command == "acceleration":
        wind, std = acc, dc.accel_noise_std
    elif plant.command == "unicycle":
        wind, std = drift, dc.drift_noise_std
    else:
        wind = acc + drift
        std = (dc.accel_noise_std,) * 2 + (dc.drift_noise_std,) * 2
    return Disturbance(wind=tuple(wind), input_noise_std=std, gusts=gusts_of(cfg),
                       position_noise_std=dc.position_noise_std)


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


def stage_of(cfg: Scenario) -> Stage | Mission:
    """The registered stage (or mission) ``cfg.stage`` names."""
    try:
        return stages[cfg.stage]
    except KeyError as e:
        raise ConfigError(f"stage: {e.args[0]}") from None


def leg_of(name: str) -> Stage:
    """The registered single stage ``name``: one leg of a run (a mission's stages are
    single stages)."""
    leg = stages[name]
    assert isinstance(leg, Stage), f"{name!r} is a mission, not a stage"
    return leg


def plant_of(cfg: Scenario, entry: Stage | Mission | None = None) -> Plant:
    """The plant of ``cfg`` from the :data:`~uavswarm.plants.plants` registry
    (``[plant] name``, ``"auto"`` = the stage's own plant, and ``params``); it must take the
    commands the stage gives."""
    entry = stage_of(cfg) if entry is None else entry
    name = entry.plant if cfg.plant.name == "auto" else cfg.plant.name
    try:
        entry_p = plants[name]
    except KeyError as e:
        raise ConfigError(f"plant.name: {e.args[0]}") from None
    try:
        params = entry_p.resolve(cfg.plant.params)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    try:
        plant = entry_p(cfg.dim, cfg.time.n_sub, **params)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"plant.params: plant {name!r} rejects them ({e})") from None
    want = entry.command
    try:  # a plant that takes several kinds of command switches (the quadrotor plants)
        plant = plant.for_command(want)
    except ValueError as e:
        raise ConfigError(f"plant.name = {name!r}: {e}; stage {cfg.stage!r} gives {want} "
                          "commands, pick a plant that takes them") from None
    if plant.command != want:
        raise ConfigError(f"plant.name = {name!r} takes {plant.command} commands, but stage "
                          f"{cfg.stage!r} gives {entry.command} commands; pick a plant that "
                          "takes them")
    return plant


def controller_of(cfg: Scenario, stage: Stage, field: Any) -> Controller:
    """The controller of ``stage`` from its validated table, the scenario's
    :class:`~uavswarm.control.base.StageContext` and the pair field (a :class:`PairField`, or a
    stand-in answering the controllers' pair queries, as :class:`uavswarm.rl.policy.ObservedField`);
    checked against the :class:`~uavswarm.control.base.Controller` contract."""
    ctrl = stage.controller(cfg.stage_params(stage), cfg.stage_context(), field)
    return require_controller(ctrl, stage.name)


def run_scenario(cfg: Scenario, seeds: list[int] | None = None, plant: Plant | None = None,
                 progress: Any = None, stream_to: str | Path | None = None) -> Run:
    """Simulate ``cfg`` for each seed (one batch; default ``[cfg.seed]``) on ``plant`` (default:
    :func:`plant_of` looks it up from ``cfg.plant``), flying the registered stage (or mission)
    ``cfg.stage``.

    With ``stream_to``, the full record streams to a Zarr group there while only every
    ``output.keep_every``-th recorded sample stays in memory (``run.result``, used for the
    summary metrics and plots)."""
    seeds = [cfg.seed] if seeds is None else list(seeds)
    entry = stage_of(cfg)
    sensing = sensing_of(cfg)
    if sensing is not None and len(seeds) * cfg.n_agents ** 2 > VIEW_MAX_PAIRS:
        raise ConfigError(f"sensing/faults: the view holds every pair of every seed, "
                          f"{len(seeds)} x {cfg.n_agents}² > {VIEW_MAX_PAIRS:.0e} pairs; run "
                          "fewer seeds per batch or fewer UAVs")
    plant = plant_of(cfg, entry) if plant is None else plant
    disturbance = disturbance_of(cfg, plant)
    noisy = disturbance.is_random
    streams = [seed_streams(s, noisy) for s in seeds]
    ics = [initial_conditions(cfg, init) for init, _ in streams]
    rngs = [dist for _, dist in streams if dist is not None]
    x0_parts = {"p": np.stack([ic["p"] for ic in ics]), "v": np.stack([ic["v"] for ic in ics]),
                "theta": np.stack([ic["theta"] for ic in ics])}
    field = pair_field_of(cfg).fixed_for(x0_parts["p"])  # the backend is chosen once per run
    x0 = plant.init(x0_parts)
    b = len(seeds)
    extra = [sensing_streams(s) for s in seeds] if sensing is not None else []
    faults = (fault_events(cfg.faults, b, cfg.n_agents, [f for _, f in extra])
              if cfg.faults.any else None)
    common = dict(Tc=cfg.time.Tc, n_steps=cfg.n_steps, rngs=rngs, sensing=sensing,
                  sensing_rngs=[s for s, _ in extra], faults=faults,
                  disturbance=disturbance, min_distance=field.min_distance,
                  d_s=cfg.field.d_s, record_every=cfg.time.record_every, progress=progress,
                  recorder=None if stream_to is None else
                  StreamRecorder(stream_to, keep_every=cfg.output.keep_every))
    switch_time = np.full(len(seeds), np.nan)
    if isinstance(entry, Mission):
        res = _run_mission(cfg, entry, plant, field, x0_parts, x0, common, switch_time)
    else:
        ctrl = controller_of(cfg, entry, field)
        read = reader_of(plant, entry)

        def step(cs: dict, t: float, x: Array, view: View | None = None
                 ) -> tuple[Any, dict, dict]:
            return seeing(ctrl, view).step(cs, t, plant.positions(x), read(x))

        res = simulate(plant, step, initial_state(ctrl, entry, x0_parts), x0, **common)
    return Run(cfg, seeds, res, stage_names(entry), switch_time, plant, field.backend)


def reader_of(plant: Plant, stage: Stage) -> Any:
    """What the stage's controller reads besides the positions: velocities or headings."""
    return plant.velocities if stage.reads == "velocity" else plant.headings


def initial_state(ctrl: Controller, stage: Stage, x0: dict[str, Array]) -> dict[str, Array]:
    """The controller's first state from the initial positions and what the stage reads."""
    return ctrl.init(x0["p"], x0["v"] if stage.reads == "velocity" else x0["theta"])


_KIND_AXES = {"member": 0, "agent": 1, "vector": 2}


def masked(active: Array, value: Array, kind: str) -> Array:
    """``value`` on the members ``active (B,)``, NaN on the others."""
    return np.where(active.reshape(active.shape + (1,) * _KIND_AXES[kind]), value, np.nan)


def idle_signal(kind: str, b: int, n: int, dim: int) -> Array:
    """A recorded signal of kind ``kind`` of a stage no member flies: all NaN."""
    return np.full((b, n, dim)[: 1 + _KIND_AXES[kind]], np.nan)


# ------------------------------------------------------------------------------ the mission
def _run_mission(cfg: Scenario, mission: Mission, plant: Plant, field: PairField,
                 x0_parts: dict[str, Array], x0: Array, common: dict, switch_time: Array
                 ) -> SimResult:
    """Every member flies ``mission.stages`` in order on the hybrid plant; the plant's command
    is each stage's command (idle zeros where no member flies it) and the stage index."""
    legs = [leg_of(name) for name in mission.stages]
    ctrls = [controller_of(cfg, leg, field) for leg in legs]
    reads = [reader_of(plant, leg) for leg in legs]
    ctx = cfg.stage_context()
    rule = mission.switch(cfg.stage_params(mission), ctx)
    b, n, _ = x0_parts["p"].shape
    last = len(legs) - 1
    idle = [{key: idle_signal(kind, b, n, plant.dim) for key, kind in leg.signals.items()}
            for leg in legs]  # the signals of a stage no member flies (the recorder copies)
    idle_u = [np.zeros((b, n, plant.dim if leg.command == "acceleration" else 2)) for leg in legs]

    def pre_sample(k: int, t: float, x: Array, cs: dict) -> tuple[Array, dict]:
        stage = cs["stage"]
        if np.all(stage == last):
            return x, cs
        go = rule(k, t, plant, x, cs) & (stage < last)
        if not np.any(go):
            return x, cs
        x = plant.apply_edit(x, mission.handoff(plant, x, go, ctx))
        new_stage = stage + go
        switch_time[go] = t
        cs = {**cs, "stage": new_stage}
        for i, (leg, ctrl) in enumerate(zip(legs, ctrls, strict=True)):
            entering = go & (new_stage == i)
            if np.any(entering):
                if ctrl.wants_speed:  # starts from the UAVs' speeds
                    speed = np.linalg.norm(plant.velocities(x[entering]), axis=-1)
                    cs[leg.name] = ctrl.reset(cs[leg.name], entering, speed)
                else:
                    cs[leg.name] = ctrl.reset(cs[leg.name], entering)
        return x, cs

    def step(cs: dict, t: float, x: Array, view: View | None = None) -> tuple[Any, dict, dict]:
        stage = cs["stage"]
        p = plant.positions(x)
        sig: dict[str, Array] = {}
        cmds = []
        cs = {**cs, "last": dict(cs["last"])}
        for i, (leg, ctrl, read) in enumerate(zip(legs, ctrls, reads, strict=True)):
            active = stage == i
            if np.any(active):
                u, cs[leg.name], sg = seeing(ctrl, view).step(cs[leg.name], t, p, read(x))
                cs["last"][leg.name] = sg
                for key, kind in leg.signals.items():
                    sig[key] = masked(active, sg[key], kind)
            else:
                u = idle_u[i]
                sig.update(idle[i])
            cmds.append(u)
        sig["stage"] = stage.copy()
        return (*cmds, stage.copy()), cs, sig

    cs0 = {"stage": np.zeros(b, dtype=int), "last": {},
           **{leg.name: initial_state(ctrl, leg, x0_parts)
              for leg, ctrl in zip(legs, ctrls, strict=True)}}
    return simulate(plant, step, cs0, x0, pre_sample=pre_sample, **common)


def velocities_of(run: Run) -> Array:
    """Velocity vectors ``(B, T, N, 2|3)`` of every recorded sample: the plant's recorded
    ``velocity`` extra where it records one, else its velocity columns."""
    if "velocity" in run.result.signals:
        return run.result.signals["velocity"]
    return run.plant.velocities(run.result.x)
