"""The steps of the results pipeline, in the order :func:`~uavswarm.studies.results.pipeline.
run_all` runs them: each is a function of a :class:`RunState` that runs one experiment and adds
its numbers to ``state.summary`` and its figure to ``state.figs``.  :data:`STEPS` names them
(the names are the progress bar's and ``summary.json``'s ``meta.step_seconds`` keys)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uavswarm.stats import mean_ci
from uavswarm.studies.results import claim1, claim2, claim3, claim4
from uavswarm.studies.results import plots as P
from uavswarm.studies.results.common import Profile
from uavswarm.studies.results.convergence import dt_convergence

__all__ = ["DEFAULT_WORKERS", "STEPS", "RunState", "strip"]

DEFAULT_WORKERS = 2
"""Dask worker processes when ``workers`` is not given."""


def strip(d: dict[str, Any], drop: tuple[str, ...]) -> dict[str, Any]:
    """``d`` without the keys ``drop`` (the bulky arrays ``summary.json`` does not keep)."""
    return {k: v for k, v in d.items() if k not in drop}


@dataclass
class RunState:
    """What the steps share: the profile, the output directory, the worker count, the summary
    and figures written so far, and the Dask client (opened by a step, closed by ``run_all``)."""

    prof: Profile
    out: Path
    workers: int | None
    summary: dict[str, Any]
    figs: dict[str, str] = field(default_factory=dict)
    ctx: Any = None
    client: Any = None

    @property
    def sweeps(self) -> Path:
        """Where the sweeps write their results."""
        return self.out / "sweeps"

    def close(self) -> None:
        """Close the Dask client if a step opened it."""
        if self.ctx is not None:
            self.ctx.__exit__(None, None, None)


def fig4(r: RunState) -> None:
    """Fig. 4: the forces against distance."""
    f = claim3.forces_vs_distance()
    r.summary["fig4"] = {"spot": f["spot"], "params": f["params"]}
    r.figs["fig4"] = P.save_fig(P.plot_fig4(f), r.out / "fig4_forces.png")


def fig5(r: RunState) -> None:
    """Fig. 5: the reaching laws, sampled and continuous."""
    f = claim1.reaching_comparison()
    cont = claim1.continuous_reaching(r.prof.fig5_s0)
    r.summary["fig5"] = {"s0": f["s0"], "Tc": f["Tc"], "s_band": f["s_band"],
                         "continuous": cont,
                         "laws": {k: strip(v, ("s", "s_sampled")) for k, v in f["laws"].items()}}
    r.figs["fig5"] = P.save_fig(P.plot_fig5(f, cont), r.out / "fig5_reaching.png")


def table2(r: RunState) -> None:
    """Table 2: the segment tables."""
    r.summary["table2"] = claim3.segment_tables()


def prop1_linear(r: RunState) -> None:
    """Proposition 1 (a): the linear modes per schedule and the kick's linear check."""
    lin = {sch: claim2.prop1_linear(sch, seed=0, n_agents=r.prof.n_agents)
           for sch in ("fixed", "segmented")}
    r.summary.setdefault("prop1", {})["linear"] = {
        k: strip(v, ("radius", "participation", "participation_slowest", "eigenvalues"))
        for k, v in lin.items()}
    r.summary["prop1"]["kick_linear_check"] = claim2.kick_linear_check("fixed", r.prof)
    r.figs["prop1_linear"] = P.save_fig(P.plot_prop1_linear(lin), r.out / "prop1_linear.png")


def open_cluster(r: RunState) -> None:
    """The local Dask cluster the remaining steps share."""
    from uavswarm.sweep.run import open_client

    r.ctx = open_client(workers=r.workers if r.workers is not None else DEFAULT_WORKERS)
    r.client = r.ctx.__enter__()


def prop1_kick(r: RunState) -> None:
    """Proposition 1 (b): the kick simulations."""
    kick = claim2.prop1_kick(r.client, r.prof)
    r.summary.setdefault("prop1", {})["kick"] = strip(kick, ("raw",))
    r.figs["prop1_kick"] = P.save_fig(P.plot_prop1_kick(kick), r.out / "prop1_kick.png")


def cruise_runs(r: RunState) -> None:
    """The cruise stage runs and their chattering summary (second half)."""
    cr = claim1.cruise_runs(r.prof)
    r.summary["chattering"] = claim1.chattering_summary(cr, r.prof.cruise_duration / 2)
    r.figs["cruise"] = P.save_fig(P.plot_cruise(cr), r.out / "cruise.png")


def cluster_runs(r: RunState) -> None:
    """The cluster stage runs: mean and interval of each metric per schedule."""
    cl = claim3.cluster_runs(r.prof)
    r.summary["cluster"] = {sch: {m: mean_ci(v[m]) for m in claim3.CLUSTER_METRICS}
                            for sch, v in cl["schedules"].items()}
    r.figs["cluster"] = P.save_fig(P.plot_cluster(cl), r.out / "cluster.png")


def mission_runs(r: RunState) -> None:
    """The mission runs: seed 0's switch time, the cluster radius and ``d_s``."""
    ms = claim4.mission_runs(r.prof)
    r.summary["mission"] = {"switch_time_seed0": float(ms["switch_time"][0]),
                            "cluster_radius": ms["cluster_radius"], "d_s": ms["d_s"]}
    r.figs["mission"] = P.save_fig(P.plot_mission(ms), r.out / "mission.png")


def monte_carlo(r: RunState) -> None:
    """The Monte-Carlo sweeps of claims 1, 3 and 4."""
    c = r.client
    r.summary["monte_carlo"] = {"cruise": claim1.monte_carlo(c, r.sweeps, r.prof),
                                "cluster": claim3.monte_carlo(c, r.sweeps, r.prof),
                                "mission": claim4.monte_carlo(c, r.sweeps, r.prof)}


def regime_maps(r: RunState) -> None:
    """The regime-map sweeps of every claim."""
    c = r.client
    maps = {"claim1": claim1.regime_map(c, r.sweeps, r.prof),
            "claim2": claim2.regime_map(c, r.prof),
            "claim3": claim3.regime_map(c, r.sweeps, r.prof),
            "claim4": claim4.regime_map(c, r.sweeps, r.prof,
                                        r.summary["mission"]["cluster_radius"])}
    r.summary["maps"] = maps
    r.figs["maps"] = P.save_fig(P.plot_maps(maps), r.out / "regime_maps.png")


def dt_check(r: RunState) -> None:
    """The step-size convergence check, when the profile asks for it."""
    if r.prof.dt_check:
        r.summary["dt_convergence"] = dt_convergence(r.prof)


STEPS: tuple[tuple[str, Callable[[RunState], None]], ...] = (
    ("Fig. 4 forces", fig4),
    ("Fig. 5 reaching laws", fig5),
    ("Table 2", table2),
    ("Prop. 1 (a) linear modes", prop1_linear),
    ("cluster of Dask workers", open_cluster),
    ("Prop. 1 (b) kick simulations", prop1_kick),
    ("cruise stage runs", cruise_runs),
    ("cluster stage runs", cluster_runs),
    ("mission runs", mission_runs),
    ("Monte-Carlo sweeps", monte_carlo),
    ("regime-map sweeps", regime_maps),
    ("dt convergence", dt_check),
)
"""Every step, by its name, in order."""
