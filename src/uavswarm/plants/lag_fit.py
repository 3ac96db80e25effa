"""The ``lagged`` plant's ``(τ, c_d)``: a least-squares fit to the ``quad`` plant.

Experiment (*ours*): 8 UAVs from hover at rest, each flying its own sequence of cruise-stage
commands -- accelerations held for 1 s, uniform in the disc ``|a| ≤ a_fit`` (3 m/s²), through the
cruise adapter at ``T_c = 0.05`` s for 20 s.  The fit minimises the sum over every control sample
of ``|v_lagged - v_quad|²`` over ``(τ, c_d)`` (``scipy.optimize.least_squares``, from
``τ = 0.1`` s and the rotor H-force drag rate at hover).  :data:`LAGGED_FIT` holds the result;
``python -m uavswarm.plants.lag_fit`` refits it and prints the residual, and a test checks the
stored values are the fit's.
"""

from __future__ import annotations

import numpy as np

Array = np.ndarray

LAGGED_FIT: dict[str, tuple[float, float]] = {
    "crazyflie": (0.1831, 0.2457),
    "hummingbird": (0.0903, 0.4811),
}
"""``vehicle -> (τ [s], c_d [1/s])`` fitted by :func:`fit_lagged` (seed 0)."""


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

    from uavswarm.plants.vehicle import LaggedPlant, QuadPlant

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
