"""Classical controllers to compare against (SPEC §9, MATH.md §6), for double integrators.

Each baseline is registered in :data:`baselines` as a :class:`Baseline`: a pydantic model of its
parameters and a factory ``make(params, field, p_o, k_a) -> controller``.  A controller has the
interface of :class:`uavswarm.control.apf.ApfController`: ``init(p0, v0) -> state`` and
``step(state, t, p, v) -> (a_cmd, state, signals)`` with ``signals["a_cmd"]``.  A scenario picks
one with ``stage = "baseline"`` and ``[baseline] name = "...", params = {...}``.

Registered here:

* ``apf`` -- plain APF, Eq. (6), with the scenario's coefficient schedule (``field.schedule =
  "fixed"`` gives the classical one);
* ``olfati_saber_1`` / ``olfati_saber_2`` -- Olfati-Saber (2006), *IEEE TAC* 51(3):401-420,
  Algorithm 1 (gradient + velocity consensus) and Algorithm 2 (+ γ-agent navigation to ``p_O``);
* ``boids`` -- Reynolds (1987) separation / alignment / cohesion with a goal term (MATH.md §6.2).

The boundary-layer (``sat``) and super-twisting SMC baselines are reaching laws of the cruise SMC
(:mod:`uavswarm.reaching`; scenario ``cruise.law = "sat"`` or ``"super_twisting"``).

Every equation is a pure, batched function of ``(..., N, dim)`` arrays over all pairs (O(N²),
fine for N up to a few hundred); the controllers are frozen dataclasses that compose them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from uavswarm.control.apf import ApfController
from uavswarm.metrics import deviation_energy as deviation_energy  # Olfati-Saber Eq. (7)
from uavswarm.models import saturate_norm
from uavswarm.pairs import PairField
from uavswarm.registry import Registry

Array = np.ndarray


class BaselineParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class Baseline:
    params: type[BaselineParams]
    make: Callable[[Any, PairField, np.ndarray, float], Any]
    description: str = ""


baselines: Registry[Baseline] = Registry("baseline controller")


# ============================================================================ plain APF
class ApfParams(BaselineParams):
    """Plain APF, Eq. (6) (``a = F_att + Σ F_rep - c ṗ``), with the scenario's ``k_a``, ``η_0``,
    ``d_0`` and schedule (``field.schedule = "fixed"`` for the classical APF).

    The paper gives no damping.  ``c`` was tuned (same effort as every baseline) on
    ``paper-cluster`` with the fixed schedule, N = 20, 60 s, seeds 0-2 -- ``c ∈ {0.1, 0.2, 0.35,
    0.5, 0.75, 1, 1.5, 2}`` -- picking the largest final ``C̄`` with no collision and a settled
    swarm (final RMS speed < 0.1 m/s) that also passes N = 10 and N = 50: ``c = 0.2``
    (``C̄ = 0.148``; 0.141 at the ``[apf]`` stage's 0.5).
    """

    damping: float = Field(0.2, ge=0, description="viscous damping c [1/s]")
    a_max: float = Field(math.inf, gt=0, description="acceleration limit [m/s²]")


baselines.register("apf", Baseline(
    ApfParams,
    lambda prm, field, p_o, k_a: ApfController(field, p_o, k_a, prm.damping, prm.a_max),
    "plain APF, Eq. 6, with the scenario's coefficient schedule (fixed for the classical one)"))


# ============================================================================ Olfati-Saber 2006
def pair_differences(p: Array) -> Array:
    """``z[..., i, j, :] = q_j - q_i`` for positions ``(..., N, dim)`` -> ``(..., N, N, dim)``."""
    return p[..., None, :, :] - p[..., :, None, :]


def sigma_norm(z: Array, eps: float = 0.1) -> Array:
    """σ-norm, Olfati-Saber (2006) Eq. (8), along the last axis:

        ||z||_σ = (1/ε) [sqrt(1 + ε ||z||²) - 1],   ε > 0.

    Unlike ``||z||`` it is differentiable at ``z = 0``."""
    z = np.asarray(z, dtype=float)
    return (np.sqrt(1.0 + eps * np.sum(z * z, axis=-1)) - 1.0) / eps


def sigma_scalar(x: Array, eps: float = 0.1) -> Array:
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


def _hermite(x: Array, z: Array, y: Array, dy: Array, k: Array | int) -> Array:
    """Cubic Hermite interpolation of ``(y, y')`` on the uniform grid ``z`` in cells ``k``."""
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
                  c2: float = 2.0) -> Array:
    """Flocking protocol of α-agents, Olfati-Saber (2006) Algorithm 1, Eq. (23), with weights:

        u_i^α = c_1 Σ_{j∈N_i} φ_α(||q_j - q_i||_σ) n_ij + c_2 Σ_{j∈N_i} a_ij(q) (p_j - p_i),
        n_ij = σ_ε(q_j - q_i),   N_i = {j ≠ i : ||q_j - q_i|| < r},

    positions ``q = p`` and velocities ``p = v`` of shape ``(..., N, dim)``."""
    z = pair_differences(p)
    zs = sigma_norm(z, eps)
    n = p.shape[-2]
    nb = (np.sum(z * z, axis=-1) < r * r) & ~np.eye(n, dtype=bool)
    r_a, d_a = float(sigma_scalar(r, eps)), float(sigma_scalar(d, eps))
    w_grad = np.where(nb, phi_alpha(zs, r_a, d_a, h, a, b), 0.0)
    grad = np.einsum("...ij,...ijk->...ik", w_grad, sigma_grad(z, eps))
    aij = np.where(nb, bump(zs / r_a, h), 0.0)
    cons = np.einsum("...ij,...jk->...ik", aij, v) - aij.sum(axis=-1)[..., None] * v
    return c1 * grad + c2 * cons


def gamma_control(p: Array, v: Array, q_r: Array, p_r: Array, *, c1: float, c2: float,
                  saturated: bool = False) -> Array:
    """Navigational feedback of the γ-agent, Olfati-Saber (2006) Algorithm 2, Eq. (24):

        u_i^γ = -c_1 (q_i - q_r) - c_2 (p_i - p_r),   c_1, c_2 > 0,

    with ``(q_r, p_r)`` the γ-agent's position and velocity; ``saturated`` uses the bounded
    ``-c_1 σ_1(q_i - q_r)`` of later papers (MATH.md §6.1)."""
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
class OlfatiSaberController:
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

    def init(self, p0: Array, v0: Array) -> dict[str, Array]:
        return {}

    def step(self, state: dict, t: float, p: Array, v: Array
             ) -> tuple[Array, dict, dict[str, Any]]:
        u_a = alpha_control(p, v, d=self.d, r=self.r, eps=self.eps, h=self.h, a=self.a,
                            b=self.b, c1=self.c1_alpha, c2=self.c2_alpha)
        if self.gamma:
            u_g = gamma_control(p, v, self.p_o, np.zeros_like(self.p_o), c1=self.c1_gamma,
                                c2=self.c2_gamma, saturated=self.gamma_saturated)
        else:
            u_g = np.zeros_like(u_a)
        a_cmd = u_a + u_g
        if np.isfinite(self.a_max):
            a_cmd = saturate_norm(a_cmd, self.a_max)
        return a_cmd, state, {"a_cmd": a_cmd, "u_alpha": u_a, "u_gamma": u_g}


class OlfatiSaberParams(BaselineParams):
    """Olfati-Saber (2006) parameters.

    From the paper (Sec. VIII): ``d = 7``, ``r = 1.2 d`` (``r = None`` -> ``ratio·d``),
    ``ε = 0.1``, ``a = b = 5``, ``h = 0.2`` and ``c_2 = 2 sqrt(c_1)`` for each term
    (``None`` -> that rule).  The paper fixes no ``c_1^α``, ``c_1^γ`` values: they were tuned
    (same effort as every baseline) by a grid on ``paper-cluster`` with N = 20, 60 s, seeds 0-2
    -- ``c_1^α ∈ {0.5, 1, 2, 4}`` x ``c_1^γ ∈ {0.02, 0.05, 0.1, 0.2, 0.5}`` -- picking the largest
    final ``C̄`` with no collision and a settled swarm (final RMS speed < 0.1 m/s) that also
    passes N = 10 and N = 50.  With ``c_2 = 2 sqrt(c_1)`` only the ratio ``c_1^γ/c_1^α`` matters
    (``c_1^α`` rescales time); ratios ≥ 0.125 compress the lattice until UAVs pass through one
    another at N = 50 (the σ-norm repulsion vanishes at contact), so the pick is
    ``c_1^α = 1, c_1^γ = 0.1`` (``C̄ = 0.0646``, ``E = 0.03`` m² at N = 20).  Algorithm 1 fragments
    on that scenario for every ``c_1^α`` in ``{0.25, ..., 4}`` (the paper's "regular
    fragmentation"), so it keeps the same ``c_1^α``.  ``d`` is kept at the paper's value (it
    sets ``C̄`` by design).
    """

    d: float = Field(7.0, gt=0, description="lattice (desired neighbour) distance d [m]")
    r: float | None = Field(None, gt=0, description="interaction range r [m] (default ratio·d)")
    ratio: float = Field(1.2, gt=1, description="r/d when r is not given (paper: 1.2)")
    eps: float = Field(0.1, gt=0, lt=1, description="σ-norm parameter ε")
    h: float = Field(0.2, gt=0, lt=1, description="bump parameter h of φ_α")
    a: float = Field(5.0, gt=0, description="action-function parameter a (0 < a ≤ b)")
    b: float = Field(5.0, gt=0, description="action-function parameter b")
    c1_alpha: float = Field(1.0, gt=0, description="gradient-term gain c_1^α")
    c2_alpha: float | None = Field(None, ge=0, description="consensus gain c_2^α "
                                   "(default 2 sqrt(c_1^α))")
    c1_gamma: float = Field(0.1, gt=0, description="γ-agent position gain c_1^γ [1/s²] "
                            "(Algorithm 2)")
    c2_gamma: float | None = Field(None, ge=0, description="γ-agent velocity gain c_2^γ [1/s] "
                                   "(default 2 sqrt(c_1^γ))")
    gamma_saturated: bool = Field(False, description="use -c_1 σ_1(q - q_r) (later papers)")
    a_max: float = Field(math.inf, gt=0, description="acceleration limit [m/s²]")

    @model_validator(mode="after")
    def _ab(self) -> OlfatiSaberParams:
        if self.a > self.b:
            raise ValueError(f"action function needs 0 < a <= b, got a = {self.a}, b = {self.b}")
        return self


def make_olfati_saber(prm: OlfatiSaberParams, p_o: Array, gamma: bool) -> OlfatiSaberController:
    """Controller of Algorithm 1 (``gamma=False``) or 2 from validated parameters."""
    return OlfatiSaberController(
        p_o=np.asarray(p_o, dtype=float), d=prm.d,
        r=prm.r if prm.r is not None else prm.ratio * prm.d, eps=prm.eps, h=prm.h, a=prm.a,
        b=prm.b, c1_alpha=prm.c1_alpha,
        c2_alpha=prm.c2_alpha if prm.c2_alpha is not None else 2.0 * math.sqrt(prm.c1_alpha),
        gamma=gamma, c1_gamma=prm.c1_gamma,
        c2_gamma=prm.c2_gamma if prm.c2_gamma is not None else 2.0 * math.sqrt(prm.c1_gamma),
        gamma_saturated=prm.gamma_saturated, a_max=prm.a_max)


baselines.register("olfati_saber_1", Baseline(
    OlfatiSaberParams,
    lambda prm, field, p_o, k_a: make_olfati_saber(prm, p_o, gamma=False),
    "Olfati-Saber (2006) Algorithm 1: σ-norm gradient of φ_α plus velocity consensus"))
baselines.register("olfati_saber_2", Baseline(
    OlfatiSaberParams,
    lambda prm, field, p_o, k_a: make_olfati_saber(prm, p_o, gamma=True),
    "Olfati-Saber (2006) Algorithm 2: Algorithm 1 plus a static γ-agent at p_O"))


# ============================================================================ Reynolds boids
def boids_terms(p: Array, v: Array, p_o: Array, *, r_sep: float, r_nb: float
                ) -> dict[str, Array]:
    """The four steering terms of Reynolds boids with a goal (MATH.md §6.2), unweighted:

        separation  Σ_{j∈N_i^sep} (p_i - p_j) / ||p_i - p_j||²,   N_i^sep = {j ≠ i: d_ij < r_sep}
        alignment   (1/|N_i|) Σ_{j∈N_i} v_j - v_i,                 N_i = {j ≠ i: d_ij < r_nb}
        cohesion    (1/|N_i|) Σ_{j∈N_i} p_j - p_i
        goal        p_O - p_i

    (alignment and cohesion are zero when ``N_i`` is empty)."""
    z = pair_differences(p)  # p_j - p_i
    d2 = np.sum(z * z, axis=-1)
    n = p.shape[-2]
    off = ~np.eye(n, dtype=bool)
    sep_w = np.where((d2 < r_sep * r_sep) & off, 1.0 / np.maximum(d2, 1e-12), 0.0)
    separation = -np.einsum("...ij,...ijk->...ik", sep_w, z)
    nb = ((d2 < r_nb * r_nb) & off).astype(float)
    cnt = nb.sum(axis=-1)[..., None]
    has = cnt > 0
    safe = np.maximum(cnt, 1.0)
    alignment = np.where(has, np.einsum("...ij,...jk->...ik", nb, v) / safe - v, 0.0)
    cohesion = np.where(has, np.einsum("...ij,...jk->...ik", nb, p) / safe - p, 0.0)
    return {"separation": separation, "alignment": alignment, "cohesion": cohesion,
            "goal": p_o - p}


def clamp_speed(a: Array, v: Array, v_max: float, tau: float) -> Array:
    """Speed clamp for a double integrator (*ours*): the acceleration along ``v̂`` is limited to
    ``(v_max - ||v||)/τ``, so the speed rises to ``v_max`` at most exponentially (time constant
    ``τ``) and is pulled back down when above it; the turning part of ``a`` is untouched."""
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    vhat = v / np.maximum(speed, 1e-12)
    a_par = np.sum(a * vhat, axis=-1, keepdims=True)
    lim = (v_max - speed) / tau
    return a + (np.minimum(a_par, lim) - a_par) * vhat


@dataclass(frozen=True)
class BoidsController:
    """Reynolds (1987) boids with a goal term on double integrators:
    ``a = w_s sep + w_a ali + w_c coh + w_g goal - c_v v``, then the speed clamp
    (:func:`clamp_speed`) and ``||a|| ≤ a_max``."""

    p_o: Array
    r_sep: float = 3.0
    r_nb: float = 10.0
    w_sep: float = 0.5
    w_align: float = 1.0
    w_coh: float = 0.5
    w_goal: float = 0.05
    damping: float = 0.5
    v_max: float = 5.0
    tau_v: float = 0.25
    a_max: float = 5.0

    def init(self, p0: Array, v0: Array) -> dict[str, Array]:
        return {}

    def step(self, state: dict, t: float, p: Array, v: Array
             ) -> tuple[Array, dict, dict[str, Any]]:
        tm = boids_terms(p, v, self.p_o, r_sep=self.r_sep, r_nb=self.r_nb)
        a = (self.w_sep * tm["separation"] + self.w_align * tm["alignment"]
             + self.w_coh * tm["cohesion"] + self.w_goal * tm["goal"] - self.damping * v)
        a = clamp_speed(a, v, self.v_max, self.tau_v)
        if np.isfinite(self.a_max):
            a = saturate_norm(a, self.a_max)
        return a, state, {"a_cmd": a}


class BoidsParams(BaselineParams):
    """Reynolds boids with a goal term (MATH.md §6.2).  Reynolds (1987) gives rules, not numbers:
    every value is ours.  Fixed by reasoning: ``r_nb = 10`` m (within the APF's ``d_0 = 14.3``),
    ``r_sep = 3`` m, ``w_align = 1``, speed and acceleration clamps ``v_max = 5`` m/s (the
    clustering stage's) and ``a_max = 5`` m/s² (the cruise stage's), ``τ_v = 0.25`` s, and a
    velocity damping ``c_v = 0.5`` 1/s (as the plain APF's; without it the centroid under the
    goal term is an undamped oscillator, since the other terms are internal).  Tuned (same
    effort as every baseline) by a grid on ``paper-cluster`` with N = 20, 60 s, three seeds --
    ``w_sep ∈ {0.5, 1, 2, 4}`` x ``w_coh ∈ {0.1, 0.25, 0.5, 1}`` at ``w_goal = 0.05`` -- picking
    the largest final ``C̄`` with no collision and a settled swarm (final RMS speed < 0.1 m/s).
    """

    r_sep: float = Field(3.0, gt=0, description="separation radius [m]")
    r_nb: float = Field(10.0, gt=0, description="neighbourhood radius of alignment/cohesion [m]")
    w_sep: float = Field(0.5, ge=0, description="separation weight w_s [m²/s²]")
    w_align: float = Field(1.0, ge=0, description="alignment weight w_a [1/s]")
    w_coh: float = Field(0.5, ge=0, description="cohesion weight w_c [1/s²]")
    w_goal: float = Field(0.05, ge=0, description="goal weight w_g [1/s²]")
    damping: float = Field(0.5, ge=0, description="velocity damping c_v [1/s] (ours)")
    v_max: float = Field(5.0, gt=0, description="speed clamp [m/s]")
    tau_v: float = Field(0.25, gt=0, description="speed-clamp time constant τ_v [s]")
    a_max: float = Field(5.0, gt=0, description="acceleration clamp [m/s²]")


baselines.register("boids", Baseline(
    BoidsParams,
    lambda prm, field, p_o, k_a: BoidsController(p_o=np.asarray(p_o, dtype=float),
                                                 **prm.model_dump()),
    "Reynolds (1987) boids: separation, alignment, cohesion and a goal term at p_O"))
