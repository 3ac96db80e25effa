"""The methods of ``uavswarm compare`` (theory.md §§10-11): the registry :data:`compare_methods`
and its built-in entries.

A method turns a :class:`~uavswarm.studies.compare.scenarios.CompareScenario` into a deep update
of the scenario's config.  Built-ins: the paper's method (cruise with CL-RCO, then the
clustering stage with segmented coefficients, velocity-law form P; on a start near ``p_O`` the
clustering stage alone), the classical baselines of :mod:`uavswarm.control.baselines` with their
tuned defaults (plus APF and Olfati-Saber's Algorithm 2 with the vehicle's limit
``|a| ≤ 5 m/s²``), and the cruise reaching laws of the desired-position SMC.  Every baseline of
:data:`uavswarm.control.baselines.baselines` that has no entry here (a plug-in's) is a method
too, :func:`baseline_method` of its name (see
:func:`uavswarm.studies.compare.selection.method_table`).
A plug-in adds its own with ``compare_methods.register("key", Method("key", ...))``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from uavswarm.config import deep_update
from uavswarm.registry import Registry
from uavswarm.studies.compare.scenarios import CompareScenario

__all__ = ["A_MAX", "WHOLE", "Method", "baseline_method", "baseline_update", "compare_methods"]

A_MAX = 5.0
"""The vehicle's acceleration limit [m/s²] (the cruise stage's ``a_max``), for every method."""

WHOLE = ("travel", "near")
"""The scenario kinds of a method that does the whole job (every scenario but the cruise one)."""


@dataclass(frozen=True)
class Method:
    """One compared method: ``make(scenario)`` is its config update on that scenario; it runs on
    the scenarios whose kind is in ``kinds``.  Register it under its ``key``."""

    key: str
    label: str
    kinds: tuple[str, ...]
    make: Callable[[CompareScenario], dict[str, Any]]
    description: str = ""


compare_methods: Registry[Method] = Registry("compare method")
"""The methods ``uavswarm compare`` offers besides the derived baselines, by key."""


def _paper(s: CompareScenario) -> dict[str, Any]:
    upd: dict[str, Any] = {"stage": "mission" if s.kind == "travel" else "cluster",
                           "cruise": {"law": "clrco"}, "field": {"schedule": "segmented"},
                           "cluster": {"form": "P"}}
    if s.kind == "near" and s.unicycle:  # the clustering stage alone: unicycle plant
        upd = deep_update(upd, s.unicycle)
    return upd


def baseline_update(name: str, params: dict[str, Any] | None = None, **extra: Any
                    ) -> Callable[[CompareScenario], dict[str, Any]]:
    """The config update of the ``baseline`` stage with baseline ``name`` and ``params``
    (``{}``: its tuned defaults), plus the top-level sections ``extra``, on any scenario."""
    def make(s: CompareScenario) -> dict[str, Any]:
        upd: dict[str, Any] = {"stage": "baseline",
                               "baseline": {"name": name, "params": dict(params or {})}}
        upd.update(extra)
        return upd
    return make


def baseline_method(name: str, description: str = "") -> Method:
    """The method of a registered baseline with its defaults, on every whole-job scenario
    (how a plug-in's baseline becomes a compare method without extra code)."""
    return Method(name, name, WHOLE, baseline_update(name),
                  description or f"baseline {name!r} with its default parameters")


def _law(law: str) -> Callable[[CompareScenario], dict[str, Any]]:
    return lambda s: {"stage": "cruise", "cruise": {"law": law}}


for _m in [
    Method("paper", "paper (CL-RCO + segmented)", WHOLE, _paper,
           "cruise (CL-RCO SMC) then clustering (segmented η, rule A, form P); the clustering "
           "stage alone on a start near p_O"),
    Method("apf", "APF, fixed η", WHOLE,
           baseline_update("apf", field={"schedule": "fixed"}),
           "plain APF, Eq. 6, fixed η_0 on the double integrator, damping 0.2"),
    Method("apf_amax5", "APF, fixed η, |a| ≤ 5", WHOLE,
           baseline_update("apf", {"a_max": A_MAX}, field={"schedule": "fixed"}),
           "plain APF with the vehicle's acceleration limit |a| <= 5 m/s²"),
    Method("olfati_saber_1", "Olfati-Saber Alg. 1", WHOLE, baseline_update("olfati_saber_1"),
           "Olfati-Saber (2006) Algorithm 1 (no γ-agent)"),
    Method("olfati_saber_2", "Olfati-Saber Alg. 2", WHOLE, baseline_update("olfati_saber_2"),
           "Olfati-Saber (2006) Algorithm 2, static γ-agent at p_O"),
    Method("olfati_saber_2_amax5", "Olfati-Saber Alg. 2, |a| ≤ 5", WHOLE,
           baseline_update("olfati_saber_2", {"a_max": A_MAX}),
           "Olfati-Saber Algorithm 2 with the vehicle's acceleration limit |a| <= 5 m/s²"),
    Method("boids", "boids + goal", WHOLE, baseline_update("boids"),
           "Reynolds (1987) boids with a goal term at p_O"),
    Method("smc_clrco", "SMC CL-RCO (paper)", ("cruise",), _law("clrco"),
           "cruise SMC, CL-RCO reaching law (the paper's)"),
    Method("smc_exponential", "SMC exponential", ("cruise",), _law("exponential"),
           "cruise SMC, exponential reaching law (Gao & Hung 1993)"),
    Method("smc_sat", "SMC sat (boundary layer)", ("cruise",), _law("sat"),
           "cruise SMC, exponential law with sat(s/Φ), Φ = 0.05 (Slotine & Li 1991)"),
    Method("smc_super_twisting", "SMC super-twisting", ("cruise",), _law("super_twisting"),
           "cruise SMC, super-twisting (Levant 1993), k1 = 1.5, k2 = 1.1"),
]:
    compare_methods.register(_m.key, _m)
del _m
