"""Quadrotor equations of motion and geometric SE(3) controller, compiled, batch over UAVs.

The equations are rotorpy 3.0.0's ``Multirotor`` (numpy path, ``aero=True``, no ground) and
``SE3Control`` (Lee, Leok & McClamroch 2010), term for term; ``tests/test_vehicles.py`` checks
both against rotorpy at random states to 1e-9.  One UAV's rigid-body state (17 values) is
``s = [p (3), v (3), q (4, [i, j, k, w]), ω (3, body), Ω (4, rotor speeds)]``:

* ``ṗ = v``;  ``v̇ = g e₃·(-1) + R F_B / m + a_ext``;
* ``q̇ = ½ G(q)ᵀ ω``;  ``ω̇ = I⁻¹ (M_B - ω × I ω)``;  ``Ω̇ = (Ω_cmd - Ω) / τ_m``;
* with the body airspeed ``v_a = Rᵀ (v - w_wind)`` and each rotor's local airspeed
  ``v_i = v_a + ω × r_i``: thrust ``T_i = (k_η Ω_i² + k_h (v_ix² + v_iy²)) e₃``, rotor drag
  ``H_i = -Ω_i diag(k_d, k_d, k_z) v_i``, parasitic drag ``D = -|v_a| diag(c_D) v_a``, flapping
  moment ``-k_flap Ω_i (v_i × e₃)``, yaw moment ``σ_i k_m Ω_i² e₃``;
  ``F_B = Σ (T_i + H_i) + D``, ``M_B = Σ r_i × (T_i + H_i) + Σ (yaw + flap)``.

SE(3) control of a flat output ``(x_r, ẋ_r, ẍ_r, ψ_r)``:
``F = m (-K_p (p - x_r) - K_d (v - ẋ_r) + ẍ_r + g e₃)``, ``u₁ = F · R e₃``,
``R_d = [b₂ × b₃, b₃ × c₁ / |·|, F/|F|]``, ``e_R = ½ (R_dᵀ R - Rᵀ R_d)^∨``,
``u₂ = I (-k_R e_R - k_ω ω) + ω × I ω``; rotor speeds ``Ω_cmd = sgn(f) sqrt(|f| / k_η)`` with
``f = A⁻¹ [u₁, u₂]``, clipped to ``[Ω_min, Ω_max]`` (a clip is a *saturated* sample).

One inner step (rotorpy's ``simulate`` loop): the controller once, then the ODE over ``dt``
with the rotor command held (here ``n_rk4`` classical RK4 steps; rotorpy: adaptive RK45), then
the quaternion renormalised and the rotor speeds clipped.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit, prange

from uavswarm.vehicles.params import (
    P_AERO,
    P_ALLOC,
    P_CD,
    P_G,
    P_I,
    P_IINV,
    P_KD,
    P_KDATT,
    P_KDP,
    P_KETA,
    P_KFLAP,
    P_KH,
    P_KM,
    P_KP,
    P_KPATT,
    P_KZ,
    P_MASS,
    P_RDIR,
    P_RPOS,
    P_TAU,
    P_WMAX,
    P_WMIN,
)

Array = np.ndarray
N_BODY = 17
_OPTS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(inline="always", **_OPTS)
def _rotmat(q: Array, R: Array) -> None:
    """Rotation matrix of the (normalised) quaternion ``[i, j, k, w]`` (scipy's convention)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    x, y, z, w = q[0] / n, q[1] / n, q[2] / n, q[3] / n
    R[0, 0] = 1 - 2 * (y * y + z * z)
    R[0, 1] = 2 * (x * y - z * w)
    R[0, 2] = 2 * (x * z + y * w)
    R[1, 0] = 2 * (x * y + z * w)
    R[1, 1] = 1 - 2 * (x * x + z * z)
    R[1, 2] = 2 * (y * z - x * w)
    R[2, 0] = 2 * (x * z - y * w)
    R[2, 1] = 2 * (y * z + x * w)
    R[2, 2] = 1 - 2 * (x * x + y * y)


@njit(**_OPTS)
def body_rhs(s: Array, cmd: Array, wind: Array, acc: Array, P: Array, out: Array) -> None:
    """``out = ṡ`` of one UAV with rotor command ``cmd`` (4), wind ``wind`` (3) and an
    external acceleration ``acc`` (3)."""
    R = np.empty((3, 3))
    _rotmat(s[6:10], R)
    m = P[P_MASS]
    va = np.empty(3)
    for a in range(3):
        va[a] = (R[0, a] * (s[3] - wind[0]) + R[1, a] * (s[4] - wind[1])
                 + R[2, a] * (s[5] - wind[2]))
    w0, w1, w2 = s[10], s[11], s[12]
    aero = P[P_AERO] > 0.5
    fb = np.zeros(3)
    mb = np.zeros(3)
    if aero:
        nva = math.sqrt(va[0] ** 2 + va[1] ** 2 + va[2] ** 2)
        for a in range(3):
            fb[a] = -nva * P[P_CD + a] * va[a]
    for i in range(4):
        om = s[13 + i]
        rx, ry, rz = P[P_RPOS + 3 * i], P[P_RPOS + 3 * i + 1], P[P_RPOS + 3 * i + 2]
        lx = va[0] + (w1 * rz - w2 * ry)
        ly = va[1] + (w2 * rx - w0 * rz)
        lz = va[2] + (w0 * ry - w1 * rx)
        tz = P[P_KETA] * om * om
        hx = hy = hz = 0.0
        if aero:
            hx = -om * P[P_KD] * lx
            hy = -om * P[P_KD] * ly
            hz = -om * P[P_KZ] * lz
            tz += P[P_KH] * (lx * lx + ly * ly)
            mb[0] += -P[P_KFLAP] * om * ly
            mb[1] += P[P_KFLAP] * om * lx
        fx, fy, fz = hx, hy, tz + hz
        fb[0] += fx
        fb[1] += fy
        fb[2] += fz
        mb[0] += ry * fz - rz * fy
        mb[1] += rz * fx - rx * fz
        mb[2] += rx * fy - ry * fx + P[P_RDIR + i] * P[P_KM] * om * om
    for a in range(3):
        out[a] = s[3 + a]
        out[3 + a] = (R[a, 0] * fb[0] + R[a, 1] * fb[1] + R[a, 2] * fb[2]) / m + acc[a]
    out[5] -= P[P_G]
    q0, q1, q2, q3 = s[6], s[7], s[8], s[9]
    out[6] = 0.5 * (q3 * w0 - q2 * w1 + q1 * w2)
    out[7] = 0.5 * (q2 * w0 + q3 * w1 - q0 * w2)
    out[8] = 0.5 * (-q1 * w0 + q0 * w1 + q3 * w2)
    out[9] = 0.5 * (-q0 * w0 - q1 * w1 - q2 * w2)
    Iw = np.empty(3)
    for a in range(3):
        Iw[a] = P[P_I + 3 * a] * w0 + P[P_I + 3 * a + 1] * w1 + P[P_I + 3 * a + 2] * w2
    rhs0 = mb[0] - (w1 * Iw[2] - w2 * Iw[1])
    rhs1 = mb[1] - (w2 * Iw[0] - w0 * Iw[2])
    rhs2 = mb[2] - (w0 * Iw[1] - w1 * Iw[0])
    for a in range(3):
        out[10 + a] = (P[P_IINV + 3 * a] * rhs0 + P[P_IINV + 3 * a + 1] * rhs1
                       + P[P_IINV + 3 * a + 2] * rhs2)
    for i in range(4):
        out[13 + i] = (cmd[i] - s[13 + i]) / P[P_TAU]


@njit(**_OPTS)
def se3_command(s: Array, ref: Array, P: Array, cmd: Array) -> None:
    """SE(3) controller: rotor-speed command ``cmd`` (4, not clipped) of one UAV tracking
    ``ref = [x_r (3), ẋ_r (3), ẍ_r (3), ψ_r, ψ̇_r]``."""
    R = np.empty((3, 3))
    _rotmat(s[6:10], R)
    m = P[P_MASS]
    F = np.empty(3)
    for a in range(3):
        F[a] = m * (-P[P_KP + a] * (s[a] - ref[a]) - P[P_KDP + a] * (s[3 + a] - ref[3 + a])
                    + ref[6 + a])
    F[2] += m * P[P_G]
    u1 = F[0] * R[0, 2] + F[1] * R[1, 2] + F[2] * R[2, 2]
    nf = math.sqrt(F[0] ** 2 + F[1] ** 2 + F[2] ** 2)
    b3 = F / nf
    c1x, c1y = math.cos(ref[9]), math.sin(ref[9])
    b2 = np.array([b3[1] * 0.0 - b3[2] * c1y, b3[2] * c1x - b3[0] * 0.0,
                   b3[0] * c1y - b3[1] * c1x])
    b2 /= math.sqrt(b2[0] ** 2 + b2[1] ** 2 + b2[2] ** 2)
    b1 = np.array([b2[1] * b3[2] - b2[2] * b3[1], b2[2] * b3[0] - b2[0] * b3[2],
                   b2[0] * b3[1] - b2[1] * b3[0]])
    Rd = np.empty((3, 3))
    for a in range(3):
        Rd[a, 0], Rd[a, 1], Rd[a, 2] = b1[a], b2[a], b3[a]
    S = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += Rd[k, i] * R[k, j] - R[k, i] * Rd[k, j]
            S[i, j] = 0.5 * acc
    e0, e1, e2 = -S[1, 2], S[0, 2], -S[0, 1]
    w0, w1, w2 = s[10], s[11], s[12] - ref[10]
    t0 = -P[P_KPATT] * e0 - P[P_KDATT] * w0
    t1 = -P[P_KPATT] * e1 - P[P_KDATT] * w1
    t2 = -P[P_KPATT] * e2 - P[P_KDATT] * w2
    wa, wb, wc = s[10], s[11], s[12]
    Iw = np.empty(3)
    u = np.empty(4)
    u[0] = u1
    for a in range(3):
        Iw[a] = P[P_I + 3 * a] * wa + P[P_I + 3 * a + 1] * wb + P[P_I + 3 * a + 2] * wc
    for a in range(3):
        u[1 + a] = P[P_I + 3 * a] * t0 + P[P_I + 3 * a + 1] * t1 + P[P_I + 3 * a + 2] * t2
    u[1] += wb * Iw[2] - wc * Iw[1]
    u[2] += wc * Iw[0] - wa * Iw[2]
    u[3] += wa * Iw[1] - wb * Iw[0]
    for i in range(4):
        f = 0.0
        for j in range(4):
            f += P[P_ALLOC + 4 * i + j] * u[j]
        f /= P[P_KETA]
        cmd[i] = math.copysign(math.sqrt(abs(f)), f)


@njit(**_OPTS)
def _inner_one(s: Array, ref: Array, wind: Array, acc: Array, P: Array, dt: float,
               n_rk4: int, out: Array) -> bool:
    cmd = np.empty(4)
    se3_command(s, ref, P, cmd)
    sat = False
    for i in range(4):
        if cmd[i] < P[P_WMIN] or cmd[i] > P[P_WMAX]:
            sat = True
        cmd[i] = min(max(cmd[i], P[P_WMIN]), P[P_WMAX])
    h = dt / n_rk4
    x = s.copy()
    k1, k2, k3, k4 = (np.empty(N_BODY), np.empty(N_BODY), np.empty(N_BODY), np.empty(N_BODY))
    tmp = np.empty(N_BODY)
    for _ in range(n_rk4):
        body_rhs(x, cmd, wind, acc, P, k1)
        for j in range(N_BODY):
            tmp[j] = x[j] + 0.5 * h * k1[j]
        body_rhs(tmp, cmd, wind, acc, P, k2)
        for j in range(N_BODY):
            tmp[j] = x[j] + 0.5 * h * k2[j]
        body_rhs(tmp, cmd, wind, acc, P, k3)
        for j in range(N_BODY):
            tmp[j] = x[j] + h * k3[j]
        body_rhs(tmp, cmd, wind, acc, P, k4)
        for j in range(N_BODY):
            x[j] += (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    nq = math.sqrt(x[6] ** 2 + x[7] ** 2 + x[8] ** 2 + x[9] ** 2)
    for j in range(6, 10):
        x[j] /= nq
    for i in range(4):
        x[13 + i] = min(max(x[13 + i], P[P_WMIN]), P[P_WMAX])
    out[:] = x
    return sat


PARALLEL_UAVS = 256
"""From this many UAVs (``B·N``) the kernels below run threaded; fewer pay more for the threads
than they gain (0.5 ms per call for 5 UAVs on a loaded 2-core machine)."""


@njit(**_OPTS)
def _inner_serial(S, ref, wind, acc, P, dt, n_rk4, out, sat):
    for m in range(S.shape[0]):
        sat[m] = _inner_one(S[m], ref[m], wind[m], acc[m], P, dt, n_rk4, out[m])


@njit(parallel=True, **_OPTS)
def _inner_parallel(S, ref, wind, acc, P, dt, n_rk4, out, sat):
    for m in prange(S.shape[0]):
        sat[m] = _inner_one(S[m], ref[m], wind[m], acc[m], P, dt, n_rk4, out[m])


def inner_step(S: Array, ref: Array, wind: Array, acc: Array, P: Array, dt: float, n_rk4: int,
               out: Array, sat: Array) -> None:
    """One inner step of ``M`` UAVs: ``S (M, 17)`` -> ``out (M, 17)``; ``ref (M, 11)``,
    ``wind``/``acc`` ``(M, 3)``; ``sat[m]`` True where a rotor command was clipped."""
    fn = _inner_parallel if S.shape[0] >= PARALLEL_UAVS else _inner_serial
    fn(S, ref, wind, acc, P, dt, n_rk4, out, sat)


@njit(inline="always", **_OPTS)
def _nn_one(p: Array, b: int, i: int) -> float:
    best = np.inf
    for j in range(p.shape[1]):
        if j != i:
            d2 = ((p[b, i, 0] - p[b, j, 0]) ** 2 + (p[b, i, 1] - p[b, j, 1]) ** 2
                  + (p[b, i, 2] - p[b, j, 2]) ** 2)
            best = min(best, d2)
    return math.sqrt(best)


@njit(**_OPTS)
def _nn_serial(p, out):
    for k in range(p.shape[0] * p.shape[1]):
        out[k // p.shape[1], k % p.shape[1]] = _nn_one(p, k // p.shape[1], k % p.shape[1])


@njit(parallel=True, **_OPTS)
def _nn_parallel(p, out):
    for k in prange(p.shape[0] * p.shape[1]):
        out[k // p.shape[1], k % p.shape[1]] = _nn_one(p, k // p.shape[1], k % p.shape[1])


def nn_distance(p: Array, out: Array) -> None:
    """Nearest-neighbour distance of every UAV of ``p (B, N, 3)`` within its batch member
    (all pairs; ``inf`` for a lone UAV)."""
    fn = _nn_parallel if p.shape[0] * p.shape[1] >= PARALLEL_UAVS else _nn_serial
    fn(p, out)


def tilt(q: Array) -> Array:
    """Angle between the body and world z axes, ``arccos(1 - 2(q_i² + q_j²))`` [rad]."""
    c = 1.0 - 2.0 * (q[..., 0] ** 2 + q[..., 1] ** 2) / np.sum(q**2, axis=-1)
    return np.arccos(np.clip(c, -1.0, 1.0))
