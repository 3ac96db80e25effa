"""Vehicle parameter sets: rotorpy's Crazyflie 2.0 and AscTec Hummingbird.

When rotorpy is installed its own ``quad_params`` dicts are used (so the ``quad`` plant flies the
very numbers the ``rotorpy`` plant flies); otherwise the copy below (rotorpy 3.0.0, MIT) is.
:func:`pack` turns a dict into the flat float vector the compiled kernels read; the SE(3)
position gains are rotorpy ``SE3Control``'s (``k_p = (6.5, 6.5, 15)``, ``k_d = (4, 4, 9)``).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

import numpy as np

Array = np.ndarray

_S = 0.70710678118


def _rotors(d: float) -> dict[str, Array]:
    return {f"r{i + 1}": d * np.array([sx * _S, sy * _S, 0.0])
            for i, (sx, sy) in enumerate([(1, 1), (1, -1), (-1, -1), (-1, 1)])}


_COPY: dict[str, dict[str, Any]] = {
    "crazyflie": {
        "mass": 0.03, "Ixx": 1.43e-5, "Iyy": 1.43e-5, "Izz": 2.89e-5, "Ixy": 0.0, "Iyz": 0.0,
        "Ixz": 0.0, "num_rotors": 4, "rotor_pos": _rotors(0.043),
        "rotor_directions": np.array([1, -1, 1, -1]), "c_Dx": 0.0, "c_Dy": 0.0, "c_Dz": 0.0,
        "k_eta": 2.3e-08, "k_m": 7.8e-10, "k_d": 10.2506e-07, "k_z": 7.553e-07, "k_h": 0.0,
        "k_flap": 0.0, "tau_m": 0.072, "rotor_speed_min": 0, "rotor_speed_max": 2500,
        "motor_noise_std": 0.0, "kp_att": 310, "kd_att": 57.0,
    },
    "hummingbird": {
        "mass": 0.5, "Ixx": 3.65e-3, "Iyy": 3.68e-3, "Izz": 7.03e-3, "Ixy": 0.0, "Iyz": 0.0,
        "Ixz": 0.0, "num_rotors": 4, "rotor_radius": 0.10, "rotor_pos": _rotors(0.17),
        "rotor_directions": np.array([1, -1, 1, -1]), "c_Dx": 0.5e-2, "c_Dy": 0.5e-2,
        "c_Dz": 1e-2, "k_eta": 5.57e-06, "k_m": 1.36e-07, "k_d": 1.19e-04, "k_z": 2.32e-04,
        "k_h": 3.39e-3, "k_flap": 0.0, "tau_m": 0.005, "rotor_speed_min": 0,
        "rotor_speed_max": 1500, "motor_noise_std": 0.0, "kp_att": 544, "kd_att": 46.64,
    },
}
_MODULES = {"crazyflie": "rotorpy.vehicles.crazyflie_params",
            "hummingbird": "rotorpy.vehicles.hummingbird_params"}
VEHICLES = tuple(_COPY)

CRAZYFLIE_ROTOR_RADIUS = 0.0225
"""Crazyflie 2.x propeller radius [m] (45 mm propellers); rotorpy's dict has no entry."""

G = 9.81
KP_POS = (6.5, 6.5, 15.0)
KD_POS = (4.0, 4.0, 9.0)


def quad_params(vehicle: str) -> dict[str, Any]:
    """rotorpy's parameter dict of ``vehicle`` (its installed copy, else ours)."""
    if vehicle not in _COPY:
        raise KeyError(f"unknown vehicle {vehicle!r}; allowed: {', '.join(VEHICLES)}")
    try:
        return dict(importlib.import_module(_MODULES[vehicle]).quad_params)
    except ImportError:
        return dict(_COPY[vehicle])


@dataclass(frozen=True)
class Vehicle:
    """Derived constants of one parameter set."""

    name: str
    params: dict[str, Any]

    @property
    def mass(self) -> float:
        return float(self.params["mass"])

    @property
    def rotor_positions(self) -> Array:
        """``(n_rotors, 3)`` rotor hub positions relative to the centre of mass [m]."""
        return np.array([np.asarray(v, float) for v in self.params["rotor_pos"].values()])

    @property
    def arm_length(self) -> float:
        return float(np.max(np.linalg.norm(self.rotor_positions, axis=-1)))

    @property
    def radius(self) -> float:
        """Physical radius: arm length plus propeller radius [m]."""
        r_p = self.params.get("rotor_radius",
                              CRAZYFLIE_ROTOR_RADIUS if self.name == "crazyflie" else 0.0)
        return self.arm_length + float(r_p)

    @property
    def inertia(self) -> Array:
        p = self.params
        return np.array([[p["Ixx"], p["Ixy"], p["Ixz"]], [p["Ixy"], p["Iyy"], p["Iyz"]],
                         [p["Ixz"], p["Iyz"], p["Izz"]]], dtype=float)

    @property
    def tm_to_f(self) -> Array:
        """Allocation ``f = A⁻¹ [T, M]`` (rotorpy's ``TM_to_f``)."""
        p = self.params
        k = p["k_m"] / p["k_eta"]
        r = self.rotor_positions
        f_to_tm = np.vstack([np.ones(len(r)), np.cross(r, [0.0, 0.0, 1.0])[:, :2].T,
                             k * np.asarray(p["rotor_directions"], float)])
        return np.linalg.inv(f_to_tm)

    @property
    def hover_speed(self) -> float:
        """Rotor speed at hover ``sqrt(m g / (n k_η))`` [rad/s]."""
        return float(np.sqrt(self.mass * G / (len(self.rotor_positions) * self.params["k_eta"])))

    @property
    def thrust_to_weight(self) -> float:
        n = len(self.rotor_positions)
        return n * self.params["k_eta"] * self.params["rotor_speed_max"] ** 2 / (self.mass * G)

    @property
    def max_horizontal_accel(self) -> float:
        """Horizontal acceleration at full thrust holding altitude, ``g sqrt(T/W² - 1)``."""
        return G * float(np.sqrt(max(self.thrust_to_weight**2 - 1.0, 0.0)))

    @property
    def hover_drag_rate(self) -> float:
        """Linear horizontal drag rate at hover, ``n ω_h k_d / m`` [1/s] (rotor H-force)."""
        n = len(self.rotor_positions)
        return n * self.hover_speed * self.params["k_d"] / self.mass


def vehicle(name: str) -> Vehicle:
    return Vehicle(name, quad_params(name))


# Layout of the packed parameter vector read by the kernels.
P_MASS, P_G, P_I, P_IINV, P_CD = 0, 1, 2, 11, 20
P_KETA, P_KM, P_KD, P_KZ, P_KH, P_KFLAP, P_TAU, P_WMIN, P_WMAX = range(23, 32)
P_RPOS, P_RDIR, P_KP, P_KDP, P_KPATT, P_KDATT, P_ALLOC = 32, 44, 48, 51, 54, 55, 56
P_AERO = 72
N_PARAMS = 73


def pack(v: Vehicle, aero: bool = True) -> Array:
    """The flat parameter vector of :mod:`uavswarm.vehicles.dynamics`."""
    p = v.params
    out = np.zeros(N_PARAMS)
    out[P_MASS], out[P_G] = v.mass, G
    out[P_I:P_I + 9] = v.inertia.ravel()
    out[P_IINV:P_IINV + 9] = np.linalg.inv(v.inertia).ravel()
    out[P_CD:P_CD + 3] = [p.get("c_Dx", 0.0), p.get("c_Dy", 0.0), p.get("c_Dz", 0.0)]
    out[P_KETA:P_WMAX + 1] = [p["k_eta"], p["k_m"], p.get("k_d", 0.0), p.get("k_z", 0.0),
                              p.get("k_h", 0.0), p.get("k_flap", 0.0), p["tau_m"],
                              p["rotor_speed_min"], p["rotor_speed_max"]]
    out[P_RPOS:P_RPOS + 12] = v.rotor_positions.ravel()
    out[P_RDIR:P_RDIR + 4] = np.asarray(p["rotor_directions"], float)
    out[P_KP:P_KP + 3], out[P_KDP:P_KDP + 3] = KP_POS, KD_POS
    out[P_KPATT], out[P_KDATT] = p.get("kp_att", 310.0), p.get("kd_att", 57.0)
    out[P_ALLOC:P_ALLOC + 16] = v.tm_to_f.ravel()
    out[P_AERO] = 1.0 if aero else 0.0
    return out
