"""Batches of small 2-D swarms with the batch members in SIMD lanes (issue 17): the clustering
stage's control sample (pairs, minimum distance, form-P velocity law, angle law); the
unicycle's RK4 for many UAVs is in :mod:`.unicycle`.

Layout
    :data:`LANES` batch members form a block; a block's coordinates are copied into ``(N,
    LANES)`` buffers, so for every UAV pair ``(i, j)`` the innermost loop runs over the block's
    members: unit stride, a fixed trip count and no data-dependent branch -- the compiler turns
    it into vector code with every lane busy, whatever N (the per-member kernel of
    :mod:`.vector` vectorises over a UAV's partners instead, which for 20 UAVs leaves most
    lanes padding and ends every UAV with a horizontal sum).  Each pair is visited once
    (Newton's third law).  The laws run over the same lanes with the branch-free
    ``sin``/``cos``/``atan2``/``wrap`` of :mod:`.trig` (the C library's would keep those loops
    scalar).  Blocks are independent, so results do not depend on the thread count,
    and a member's result does not depend on the members it shares a block with.

Equality with the reference path
    The pair predicate and each pair's distance and weight are computed exactly as in the other
    kernels (no fused multiply-add, no reassociation); the net repulsion differs from the NumPy
    all-pairs sum only in summation order; ``sin``/``cos`` are within 1 ulp and ``atan2``
    within 2 ulp of the C library, ``wrap`` bit-identical for ``|q| ≤ 1``
    (``tests/test_lanes.py``).  Headings beyond :data:`uavswarm.kernels.trig.TRIG_LIMIT` (and
    non-finite ones) are recomputed with the C library in a scalar pass.

Precision
    With a float32 ``d0`` (``precision = "float32"``) the control sample runs in float32: the
    pair pass on coordinates taken relative to each member's bounding-box corner, and the laws
    (heading wrapped to ``(-π, π]`` in float64 first, then the float32 ``sin``/``cos``/
    ``atan2``/``wrap`` of :mod:`.trig`) -- twice the lanes per instruction.  The state, its
    integration (the plant) and the outputs stay float64; the commands carry float32 rounding
    (``tests/test_lanes.py`` and ``docs/performance.md`` give the error).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from uavswarm.kernels.common import pair_law
from uavswarm.kernels.trig import (
    TRIG_LIMIT,
    TRIG_OPTS,
    atan2,
    atan2_f32,
    sin_cos,
    sin_cos_f32,
    wrap_angle,
    wrap_angle_f32,
)
from uavswarm.kernels.vector import eta_select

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


@njit(**TRIG_OPTS)
def laws_f64(n, bfx, bfy, bad, th, thp, val, pox, poy, k_a, k, k_omega, v_lo,
             v_max, omega_max, deadband, tc, rx, ry, px, py, ov, ow, oal, oact):
    """The form-P laws of a block in float64 (the reference arithmetic; :func:`_law_p` with the
    branch-free ``sin``/``cos``/``atan2`` of :mod:`.trig`); the results go to the block's
    output buffers (``px, py`` the force, ``thp`` the bearing ``θ_r``)."""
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
            v, w, al, act = _law_p(fx, fy, t, sn, cs, thr, thp[i, ln], val[i, ln] > 0.0, k,
                                   k_omega, v_lo, v_max, omega_max, deadband, tc)
            rx[i, ln] = frx
            ry[i, ln] = fry
            px[i, ln] = fx  # the state buffers now hold outputs
            py[i, ln] = fy
            thp[i, ln] = thr
            ov[i, ln] = v
            ow[i, ln] = w
            oal[i, ln] = al
            oact[i, ln] = 1.0 if act else 0.0


@njit(**TRIG_OPTS)
def laws_f32(n, bfx, bfy, bad, th, thp, val, pox, poy, k_a, k, k_omega, v_lo,
             v_max, omega_max, deadband, tc, rx, ry, px, py, ov, ow, oal, oact):
    """The form-P laws of a block in float32 (``precision = "float32"``), :func:`laws_f64`'s
    signature: the offset ``p_O - p`` and the heading wrapped to ``(-π, π]`` in float64 first
    (so far targets and large headings lose nothing), then the attraction and
    ``sin``/``cos``/``atan2``/``wrap`` in float32 (:func:`_laws_core_f32`); the results go to
    the block's float64 output buffers (``px, py`` the force, ``thp`` the bearing ``θ_r``)."""
    f = np.float32
    lanes = bad.shape[0]
    buf = np.empty((14, n, lanes), dtype=np.float32)
    for i in range(n):
        for ln in range(lanes):
            nan = f(bad[ln] * 0.0)  # 0, or NaN for a member with a non-finite coordinate
            buf[0, i, ln] = bfx[i, ln] + nan
            buf[1, i, ln] = bfy[i, ln] + nan
            buf[2, i, ln] = f(pox - px[i, ln])
            buf[3, i, ln] = f(poy - py[i, ln])
            buf[4, i, ln] = f(wrap_angle(th[i, ln]))
            buf[5, i, ln] = f(thp[i, ln])
            buf[6, i, ln] = f(val[i, ln])
    _laws_core_f32(n, lanes, buf, f(k_a), f(k), f(k_omega), f(v_lo), f(v_max), f(omega_max),
                   f(deadband), f(tc))
    for i in range(n):
        for ln in range(lanes):
            rx[i, ln] = buf[0, i, ln]
            ry[i, ln] = buf[1, i, ln]
            px[i, ln] = buf[7, i, ln]
            py[i, ln] = buf[8, i, ln]
            thp[i, ln] = buf[9, i, ln]
            ov[i, ln] = buf[10, i, ln]
            ow[i, ln] = buf[11, i, ln]
            oal[i, ln] = buf[12, i, ln]
            oact[i, ln] = buf[13, i, ln]


@njit(inline="always", **TRIG_OPTS)
def _laws_core_f32(n, lanes, buf, k_a, k, k_omega, v_lo, v_max, omega_max, deadband, tc):
    """The float32 laws on one buffer ``buf (14, n, lanes)`` -- rows in: ``F_rep`` (2), ``p_O -
    p`` (2), wrapped ``θ``, previous ``θ_r``, previous valid flag; rows out: ``F`` (2), ``θ_r``,
    ``v``, ``ω``, ``α_r``, active flag.  One array, so the compiler needs no aliasing checks
    and vectorises the loop (with a dozen separate arrays it does not)."""
    zero = np.float32(0.0)
    one = np.float32(1.0)
    for i in range(n):
        for ln in range(lanes):
            frx = buf[0, i, ln]
            fry = buf[1, i, ln]
            fx = k_a * buf[2, i, ln] + frx
            fy = k_a * buf[3, i, ln] + fry
            t = buf[4, i, ln]
            sn, cs = sin_cos_f32(t)
            thr = atan2_f32(fy, fx)
            act = np.sqrt(fx * fx + fy * fy) >= deadband
            al = wrap_angle_f32(thr - t)
            v = k * (fx * cs + fy * sn)
            thd = wrap_angle_f32(thr - buf[5, i, ln]) / tc if buf[6, i, ln] > zero else zero
            w = k_omega * al + thd if act else zero
            buf[7, i, ln] = fx
            buf[8, i, ln] = fy
            buf[9, i, ln] = thr
            buf[10, i, ln] = min(max(v, v_lo), v_max)
            buf[11, i, ln] = min(max(w, -omega_max), omega_max)
            buf[12, i, ln] = al
            buf[13, i, ln] = one if act else zero


def cluster_sample_lanes(p, theta, theta_r_prev, valid_prev, e, a, b, d0, proto32, p_o, k_a, k,
                         k_omega, v_max, omega_max, v_nonneg, deadband, tc, f_rep_out,
                         force_out, vw_out, theta_r_out, alpha_out, active_out, dmin2_out):
    """One clustering-stage control sample of a batch of small 2-D swarms (form P, ``θ̇_r`` from
    the previous sample), members in lanes (module docstring): the repulsion ``F_rep,i = Σ_j
    η(d_ij) f(d_ij) (p_i - p_j)`` over all pairs with the schedule as tuples ``e, a, b`` of
    ``d0``'s dtype (``b = None`` for a piecewise-constant table; ``proto32`` ``None`` for
    float64, an empty float32 array for the float32 option), the net force ``F = k_a (p_O - p)
    + F_rep``, ``v = k F·h``, ``θ_r = atan2(F_y, F_x)``, ``α_r = wrap(θ_r - θ)``, ``ω = k_ω α_r
    + θ̇_r`` outside the dead-band, the input limits, and the exact minimum squared distance of
    each member.

    ``p (B, N, 2)`` and ``theta (B, N)`` may be strided views; ``f_rep_out, force_out, vw_out
    (B, N, 2)``, ``theta_r_out, alpha_out, active_out (B, N)``, ``dmin2_out (B,)`` float64.  A
    member holding a non-finite position gets NaN repulsion and minimum, as on every backend."""
    _cluster_sample_lanes(p, theta, theta_r_prev, valid_prev, e, a, b, d0, proto32, p_o,
                          float(k_a), float(k), float(k_omega), float(v_max), float(omega_max),
                          bool(v_nonneg), float(deadband), float(tc), f_rep_out, force_out,
                          vw_out, theta_r_out, alpha_out, active_out, dmin2_out,
                          laws_f64 if proto32 is None else laws_f32)


@njit(parallel=True, **TRIG_OPTS)
def _cluster_sample_lanes(p, theta, theta_r_prev, valid_prev, e, a, b, d0, proto32, p_o, k_a, k,
                          k_omega, v_max, omega_max, v_nonneg, deadband, tc, f_rep_out,
                          force_out, vw_out, theta_r_out, alpha_out, active_out, dmin2_out,
                          laws):
    """:func:`cluster_sample_lanes` with the block's law function ``laws`` (one numba
    specialisation per precision, each compiling only its own laws)."""
    n_blk = (p.shape[0] + LANES - 1) // LANES
    for blk in prange(n_blk):  # the block in a function of its own: numba compiles it once
        sample_block(blk, p, theta, theta_r_prev, valid_prev, e, a, b, d0, proto32, p_o, k_a,
                      k, k_omega, v_max, omega_max, v_nonneg, deadband, tc, f_rep_out,
                      force_out, vw_out, theta_r_out, alpha_out, active_out, dmin2_out, laws)


@njit(**TRIG_OPTS)
def sample_block(blk, p, theta, theta_r_prev, valid_prev, e, a, b, d0, proto32, p_o, k_a, k,
                 k_omega, v_max, omega_max, v_nonneg, deadband, tc, f_rep_out, force_out,
                 vw_out, theta_r_out, alpha_out, active_out, dmin2_out, laws):
    """Block ``blk`` (members ``blk·LANES`` on) of :func:`cluster_sample_lanes`: load
    (:func:`_load_block`), pair pass (:func:`_pair_pass`), ``laws`` (:func:`laws_f64` or
    :func:`laws_f32`), fix-up (:func:`_fix_up`), store (:func:`_store_block`)."""
    b_n, n, _ = p.shape
    zero = d0 - d0
    one = d0 / d0  # of d0's dtype
    v_lo = 0.0 if v_nonneg else -v_max
    m0 = blk * LANES
    m1 = min(m0 + LANES, b_n)
    pair = np.full((4, n, LANES), zero)  # of d0's dtype: coordinates, forces; one allocation
    bmn = np.full(LANES, one / zero)  # +inf of d0's dtype
    # float64 state of the block, then the outputs: rows 0-4 p_x, p_y, θ, previous θ_r, valid;
    # 5-10 repulsion (2), (v, ω), α_r, active (the force and θ_r overwrite rows 0, 1, 3)
    blk64 = np.empty((11, n, LANES))
    lane = np.zeros((3, LANES))  # the member's corner (float32: coordinates relative to it),
    # and NaN for a member holding a non-finite coordinate
    _load_block(p, theta, theta_r_prev, valid_prev, m0, blk64, lane)
    if proto32 is not None:
        _corners(blk64, lane)
    _pair_pass(blk64, lane, pair, bmn, e, a, b, d0)
    laws(n, pair[2], pair[3], lane[2], blk64[2], blk64[3], blk64[4], p_o[0], p_o[1], k_a, k,
         k_omega, v_lo, v_max, omega_max, deadband, tc, blk64[5], blk64[6], blk64[0], blk64[1],
         blk64[7], blk64[8], blk64[9], blk64[10])
    _fix_up(blk64, theta_r_prev, valid_prev, m0, m1, k, k_omega, v_lo, v_max, omega_max,
            deadband, tc)
    _store_block(blk64, lane, bmn, m0, m1, f_rep_out, force_out, vw_out, theta_r_out,
                 alpha_out, active_out, dmin2_out)


@njit(inline="always", **TRIG_OPTS)
def _load_block(p, theta, theta_r_prev, valid_prev, m0, blk64, lane):
    """The block's members ``m0 + ln`` into the lanes of ``blk64`` (rows ``p_x, p_y, θ``,
    previous ``θ_r``, valid as 0/1; lanes past the batch repeat its last member) and
    ``lane[2, ln] = Σ_i (x_i·0 + y_i·0)``: 0, or NaN for a member with a non-finite
    coordinate."""
    b_n, n, _ = p.shape
    for ln in range(LANES):
        m = min(m0 + ln, b_n - 1)
        s = 0.0
        for i in range(n):
            x = p[m, i, 0]
            y = p[m, i, 1]
            s += x * 0.0 + y * 0.0
            blk64[0, i, ln] = x
            blk64[1, i, ln] = y
            blk64[2, i, ln] = theta[m, i]
            blk64[3, i, ln] = theta_r_prev[m, i]
            blk64[4, i, ln] = 1.0 if valid_prev[m, i] else 0.0
        lane[2, ln] = s


@njit(inline="always", **TRIG_OPTS)
def _corners(blk64, lane):
    """Each member's bounding-box corner ``(min_i x_i, min_i y_i)`` into ``lane[0], lane[1]``
    (0 where not finite): the float32 pair pass takes coordinates relative to it."""
    n = blk64.shape[1]
    for ln in range(LANES):
        lx = np.inf
        ly = np.inf
        for i in range(n):
            lx = min(lx, blk64[0, i, ln])
            ly = min(ly, blk64[1, i, ln])
        lane[0, ln] = lx if np.isfinite(lx) else 0.0
        lane[1, ln] = ly if np.isfinite(ly) else 0.0


@njit(inline="always", **TRIG_OPTS)
def _pair_pass(blk64, lane, pair, bmn, e, a, b, d0):
    """The pair pass of a block in ``d0``'s dtype, each pair once, the lanes innermost:
    coordinates ``p - corner`` into ``pair[0], pair[1]``, then for every ``i < j``
    ``F_ij = w_ij (p_i - p_j)`` with ``w = η(d) f(d)/d`` for ``d ≤ d_0`` (else 0) added to
    ``pair[2:4, i]`` and subtracted from ``pair[2:4, j]``; ``bmn`` the minimum ``d²``."""
    n = blk64.shape[1]
    zero = d0 - d0
    one = d0 / d0
    inv_d0 = one / d0
    bx = pair[0]
    by = pair[1]
    bfx = pair[2]
    bfy = pair[3]
    for i in range(n):
        for ln in range(LANES):
            bx[i, ln] = blk64[0, i, ln] - lane[0, ln]
            by[i, ln] = blk64[1, i, ln] - lane[1, ln]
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
                w = pair_law(eta_select(d, e, a, b), one / d, inv_d0)
                w = w if d <= d0 else zero
                fx = w * dx
                fy = w * dy
                fxi[ln] += fx
                fyi[ln] += fy
                fxj[ln] -= fx
                fyj[ln] -= fy
                bmn[ln] = d2 if d2 < bmn[ln] else bmn[ln]


@njit(inline="always", **TRIG_OPTS)
def _fix_up(blk64, theta_r_prev, valid_prev, m0, m1, k, k_omega, v_lo, v_max, omega_max,
            deadband, tc):
    """Scalar fix-up of the members ``m0 ≤ m < m1``: headings beyond the polynomial's range
    (``|θ| > TRIG_LIMIT``, and non-finite ones) get :func:`_law_p` with the C library's
    ``sin``/``cos``."""
    n = blk64.shape[1]
    for i in range(n):
        for ln in range(m1 - m0):
            t = blk64[2, i, ln]
            if abs(t) <= TRIG_LIMIT:
                continue
            v, w, al, act = _law_p(blk64[0, i, ln], blk64[1, i, ln], t, math.sin(t),
                                   math.cos(t), blk64[3, i, ln], theta_r_prev[m0 + ln, i],
                                   valid_prev[m0 + ln, i], k, k_omega, v_lo, v_max,
                                   omega_max, deadband, tc)
            blk64[7, i, ln] = v
            blk64[8, i, ln] = w
            blk64[9, i, ln] = al
            blk64[10, i, ln] = 1.0 if act else 0.0


@njit(inline="always", **TRIG_OPTS)
def _store_block(blk64, lane, bmn, m0, m1, f_rep_out, force_out, vw_out, theta_r_out,
                 alpha_out, active_out, dmin2_out):
    """The outputs of the members ``m0 ≤ m < m1`` from the lanes; ``dmin2 = bmn + bad·0``
    (NaN for a member with a non-finite coordinate)."""
    n = blk64.shape[1]
    for ln in range(m1 - m0):
        m = m0 + ln
        for i in range(n):
            f_rep_out[m, i, 0] = blk64[5, i, ln]
            f_rep_out[m, i, 1] = blk64[6, i, ln]
            force_out[m, i, 0] = blk64[0, i, ln]
            force_out[m, i, 1] = blk64[1, i, ln]
            vw_out[m, i, 0] = blk64[7, i, ln]
            vw_out[m, i, 1] = blk64[8, i, ln]
            theta_r_out[m, i] = blk64[3, i, ln]
            alpha_out[m, i] = blk64[9, i, ln]
            active_out[m, i] = blk64[10, i, ln] > 0.0
        dmin2_out[m] = np.float64(bmn[ln]) + lane[2, ln] * 0.0
