"""Every extension point of uavswarm, in one place: ``uavswarm.registries.<name>`` is a
:class:`~uavswarm.registry.Registry` (``register(name, obj, **options)``, ``names()``,
``registry[name]``).

============================  =========================================================
``reaching_laws``             sliding-mode reaching laws (``params=`` a :class:`LawParams`)
``schedules``                 repulsion-coefficient schedules
``backends``                  neighbour backends of the pair field
``plants``                    vehicle models (``params=`` a pydantic model of
                              ``[plant] params``)
``stages``                    stages and missions (:class:`Stage`, :class:`Mission`; a
                              stage's ``params`` model is its scenario table)
``baselines``                 baseline controllers (:class:`Baseline`)
``metric_functions``          snapshot metrics (``of=``, ``summary=``)
``summary_entries``           per-run summary entries (:func:`register_summary`)
``reward_terms``              reinforcement-learning reward terms
``compare_methods``           ``uavswarm compare`` methods (the baselines appear there too)
``compare_metrics``           ``uavswarm compare`` metrics (the metric functions too)
``compare_scenarios``         ``uavswarm compare`` scenarios
============================  =========================================================

They live here, not as ``uavswarm.plants`` / ``uavswarm.stages``, because those names are the
modules that define them.  Names resolve on first use (PEP 562).
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

_WHERE = {
    "reaching_laws": "uavswarm.reaching", "schedules": "uavswarm.fields",
    "backends": "uavswarm.pairs", "plants": "uavswarm.plants", "stages": "uavswarm.stages",
    "baselines": "uavswarm.control.baselines", "metric_functions": "uavswarm.metrics",
    "summary_entries": "uavswarm.sim.summary", "reward_terms": "uavswarm.rewards",
    "compare_methods": "uavswarm.studies.compare", "compare_metrics": "uavswarm.studies.compare",
    "compare_scenarios": "uavswarm.studies.compare",
}

__all__ = ["backends", "baselines", "compare_methods", "compare_metrics", "compare_scenarios",
           "metric_functions", "plants", "reaching_laws", "reward_terms", "schedules", "stages",
           "summary_entries"]


def __getattr__(name: str) -> Any:
    where = _WHERE.get(name)
    if where is None:
        raise AttributeError(f"module 'uavswarm.registries' has no attribute {name!r}; the "
                             f"registries are {', '.join(__all__)}")
    value = getattr(import_module(where), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__


if TYPE_CHECKING:
    from uavswarm.control.baselines import baselines
    from uavswarm.fields import schedules
    from uavswarm.metrics import metric_functions
    from uavswarm.pairs import backends
    from uavswarm.plants import plants
    from uavswarm.reaching import reaching_laws
    from uavswarm.rewards import reward_terms
    from uavswarm.sim.summary import summary_entries
    from uavswarm.stages import stages
    from uavswarm.studies.compare import compare_methods, compare_metrics, compare_scenarios
