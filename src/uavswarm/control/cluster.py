"""Clustering-stage controller (theory.md §6, Eqs. 38-55): backstepping velocity law and angle law
for unicycle UAVs in the segmented-coefficient potential field.

Forms of the velocity law (theory.md §6.1):

* ``P`` (default, reconstructed [R-med]): ``v_i = k (F_i · h_i)``, ``h_i = (cos θ_i, sin θ_i)``,
  with the exact-sum net force ``F_i``; then ``U̇ = -k Σ (F_i·h_i)² ≤ 0``.
* ``centroid`` (literal Eq. 51, [R-low]): the repelling set lumped at its centroid ``c_i``.
* ``G`` (geometric, [R-low]): inside the field regulate against the centroid,
  ``v = k ρ_c cos α_c``; outside the classic go-to-goal law.

Angle law, Eq. (55), reconstructed [R-med]: ``θ_r = atan2(F_y, F_x)``, ``α_r = wrap(θ_r - θ)``,
``ω = k_ω α_r + θ̇_r``.  Near ``F = 0`` the bearing is undefined: inside the dead-band
``||F|| < F_db`` the UAV holds its heading (``ω = 0``) and ``θ̇_r`` is not differenced across it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import Field

from uavswarm.control.base import ControllerBase, StageContext
from uavswarm.control.cruise import wrap
from uavswarm.fields import attraction, khatib_weight, pair_geometry, pair_jacobian
from uavswarm.models import clip_unicycle
from uavswarm.pairs import PairField, Sample
from uavswarm.params import Strict
from uavswarm.sensing import with_sensed_field

Array = np.ndarray


def heading_vector(theta: Array) -> Array:
    """``h = (cos θ, sin θ)``."""
    return np.stack([np.cos(theta), np.sin(theta)], axis=-1)


def velocity_law_p(force: Array, theta: Array, k: float) -> Array:
    """Velocity law, Eq. (51) form P, reconstructed [R-med]: ``v = k (F_x cos θ + F_y sin θ)``."""
    return k * np.sum(force * heading_vector(theta), axis=-1)


def centroid_lumped_force(p: Array, p_o: Array, k_a: float, count: Array, centroid: Array,
                          schedule, d_s: float) -> Array:
    """Centroid-lumped literal form of Eq. (51), reconstructed [R-low]:
    ``F' = k_a (p_O - p) + λ_i (p - c_i)``, ``λ_i = |R_i| η(d_ic) f(d_ic) / d_ic``,
    ``d_ic = max(||p - c_i||, d_s)``."""
    dc = np.maximum(np.linalg.norm(p - centroid, axis=-1), d_s)
    lam = count * khatib_weight(dc, schedule)
    return attraction(p, p_o, k_a) + lam[..., None] * (p - centroid)


def angle_law(alpha_r: Array, theta_r_dot: Array, k_omega: float) -> Array:
    """Angle law, Eq. (55), reconstructed [R-med]: ``ω = k_ω α_r + θ̇_r``."""
    return k_omega * alpha_r + theta_r_dot


def bearing_rate_analytic(force: Array, force_dot: Array) -> Array:
    """``θ̇_r = (F_x Ḟ_y - F_y Ḟ_x) / ||F||²`` (Eq. 53, reconstructed)."""
    n2 = np.sum(force**2, axis=-1)
    cross = force[..., 0] * force_dot[..., 1] - force[..., 1] * force_dot[..., 0]
    return cross / np.maximum(n2, 1e-300)


def net_force_rate(p: Array, pdot: Array, k_a: float, schedule) -> Array:
    """``Ḟ_i = -k_a ṗ_i + Σ_j J_ij (ṗ_i - ṗ_j)`` with the pair Jacobian of Eq. (11) (all pairs)."""
    diff, d = pair_geometry(p)
    jac = pair_jacobian(diff, d, schedule)
    rel = pdot[..., :, None, :] - pdot[..., None, :, :]
    return -k_a * pdot + np.einsum("...ijab,...ijb->...ia", jac, rel)


@dataclass(frozen=True)
class ClusterController(ControllerBase):
    """Cluster-stage controller parameters (frozen)."""

    field: PairField
    p_o: Array
    k_a: float = 0.01
    k: float = 5.0
    k_omega: float = 2.0
    v_max: float = 5.0
    omega_max: float = np.pi / 2
    v_nonneg: bool = False
    form: str = "P"  # "P", "centroid", "G"
    theta_rate: str = "previous"  # or "analytic"
    force_deadband: float = 1e-3
    d_s: float = 0.3
    Tc: float = 0.05
    v_rate_max: float = np.inf

    with_view = with_sensed_field  # the controller on a limited view of its neighbours

    def init(self, p0: Array, theta0: Array) -> dict[str, Array]:
        b_n = theta0.shape
        return {"theta_r": np.zeros(b_n), "valid": np.zeros(b_n, dtype=bool),
                "v": np.zeros(b_n)}

    def reset(self, state: dict[str, Array], members: Array, speed: Array | None = None
              ) -> dict[str, Array]:
        """Forget the previous bearing of batch ``members`` (used at the stage hand-off); with
        ``speed`` (their UAVs' speeds, ``(n_members, N)``) the slew-limited speed command starts
        from it."""
        valid = state["valid"].copy()
        valid[members] = False
        out = {**state, "valid": valid}
        if speed is not None:
            v = state["v"].copy()
            v[members] = speed
            out["v"] = v
        return out

    @property
    def wants_speed(self) -> bool:
        """True when the hand-off must pass the UAVs' speeds to :meth:`reset` (slew limit on)."""
        return bool(np.isfinite(self.v_rate_max))

    def slew(self, v: Array, v_prev: Array) -> Array:
        """Rate-limited hand-off (*ours*, option, off at ``v_rate_max = inf``): the speed
        command moves at most ``v_rate_max T_c`` per sample, ``v_prev ± v_rate_max T_c``."""
        if not np.isfinite(self.v_rate_max):
            return v
        dv = self.v_rate_max * self.Tc
        return np.clip(v, v_prev - dv, v_prev + dv)

    def _force(self, p: Array) -> Array:
        f_rep = self.field.repulsion(p)
        if self.form == "centroid":
            count, centroid = self.field.neighbour_stats(p)
            return centroid_lumped_force(p, self.p_o, self.k_a, count, centroid,
                                         self.field.schedule, self.d_s)
        return attraction(p, self.p_o, self.k_a) + f_rep

    def step(self, state: dict[str, Array], t: float, p: Array, theta: Array
             ) -> tuple[Array, dict[str, Array], dict[str, Any]]:
        """One control sample: returns ``((v, ω), new_state, signals)``."""
        if self.form == "G":
            return self._step_g(state, p, theta)
        if (self.form == "P" and self.theta_rate == "previous" and self.field.is_large(p)
                and not np.isfinite(self.v_rate_max)):
            return self._step_p_fused(state, p, theta)
        force = self._force(p)
        fnorm = np.linalg.norm(force, axis=-1)
        active = fnorm >= self.force_deadband
        theta_r = np.arctan2(force[..., 1], force[..., 0])
        alpha_r = wrap(theta_r - theta)
        v = velocity_law_p(force, theta, self.k)
        if self.theta_rate == "analytic":
            pdot = state["v"][..., None] * heading_vector(theta)
            th_dot = bearing_rate_analytic(force, net_force_rate(p, pdot, self.k_a,
                                                                 self.field.schedule))
        else:
            th_dot = np.where(state["valid"], wrap(theta_r - state["theta_r"]) / self.Tc, 0.0)
        th_dot = np.where(active, th_dot, 0.0)
        omega = np.where(active, angle_law(alpha_r, th_dot, self.k_omega), 0.0)
        v, omega = clip_unicycle(v, omega, self.v_max, self.omega_max, self.v_nonneg)
        v = self.slew(v, state["v"])
        new = {"theta_r": theta_r, "valid": active, "v": v}
        signals = {"force": force, "alpha_r": alpha_r, "v_cmd": v, "omega_cmd": omega}
        return np.stack([v, omega], axis=-1), new, signals

    def _step_p_fused(self, state: dict[str, Array], p: Array, theta: Array
                      ) -> tuple[Array, dict[str, Array], dict[str, Any]]:
        """The form-P step above as one compiled kernel, used on the compiled backends (tested
        equal to the NumPy code): for batches of small 2-D swarms the lane kernel
        (:func:`kernels.cluster_sample_lanes`: the pair pass and the laws in one, the members
        in SIMD lanes; its repulsion and minimum distance are kept for the engine's queries of
        the same positions), else the field's repulsion and :func:`kernels.cluster_step_p`."""
        from uavswarm import kernels

        shape = theta.shape
        theta_r, alpha_r = np.empty(shape), np.empty(shape)
        active = np.empty(shape, dtype=bool)
        force = np.empty(p.shape)
        vw = np.empty((*shape, 2))
        p_o = np.asarray(self.p_o, np.float64)
        table = self.field.lane_table(p)
        if table is not None:
            f_rep = np.empty(p.shape)
            dmin2 = np.empty(shape[0])
            edges, a, b, d0, proto32 = table
            kernels.cluster_sample_lanes(
                p, theta, state["theta_r"], state["valid"], edges, a, b, d0, proto32, p_o,
                float(self.k_a), self.k, self.k_omega, self.v_max, self.omega_max,
                self.v_nonneg, self.force_deadband, self.Tc, f_rep, force, vw, theta_r,
                alpha_r, active, dmin2)
            self.field.remember(p, Sample(f_rep, np.sqrt(dmin2)))
        else:
            f_rep = self.field.repulsion(p)
            kernels.cluster_step_p(f_rep, p, p_o, float(self.k_a), theta, state["theta_r"],
                                   state["valid"], self.k, self.k_omega, self.v_max,
                                   self.omega_max, self.v_nonneg, self.force_deadband, self.Tc,
                                   force, vw, theta_r, alpha_r, active)
        v = vw[..., 0]
        new = {"theta_r": theta_r, "valid": active, "v": v}
        signals = {"force": force, "alpha_r": alpha_r, "v_cmd": v, "omega_cmd": vw[..., 1]}
        return vw, new, signals

    def _step_g(self, state: dict[str, Array], p: Array, theta: Array
                ) -> tuple[Array, dict[str, Array], dict[str, Any]]:
        """Geometric form G (theory.md §6.1, [R-low]); classic go-to-goal outside the field."""
        count, centroid = self.field.neighbour_stats(p)
        inside = count > 0
        rel_c = p - centroid
        rho_c = np.linalg.norm(rel_c, axis=-1)
        alpha_c = wrap(np.arctan2(rel_c[..., 1], rel_c[..., 0]) - theta)
        rel_o = self.p_o - p
        rho = np.linalg.norm(rel_o, axis=-1)
        alpha = wrap(np.arctan2(rel_o[..., 1], rel_o[..., 0]) - theta)
        v_in = self.k * rho_c * np.cos(alpha_c)
        w_in = self.k_omega * alpha_c - v_in / np.maximum(rho_c, self.d_s) * np.sin(alpha_c)
        v_out = self.k * self.k_a * rho * np.cos(alpha)
        w_out = self.k_omega * alpha + self.k * self.k_a * np.sin(alpha) * np.cos(alpha)
        v = np.where(inside, v_in, v_out)
        omega = np.where(inside, w_in, w_out)
        v, omega = clip_unicycle(v, omega, self.v_max, self.omega_max, self.v_nonneg)
        force = attraction(p, self.p_o, self.k_a) + self.field.repulsion(p)
        new = {**state, "v": v}
        signals = {"force": force, "alpha_r": np.where(inside, alpha_c, alpha), "v_cmd": v,
                   "omega_cmd": omega}
        return np.stack([v, omega], axis=-1), new, signals


class ClusterConfig(Strict):
    """Clustering stage (scenario table ``[cluster]``): velocity and angle laws on unicycles."""

    k: float = Field(5.0, gt=0, description="velocity-law gain k [m/s per N/kg]")
    k_omega: float = Field(2.0, gt=0, description="angle-law gain k_ω [1/s]")
    v_max: float = Field(5.0, gt=0, description="speed limit |v| [m/s]")
    omega_max: float = Field(math.pi / 2, gt=0, description="turn-rate limit |ω| [rad/s]")
    v_nonneg: bool = Field(False, description="forbid reversing (fixed-wing): v >= 0")
    form: Literal["P", "centroid", "G"] = Field("P", description="velocity-law form "
                                                "(docs/theory.md)")
    theta_rate: Literal["previous", "analytic"] = Field(
        "previous", description="θ̇_r from the previous sample, or analytic")
    force_deadband: float = Field(1e-3, ge=0, description="|F| below which ω = 0 [m/s²]")
    v_rate_max: float = Field(math.inf, gt=0, allow_inf_nan=True,
                              description="rate-limited hand-off (option, ours;"
                              " inf = off): slew limit of the speed command, starting from the "
                              "UAV's speed at the switch [m/s²]")


def cluster_controller(prm: ClusterConfig, ctx: StageContext, field: PairField
                       ) -> ClusterController:
    """The ``cluster`` stage's controller from its table and the scenario's context."""
    return ClusterController(field=field, p_o=ctx.p_o, k_a=ctx.k_a, k=prm.k,
                             k_omega=prm.k_omega, v_max=prm.v_max, omega_max=prm.omega_max,
                             v_nonneg=prm.v_nonneg, form=prm.form, theta_rate=prm.theta_rate,
                             force_deadband=prm.force_deadband, d_s=ctx.d_s, Tc=ctx.Tc,
                             v_rate_max=prm.v_rate_max)
