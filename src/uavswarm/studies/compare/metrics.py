"""The metrics of ``uavswarm compare`` (theory.md §11): the registry :data:`compare_metrics` and
its built-in entries.

An entry names a per-seed value: a key of :func:`uavswarm.sim.summary.summarize` (``metrics.json``)
or one of the two the comparison computes from the trajectories (``groups``,
``transit_order_parameter``).  ``better`` says which direction wins: ``"high"``, ``"low"``,
``""`` (descriptive: no winner by design) or ``None`` (not declared: the value is shown, no
winner is picked, and the table says so).  Every metric of
:data:`uavswarm.metrics.metric_functions` with a ``summary`` key that has no entry here is a
compare metric too, with ``better = None`` (see
:func:`uavswarm.studies.compare.selection.metric_table`); a plug-in declares its direction by
registering an entry under the summary key:
``compare_metrics.register("final_x", CompareMetric("final_x", "x (final)", "m", "high"))``.
"""

from __future__ import annotations

from dataclasses import dataclass

from uavswarm.registry import Registry

__all__ = ["BETTER", "CompareMetric", "compare_metrics", "summary_metric"]

BETTER = ("high", "low", "")
"""The declared directions: larger wins, smaller wins, descriptive (no winner)."""


@dataclass(frozen=True)
class CompareMetric:
    """One row of the comparison table: per-seed value ``key``, its ``label`` and ``unit``, and
    which direction is better (one of :data:`BETTER`, or ``None`` when not declared: shown,
    never ranked).  Register it under its ``key``."""

    key: str
    label: str
    unit: str = ""
    better: str | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if self.better is not None and self.better not in BETTER:
            raise ValueError(f"compare metric {self.key!r}: better = {self.better!r}, allowed "
                             "'high', 'low', '' or None")

    @property
    def ranked(self) -> bool:
        """Whether a winner is picked on this metric (a direction is declared)."""
        return bool(self.better)

    def row(self) -> tuple[str, str, str, str]:
        """``(key, label, unit, better)``, ``better`` ``""`` when not declared."""
        return self.key, self.label, self.unit, self.better or ""


compare_metrics: Registry[CompareMetric] = Registry("compare metric")
"""The metrics ``uavswarm compare`` reports besides the derived ones, by key."""


def summary_metric(name: str, summary: str) -> CompareMetric:
    """The compare metric of snapshot metric ``name`` summarised as ``summary`` (its value on
    each seed's final snapshot), with no declared direction."""
    return CompareMetric(summary, summary, "", None,
                         f"metric {name!r} of uavswarm.metrics on the final snapshot")


for _row in [
    ("final_C_bar", "C̄ = 1/mean d_ij (final)", "1/m", "high"),
    ("final_C", "C = 1/Σ d_ij (final)", "1/m", "high"),
    ("min_distance", "min pairwise distance", "m", "high"),
    ("collision_samples", "safety violations (samples d < d_s)", "", "low"),
    ("final_mean_nn_distance", "mean nearest-neighbour distance", "m", ""),
    ("final_cohesion_radius", "cohesion radius", "m", "low"),
    ("final_max_radius", "max distance to p_O (final)", "m", "low"),
    ("groups", "groups at the end (d_0-disk graph)", "", "low"),
    ("final_deviation_energy", "deviation energy (Olfati-Saber)", "m²", "low"),
    ("final_algebraic_connectivity", "algebraic connectivity λ2", "", "high"),
    ("transit_order_parameter", "order parameter (first half, mean)", "", "high"),
    ("time_to_cluster", "time to cluster (within R)", "s", "low"),
    ("settling_time", "settling time (0.5 m band)", "s", "low"),
    ("switch_time", "cruise → cluster switch time", "s", ""),
    ("osc_ptp_max", "oscillation peak-to-peak, max UAV", "m", "low"),
    ("osc_ptp_mean", "oscillation peak-to-peak, mean", "m", "low"),
    ("osc_rms_mean", "oscillation RMS, mean", "m", "low"),
    ("osc_velocity_rms_mean", "velocity RMS (tail), mean", "m/s", "low"),
    ("cruise_reaching_time", "cruise reaching time (|s| band)", "s", "low"),
    ("cruise_tv_rate", "cruise TV(a_cmd)/s", "m/s³", "low"),
    ("cruise_band", "cruise quasi-sliding band sup|s|", "m/s", "low"),
    ("cruise_zero_crossing_rate", "cruise zero crossings of s /s", "1/s", "low"),
    ("cruise_hf_power", "cruise HF power of a_cmd (> 5 Hz)", "(m/s²)²", "low"),
    ("cruise_hf_ratio", "cruise HF power ratio", "", "low"),
]:
    compare_metrics.register(_row[0], CompareMetric(*_row))
del _row
