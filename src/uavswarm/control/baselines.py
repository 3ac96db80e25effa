"""Classical controllers to compare against (theory.md §10), for double integrators.

Each baseline is registered in :data:`baselines` as a :class:`Baseline`: a pydantic model of its
parameters and a factory ``make(params, field, p_o, k_a) -> controller``.  A controller has the
interface of :class:`uavswarm.control.apf.ApfController`: ``init(p0, v0) -> state`` and
``step(state, t, p, v) -> (a_cmd, state, signals)`` with ``signals["a_cmd"]``.  A scenario picks
one with ``stage = "baseline"`` and ``[baseline] name = "...", params = {...}``.

Registered here:

* ``apf`` -- plain APF, Eq. (6), with the scenario's coefficient schedule (``field.schedule =
  "fixed"`` gives the classical one);
* ``olfati_saber_1`` / ``olfati_saber_2`` -- Olfati-Saber (2006), *IEEE TAC* 51(3):401-420,
  Algorithm 1 (gradient + velocity consensus) and Algorithm 2 (+ γ-agent navigation to ``p_O``);
* ``boids`` -- Reynolds (1987) separation / alignment / cohesion with a goal term (theory.md §10).

The boundary-layer (``sat``) and super-twisting SMC baselines are reaching laws of the cruise SMC
(:mod:`uavswarm.reaching`; scenario ``cruise.law = "sat"`` or ``"super_twisting"``).

Every equation is a pure, batched function of ``(..., N, dim)`` arrays over all pairs (O(N²),
fine for N up to a few hundred); the controllers are frozen dataclasses that compose them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from uavswarm.control.apf import ApfController
from uavswarm.control.base import ControllerBase, StageContext
from uavswarm.control.olfati_saber import OlfatiSaberController, pair_differences
from uavswarm.errors import shorten
from uavswarm.models import saturate_norm
from uavswarm.pairs import PairField
from uavswarm.params import Strict, resolve_params
from uavswarm.registry import Registry
from uavswarm.sensing import View

Array = np.ndarray


class BaselineParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class Baseline:
    params: type[BaselineParams]
    make: Callable[[Any, PairField, np.ndarray, float], Any]
    description: str = ""


baselines: Registry[Baseline] = Registry("baseline controller")


# ============================================================================ plain APF
class ApfParams(BaselineParams):
    """Plain APF, Eq. (6) (``a = F_att + Σ F_rep - c ṗ``), with the scenario's ``k_a``, ``η_0``,
    ``d_0`` and schedule (``field.schedule = "fixed"`` for the classical APF).

    The paper gives no damping.  ``c`` was tuned (same effort as every baseline) on
    ``paper-cluster`` with the fixed schedule, N = 20, 60 s, seeds 0-2 -- ``c ∈ {0.1, 0.2, 0.35,
    0.5, 0.75, 1, 1.5, 2}`` -- picking the largest final ``C̄`` with no collision and a settled
    swarm (final RMS speed < 0.1 m/s) that also passes N = 10 and N = 50: ``c = 0.2``
    (``C̄ = 0.148``; 0.141 at the ``[apf]`` stage's 0.5).
    """

    damping: float = Field(0.2, ge=0, description="viscous damping c [1/s]")
    a_max: float = Field(math.inf, gt=0, description="acceleration limit [m/s²]")


baselines.register("apf", Baseline(
    ApfParams,
    lambda prm, field, p_o, k_a: ApfController(field, p_o, k_a, prm.damping, prm.a_max),
    "plain APF, Eq. 6, with the scenario's coefficient schedule (fixed for the classical one)"))


# ============================================================================ Olfati-Saber 2006
class OlfatiSaberParams(BaselineParams):
    """Olfati-Saber (2006) parameters.

    From the paper (Sec. VIII): ``d = 7``, ``r = 1.2 d`` (``r = None`` -> ``ratio·d``),
    ``ε = 0.1``, ``a = b = 5``, ``h = 0.2`` and ``c_2 = 2 sqrt(c_1)`` for each term
    (``None`` -> that rule).  The paper fixes no ``c_1^α``, ``c_1^γ`` values: they were tuned
    (same effort as every baseline) by a grid on ``paper-cluster`` with N = 20, 60 s, seeds 0-2
    -- ``c_1^α ∈ {0.5, 1, 2, 4}`` x ``c_1^γ ∈ {0.02, 0.05, 0.1, 0.2, 0.5}`` -- picking the largest
    final ``C̄`` with no collision and a settled swarm (final RMS speed < 0.1 m/s) that also
    passes N = 10 and N = 50.  With ``c_2 = 2 sqrt(c_1)`` only the ratio ``c_1^γ/c_1^α`` matters
    (``c_1^α`` rescales time); ratios ≥ 0.125 compress the lattice until UAVs pass through one
    another at N = 50 (the σ-norm repulsion vanishes at contact), so the pick is
    ``c_1^α = 1, c_1^γ = 0.1`` (``C̄ = 0.0646``, ``E = 0.03`` m² at N = 20).  Algorithm 1 fragments
    on that scenario for every ``c_1^α`` in ``{0.25, ..., 4}`` (the paper's "regular
    fragmentation"), so it keeps the same ``c_1^α``.  ``d`` is kept at the paper's value (it
    sets ``C̄`` by design).
    """

    d: float = Field(7.0, gt=0, description="lattice (desired neighbour) distance d [m]")
    r: float | None = Field(None, gt=0, description="interaction range r [m] (default ratio·d)")
    ratio: float = Field(1.2, gt=1, description="r/d when r is not given (paper: 1.2)")
    eps: float = Field(0.1, gt=0, lt=1, description="σ-norm parameter ε")
    h: float = Field(0.2, gt=0, lt=1, description="bump parameter h of φ_α")
    a: float = Field(5.0, gt=0, description="action-function parameter a (0 < a ≤ b)")
    b: float = Field(5.0, gt=0, description="action-function parameter b")
    c1_alpha: float = Field(1.0, gt=0, description="gradient-term gain c_1^α")
    c2_alpha: float | None = Field(None, ge=0, description="consensus gain c_2^α "
                                   "(default 2 sqrt(c_1^α))")
    c1_gamma: float = Field(0.1, gt=0, description="γ-agent position gain c_1^γ [1/s²] "
                            "(Algorithm 2)")
    c2_gamma: float | None = Field(None, ge=0, description="γ-agent velocity gain c_2^γ [1/s] "
                                   "(default 2 sqrt(c_1^γ))")
    gamma_saturated: bool = Field(False, description="use -c_1 σ_1(q - q_r) (later papers)")
    a_max: float = Field(math.inf, gt=0, description="acceleration limit [m/s²]")

    @model_validator(mode="after")
    def _ab(self) -> OlfatiSaberParams:
        if self.a > self.b:
            raise ValueError(f"action function needs 0 < a <= b, got a = {self.a}, b = {self.b}")
        return self


def make_olfati_saber(prm: OlfatiSaberParams, p_o: Array, gamma: bool) -> OlfatiSaberController:
    """Controller of Algorithm 1 (``gamma=False``) or 2 from validated parameters."""
    return OlfatiSaberController(
        p_o=np.asarray(p_o, dtype=float), d=prm.d,
        r=prm.r if prm.r is not None else prm.ratio * prm.d, eps=prm.eps, h=prm.h, a=prm.a,
        b=prm.b, c1_alpha=prm.c1_alpha,
        c2_alpha=prm.c2_alpha if prm.c2_alpha is not None else 2.0 * math.sqrt(prm.c1_alpha),
        gamma=gamma, c1_gamma=prm.c1_gamma,
        c2_gamma=prm.c2_gamma if prm.c2_gamma is not None else 2.0 * math.sqrt(prm.c1_gamma),
        gamma_saturated=prm.gamma_saturated, a_max=prm.a_max)


baselines.register("olfati_saber_1", Baseline(
    OlfatiSaberParams,
    lambda prm, field, p_o, k_a: make_olfati_saber(prm, p_o, gamma=False),
    "Olfati-Saber (2006) Algorithm 1: σ-norm gradient of φ_α plus velocity consensus"))
baselines.register("olfati_saber_2", Baseline(
    OlfatiSaberParams,
    lambda prm, field, p_o, k_a: make_olfati_saber(prm, p_o, gamma=True),
    "Olfati-Saber (2006) Algorithm 2: Algorithm 1 plus a static γ-agent at p_O"))


# ============================================================================ Reynolds boids
def boids_terms(p: Array, v: Array, p_o: Array, *, r_sep: float, r_nb: float,
                view: View | None = None) -> dict[str, Array]:
    """The four steering terms of Reynolds boids with a goal (theory.md §10), unweighted:

        separation  Σ_{j∈N_i^sep} (p_i - p_j) / ||p_i - p_j||²,   N_i^sep = {j ≠ i: d_ij < r_sep}
        alignment   (1/|N_i|) Σ_{j∈N_i} v_j - v_i,                 N_i = {j ≠ i: d_ij < r_nb}
        cohesion    (1/|N_i|) Σ_{j∈N_i} p_j - p_i
        goal        p_O - p_i

    (alignment and cohesion are zero when ``N_i`` is empty); with a sensing ``view`` the
    differences are the received ones and the sets hold only seen UAVs."""
    z = pair_differences(p) if view is None else view.rel  # p_j - p_i
    d2 = np.sum(z * z, axis=-1)
    n = p.shape[-2]
    off = ~np.eye(n, dtype=bool) if view is None else view.seen
    sep_w = np.where((d2 < r_sep * r_sep) & off, 1.0 / np.maximum(d2, 1e-12), 0.0)
    separation = -np.einsum("...ij,...ijk->...ik", sep_w, z)
    nb = ((d2 < r_nb * r_nb) & off).astype(float)
    cnt = nb.sum(axis=-1)[..., None]
    has = cnt > 0
    safe = np.maximum(cnt, 1.0)
    if view is None:
        alignment = np.where(has, np.einsum("...ij,...jk->...ik", nb, v) / safe - v, 0.0)
        cohesion = np.where(has, np.einsum("...ij,...jk->...ik", nb, p) / safe - p, 0.0)
    else:
        alignment = np.where(has, np.einsum("...ij,...ijk->...ik", nb, view.rel_v) / safe, 0.0)
        cohesion = np.where(has, np.einsum("...ij,...ijk->...ik", nb, z) / safe, 0.0)
    return {"separation": separation, "alignment": alignment, "cohesion": cohesion,
            "goal": p_o - p}


def clamp_speed(a: Array, v: Array, v_max: float, tau: float) -> Array:
    """Speed clamp for a double integrator (*ours*): the acceleration along ``v̂`` is limited to
    ``(v_max - ||v||)/τ``, so the speed rises to ``v_max`` at most exponentially (time constant
    ``τ``) and is pulled back down when above it; the turning part of ``a`` is untouched."""
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    vhat = v / np.maximum(speed, 1e-12)
    a_par = np.sum(a * vhat, axis=-1, keepdims=True)
    lim = (v_max - speed) / tau
    return a + (np.minimum(a_par, lim) - a_par) * vhat


@dataclass(frozen=True)
class BoidsController(ControllerBase):
    """Reynolds (1987) boids with a goal term on double integrators:
    ``a = w_s sep + w_a ali + w_c coh + w_g goal - c_v v``, then the speed clamp
    (:func:`clamp_speed`) and ``||a|| ≤ a_max``."""

    p_o: Array
    r_sep: float = 3.0
    r_nb: float = 10.0
    w_sep: float = 0.5
    w_align: float = 1.0
    w_coh: float = 0.5
    w_goal: float = 0.05
    damping: float = 0.5
    v_max: float = 5.0
    tau_v: float = 0.25
    a_max: float = 5.0
    view: View | None = None  # what each UAV sees of the others (None: everything, exactly)

    def with_view(self, view: View) -> BoidsController:
        return replace(self, view=view)

    def init(self, p0: Array, v0: Array) -> dict[str, Array]:
        return {}

    def step(self, state: dict, t: float, p: Array, v: Array
             ) -> tuple[Array, dict, dict[str, Any]]:
        tm = boids_terms(p, v, self.p_o, r_sep=self.r_sep, r_nb=self.r_nb, view=self.view)
        a = (self.w_sep * tm["separation"] + self.w_align * tm["alignment"]
             + self.w_coh * tm["cohesion"] + self.w_goal * tm["goal"] - self.damping * v)
        a = clamp_speed(a, v, self.v_max, self.tau_v)
        if np.isfinite(self.a_max):
            a = saturate_norm(a, self.a_max)
        return a, state, {"a_cmd": a}


class BoidsParams(BaselineParams):
    """Reynolds boids with a goal term (theory.md §10).  Reynolds (1987) gives rules, not numbers:
    every value is ours.  Fixed by reasoning: ``r_nb = 10`` m (within the APF's ``d_0 = 14.3``),
    ``r_sep = 3`` m, ``w_align = 1``, speed and acceleration clamps ``v_max = 5`` m/s (the
    clustering stage's) and ``a_max = 5`` m/s² (the cruise stage's), ``τ_v = 0.25`` s, and a
    velocity damping ``c_v = 0.5`` 1/s (as the plain APF's; without it the centroid under the
    goal term is an undamped oscillator, since the other terms are internal).  Tuned (same
    effort as every baseline) by a grid on ``paper-cluster`` with N = 20, 60 s, three seeds --
    ``w_sep ∈ {0.5, 1, 2, 4}`` x ``w_coh ∈ {0.1, 0.25, 0.5, 1}`` at ``w_goal = 0.05`` -- picking
    the largest final ``C̄`` with no collision and a settled swarm (final RMS speed < 0.1 m/s).
    """

    r_sep: float = Field(3.0, gt=0, description="separation radius [m]")
    r_nb: float = Field(10.0, gt=0, description="neighbourhood radius of alignment/cohesion [m]")
    w_sep: float = Field(0.5, ge=0, description="separation weight w_s [m²/s²]")
    w_align: float = Field(1.0, ge=0, description="alignment weight w_a [1/s]")
    w_coh: float = Field(0.5, ge=0, description="cohesion weight w_c [1/s²]")
    w_goal: float = Field(0.05, ge=0, description="goal weight w_g [1/s²]")
    damping: float = Field(0.5, ge=0, description="velocity damping c_v [1/s] (ours)")
    v_max: float = Field(5.0, gt=0, description="speed clamp [m/s]")
    tau_v: float = Field(0.25, gt=0, description="speed-clamp time constant τ_v [s]")
    a_max: float = Field(5.0, gt=0, description="acceleration clamp [m/s²]")


baselines.register("boids", Baseline(
    BoidsParams,
    lambda prm, field, p_o, k_a: BoidsController(p_o=np.asarray(p_o, dtype=float),
                                                 **prm.model_dump()),
    "Reynolds (1987) boids: separation, alignment, cohesion and a goal term at p_O"))


class BaselineConfig(Strict):
    """A registered baseline controller on double integrators (stage ``baseline``, scenario
    table ``[baseline]``)."""

    name: str = Field("apf", description="baseline name (uavswarm.control.baselines)")
    params: dict[str, Any] = Field(default_factory=dict, description="its parameters")

    @model_validator(mode="after")
    def _known(self) -> BaselineConfig:
        if self.name not in baselines:
            raise ValueError(f"unknown baseline {shorten(self.name)}; allowed: "
                             f"{', '.join(baselines.names())}")
        resolve_params(baselines[self.name].params, self.params, "params",
                       f"baseline {self.name!r}")
        return self


def baseline_controller(prm: BaselineConfig, ctx: StageContext, field: PairField) -> Any:
    """The ``baseline`` stage's controller: the registered baseline ``prm.name``."""
    entry = baselines[prm.name]
    return entry.make(entry.params(**prm.params), field, ctx.p_o, ctx.k_a)
