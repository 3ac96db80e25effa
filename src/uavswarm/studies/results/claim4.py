"""Claim 4 (*ours*: the paper describes the two-stage mission; the test and its thresholds are
ours): the cruise -> cluster mission ends in a settled compact cluster without a collision.

* :func:`mission_runs` -- the paper mission, all seeds (seed 0's signals for the figure);
* :func:`monte_carlo` -- the same through the sweep engine;
* :func:`regime_map` -- N × Tc with CL-RCO and with the exponential law side by side, so the
  map shows what the CL-RCO cruise contributes to the mission.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.stats import mean_ci, wilson
from uavswarm.studies.results.common import (
    Profile,
    by_seed,
    compactness,
    run_preset,
    run_sweep_df,
    sweep_toml,
)
from uavswarm.studies.results.verdicts import mission_passes

MISSION_METRICS = ("switch_time", "min_distance", "collision_samples", "final_C_bar",
                   "final_max_radius", "osc_detrended_rms_mean", "osc_reversal_rate",
                   "drift_mean", "settled_window", "time_to_cluster", "settling_time",
                   "cruise_tv_rate", "cruise_reaching_time_own")
MAP4_LAWS = ("clrco", "exponential")


def mission_runs(prof: Profile) -> dict[str, Any]:
    """The paper mission (cruise with CL-RCO, cluster with segmented rule A), all seeds."""
    from uavswarm.sim.mission import velocities_of
    from uavswarm.sim.summary import summarize

    seeds = list(range(prof.seeds))
    run = run_preset("paper-mission", prof.base_sets(prof.mission_duration), seeds)
    summ = summarize(run)
    res = run.result
    p = res.x[..., :2]
    _, cbar = compactness(p)
    v = velocities_of(run)
    cfg = run.cfg
    return {**{k: np.array([d[k] for d in summ]) for k in MISSION_METRICS},
            "t": res.t, "p0": p[0], "stage0": res.signals["stage"][0],
            "cbar0": cbar[0], "tmin": res.t_samples, "dmin0": res.min_distance[0],
            "speed0": np.sqrt(np.mean(np.sum(v[0] ** 2, -1), -1)),
            "d_s": cfg.field.d_s, "cluster_radius": cfg.metrics.cluster_radius,
            "p_o": np.asarray(cfg.field.p_o), "n_agents": cfg.n_agents,
            "duration": cfg.time.duration, "switch": cfg.mission.switch,
            "r_switch": cfg.r_switch, "cruise_law": cfg.cruise.law,
            "schedule": cfg.field.schedule, "rule": cfg.field.rule}


def monte_carlo(client: Any, out: Path, prof: Profile) -> dict[str, Any]:
    """The paper mission over ``prof.seeds`` seeds through the sweep engine."""
    df = run_sweep_df(client, out, "mc-mission", sweep_toml(
        "mc-mission", "paper-mission", prof.base_sets(prof.mission_duration),
        {"cruise.law": ["clrco"]}, prof.seeds))
    vals = {m: by_seed(df, {}, m) for m in MISSION_METRICS}
    return {"stats": {m: mean_ci(v) for m, v in vals.items()}, "raw": vals}


def regime_map(client: Any, out: Path, prof: Profile, cluster_radius: float
               ) -> dict[str, Any]:
    """N × Tc, CL-RCO and exponential cruise: per cell the fraction of seeds passing the
    three conditions of :func:`~uavswarm.studies.results.verdicts.mission_passes` (Wilson interval);
    a cell holds when every seed passes."""
    sets = [f"time.duration={prof.map_mission_duration}"]
    df = run_sweep_df(client, out, "map-claim4", sweep_toml(
        "map-claim4", "paper-mission", sets,
        {"n_agents": [int(n) for n in prof.map4_n], "time.Tc": [float(x) for x in prof.map4_tc],
         "cruise.law": list(MAP4_LAWS)}, prof.map4_seeds))
    shape = (len(prof.map4_n), len(prof.map4_tc))
    res: dict[str, Any] = {"x": "Tc", "y": "N", "xs": prof.map4_tc, "ys": prof.map4_n,
                           "seeds": prof.map4_seeds, "pass_frac": {}, "grade": {},
                           "min_distance": {}, "osc_rms": {}}
    for law in MAP4_LAWS:
        frac, dmin, osc = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
        grade = np.full(shape, "", dtype=object)
        for i, n in enumerate(prof.map4_n):
            for j, tc in enumerate(prof.map4_tc):
                w = {"n_agents": int(n), "time.Tc": float(tc), "cruise.law": law}
                ok = mission_passes(by_seed(df, w, "collision_samples"),
                                    by_seed(df, w, "final_max_radius"),
                                    by_seed(df, w, "osc_detrended_rms_mean"), cluster_radius)
                wi = wilson(int(ok.sum()), int(ok.size))
                frac[i, j] = wi["p"]
                grade[i, j] = "yes" if ok.all() else "no"
                dmin[i, j] = float(np.min(by_seed(df, w, "min_distance")))
                osc[i, j] = mean_ci(by_seed(df, w, "osc_detrended_rms_mean"))["mean"]
        res["pass_frac"][law], res["grade"][law] = frac, grade
        res["min_distance"][law], res["osc_rms"][law] = dmin, osc
    return res
