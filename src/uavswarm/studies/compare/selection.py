"""What ``uavswarm compare`` runs: the live tables of methods, scenarios and metrics (looked up
when compare runs, after the plug-ins are loaded) and the validated :class:`Selection`.

* :func:`method_table`: :data:`~uavswarm.studies.compare.methods.compare_methods`, then every
  baseline of :data:`uavswarm.control.baselines.baselines` without an entry there, as
  :func:`~uavswarm.studies.compare.methods.baseline_method` of its name;
* :func:`scenario_table`: :data:`~uavswarm.studies.compare.scenarios.compare_scenarios`;
* :func:`metric_table`: :data:`~uavswarm.studies.compare.metrics.compare_metrics`, then every
  metric of :data:`uavswarm.metrics.metric_functions` with a ``summary`` key that has no entry
  there, as :func:`~uavswarm.studies.compare.metrics.summary_metric` (no declared direction).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

from uavswarm.config import ConfigError
from uavswarm.control.baselines import baselines
from uavswarm.errors import MAX_LINE
from uavswarm.metrics import metric_functions
from uavswarm.studies.compare.methods import Method, baseline_method, compare_methods
from uavswarm.studies.compare.metrics import CompareMetric, compare_metrics, summary_metric
from uavswarm.studies.compare.scenarios import CompareScenario, compare_scenarios

__all__ = ["Selection", "catalogue", "method_table", "metric_table", "scenario_table", "select",
           "unknown_name"]


def method_table() -> dict[str, Method]:
    """Every compare method now, by key: the registered ones, then the other baselines."""
    out = dict(compare_methods.items())
    for name, b in baselines.items():
        if name not in out:
            out[name] = baseline_method(name, b.description)
    return out


def scenario_table() -> dict[str, CompareScenario]:
    """Every compare scenario now, by key."""
    return dict(compare_scenarios.items())


def metric_table() -> dict[str, CompareMetric]:
    """Every compare metric now, by key: the registered ones, then the summarised snapshot
    metrics without an entry."""
    out = dict(compare_metrics.items())
    for name, m in metric_functions.items():
        if m.summary is not None and m.summary not in out:
            out[m.summary] = summary_metric(name, m.summary)
    return out


@dataclass(frozen=True)
class Selection:
    """The methods, scenarios (keys, in order), seeds ``0..seeds-1`` and table metrics of one
    comparison; made by :func:`select`."""

    methods: list[str]
    scenarios: list[str]
    seeds: int
    metrics: list[str]

    def runs(self, scenario: str, method: str) -> bool:
        """Whether ``method`` runs on ``scenario`` (the scenario's kind is one of its kinds)."""
        return scenario_table()[scenario].kind in method_table()[method].kinds

    def pairs(self) -> list[tuple[str, str]]:
        """The ``(scenario, method)`` pairs that run, scenario-major."""
        sc, me = scenario_table(), method_table()
        return [(s, m) for s in self.scenarios for m in self.methods
                if sc[s].kind in me[m].kinds]

    def metric_entries(self) -> list[CompareMetric]:
        """The selected metrics' entries, in order."""
        table = metric_table()
        return [table[k] for k in self.metrics]


def unknown_name(option: str, value: str, allowed: list[str], what: str) -> str:
    """The one-line message for an unknown ``value`` of ``option``: the allowed names, the
    closest first; when they do not all fit in :data:`~uavswarm.errors.MAX_LINE` characters, as
    many as fit and how many there are in all (``--list`` shows every one)."""
    head = f"{option} {value!r}: unknown {what}; allowed: "
    full = head + ", ".join(allowed)
    if len(full) <= MAX_LINE:
        return full
    close = difflib.get_close_matches(value, allowed, n=5, cutoff=0.5)
    ordered = close + [a for a in allowed if a not in close]
    tail = f", … ({len(allowed)} in all: uavswarm compare --list)"
    shown: list[str] = []
    for name in ordered:
        if len(head) + len(", ".join([*shown, name])) + len(tail) > MAX_LINE:
            break
        shown.append(name)
    return head + ", ".join(shown) + tail


def _pick(given: list[str] | None, table: dict[str, object], option: str, what: str
          ) -> list[str]:
    """``given`` without repeats (``None`` or empty: all of ``table``), each a key of ``table``;
    else a one-line :class:`ConfigError` naming it and the available keys."""
    keys = list(dict.fromkeys(given)) if given else list(table)
    for k in keys:
        if k not in table:
            raise ConfigError(unknown_name(option, k, list(table), what))
    return keys


def select(methods: list[str] | None = None, scenarios: list[str] | None = None,
           seeds: int = 30, metrics: list[str] | None = None) -> Selection:
    """Validate a selection (``None``: all) against the tables as they are now; raises
    :class:`ConfigError` with one line."""
    methods = _pick(methods, dict(method_table()), "--methods", "method")
    scenarios = _pick(scenarios, dict(scenario_table()), "--scenario", "scenario")
    metrics = _pick(metrics, dict(metric_table()), "--metrics", "metric")
    if seeds < 1:
        raise ConfigError(f"--seeds {seeds}: must be >= 1")
    sel = Selection(methods, scenarios, seeds, metrics)
    if not sel.pairs():
        raise ConfigError(f"no method of {', '.join(methods)} runs on scenario "
                          f"{', '.join(scenarios)} (cruise-law methods smc_* run on 'cruise' "
                          "only; the others on every other scenario)")
    return sel


DIRECTION = {"high": "higher is better", "low": "lower is better", "": "descriptive",
             None: "no direction declared: not ranked"}
"""How :func:`catalogue` states a metric's ``better``."""


def catalogue() -> str:
    """Every registered method (with the scenario kinds it runs on), scenario (with its kind)
    and metric (with its direction) now, one per line under a heading each: what
    ``uavswarm compare --list`` prints."""
    lines = ["methods (--methods):"]
    lines += [f"  {k}  [{', '.join(m.kinds)}] {m.label}: {m.description}"
              for k, m in method_table().items()]
    lines.append("scenarios (--scenario):")
    lines += [f"  {k}  [{s.kind}] {s.description}" for k, s in scenario_table().items()]
    lines.append("metrics (--metrics):")
    lines += [f"  {k}  [{DIRECTION[m.better]}] {m.label}" + (f" [{m.unit}]" if m.unit else "")
              for k, m in metric_table().items()]
    return "\n".join(lines)
