"""Stages as objects: what a scenario's ``stage`` names, in the :data:`stages` registry.

A :class:`Stage` is one controller flying one plant: the plant it flies by default
(``[plant] name = "auto"``), the command its controller gives (a plant must take it: see
:class:`uavswarm.plants.Plant`), a controller factory ``controller(params, ctx, field)``
(``params`` the stage's validated table, ``ctx`` a :class:`~uavswarm.control.base.StageContext`,
``field`` the pair field; it returns a :class:`~uavswarm.control.base.Controller`), what the
controller reads besides the positions (``"velocity"``: ``init(p0, v0)``, ``step(state, t, p,
v)``; ``"heading"``: ``init(p0, θ0)``, ``step(state, t, p, θ)``), the signals it records
(``{name: kind}``, kind ``"vector"`` ``(B, N, dim)``, ``"agent"`` ``(B, N)`` or ``"member"``
``(B,)``), whether its samples enter the cruise summary metrics, and the dimensions it supports.

A stage's parameters are a pydantic model (``params``; :class:`uavswarm.params.Strict` forbids
unknown keys) read from the scenario table named ``table`` (default: the stage's name): the
built-ins read ``[cruise]``, ``[cluster]``, ``[apf]``, ``[baseline]``; a plug-in stage's table
is validated at load and at sweep expansion like theirs, and ``--set <table>.<key>=...`` sets it.

A :class:`Mission` is stages flown in sequence by every batch member on one hybrid plant, with
a switch rule ``switch(params, ctx)`` and a hand-off ``handoff(plant, x, members, ctx)`` (the
built-in ``mission``: ``cruise`` then ``cluster``, table ``[mission]``).  The summary's stage
masks and the recorded ``stage`` signal come from these entries, not from string compares.

:class:`StageSpec` and :class:`MissionSpec` are the protocols: every member the config, the
mission and the summary read; the registry checks an entry against them when it is registered.

Register a stage::

    stages.register("mine", Stage("mine", plant="double_integrator", command="acceleration",
                                  controller=make_mine, params=MineParams,
                                  signals={"a_cmd": "vector"}))
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np
from pydantic import BaseModel, Field

from uavswarm.control.apf import ApfConfig, apf_controller
from uavswarm.control.base import StageContext
from uavswarm.control.baselines import BaselineConfig, baseline_controller
from uavswarm.control.cluster import ClusterConfig, cluster_controller
from uavswarm.control.cruise import CruiseConfig, cruise_controller
from uavswarm.params import Strict
from uavswarm.plants import Edit, Plant
from uavswarm.registry import Registry

Array = np.ndarray
ControllerFactory = Callable[[Any, StageContext, Any], Any]
"""``controller(params, ctx, field) -> Controller``."""


@dataclass(frozen=True)
class Stage:
    """One controller on one plant (see the module docstring)."""

    name: str
    plant: str
    command: str
    controller: ControllerFactory
    reads: str = "velocity"
    signals: Mapping[str, str] = field(default_factory=dict)
    cruise_metrics: bool = False
    dims: tuple[int, ...] = (2, 3)
    params: type[BaseModel] | None = None
    table: str | None = None

    def __post_init__(self) -> None:
        if self.params is not None and self.table is None:
            object.__setattr__(self, "table", self.name)
        if self.reads not in ("velocity", "heading"):
            raise ValueError(f"stage {self.name!r}: reads = {self.reads!r}, allowed: "
                             "velocity, heading")


@dataclass(frozen=True)
class Mission:
    """Stages flown in sequence on one hybrid plant: ``switch(params, ctx)`` builds the rule
    ``(k, t, plant, x, state) -> (B,) bool`` (members leaving their stage now) and
    ``handoff(plant, x, members, ctx)`` the :class:`~uavswarm.plants.Edit` applied to them."""

    name: str
    stages: tuple[str, ...]
    plant: str
    switch: Callable[[Any, StageContext], Callable[..., Array]]
    handoff: Callable[[Plant, Array, Array, StageContext], Edit]
    command: str = "hybrid"
    dims: tuple[int, ...] = (2,)
    params: type[BaseModel] | None = None
    table: str | None = None

    def __post_init__(self) -> None:
        if self.params is not None and self.table is None:
            object.__setattr__(self, "table", self.name)


class EntrySpec(Protocol):
    """The members every registered stage and mission has."""

    @property
    def name(self) -> str: ...
    @property
    def plant(self) -> str: ...
    @property
    def command(self) -> str: ...
    @property
    def dims(self) -> tuple[int, ...]: ...
    @property
    def params(self) -> type[BaseModel] | None: ...
    @property
    def table(self) -> str | None: ...


@runtime_checkable
class StageSpec(EntrySpec, Protocol):
    """Every member of a stage entry that the config, the mission and the summary read
    (:class:`Stage` is the implementation; see its fields for the meanings and defaults)."""

    @property
    def controller(self) -> ControllerFactory: ...
    @property
    def reads(self) -> str: ...
    @property
    def signals(self) -> Mapping[str, str]: ...
    @property
    def cruise_metrics(self) -> bool: ...


@runtime_checkable
class MissionSpec(EntrySpec, Protocol):
    """Every member of a mission entry that the config and the mission read (:class:`Mission`
    is the implementation)."""

    @property
    def stages(self) -> tuple[str, ...]: ...
    @property
    def switch(self) -> Callable[[Any, StageContext], Callable[..., Array]]: ...
    @property
    def handoff(self) -> Callable[[Plant, Array, Array, StageContext], Edit]: ...


ENTRY_MEMBERS = ("name", "plant", "command", "dims", "params", "table")
STAGE_MEMBERS = (*ENTRY_MEMBERS, "controller", "reads", "signals", "cruise_metrics")
MISSION_MEMBERS = (*ENTRY_MEMBERS, "stages", "switch", "handoff")


def stage_entry(name: str, entry: Any) -> Stage | Mission:
    """The registry's ``make``: ``entry`` if it is a :class:`Stage` or :class:`Mission` (or has
    every member of :class:`StageSpec` / :class:`MissionSpec`), else a ``TypeError`` naming
    what it lacks -- at registration, not when a run first reads the member."""
    if isinstance(entry, Stage | Mission):
        return entry
    members = MISSION_MEMBERS if hasattr(entry, "stages") else STAGE_MEMBERS
    missing = [m for m in members if not hasattr(entry, m)]
    if missing:
        raise TypeError(f"stage {name!r}: {type(entry).__name__} lacks {', '.join(missing)} "
                        "(register a uavswarm.Stage or uavswarm.Mission)")
    return entry


stages: Registry[Stage | Mission] = Registry("stage", make=stage_entry)


CRUISE_SIGNALS = {"s": "vector", "a_cmd": "vector", "u": "vector", "p_ref": "vector",
                  "p_des": "vector", "V": "member"}
CLUSTER_SIGNALS = {"force": "vector", "alpha_r": "agent", "v_cmd": "agent",
                   "omega_cmd": "agent"}

stages.register("cruise", Stage("cruise", "double_integrator", "acceleration",
                                cruise_controller, signals=CRUISE_SIGNALS,
                                cruise_metrics=True, params=CruiseConfig))
stages.register("apf", Stage("apf", "double_integrator", "acceleration", apf_controller,
                             signals={"a_cmd": "vector", "force": "vector"}, params=ApfConfig))
stages.register("baseline", Stage("baseline", "double_integrator", "acceleration",
                                  baseline_controller, signals={"a_cmd": "vector"},
                                  params=BaselineConfig))
stages.register("cluster", Stage("cluster", "unicycle", "unicycle", cluster_controller,
                                 reads="heading", signals=CLUSTER_SIGNALS, dims=(2,),
                                 params=ClusterConfig))


# ------------------------------------------------------------------------------ the mission
class MissionConfig(Strict):
    """Cruise -> cluster staging (scenario table ``[mission]``)."""

    switch: Literal["radius", "sliding", "either"] = Field(
        "radius", description="switch when all UAVs are within r_switch (radius), are in the "
        "|s| < s_threshold band and at rest, speed < s_threshold (sliding), or either")
    r_switch: float | None = Field(None, gt=0, description="switch radius [m] (default: d0)")
    s_threshold: float = Field(0.05, gt=0, description="sliding switch threshold on |s| [m/s]")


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


def mission_switch(prm: MissionConfig, ctx: StageContext) -> Callable[..., Array]:
    """The cruise -> cluster switch rule of ``[mission]`` (:func:`switch_due` on the state and
    the previous sample's sliding variable ``s``; never at the first sample; ``r_switch``
    defaults to ``d_0``)."""
    r_sw = prm.r_switch if prm.r_switch is not None else ctx.d0
    p_o, s_th, mode = ctx.p_o, prm.s_threshold, prm.switch

    def rule(k: int, t: float, plant: Plant, x: Array, cs: dict) -> Array:
        last_s = cs["last"].get("cruise", {}).get("s")
        if last_s is None or k == 0:
            return np.zeros(x.shape[0], dtype=bool)
        return switch_due(mode, plant.positions(x), plant.velocities(x), last_s, p_o, r_sw,
                          s_th)

    return rule


def heading_handoff(plant: Plant, x: Array, go: Array, ctx: StageContext) -> Edit:
    """Hand-off ``(p, v) -> (p, θ = atan2(v_y, v_x))`` for the members ``go`` (towards ``p_O``
    for a member at rest)."""
    v = plant.velocities(x[go])
    speed = np.linalg.norm(v, axis=-1)
    rel = ctx.p_o - plant.positions(x[go])
    theta = np.where(speed > 1e-9, np.arctan2(v[..., 1], v[..., 0]),
                     np.arctan2(rel[..., 1], rel[..., 0]))
    return Edit(heading=theta, members=go)


stages.register("mission", Mission("mission", ("cruise", "cluster"), "mission_hybrid",
                                   mission_switch, heading_handoff, params=MissionConfig))


def stage_names(entry: Stage | Mission) -> tuple[str, ...]:
    """The stages an entry flies, in order."""
    return entry.stages if isinstance(entry, Mission) else (entry.name,)


def stage_tables() -> dict[str, type[BaseModel]]:
    """``{table: params model}`` of every registered stage and mission that declares one."""
    out: dict[str, type[BaseModel]] = {}
    for name, entry in stages.items():
        if entry.params is None or entry.table is None:
            continue
        have = out.get(entry.table)
        if have is not None and have is not entry.params:
            raise ValueError(f"stage {name!r} reads table [{entry.table}] with another model "
                             f"than a stage registered before it; give it its own table")
        out[entry.table] = entry.params
    return out
