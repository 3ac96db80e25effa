"""Batches of small 2-D swarms with the batch members in SIMD lanes (issue 17): the clustering
stage's control sample (pairs, form-P velocity law, angle law) and the unicycle's RK4 substeps.

Layout
    :data:`LANES` batch members form a block; a block's coordinates are copied into ``(N,
    LANES)`` buffers, so for every UAV pair ``(i, j)`` the innermost loop runs over the block's
    members: unit stride, a fixed trip count and no data-dependent branch -- the compiler turns
    it into vector code with every lane busy, whatever N (the per-member kernel of
    :mod:`.vector` vectorises over a UAV's partners instead, which for 20 UAVs leaves most
    lanes padding and ends every UAV with a horizontal sum).  Each pair is visited once
    (Newton's third law).  The controller and the RK4 substeps run over the same lanes with the
    branch-free ``sin``/``cos``/``atan2``/``wrap`` of :mod:`.trig` (the C library's would keep
    those loops scalar).  Blocks are independent, so results do not depend on the thread count,
    and a member's result does not depend on the members it shares a block with.

Equality with the reference path
    The pair predicate and each pair's distance and weight are computed exactly as in the other
    kernels (no fused multiply-add, no reassociation); the net repulsion differs from the NumPy
    all-pairs sum only in summation order; ``sin``/``cos`` are within 1 ulp and ``atan2``
    within 2 ulp of the C library, ``wrap`` bit-identical for ``|q| ≤ 1``
    (``tests/test_lanes.py``).  Headings beyond :data:`uavswarm.kernels.trig.TRIG_LIMIT` (and
    non-finite ones) are recomputed with the C library in a scalar pass.

Precision
    With a float32 ``d0`` (``precision = "float32"``) the pair pass runs in float32 on
    coordinates taken relative to each member's bounding-box corner (twice the lanes per
    instruction); the controller, the state and the outputs stay float64.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from uavswarm.kernels.common import _pair_law
from uavswarm.kernels.trig import (
    SMALL_LIMIT,
    TRIG_LIMIT,
    TRIG_OPTS,
    atan2,
    sin_cos,
    sin_cos_small,
    wrap_angle,
)
from uavswarm.kernels.vector import _eta_select

LANES = 32
"""Batch members per block: enough for the compiler to vectorise the lane loops (at 8 it
unrolls them into scalar code instead); measured in ``benchmarks/inspect_simd.py``."""


@njit(inline="always", **TRIG_OPTS)
def _law_p(fx, fy, th, sn, cs, thr, thr_prev, valid, k, k_omega, v_lo, v_max, omega_max,
           deadband, tc):
    """Form-P velocity law and angle law of one UAV from its net force ``(fx, fy)``, heading
    ``th`` (``sn, cs`` its sine and cosine) and bearing ``thr = atan2(fy, fx)``: ``(v, ω, α_r,
    active)``; the equations of :func:`uavswarm.kernels.stage.cluster_step_p`."""
    act = math.sqrt(fx * fx + fy * fy) >= deadband
    al = wrap_angle(thr - th)
    v = k * (fx * cs + fy * sn)
    thd = wrap_angle(thr - thr_prev) / tc if valid else 0.0
    w = k_omega * al + thd if act else 0.0
    return min(max(v, v_lo), v_max), min(max(w, -omega_max), omega_max), al, act


@njit(parallel=True, **TRIG_OPTS)
def cluster_sample_lanes(p, theta, theta_r_prev, valid_prev, e, a, b, d0, proto, p_o, k_a, k,
                         k_omega, v_max, omega_max, v_nonneg, deadband, tc, f_rep_out,
                         force_out, vw_out, theta_r_out, alpha_out, active_out, dmin2_out):
    """One clustering-stage control sample of a batch of small 2-D swarms (form P, ``θ̇_r`` from
    the previous sample), members in lanes (module docstring): the repulsion ``F_rep,i = Σ_j
    η(d_ij) f(d_ij) (p_i - p_j)`` over all pairs with the schedule as tuples ``e, a, b`` of
    ``d0``'s dtype (``proto``: an empty array of that dtype; ``b = None`` for a piecewise-constant
    table), the net force ``F = k_a (p_O - p) + F_rep``, ``v = k F·h``, ``θ_r =
    atan2(F_y, F_x)``, ``α_r = wrap(θ_r - θ)``, ``ω = k_ω α_r + θ̇_r`` outside the dead-band,
    the input limits, and the exact minimum squared distance of each member.

    ``p (B, N, 2)`` and ``theta (B, N)`` may be strided views; ``f_rep_out, force_out, vw_out
    (B, N, 2)``, ``theta_r_out, alpha_out, active_out (B, N)``, ``dmin2_out (B,)`` float64.  A
    member holding a non-finite position gets NaN repulsion and minimum, as on every backend."""
    b_n, n, _ = p.shape
    n_blk = (b_n + LANES - 1) // LANES
    zero = d0 - d0
    one = d0 / d0  # of d0's dtype
    inv_d0 = one / d0
    relative = proto.itemsize == 4  # float32: coordinates relative to the member's corner
    v_lo = 0.0 if v_nonneg else -v_max
    pox = p_o[0]
    poy = p_o[1]
    for blk in prange(n_blk):
        m0 = blk * LANES
        m1 = min(m0 + LANES, b_n)
        bx = np.empty((n, LANES), dtype=proto.dtype)  # pair-pass coordinates
        by = np.empty_like(bx)
        bfx = np.zeros_like(bx)
        bfy = np.zeros_like(bx)
        bmn = np.full(LANES, np.inf, dtype=bx.dtype)
        px = np.empty((n, LANES))  # float64 state of the block, then the outputs
        py = np.empty_like(px)
        th = np.empty_like(px)
        thp = np.empty_like(px)
        val = np.empty_like(px)
        lox = np.zeros(LANES)
        loy = np.zeros(LANES)
        bad = np.zeros(LANES)
        for ln in range(LANES):
            m = min(m0 + ln, b_n - 1)  # lanes past the batch repeat its last member
            s = 0.0
            for i in range(n):
                x = p[m, i, 0]
                y = p[m, i, 1]
                s += x * 0.0 + y * 0.0  # NaN when the member holds a non-finite coordinate
                px[i, ln] = x
                py[i, ln] = y
                th[i, ln] = theta[m, i]
                thp[i, ln] = theta_r_prev[m, i]
                val[i, ln] = 1.0 if valid_prev[m, i] else 0.0
            bad[ln] = s
            if relative:
                lx = np.inf
                ly = np.inf
                for i in range(n):
                    lx = min(lx, px[i, ln])
                    ly = min(ly, py[i, ln])
                lox[ln] = lx if np.isfinite(lx) else 0.0
                loy[ln] = ly if np.isfinite(ly) else 0.0
        for i in range(n):
            for ln in range(LANES):
                bx[i, ln] = px[i, ln] - lox[ln]
                by[i, ln] = py[i, ln] - loy[ln]
        for i in range(n):
            xi = bx[i]
            yi = by[i]
            fxi = bfx[i]
            fyi = bfy[i]
            for j in range(i + 1, n):
                xj = bx[j]
                yj = by[j]
                fxj = bfx[j]
                fyj = bfy[j]
                for ln in range(LANES):
                    dx = xi[ln] - xj[ln]
                    dy = yi[ln] - yj[ln]
                    d2 = dx * dx + dy * dy
                    d = np.sqrt(d2)  # keeps float32
                    w = _pair_law(_eta_select(d, e, a, b), one / d, inv_d0)
                    w = w if d <= d0 else zero
                    fx = w * dx
                    fy = w * dy
                    fxi[ln] += fx
                    fyi[ln] += fy
                    fxj[ln] -= fx
                    fyj[ln] -= fy
                    bmn[ln] = d2 if d2 < bmn[ln] else bmn[ln]
        rx = np.empty((n, LANES))  # outputs: repulsion, force, (v, ω), θ_r, α_r, active
        ry = np.empty_like(rx)
        ov = np.empty_like(rx)
        ow = np.empty_like(rx)
        oal = np.empty_like(rx)
        oact = np.empty_like(rx)
        for i in range(n):
            for ln in range(LANES):
                nan = bad[ln] * 0.0  # 0, or NaN for a member with a non-finite coordinate
                frx = np.float64(bfx[i, ln]) + nan
                fry = np.float64(bfy[i, ln]) + nan
                fx = k_a * (pox - px[i, ln]) + frx
                fy = k_a * (poy - py[i, ln]) + fry
                t = th[i, ln]
                sn, cs = sin_cos(t)
                thr = atan2(fy, fx)
                v, w, al, act = _law_p(fx, fy, t, sn, cs, thr, thp[i, ln], val[i, ln] > 0.0,
                                       k, k_omega, v_lo, v_max, omega_max, deadband, tc)
                rx[i, ln] = frx
                ry[i, ln] = fry
                px[i, ln] = fx  # the state buffers now hold outputs
                py[i, ln] = fy
                thp[i, ln] = thr
                ov[i, ln] = v
                ow[i, ln] = w
                oal[i, ln] = al
                oact[i, ln] = 1.0 if act else 0.0
        for i in range(n):  # scalar fix-up: headings beyond the polynomial's range
            for ln in range(m1 - m0):
                t = th[i, ln]
                if abs(t) <= TRIG_LIMIT:
                    continue
                v, w, al, act = _law_p(px[i, ln], py[i, ln], t, math.sin(t), math.cos(t),
                                       thp[i, ln], theta_r_prev[m0 + ln, i],
                                       valid_prev[m0 + ln, i], k, k_omega, v_lo, v_max,
                                       omega_max, deadband, tc)
                ov[i, ln] = v
                ow[i, ln] = w
                oal[i, ln] = al
                oact[i, ln] = 1.0 if act else 0.0
        for ln in range(m1 - m0):
            m = m0 + ln
            for i in range(n):
                f_rep_out[m, i, 0] = rx[i, ln]
                f_rep_out[m, i, 1] = ry[i, ln]
                force_out[m, i, 0] = px[i, ln]
                force_out[m, i, 1] = py[i, ln]
                vw_out[m, i, 0] = ov[i, ln]
                vw_out[m, i, 1] = ow[i, ln]
                theta_r_out[m, i] = thp[i, ln]
                alpha_out[m, i] = oal[i, ln]
                active_out[m, i] = oact[i, ln] > 0.0
            dmin2_out[m] = np.float64(bmn[ln]) + bad[ln] * 0.0


@njit(inline="always", **TRIG_OPTS)
def _rk4_unicycle(px, py, th, v, w, dx, dy, h, n_sub, s1, c1, sh, ch):
    """``n_sub`` RK4 steps of the unicycle from ``(px, py, th)`` with ``(v, ω)`` and the drift
    ``(dx, dy)`` held, given ``sin``/``cos`` of ``θ`` and of ``hω/2``: the stage headings by
    rotation, as :func:`uavswarm.kernels.stage._unicycle_rk4_one`."""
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
                bx[u], by[u], bt[u] = _rk4_unicycle(bx[u], by[u], bt[u], bv[u], bw[u], bdx[u],
                                                    bdy[u], h, 4, s1, c1, sh, ch)
        else:
            rot = np.empty((6, CHUNK))  # sin, cos of θ; of hω/2; of hω (double angle)
            for u in range(nu):
                rot[0, u], rot[1, u] = sin_cos(bt[u])
                sh, ch = sin_cos_small(0.5 * h * bw[u])
                rot[2, u] = sh
                rot[3, u] = ch
                rot[4, u] = 2.0 * sh * ch
                rot[5, u] = (ch - sh) * (ch + sh)
            for _ in range(n_sub):  # the substeps outside, so the loop over UAVs vectorises
                for u in range(nu):
                    s1 = rot[0, u]
                    c1 = rot[1, u]
                    sh = rot[2, u]
                    ch = rot[3, u]
                    sf = rot[4, u]
                    cf = rot[5, u]
                    c2 = c1 * ch - s1 * sh
                    s2 = s1 * ch + c1 * sh
                    c4 = c1 * cf - s1 * sf
                    s4 = s1 * cf + c1 * sf
                    v = bv[u]
                    w = bw[u]
                    bx[u] = bx[u] + (h / 6.0) * (v * (c1 + 4.0 * c2 + c4) + 6.0 * bdx[u])
                    by[u] = by[u] + (h / 6.0) * (v * (s1 + 4.0 * s2 + s4) + 6.0 * bdy[u])
                    bt[u] = bt[u] + (h / 6.0) * (w + 2.0 * w + 2.0 * w + w)
                    rot[0, u] = s4
                    rot[1, u] = c4
        for u in range(nu):
            of[u0 + u, 0] = bx[u]
            of[u0 + u, 1] = by[u]
            of[u0 + u, 2] = bt[u]
        for u in range(u0, u1):  # scalar fix-up beyond the polynomial's range
            th = xf[u, 2]
            a = 0.5 * h * uf[u, 1]
            if abs(th) <= TRIG_LIMIT and abs(a) <= SMALL_LIMIT:
                continue
            of[u, 0], of[u, 1], of[u, 2] = _rk4_unicycle(
                xf[u, 0], xf[u, 1], th, uf[u, 0], uf[u, 1], df[u, 0], df[u, 1], h, n_sub,
                math.sin(th), math.cos(th), math.sin(a), math.cos(a))


@njit(**TRIG_OPTS)
def same_contents(q, p):
    """``True`` where the ``(B, N, dim)`` arrays ``q`` and ``p`` (either may be a strided view)
    have the same shape and equal elements (NaN never equal, as ``np.array_equal``); stops
    after the first member that differs and allocates nothing."""
    if q.shape != p.shape:
        return False
    b_n, n, dim = p.shape
    for m in range(b_n):
        eq = True
        for i in range(n):
            for k in range(dim):
                eq &= q[m, i, k] == p[m, i, k]
        if not eq:
            return False
    return True
