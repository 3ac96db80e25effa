"""Stage adapters: the swarm controllers' commands as flat outputs for a vehicle (pure arrays).

A command is held over the control period ``[t_k, t_k + T_c)``; the flat output at ``τ`` into
the period is the motion the idealised model would make under that held command, started from the
vehicle's *measured* state at ``t_k`` (*ours*: holding ``x_r = p_k`` fixed instead would make
the SE(3) position loop pull each UAV back by ``v τ``):

* cruise (double integrator), command ``a``:
  ``x_r = p_k + v_k τ + ½ a τ²``, ``ẋ_r = v_k + a τ``, ``ẍ_r = a``;
* cluster (unicycle), command ``(v, ω)`` from heading ``θ_k``: ``θ(τ) = θ_k + ωτ``,
  ``ẋ_r = v h(θ)``, ``ẍ_r = v ω h⊥(θ)``, ``x_r = p_k + v (h⊥(θ_k) - h⊥(θ)) / ω``
  (``p_k + v τ h(θ_k)`` as ``ω → 0``), with ``h = (cos, sin)``, ``h⊥ = (-sin, cos)``;
* altitude held at ``z_0`` (``z_r = z_0``, ``ż_r = z̈_r = 0``), yaw ``ψ_r = 0``.

The flat output is ``ref = [x_r (3), ẋ_r (3), ẍ_r (3), ψ_r, ψ̇_r]`` on ``(..., 11)``.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray
N_REF = 11


def cruise_flat_output(p: Array, v: Array, a: Array, tau: float, z0: float) -> Array:
    """Flat output ``(..., 11)`` of the held acceleration ``a (..., 2)`` from ``(p, v)``."""
    ref = np.zeros((*p.shape[:-1], N_REF))
    ref[..., 0:2] = p + v * tau + 0.5 * a * tau**2
    ref[..., 3:5] = v + a * tau
    ref[..., 6:8] = a
    ref[..., 2] = z0
    return ref


def cluster_flat_output(p: Array, theta: Array, speed: Array, omega: Array, tau: float,
                        z0: float) -> Array:
    """Flat output ``(..., 11)`` of the held unicycle command ``(v, ω)`` from ``(p, θ)``."""
    th = theta + omega * tau
    h = np.stack([np.cos(th), np.sin(th)], axis=-1)
    h_perp = np.stack([-h[..., 1], h[..., 0]], axis=-1)
    small = np.abs(omega * tau) < 1e-9
    w_safe = np.where(small, 1.0, omega)
    h0_perp = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
    h0 = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    arc = (speed / w_safe)[..., None] * (h0_perp - h_perp)
    line = (speed * tau)[..., None] * h0
    ref = np.zeros((*p.shape[:-1], N_REF))
    ref[..., 0:2] = p + np.where(small[..., None], line, arc)
    ref[..., 3:5] = speed[..., None] * h
    ref[..., 6:8] = (speed * omega)[..., None] * h_perp
    ref[..., 2] = z0
    return ref


def mission_flat_output(p: Array, v: Array, theta: Array, a: Array, vw: Array, cruise: Array,
                        tau: float, z0: float) -> Array:
    """Per batch member, the cruise or the cluster flat output (``cruise (B,)`` bool)."""
    if np.all(cruise):
        return cruise_flat_output(p, v, a, tau, z0)
    fo_u = cluster_flat_output(p, theta, vw[..., 0], vw[..., 1], tau, z0)
    if not np.any(cruise):
        return fo_u
    return np.where(cruise[:, None, None], cruise_flat_output(p, v, a, tau, z0), fo_u)


def heading_from_velocity(v: Array, theta_virtual: Array, speed_cmd: Array,
                          v_min: float) -> Array:
    """Measured heading for the unicycle law: the direction of the horizontal velocity
    (reversed when the commanded speed is negative, so a reversing UAV keeps its heading);
    where ``|v| < v_min`` the command's own heading ``θ_k + ω T_c`` (yaw is held at 0, so the
    velocity is the only physical heading a quadrotor has)."""
    speed = np.linalg.norm(v, axis=-1)
    sign = np.where(speed_cmd < 0, -1.0, 1.0)
    th_v = np.arctan2(sign * v[..., 1], sign * v[..., 0])
    return np.where(speed >= v_min, th_v, theta_virtual)
