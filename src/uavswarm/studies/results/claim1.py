"""Claim 1 (paper): CL-RCO removes the residual chattering of the sampled sliding mode without
slowing the reaching phase.

Experiments (pure functions of their arguments, returning plain numbers and arrays):

* :func:`reaching_comparison` -- Fig. 5: ``s(t)`` of four laws in continuous time (accurate
  ODE integration) and sampled at ``Tc``, reaching times and residual bands;
* :func:`continuous_reaching` -- continuous-time reaching time of CL-RCO against the
  exponential law over ``|s0|`` and the crossover ``|s0|`` where CL-RCO becomes the faster;
* :func:`cruise_runs` -- the cruise stage for each law (signals for the figure, tail metrics);
* :func:`monte_carlo` and :func:`regime_map` -- through the sweep engine, paired by seed.

The reaching comparison of the engine runs uses ``cruise_reaching_time_own``: the time after
which ``max|s|`` stays inside a band both laws can enter (twice the law's own residual band,
at least ``metrics.s_band``; :mod:`uavswarm.sim.summary`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from uavswarm import metrics as M
from uavswarm.reaching import clrco_reaching_bound, reaching_laws, reaching_time, residual_band
from uavswarm.stats import mean_ci, paired
from uavswarm.studies.results.common import (
    CRUISE_LAWS,
    Profile,
    by_seed,
    run_preset,
    run_sweep_df,
    sweep_toml,
)
from uavswarm.studies.results.verdicts import grade_claim1_cell

Array = np.ndarray

FIG5_LAWS: dict[str, dict[str, float]] = {
    "constant": {"eps": 1.0},
    "exponential": {"eps": 1.0, "k": 2.0},
    "power": {"k": 1.0, "alpha": 0.5},
    "clrco": {"eps": 1.0, "k": 2.0, "alpha": 0.5, "delta": 0.3, "beta": 1.0},
}


def band_formula(name: str, T: float, p: dict[str, float], c: float = 0.0) -> float:
    """Predicted residual band (symmetric 2-cycle) of the law ``name`` sampled at ``T``: the
    2-cycle of :func:`uavswarm.reaching.residual_band` for exponential and CL-RCO (``c = 0``:
    the scalar law; ``c > 0``: the double-integrator loop); ``εT/2`` for the constant law (its
    symmetric cycle; the sup of its 2-cycles lies in ``[εT/2, εT]``) and ``(kT/2)^{1/(1-α)}``
    for the power law (*ours*)."""
    if name == "constant":
        return p["eps"] * T / 2.0
    if name == "power":
        return (p["k"] * T / 2.0) ** (1.0 / (1.0 - p["alpha"]))
    return residual_band(name, T, c=c, **p)


def continuous_solution(name: str, s0: float, t: Array, p: dict[str, float]
                        ) -> tuple[Array, float]:
    """``s(t)`` of ``ṡ = R(s)`` on the grid ``t`` (LSODA, ``rtol = 1e-11``), held at 0 after
    the reaching time, and that reaching time: the time to ``|s| = 1e-12 |s0|`` plus the
    exact remainder from there (:func:`uavswarm.reaching.reaching_time`)."""
    fn = reaching_laws[name].fn
    tol = 1e-12 * abs(s0)

    def hit(_t: float, y: Array) -> float:
        return abs(y[0]) - tol

    hit.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(lambda _t, y: fn(y, **p), (0.0, float(t[-1])), [s0], events=hit,
                    rtol=1e-11, atol=1e-14, method="LSODA", dense_output=True)
    t_r = float(sol.t_events[0][0]) + reaching_time(name, tol, **p) if sol.t_events[0].size \
        else float("nan")
    s = np.where(t < (t_r if np.isfinite(t_r) else np.inf),
                 sol.sol(np.minimum(t, sol.t[-1]))[0], 0.0)
    return s, t_r


def reaching_comparison(s0: float = 3.0, Tc: float = 0.05, t_end: float = 6.0,
                        s_band: float = 0.05, n_plot: int = 1201) -> dict[str, Any]:
    """Fig. 5: each law of :data:`FIG5_LAWS` from ``s0``, continuous
    (:func:`continuous_solution`) and sampled at ``Tc`` (the law held over each period: the
    exact discretisation of ``ṡ = R`` under zero-order hold).  Reaching times: exact
    (:func:`~uavswarm.reaching.reaching_time`), integrated, sampled (``|s|`` stays below
    ``s_band``); residual band: measured (``max |s|`` over the last third) against
    :func:`band_formula`."""
    t_c = np.linspace(0.0, t_end, n_plot)
    t_s = np.arange(0.0, t_end + Tc / 2, Tc)
    out: dict[str, Any] = {"t": t_c, "t_sampled": t_s, "s0": s0, "Tc": Tc,
                           "s_band": s_band, "laws": {}}
    tail = t_s >= 2 * t_end / 3
    for nm, p in FIG5_LAWS.items():
        fn = reaching_laws[nm].fn
        s_c, t_r = continuous_solution(nm, s0, t_c, p)
        z = np.empty(t_s.size)
        z[0] = s0
        for i in range(1, t_s.size):
            z[i] = z[i - 1] + Tc * float(fn(np.array(z[i - 1]), **p))
        above = np.flatnonzero(np.abs(z) >= s_band)
        t_samp = float(t_s[above[-1] + 1]) if above.size and above[-1] + 1 < t_s.size else (
            0.0 if not above.size else float("nan"))
        out["laws"][nm] = {
            "params": p, "s": s_c, "s_sampled": z,
            "reaching_time_exact": reaching_time(nm, s0, **p),
            "reaching_time_bound": clrco_reaching_bound(s0, **p) if nm == "clrco" else None,
            "reaching_time_continuous": t_r,
            "reaching_time_sampled_band": t_samp,
            "band_measured": float(np.max(np.abs(z[tail]))),
            "band_formula": band_formula(nm, Tc, p),
        }
    return out


def continuous_reaching(s0s: list[float], p_exp: dict[str, float] | None = None,
                        p_clrco: dict[str, float] | None = None) -> dict[str, Any]:
    """Continuous-time reaching time of the exponential law and CL-RCO over ``|s0|`` and the
    crossover: the ``|s0|`` where the two are equal (root of ``t_CL(s0) - t_exp(s0)``; NaN
    when they do not cross on ``[1e-6, 1e3]``), with which law is faster below it."""
    pe = p_exp or FIG5_LAWS["exponential"]
    pc = p_clrco or FIG5_LAWS["clrco"]
    te = [reaching_time("exponential", s, **pe) for s in s0s]
    tc = [reaching_time("clrco", s, **pc) for s in s0s]

    def gap(s: float) -> float:
        return reaching_time("clrco", s, **pc) - reaching_time("exponential", s, **pe)

    lo, hi = 1e-6, 1e3
    cross = brentq(gap, lo, hi, xtol=1e-12) if gap(lo) * gap(hi) < 0 else float("nan")
    return {"s0": list(s0s), "exponential": te, "clrco": tc,
            "ratio": [b / a for a, b in zip(te, tc, strict=True)],
            "crossover_s0": cross, "clrco_slower_below": bool(gap(lo) > 0),
            "params": {"exponential": pe, "clrco": pc}}


def cruise_tail_metrics(run: Any, tail_start: float) -> dict[str, Array]:
    """Per seed, on ``t >= tail_start``: quasi-sliding band ``max|s|``, TV of ``a_cmd`` per
    second and per UAV, zero crossings of ``s`` per second, HF power of ``a_cmd``."""
    res = run.result
    t = res.t
    s, a = res.signals["s"], res.signals["a_cmd"]
    return {"band": M.quasi_sliding_band(s, t, tail_start),
            "tv_rate": M.total_variation_rate(a, t, tail_start),
            "zero_crossings": M.zero_crossing_rate(s, t, tail_start),
            "hf_power": M.hf_power(a, t, tail_start, run.cfg.metrics.hf_cutoff)[0]}


def cruise_runs(prof: Profile, n_sub: int = 4, Tc: float = 0.05,
                laws: tuple[str, ...] = CRUISE_LAWS) -> dict[str, Any]:
    """Cruise stage for each reaching law, all seeds in one batch per law; tail metrics over
    the second half of the run and seed 0's signals for the figure."""
    from uavswarm.sim.summary import summarize

    seeds = list(range(prof.seeds))
    out: dict[str, Any] = {"laws": {}, "n_sub": n_sub, "Tc": Tc}
    for law in laws:
        sets = [*prof.base_sets(prof.cruise_duration), f'cruise.law="{law}"',
                f"time.n_sub={n_sub}", f"time.Tc={Tc}"]
        run = run_preset("paper-cruise", sets, seeds)
        tm = cruise_tail_metrics(run, prof.cruise_duration / 2)
        summ = summarize(run)
        res = run.result
        out["laws"][law] = {
            **{k: np.asarray(v, float) for k, v in tm.items()},
            "reaching_time": np.array([d["cruise_reaching_time_own"] for d in summ]),
            "reach_band": np.array([d["cruise_reach_band"] for d in summ]),
            "min_distance": np.array([d["min_distance"] for d in summ]),
            "t": res.t, "p0": res.x[0, :, :, :2], "s0": res.signals["s"][0, :, 0, 0],
            "a0": res.signals["a_cmd"][0, :, 0, 0], "s_abs_max": np.nanmax(
                np.abs(res.signals["s"][0]), axis=(-1, -2)),
            "p_o": np.asarray(run.cfg.field.p_o),
            "params": run.cfg.cruise.law_kwargs(), "c": run.cfg.cruise.c,
            "n_agents": run.cfg.n_agents,
        }
    return out


def chattering_summary(cr: dict[str, Any], tail_start: float) -> dict[str, Any]:
    """Seed statistics of :func:`cruise_runs` and the paired CL-RCO/exponential comparison."""
    laws: dict[str, dict[str, Any]] = {}
    for law, r in cr["laws"].items():
        laws[law] = {m: mean_ci(r[m]) for m in ("band", "tv_rate", "zero_crossings",
                                                 "hf_power", "reaching_time", "reach_band")}
        laws[law]["band_median"] = float(np.median(r["band"]))
    e, c = cr["laws"]["exponential"], cr["laws"]["clrco"]
    return {
        "laws": laws, "tail_start": tail_start, "Tc": cr["Tc"], "n_agents": e["n_agents"],
        "params": {"exponential": e["params"], "clrco": c["params"]}, "c": e["c"],
        "band_formula": {k: residual_band(k, cr["Tc"], c=cr["laws"][k]["c"],
                                          **cr["laws"][k]["params"])
                         for k in ("exponential", "clrco")},
        "band_formula_scalar": {k: residual_band(k, cr["Tc"], **cr["laws"][k]["params"])
                                for k in ("exponential", "clrco")},
        "clrco_vs_exponential": {"tv_ratio": paired(e["tv_rate"], c["tv_rate"], "ratio"),
                                 "band_ratio": paired(e["band"], c["band"], "ratio"),
                                 "reaching_diff": paired(e["reaching_time"],
                                                         c["reaching_time"])}}


CRUISE_METRICS = ("cruise_tv_rate", "cruise_reaching_time_own", "cruise_reach_band",
                  "cruise_zero_crossing_rate", "cruise_hf_power", "min_distance",
                  "collision_samples")


def monte_carlo(client: Any, out: Path, prof: Profile) -> dict[str, Any]:
    """Every reaching law over ``prof.seeds`` seeds through the sweep engine, paired by seed
    against the exponential law."""
    df = run_sweep_df(client, out, "mc-cruise", sweep_toml(
        "mc-cruise", "paper-cruise", prof.base_sets(prof.cruise_duration),
        {"cruise.law": list(CRUISE_LAWS)}, prof.seeds))
    vals = {law: {m: by_seed(df, {"cruise.law": law}, m) for m in CRUISE_METRICS}
            for law in CRUISE_LAWS}
    ex = vals["exponential"]
    return {
        "laws": {law: {m: mean_ci(v) for m, v in d.items()} for law, d in vals.items()},
        "paired": {law: {"tv_ratio": paired(ex["cruise_tv_rate"], d["cruise_tv_rate"],
                                            "ratio"),
                         "reaching_diff": paired(ex["cruise_reaching_time_own"],
                                                 d["cruise_reaching_time_own"])}
                   for law, d in vals.items() if law != "exponential"}}


def _eps_of(v: Any) -> float:
    return float((json.loads(v) if isinstance(v, str) else v)["eps"])


def regime_map(client: Any, out: Path, prof: Profile) -> dict[str, Any]:
    """Tc × reaching gain ε (of both laws), exponential against CL-RCO, each cell graded
    with the paper point's statistics
    (:func:`~uavswarm.studies.results.verdicts.grade_claim1_cell`)."""
    eps_dicts = [{"eps": float(e)} for e in prof.map1_eps]
    df = run_sweep_df(client, out, "map-claim1", sweep_toml(
        "map-claim1", "paper-cruise", prof.base_sets(prof.map_cruise_duration),
        {"time.Tc": [float(x) for x in prof.map1_tc], "cruise.law_params": eps_dicts,
         "cruise.law": ["exponential", "clrco"]}, prof.map_seeds))
    df = df.assign(**{"param.eps": df["param.cruise.law_params"].map(_eps_of).astype(float)})
    shape = (len(prof.map1_tc), len(prof.map1_eps))
    tv, slow, slow_hi = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    grade = np.full(shape, "", dtype=object)
    for i, tc in enumerate(prof.map1_tc):
        for j, e in enumerate(prof.map1_eps):
            w = {"time.Tc": float(tc), "eps": float(e)}
            get = {law: {m: by_seed(df, {**w, "cruise.law": law}, m)
                         for m in ("cruise_tv_rate", "cruise_band", "cruise_reaching_time_own")}
                   for law in ("exponential", "clrco")}
            ex, cl = get["exponential"], get["clrco"]
            r = paired(ex["cruise_tv_rate"], cl["cruise_tv_rate"], "ratio")
            b = paired(ex["cruise_band"], cl["cruise_band"], "ratio")
            d = paired(ex["cruise_reaching_time_own"], cl["cruise_reaching_time_own"])
            t_exp = mean_ci(ex["cruise_reaching_time_own"])["mean"]
            tv[i, j] = r["mean"]
            slow[i, j] = d["mean"] / t_exp
            slow_hi[i, j] = d["hi"] / t_exp
            grade[i, j] = grade_claim1_cell(r, b, d, t_exp)
    return {"x": "eps", "y": "Tc", "xs": prof.map1_eps, "ys": prof.map1_tc,
            "tv_ratio": tv, "reach_slowdown": slow, "reach_slowdown_hi": slow_hi,
            "grade": grade, "seeds": prof.map_seeds}
