"""The ``lagged`` plant: the SE(3) outer loop, a first-order lag, linear drag; and its
``(τ, c_d)``, a least-squares fit to the ``quad`` plant.

Experiment (*ours*): 8 UAVs from hover at rest, each flying its own sequence of cruise-stage
commands -- accelerations held for 1 s, uniform in the disc ``|a| ≤ a_fit`` (3 m/s²), through the
cruise adapter at ``T_c = 0.05`` s for 20 s.  The fit minimises the sum over every control sample
of ``|v_lagged - v_quad|²`` over ``(τ, c_d)`` (``scipy.optimize.least_squares``, from
``τ = 0.1`` s and the rotor H-force drag rate at hover).  :data:`LAGGED_FIT` holds the result;
``python -m uavswarm.plants.lagged`` refits it and prints the residual, and a test checks the
stored values are the fit's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar

import numpy as np
from pydantic import Field

from uavswarm.plants.base import plants
from uavswarm.plants.quadrotor import (
    HEAD,
    NO_NEIGHBOUR,
    VehicleParams,
    VehiclePlant,
    vehicle_factory,
)
from uavswarm.vehicles.params import KD_POS, KP_POS, G

Array = np.ndarray

LAGGED_FIT: dict[str, tuple[float, float]] = {
    "crazyflie": (0.1831, 0.2457),
    "hummingbird": (0.0903, 0.4811),
}
"""``vehicle -> (τ [s], c_d [1/s])`` fitted by :func:`fit_lagged` (seed 0)."""


@dataclass(frozen=True)
class LaggedPlant(VehiclePlant):
    """Cheap proxy (2-D, altitude held): the SE(3) controller's outer loop, a first-order lag
    standing in for attitude and motors, linear drag:
    ``a_des = sat_{a_lim}(ẍ_r - K_p (p - x_r) - K_d (v - ẋ_r))``,
    ``ȧ = (a_des - a) / τ``, ``v̇ = a - c_d (v - w_wind) + a_ext``, ``ṗ = v``;
    ``a_lim`` is the vehicle's full-thrust horizontal acceleration and ``(τ, c_d)`` the fit to
    the ``quad`` plant (:mod:`uavswarm.plants.lagged`).  Linear between inner steps, so
    each inner step is exact (:func:`lagged_transition`)."""

    name: str = "lagged"
    tau: float | None = None
    drag: float | None = None
    n_x: ClassVar[int] = HEAD + 2 + 2
    extras: ClassVar[Mapping[str, str]] = {"tilt": "rad", "motor_saturated": "1",
                                           "nn_distance_3d": "m"}

    def params(self) -> tuple[float, float]:
        from uavswarm.plants.lagged import LAGGED_FIT

        tau_f, c_f = LAGGED_FIT[self.vehicle]
        return (self.tau if self.tau is not None else tau_f,
                self.drag if self.drag is not None else c_f)

    def init_state(self, p0: Array, v0: Array, theta0: Array) -> Array:
        b, n, _ = p0.shape
        x = np.zeros((b, n, self.n_x))
        x[..., :2], x[..., 2:4], x[..., 4] = p0, v0, theta0
        x[..., -1] = NO_NEIGHBOUR
        return x

    def body_of(self, x: Array) -> Array:
        return x[..., :7].copy()

    def state_of(self, body: Array, x: Array) -> Array:
        out = x.copy()
        out[..., :4], out[..., 5:7] = body[..., :4], body[..., 5:7]
        return out

    def positions3(self, body: Array) -> Array:
        return np.concatenate([body[..., :2], np.full((*body.shape[:-1], 1), self.z0)],
                              axis=-1)

    def inner(self, body: Array, ref: Array, wind: Array, acc: Array, dt: float
              ) -> tuple[Array, Array]:
        tau, c_d = self.params()
        kp, kd = np.asarray(KP_POS[:2]), np.asarray(KD_POS[:2])
        a_des = ref[..., 6:8] - kp * (body[..., :2] - ref[..., 0:2]) - kd * (
            body[..., 2:4] - ref[..., 3:5])
        a_lim = self.veh.max_horizontal_accel
        mag = np.linalg.norm(a_des, axis=-1)
        sat = mag > a_lim
        a_des = a_des * np.minimum(1.0, a_lim / np.maximum(mag, 1e-300))[..., None]
        phi, g_u, g_e = lagged_transition(tau, c_d, dt)
        y = np.stack([body[..., :2], body[..., 2:4], body[..., 5:7]], axis=-1)  # (B,N,2,3)
        e = c_d * wind + acc
        y = y @ phi.T + a_des[..., None] * g_u + e[..., None] * g_e
        out = body.copy()
        out[..., :2], out[..., 2:4], out[..., 5:7] = y[..., 0], y[..., 1], y[..., 2]
        return out, sat

    def record_extras(self, x: Array, u: Any = None) -> dict[str, Array]:
        """Tilt that holds altitude at the lagged acceleration, ``atan(|a|/g)``; fraction of the
        period's inner steps with ``a_des`` clipped; smallest neighbour distance over it."""
        return {"tilt": np.arctan(np.linalg.norm(x[..., 5:7], axis=-1) / G),
                "motor_saturated": x[..., -2], "nn_distance_3d": x[..., -1]}


@lru_cache(maxsize=64)
def lagged_transition(tau: float, c_d: float, dt: float) -> tuple[Array, Array, Array]:
    """Exact zero-order-hold discretisation over ``dt`` of one axis of the lagged plant,
    ``y = [p, v, a]``, ``ẏ = A y + b_u a_des + b_e e`` (``e = c_d w_wind + a_ext``):
    ``y⁺ = Φ y + γ_u a_des + γ_e e`` from the exponential of the augmented matrix."""
    from scipy.linalg import expm

    m = np.zeros((5, 5))
    m[0, 1] = 1.0
    m[1, 1], m[1, 2], m[1, 4] = -c_d, 1.0, 1.0
    m[2, 2], m[2, 3] = -1.0 / tau, 1.0 / tau
    e = expm(m * dt)
    return e[:3, :3], e[:3, 3], e[:3, 4]

class LaggedParams(VehicleParams):
    """``[plant] params`` of ``lagged``."""

    tau: float | None = Field(None, gt=0, description="lag time constant [s] (default: the fit)")
    drag: float | None = Field(None, ge=0, description="linear drag rate [1/s] (default: the "
                               "fit)")


plants.register("lagged", vehicle_factory(LaggedPlant), params=LaggedParams)


def commands(seed: int, n_uav: int = 8, duration: float = 20.0, Tc: float = 0.05,
             hold: float = 1.0, a_fit: float = 3.0) -> Array:
    """Held random accelerations ``(T, n_uav, 2)``, one per control sample."""
    rng = np.random.default_rng(seed)
    n_seg = int(np.ceil(duration / hold))
    r = a_fit * np.sqrt(rng.random((n_seg, n_uav)))
    ang = rng.uniform(-np.pi, np.pi, (n_seg, n_uav))
    seg = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=-1)
    per = round(hold / Tc)
    return np.repeat(seg, per, axis=0)[: round(duration / Tc)]


def fly(plant, a_seq: Array, Tc: float = 0.05) -> Array:
    """Velocities ``(T + 1, n_uav, 2)`` of ``plant`` (stage cruise) under ``a_seq``."""
    n = a_seq.shape[1]
    p0 = np.stack([np.arange(n) * 5.0, np.zeros(n)], axis=-1)[None]
    x = plant.init({"p": p0, "v": np.zeros_like(p0), "theta": np.zeros((1, n))})
    d = np.zeros((1, n, plant.n_d))
    out = [x[0, :, 2:4]]
    for a in a_seq:
        x = plant.advance(x, a[None], d, Tc)
        out.append(x[0, :, 2:4])
    return np.stack(out)


def fit_lagged(vehicle_name: str, seed: int = 0) -> tuple[float, float, float]:
    """``(τ, c_d, rms velocity residual [m/s])`` of the lagged plant fitted to ``quad``."""
    from scipy.optimize import least_squares

    from uavswarm.plants.quadrotor import QuadPlant

    a_seq = commands(seed)
    v_quad = fly(QuadPlant(command="acceleration", vehicle=vehicle_name), a_seq)
    c0 = QuadPlant(vehicle=vehicle_name).veh.hover_drag_rate

    def resid(theta: Array) -> Array:
        lag = LaggedPlant(command="acceleration", vehicle=vehicle_name, tau=float(theta[0]),
                          drag=float(theta[1]))
        return (fly(lag, a_seq) - v_quad).ravel()

    sol = least_squares(resid, x0=[0.1, c0], bounds=([1e-3, 0.0], [2.0, 10.0]))
    return float(sol.x[0]), float(sol.x[1]), float(np.sqrt(np.mean(sol.fun**2)))


def main() -> None:
    from uavswarm.vehicles.params import VEHICLES

    for name in VEHICLES:
        tau, c_d, rms = fit_lagged(name)
        print(f"{name}: tau = {tau:.4f} s, c_d = {c_d:.4f} 1/s, rms velocity residual "
              f"{rms:.4f} m/s")


if __name__ == "__main__":
    main()
