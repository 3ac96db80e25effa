"""Classical controllers to compare against (SPEC §9, MATH.md §6), for double integrators.

Each baseline is registered in :data:`baselines` as a :class:`Baseline`: a pydantic model of its
parameters and a factory ``make(params, field, p_o, k_a) -> controller``.  A controller has the
interface of :class:`uavswarm.control.apf.ApfController`: ``init(p0, v0) -> state`` and
``step(state, t, p, v) -> (a_cmd, state, signals)`` with ``signals["a_cmd"]``.  A scenario picks
one with ``stage = "baseline"`` and ``[baseline] name = "...", params = {...}``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from uavswarm.control.apf import ApfController
from uavswarm.neighbors import PairField
from uavswarm.registry import Registry


class BaselineParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class Baseline:
    params: type[BaselineParams]
    make: Callable[[Any, PairField, np.ndarray, float], Any]
    description: str = ""


baselines: Registry[Baseline] = Registry("baseline controller")


class ApfParams(BaselineParams):
    damping: float = Field(0.5, ge=0, description="viscous damping c [1/s]")
    a_max: float = Field(math.inf, gt=0, description="acceleration limit [m/s²]")


baselines.register("apf", Baseline(
    ApfParams,
    lambda prm, field, p_o, k_a: ApfController(field, p_o, k_a, prm.damping, prm.a_max),
    "plain APF, Eq. 6, with the scenario's coefficient schedule (fixed for the classical one)"))
