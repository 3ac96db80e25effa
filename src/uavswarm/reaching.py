"""Sliding-mode reaching laws ``ṡ = R(s)`` (theory.md §4, Eqs. 19-26), element-wise on any shape.

Each law is registered in :data:`reaching_laws` with a pydantic model of its parameters (the
constraints there are what the config validates, once, at the edge).  A stateful law
(super-twisting) returns ``(rate, state_rate)`` and takes its state ``w`` as first keyword.

Add a law::

    class MyParams(LawParams):
        eps: float = Field(1.0, gt=0)

    @reaching_laws.register("mine", params=MyParams)
    def mine(s, *, eps):
        \"\"\"ds/dt = -eps * tanh(s)\"\"\"
        return -eps * np.tanh(s)
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from uavswarm.registry import Registry

Array = np.ndarray


class LawParams(BaseModel):
    """Base class of reaching-law parameters: unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class ReachingLaw:
    """A registered law: its function, its parameter model and whether it has state."""

    name: str
    fn: Callable[..., Any]
    params: type[LawParams]
    stateful: bool = False

    def __call__(self, s: Array, **params: float) -> Any:
        return self.fn(s, **params)


def _law(name: str, fn: Callable[..., Any], *, params: type[LawParams], stateful: bool = False
         ) -> ReachingLaw:
    return ReachingLaw(name, fn, params, stateful)


reaching_laws: Registry[ReachingLaw] = Registry("reaching law", make=_law)
"""Reaching laws by name: ``@reaching_laws.register(name, params=Model, stateful=False)``."""


def validate_law(name: str, params: dict[str, Any]) -> LawParams:
    """Validate ``params`` for the law ``name`` (raises ``KeyError`` or ``ValidationError``)."""
    return reaching_laws[name].params(**params)


# ---------------------------------------------------------------- parameter models
class ConstantParams(LawParams):
    eps: float = Field(1.0, gt=0, description="switching gain ε [1/s² per unit s]")


class ExponentialParams(LawParams):
    eps: float = Field(1.0, gt=0, description="switching gain ε")
    k: float = Field(2.0, gt=0, description="proportional gain k [1/s]")


class PowerParams(LawParams):
    k: float = Field(1.0, gt=0, description="gain k")
    alpha: float = Field(0.5, gt=0, lt=1, description="power α in (0, 1)")


class CLRCOParams(LawParams):
    eps: float = Field(1.0, gt=0, description="gain ε")
    k: float = Field(2.0, gt=0, description="proportional gain k [1/s]")
    alpha: float = Field(0.5, gt=0, lt=1, description="power α in (0, 1)")
    delta: float = Field(0.3, gt=0, lt=1, description="far-field divisor δ in (0, 1)")
    beta: float = Field(1.0, gt=0, description="decay rate β of N(s)")


class FallahaParams(LawParams):
    K: float = Field(1.0, gt=0, description="gain K")
    delta: float = Field(0.3, gt=0, lt=1, description="δ_0 in (0, 1)")
    beta: float = Field(1.0, gt=0, description="decay α of N(s) (called β here)")
    p: float = Field(1.0, gt=0, description="exponent p of N(s)")


class SatParams(LawParams):
    eps: float = Field(1.0, gt=0, description="switching gain ε")
    k: float = Field(2.0, gt=0, description="proportional gain k")
    phi: float = Field(0.05, gt=0, description="boundary-layer width Φ")


class SuperTwistingParams(LawParams):
    k1: float = Field(1.5, gt=0, description="gain k_1 on |s|^½ sgn s")
    k2: float = Field(1.1, gt=0, description="gain k_2 of the integral term")


# ---------------------------------------------------------------- laws
@reaching_laws.register("constant", params=ConstantParams)
def constant(s: Array, *, eps: float) -> Array:
    """Constant-rate reaching law, Gao & Hung (1993): ``ṡ = -ε sgn s``."""
    return -eps * np.sign(s)


@reaching_laws.register("exponential", params=ExponentialParams)
def exponential(s: Array, *, eps: float, k: float) -> Array:
    """Exponential reaching law, Eq. (20), reconstructed [R-high]: ``ṡ = -ε sgn s - k s``."""
    return -eps * np.sign(s) - k * s


@reaching_laws.register("power", params=PowerParams)
def power(s: Array, *, k: float, alpha: float) -> Array:
    """Power-rate reaching law: ``ṡ = -k |s|^α sgn s``, ``0 < α < 1``."""
    return -k * np.abs(s) ** alpha * np.sign(s)


def clrco_divisor(s: float | Array, delta: float, beta: float) -> float | Array:
    """Auxiliary function of CL-RCO, Eq. (26), reconstructed [R-med]:
    ``N(s) = δ + (1 - δ) exp(-β |s|)``."""
    return delta + (1.0 - delta) * np.exp(-beta * np.abs(s))


@reaching_laws.register("clrco", params=CLRCOParams)
def clrco(s: Array, *, eps: float, k: float, alpha: float, delta: float, beta: float) -> Array:
    """CL-RCO reaching law, Eqs. (25)-(26), reconstructed [R-med]:

        ṡ = -(ε / N(s)) |s|^α sgn(s) - k s,   N(s) = δ + (1 - δ) exp(-β |s|),
        with ε, k, β > 0 and α, δ in (0, 1).
    """
    n = clrco_divisor(s, delta, beta)
    return -(eps / n) * np.abs(s) ** alpha * np.sign(s) - k * s


@reaching_laws.register("fallaha", params=FallahaParams)
def fallaha(s: Array, *, K: float, delta: float, beta: float, p: float) -> Array:
    """Fallaha et al. (2011) baseline: ``ṡ = -(K / N(s)) sgn s``,
    ``N(s) = δ_0 + (1 - δ_0) exp(-β |s|^p)``."""
    n = delta + (1.0 - delta) * np.exp(-beta * np.abs(s) ** p)
    return -(K / n) * np.sign(s)


@reaching_laws.register("sat", params=SatParams)
def sat(s: Array, *, eps: float, k: float, phi: float) -> Array:
    """Boundary-layer law (Slotine & Li 1991) baseline: ``ṡ = -ε sat(s/Φ) - k s``."""
    return -eps * np.clip(s / phi, -1.0, 1.0) - k * s


@reaching_laws.register("super_twisting", params=SuperTwistingParams, stateful=True)
def super_twisting(s: Array, *, w: Array, k1: float, k2: float) -> tuple[Array, Array]:
    """Super-twisting (Levant 1993) baseline, with state ``w``:
    ``ṡ = -k_1 |s|^½ sgn s + w``, ``ẇ = -k_2 sgn s``.  Returns ``(ṡ, ẇ)``."""
    return -k1 * np.sqrt(np.abs(s)) * np.sign(s) + w, -k2 * np.sign(s)


# ---------------------------------------------------------------- reaching times and bands
def reaching_time(name: str, s0: float, **p: float) -> float:
    """Continuous-time reaching time ``t_r = ∫_0^{|s0|} dσ / |R(σ)|`` from ``s(0) = s0``
    (``docs/theory.md``, "Reaching laws").

    Closed forms for constant, exponential and power; ``clrco`` and ``fallaha`` by quadrature
    of the exact integral (for ``clrco`` the closed form :func:`clrco_reaching_bound` is exact
    only at ``δ = 1`` and an upper bound below).
    """
    from scipy import integrate  # lazy: scipy.integrate costs ~0.3 s of import

    a = abs(float(s0))
    if name == "constant":
        return a / p["eps"]
    if name == "exponential":
        return float(np.log((p["k"] * a + p["eps"]) / p["eps"]) / p["k"])
    if name == "power":
        return a ** (1 - p["alpha"]) / (p["k"] * (1 - p["alpha"]))
    if name == "clrco":
        if a == 0.0:
            return 0.0
        eps, k, al = p["eps"], p["k"], p["alpha"]
        # substitute σ = u^{1/(1-α)}: the integrand dσ/(ε σ^α / N + kσ) becomes smooth in u
        q = 1.0 / (1.0 - al)

        def f(u: float) -> float:
            sig = u**q
            return q / (eps / clrco_divisor(sig, p["delta"], p["beta"]) + k * sig ** (1 - al))

        return float(integrate.quad(f, 0.0, a ** (1 - al), epsabs=0.0, epsrel=1e-12,
                                    limit=200)[0])
    if name == "fallaha":
        def n_f(x: float) -> float:
            return p["delta"] + (1 - p["delta"]) * np.exp(-p["beta"] * x ** p["p"])

        return float(integrate.quad(n_f, 0.0, a)[0] / p["K"])
    raise KeyError(f"no reaching time for {name!r}")


def clrco_reaching_bound(s0: float, *, eps: float, k: float, alpha: float, **_: float) -> float:
    """Closed-form CL-RCO reaching time with ``N ≡ 1`` (``δ = 1``):
    ``t̄_r = ln(1 + k|s0|^{1-α}/ε) / (k(1-α))``; an upper bound of :func:`reaching_time` for
    ``δ < 1`` since ``N(s) ≤ 1``."""
    return float(np.log1p(k * abs(float(s0)) ** (1 - alpha) / eps) / (k * (1 - alpha)))


def residual_band(name: str, T: float, c: float = 0.0, **p: float) -> float:
    """Amplitude ``b`` of the symmetric 2-cycle ``s_k = ±b`` of the sampled loop with period
    ``T`` (``docs/theory.md``, "Residual band of the sampled loop").

    ``c = 0``: the scalar law under zero-order hold, ``s_{k+1} = s_k + T R(s_k)``.  ``c > 0``:
    the desired-position SMC on a double integrator under zero-order hold (``a = p̈_r - cė +
    R(s)`` held over ``T``, ``s = ce + ė``); the cycle has ``e = 0``, ``ė = ±b`` and solves
    ``b (2 - (k + c) T) = T |R_sw(b)|`` with ``R_sw`` the law's non-linear part:

    * exponential: ``b = εT / (2 - (k + c) T)``;
    * CL-RCO: root of ``b (2 - (k + c) T) = (ε / N(b)) T b^α``.
    """
    kc = p["k"] + c
    if kc * T >= 2.0:
        return float("nan")  # the linear part alone is unstable under the hold
    if name == "exponential":
        return float(p["eps"] * T / (2.0 - kc * T))
    if name == "clrco":
        eps, al = p["eps"], p["alpha"]

        def g(b: float) -> float:  # b^{1-α} (2 - (k+c)T) N(b) - εT, increasing in b
            return b ** (1 - al) * (2.0 - kc * T) * clrco_divisor(b, p["delta"], p["beta"]) \
                - eps * T

        hi = (eps * T / ((2.0 - kc * T) * p["delta"])) ** (1 / (1 - al))  # g(hi) ≥ 0
        from scipy.optimize import brentq

        return float(brentq(g, 0.0, hi * (1 + 1e-12), xtol=1e-300, rtol=1e-15))
    raise KeyError(f"no residual-band formula for {name!r}")
