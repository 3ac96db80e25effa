"""uavswarm: simulate and control UAV swarms that cruise to a target and cluster there without
oscillating -- the method of Li, Fu, Gao & Li, "Control of UAV Swarms to Cruise and Cluster While
Considering Rhythmless Coupled Oscillation", Drones 2025, 9(4), 271, with the classical
alternatives to compare it against.

The public API is this package: a script and a plug-in import from ``uavswarm`` only::

    import uavswarm as us

    cfg = us.load_scenario(preset="paper-mission", overrides=["n_agents=10"])
    run = us.run_scenario(cfg, seeds=[0, 1])
    rows = us.summarize(run)          # one dict of metrics per seed
    ds = us.to_dataset(run)           # the record as an xarray Dataset

Extension points: :mod:`uavswarm.registries` holds every registry (``us.registries.plants``,
``.stages``, ``.reaching_laws``, ``.baselines``, ``.metric_functions``, ``.compare_methods``,
...; each ``register(name, obj, **options)``); :func:`register_summary` adds a summary entry.
Base classes and protocols: :class:`Plant`, :class:`PlantBase`, :class:`PlantEntry`,
:class:`Edit`; :class:`Controller`, :class:`ControllerBase`, :class:`StageContext`,
:class:`Stage`, :class:`Mission`; :class:`Baseline`, :class:`BaselineParams`,
:class:`LawParams`, :class:`Strict` (a parameter model); :class:`PairField` (the pair law
handed to a controller); :class:`Context` (what a summary entry reads).

Names are resolved on first use (PEP 562), so ``import uavswarm`` costs nothing and the
layers below never import the edges.  The layers are in docs/architecture.md.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from uavswarm.version import __version__

_WHERE: dict[str, str] = {
    # scenarios
    "Scenario": "uavswarm.config", "ConfigError": "uavswarm.errors",
    "load_scenario": "uavswarm.config", "build_scenario": "uavswarm.config",
    "scenario_model": "uavswarm.config", "apply_overrides": "uavswarm.config",
    "load_plugins": "uavswarm.config.plugins", "PluginError": "uavswarm.config.plugins",
    # running and results
    "run_scenario": "uavswarm.sim.mission", "Run": "uavswarm.sim.mission",
    "plant_of": "uavswarm.sim.mission", "controller_of": "uavswarm.sim.mission",
    "summarize": "uavswarm.sim.summary", "aggregate": "uavswarm.sim.summary",
    "to_dataset": "uavswarm.io.trajectory", "open_trajectory": "uavswarm.io.trajectory",
    # registries: uavswarm.registries.<name> (the names plants/stages are modules here)
    "Registry": "uavswarm.registry", "register_summary": "uavswarm.sim.summary",
    # base classes and protocols
    "Plant": "uavswarm.plants", "PlantBase": "uavswarm.plants", "PlantEntry": "uavswarm.plants",
    "Edit": "uavswarm.plants", "DoubleIntegrator": "uavswarm.plants",
    "Unicycle": "uavswarm.plants", "MissionPlant": "uavswarm.plants",
    "Controller": "uavswarm.control.base", "ControllerBase": "uavswarm.control.base",
    "StageContext": "uavswarm.control.base", "Stage": "uavswarm.stages",
    "Mission": "uavswarm.stages", "StageSpec": "uavswarm.stages",
    "MissionSpec": "uavswarm.stages", "Baseline": "uavswarm.control.baselines",
    "BaselineParams": "uavswarm.control.baselines", "ApfController": "uavswarm.control.apf",
    "LawParams": "uavswarm.reaching", "Strict": "uavswarm.params",
    "PairField": "uavswarm.pairs", "attraction": "uavswarm.fields",
    "Context": "uavswarm.sim.summary", "Metric": "uavswarm.metrics",
    "CompareScenario": "uavswarm.studies.compare", "CompareMetric": "uavswarm.studies.compare",
}

__all__ = [
    "ApfController",
    "Baseline",
    "BaselineParams",
    "CompareMetric",
    "CompareScenario",
    "ConfigError",
    "Context",
    "Controller",
    "ControllerBase",
    "DoubleIntegrator",
    "Edit",
    "LawParams",
    "Metric",
    "Mission",
    "MissionPlant",
    "MissionSpec",
    "PairField",
    "Plant",
    "PlantBase",
    "PlantEntry",
    "PluginError",
    "Registry",
    "Run",
    "Scenario",
    "Stage",
    "StageContext",
    "StageSpec",
    "Strict",
    "Unicycle",
    "__version__",
    "aggregate",
    "apply_overrides",
    "attraction",
    "build_scenario",
    "controller_of",
    "load_plugins",
    "load_scenario",
    "open_trajectory",
    "plant_of",
    "register_summary",
    "registries",
    "run_scenario",
    "scenario_model",
    "summarize",
    "to_dataset",
]


def __getattr__(name: str) -> Any:
    if name == "registries":
        return import_module("uavswarm.registries")
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module 'uavswarm' has no attribute {name!r}")
    value = getattr(import_module(where), name)
    globals()[name] = value  # resolved once
    return value


def __dir__() -> list[str]:
    return __all__


if TYPE_CHECKING:  # what a type checker and an IDE see
    from uavswarm.config import (
        Scenario,
        apply_overrides,
        build_scenario,
        load_scenario,
        scenario_model,
    )
    from uavswarm.config.plugins import PluginError, load_plugins
    from uavswarm.control.apf import ApfController
    from uavswarm.control.base import Controller, ControllerBase, StageContext
    from uavswarm.control.baselines import Baseline, BaselineParams
    from uavswarm.errors import ConfigError
    from uavswarm.fields import attraction
    from uavswarm.io.trajectory import open_trajectory, to_dataset
    from uavswarm.metrics import Metric
    from uavswarm.pairs import PairField
    from uavswarm.plants import (
        DoubleIntegrator,
        Edit,
        MissionPlant,
        Plant,
        PlantBase,
        PlantEntry,
        Unicycle,
    )
    from uavswarm.reaching import LawParams
    from uavswarm.registry import Registry
    from uavswarm.sim.mission import Run, controller_of, plant_of, run_scenario
    from uavswarm.sim.summary import (
        Context,
        aggregate,
        register_summary,
    )
    from uavswarm.stages import Mission, MissionSpec, Stage, StageSpec
    from uavswarm.studies.compare import CompareMetric, CompareScenario
