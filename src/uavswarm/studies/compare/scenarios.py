"""The scenarios of ``uavswarm compare`` (theory.md §14): the registry
:data:`compare_scenarios` and its built-in entries.

A scenario is a deep update of the ``paper-mission`` preset plus its *kind*, which says which
methods run on it: ``"travel"`` (a start far from ``p_O``), ``"near"`` (a start near ``p_O``) or
``"cruise"`` (the cruise stage alone).  A plug-in adds one with
``compare_scenarios.register("key", CompareScenario("key", "what it is", {...}, "near"))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from uavswarm.config import PRESETS
from uavswarm.registry import Registry

__all__ = ["GUST_AGENTS", "KINDS", "CompareScenario", "compare_scenarios", "convergence_radius"]

KINDS = ("travel", "near", "cruise")
"""The scenario kinds: far from ``p_O``, near ``p_O``, the cruise stage alone."""


def convergence_radius(n: int) -> float:
    """'Converged' radius about ``p_O`` for ``n`` UAVs: ``5 sqrt(n)`` m.

    A hexagonal lattice of ``n`` UAVs at spacing ``d`` has radius ``≈ d sqrt(n √3 / (2π))
    ≈ 0.525 d sqrt(n)``; the widest design spacing of the compared methods is Olfati-Saber's
    ``d = 7`` m (radius ``≈ 3.7 sqrt(n)``), so ``5 sqrt(n)`` lets every method's own equilibrium
    count as converged with a margin of about 35 % (N = 20: 22.4 m)."""
    return 5.0 * math.sqrt(n)


@dataclass(frozen=True)
class CompareScenario:
    """One compare scenario: ``data`` is a deep update of the ``paper-mission`` preset, ``kind``
    one of :data:`KINDS`; ``unicycle`` replaces parts of ``data`` for a method on the unicycle
    plant (the paper's clustering stage), e.g. a gust as a displacement instead of a velocity
    kick.  Register it under its ``key``."""

    key: str
    description: str
    data: dict[str, Any]
    kind: str
    unicycle: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"compare scenario {self.key!r}: kind {self.kind!r}, allowed "
                             f"{', '.join(KINDS)}")

    @property
    def n_agents(self) -> int:
        """Number of UAVs (the preset's 20 unless ``data`` sets ``n_agents``)."""
        return int(self.data.get("n_agents", 20))


compare_scenarios: Registry[CompareScenario] = Registry("compare scenario")
"""The scenarios ``uavswarm compare`` offers, by key (built-ins below, plug-ins add theirs)."""

_NO_DIST = {"wind_accel": [0.0, 0.0], "wind_drift": [0.0, 0.0]}
GUST_AGENTS = [0, 1, 2, 3, 4]
"""The UAVs the ``disturbed`` scenario's gust hits."""


def _travel(n: int) -> dict[str, Any]:
    return {"n_agents": n, "time": {"duration": 100.0},
            "metrics": {"cluster_radius": convergence_radius(n)}, "disturbance": _NO_DIST}


for _s in [
    CompareScenario(
        "mission", "paper mission, N = 20: 60 m square 150 m from p_O, 100 s (theory.md §14)",
        _travel(20), "travel"),
    CompareScenario(
        "mission_n10", "paper mission with N = 10", _travel(10), "travel"),
    CompareScenario(
        "mission_n50", "paper mission with N = 50", _travel(50), "travel"),
    CompareScenario(
        "cluster_start", "paper-cluster start: 30 m square about p_O, at rest, 60 s, N = 20",
        {"initial": dict(PRESETS["paper-cluster"]["initial"]), "time": {"duration": 60.0},
         "metrics": {"cluster_radius": convergence_radius(20)}, "disturbance": _NO_DIST},
        "near"),
    CompareScenario(
        "disturbed", "compact start (14 m square about p_O, at rest), 60 s, N = 20; wind, "
        "noise and a gust on 5 UAVs at t = 30 s (2 m/s impulse; 1 m kick on the unicycle)",
        {"initial": {"center": [0.0, 0.0], "side": 14.0, "speed": 0.0, "heading": "random"},
         "time": {"duration": 60.0},
         "metrics": {"cluster_radius": convergence_radius(20)},
         "disturbance": {"wind_accel": [0.05, 0.0], "wind_drift": [0.1, 0.0],
                         "accel_noise_std": 0.2, "drift_noise_std": 0.1,
                         "position_noise_std": 0.05,
                         "gusts": [{"t": 30.0, "dv": [2.0, 0.0], "agents": GUST_AGENTS}]}},
        "near",
        # the unicycle has no velocity state (its speed is commanded): the same gust acts on
        # it as a displacement, about what 2 m/s does in the 0.5 s before the loop reacts
        unicycle={"disturbance": {"gusts": [{"t": 30.0, "dp": [1.0, 0.0],
                                             "agents": GUST_AGENTS}]}}),
    CompareScenario(
        "cruise", "cruise stage alone (paper-cruise): N = 20 from 150 m, 60 s; the SMC "
        "reaching laws", {"stage": "cruise", "time": {"duration": 60.0},
                          "metrics": {"cluster_radius": convergence_radius(20)},
                          "disturbance": _NO_DIST}, "cruise"),
]:
    compare_scenarios.register(_s.key, _s)
del _s
