"""Cruising-stage controller (theory.md §5, Eqs. 27-37): equilibrium controller, reference governor
and desired-position sliding-mode control with any registered reaching law.

Step per control sample ``t_k`` (all arrays ``(B, N, dim)``):

1. equilibrium controller (Sec. 3.3, reconstructed [R-low]):
   ``p_d = p_O + (1/k_a) Σ_j F_rep,ij`` (variant ``C2``: ``p_d = p_O``);
2. reference governor (*ours*): second-order command filter with speed and acceleration limits,
   ``p̈_r = sat(2ζω_f (sat_{v_cruise}((ω_f/2ζ)(p_d - p_r)) - ṗ_r))``, exact over ``T_c``;
3. desired-position SMC (Eqs. 31-34, reconstructed [R-med]): ``e = p - p_r``,
   ``s = c e + ė``, ``a_cmd = p̈_r - c ė + R(s)`` (``C2`` adds ``a_rep``), ``|a_cmd| ≤ a_max``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from uavswarm.control.base import ControllerBase, StageContext
from uavswarm.errors import shorten
from uavswarm.models import saturate_norm
from uavswarm.pairs import PairField
from uavswarm.params import Strict, resolve_params
from uavswarm.reaching import reaching_laws
from uavswarm.sensing import with_sensed_field

Array = np.ndarray


def equilibrium_reference(p_o: Array, f_rep: Array, k_a: float) -> Array:
    """Equilibrium (formation-balancing) controller, theory.md §5, reconstructed [R-low]:
    ``p_i^d = p_O + (1/k_a) Σ_j F_rep,ij`` -- where attraction balances the current repulsion."""
    return p_o + f_rep / k_a


def governor_acceleration(p_d: Array, p_r: Array, v_r: Array, omega_f: float, zeta: float,
                          v_cruise: float | Array, a_ref_max: float = np.inf) -> Array:
    """Reference governor (*ours*):
    ``p̈_r = sat_{a_ref_max}(2ζω_f (sat_{v_cruise}((ω_f/2ζ)(p_d - p_r)) - ṗ_r))``.

    Linear second-order filter of natural frequency ``ω_f`` and damping ``ζ`` for small errors,
    cruising at speed ``v_cruise`` for large ones; its acceleration stays below ``a_ref_max``
    (default ``a_max/2``) so that the UAV, limited to ``a_max``, can follow it."""
    v_des = saturate_norm((omega_f / (2.0 * zeta)) * (p_d - p_r), v_cruise)
    return saturate_norm(2.0 * zeta * omega_f * (v_des - v_r), a_ref_max)


def governor_speed(v_cruise: float, e: Array, e_scale: float) -> float | Array:
    """Tracking-error governor (*ours*, option, off at ``e_scale = 0``): the cruise speed of
    each UAV's reference shrinks as its tracking error grows,
    ``v_cruise / (1 + |p - p_r| / e_scale)`` (``(..., 1)``), so a vehicle that cannot keep up
    (drag, thrust limits) is not left ever further behind."""
    if e_scale <= 0:
        return v_cruise
    return v_cruise / (1.0 + np.linalg.norm(e, axis=-1, keepdims=True) / e_scale)


def sliding_variable(e: Array, e_dot: Array, c: float) -> Array:
    """Sliding surface, Eqs. (19)/(31), reconstructed [R-high]: ``s = c e + ė`` (per axis)."""
    return c * e + e_dot


def smc_acceleration(a_ref: Array, e_dot: Array, c: float, reach: Array) -> Array:
    """Desired-position SMC, Eq. (34) in total-acceleration form, reconstructed [R-med]:
    ``a_cmd = p̈_r - c ė + R(s)`` so that ``ṡ = R(s)`` when the command is not saturated.
    The paper's split is ``u_i = a_cmd - a_O - a_r`` (:func:`paper_input`)."""
    return a_ref - c * e_dot + reach


def paper_input(a_cmd: Array, p: Array, p_o: Array, k_a: float, f_rep: Array, m: float = 1.0
                ) -> Array:
    """Eq. (34)'s control input ``u_i = a_cmd - a_O - a_r`` with ``a_O = k_a(p_O - p_i)`` and
    ``a_r = (1/m) Σ_j F_rep,ij`` (Eq. 32)."""
    return a_cmd - k_a * (p_o - p) - f_rep / m


def lyapunov_s(s: Array) -> Array:
    """Lyapunov function, Eq. (35), reconstructed [R-high]: ``V = ½ Σ_i s_iᵀ s_i`` (per member)."""
    return 0.5 * np.sum(s**2, axis=(-1, -2))


def heading_signals(p: Array, v: Array, p_o: Array) -> tuple[Array, Array, Array]:
    """Heading, desired heading and heading error, Eqs. (28)-(30), reconstructed [R-high]:
    ``θ = atan2(v_y, v_x)``, ``θ_d = atan2(y_O - y, x_O - x)``, ``e_θ = wrap(θ_d - θ)``."""
    th = np.arctan2(v[..., 1], v[..., 0])
    th_d = np.arctan2(p_o[..., 1] - p[..., 1], p_o[..., 0] - p[..., 0])
    return th, th_d, wrap(th_d - th)


def wrap(a: Array) -> Array:
    """Wrap an angle to ``(-π, π]``."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


@dataclass(frozen=True)
class CruiseController(ControllerBase):
    """Cruise-stage controller parameters (frozen); state lives in the dict returned by
    :meth:`init`."""

    field: PairField
    p_o: Array
    k_a: float = 0.01
    c: float = 1.0
    law: str = "clrco"
    law_params: dict[str, float] = dataclasses.field(default_factory=dict)  # not self.field
    a_max: float = 5.0
    v_cruise: float = 10.0
    omega_f: float = 0.5
    zeta: float = 1.0
    a_ref_fraction: float = 0.5
    variant: str = "equilibrium"  # or "C2"
    mass: float = 1.0
    Tc: float = 0.05
    governor_error_scale: float = 0.0

    with_view = with_sensed_field  # the controller on a limited view of its neighbours

    def init(self, p0: Array, v0: Array) -> dict[str, Array]:
        """Reference at rest at the initial positions; super-twisting integrator at zero."""
        return {"p_r": p0.copy(), "v_r": np.zeros_like(v0), "w": np.zeros_like(p0)}

    def step(self, state: dict[str, Array], t: float, p: Array, v: Array
             ) -> tuple[Array, dict[str, Array], dict[str, Any]]:
        """One control sample: returns ``(a_cmd, new_state, signals)``."""
        f_rep = self.field.repulsion(p) / self.mass
        if self.variant == "C2":
            p_d = np.broadcast_to(self.p_o, p.shape)
        else:
            p_d = equilibrium_reference(self.p_o, f_rep * self.mass, self.k_a)
        p_r, v_r = state["p_r"], state["v_r"]
        v_cruise = governor_speed(self.v_cruise, p - p_r, self.governor_error_scale)
        a_r = governor_acceleration(p_d, p_r, v_r, self.omega_f, self.zeta, v_cruise,
                                    self.a_ref_fraction * self.a_max)
        e, e_dot = p - p_r, v - v_r
        s = sliding_variable(e, e_dot, self.c)
        law = reaching_laws[self.law]
        w = state["w"]
        if law.stateful:
            reach, w_dot = law.fn(s, w=w, **self.law_params)
            w = w + self.Tc * w_dot
        else:
            reach = law.fn(s, **self.law_params)
        a_cmd = smc_acceleration(a_r, e_dot, self.c, reach)
        if self.variant == "C2":
            a_cmd = a_cmd + f_rep
        a_cmd = saturate_norm(a_cmd, self.a_max)
        new = {
            "p_r": p_r + self.Tc * v_r + 0.5 * self.Tc**2 * a_r,
            "v_r": v_r + self.Tc * a_r,
            "w": w,
        }
        th, th_d, e_th = heading_signals(p, v, self.p_o)
        signals = {
            "s": s,
            "a_cmd": a_cmd,
            "u": paper_input(a_cmd, p, self.p_o, self.k_a, f_rep * self.mass, self.mass),
            "p_ref": p_r,
            "p_des": p_d,
            "V": lyapunov_s(s),
            "heading": th,
            "heading_desired": th_d,
            "heading_error": e_th,
        }
        return a_cmd, new, signals


class CruiseConfig(Strict):
    """Cruise stage (scenario table ``[cruise]``): equilibrium controller, governor,
    desired-position SMC."""

    c: float = Field(1.0, gt=0, description="sliding-surface slope c [1/s]")
    law: str = Field("clrco", description="reaching law: " + ", ".join(reaching_laws.names()))
    law_params: dict[str, float] = Field(
        default_factory=dict, description="reaching-law parameters (defaults: the law's)")
    a_max: float = Field(5.0, gt=0, description="acceleration limit |a_cmd| [m/s²]")
    v_cruise: float = Field(10.0, gt=0, description="governor cruise speed [m/s]")
    omega_f: float = Field(0.5, gt=0, description="governor natural frequency ω_f [rad/s]")
    zeta: float = Field(1.0, gt=0, description="governor damping ratio ζ")
    a_ref_fraction: float = Field(0.5, gt=0, le=1, description="governor acceleration limit "
                                  "as a fraction of a_max")
    governor_error_scale: float = Field(
        0.0, ge=0, description="tracking-error governor (option, ours; 0 = off): reference "
        "cruise speed v_cruise / (1 + |p - p_r| / scale) [m]")
    variant: Literal["equilibrium", "C2"] = Field(
        "equilibrium", description="equilibrium controller, or variant C2 (docs/theory.md)")

    @model_validator(mode="after")
    def _law(self) -> CruiseConfig:
        if self.law not in reaching_laws:
            raise ValueError(f"unknown reaching law {shorten(self.law)}; allowed: "
                             f"{', '.join(reaching_laws.names())}")
        resolve_params(reaching_laws[self.law].params, self.law_params, "law_params",
                       f"law {self.law!r}")
        return self

    def law_kwargs(self) -> dict[str, float]:
        """The reaching law's parameters, defaults filled in."""
        return reaching_laws[self.law].params(**self.law_params).model_dump()


def cruise_controller(prm: CruiseConfig, ctx: StageContext, field: PairField
                      ) -> CruiseController:
    """The ``cruise`` stage's controller from its table and the scenario's context."""
    return CruiseController(field=field, p_o=ctx.p_o, k_a=ctx.k_a, c=prm.c, law=prm.law,
                            law_params=prm.law_kwargs(), a_max=prm.a_max,
                            v_cruise=prm.v_cruise, omega_f=prm.omega_f, zeta=prm.zeta,
                            a_ref_fraction=prm.a_ref_fraction, variant=prm.variant, Tc=ctx.Tc,
                            governor_error_scale=prm.governor_error_scale)
