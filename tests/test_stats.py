"""uavswarm.stats: the one Student-t interval every report uses."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sst

import uavswarm.studies.compare
import uavswarm.sweep.run
from uavswarm.stats import decide, mean_ci, paired, t975


def test_mean_ci_is_student_t() -> None:
    x = np.array([1.0, 2.0, 4.0])
    r = mean_ci(x)
    lo, hi = sst.t.interval(0.95, 2, loc=x.mean(), scale=sst.sem(x))
    assert (r["lo"], r["hi"]) == pytest.approx((lo, hi))
    assert t975(3) == pytest.approx(4.302653, rel=1e-6)
    assert np.isnan(mean_ci([1.0])["lo"]) and mean_ci([np.nan, 2.0])["n"] == 1


def test_cli_metrics_interval_uses_student_t() -> None:
    """Defect: `uavswarm run` wrote mean ± 1.96 s/√n (0.46× too narrow at 3 seeds)."""
    from uavswarm.sim.summary import aggregate as _aggregate  # what `uavswarm run` calls

    rows = [{"seed": float(i), "m": v} for i, v in enumerate([1.0, 2.0, 4.0])]
    agg = _aggregate(rows)
    r = mean_ci([1.0, 2.0, 4.0])
    assert agg["ci95"]["m"] == pytest.approx([r["lo"], r["hi"]])


def test_one_quantile_function() -> None:
    """Defect: `_t975` was implemented three times (figures, compare, sweep)."""
    assert not hasattr(uavswarm.studies.compare, "_t975")
    assert not hasattr(uavswarm.sweep.run, "_t975")


def test_paired_and_decide() -> None:
    a = np.array([1.0, 2.0, 4.0, 8.0])
    assert paired(a, 2 * a, "ratio")["lo"] == pytest.approx(2.0)
    assert decide({"lo": 0.2, "hi": 0.8}, 1.0, "below") == "yes"
    assert decide({"lo": 1.2, "hi": 1.8}, 1.0, "below") == "no"
    assert decide({"lo": 0.8, "hi": 1.2}, 1.0, "below") == "undecided"
    assert decide({"lo": float("nan"), "hi": 1.0}, 1.0, "above") == "undecided"
    assert decide({"lo": 1.3, "hi": 2.0}, 1.2, "above") == "yes"
