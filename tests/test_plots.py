"""Run plots scale to large swarms: a bounded number of drawn paths, and the C/C̄ curves
estimated from a fixed UAV subset (labelled as such) above MAX_EXACT_CLUSTERING UAVs."""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from uavswarm import metrics
from uavswarm.config import load_scenario
from uavswarm.viz import plots


def _dataset(n: int, t: int = 3) -> xr.Dataset:
    rng = np.random.default_rng(0)
    p = rng.uniform(-50, 50, (t, n, 2)) * np.linspace(1.0, 0.5, t)[:, None, None]
    cfg = load_scenario(preset="paper-cluster", overrides=[f"n_agents={n}", "initial.side=1000"])
    return xr.Dataset(
        {"position": (("time", "agent", "axis"), p),
         "min_distance": (("time",), metrics.nearest_neighbour_distance(p).min(axis=-1))},
        coords={"time": np.arange(t) * 0.5},
        attrs={"config": json.dumps(cfg.model_dump(mode="json")), "switch_time": "[]"})


def test_pair_distance_sums_exact_then_estimated() -> None:
    small = _dataset(300)["position"].values
    d, how = plots.pair_distance_sum_curve(small)
    np.testing.assert_allclose(d, metrics.pair_distance_sum(small), rtol=1e-12)
    assert how == ""
    big = _dataset(plots.MAX_EXACT_CLUSTERING + 1500)["position"].values
    d, how = plots.pair_distance_sum_curve(big)
    assert "estimated, 2000 of 3500 UAVs" in how
    np.testing.assert_allclose(d, metrics.pair_distance_sum(big), rtol=0.02)


def test_large_swarm_plots_draw_a_bounded_number_of_paths() -> None:
    n = 3 * plots.MAX_PATHS
    fig = plots.plot_trajectories(_dataset(n))
    ax = fig.axes[0]
    # the drawn paths, plus one Line2D each for the start, end and target markers
    assert len(ax.lines) == plots.MAX_PATHS + 3
    assert f"{plots.MAX_PATHS} paths drawn" in ax.get_title()
    start = ax.lines[plots.MAX_PATHS]
    assert len(start.get_xdata()) == n  # every UAV still marked
    fig = plots.plot_clustering(_dataset(plots.MAX_EXACT_CLUSTERING + 10))
    assert any("estimated" in t.get_text() for t in fig.axes[0].get_legend().get_texts())
