"""An example uavswarm plug-in: one of each kind of extension, registered on import, written
against the public API only (``import uavswarm as us``).

* reaching law ``smooth_exponential``: ``ṡ = -ε tanh(s/φ) - k s`` (the exponential law with its
  sign function smoothed over a width ``φ``: no chattering, a residual band of order ``φ``);
* plant ``quadratic_drag`` with its parameter model (``[plant] params = {drag = ...}``): a
  double integrator with quadratic aerodynamic drag, ``ṗ = v``, ``v̇ = a_cmd + d - c_D ||v|| v``
  (``c_D = ρ C_D A / (2 m)`` [1/m]); the controllers do not know the drag, so it tests their
  robustness to an unmodelled, speed-dependent force;
* stage ``aligned`` with its own scenario table ``[aligned]``: plain APF with velocity alignment
  to the swarm's mean velocity, ``a = F_att + Σ_j F_rep,ij - c v + γ (v̄ - v)``
  (``uavswarm run --preset paper-cruise --set stage=aligned --set aligned.gamma=2``);
* baseline ``apf_alignment``: the same law as a baseline method (``stage = "baseline"``,
  ``baseline.name = "apf_alignment"``), so it also appears in ``uavswarm compare``;
* metric ``mean_speed`` (in ``metrics.json`` as ``final_mean_speed``) and summary entry
  ``peak_speed`` (the largest UAV speed over the run);
* compare scenario ``example_small`` (6 UAVs near ``p_O``, 10 s), for a quick
  ``uavswarm compare --plugin examples.plugin --methods apf_alignment,apf
  --metrics final_mean_speed,final_C_bar --scenarios example_small``.

Use it from the repository root (the current directory is on the plug-in import path)::

    uavswarm run --plugin examples.plugin --preset paper-cruise \\
        --set cruise.law=smooth_exponential --set plant.name=quadratic_drag \\
        --set plant.params.drag=0.05

or list ``plugins = ["examples.plugin"]`` in a scenario or sweep file, or advertise the module
in the ``uavswarm.plugins`` entry-point group of an installed package.  A sweep on a Dask
cluster ships this package to the workers itself (``uavswarm sweep --scheduler ...``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import Field

import uavswarm as us

Array = np.ndarray


# ----------------------------------------------------------------------------- reaching law
class SmoothExponentialParams(us.LawParams):
    eps: float = Field(1.0, gt=0, description="switching gain ε")
    k: float = Field(2.0, gt=0, description="proportional gain k [1/s]")
    phi: float = Field(0.05, gt=0, description="smoothing width φ of tanh(s/φ)")


@us.registries.reaching_laws.register("smooth_exponential", params=SmoothExponentialParams)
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


class QuadraticDragParams(us.Strict):
    """``[plant] params`` of ``quadratic_drag`` (checked when the scenario is loaded)."""

    drag: float = Field(0.02, ge=0, description="quadratic drag coefficient c_D [1/m]")


@dataclass(frozen=True)
class QuadraticDrag(us.DoubleIntegrator):
    """Double integrator with quadratic drag ``c_D ||v|| v`` (``drag = c_D`` [1/m]).  It
    overrides ``rhs``, so the double integrator's compiled kernel never serves it: it is
    integrated by RK4 of this ``rhs`` at every swarm size."""

    drag: float = 0.02
    name: str = "quadratic_drag"

    def rhs(self, x: Array, u: Array, d: Array) -> Array:
        return quadratic_drag_rhs(x, u, d, self.drag)


us.registries.plants.register("quadratic_drag", QuadraticDrag, params=QuadraticDragParams)


# ----------------------------------------------------------------------------- stage
@dataclass(frozen=True)
class AlignedApfController(us.ApfController):
    """Plain APF plus alignment to the mean velocity: ``a = F - c v + γ (v̄ - v)``."""

    gamma: float = 0.5

    def step(self, state: dict, t: float, p: Array, v: Array
             ) -> tuple[Array, dict, dict[str, Any]]:
        force = us.attraction(p, self.p_o, self.k_a) + self.field.repulsion(p)
        align = self.gamma * (v.mean(axis=-2, keepdims=True) - v)
        a = force - self.damping * v + align
        return a, state, {"a_cmd": a, "force": force}


class AlignedParams(us.Strict):
    """The ``aligned`` stage's table ``[aligned]``."""

    damping: float = Field(0.2, ge=0, description="viscous damping c [1/s]")
    gamma: float = Field(0.5, ge=0, description="alignment gain γ [1/s]")


def aligned_controller(prm: AlignedParams, ctx: us.StageContext, field: us.PairField
                       ) -> AlignedApfController:
    """The stage's controller from its table and the scenario's target and attraction."""
    return AlignedApfController(field, ctx.p_o, ctx.k_a, prm.damping, gamma=prm.gamma)


us.registries.stages.register("aligned", us.Stage(
    "aligned", plant="double_integrator", command="acceleration", controller=aligned_controller,
    params=AlignedParams, signals={"a_cmd": "vector", "force": "vector"}))


# ----------------------------------------------------------------------------- baseline
class AlignedApfParams(us.BaselineParams):
    damping: float = Field(0.2, ge=0, description="viscous damping c [1/s]")
    gamma: float = Field(0.5, ge=0, description="alignment gain γ [1/s]")


def _make_aligned(prm: AlignedApfParams, field: us.PairField, p_o: Array, k_a: float
                  ) -> AlignedApfController:
    return AlignedApfController(field, p_o, k_a, prm.damping, gamma=prm.gamma)


us.registries.baselines.register("apf_alignment", us.Baseline(
    AlignedApfParams, _make_aligned, "plain APF with velocity alignment (example)"))


# ----------------------------------------------------------------------------- metrics
@us.registries.metric_functions.register("mean_speed", of="v", summary="final_mean_speed")
def mean_speed(v: Array) -> Array:
    """Mean UAV speed ``(1/N) Σ_i ||v_i||`` of a snapshot ``(..., N, dim)``."""
    return np.mean(np.linalg.norm(v, axis=-1), axis=-1)


@us.register_summary
def peak_speed(ctx: us.Context) -> dict[str, Array]:
    """The largest UAV speed over the whole run, per member."""
    return {"peak_speed": np.nanmax(np.linalg.norm(ctx.v, axis=-1), axis=(-1, -2))}


# ----------------------------------------------------------------------------- compare scenario
us.registries.compare_scenarios.register("example_small", us.CompareScenario(
    "example_small", "6 UAVs in a 14 m square about p_O, at rest, 10 s (example plug-in)",
    {"n_agents": 6, "initial": {"center": [0.0, 0.0], "side": 14.0, "speed": 0.0,
                                "heading": "random"},
     "time": {"duration": 10.0}, "metrics": {"cluster_radius": 10.0},
     "disturbance": {"wind_accel": [0.0, 0.0], "wind_drift": [0.0, 0.0]}}, "near"))
