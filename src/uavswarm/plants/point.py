"""The point-mass plants of the paper: the double integrator (cruise), the unicycle (cluster
stage) and the hybrid mission plant that switches between them per batch member.

State layouts (last axis):

* ``double_integrator`` (2-D/3-D): ``[p, v]``; command ``a_cmd``; ``d`` an acceleration;
* ``unicycle`` (2-D): ``[x, y, θ]``; command ``(v, ω)``; ``d`` a drift velocity;
* ``mission_hybrid`` (2-D): ``[x, y, v_x, v_y, θ]``; each batch member's stage selects the
  double integrator (stage 0, ``d[..., :2]``) or the unicycle (stage 1, ``d[..., 2:]``).

Each has a compiled RK4 kernel (``compiled_substeps``) that serves it from
:data:`~uavswarm.plants.base.COMPILED_PLANT_UAVS` UAVs; they take no ``[plant] params``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from uavswarm.models import double_integrator_rhs, unicycle_rhs
from uavswarm.params import Strict
from uavswarm.plants.base import COMPILED_PLANT_UAVS, PlantBase, plants

Array = np.ndarray


class NoParams(Strict):
    """The parameter model of a plant that takes none: every key is refused."""


@dataclass(frozen=True)
class DoubleIntegrator(PlantBase):
    """Double integrator in ``dim`` dimensions, Eq. (27): ``[p, v]``, ``v̇ = a_cmd + d``."""

    dim: int = 2
    n_sub: int = 4
    name: str = "double_integrator"
    command: ClassVar[str] = "acceleration"

    @property
    def n_x(self) -> int:
        return 2 * self.dim

    @property
    def n_d(self) -> int:
        """Disturbance channels: an acceleration per axis."""
        return self.dim

    @property
    def position_cols(self) -> slice:
        return slice(0, self.dim)

    @property
    def velocity_cols(self) -> slice:
        return slice(self.dim, 2 * self.dim)

    def init(self, x0: Mapping[str, Array]) -> Array:
        return np.concatenate([x0["p"], x0["v"]], axis=-1)

    def rhs(self, x: Array, u: Array, d: Array) -> Array:
        return double_integrator_rhs(x, u, d)

    def compiled_substeps(self, x: Array, u: Any, d: Array, h: float, n_sub: int) -> Array:
        """:func:`kernels.double_integrator_rk4`: the RK4 stages of :meth:`rhs`, compiled."""
        from uavswarm import kernels

        out = np.empty_like(x)
        kernels.double_integrator_rk4(np.ascontiguousarray(x), np.asarray(u + d, dtype=float),
                                      h, n_sub, out)
        return out


def unicycle_velocity(theta: Array, speed: Array) -> Array:
    """Velocity of a unicycle, ``v (cos θ, sin θ)``, ``(..., 2)``; from
    :data:`COMPILED_PLANT_UAVS` UAVs by the vectorised kernel
    (:func:`kernels.unicycle_velocity_lanes`, ``sin``/``cos`` within 1 ulp of NumPy's)."""
    theta = np.asarray(theta, dtype=float)
    speed = np.asarray(speed, dtype=float)
    if theta.size < COMPILED_PLANT_UAVS or theta.shape != speed.shape:
        return speed[..., None] * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    from uavswarm import kernels

    out = np.empty((*theta.shape, 2))
    kernels.unicycle_velocity_lanes(theta.reshape(-1), speed.reshape(-1),
                                    out.reshape(-1, 2))
    return out


@dataclass(frozen=True)
class Unicycle(PlantBase):
    """Unicycle (2-D), Eq. (38): ``[x, y, θ]``, command ``(v, ω)``, ``d`` a drift velocity."""

    dim: int = 2
    n_sub: int = 4
    name: str = "unicycle"
    command: ClassVar[str] = "unicycle"
    n_x: ClassVar[int] = 3
    n_d: ClassVar[int] = 2
    position_cols: ClassVar[slice] = slice(0, 2)
    heading_col: ClassVar[int] = 2
    extras: ClassVar[Mapping[str, str]] = {"velocity": "m/s"}

    def init(self, x0: Mapping[str, Array]) -> Array:
        return np.concatenate([x0["p"], x0["theta"][..., None]], axis=-1)

    def rhs(self, x: Array, u: Array, d: Array) -> Array:
        return unicycle_rhs(x, u, d)

    def velocities(self, x: Array, u: Array | None = None) -> Array:
        """``v (cos θ, sin θ)`` under the command ``u = (v, ω)``; zero without one."""
        if u is None:
            return np.zeros_like(x[..., :2])
        return unicycle_velocity(x[..., 2], u[..., 0])

    def record_extras(self, x: Array, u: Array) -> dict[str, Array]:
        return {"velocity": self.velocities(x, u)}

    def compiled_substeps(self, x: Array, u: Any, d: Array, h: float, n_sub: int) -> Array:
        """:func:`kernels.unicycle_rk4_lanes`: the RK4 stages of :meth:`rhs`, compiled, the
        loop over UAVs vectorised (branch-free ``sin``/``cos``, equal to the C library's to
        1 ulp)."""
        from uavswarm import kernels

        out = np.empty_like(x)
        kernels.unicycle_rk4_lanes(np.ascontiguousarray(x), np.ascontiguousarray(u, dtype=float),
                             np.ascontiguousarray(d, dtype=float), h, n_sub, out)
        return out


@dataclass(frozen=True)
class MissionPlant(PlantBase):
    """Hybrid 2-D plant ``[x, y, v_x, v_y, θ]`` of the cruise -> cluster mission.  The command
    is ``(a (B,N,2), vω (B,N,2), stage (B,))``; disturbance channels ``[a_x, a_y]`` (cruise) and
    ``[d_x, d_y]`` (cluster).  The velocity columns hold the double integrator's velocity; in
    the cluster stage they are frozen and the velocity is the unicycle's, recorded as the
    extra ``velocity``."""

    dim: int = 2
    n_sub: int = 4
    name: str = "mission_hybrid"
    command: ClassVar[str] = "hybrid"
    n_x: ClassVar[int] = 5
    n_d: ClassVar[int] = 4
    position_cols: ClassVar[slice] = slice(0, 2)
    velocity_cols: ClassVar[slice] = slice(2, 4)
    heading_col: ClassVar[int] = 4
    extras: ClassVar[Mapping[str, str]] = {"velocity": "m/s"}

    def init(self, x0: Mapping[str, Array]) -> Array:
        """``θ`` starts along the initial velocity (the cruise stage does not move it)."""
        v0 = x0["v"]
        heading0 = np.arctan2(v0[..., 1], v0[..., 0])
        return np.concatenate([x0["p"], v0, heading0[..., None]], axis=-1)

    def rhs(self, x: Array, u: tuple[Array, Array, Array], d: Array) -> Array:
        a, vw, stage = u
        cruise = (stage == 0)[:, None, None]
        di = double_integrator_rhs(x[..., :4], a, d[..., :2])
        uni = unicycle_rhs(x[..., [0, 1, 4]], vw, d[..., 2:])
        out_cruise = np.concatenate([di, np.zeros_like(x[..., :1])], axis=-1)
        out_cluster = np.concatenate([uni[..., :2], np.zeros_like(x[..., 2:4]), uni[..., 2:]],
                                     axis=-1)
        return np.where(cruise, out_cruise, out_cluster)

    def velocities(self, x: Array, u: tuple[Array, Array, Array] | None = None) -> Array:
        """The double integrator's velocity in stage 0, the unicycle's ``v (cos θ, sin θ)``
        in stage 1 (needs the command ``u``)."""
        if u is None:
            return x[..., 2:4]
        _, vw, stage = u
        cruise = stage == 0
        if cruise.all():
            return x[..., 2:4]
        v_cl = unicycle_velocity(x[..., 4], vw[..., 0])
        return np.where(cruise[:, None, None], x[..., 2:4], v_cl)

    def record_extras(self, x: Array, u: tuple[Array, Array, Array]) -> dict[str, Array]:
        return {"velocity": self.velocities(x, u)}

    def compiled_substeps(self, x: Array, u: Any, d: Array, h: float, n_sub: int) -> Array:
        """:func:`kernels.mission_rk4`: the RK4 stages of :meth:`rhs`, compiled."""
        from uavswarm import kernels

        a, vw, stage = u
        out = np.empty_like(x)
        kernels.mission_rk4(np.ascontiguousarray(x), np.asarray(a + d[..., :2], dtype=float),
                            np.ascontiguousarray(vw, dtype=float),
                            np.ascontiguousarray(d[..., 2:], dtype=float),
                            np.ascontiguousarray(stage == 0), h, n_sub, out)
        return out


plants.register("double_integrator", DoubleIntegrator, params=NoParams)
plants.register("unicycle", Unicycle, params=NoParams)
plants.register("mission_hybrid", MissionPlant, params=NoParams)
