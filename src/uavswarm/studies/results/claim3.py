"""Claim 3 (paper): the segmented repulsion gain gives a more compact, less oscillating cluster
than the fixed gain.

* :func:`forces_vs_distance` (Fig. 4) and :func:`segment_tables` (Table 2);
* :func:`cluster_runs` -- the cluster stage for each schedule (curves for the figure);
* :func:`monte_carlo` and :func:`regime_map` -- through the sweep engine, paired by seed.

"Less oscillating" is measured as oscillation: the RMS about a piecewise-cubic trend on each
run's settled window (``osc_detrended_rms_mean``, :mod:`uavswarm.sim.summary`), with the direction
reversals and the drift (net displacement, the end of the approach) reported beside it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.config import PRESETS, Scenario, load_scenario
from uavswarm.fields import khatib_f, make_schedule
from uavswarm.stats import mean_ci, paired
from uavswarm.studies.results.common import (
    SCHEDULES,
    Profile,
    by_seed,
    compactness,
    run_preset,
    run_sweep_df,
    sweep_toml,
)
from uavswarm.studies.results.verdicts import grade_claim3_cell

CLUSTER_METRICS = ("final_C", "final_C_bar", "osc_detrended_rms_mean", "osc_reversal_rate",
                   "drift_mean", "settled_window", "osc_velocity_rms_mean", "min_distance",
                   "collision_samples", "settling_time", "time_to_cluster")


def forces_vs_distance(cfg: Scenario | None = None, n: int = 2000) -> dict[str, Any]:
    """Attraction ``k_a d`` and repulsion ``η(d) f(d)`` against distance for each schedule."""
    cfg = cfg or load_scenario(preset="paper-cluster")
    f = cfg.field
    d = np.linspace(f.d_s * 0.9, f.d0 * 1.1, n)
    out: dict[str, Any] = {"d": d, "attraction": f.k_a * d, "repulsion": {}, "eta": {},
                           "spot": {}}
    for name in SCHEDULES:
        sch = make_schedule(name, eta0=f.eta0, d_s=f.d_s, d0=f.d0, n=f.n_segments, rule=f.rule)
        out["eta"][name] = sch(d)
        out["repulsion"][name] = sch(d) * khatib_f(d, f.d0)
        out["spot"][name] = {
            f"F({x:g})": float(sch(np.array([x]))[0] * khatib_f(np.asarray(x), f.d0))
            for x in (0.31, 1.0, 2.0, 2.31, 5.0)}
    out["params"] = {"k_a": f.k_a, "eta0": f.eta0, "d_s": f.d_s, "d0": f.d0}
    return out


def segment_tables() -> dict[str, Any]:
    """The segment table ``(d_lo, d_hi, η)`` of each rule A-D of Eq. 44 (plus fixed and
    continuous) and the schedule/rule every preset uses."""
    cfg = load_scenario(preset="paper-mission")
    f = cfg.field
    rules = {}
    for r in ("A", "B", "C", "D"):
        sch = make_schedule("segmented", eta0=f.eta0, d_s=f.d_s, d0=f.d0, n=f.n_segments,
                            rule=r)
        rules[r] = [{"d_lo": lo, "d_hi": hi, "eta": e1} for lo, hi, e1, _ in sch.table()]
    presets = {}
    for name in PRESETS:
        c = load_scenario(preset=name)
        presets[name] = {"schedule": c.field.schedule, "rule": c.field.rule,
                         "n_segments": c.field.n_segments, "stage": c.stage}
    return {"rules": rules, "presets": presets,
            "fixed": f"eta = {f.eta0:g} on (0, {f.d0:g}]",
            "continuous": f"eta = {f.eta0:g} d / {f.d0:g} on (0, {f.d0:g}]"}


def cluster_runs(prof: Profile, n_sub: int = 4, Tc: float = 0.05,
                 schedules: tuple[str, ...] = SCHEDULES) -> dict[str, Any]:
    """Cluster stage for each schedule (same seeds, same starts): summary metrics per seed
    and seed-mean curves over time."""
    from uavswarm.sim.mission import velocities_of
    from uavswarm.sim.summary import summarize

    seeds = list(range(prof.seeds))
    out: dict[str, Any] = {"schedules": {}}
    for sch in schedules:
        sets = [*prof.base_sets(prof.cluster_duration), f'field.schedule="{sch}"',
                f"time.n_sub={n_sub}", f"time.Tc={Tc}"]
        run = run_preset("paper-cluster", sets, seeds)
        summ = summarize(run)
        res = run.result
        p = res.x[..., :2]
        c, cbar = compactness(p)
        v = velocities_of(run)
        speed = np.sqrt(np.mean(np.sum(v**2, -1), -1))
        out["schedules"][sch] = {
            **{k: np.array([d[k] for d in summ]) for k in CLUSTER_METRICS},
            "t": res.t, "C_t": c.mean(0), "Cbar_t": cbar.mean(0), "speed_t": speed.mean(0),
            "tmin": res.t_samples, "dmin_t": res.min_distance.min(0), "p0": p[0],
        }
    cfg = run.cfg
    out.update(n_agents=cfg.n_agents, duration=cfg.time.duration, d_s=cfg.field.d_s,
               settle_band=cfg.metrics.settle_band, k=cfg.cluster.k, k_a=cfg.field.k_a)
    return out


def _compare(df: Any, where: dict[str, Any]) -> dict[str, Any]:
    """Segmented against fixed at ``where``: the paired C̄, oscillation and drift ratios."""
    get = {s: {m: by_seed(df, {**where, "field.schedule": s}, m)
               for m in ("final_C_bar", "osc_detrended_rms_mean", "drift_mean",
                         "osc_reversal_rate", "settling_time")}
           for s in ("fixed", "segmented")}
    fx, sg = get["fixed"], get["segmented"]
    return {"cbar_ratio": paired(fx["final_C_bar"], sg["final_C_bar"], "ratio"),
            "osc_ratio": paired(fx["osc_detrended_rms_mean"], sg["osc_detrended_rms_mean"],
                                "ratio"),
            "drift_ratio": paired(fx["drift_mean"], sg["drift_mean"], "ratio"),
            "reversal_diff": paired(fx["osc_reversal_rate"], sg["osc_reversal_rate"]),
            "settling_diff": paired(fx["settling_time"], sg["settling_time"])}


def monte_carlo(client: Any, out: Path, prof: Profile) -> dict[str, Any]:
    """Every schedule over ``prof.seeds`` seeds, paired by seed against the fixed one."""
    df = run_sweep_df(client, out, "mc-cluster", sweep_toml(
        "mc-cluster", "paper-cluster", prof.base_sets(prof.cluster_duration),
        {"field.schedule": list(SCHEDULES)}, prof.seeds))
    stats = {s: {m: mean_ci(by_seed(df, {"field.schedule": s}, m)) for m in CLUSTER_METRICS}
             for s in SCHEDULES}
    paired_ = {"segmented": _compare(df, {})}
    return {"schedules": stats, "paired": paired_}


def regime_map(client: Any, out: Path, prof: Profile) -> dict[str, Any]:
    """Tc × cluster gain k, fixed against segmented, each cell graded like the paper point."""
    df = run_sweep_df(client, out, "map-claim3", sweep_toml(
        "map-claim3", "paper-cluster", prof.base_sets(prof.map_cluster_duration),
        {"time.Tc": [float(x) for x in prof.map3_tc], "cluster.k": [float(k) for k in prof.map3_k],
         "field.schedule": ["fixed", "segmented"]}, prof.map_seeds))
    shape = (len(prof.map3_tc), len(prof.map3_k))
    cb, osc, n_settled = np.full(shape, np.nan), np.full(shape, np.nan), np.zeros(shape, int)
    grade = np.full(shape, "", dtype=object)
    for i, tc in enumerate(prof.map3_tc):
        for j, k in enumerate(prof.map3_k):
            r = _compare(df, {"time.Tc": float(tc), "cluster.k": float(k)})
            cb[i, j], osc[i, j] = r["cbar_ratio"]["mean"], r["osc_ratio"]["mean"]
            n_settled[i, j] = r["osc_ratio"]["n"]
            grade[i, j] = grade_claim3_cell(r["cbar_ratio"], r["osc_ratio"])
    return {"x": "k", "y": "Tc", "xs": prof.map3_k, "ys": prof.map3_tc,
            "cbar_ratio": cb, "osc_ratio": osc, "n_settled": n_settled, "grade": grade,
            "seeds": prof.map_seeds}
