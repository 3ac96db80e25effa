"""The unicycle plant's kernels for many UAVs at once (issue 17): RK4 substeps and the recorded
velocity, the loops over UAVs vectorised by the branch-free ``sin``/``cos`` of :mod:`.trig`
(headings beyond :data:`uavswarm.kernels.trig.TRIG_LIMIT`, and turn steps beyond ``π/4``, go to
the C library in a scalar fix-up pass)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from uavswarm.kernels.stage import rk4_unicycle
from uavswarm.kernels.trig import SMALL_LIMIT, TRIG_LIMIT, TRIG_OPTS, sin_cos, sin_cos_small

CHUNK = 256
"""UAVs per parallel chunk of :func:`unicycle_rk4_lanes`."""


@njit(parallel=True, **TRIG_OPTS)
def unicycle_rk4_lanes(x, vw, dist, h, n_sub, out):
    """:func:`uavswarm.kernels.stage.unicycle_rk4` (``n_sub`` RK4 steps of ``ẋ = v cos θ +
    d_x``, ``ẏ = v sin θ + d_y``, ``θ̇ = ω``, command and drift held) with the branch-free
    ``sin``/``cos`` of :mod:`.trig`, so the loop over UAVs vectorises; ``x, out (B, N, 3)``,
    ``vw, dist (B, N, 2)``, C-contiguous."""
    b_n, n, _ = x.shape
    xf = x.reshape((b_n * n, 3))
    uf = vw.reshape((b_n * n, 2))
    df = dist.reshape((b_n * n, 2))
    of = out.reshape((b_n * n, 3))
    total = b_n * n
    for c in prange((total + CHUNK - 1) // CHUNK):
        u0 = c * CHUNK
        u1 = min(u0 + CHUNK, total)
        nu = u1 - u0
        buf = np.empty((7, CHUNK))  # x, y, θ, v, ω, d_x, d_y of the chunk, unit stride
        for u in range(nu):
            buf[0, u] = xf[u0 + u, 0]
            buf[1, u] = xf[u0 + u, 1]
            buf[2, u] = xf[u0 + u, 2]
            buf[3, u] = uf[u0 + u, 0]
            buf[4, u] = uf[u0 + u, 1]
            buf[5, u] = df[u0 + u, 0]
            buf[6, u] = df[u0 + u, 1]
        bx = buf[0]
        by = buf[1]
        bt = buf[2]
        bv = buf[3]
        bw = buf[4]
        bdx = buf[5]
        bdy = buf[6]
        if n_sub == 4:  # the default: a constant trip count, unrolled, state in registers
            for u in range(nu):
                s1, c1 = sin_cos(bt[u])
                sh, ch = sin_cos_small(0.5 * h * bw[u])
                bx[u], by[u], bt[u] = rk4_unicycle(bx[u], by[u], bt[u], bv[u], bw[u], bdx[u],
                                                   bdy[u], h, 4, s1, c1, sh, ch)
        else:  # other n_sub: the substeps looped, so this loop stays scalar (still exact)
            for u in range(nu):
                s1, c1 = sin_cos(bt[u])
                sh, ch = sin_cos_small(0.5 * h * bw[u])
                bx[u], by[u], bt[u] = rk4_unicycle(bx[u], by[u], bt[u], bv[u], bw[u], bdx[u],
                                                   bdy[u], h, n_sub, s1, c1, sh, ch)
        for u in range(nu):
            of[u0 + u, 0] = bx[u]
            of[u0 + u, 1] = by[u]
            of[u0 + u, 2] = bt[u]
        for u in range(u0, u1):  # scalar fix-up beyond the polynomial's range
            th = xf[u, 2]
            a = 0.5 * h * uf[u, 1]
            if abs(th) <= TRIG_LIMIT and abs(a) <= SMALL_LIMIT:
                continue
            of[u, 0], of[u, 1], of[u, 2] = rk4_unicycle(
                xf[u, 0], xf[u, 1], th, uf[u, 0], uf[u, 1], df[u, 0], df[u, 1], h, n_sub,
                math.sin(th), math.cos(th), math.sin(a), math.cos(a))


@njit(**TRIG_OPTS)
def unicycle_velocity_lanes(theta, speed, out):
    """``out[u] = speed[u] (cos θ_u, sin θ_u)`` for flat ``theta, speed (M,)`` (any strides)
    and ``out (M, 2)``, the loop vectorised by the branch-free ``sin``/``cos`` (the C library
    beyond :data:`uavswarm.kernels.trig.TRIG_LIMIT`)."""
    m_n = theta.shape[0]
    for c0 in range(0, m_n, CHUNK):
        c1 = min(c0 + CHUNK, m_n)
        buf = np.empty((3, CHUNK))
        for u in range(c1 - c0):
            buf[0, u] = theta[c0 + u]
            buf[1, u] = speed[c0 + u]
        for u in range(c1 - c0):
            sn, cs = sin_cos(buf[0, u])
            buf[2, u] = buf[1, u] * sn
            buf[0, u] = buf[1, u] * cs
        for u in range(c1 - c0):
            th = theta[c0 + u]
            if abs(th) <= TRIG_LIMIT:
                out[c0 + u, 0] = buf[0, u]
                out[c0 + u, 1] = buf[2, u]
            else:
                out[c0 + u, 0] = speed[c0 + u] * math.cos(th)
                out[c0 + u, 1] = speed[c0 + u] * math.sin(th)
