"""Agent models (SPEC §3-4): right-hand sides ``ẋ = f(x, u, d)`` on ``(B, N, n_x)`` arrays.

State layouts (last axis):

* double integrator, dim 2 or 3: ``[p (dim), v (dim)]``; input ``u = a_cmd (B, N, dim)``;
  disturbance ``d`` is an acceleration ``(B, N, dim)``.
* unicycle: ``[x, y, θ]``; input ``u = (v, ω)`` as ``(B, N, 2)``; disturbance ``d`` is a drift
  velocity ``(B, N, 2)`` (wind on a kinematic model).
* mission (hybrid, 2-D): ``[x, y, v_x, v_y, θ]``; the stage of each batch member selects the
  double integrator (stage 0) or the unicycle (stage 1) -- see :mod:`uavswarm.mission`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

Array = np.ndarray

COMPILED_PLANT_UAVS = 4096
"""From this many UAVs in a batch (``B·N``) the plants integrate with their compiled RK4
kernels (:mod:`uavswarm.kernels`); below, the NumPy :func:`rk4_step` (the reference)."""


def double_integrator_rhs(x: Array, a: Array, d: Array) -> Array:
    """Double integrator, Eq. (27), reconstructed [R-high]: ``ṗ = v``, ``v̇ = a_cmd + d``."""
    dim = a.shape[-1]
    return np.concatenate([x[..., dim:], a + d], axis=-1)


def unicycle_rhs(x: Array, u: Array, d: Array) -> Array:
    """Unicycle, Eq. (38), reconstructed [R-high]: ``ẋ = v cos θ + d_x``, ``ẏ = v sin θ + d_y``,
    ``θ̇ = ω``."""
    th = x[..., 2]
    v = u[..., 0]
    return np.stack([v * np.cos(th) + d[..., 0], v * np.sin(th) + d[..., 1], u[..., 1]], axis=-1)


def saturate_norm(a: Array, a_max: float) -> Array:
    """Norm saturation ``a · min(1, a_max/||a||)`` along the last axis (keeps the direction)."""
    n = np.linalg.norm(a, axis=-1, keepdims=True)
    scale = np.minimum(1.0, a_max / np.maximum(n, 1e-300))
    return a * scale


def clip_unicycle(v: Array, w: Array, v_max: float, omega_max: float, v_nonneg: bool
                  ) -> tuple[Array, Array]:
    """Input limits of the unicycle: ``|v| ≤ v_max`` (``0 ≤ v`` for fixed-wing),
    ``|ω| ≤ ω_max``."""
    v = np.clip(v, 0.0 if v_nonneg else -v_max, v_max)
    return v, np.clip(w, -omega_max, omega_max)


@dataclass(frozen=True)
class DoubleIntegrator:
    """Double-integrator plant in ``dim`` dimensions."""

    dim: int = 2
    name: str = "double_integrator"
    has_velocity_state = True

    @property
    def velocity_slice(self) -> slice:
        return slice(self.dim, 2 * self.dim)

    @property
    def n_d(self) -> int:
        """Disturbance channels: an acceleration per axis."""
        return self.dim

    @property
    def n_x(self) -> int:
        return 2 * self.dim

    def rhs(self, x: Array, u: Array, d: Array) -> Array:
        return double_integrator_rhs(x, u, d)

    def positions(self, x: Array) -> Array:
        return x[..., : self.dim]

    def velocities(self, x: Array, u: Array | None = None) -> Array:
        return x[..., self.dim:]

    def substeps(self, x: Array, u: Array, d: Array, h: float, n_sub: int) -> Array:
        """``n_sub`` RK4 steps with ``u``, ``d`` held; compiled
        (:func:`kernels.double_integrator_rk4`, the same stages) for large swarms."""
        if x.shape[0] * x.shape[1] < COMPILED_PLANT_UAVS:
            return rk4_substeps(self.rhs, x, u, d, h, n_sub)
        from uavswarm import kernels

        out = np.empty_like(x)
        kernels.double_integrator_rk4(np.ascontiguousarray(x), np.asarray(u + d, dtype=float),
                                      h, n_sub, out)
        return out


@dataclass(frozen=True)
class Unicycle:
    """Unicycle plant (2-D)."""

    dim: int = 2
    name: str = "unicycle"
    has_velocity_state = False
    n_d = 2  # drift velocity per axis

    @property
    def n_x(self) -> int:
        return 3

    def rhs(self, x: Array, u: Array, d: Array) -> Array:
        return unicycle_rhs(x, u, d)

    def positions(self, x: Array) -> Array:
        return x[..., :2]

    def velocities(self, x: Array, u: Array | None = None) -> Array:
        if u is None:
            return np.zeros_like(x[..., :2])
        th = x[..., 2]
        return u[..., :1] * np.stack([np.cos(th), np.sin(th)], axis=-1)

    def headings(self, x: Array) -> Array:
        return x[..., 2]

    def substeps(self, x: Array, u: Array, d: Array, h: float, n_sub: int) -> Array:
        """``n_sub`` RK4 steps with ``u``, ``d`` held; compiled (:func:`kernels.unicycle_rk4`,
        the same stages as :func:`rk4_step`) for large swarms, NumPy otherwise."""
        if x.shape[0] * x.shape[1] < COMPILED_PLANT_UAVS:
            return rk4_substeps(self.rhs, x, u, d, h, n_sub)
        from uavswarm import kernels

        out = np.empty_like(x)
        kernels.unicycle_rk4(np.ascontiguousarray(x), np.ascontiguousarray(u, dtype=float),
                             np.ascontiguousarray(d, dtype=float), h, n_sub, out)
        return out


def rk4_substeps(rhs, x: Array, u, d: Array, h: float, n_sub: int) -> Array:
    """``n_sub`` :func:`rk4_step` steps of ``ẋ = rhs(x, u, d)`` with ``u``, ``d`` held (the NumPy
    reference the plants' compiled kernels reproduce)."""
    for _ in range(n_sub):
        x = rk4_step(rhs, x, u, d, h)
    return x


def rk4_step(rhs, x: Array, u, d: Array, h: float) -> Array:
    """One classical Runge-Kutta step of ``ẋ = rhs(x, u, d)`` with ``u``, ``d`` held."""
    k1 = rhs(x, u, d)
    k2 = rhs(x + 0.5 * h * k1, u, d)
    k3 = rhs(x + 0.5 * h * k2, u, d)
    k4 = rhs(x + h * k3, u, d)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
