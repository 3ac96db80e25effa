"""Fused stage kernels: the clustering-stage controller step (form P) and the compiled RK4
substeps of the unicycle, double-integrator and hybrid mission plants."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from uavswarm.kernels.common import OPTS

Array = np.ndarray

# ============================================================================== fused stage kernels
@njit(inline="always", **OPTS)
def _wrap(a):
    """Wrap an angle to ``(-π, π]`` (as ``uavswarm.control.cruise.wrap``)."""
    return math.pi - (math.pi - a) % (2.0 * math.pi)


@njit(parallel=True, **OPTS)
def cluster_step_p(f_rep, p, p_o, k_a, theta, theta_r_prev, valid_prev, k, k_omega, v_max,
                   omega_max, v_nonneg, deadband, tc, force_out, vw_out, theta_r_out, alpha_out,
                   active_out):
    """Clustering-stage controller, form P with ``θ̇_r`` from the previous sample, fused
    (theory.md §6; same math as ``ClusterController.step``): the net force
    ``F = k_a (p_O - p) + F_rep`` (Eq. 3 plus the repulsion ``f_rep``), ``v = k F·h``,
    ``θ_r = atan2(F_y, F_x)``, ``α_r = wrap(θ_r - θ)``, ``ω = k_ω α_r + θ̇_r`` outside the
    dead-band ``||F|| < F_db`` (``ω = 0`` inside), then the input limits.

    ``f_rep, p, force_out (B, N, 2)``, ``vw_out (B, N, 2)`` receives ``(v, ω)``; the other
    arrays are ``(B, N)``.  Inputs may be strided views (e.g. ``x[..., :2]``, ``x[..., 2]``)."""
    b_n, n = theta.shape
    lo = 0.0 if v_nonneg else -v_max
    pox = p_o[0]
    poy = p_o[1]
    for b in prange(b_n):
        for i in range(n):
            fx = k_a * (pox - p[b, i, 0]) + f_rep[b, i, 0]
            fy = k_a * (poy - p[b, i, 1]) + f_rep[b, i, 1]
            th = theta[b, i]
            fn = math.sqrt(fx * fx + fy * fy)
            act = fn >= deadband
            thr = math.atan2(fy, fx)
            al = _wrap(thr - th)
            v = k * (fx * math.cos(th) + fy * math.sin(th))
            thd = _wrap(thr - theta_r_prev[b, i]) / tc if valid_prev[b, i] else 0.0
            w = k_omega * al + thd if act else 0.0
            force_out[b, i, 0] = fx
            force_out[b, i, 1] = fy
            vw_out[b, i, 0] = min(max(v, lo), v_max)
            vw_out[b, i, 1] = min(max(w, -omega_max), omega_max)
            theta_r_out[b, i] = thr
            alpha_out[b, i] = al
            active_out[b, i] = act


@njit(inline="always", **OPTS)
def rk4_unicycle(px, py, th, v, w, dx, dy, h, n_sub, s1, c1, sh, ch):
    """``n_sub`` RK4 steps of the unicycle from ``(px, py, th)`` with ``(v, ω)`` and the drift
    ``(dx, dy)`` held, given ``sin``/``cos`` of ``θ`` and of ``hω/2``: the stage headings by
    rotation (shared by :func:`_unicycle_rk4_one` and the lane kernels)."""
    cf = (ch - sh) * (ch + sh)
    sf = 2.0 * sh * ch
    for _ in range(n_sub):
        c2 = c1 * ch - s1 * sh
        s2 = s1 * ch + c1 * sh
        c4 = c1 * cf - s1 * sf
        s4 = s1 * cf + c1 * sf
        px = px + (h / 6.0) * (v * (c1 + 4.0 * c2 + c4) + 6.0 * dx)
        py = py + (h / 6.0) * (v * (s1 + 4.0 * s2 + s4) + 6.0 * dy)
        th = th + (h / 6.0) * (w + 2.0 * w + 2.0 * w + w)
        c1 = c4
        s1 = s4
    return px, py, th


@njit(**OPTS)
def _unicycle_rk4_one(px, py, th, v, w, dx, dy, h, n_sub):  # pragma: no cover - compiled
    """One UAV of :func:`unicycle_rk4`: ``n_sub`` RK4 steps, the stage headings by rotation."""
    a = 0.5 * h * w
    return rk4_unicycle(px, py, th, v, w, dx, dy, h, n_sub, math.sin(th), math.cos(th),
                        math.sin(a), math.cos(a))


@njit(parallel=True, **OPTS)
def unicycle_rk4(x, vw, dist, h, n_sub, out):
    """``n_sub`` classical RK4 steps of the unicycle ``ẋ = v cos θ + d_x``, ``ẏ = v sin θ + d_y``,
    ``θ̇ = ω`` with ``(v, ω)`` and the drift ``d`` held; ``x (B, N, 3)``, ``vw, dist (B, N, 2)``.
    The same stages as :func:`uavswarm.models.rk4_step` on :func:`unicycle_rhs`, per UAV.

    Since ``ω`` is held, the stage headings are ``θ``, ``θ + hω/2`` (twice) and ``θ + hω``: their
    cosines and sines come from those of ``θ`` by rotation (angle addition), with one
    ``sin``/``cos`` of ``θ`` and one of ``hω/2`` per control period (``hω`` by the double-angle
    formulas); equal to the NumPy stages to rounding (tested to 1e-12)."""
    b_n, n, _ = x.shape
    for b in prange(b_n):
        for i in range(n):
            out[b, i, 0], out[b, i, 1], out[b, i, 2] = _unicycle_rk4_one(
                x[b, i, 0], x[b, i, 1], x[b, i, 2], vw[b, i, 0], vw[b, i, 1], dist[b, i, 0],
                dist[b, i, 1], h, n_sub)


@njit(**OPTS)
def _di_rk4(x, acc, b, i, dim, h, n_sub, out):  # pragma: no cover - compiled
    """``n_sub`` RK4 steps of ``ṗ = v``, ``v̇ = acc`` for UAV ``(b, i)``: the stages of
    :func:`uavswarm.models.rk4_step` (``k1 = (v, acc)``, ``k2 = k3 = (v + h acc/2, acc)``,
    ``k4 = (v + h acc, acc)``), exact for this polynomial motion."""
    for a in range(dim):
        p = x[b, i, a]
        v = x[b, i, dim + a]
        ac = acc[b, i, a]
        for _ in range(n_sub):
            vh = v + (0.5 * h) * ac
            p = p + (h / 6.0) * (v + 2.0 * vh + 2.0 * vh + (v + h * ac))
            v = v + (h / 6.0) * (ac + 2.0 * ac + 2.0 * ac + ac)
        out[b, i, a] = p
        out[b, i, dim + a] = v


@njit(parallel=True, **OPTS)
def double_integrator_rk4(x, acc, h, n_sub, out):
    """``n_sub`` classical RK4 steps of the double integrator ``ṗ = v``, ``v̇ = a + d`` with the
    total acceleration ``acc = a + d (B, N, dim)`` held; ``x (B, N, 2 dim)``.  The stages of
    :func:`uavswarm.models.rk4_step` on :func:`double_integrator_rhs`, per UAV (to rounding)."""
    b_n, n, dim = acc.shape
    for b in prange(b_n):
        for i in range(n):
            _di_rk4(x, acc, b, i, dim, h, n_sub, out)


@njit(parallel=True, **OPTS)
def mission_rk4(x, acc, vw, drift, cruise, h, n_sub, out):
    """``n_sub`` RK4 steps of the hybrid mission plant ``[x, y, v_x, v_y, θ]``, ``x (B, N, 5)``:
    members with ``cruise[b]`` move as the double integrator under ``acc (B, N, 2)`` (``θ``
    held), the others as the unicycle under ``vw (B, N, 2)`` and ``drift (B, N, 2)`` (velocity
    states held): :class:`uavswarm.plants.MissionPlant`'s ``rhs`` in RK4, to rounding."""
    b_n, n, _ = x.shape
    for b in prange(b_n):
        for i in range(n):
            if cruise[b]:
                _di_rk4(x, acc, b, i, 2, h, n_sub, out)
                out[b, i, 4] = x[b, i, 4]
                continue
            out[b, i, 0], out[b, i, 1], out[b, i, 4] = _unicycle_rk4_one(
                x[b, i, 0], x[b, i, 1], x[b, i, 4], vw[b, i, 0], vw[b, i, 1], drift[b, i, 0],
                drift[b, i, 1], h, n_sub)
            out[b, i, 2] = x[b, i, 2]
            out[b, i, 3] = x[b, i, 3]


# reassoc/contract let the inner reduction vectorise; no 'nnan', so NaN still propagates
