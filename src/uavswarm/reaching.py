"""Sliding-mode reaching laws ``ṡ = R(s)`` (SPEC §2, Eqs. 19-26), element-wise on any shape.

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
from scipy import integrate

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


class _LawRegistry:
    def __init__(self) -> None:
        self._laws: dict[str, ReachingLaw] = {}

    def register(self, name: str, *, params: type[LawParams], stateful: bool = False
                 ) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
        def deco(fn: Callable[..., Any]) -> Callable[..., Any]:
            if name in self._laws:
                raise ValueError(f"reaching law {name!r} is already registered")
            self._laws[name] = ReachingLaw(name, fn, params, stateful)
            return fn

        return deco

    def __getitem__(self, name: str) -> ReachingLaw:
        try:
            return self._laws[name]
        except KeyError:
            raise KeyError(f"unknown reaching law {name!r}; available: "
                           f"{', '.join(sorted(self._laws))}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._laws

    def names(self) -> list[str]:
        return sorted(self._laws)


reaching_laws = _LawRegistry()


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


def clrco_divisor(s: Array, delta: float, beta: float) -> Array:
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


# ---------------------------------------------------------------- closed forms (SPEC §2 table)
def reaching_time(name: str, s0: float, **p: float) -> float:
    """Continuous-time reaching time from ``s(0) = s0`` (SPEC §2 table).

    ``clrco`` returns the closed form, exact for ``δ = 1`` and an upper bound for ``δ < 1``;
    ``fallaha`` integrates ``(1/K)∫_0^{|s0|} N`` numerically.
    """
    a = abs(float(s0))
    if name == "constant":
        return a / p["eps"]
    if name == "exponential":
        return float(np.log((p["k"] * a + p["eps"]) / p["eps"]) / p["k"])
    if name == "power":
        return a ** (1 - p["alpha"]) / (p["k"] * (1 - p["alpha"]))
    if name == "clrco":
        al = p["alpha"]
        return float(np.log1p(p["k"] * a ** (1 - al) / p["eps"]) / (p["k"] * (1 - al)))
    if name == "fallaha":
        def n_of(x: float) -> float:
            return p["delta"] + (1 - p["delta"]) * np.exp(-p["beta"] * x ** p["p"])

        return float(integrate.quad(n_of, 0.0, a)[0] / p["K"])
    raise KeyError(f"no closed-form reaching time for {name!r}")


def residual_band(name: str, T: float, **p: float) -> float:
    """Predicted amplitude of the discrete-time residual band with period ``T`` (SPEC §2):
    exponential ``εT/(2 - kT)``, CL-RCO ``(εT/(2 - kT))^{1/(1-α)}`` (2-cycle of the Euler map)."""
    base = p["eps"] * T / (2.0 - p["k"] * T)
    if name == "exponential":
        return float(base)
    if name == "clrco":
        return float(base ** (1.0 / (1.0 - p["alpha"])))
    raise KeyError(f"no residual-band formula for {name!r}")
