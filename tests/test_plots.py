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


# ---------------------------------------------------------------- labels, axes, seeds, 3-D
def _run_dataset(*overrides: str, seeds: int = 1) -> xr.Dataset:
    from uavswarm.io.trajectory import to_dataset
    from uavswarm.sim.mission import run_scenario

    cfg = load_scenario(preset="paper-mission", overrides=["n_agents=5", "time.duration=3",
                                                           *overrides])
    return to_dataset(run_scenario(cfg, list(range(seeds))))


def _titles(fig) -> list[str]:
    out = [a.get_title() for a in fig.axes if a.get_title()]
    return out + ([fig._suptitle.get_text()] if fig._suptitle is not None else [])


def test_every_plot_has_axis_labels_with_units() -> None:
    ds = _run_dataset()
    for name, fn in plots.PLOTS.items():
        fig = fn(ds)
        for ax in fig.axes:
            assert ax.get_ylabel(), (name, ax.get_title())
            assert "[" in ax.get_ylabel(), (name, ax.get_ylabel())  # a unit
        bottom = [ax for ax in fig.axes if ax.get_xlabel()]
        assert bottom, name
        assert all("[" in ax.get_xlabel() for ax in bottom), name
        plots.plt.close(fig)


def test_clustering_C_and_C_bar_on_their_own_axes() -> None:
    fig = plots.plot_clustering(_run_dataset())
    assert len(fig.axes) == 2
    top, bottom = fig.axes
    assert top.get_ylabel().startswith("C ") and "bar C" in bottom.get_ylabel()
    assert top.get_position().y0 > bottom.get_position().y1  # stacked, not twinned
    n = 5
    c, c_bar = top.lines[0].get_ydata(), bottom.lines[0].get_ydata()
    np.testing.assert_allclose(c_bar / c, n * (n - 1) / 2)


def test_multi_seed_plots_say_which_seed() -> None:
    ds = _run_dataset(seeds=2)
    for name, fn in plots.PLOTS.items():
        fig = fn(ds)
        assert any("seed 0 (1 of 2 seeds)" in t for t in _titles(fig)), (name, _titles(fig))
        plots.plt.close(fig)
    one = _run_dataset()
    fig = plots.plot_trajectories(one)
    assert not any("seed" in t for t in _titles(fig))


def test_three_d_runs_get_three_d_axes() -> None:
    from uavswarm.io.trajectory import to_dataset
    from uavswarm.sim.mission import run_scenario

    cfg = load_scenario(preset="paper-cruise", overrides=[
        "n_agents=4", "time.duration=2", "dim=3", "field.p_o=[0.0, 0.0, 10.0]",
        "initial.center=[150.0, 0.0, 0.0]"])
    ds = to_dataset(run_scenario(cfg, [0]))
    for fn in (plots.plot_trajectories, plots.plot_overview, plots.PLOTS["formation.png"]):
        fig = fn(ds)
        ax = fig.axes[0]
        assert ax.name == "3d" and ax.get_zlabel() == "z [m]", fn.__name__
        plots.plt.close(fig)


def test_formation_draws_d_s_discs_and_segment_rings() -> None:
    from matplotlib.collections import EllipseCollection
    from matplotlib.patches import Circle

    from uavswarm.viz.formation import segment_edges

    ds = _run_dataset()
    fig = plots.PLOTS["formation.png"](ds)
    ax = fig.axes[0]
    discs = [c for c in ax.collections if isinstance(c, EllipseCollection)]
    assert len(discs) == 1 and len(discs[0].get_offsets()) == 5
    rings = sorted(p.get_radius() for p in ax.patches if isinstance(p, Circle))
    edges = segment_edges(json.loads(ds.attrs["config"]))
    assert len(edges) == 8 and rings == sorted(edges.tolist())
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
