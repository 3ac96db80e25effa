"""Agent models: right-hand sides ``ẋ = f(x, u, d)`` on ``(B, N, n_x)`` arrays, input limits and
the RK4 step (the plants built on them are in :mod:`uavswarm.plants`).

State layouts (last axis):

* double integrator, dim 2 or 3: ``[p (dim), v (dim)]``; input ``u = a_cmd (B, N, dim)``;
  disturbance ``d`` is an acceleration ``(B, N, dim)``.
* unicycle: ``[x, y, θ]``; input ``u = (v, ω)`` as ``(B, N, 2)``; disturbance ``d`` is a drift
  velocity ``(B, N, 2)`` (wind on a kinematic model).
* mission (hybrid, 2-D): ``[x, y, v_x, v_y, θ]``; the stage of each batch member selects the
  double integrator (stage 0) or the unicycle (stage 1).
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray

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


def saturate_norm(a: Array, a_max: float | Array) -> Array:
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
