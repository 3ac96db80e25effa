"""Fair comparison of the paper's method with the classical ones (issue 5; theory.md §§10-11, 14).

:func:`run_compare` runs every selected *method* on every selected *scenario* as **one sweep**
on the Dask sweep engine (:mod:`uavswarm.sweep.run`) and writes one table (every selected
metric, mean and 95 % interval over seeds, ``FAIL`` markers) and overlay plots; see
``docs/comparison.md`` for the reasoning.

Methods, scenarios and metrics are registries, open to plug-ins (looked up when compare runs,
after ``--plugin`` is loaded):

* :mod:`~uavswarm.studies.compare.methods` -- :data:`compare_methods`; every baseline of
  :data:`uavswarm.control.baselines.baselines` without an entry there is a method too;
* :mod:`~uavswarm.studies.compare.scenarios` -- :data:`compare_scenarios`;
* :mod:`~uavswarm.studies.compare.metrics` -- :data:`compare_metrics`; every snapshot metric of
  :data:`uavswarm.metrics.metric_functions` with a ``summary`` key is a metric too;
* :mod:`~uavswarm.studies.compare.selection` -- the live tables and the validated selection.

Then :mod:`~uavswarm.studies.compare.cases` (each pair's config, the sweep file),
:mod:`~uavswarm.studies.compare.runs` (running and writing),
:mod:`~uavswarm.studies.compare.analysis` (per-seed rows, failure reasons, the summary table),
:mod:`~uavswarm.studies.compare.ranking` (the winners), :mod:`~uavswarm.studies.compare.markdown`
and :mod:`~uavswarm.studies.compare.plots`.
"""

from __future__ import annotations

from uavswarm.studies.compare.analysis import (
    FAIL,
    SWEEP_DIR,
    analyse,
    failure_reasons,
    summary_table,
    traj_extras,
)
from uavswarm.studies.compare.cases import BASE_PRESET, SEP, build_sweep, case_config, sweep_toml
from uavswarm.studies.compare.markdown import cell, markdown, report_markdown, winner_summary
from uavswarm.studies.compare.methods import (
    A_MAX,
    WHOLE,
    Method,
    baseline_method,
    baseline_update,
    compare_methods,
)
from uavswarm.studies.compare.metrics import CompareMetric, compare_metrics, summary_metric
from uavswarm.studies.compare.plots import plots
from uavswarm.studies.compare.ranking import Winner, winners
from uavswarm.studies.compare.runs import CompareReport, run_compare
from uavswarm.studies.compare.scenarios import (
    CompareScenario,
    compare_scenarios,
    convergence_radius,
)
from uavswarm.studies.compare.selection import (
    Selection,
    catalogue,
    method_table,
    metric_table,
    scenario_table,
    select,
    unknown_name,
)

__all__ = [
    "A_MAX", "BASE_PRESET", "FAIL", "SEP", "SWEEP_DIR", "WHOLE", "CompareMetric",
    "CompareReport", "CompareScenario", "Method", "Selection", "Winner", "analyse",
    "baseline_method", "baseline_update", "build_sweep", "case_config", "catalogue", "cell",
    "compare_methods", "compare_metrics", "compare_scenarios", "convergence_radius",
    "failure_reasons", "markdown", "method_table", "metric_table", "plots", "report_markdown",
    "run_compare", "scenario_table", "select", "summary_metric", "summary_table", "sweep_toml",
    "traj_extras", "unknown_name", "winner_summary", "winners",
]
