"""Olfati-Saber (2006) flocking, *IEEE TAC* 51(3):401-420, as pure batched functions of
``(..., N, dim)`` arrays over all pairs (σ-norm, bump, action function, pair potential,
Algorithms 1 and 2) and the controller composing them; registered as the baselines
``olfati_saber_1`` / ``olfati_saber_2`` in :mod:`uavswarm.control.baselines`."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np

from uavswarm.control.base import ControllerBase
from uavswarm.models import saturate_norm
from uavswarm.sensing import View

Array = np.ndarray


def pair_differences(p: Array) -> Array:
    """``z[..., i, j, :] = q_j - q_i`` for positions ``(..., N, dim)`` -> ``(..., N, N, dim)``."""
    return p[..., None, :, :] - p[..., :, None, :]


def sigma_norm(z: Array, eps: float = 0.1) -> Array:
    """σ-norm, Olfati-Saber (2006) Eq. (8), along the last axis:

        ||z||_σ = (1/ε) [sqrt(1 + ε ||z||²) - 1],   ε > 0.

    Unlike ``||z||`` it is differentiable at ``z = 0``."""
    z = np.asarray(z, dtype=float)
    return (np.sqrt(1.0 + eps * np.sum(z * z, axis=-1)) - 1.0) / eps


def sigma_scalar(x: float | Array, eps: float = 0.1) -> Array:
    """σ-norm of a distance: ``||x||_σ`` for a scalar (array) ``x = ||z||``, used for
    ``r_α = ||r||_σ`` and ``d_α = ||d||_σ``."""
    x = np.asarray(x, dtype=float)
    return (np.sqrt(1.0 + eps * x * x) - 1.0) / eps


def sigma_grad(z: Array, eps: float = 0.1) -> Array:
    """Gradient of the σ-norm, Olfati-Saber (2006) Eq. (9):

        σ_ε(z) = ∇||z||_σ = z / sqrt(1 + ε ||z||²) = z / (1 + ε ||z||_σ).

    ``n_ij = σ_ε(q_j - q_i)`` is the neighbour direction of Algorithm 1."""
    z = np.asarray(z, dtype=float)
    return z / np.sqrt(1.0 + eps * np.sum(z * z, axis=-1, keepdims=True))


def sigma_1(z: Array) -> Array:
    """Uniformly bounded sigmoid of the action function, element-wise:
    ``σ_1(z) = z / sqrt(1 + z²)``."""
    z = np.asarray(z, dtype=float)
    return z / np.sqrt(1.0 + z * z)


def sigma_1_vec(z: Array) -> Array:
    """Vector form along the last axis, ``σ_1(z) = z / sqrt(1 + ||z||²)`` (saturated γ-agent
    term of later papers)."""
    z = np.asarray(z, dtype=float)
    return z / np.sqrt(1.0 + np.sum(z * z, axis=-1, keepdims=True))


def bump(z: Array, h: float = 0.2) -> Array:
    """Bump function, Olfati-Saber (2006) Eq. (10), ``h ∈ (0, 1)``:

        ρ_h(z) = 1                                   for z ∈ [0, h),
                 ½ [1 + cos(π (z - h)/(1 - h))]      for z ∈ [h, 1],
                 0                                   otherwise.

    Smooth (C¹) and of compact support ``[0, 1]``."""
    z = np.asarray(z, dtype=float)
    mid = 0.5 * (1.0 + np.cos(np.pi * (z - h) / (1.0 - h)))
    return np.where((z >= 0) & (z < h), 1.0, np.where((z >= h) & (z <= 1.0), mid, 0.0))


def action_phi(z: Array, a: float = 5.0, b: float = 5.0) -> Array:
    """Uneven sigmoid of the action function, Olfati-Saber (2006) Eq. (15):

        φ(z) = ½ [(a + b) σ_1(z + c) + (a - b)],   σ_1(z) = z / sqrt(1 + z²),
        0 < a ≤ b,  c = |a - b| / sqrt(4ab),   so that φ(0) = 0."""
    c = abs(a - b) / math.sqrt(4.0 * a * b)
    return 0.5 * ((a + b) * sigma_1(np.asarray(z, dtype=float) + c) + (a - b))


def phi_alpha(z: Array, r_alpha: float, d_alpha: float, h: float = 0.2, a: float = 5.0,
              b: float = 5.0) -> Array:
    """Action function, Olfati-Saber (2006) Eq. (15), of a σ-distance ``z = ||q_j - q_i||_σ``:

        φ_α(z) = ρ_h(z / r_α) φ(z - d_α),

    attractive (> 0) for ``d_α < z < r_α``, repulsive (< 0) below ``d_α``, zero beyond ``r_α``."""
    z = np.asarray(z, dtype=float)
    return bump(z / r_alpha, h) * action_phi(z - d_alpha, a, b)


@lru_cache(maxsize=64)
def _psi_table(r_alpha: float, d_alpha: float, h: float, a: float, b: float, n: int = 4001
               ) -> tuple[Array, Array, Array]:
    """``(z, ψ_α(z), φ_α(z))`` on ``[0, r_α]``: ψ by cumulative Simpson (error ≪ 1e-9)."""
    z = np.linspace(0.0, r_alpha, n)
    mid = 0.5 * (z[1:] + z[:-1])
    f0 = phi_alpha(z, r_alpha, d_alpha, h, a, b)
    fm = phi_alpha(mid, r_alpha, d_alpha, h, a, b)
    seg = (z[1] - z[0]) * (f0[:-1] + 4.0 * fm + f0[1:]) / 6.0  # Simpson per cell
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    k = min(int(d_alpha / (z[1] - z[0])), n - 2)
    cum -= _hermite(d_alpha, z, cum, f0, k)
    for arr in (z, cum, f0):
        arr.setflags(write=False)
    return z, cum, f0


def _hermite(x: float | Array, z: Array, y: Array, dy: Array, k: Array | int) -> Array:
    """Cubic Hermite interpolation of ``(y, y')`` on the uniform grid ``z`` in cells ``k`` (a
    NumPy scalar for a scalar ``x`` and ``k``)."""
    dz = z[1] - z[0]
    t = (x - z[k]) / dz
    t2, t3 = t * t, t * t * t
    return ((2 * t3 - 3 * t2 + 1) * y[k] + (t3 - 2 * t2 + t) * dz * dy[k]
            + (-2 * t3 + 3 * t2) * y[k + 1] + (t3 - t2) * dz * dy[k + 1])


def psi_alpha(z: Array, r_alpha: float, d_alpha: float, h: float = 0.2, a: float = 5.0,
              b: float = 5.0) -> Array:
    """Pairwise attractive/repulsive potential, Olfati-Saber (2006) Eq. (16):

        ψ_α(z) = ∫_{d_α}^{z} φ_α(s) ds,

    non-negative with its minimum ``0`` at ``z = d_α`` and constant beyond ``r_α``.  Tabulated
    once per parameter set (Simpson) and interpolated by cubic Hermite with the exact slope
    ``φ_α``, so its derivative matches :func:`phi_alpha` to ~1e-7."""
    zt, pt, ft = _psi_table(float(r_alpha), float(d_alpha), float(h), float(a), float(b))
    x = np.clip(np.asarray(z, dtype=float), 0.0, zt[-1])
    k = np.minimum((x / (zt[1] - zt[0])).astype(int), zt.size - 2)
    return _hermite(x, zt, pt, ft, k)


def adjacency(p: Array, r: float, eps: float = 0.1, h: float = 0.2) -> Array:
    """Spatial adjacency, Olfati-Saber (2006) Eq. (11): ``a_ij(q) = ρ_h(||q_j - q_i||_σ / r_α)``
    for ``j ≠ i``, ``a_ii = 0`` -> ``(..., N, N)``."""
    z = sigma_norm(pair_differences(p), eps)
    aij = bump(z / sigma_scalar(r, eps), h)
    n = p.shape[-2]
    return aij * (1.0 - np.eye(n))


def alpha_control(p: Array, v: Array, *, d: float = 7.0, r: float = 8.4, eps: float = 0.1,
                  h: float = 0.2, a: float = 5.0, b: float = 5.0, c1: float = 1.0,
                  c2: float = 2.0, view: View | None = None) -> Array:
    """Flocking protocol of α-agents, Olfati-Saber (2006) Algorithm 1, Eq. (23), with weights:

        u_i^α = c_1 Σ_{j∈N_i} φ_α(||q_j - q_i||_σ) n_ij + c_2 Σ_{j∈N_i} a_ij(q) (p_j - p_i),
        n_ij = σ_ε(q_j - q_i),   N_i = {j ≠ i : ||q_j - q_i|| < r},

    positions ``q = p`` and velocities ``p = v`` of shape ``(..., N, dim)``; with a sensing
    ``view`` the differences are the received ones and ``N_i`` holds only seen UAVs."""
    z = pair_differences(p) if view is None else view.rel
    zs = sigma_norm(z, eps)
    n = p.shape[-2]
    nb = (np.sum(z * z, axis=-1) < r * r) & (~np.eye(n, dtype=bool) if view is None
                                             else view.seen)
    r_a, d_a = float(sigma_scalar(r, eps)), float(sigma_scalar(d, eps))
    w_grad = np.where(nb, phi_alpha(zs, r_a, d_a, h, a, b), 0.0)
    grad = np.einsum("...ij,...ijk->...ik", w_grad, sigma_grad(z, eps))
    aij = np.where(nb, bump(zs / r_a, h), 0.0)
    if view is None:
        cons = np.einsum("...ij,...jk->...ik", aij, v) - aij.sum(axis=-1)[..., None] * v
    else:
        cons = np.einsum("...ij,...ijk->...ik", aij, view.rel_v)
    return c1 * grad + c2 * cons


def gamma_control(p: Array, v: Array, q_r: Array, p_r: Array, *, c1: float, c2: float,
                  saturated: bool = False) -> Array:
    """Navigational feedback of the γ-agent, Olfati-Saber (2006) Algorithm 2, Eq. (24):

        u_i^γ = -c_1 (q_i - q_r) - c_2 (p_i - p_r),   c_1, c_2 > 0,

    with ``(q_r, p_r)`` the γ-agent's position and velocity; ``saturated`` uses the bounded
    ``-c_1 σ_1(q_i - q_r)`` of later papers (theory.md §10)."""
    e = p - q_r
    pos = sigma_1_vec(e) if saturated else e
    return -c1 * pos - c2 * (v - p_r)


def proximity_edges(p: Array, r: float) -> Array:
    """Boolean adjacency of the ``r``-disk proximity graph, ``||q_j - q_i|| < r``, ``j ≠ i``."""
    z = pair_differences(p)
    n = p.shape[-2]
    return (np.sum(z * z, axis=-1) < r * r) & ~np.eye(n, dtype=bool)


def flocking_potential(p: Array, *, d: float = 7.0, r: float = 8.4, eps: float = 0.1,
                       h: float = 0.2, a: float = 5.0, b: float = 5.0) -> Array:
    """Collective potential, Olfati-Saber (2006) Eq. (17):
    ``V(q) = ½ Σ_i Σ_{j≠i} ψ_α(||q_j - q_i||_σ)`` -> ``(...)``."""
    zs = sigma_norm(pair_differences(p), eps)
    psi = psi_alpha(zs, float(sigma_scalar(r, eps)), float(sigma_scalar(d, eps)), h, a, b)
    n = p.shape[-2]
    return 0.5 * np.where(np.eye(n, dtype=bool), 0.0, psi).sum(axis=(-1, -2))


@dataclass(frozen=True)
class OlfatiSaberController(ControllerBase):
    """Olfati-Saber (2006) flocking on double integrators, ``a_cmd = u^α (+ u^γ)``.

    ``gamma=False`` is Algorithm 1; ``gamma=True`` is Algorithm 2 with a static γ-agent at
    ``p_O`` (``q_r = p_O``, ``p_r = 0``).  ``a_max`` (optional) saturates ``||a_cmd||``."""

    p_o: Array
    d: float = 7.0
    r: float = 8.4
    eps: float = 0.1
    h: float = 0.2
    a: float = 5.0
    b: float = 5.0
    c1_alpha: float = 1.0
    c2_alpha: float = 2.0
    gamma: bool = True
    c1_gamma: float = 0.1
    c2_gamma: float = 2.0 * math.sqrt(0.1)
    gamma_saturated: bool = False
    a_max: float = math.inf
    view: View | None = None  # what each UAV sees of the others (None: everything, exactly)

    def with_view(self, view: View) -> OlfatiSaberController:
        return replace(self, view=view)

    def init(self, p0: Array, v0: Array) -> dict[str, Array]:
        return {}

    def step(self, state: dict, t: float, p: Array, v: Array
             ) -> tuple[Array, dict, dict[str, Any]]:
        u_a = alpha_control(p, v, d=self.d, r=self.r, eps=self.eps, h=self.h, a=self.a,
                            b=self.b, c1=self.c1_alpha, c2=self.c2_alpha, view=self.view)
        if self.gamma:
            u_g = gamma_control(p, v, self.p_o, np.zeros_like(self.p_o), c1=self.c1_gamma,
                                c2=self.c2_gamma, saturated=self.gamma_saturated)
        else:
            u_g = np.zeros_like(u_a)
        a_cmd = u_a + u_g
        if np.isfinite(self.a_max):
            a_cmd = saturate_norm(a_cmd, self.a_max)
        return a_cmd, state, {"a_cmd": a_cmd, "u_alpha": u_a, "u_gamma": u_g}
