"""Second-order APF swarm, Eq. (6), reconstructed [R-high], as a controller of double
integrators: ``a_cmd = F_att + Σ_j F_rep,ij - c ṗ`` (unit mass).  Used for Proposition 1 and as
the plain-APF baseline."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field

from uavswarm.control.base import ControllerBase, StageContext
from uavswarm.fields import apf_law, attraction
from uavswarm.models import saturate_norm
from uavswarm.pairs import PairField
from uavswarm.params import Strict
from uavswarm.sensing import with_sensed_field

Array = np.ndarray


@dataclass(frozen=True)
class ApfController(ControllerBase):
    field: PairField
    p_o: Array
    k_a: float = 0.01
    damping: float = 0.5
    a_max: float = np.inf

    with_view = with_sensed_field  # the controller on a limited view of its neighbours

    def init(self, p0: Array, v0: Array) -> dict[str, Array]:
        return {}

    def step(self, state: dict, t: float, p: Array, v: Array
             ) -> tuple[Array, dict, dict[str, Any]]:
        force = attraction(p, self.p_o, self.k_a) + self.field.repulsion(p)
        a = apf_law(force, v, self.damping)
        if np.isfinite(self.a_max):
            a = saturate_norm(a, self.a_max)
        return a, state, {"a_cmd": a, "force": force}


class ApfConfig(Strict):
    """Second-order APF swarm, Eq. 6 (stage ``apf``, scenario table ``[apf]``)."""

    damping: float = Field(0.5, ge=0, description="viscous damping c [1/s] (unit mass)")
    a_max: float = Field(math.inf, gt=0, allow_inf_nan=True,
                         description="acceleration limit [m/s²] (inf: none)")


def apf_controller(prm: ApfConfig, ctx: StageContext, field: PairField) -> ApfController:
    """The ``apf`` stage's controller from its table and the scenario's context."""
    return ApfController(field, ctx.p_o, ctx.k_a, prm.damping, prm.a_max)
