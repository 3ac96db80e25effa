"""An example uavswarm plug-in: one of each kind of extension, registered on import.

* reaching law ``smooth_exponential``: ``ṡ = -ε tanh(s/φ) - k s`` (the exponential law with its
  sign function smoothed over a width ``φ``: no chattering, a residual band of order ``φ``);
* plant ``quadratic_drag``: a double integrator with quadratic aerodynamic drag,
  ``ṗ = v``, ``v̇ = a_cmd + d - c_D ||v|| v`` (``c_D = ρ C_D A / (2 m)`` [1/m]); the controllers
  do not know the drag, so it tests their robustness to an unmodelled, speed-dependent force;
* baseline ``apf_alignment``: plain APF with velocity alignment to the swarm's mean velocity,
  ``a = F_att + Σ_j F_rep,ij - c v + γ (v̄ - v)``;
* metric ``mean_speed`` (in ``metrics.json`` as ``final_mean_speed``) and summary entry
  ``peak_speed`` (the largest UAV speed over the run).

Use it from the repository root (the current directory is on the plug-in import path)::

    uavswarm run --plugin examples.plugin --preset paper-cruise \\
        --set cruise.law=smooth_exponential --set plant.name=quadratic_drag

or list ``plugins = ["examples.plugin"]`` in a scenario or sweep file, or advertise the module
in the ``uavswarm.plugins`` entry-point group of an installed package.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field

from uavswarm.control.apf import ApfController
from uavswarm.control.baselines import Baseline, BaselineParams, baselines
from uavswarm.fields import attraction
from uavswarm.metrics import metric_functions
from uavswarm.pairs import PairField
from uavswarm.plants import DoubleIntegrator, plants
from uavswarm.reaching import LawParams, reaching_laws
from uavswarm.sim.summary import Context, register_summary

Array = np.ndarray


# ----------------------------------------------------------------------------- reaching law
class SmoothExponentialParams(LawParams):
    eps: float = Field(1.0, gt=0, description="switching gain ε")
    k: float = Field(2.0, gt=0, description="proportional gain k [1/s]")
    phi: float = Field(0.05, gt=0, description="smoothing width φ of tanh(s/φ)")


@reaching_laws.register("smooth_exponential", params=SmoothExponentialParams)
def smooth_exponential(s: Array, *, eps: float, k: float, phi: float) -> Array:
    """``ṡ = -ε tanh(s/φ) - k s``."""
    return -eps * np.tanh(s / phi) - k * s


# ----------------------------------------------------------------------------- plant
def quadratic_drag_rhs(x: Array, a: Array, d: Array, c_d: float) -> Array:
    """``ṗ = v``, ``v̇ = a + d - c_D ||v|| v`` on ``x = [p, v]``."""
    dim = a.shape[-1]
    v = x[..., dim:]
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.concatenate([v, a + d - c_d * speed * v], axis=-1)


@dataclass(frozen=True)
class QuadraticDrag(DoubleIntegrator):
    """Double integrator with quadratic drag ``c_D ||v|| v`` (``drag = c_D`` [1/m])."""

    drag: float = 0.02
    name: str = "quadratic_drag"

    def __post_init__(self) -> None:
        if not self.drag >= 0:
            raise ValueError(f"drag = {self.drag} must be >= 0")


    def rhs(self, x: Array, u: Array, d: Array) -> Array:
        return quadratic_drag_rhs(x, u, d, self.drag)


plants.register("quadratic_drag", QuadraticDrag)


# ----------------------------------------------------------------------------- baseline
@dataclass(frozen=True)
class AlignedApfController(ApfController):
    """Plain APF plus alignment to the mean velocity: ``a = F - c v + γ (v̄ - v)``."""

    gamma: float = 0.5

    def step(self, state: dict, t: float, p: Array, v: Array
             ) -> tuple[Array, dict, dict[str, Any]]:
        force = attraction(p, self.p_o, self.k_a) + self.field.repulsion(p)
        align = self.gamma * (v.mean(axis=-2, keepdims=True) - v)
        a = force - self.damping * v + align
        return a, state, {"a_cmd": a, "force": force}


class AlignedApfParams(BaselineParams):
    damping: float = Field(0.2, ge=0, description="viscous damping c [1/s]")
    gamma: float = Field(0.5, ge=0, description="alignment gain γ [1/s]")


def _make_aligned(prm: AlignedApfParams, field: PairField, p_o: Array, k_a: float
                  ) -> AlignedApfController:
    return AlignedApfController(field, p_o, k_a, prm.damping, gamma=prm.gamma)


baselines.register("apf_alignment", Baseline(AlignedApfParams, _make_aligned,
                                             "plain APF with velocity alignment (example)"))


# ----------------------------------------------------------------------------- metrics
@metric_functions.register("mean_speed", of="v", summary="final_mean_speed")
def mean_speed(v: Array) -> Array:
    """Mean UAV speed ``(1/N) Σ_i ||v_i||`` of a snapshot ``(..., N, dim)``."""
    return np.mean(np.linalg.norm(v, axis=-1), axis=-1)


@register_summary
def peak_speed(ctx: Context) -> dict[str, Array]:
    """The largest UAV speed over the whole run, per member."""
    return {"peak_speed": np.nanmax(np.linalg.norm(ctx.v, axis=-1), axis=(-1, -2))}
