"""Stages as objects: what a scenario's ``stage`` names, in the :data:`stages` registry.

A :class:`Stage` is one controller flying one plant: the plant it flies by default
(``[plant] name = "auto"``), the command its controller gives (a plant must take it: see
:class:`uavswarm.plants.Plant`), a controller factory ``controller(cfg, field)``, what the
controller reads besides the positions (``"velocity"``: ``init(p0, v0)``, ``step(state, t, p,
v)``; ``"heading"``: ``init(p0, θ0)``, ``step(state, t, p, θ)``), the signals it records
(``{name: kind}``, kind ``"vector"`` ``(B, N, dim)``, ``"agent"`` ``(B, N)`` or ``"member"``
``(B,)``), whether its samples enter the cruise summary metrics, and the dimensions it supports.

A :class:`Mission` is stages flown in sequence by every batch member on one hybrid plant, with
a switch rule and a hand-off (the built-in ``mission``: ``cruise`` then ``cluster``, registered
by :mod:`uavswarm.sim.mission`, where its switch rule and hand-off live).  The summary's stage masks
and the recorded ``stage`` signal come from these entries, not from string compares.

Register a stage::

    stages.register("mine", Stage("mine", plant="double_integrator", command="acceleration",
                                  controller=lambda cfg, field: MyController(...),
                                  signals={"a_cmd": "vector"}))
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from uavswarm.control.apf import ApfController
from uavswarm.control.baselines import baselines
from uavswarm.control.cluster import ClusterController
from uavswarm.control.cruise import CruiseController
from uavswarm.pairs import PairField
from uavswarm.registry import Registry

if TYPE_CHECKING:
    from uavswarm.config import Scenario


@dataclass(frozen=True)
class Stage:
    """One controller on one plant (see the module docstring)."""

    name: str
    plant: str
    command: str
    controller: Callable[[Scenario, PairField], Any]
    reads: str = "velocity"
    signals: Mapping[str, str] = field(default_factory=dict)
    cruise_metrics: bool = False
    dims: tuple[int, ...] = (2, 3)


@dataclass(frozen=True)
class Mission:
    """Stages flown in sequence on one hybrid plant: ``switch(cfg)`` builds the rule
    ``(k, t, plant, x, state) -> (B,) bool`` (members leaving their stage now) and
    ``handoff(plant, x, members, cfg)`` the :class:`~uavswarm.plants.Edit` applied to them."""

    name: str
    stages: tuple[str, ...]
    plant: str
    switch: Callable[..., Callable[..., np.ndarray]]
    handoff: Callable[..., Any]
    command: str = "hybrid"
    dims: tuple[int, ...] = (2,)


stages: Registry[Stage | Mission] = Registry("stage")


def cruise_controller(cfg: Scenario, field: PairField) -> CruiseController:
    c = cfg.cruise
    return CruiseController(field=field, p_o=np.asarray(cfg.field.p_o, float), k_a=cfg.field.k_a,
                            c=c.c, law=c.law, law_params=c.law_kwargs(), a_max=c.a_max,
                            v_cruise=c.v_cruise, omega_f=c.omega_f, zeta=c.zeta,
                            a_ref_fraction=c.a_ref_fraction,
                            variant=c.variant, Tc=cfg.time.Tc,
                            governor_error_scale=c.governor_error_scale)


def cluster_controller(cfg: Scenario, field: PairField) -> ClusterController:
    c = cfg.cluster
    return ClusterController(field=field, p_o=np.asarray(cfg.field.p_o, float),
                             k_a=cfg.field.k_a, k=c.k, k_omega=c.k_omega, v_max=c.v_max,
                             omega_max=c.omega_max, v_nonneg=c.v_nonneg, form=c.form,
                             theta_rate=c.theta_rate, force_deadband=c.force_deadband,
                             d_s=cfg.field.d_s, Tc=cfg.time.Tc, v_rate_max=c.v_rate_max)


def apf_controller(cfg: Scenario, field: PairField) -> ApfController:
    return ApfController(field, np.asarray(cfg.field.p_o, float), cfg.field.k_a,
                         cfg.apf.damping, cfg.apf.a_max)


def baseline_controller(cfg: Scenario, field: PairField) -> Any:
    entry = baselines[cfg.baseline.name]
    return entry.make(entry.params(**cfg.baseline.params), field,
                      np.asarray(cfg.field.p_o, float), cfg.field.k_a)


CRUISE_SIGNALS = {"s": "vector", "a_cmd": "vector", "u": "vector", "p_ref": "vector",
                  "p_des": "vector", "V": "member"}
CLUSTER_SIGNALS = {"force": "vector", "alpha_r": "agent", "v_cmd": "agent",
                   "omega_cmd": "agent"}

stages.register("cruise", Stage("cruise", "double_integrator", "acceleration",
                                cruise_controller, signals=CRUISE_SIGNALS,
                                cruise_metrics=True))
stages.register("apf", Stage("apf", "double_integrator", "acceleration", apf_controller,
                             signals={"a_cmd": "vector", "force": "vector"}))
stages.register("baseline", Stage("baseline", "double_integrator", "acceleration",
                                  baseline_controller, signals={"a_cmd": "vector"}))
stages.register("cluster", Stage("cluster", "unicycle", "unicycle", cluster_controller,
                                 reads="heading", signals=CLUSTER_SIGNALS, dims=(2,)))


def stage_names(entry: Stage | Mission) -> tuple[str, ...]:
    """The stages an entry flies, in order."""
    return entry.stages if isinstance(entry, Mission) else (entry.name,)
