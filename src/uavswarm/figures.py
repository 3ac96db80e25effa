"""Reproduction of the paper's simulation section: experiments, figures, tables, claim verdicts.

The paper's Section 5 is missing from our copy, so every experiment here is *ours*
(``docs/results.md``).  The module has three layers:

* **experiments** -- pure functions returning plain numbers and arrays (no plotting, no I/O):
  :func:`forces_vs_distance` (Fig. 4), :func:`reaching_comparison` (Fig. 5),
  :func:`segment_tables` (Table 2), :func:`prop1_linear` / :func:`prop1_kick` (Proposition 1),
  :func:`cruise_runs`, :func:`cluster_runs`, :func:`mission_runs`, the Monte-Carlo sweeps
  (:func:`monte_carlo`) and the regime maps (:func:`regime_maps`), run on the Dask sweep
  engine (:mod:`uavswarm.sweep`) where the experiment is a scenario;
* **statistics** -- :func:`mean_ci` and :func:`paired` (differences or log-ratios paired by
  seed, Student-t 95 % interval) and :func:`verdicts` (the four claims, with the thresholds
  stated in :data:`THRESHOLDS`);
* **plotting** -- ``plot_*`` functions taking the experiments' results, and :func:`run_all`,
  which runs everything, writes the PNG files, ``summary.json`` (every number quoted in
  ``docs/results.md``) and ``results.md`` (:func:`render_results`).
"""

from __future__ import annotations

import json
import math
import shutil
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm import metrics as M
from uavswarm.config import PRESETS, Scenario, load_scenario
from uavswarm.fields import (
    khatib_f,
    make_schedule,
    pair_geometry,
)
from uavswarm.reaching import reaching_laws, reaching_time, residual_band

Array = np.ndarray

# --------------------------------------------------------------------------------------------
# Profiles: how big each experiment is
# --------------------------------------------------------------------------------------------


@dataclass
class Profile:
    """Sizes of every experiment (``full``: the documented run; ``quick``; ``tiny``: tests)."""

    name: str = "full"
    seeds: int = 30
    map_seeds: int = 6
    n_agents: int | None = None  # None: the presets' N = 20
    cruise_duration: float = 60.0
    cluster_duration: float = 120.0
    cluster_tail: float = 0.25
    mission_duration: float = 150.0  # the paper-mission preset
    kick_duration: float = 60.0
    kick_std: float = 0.005
    map_cruise_duration: float = 40.0
    map_cluster_duration: float = 90.0
    map1_tc: list[float] = field(default_factory=lambda: [0.01, 0.02, 0.05, 0.1, 0.2])
    map1_eps: list[float] = field(default_factory=lambda: [0.25, 0.5, 1.0, 2.0, 4.0])
    map3_tc: list[float] = field(default_factory=lambda: [0.02, 0.05, 0.1, 0.2])
    map3_k: list[float] = field(default_factory=lambda: [0.5, 1.0, 2.0, 5.0, 10.0])
    map2_damping: list[float] = field(default_factory=lambda: [0.1, 0.25, 0.5, 1.0])
    map2_kick: list[float] = field(default_factory=lambda: [0.005, 0.02, 0.05, 0.2])
    map2_seeds: int = 6
    dt_check: bool = True

    @classmethod
    def make(cls, name: str, seeds: int | None = None) -> Profile:
        if name == "full":
            p = cls()
        elif name == "quick":
            p = cls(name="quick", seeds=4, map_seeds=2, n_agents=10, cruise_duration=30.0,
                    cluster_duration=60.0, mission_duration=60.0, kick_duration=30.0,
                    map_cruise_duration=20.0, map_cluster_duration=40.0,
                    map1_tc=[0.02, 0.1], map1_eps=[0.5, 2.0], map3_tc=[0.05, 0.2],
                    map3_k=[1.0, 5.0], map2_damping=[0.25, 1.0], map2_kick=[0.005, 0.05],
                    map2_seeds=2, dt_check=True)
        elif name == "tiny":
            p = cls(name="tiny", seeds=2, map_seeds=2, n_agents=5, cruise_duration=10.0,
                    cluster_duration=20.0, mission_duration=40.0, kick_duration=10.0,
                    map_cruise_duration=8.0, map_cluster_duration=10.0,
                    map1_tc=[0.05, 0.1], map1_eps=[1.0], map3_tc=[0.1], map3_k=[5.0],
                    map2_damping=[0.5], map2_kick=[0.005], map2_seeds=2, dt_check=False)
        else:
            raise ValueError(f"unknown profile {name!r}; allowed: full, quick, tiny")
        if seeds is not None and name == "full":
            p.seeds = seeds
        return p

    def base_sets(self, duration: float) -> list[str]:
        out = [f"time.duration={duration}"]
        if self.n_agents is not None:
            out.append(f"n_agents={self.n_agents}")
        return out


#: Effect-size thresholds behind each verdict (ours; stated in docs/results.md).
THRESHOLDS: dict[str, float] = {
    # claim 1: CL-RCO/exponential TV-rate ratio must be below this (upper CI bound) ...
    "claim1_tv_ratio": 0.1,
    # ... and the CL-RCO reaching time may exceed the exponential one by at most this fraction
    "claim1_reach_slowdown": 0.10,
    # claim 2: outer/inner amplitude ratio must exceed this (lower CI bound)
    "claim2_ratio": 1.2,
    # claim 3: segmented/fixed C̄ ratio > 1 and oscillation ratio < 1 (CI bounds)
    "claim3_cbar_ratio": 1.0,
    "claim3_osc_ratio": 1.0,
    # claim 4: final oscillation peak-to-peak (mean over UAVs) below this [m]
    "claim4_osc_ptp": 0.5,
}

CRUISE_LAWS = ("exponential", "clrco", "sat", "super_twisting")
SCHEDULES = ("fixed", "segmented", "continuous")


# --------------------------------------------------------------------------------------------
# Statistics
# --------------------------------------------------------------------------------------------
def _t975(n: int) -> float:
    from scipy.stats import t

    return float(t.ppf(0.975, n - 1)) if n > 1 else float("nan")


def mean_ci(x: Any) -> dict[str, float]:
    """Mean and Student-t 95 % interval of the finite values of ``x``."""
    a = np.asarray(x, dtype=float).ravel()
    a = a[np.isfinite(a)]
    n = int(a.size)
    if n == 0:
        return {"n": 0, "mean": float("nan"), "lo": float("nan"), "hi": float("nan")}
    m = float(a.mean())
    if n < 2:
        return {"n": n, "mean": m, "lo": float("nan"), "hi": float("nan")}
    h = _t975(n) * float(a.std(ddof=1)) / math.sqrt(n)
    return {"n": n, "mean": m, "lo": m - h, "hi": m + h}


def paired(a: Any, b: Any, kind: str = "diff") -> dict[str, float]:
    """Paired comparison of ``b`` against ``a`` over seeds (same index = same seed).

    ``kind="diff"``: mean of ``b - a`` with its 95 % interval; ``"ratio"``: geometric-mean
    ratio ``b/a``, i.e. ``exp`` of the mean log-ratio and of its interval."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    if kind == "ratio":
        ok &= (a > 0) & (b > 0)
        r = mean_ci(np.log(b[ok] / a[ok]))
        return {"n": r["n"], "mean": math.exp(r["mean"]) if r["n"] else float("nan"),
                "lo": math.exp(r["lo"]) if math.isfinite(r["lo"]) else float("nan"),
                "hi": math.exp(r["hi"]) if math.isfinite(r["hi"]) else float("nan"),
                "kind": "ratio"}
    r = mean_ci(b[ok] - a[ok])
    return {**r, "kind": "diff"}


def wilson(k: int, n: int) -> dict[str, float]:
    """Wilson 95 % interval of a proportion ``k/n``."""
    if n == 0:
        return {"p": float("nan"), "lo": float("nan"), "hi": float("nan"), "k": k, "n": n}
    z = 1.959964
    p = k / n
    den = 1 + z**2 / n
    c = (p + z**2 / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / den
    return {"p": p, "lo": max(0.0, c - h), "hi": min(1.0, c + h), "k": k, "n": n}


# --------------------------------------------------------------------------------------------
# Fig. 4: forces against distance
# --------------------------------------------------------------------------------------------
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
        out["spot"][name] = {f"F({x:g})": float(sch(np.array([x]))[0] * khatib_f(x, f.d0))
                             for x in (0.31, 1.0, 2.0, 2.31, 5.0)}
    # where attraction (towards p_O, of a UAV at distance d) equals one neighbour's repulsion
    out["params"] = {"k_a": f.k_a, "eta0": f.eta0, "d_s": f.d_s, "d0": f.d0}
    return out


# --------------------------------------------------------------------------------------------
# Fig. 5: reaching laws, continuous time and sampled at Tc
# --------------------------------------------------------------------------------------------
FIG5_LAWS: dict[str, dict[str, float]] = {
    "constant": {"eps": 1.0},
    "exponential": {"eps": 1.0, "k": 2.0},
    "power": {"k": 1.0, "alpha": 0.5},
    "clrco": {"eps": 1.0, "k": 2.0, "alpha": 0.5, "delta": 0.3, "beta": 1.0},
}


def band_formula(name: str, T: float, p: dict[str, float]) -> float:
    """Predicted residual band (2-cycle of the sampled law): SPEC §2 for exponential and
    CL-RCO (:func:`uavswarm.reaching.residual_band`); ours for constant ``εT`` (the sup of
    its 2-cycle lies in ``[εT/2, εT]``) and power
    ``(kT/2)^{1/(1-α)}``."""
    if name == "constant":
        return p["eps"] * T
    if name == "power":
        return (p["k"] * T / 2.0) ** (1.0 / (1.0 - p["alpha"]))
    return residual_band(name, T, **p)


def reaching_comparison(s0: float = 3.0, Tc: float = 0.05, t_end: float = 6.0,
                        dt: float = 1e-4, s_band: float = 0.05) -> dict[str, Any]:
    """``s(t)`` of each law of :data:`FIG5_LAWS` from ``s0``: continuous (Euler, ``dt``, held at
    zero after the first crossing: the ideal sliding motion) and sampled at ``Tc`` (the law held
    over each period: the exact discretisation of ``ṡ = R`` under zero-order hold).  Reaching
    times: closed form, continuous (first ``s = 0``), sampled (``|s|`` stays below ``s_band``);
    residual band: measured (``max |s|`` over the last third) against :func:`band_formula`."""
    names = list(FIG5_LAWS)
    t_c = np.arange(0.0, t_end + dt / 2, dt)
    s = np.full(len(names), float(s0))
    rec = np.empty((t_c.size, len(names)))
    done = np.zeros(len(names), bool)
    t_reach = np.full(len(names), np.nan)
    fns = [reaching_laws[nm] for nm in names]
    for i, tt in enumerate(t_c):
        rec[i] = s
        rate = np.array([fns[j](np.array(s[j]), **FIG5_LAWS[names[j]]) for j in range(len(names))],
                        dtype=float)
        nxt = np.where(done, 0.0, s + dt * rate)
        cross = ~done & (np.sign(nxt) != np.sign(s))
        if cross.any():
            frac = s[cross] / (s[cross] - nxt[cross])
            t_reach[cross] = tt + frac * dt
            nxt[cross] = 0.0
            done |= cross
        s = nxt
    t_s = np.arange(0.0, t_end + Tc / 2, Tc)
    samp = np.empty((t_s.size, len(names)))
    z = np.full(len(names), float(s0))
    for i in range(t_s.size):
        samp[i] = z
        z = z + Tc * np.array([fns[j](np.array(z[j]), **FIG5_LAWS[names[j]])
                               for j in range(len(names))], dtype=float)
    out: dict[str, Any] = {"t": t_c[::50], "t_sampled": t_s, "s0": s0, "Tc": Tc,
                           "s_band": s_band, "laws": {}}
    tail = t_s >= 2 * t_end / 3
    for j, nm in enumerate(names):
        p = FIG5_LAWS[nm]
        st_ = np.abs(samp[:, j])
        above = np.flatnonzero(st_ >= s_band)
        t_samp = float(t_s[above[-1] + 1]) if above.size and above[-1] + 1 < t_s.size else (
            0.0 if not above.size else float("nan"))
        out["laws"][nm] = {
            "params": p,
            "s": rec[::50, j], "s_sampled": samp[:, j],
            "reaching_time_closed_form": reaching_time(nm, s0, **p),
            "reaching_time_continuous": float(t_reach[j]),
            "reaching_time_sampled_band": t_samp,
            "band_measured": float(np.max(st_[tail])),
            "band_formula": band_formula(nm, Tc, p),
        }
    return out


# --------------------------------------------------------------------------------------------
# Table 2
# --------------------------------------------------------------------------------------------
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


# --------------------------------------------------------------------------------------------
# Proposition 1
# --------------------------------------------------------------------------------------------
def prop1_linear(schedule: str, seed: int = 0, n_agents: int | None = None) -> dict[str, Any]:
    """(a) linear modes about a settled equilibrium, the analytic Jacobian against central
    finite differences and the eigenvalues against python-control's ``damp``."""
    from uavswarm import stability as st
    from uavswarm.experiments.prop1 import PAPER_PARAMS, linear_analysis

    prm = None if n_agents is None else {"n_agents": n_agents}
    la = linear_analysis(prm, schedule, seed=seed, n_modes=6)
    p = la["positions"]
    pr = {**PAPER_PARAMS, **(prm or {})}
    sch = make_schedule(schedule, eta0=pr["eta0"], d_s=pr["d_s"], d0=pr["d0"],
                        n=pr["n_segments"], rule=pr["rule"])
    k = st.stiffness_matrix(p, np.asarray(pr["p_o"]), pr["k_a"], sch)
    jfd = st.jacobian_fd(p, np.asarray(pr["p_o"]), pr["k_a"], sch)
    jac_err = float(np.max(np.abs(-k - jfd)) / np.max(np.abs(k)))
    ev = la["eigenvalues"]
    return {
        "schedule": schedule, "seed": seed, "n_agents": int(p.shape[0]),
        "radius": la["radius"], "participation": la["participation"],
        "participation_slowest": la["participation_slowest"],
        "eigenvalues": ev, "least_damped": la["least_damped"],
        "least_damped_zeta": la["least_damped_zeta"], "least_damped_wn": la["least_damped_wn"],
        "n_unstable": la["n_unstable"], "n_underdamped": la["n_underdamped"],
        "max_real": float(np.max(ev.real)),
        "min_zeta": float(np.min(la["least_damped_zeta"])),
        "max_wn": float(np.max(la["wn"])),
        "spearman_participation": la["spearman_participation"][0],
        "spearman_participation_slowest": la["spearman_participation_slowest"][0],
        "n_indefinite_blocks": la["n_indefinite_blocks"],
        "is_minimum": bool(la["equilibrium"]["is_minimum"]),
        "jacobian_fd_rel_err": jac_err,
        "control_pole_mismatch": la["control_pole_mismatch"],
        "edge_clearance": la["equilibrium"]["edge_clearance"],
    }


def _kick_cell(schedule: str, seeds: list[int], params: dict[str, Any], kick_std: float,
               duration: float, Tc: float = 0.05, n_sub: int = 4) -> dict[str, Any]:
    """One call of :func:`~uavswarm.experiments.prop1.kick_experiment` reduced to per-seed
    numbers (picklable; runs on a Dask worker)."""
    from uavswarm.experiments.prop1 import kick_experiment
    from uavswarm.sweep import pin_threads

    pin_threads()
    ke = kick_experiment(schedule, seeds, params=params or None, kick="velocity",
                         kick_std=kick_std, duration=duration, Tc=Tc, n_sub=n_sub,
                         linear_check=False)
    return {"seeds": list(seeds), "ratio_rms": list(ke["ratio"]["rms"]),
            "ratio_peak": list(ke["ratio"]["peak"]), "rho_rms": list(ke["rho"]["rms"]),
            "is_minimum": list(ke["equilibrium_is_minimum"]),
            "min_distance": ke["min_distance"], "violations": ke["safety_violations"],
            "radius": [r.tolist() for r in ke["radius"]],
            "amp_rms": [a.tolist() for a in ke["amp"]["rms"]],
            "ratio_expected": list(ke["ratio_expected"])}


def _merge_cells(cells: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for c in sorted(cells, key=lambda c: c["seeds"][0]):
        for k, v in c.items():
            if isinstance(v, list):
                out.setdefault(k, []).extend(v)
    out["min_distance"] = min(c["min_distance"] for c in cells)
    out["violations"] = sum(c["violations"] for c in cells)
    return out


def prop1_kick(client: Any, prof: Profile) -> dict[str, Any]:
    """(b) settle, kick every UAV with a seeded velocity (std ``prof.kick_std`` m/s), measure
    each UAV's RMS amplitude against its radius; fixed and segmented, paired by seed (same
    start, same kick)."""
    seeds = list(range(prof.seeds))
    params = {} if prof.n_agents is None else {"n_agents": prof.n_agents}
    chunks = [seeds[i::4] for i in range(min(4, len(seeds)))]
    futs = {sch: [client.submit(_kick_cell, sch, ch, params, prof.kick_std,
                                prof.kick_duration, pure=False) for ch in chunks]
            for sch in ("fixed", "segmented")}
    res = {sch: _merge_cells([f.result() for f in fs]) for sch, fs in futs.items()}
    out: dict[str, Any] = {"kick_std": prof.kick_std, "duration": prof.kick_duration,
                           "raw": res}
    for sch, r in res.items():
        out[sch] = {"ratio_rms": paired(np.ones(len(r["ratio_rms"])), r["ratio_rms"], "ratio"),
                    "ratio_peak": paired(np.ones(len(r["ratio_peak"])), r["ratio_peak"],
                                         "ratio"),
                    "rho_rms": mean_ci(r["rho_rms"]),
                    "frac_ratio_above_1": float(np.mean(np.asarray(r["ratio_rms"]) > 1)),
                    "frac_minimum": float(np.mean(r["is_minimum"])),
                    "min_distance": r["min_distance"], "violations": r["violations"],
                    "ratio_expected": paired(np.ones(len(r["ratio_expected"])),
                                             r["ratio_expected"], "ratio")}
    out["segmented_vs_fixed_ratio"] = paired(res["fixed"]["ratio_rms"],
                                             res["segmented"]["ratio_rms"], "ratio")
    mean_amp = {sch: [float(np.mean(a)) for a in r["amp_rms"]] for sch, r in res.items()}
    out["segmented_vs_fixed_amplitude"] = paired(mean_amp["fixed"], mean_amp["segmented"],
                                                 "ratio")
    return out


# --------------------------------------------------------------------------------------------
# Representative runs (signals needed): cruise, cluster, mission
# --------------------------------------------------------------------------------------------
def _run(preset: str, sets: list[str], seeds: list[int]) -> Any:
    from uavswarm.mission import run_scenario

    return run_scenario(load_scenario(preset=preset, overrides=sets), seeds=seeds)


def cruise_tail_metrics(run: Any, tail_start: float) -> dict[str, Array]:
    """Per seed, on ``t >= tail_start``: quasi-sliding band ``max|s|``, TV of ``a_cmd`` per
    second and per UAV, zero crossings of ``s`` per second, HF power of ``a_cmd``."""
    res = run.result
    t = res.t
    s, a = res.signals["s"], res.signals["a_cmd"]
    return {"band": M.quasi_sliding_band(s, t, tail_start),
            "tv_rate": M.total_variation_rate(a, t, tail_start),  # already per UAV
            "zero_crossings": M.zero_crossing_rate(s, t, tail_start),
            "hf_power": M.hf_power(a, t, tail_start, run.cfg.metrics.hf_cutoff)[0]}


def cruise_runs(prof: Profile, n_sub: int = 4, Tc: float = 0.05,
                laws: tuple[str, ...] = CRUISE_LAWS) -> dict[str, Any]:
    """Cruise stage for each reaching law, all seeds in one batch per law; tail metrics over
    the second half of the run and seed 0's signals for the figure."""
    from uavswarm.summary import summarize

    seeds = list(range(prof.seeds))
    out: dict[str, Any] = {"laws": {}, "n_sub": n_sub, "Tc": Tc}
    for law in laws:
        sets = [*prof.base_sets(prof.cruise_duration), f'cruise.law="{law}"',
                f"time.n_sub={n_sub}", f"time.Tc={Tc}"]
        run = _run("paper-cruise", sets, seeds)
        tm = cruise_tail_metrics(run, prof.cruise_duration / 2)
        summ = summarize(run)
        res = run.result
        out["laws"][law] = {
            **{k: np.asarray(v, float) for k, v in tm.items()},
            "reaching_time": np.array([d["cruise_reaching_time"] for d in summ]),
            "min_distance": np.array([d["min_distance"] for d in summ]),
            "t": res.t, "p0": res.x[0, :, :, :2], "s0": res.signals["s"][0, :, 0, 0],
            "a0": res.signals["a_cmd"][0, :, 0, 0], "s_abs_max": np.nanmax(
                np.abs(res.signals["s"][0]), axis=(-1, -2)),
            "p_o": np.asarray(run.cfg.field.p_o),
        }
    return out


def _pair_stats(p: Array) -> tuple[Array, Array]:
    _, d = pair_geometry(p)
    iu = np.triu_indices(p.shape[-2], 1)
    pd_ = d[..., iu[0], iu[1]]
    return 1.0 / pd_.sum(-1), 1.0 / pd_.mean(-1)


def cluster_runs(prof: Profile, n_sub: int = 4, Tc: float = 0.05,
                 schedules: tuple[str, ...] = SCHEDULES) -> dict[str, Any]:
    """Cluster stage for each schedule (same seeds, same starts): summary metrics per seed
    (oscillation over the last ``cluster_tail`` of the run) and seed-mean curves over time."""
    from uavswarm.mission import velocities_of
    from uavswarm.summary import summarize

    seeds = list(range(prof.seeds))
    out: dict[str, Any] = {"schedules": {}}
    for sch in schedules:
        sets = [*prof.base_sets(prof.cluster_duration), f'field.schedule="{sch}"',
                f"metrics.tail_fraction={prof.cluster_tail}", f"time.n_sub={n_sub}",
                f"time.Tc={Tc}"]
        run = _run("paper-cluster", sets, seeds)
        summ = summarize(run)
        res = run.result
        p = res.x[..., :2]
        c, cbar = _pair_stats(p)
        v = velocities_of(run)
        speed = np.sqrt(np.mean(np.sum(v**2, -1), -1))
        keys = ("final_C", "final_C_bar", "osc_ptp_mean", "osc_rms_mean",
                "osc_velocity_rms_mean", "min_distance", "collision_samples", "settling_time",
                "time_to_cluster", "final_mean_nn_distance")
        out["schedules"][sch] = {
            **{k: np.array([d[k] for d in summ]) for k in keys},
            "t": res.t, "C_t": c.mean(0), "Cbar_t": cbar.mean(0), "speed_t": speed.mean(0),
            "tmin": res.t_samples, "dmin_t": res.min_distance.min(0), "p0": p[0],
        }
    return out


def mission_runs(prof: Profile) -> dict[str, Any]:
    """The paper mission (cruise with CL-RCO, cluster with segmented rule A), all seeds."""
    from uavswarm.mission import velocities_of
    from uavswarm.summary import summarize

    seeds = list(range(prof.seeds))
    run = _run("paper-mission", prof.base_sets(prof.mission_duration), seeds)
    summ = summarize(run)
    res = run.result
    p = res.x[..., :2]
    _, cbar = _pair_stats(p)
    v = velocities_of(run)
    keys = ("switch_time", "min_distance", "collision_samples", "final_C", "final_C_bar",
            "final_max_radius", "osc_ptp_mean", "osc_velocity_rms_mean", "time_to_cluster",
            "settling_time", "cruise_tv_rate", "cruise_reaching_time")
    return {**{k: np.array([d[k] for d in summ]) for k in keys},
            "t": res.t, "p0": p[0], "stage0": res.signals["stage"][0],
            "cbar0": cbar[0], "tmin": res.t_samples, "dmin0": res.min_distance[0],
            "speed0": np.sqrt(np.mean(np.sum(v[0] ** 2, -1), -1)),
            "d_s": run.cfg.field.d_s, "cluster_radius": run.cfg.metrics.cluster_radius,
            "p_o": np.asarray(run.cfg.field.p_o)}


# --------------------------------------------------------------------------------------------
# Sweeps (Monte-Carlo and regime maps) on the Dask sweep engine
# --------------------------------------------------------------------------------------------
def _toml_value(v: Any) -> str:
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return json.dumps(v)


def sweep_toml(name: str, preset: str, sets: list[str], grid: dict[str, list[Any]],
               seeds: int) -> str:
    """Text of a sweep file (:mod:`uavswarm.sweep` schema)."""
    lines = [f'name = "{name}"', f"seeds = {seeds}", "", "[base]", f'preset = "{preset}"',
             f"set = {_toml_value(sets)}", "", "[grid]"]
    lines += [f'"{k}" = {_toml_value(v)}' for k, v in grid.items()]
    return "\n".join(lines) + "\n"


def run_sweep_df(client: Any, out: Path, name: str, text: str) -> Any:
    """Run one sweep on ``client`` into ``out/name`` (fresh) and return its results table."""
    from uavswarm.sweep import load_results, parse_sweep, run_sweep

    d = out / name
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    (d / "sweep.toml").write_text(text)
    sw = parse_sweep(text, source=str(d / "sweep.toml"), base_dir=d)
    rep = run_sweep(sw, d, client=client, progress=False)
    if rep.failed:
        df = load_results(d)
        bad = df[df["status"] != "done"]
        raise RuntimeError(f"sweep {name}: {rep.failed} failed cases, first error: "
                           f"{bad['error'].iloc[0]}")
    return load_results(d)


def _by_seed(df: Any, where: dict[str, Any], metric: str) -> Array:
    m = np.ones(len(df), bool)
    for k, v in where.items():
        col = df[f"param.{k}"]
        m &= np.isclose(col.astype(float), v) if isinstance(v, float) else (col == v).to_numpy()
    sub = df[m].sort_values("seed")
    return sub[f"metric.{metric}"].to_numpy(dtype=float), sub["seed"].to_numpy()


def monte_carlo(client: Any, out: Path, prof: Profile) -> dict[str, Any]:
    """Every comparison over ``prof.seeds`` seeds through the sweep engine, paired by seed."""
    res: dict[str, Any] = {}
    # cruise: reaching laws
    df = run_sweep_df(client, out, "mc-cruise", sweep_toml(
        "mc-cruise", "paper-cruise", prof.base_sets(prof.cruise_duration),
        {"cruise.law": list(CRUISE_LAWS)}, prof.seeds))
    cm = ("cruise_tv_rate", "cruise_reaching_time", "cruise_zero_crossing_rate",
          "cruise_hf_power", "min_distance", "collision_samples")
    res["cruise"] = {law: {m: mean_ci(_by_seed(df, {"cruise.law": law}, m)[0]) for m in cm}
                     for law in CRUISE_LAWS}
    ex = {m: _by_seed(df, {"cruise.law": "exponential"}, m)[0] for m in cm}
    res["cruise_paired"] = {
        law: {"tv_ratio": paired(ex["cruise_tv_rate"],
                                 _by_seed(df, {"cruise.law": law}, "cruise_tv_rate")[0],
                                 "ratio"),
              "reaching_diff": paired(ex["cruise_reaching_time"],
                                      _by_seed(df, {"cruise.law": law},
                                               "cruise_reaching_time")[0])}
        for law in CRUISE_LAWS if law != "exponential"}
    # cluster: schedules
    df = run_sweep_df(client, out, "mc-cluster", sweep_toml(
        "mc-cluster", "paper-cluster",
        [*prof.base_sets(prof.cluster_duration), f"metrics.tail_fraction={prof.cluster_tail}"],
        {"field.schedule": list(SCHEDULES)}, prof.seeds))
    km = ("final_C", "final_C_bar", "osc_ptp_mean", "osc_rms_mean", "osc_velocity_rms_mean",
          "min_distance", "collision_samples", "settling_time", "time_to_cluster")
    res["cluster"] = {s: {m: mean_ci(_by_seed(df, {"field.schedule": s}, m)[0]) for m in km}
                      for s in SCHEDULES}
    fx = {m: _by_seed(df, {"field.schedule": "fixed"}, m)[0] for m in km}
    res["cluster_paired"] = {
        s: {"cbar_ratio": paired(fx["final_C_bar"],
                                 _by_seed(df, {"field.schedule": s}, "final_C_bar")[0], "ratio"),
            "osc_ratio": paired(fx["osc_ptp_mean"],
                                _by_seed(df, {"field.schedule": s}, "osc_ptp_mean")[0], "ratio"),
            "osc_v_ratio": paired(fx["osc_velocity_rms_mean"],
                                  _by_seed(df, {"field.schedule": s}, "osc_velocity_rms_mean")[0],
                                  "ratio"),
            "settling_diff": paired(fx["settling_time"],
                                    _by_seed(df, {"field.schedule": s}, "settling_time")[0])}
        for s in SCHEDULES if s != "fixed"}
    # mission
    df = run_sweep_df(client, out, "mc-mission", sweep_toml(
        "mc-mission", "paper-mission", prof.base_sets(prof.mission_duration),
        {"cruise.law": ["clrco"]}, prof.seeds))
    mm = ("switch_time", "min_distance", "collision_samples", "final_C_bar", "final_max_radius",
          "osc_ptp_mean", "osc_velocity_rms_mean", "time_to_cluster", "settling_time")
    vals = {m: _by_seed(df, {}, m)[0] for m in mm}
    res["mission"] = {m: mean_ci(vals[m]) for m in mm}
    res["mission_raw"] = vals
    return res


def regime_maps(client: Any, out: Path, prof: Profile) -> dict[str, Any]:
    """Claims 1-3 as functions of the control period and the main gain (heat maps)."""
    maps: dict[str, Any] = {}
    # claim 1: Tc x reaching gain eps, exponential vs CL-RCO
    eps_dicts = [{"eps": float(e)} for e in prof.map1_eps]
    df = run_sweep_df(client, out, "map-claim1", sweep_toml(
        "map-claim1", "paper-cruise", prof.base_sets(prof.map_cruise_duration),
        {"time.Tc": [float(x) for x in prof.map1_tc], "cruise.law_params": eps_dicts,
         "cruise.law": ["exponential", "clrco"]}, prof.map_seeds))
    lp = df["param.cruise.law_params"].map(lambda s: json.loads(s)["eps"] if isinstance(s, str)
                                           else s["eps"])
    df = df.assign(**{"param.eps": lp.astype(float)})
    tv = np.full((len(prof.map1_tc), len(prof.map1_eps)), np.nan)
    reach = np.full_like(tv, np.nan)
    holds = np.zeros_like(tv, dtype=bool)
    for i, tc in enumerate(prof.map1_tc):
        for j, e in enumerate(prof.map1_eps):
            w = {"time.Tc": float(tc), "eps": float(e)}
            a = _by_seed(df, {**w, "cruise.law": "exponential"}, "cruise_tv_rate")[0]
            b = _by_seed(df, {**w, "cruise.law": "clrco"}, "cruise_tv_rate")[0]
            ra = _by_seed(df, {**w, "cruise.law": "exponential"}, "cruise_reaching_time")[0]
            rb = _by_seed(df, {**w, "cruise.law": "clrco"}, "cruise_reaching_time")[0]
            r = paired(a, b, "ratio")
            tv[i, j] = r["mean"]
            # reaching: a seed whose law never enters the band counts as infinitely slow
            ra_ = np.where(np.isfinite(ra), ra, np.inf)
            rb_ = np.where(np.isfinite(rb), rb, np.inf)
            with np.errstate(invalid="ignore", divide="ignore"):  # inf/inf: the other branch
                slow = np.where(np.isfinite(ra_), rb_ / ra_ - 1,
                                np.where(np.isfinite(rb_), -1, 0))
            reach[i, j] = float(np.mean(slow))
            holds[i, j] = (np.isfinite(r["hi"]) and r["hi"] < THRESHOLDS["claim1_tv_ratio"]
                           and reach[i, j] <= THRESHOLDS["claim1_reach_slowdown"])
    maps["claim1"] = {"x": "eps", "y": "Tc", "xs": prof.map1_eps, "ys": prof.map1_tc,
                      "tv_ratio": tv, "reach_slowdown": reach, "holds": holds,
                      "seeds": prof.map_seeds}
    # claim 3: Tc x cluster gain k, fixed vs segmented
    df = run_sweep_df(client, out, "map-claim3", sweep_toml(
        "map-claim3", "paper-cluster",
        [*prof.base_sets(prof.map_cluster_duration), f"metrics.tail_fraction={prof.cluster_tail}"],
        {"time.Tc": [float(x) for x in prof.map3_tc], "cluster.k": [float(k) for k in prof.map3_k],
         "field.schedule": ["fixed", "segmented"]}, prof.map_seeds))
    cb = np.full((len(prof.map3_tc), len(prof.map3_k)), np.nan)
    osc = np.full_like(cb, np.nan)
    holds3 = np.zeros_like(cb, dtype=bool)
    for i, tc in enumerate(prof.map3_tc):
        for j, k in enumerate(prof.map3_k):
            w = {"time.Tc": float(tc), "cluster.k": float(k)}
            rc = paired(_by_seed(df, {**w, "field.schedule": "fixed"}, "final_C_bar")[0],
                        _by_seed(df, {**w, "field.schedule": "segmented"}, "final_C_bar")[0],
                        "ratio")
            ro = paired(_by_seed(df, {**w, "field.schedule": "fixed"}, "osc_ptp_mean")[0],
                        _by_seed(df, {**w, "field.schedule": "segmented"}, "osc_ptp_mean")[0],
                        "ratio")
            cb[i, j], osc[i, j] = rc["mean"], ro["mean"]
            holds3[i, j] = (np.isfinite(rc["lo"]) and rc["lo"] > THRESHOLDS["claim3_cbar_ratio"]
                            and np.isfinite(ro["hi"]) and ro["hi"] < THRESHOLDS["claim3_osc_ratio"])
    maps["claim3"] = {"x": "k", "y": "Tc", "xs": prof.map3_k, "ys": prof.map3_tc,
                      "cbar_ratio": cb, "osc_ratio": osc, "holds": holds3,
                      "seeds": prof.map_seeds}
    # claim 2: damping x kick size (fixed schedule); settle-then-kick is not a scenario, so
    # the cells run as Dask tasks on the same cluster (see docs/results.md)
    params0 = {} if prof.n_agents is None else {"n_agents": prof.n_agents}
    seeds = list(range(prof.map2_seeds))
    futs = {(i, j): client.submit(_kick_cell, "fixed", seeds, {**params0, "damping": float(c)},
                                  float(kk), prof.kick_duration, pure=False)
            for i, c in enumerate(prof.map2_damping) for j, kk in enumerate(prof.map2_kick)}
    rat = np.full((len(prof.map2_damping), len(prof.map2_kick)), np.nan)
    holds2 = np.zeros_like(rat, dtype=bool)
    for (i, j), f in futs.items():
        r = f.result()
        pr = paired(np.ones(len(r["ratio_rms"])), r["ratio_rms"], "ratio")
        rat[i, j] = pr["mean"]
        holds2[i, j] = np.isfinite(pr["lo"]) and pr["lo"] > THRESHOLDS["claim2_ratio"]
    maps["claim2"] = {"x": "kick_std", "y": "damping", "xs": prof.map2_kick,
                      "ys": prof.map2_damping, "ratio": rat, "holds": holds2,
                      "seeds": prof.map2_seeds}
    return maps


# --------------------------------------------------------------------------------------------
# dt convergence
# --------------------------------------------------------------------------------------------
def dt_convergence(prof: Profile, cruise: dict[str, Any], cluster: dict[str, Any]
                   ) -> dict[str, Any]:
    """Rerun the key cases with the plant step halved (``n_sub`` 4 -> 8) and with ``Tc``
    halved: an oscillation present at every ``n_sub`` is physical for the sampled-data system;
    one that changed with ``n_sub`` would be a numerical artefact."""
    c8 = cruise_runs(prof, n_sub=8, laws=("exponential", "clrco"))
    ch = cruise_runs(prof, Tc=0.025, laws=("exponential", "clrco"))
    k8 = cluster_runs(prof, n_sub=8, schedules=("fixed", "segmented"))
    out: dict[str, Any] = {"cruise": {}, "cluster": {}}
    for law in ("exponential", "clrco"):
        b4 = cruise["laws"][law]
        out["cruise"][law] = {
            m: {"n_sub4": float(np.median(b4[m])), "n_sub8": float(np.median(c8["laws"][law][m])),
                "Tc_half": float(np.median(ch["laws"][law][m])),
                "max_rel_change_nsub": float(np.max(np.abs(c8["laws"][law][m] - b4[m])
                                                    / np.abs(b4[m])))}
            for m in ("band", "tv_rate")}
    for s in ("fixed", "segmented"):
        b4 = cluster["schedules"][s]
        out["cluster"][s] = {
            m: {"n_sub4": float(np.mean(b4[m])), "n_sub8": float(np.mean(k8["schedules"][s][m])),
                "max_abs_change": float(np.max(np.abs(k8["schedules"][s][m] - b4[m])))}
            for m in ("final_C_bar", "osc_ptp_mean", "osc_velocity_rms_mean", "min_distance")}
    return out


# --------------------------------------------------------------------------------------------
# Verdicts
# --------------------------------------------------------------------------------------------
def verdicts(s: dict[str, Any]) -> dict[str, Any]:
    """The four claims from the summary numbers (``s``: the summary dict of :func:`run_all`)."""
    th = THRESHOLDS
    out: dict[str, Any] = {}
    # claim 1
    tvr = s["chattering"]["clrco_vs_exponential"]["tv_ratio"]
    bdr = s["chattering"]["clrco_vs_exponential"]["band_ratio"]
    rd = s["chattering"]["clrco_vs_exponential"]["reaching_diff"]
    reach_exp = s["chattering"]["laws"]["exponential"]["reaching_time"]["mean"]
    slow_ok = rd["hi"] <= th["claim1_reach_slowdown"] * reach_exp
    chat_ok = tvr["hi"] < th["claim1_tv_ratio"] and bdr["hi"] < th["claim1_tv_ratio"]
    m1 = s["maps"]["claim1"]
    frac1 = float(np.mean(m1["holds"]))
    v1 = ("holds" if chat_ok and slow_ok and frac1 == 1 else
          "holds only when" if chat_ok and slow_ok else
          "does not hold under our reconstruction" if not chat_ok else
          "holds only in part")
    out["1"] = {"verdict": v1, "tv_ratio": tvr, "band_ratio": bdr, "reaching_diff": rd,
                "reach_exp_mean": reach_exp, "map_fraction_holds": frac1,
                "chattering_removed": bool(chat_ok), "not_slower": bool(slow_ok)}
    # claim 2
    k = s["prop1"]["kick"]["fixed"]
    lin = s["prop1"]["linear"]["fixed"]
    ok2 = k["ratio_rms"]["lo"] > th["claim2_ratio"]
    m2 = s["maps"]["claim2"]
    frac2 = float(np.mean(m2["holds"]))
    out["2"] = {"verdict": "holds" if ok2 and frac2 == 1 else
                "holds only when" if frac2 > 0 else "does not hold under our reconstruction",
                "ratio_rms": k["ratio_rms"], "rho_rms": k["rho_rms"],
                "n_unstable": lin["n_unstable"], "frac_minimum": k["frac_minimum"],
                "map_fraction_holds": frac2}
    # claim 3
    cp = s["monte_carlo"]["cluster_paired"]["segmented"]
    ok3c = cp["cbar_ratio"]["lo"] > th["claim3_cbar_ratio"]
    ok3o = cp["osc_ratio"]["hi"] < th["claim3_osc_ratio"]
    m3 = s["maps"]["claim3"]
    frac3 = float(np.mean(m3["holds"]))
    out["3"] = {"verdict": "holds" if ok3c and ok3o and frac3 == 1 else
                "holds only when" if (ok3c and ok3o) or frac3 > 0 else
                "holds only in part" if ok3c or ok3o else
                "does not hold under our reconstruction",
                "cbar_ratio": cp["cbar_ratio"], "osc_ratio": cp["osc_ratio"],
                "more_compact": bool(ok3c), "less_oscillating": bool(ok3o),
                "map_fraction_holds": frac3}
    # claim 4
    mr = s["monte_carlo"]["mission_raw"]
    n = len(mr["collision_samples"])
    nocol = int(np.sum(np.asarray(mr["collision_samples"]) == 0))
    inside = int(np.sum(np.asarray(mr["final_max_radius"]) <= s["mission"]["cluster_radius"]))
    calm = int(np.sum(np.asarray(mr["osc_ptp_mean"]) < th["claim4_osc_ptp"]))
    ok4 = nocol == n and inside == n and calm == n
    out["4"] = {"verdict": "holds" if ok4 else "holds only in part" if nocol == n else
                "does not hold under our reconstruction",
                "collision_free": wilson(nocol, n), "clustered": wilson(inside, n),
                "calm": wilson(calm, n),
                "min_distance": s["monte_carlo"]["mission"]["min_distance"],
                "osc_ptp": s["monte_carlo"]["mission"]["osc_ptp_mean"]}
    return out


# --------------------------------------------------------------------------------------------
# Plotting (each takes an experiment's result, returns a Figure)
# --------------------------------------------------------------------------------------------
def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_fig4(r: dict[str, Any]) -> Any:
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    d = r["d"]
    for ax in (a1, a2):
        ax.plot(d, r["attraction"], "b-", label="attraction $k_a d$")
        for name, ls in zip(SCHEDULES, ("r--", "m-", "g-."), strict=True):
            ax.plot(d, r["repulsion"][name], ls, lw=1.3, label=f"repulsion, {name} η")
        ax.axvline(r["params"]["d_s"], color="k", ls=":", lw=0.8)
        ax.axvline(r["params"]["d0"], color="k", ls=":", lw=0.8)
        ax.set_xlabel("distance d [m]")
    a1.set_yscale("log")
    a1.set_ylim(1e-4, 50)
    a1.set_ylabel("force per unit mass [m/s²]")
    a1.legend(fontsize=7)
    a2.set_ylim(0, 0.3)
    a2.set_title("linear scale (zoom)", fontsize=9)
    a1.set_title(f"Fig. 4: k_a = {r['params']['k_a']}, η0 = {r['params']['eta0']}, "
                 f"d_s = {r['params']['d_s']}, d0 = {r['params']['d0']}", fontsize=9)
    fig.tight_layout()
    return fig


def plot_fig5(r: dict[str, Any]) -> Any:
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    for (nm, lw), col in zip(r["laws"].items(), ("C0", "C1", "C2", "C3"), strict=True):
        a1.plot(r["t"], lw["s"], color=col,
                label=f"{nm} (t_r = {lw['reaching_time_continuous']:.2f} s)")
        a1.step(r["t_sampled"], lw["s_sampled"], where="post", color=col, ls=":", lw=0.8)
        tail = r["t_sampled"] >= r["t_sampled"][-1] * 0.5
        a2.semilogy(r["t_sampled"][tail], np.abs(lw["s_sampled"][tail]) + 1e-12, color=col,
                    label=f"{nm}: band {lw['band_measured']:.2g} "
                          f"(formula {lw['band_formula']:.2g})")
    a1.set_xlabel("t [s]")
    a1.set_ylabel("s")
    a1.set_title(f"Fig. 5: s(t) from s0 = {r['s0']}; solid continuous, dotted sampled at "
                 f"Tc = {r['Tc']}", fontsize=9)
    a1.legend(fontsize=7)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("|s| (sampled)")
    a2.set_title("residual band after reaching", fontsize=9)
    a2.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_prop1_linear(lin: dict[str, dict[str, Any]]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    for sch, col in (("fixed", "C3"), ("segmented", "C0")):
        r = lin[sch]
        ev = r["eigenvalues"]
        axes[0].plot(ev.real, ev.imag, ".", color=col, ms=4, label=sch)
        axes[0].plot(r["least_damped"].real, r["least_damped"].imag, "o", mfc="none", color=col,
                     ms=8)
        axes[1].plot(r["radius"], r["participation"], "o", color=col,
                     label=f"{sch} (ρ = {r['spearman_participation']:.2f})")
        axes[2].plot(r["radius"], r["participation_slowest"], "o", color=col,
                     label=f"{sch} (ρ = {r['spearman_participation_slowest']:.2f})")
    axes[0].axvline(0, color="k", lw=0.6)
    axes[0].set_xlabel("Re λ [1/s]")
    axes[0].set_ylabel("Im λ [rad/s]")
    axes[0].set_title("eigenvalues (circles: 6 least-damped)", fontsize=9)
    axes[0].legend(fontsize=7)
    axes[1].set_title("participation in the least-damped modes", fontsize=9)
    axes[2].set_title("participation in the slowest modes", fontsize=9)
    for ax in axes[1:]:
        ax.set_xlabel("radius from p_O [m]")
        ax.set_ylabel("participation")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_prop1_kick(kick: dict[str, Any]) -> Any:
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    for a, sch in zip(ax, ("fixed", "segmented"), strict=True):
        raw = kick["raw"][sch]
        for rad, amp in zip(raw["radius"], raw["amp_rms"], strict=True):
            rad, amp = np.asarray(rad), np.asarray(amp)
            a.plot(rad, amp / np.mean(amp), ".", color="C0", alpha=0.35, ms=3)
        rr = kick[sch]["ratio_rms"]
        a.set_title(f"{sch}: outer/inner RMS ratio {rr['mean']:.2f} "
                    f"[{rr['lo']:.2f}, {rr['hi']:.2f}]", fontsize=9)
        a.set_xlabel("radius from p_O [m]")
    ax[0].set_ylabel("RMS amplitude / seed mean")
    fig.suptitle(f"Prop. 1 (b): velocity kick std {kick['kick_std']} m/s, "
                 f"{len(kick['raw']['fixed']['ratio_rms'])} seeds", fontsize=9)
    fig.tight_layout()
    return fig


def plot_cruise(cr: dict[str, Any]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    ax = axes.ravel()
    for law, col in zip(CRUISE_LAWS, ("C3", "C0", "C2", "C1"), strict=True):
        r = cr["laws"][law]
        t = r["t"]
        if law in ("exponential", "clrco"):
            p = r["p0"]
            ax[0].plot(p[:, :, 0], p[:, :, 1], color=col, lw=0.5)
            ax[0].plot([], [], color=col, label=law)
        ax[1].semilogy(t, r["s_abs_max"] + 1e-12, color=col, lw=0.8, label=law)
        w = (t >= t[-1] - 2.0)
        ax[2].plot(t[w], r["a0"][w], color=col, lw=0.8, label=law)
        ax[3].plot(t[w], r["s0"][w], color=col, lw=0.8, label=law)
    ax[0].plot(*cr["laws"]["clrco"]["p_o"], "k*", ms=10)
    ax[0].set_aspect("equal")
    ax[0].set_title("trajectories, seed 0 (exponential, CL-RCO)", fontsize=9)
    ax[0].legend(fontsize=7)
    ax[1].set_title("max over UAVs and axes of |s|, seed 0", fontsize=9)
    ax[1].set_xlabel("t [s]")
    ax[2].set_title("a_cmd (UAV 0, x), last 2 s", fontsize=9)
    ax[3].set_title("s (UAV 0, x), last 2 s", fontsize=9)
    for a in ax[1:]:
        a.legend(fontsize=7)
    ax[2].set_xlabel("t [s]")
    ax[3].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def plot_cluster(cl: dict[str, Any]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    ax = axes.ravel()
    for sch, col in zip(SCHEDULES, ("C3", "C0", "C2"), strict=True):
        r = cl["schedules"][sch]
        ax[0].plot(r["t"], r["C_t"], color=col, label=sch)
        ax[1].plot(r["t"], r["Cbar_t"], color=col, label=sch)
        ax[2].semilogy(r["t"], r["speed_t"] + 1e-9, color=col, label=sch)
        ax[3].plot(r["tmin"], r["dmin_t"], color=col, label=sch)
    ax[3].axhline(0.3, color="k", ls=":", label="d_s")
    for a, ttl in zip(ax, ("C = 1/Σd_ij (seed mean)", "C̄ = 1/mean d_ij (seed mean)",
                           "RMS speed over UAVs (seed mean) [m/s]",
                           "min pair distance (min over seeds) [m]"), strict=True):
        a.set_title(ttl, fontsize=9)
        a.set_xlabel("t [s]")
        a.legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_mission(ms: dict[str, Any]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    p, st_ = ms["p0"], ms["stage0"]
    cr, cl = st_ == 0, st_ == 1
    axes[0].plot(p[cr, :, 0], p[cr, :, 1], color="C0", lw=0.5)
    axes[0].plot(p[cl, :, 0], p[cl, :, 1], color="C3", lw=0.5)
    axes[0].plot([], [], color="C0", label="cruise (CL-RCO)")
    axes[0].plot([], [], color="C3", label="cluster (segmented)")
    axes[0].plot(*ms["p_o"], "k*", ms=10)
    axes[0].set_aspect("equal")
    axes[0].legend(fontsize=7)
    axes[0].set_title("full mission, seed 0", fontsize=9)
    t = ms["t"]
    ts = float(ms["switch_time"][0])
    axes[1].plot(t, ms["cbar0"], color="C0", label="C̄")
    axes[1].set_ylabel("C̄ [1/m]")
    ax2 = axes[1].twinx()
    ax2.semilogy(t, ms["speed0"] + 1e-9, color="C1", lw=0.8, label="RMS speed")
    ax2.set_ylabel("RMS speed [m/s]")
    axes[2].plot(ms["tmin"], ms["dmin0"], color="C2")
    axes[2].axhline(ms["d_s"], color="k", ls=":")
    axes[2].set_ylabel("min pair distance [m]")
    for a in axes[1:]:
        a.axvline(ts, color="k", ls="--", lw=0.8)
        a.set_xlabel("t [s] (dashed: stage switch)")
    fig.tight_layout()
    return fig


def plot_maps(maps: dict[str, Any]) -> Any:
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    specs = (("claim1", "tv_ratio", "claim 1: log10 TV ratio CL-RCO/exp", True),
             ("claim2", "ratio", "claim 2: outer/inner RMS amplitude ratio (fixed)", False),
             ("claim3", "cbar_ratio", "claim 3: C̄ ratio segmented/fixed", False))
    for ax, (key, val, title, lg) in zip(axes, specs, strict=True):
        m = maps[key]
        z = np.asarray(m[val], float)
        z = np.log10(z) if lg else z
        im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(m["xs"])), [f"{x:g}" for x in m["xs"]])
        ax.set_yticks(range(len(m["ys"])), [f"{y:g}" for y in m["ys"]])
        ax.set_xlabel(m["x"])
        ax.set_ylabel(m["y"])
        hold = np.asarray(m["holds"])
        for i in range(z.shape[0]):
            for j in range(z.shape[1]):
                txt = f"{z[i, j]:.2f}" + ("\n✓" if hold[i, j] else "\n✗")
                ax.text(j, i, txt, ha="center", va="center", fontsize=7, color="w")
        if key == "claim3":
            for i in range(z.shape[0]):
                for j in range(z.shape[1]):
                    ax.text(j, i - 0.32, f"osc×{m['osc_ratio'][i, j]:.2f}", ha="center",
                            fontsize=6, color="w")
        ax.set_title(title + f" ({m['seeds']} seeds/cell)", fontsize=8)
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    return fig


def save_fig(fig: Any, path: Path) -> str:
    plt = _plt()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


# --------------------------------------------------------------------------------------------
# Everything
# --------------------------------------------------------------------------------------------
def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        if np.iscomplexobj(x):
            return {"re": _jsonable(x.real), "im": _jsonable(x.imag)}
        return _jsonable(x.tolist())
    if isinstance(x, np.bool_ | bool):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, complex | np.complexfloating):
        return {"re": float(x.real), "im": float(x.imag)}
    return x


def _strip(d: dict[str, Any], drop: tuple[str, ...]) -> dict[str, Any]:
    return {k: v for k, v in d.items() if k not in drop}


def run_all(out: str | Path, profile: str = "full", seeds: int | None = None,
            workers: int | None = None, progress: bool = True, console: Any = None,
            command: str = "") -> dict[str, Any]:
    """Run every experiment of ``profile``, write the figures, ``summary.json`` and
    ``results.md`` under ``out``; return the summary."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from uavswarm.sweep import open_client

    prof = Profile.make(profile, seeds)
    if prof.seeds < 2:
        raise ValueError("--seeds must be at least 2 (paired intervals need two seeds)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    s: dict[str, Any] = {}
    figs: dict[str, str] = {}
    steps: list[tuple[str, Callable[[], None]]] = []
    state: dict[str, Any] = {}

    def step(name: str) -> Callable[[Callable[[], None]], Callable[[], None]]:
        def deco(fn: Callable[[], None]) -> Callable[[], None]:
            steps.append((name, fn))
            return fn
        return deco

    @step("Fig. 4 forces")
    def _f4() -> None:
        r = forces_vs_distance()
        s["fig4"] = {"spot": r["spot"], "params": r["params"]}
        figs["fig4"] = save_fig(plot_fig4(r), out / "fig4_forces.png")

    @step("Fig. 5 reaching laws")
    def _f5() -> None:
        r = reaching_comparison()
        s["fig5"] = {"s0": r["s0"], "Tc": r["Tc"], "s_band": r["s_band"],
                     "laws": {k: _strip(v, ("s", "s_sampled")) for k, v in r["laws"].items()}}
        figs["fig5"] = save_fig(plot_fig5(r), out / "fig5_reaching.png")

    @step("Table 2")
    def _t2() -> None:
        s["table2"] = segment_tables()

    @step("Prop. 1 (a) linear modes")
    def _p1a() -> None:
        lin = {sch: prop1_linear(sch, seed=0, n_agents=prof.n_agents)
               for sch in ("fixed", "segmented")}
        s.setdefault("prop1", {})["linear"] = {
            k: _strip(v, ("radius", "participation", "participation_slowest", "eigenvalues"))
            for k, v in lin.items()}
        figs["prop1_linear"] = save_fig(plot_prop1_linear(lin), out / "prop1_linear.png")

    @step("cluster of Dask workers")
    def _client() -> None:
        state["ctx"] = open_client(workers=workers if workers is not None else 2)
        state["client"] = state["ctx"].__enter__()

    @step("Prop. 1 (b) kick simulations")
    def _p1b() -> None:
        kick = prop1_kick(state["client"], prof)
        s.setdefault("prop1", {})["kick"] = _strip(kick, ("raw",))
        figs["prop1_kick"] = save_fig(plot_prop1_kick(kick), out / "prop1_kick.png")

    @step("cruise stage runs")
    def _cr() -> None:
        cr = cruise_runs(prof)
        state["cruise"] = cr
        laws = {}
        for law, r in cr["laws"].items():
            laws[law] = {m: mean_ci(r[m]) for m in ("band", "tv_rate", "zero_crossings",
                                                     "hf_power", "reaching_time")}
            laws[law]["band_median"] = float(np.median(r["band"]))
        e, c = cr["laws"]["exponential"], cr["laws"]["clrco"]
        p = {"exponential": FIG5_LAWS["exponential"], "clrco": FIG5_LAWS["clrco"]}
        s["chattering"] = {
            "laws": laws, "tail_start": prof.cruise_duration / 2,
            "band_formula": {k: residual_band(k, 0.05, **v) for k, v in p.items()},
            "clrco_vs_exponential": {"tv_ratio": paired(e["tv_rate"], c["tv_rate"], "ratio"),
                                     "band_ratio": paired(e["band"], c["band"], "ratio"),
                                     "reaching_diff": paired(e["reaching_time"],
                                                             c["reaching_time"])}}
        figs["cruise"] = save_fig(plot_cruise(cr), out / "cruise.png")

    @step("cluster stage runs")
    def _cl() -> None:
        cl = cluster_runs(prof)
        state["cluster"] = cl
        s["cluster"] = {sch: {m: mean_ci(r[m]) for m in ("final_C", "final_C_bar",
                                                          "osc_ptp_mean", "min_distance",
                                                          "settling_time")}
                        for sch, r in cl["schedules"].items()}
        figs["cluster"] = save_fig(plot_cluster(cl), out / "cluster.png")

    @step("mission runs")
    def _ms() -> None:
        ms = mission_runs(prof)
        s["mission"] = {"switch_time_seed0": float(ms["switch_time"][0]),
                        "cluster_radius": ms["cluster_radius"], "d_s": ms["d_s"]}
        figs["mission"] = save_fig(plot_mission(ms), out / "mission.png")

    @step("Monte-Carlo sweeps")
    def _mc() -> None:
        s["monte_carlo"] = monte_carlo(state["client"], out / "sweeps", prof)

    @step("regime-map sweeps")
    def _maps() -> None:
        maps = regime_maps(state["client"], out / "sweeps", prof)
        s["maps"] = maps
        figs["maps"] = save_fig(plot_maps(maps), out / "regime_maps.png")

    @step("dt convergence")
    def _dt() -> None:
        if prof.dt_check:
            s["dt_convergence"] = dt_convergence(prof, state["cruise"], state["cluster"])

    cols = (TextColumn("[bold]{task.description}"), BarColumn(bar_width=24),
            MofNCompleteColumn(), TimeElapsedColumn())
    try:
        with Progress(*cols, console=console, disable=not progress, transient=False) as bar:
            task = bar.add_task("figures", total=len(steps))
            for name, fn in steps:
                bar.update(task, description=name)
                t1 = time.perf_counter()
                fn()
                timings[name] = round(time.perf_counter() - t1, 2)
                bar.advance(task)
            bar.update(task, description="done")
    finally:
        if "ctx" in state:
            state["ctx"].__exit__(None, None, None)
    s["claims"] = verdicts(s)
    s["meta"] = {"profile": asdict(prof), "command": command, "elapsed_s":
                 round(time.perf_counter() - t0, 1), "step_seconds": timings,
                 "workers": workers if workers is not None else 2, "figures": figs,
                 "thresholds": THRESHOLDS, "version": _version()}
    summary = _jsonable(s)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    (out / "results.md").write_text(render_results(summary, img_prefix=""))
    return summary


def _version() -> str:
    from uavswarm.sweep import package_version

    return package_version()


def write_docs(figs_dir: str | Path, docs_dir: str | Path = "docs") -> Path:
    """Copy the figures of a finished run to ``docs/img/results`` and write
    ``docs/results.md`` from its ``summary.json``."""
    figs_dir, docs_dir = Path(figs_dir), Path(docs_dir)
    summary = json.loads((figs_dir / "summary.json").read_text())
    img = docs_dir / "img" / "results"
    img.mkdir(parents=True, exist_ok=True)
    for name in summary["meta"]["figures"].values():
        shutil.copy2(figs_dir / name, img / name)
    shutil.copy2(figs_dir / "summary.json", img / "summary.json")
    path = docs_dir / "results.md"
    path.write_text(render_results(summary, img_prefix="img/results/"))
    return path


# --------------------------------------------------------------------------------------------
# results.md
# --------------------------------------------------------------------------------------------
def _g(x: Any, nd: int = 3) -> str:
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return str(x)
    x = float(x)
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-3:
        return f"{x:.{nd - 1}e}"
    return f"{x:.{nd}g}"


def _ci(r: dict[str, Any], nd: int = 3) -> str:
    return f"{_g(r['mean'], nd)} [{_g(r['lo'], nd)}, {_g(r['hi'], nd)}]"


def _fails(mp: dict[str, Any], why: Callable[[int, int], str]) -> str:
    bad = [f"{mp['y']} = {_g(mp['ys'][i])}, {mp['x']} = {_g(mp['xs'][j])} ({why(i, j)})"
           for i in range(len(mp["ys"])) for j in range(len(mp["xs"])) if not mp["holds"][i][j]]
    return "; ".join(bad)


def render_results(s: dict[str, Any], img_prefix: str = "") -> str:
    """``results.md`` from a summary: every number below is read from ``s``."""
    g, ci = _g, _ci
    m = s["meta"]
    prof = m["profile"]
    fig = {k: img_prefix + v for k, v in m["figures"].items()}
    cl = s["claims"]
    th = m["thresholds"]
    L: list[str] = []
    a = L.append
    a("# Results: reproducing the paper's simulation section")
    a("")
    a("Generated by `" + (m["command"] or "uavswarm figures --out figs/") + "` "
      f"(profile `{prof['name']}`, uavswarm {m['version']}, {m['workers']} Dask workers) in "
      f"**{m['elapsed_s']} s** on the project's 2-core machine. Every "
      "number below is read from that run's `summary.json` (a copy: `img/results/summary.json` "
      "next to the figures); rerun the command to regenerate "
      "the figures, the tables and this page (`--docs docs` writes it here).")
    a("")
    a("The paper's Section 5 is missing from our copy, so every experiment is ours (SPEC §8 "
      "defaults, `MATH.md` reconstructions). Intervals are 95 % Student-t intervals of the "
      f"mean over **{prof['seeds']} seeds, paired by seed** (same start, same disturbance "
      "stream in both arms); ratios are geometric means of per-seed ratios, with the interval "
      "of the mean log-ratio.")
    a("")
    a("## Verdicts")
    a("")
    c1, c2, c3, c4 = cl["1"], cl["2"], cl["3"], cl["4"]
    m1, m2, m3 = s["maps"]["claim1"], s["maps"]["claim2"], s["maps"]["claim3"]
    a("| claim | verdict | effect size [95 % CI] |")
    a("|---|---|---|")
    a(f"| 1. CL-RCO removes residual chattering without slowing reaching | **{c1['verdict']}** "
      f"| TV/s ratio CL-RCO/exp {ci(c1['tv_ratio'])}; band ratio {ci(c1['band_ratio'])}; "
      f"reaching-time difference {ci(c1['reaching_diff'])} s |")
    a(f"| 2. fixed η: outer UAVs oscillate more after a kick (Prop. 1) | **{c2['verdict']}** "
      f"| outer/inner RMS amplitude ratio {ci(c2['ratio_rms'])}; Spearman ρ(radius, "
      f"amplitude) {ci(c2['rho_rms'])}; unstable modes: {c2['n_unstable']} |")
    a(f"| 3. segmented η: more compact, less oscillating than fixed | **{c3['verdict']}** "
      f"| C̄ ratio seg/fixed {ci(c3['cbar_ratio'])}; oscillation ratio "
      f"{ci(c3['osc_ratio'])} |")
    a(f"| 4. two-stage mission: stable compact cluster, no collision | **{c4['verdict']}** "
      f"| collision-free {c4['collision_free']['k']}/{c4['collision_free']['n']} seeds "
      f"(Wilson CI [{g(c4['collision_free']['lo'])}, {g(c4['collision_free']['hi'])}]); min "
      f"distance {ci(c4['min_distance'])} m vs d_s = {s['mission']['d_s']} m; clustered "
      f"{c4['clustered']['k']}/{c4['clustered']['n']}; osc. p-p {ci(c4['osc_ptp'])} m |")
    a("")
    a("Thresholds behind the words (ours, `uavswarm.figures.THRESHOLDS`): claim 1 needs the "
      f"upper bound of both ratios < {th['claim1_tv_ratio']} and a reaching-time slowdown "
      f"(upper bound) ≤ {th['claim1_reach_slowdown']:.0%} of the exponential reaching time; "
      f"claim 2 needs the lower bound of the ratio > {th['claim2_ratio']}; claim 3 needs the "
      f"C̄ ratio's lower bound > {th['claim3_cbar_ratio']} and the oscillation ratio's upper "
      f"bound < {th['claim3_osc_ratio']}; claim 4 needs every seed collision-free, inside "
      f"the {s['mission']['cluster_radius']} m cluster radius and with final oscillation "
      f"peak-to-peak < {th['claim4_osc_ptp']} m. *holds* means: at the paper point **and** in "
      "every cell of the regime map; *holds only when* means: at the paper point or in part of "
      "the map (see the map for where).")
    a("")
    a("### Claim 1 in words")
    a("")
    e = s["chattering"]["laws"]["exponential"]
    c = s["chattering"]["laws"]["clrco"]
    bf = s["chattering"]["band_formula"]
    a(f"At the paper point (Tc = 0.05 s, ε = 1, k = 2) the exponential law leaves a residual "
      f"quasi-sliding band of median {g(e['band_median'])} (SPEC formula εT/(2-kT) = "
      f"{g(bf['exponential'])}) and CL-RCO {g(c['band_median'])} (formula "
      f"(εT/(2-kT))^(1/(1-α)) = {g(bf['clrco'])}); the control's total variation per second "
      f"and UAV drops from {ci(e['tv_rate'])} to {ci(c['tv_rate'])}. Reaching (max |s| stays "
      f"below {s['fig5']['s_band']}): {ci(e['reaching_time'])} s vs {ci(c['reaching_time'])} "
      f"s, paired difference {ci(c1['reaching_diff'])} s. "
      + (f"CL-RCO is {g(c1['reaching_diff']['mean'])} s "
         f"({g(100 * c1['reaching_diff']['mean'] / c1['reach_exp_mean'])} %) slower, inside "
         f"the {th['claim1_reach_slowdown']:.0%} tolerance. " if c1["not_slower"]
         else "CL-RCO is measurably slower to reach the band at this point. ")
      + "Cells where it fails: " + (_fails(m1, lambda i, j: (
          "TV ratio " + g(m1["tv_ratio"][i][j]) if not m1["tv_ratio"][i][j] < th[
              "claim1_tv_ratio"] else "slowdown " + g(100 * m1["reach_slowdown"][i][j])
          + " %")) or "none") + ". "
      + f"Over the regime map (Tc × ε, {m1['seeds']} seeds per cell) the claim holds in "
      f"{g(100 * c1['map_fraction_holds'])} % of the cells: the chattering ratio is set by "
      "(εT/(2-kT))^(α/(1-α)), so it shrinks with Tc·ε, and the reaching comparison depends on "
      "ε (CL-RCO's |s|^α term is weaker than ε sgn s near the surface, MATH.md §3 caveat).")
    a("")
    a("### Claim 2 in words")
    a("")
    lf, ls_ = s["prop1"]["linear"]["fixed"], s["prop1"]["linear"]["segmented"]
    kf, ks = s["prop1"]["kick"]["fixed"], s["prop1"]["kick"]["segmented"]
    a(f"Linearised about a settled equilibrium (seed 0, N = {lf['n_agents']}), the fixed-η "
      f"swarm has {lf['n_unstable']} unstable modes (max Re λ = {g(lf['max_real'])}), the "
      f"least-damped modes have ζ = {g(lf['min_zeta'])} and the participation in them "
      f"correlates with radius at Spearman ρ = {g(lf['spearman_participation'])} (segmented: "
      f"{ls_['n_unstable']} unstable, ρ = {g(ls_['spearman_participation'])}). The stiff, "
      "least-damped modes live on the closely packed inner UAVs. The transverse pair stiffness "
      "-ηf/d is negative (MATH.md §2), but the couplings keep the Hessian positive definite: "
      f"{g(100 * kf['frac_minimum'])} % of the {kf['ratio_rms']['n']} settled equilibria are "
      "strict minima. After a seeded velocity kick "
      f"(std {s['prop1']['kick']['kick_std']} m/s) the swarm performs a damped oscillation and "
      f"returns; the outer/inner RMS-amplitude ratio is {ci(kf['ratio_rms'])} for fixed and "
      f"{ci(ks['ratio_rms'])} for segmented η ({g(100 * kf['frac_ratio_above_1'])} % of "
      f"seeds above 1 for fixed). The linear prediction of the same ratio is "
      f"{ci(kf['ratio_expected'])}. Over damping × kick size the ratio exceeds the threshold in "
      f"{g(100 * c2['map_fraction_holds'])} % of the cells. So under our reconstruction "
      "(Khatib repulsion, k_a = 0.01, unit mass, c = 0.5) the APF equilibrium is stable and "
      "outer-ring UAVs do not oscillate systematically more than inner ones.")
    a("")
    a("### Claim 3 in words")
    a("")
    kc = s["monte_carlo"]["cluster"]
    kp = s["monte_carlo"]["cluster_paired"]
    a(f"Cluster stage alone (N = 20 unicycles from a 30 m square, "
      f"{prof['cluster_duration']:g} s; oscillation over the last "
      f"{prof['cluster_tail']:.0%}): final C̄ fixed {ci(kc['fixed']['final_C_bar'])}, segmented "
      f"{ci(kc['segmented']['final_C_bar'])}, continuous {ci(kc['continuous']['final_C_bar'])} "
      f"1/m; post-settling position peak-to-peak fixed {ci(kc['fixed']['osc_ptp_mean'])} m, "
      f"segmented {ci(kc['segmented']['osc_ptp_mean'])} m, continuous "
      f"{ci(kc['continuous']['osc_ptp_mean'])} m (paired ratio seg/fixed "
      f"{ci(kp['segmented']['osc_ratio'])}; velocity-RMS ratio "
      f"{ci(kp['segmented']['osc_v_ratio'])}). Settling time (band 0.5 m): fixed "
      f"{ci(kc['fixed']['settling_time'])} s, segmented {ci(kc['segmented']['settling_time'])} "
      f"s. Min distance: fixed {ci(kc['fixed']['min_distance'])} m, segmented "
      f"{ci(kc['segmented']['min_distance'])} m. Over Tc × k the claim (both parts) holds in "
      f"{g(100 * c3['map_fraction_holds'])} % of the cells; the mean C̄ ratio exceeds 1 in "
      f"{int(np.sum(np.asarray(m3['cbar_ratio'], float) > 1))} of "
      f"{np.asarray(m3['cbar_ratio']).size} cells (it grows with k); the claim fails where "
      "(a ratio below 1 that fails has a 6-seed interval still reaching 1): "
      + (_fails(m3, lambda i, j: "osc. ratio " + g(m3["osc_ratio"][i][j])) or "none")
      + ". Our reading (not separately tested): with a small gain k the "
      f"{prof['map_cluster_duration']:g} s map runs are not settled, so their 'oscillation' "
      "window still holds the final approach.")
    a("")
    a("### Claim 4 in words")
    a("")
    mm = s["monte_carlo"]["mission"]
    a(f"The paper mission (N = 20 from 150 m, cruise with CL-RCO, switch when every UAV is "
      f"within d_0, cluster with segmented rule A, {prof['mission_duration']:g} s): switch at "
      f"{ci(mm['switch_time'])} s, min pair distance {ci(mm['min_distance'])} m (d_s = "
      f"{s['mission']['d_s']} m), {c4['collision_free']['k']} of {c4['collision_free']['n']} "
      f"seeds collision-free, final C̄ {ci(mm['final_C_bar'])} 1/m, final max radius "
      f"{ci(mm['final_max_radius'])} m, post-settling peak-to-peak {ci(mm['osc_ptp_mean'])} m "
      f"and velocity RMS {ci(mm['osc_velocity_rms_mean'])} m/s, settling time "
      f"{ci(mm['settling_time'])} s. Collision-free: {c4['collision_free']['k']} of "
      f"{c4['collision_free']['n']} seeds; inside the cluster radius: {c4['clustered']['k']} of "
      f"{c4['clustered']['n']}; post-settling peak-to-peak below "
      f"{th['claim4_osc_ptp']} m: {c4['calm']['k']} of {c4['calm']['n']}. "
      + ("The residual motion is the end of a slow, monotone approach (the clustering stage "
         "is a gradient flow with time constant about 1/(k k_a) = 20 s), not a sustained "
         "oscillation: the velocity RMS is small and the cluster-stage runs (claim 3) decay "
         "monotonically." if c4["calm"]["k"] == c4["calm"]["n"] else
         f"'Stable' is not shown within {prof['mission_duration']:g} s: the clustering stage "
         "settles slowly (a gradient flow with time constant about 1/(k k_a) = 20 s), so the "
         "post-settling window (last half of the cluster stage) still contains the final "
         "approach rather than a sustained oscillation (small velocity RMS)."))
    a("")
    a("## Fig. 4: forces against distance")
    a("")
    a(f"![Fig. 4]({fig['fig4']})")
    a("")
    a("| schedule | " + " | ".join(s["fig4"]["spot"]["fixed"]) + " |")
    a("|---|" + "---|" * len(s["fig4"]["spot"]["fixed"]))
    for name, row in s["fig4"]["spot"].items():
        a(f"| {name} | " + " | ".join(g(v) for v in row.values()) + " |")
    a("")
    a("## Fig. 5: reaching laws")
    a("")
    a(f"![Fig. 5]({fig['fig5']})")
    a("")
    f5 = s["fig5"]
    a(f"From s0 = {f5['s0']}; continuous time (Euler 1e-4 s) and sampled at Tc = {f5['Tc']} s "
      "(the law held over each period).")
    a("")
    a("| law | params | t_r closed form [s] | t_r continuous [s] | t_r sampled, |s| < "
      f"{f5['s_band']} [s] | band measured | band formula |")
    a("|---|---|---|---|---|---|---|")
    for nm, r in f5["laws"].items():
        a(f"| {nm} | {r['params']} | {g(r['reaching_time_closed_form'])} | "
          f"{g(r['reaching_time_continuous'])} | {g(r['reaching_time_sampled_band'])} | "
          f"{g(r['band_measured'])} | {g(r['band_formula'])} |")
    a("")
    a("Band formulas: εT/(2-kT) (exponential) and its 1/(1-α) power (CL-RCO), SPEC §2; for the "
      "constant law the sup of its 2-cycle lies between εT/2 and εT, depending on where s "
      "lands (this run's formula column: "
      f"{g(f5['laws']['constant']['band_formula'])}), and (kT/2)^(1/(1-α)) for the power law "
      "is ours. The CL-RCO closed form is the δ = 1 value, an upper bound "
      "for δ < 1.")
    a("")
    a("## Table 2: segment tables")
    a("")
    t2 = s["table2"]
    a("| rule | " + " | ".join(f"({g(r['d_lo'])}, {g(r['d_hi'])}]" for r in t2["rules"]["A"])
      + " |")
    a("|---|" + "---|" * len(t2["rules"]["A"]))
    for rule, rows in t2["rules"].items():
        a(f"| {rule} | " + " | ".join(f"{r['eta']:.4f}" for r in rows) + " |")
    a("")
    a(f"Fixed: {t2['fixed']}; continuous (ours): {t2['continuous']}. The presets use: "
      + "; ".join(f"`{k}` {v['schedule']} rule {v['rule']} (n = {v['n_segments']})"
                  for k, v in t2["presets"].items()) + ".")
    a("")
    a("## Proposition 1")
    a("")
    a(f"![Prop. 1 (a)]({fig['prop1_linear']})")
    a("")
    a("| schedule | unstable modes | max Re λ | min ζ (least damped) | max ω_n [rad/s] | "
      "ρ(radius, participation) least-damped / slowest | indefinite own blocks K_i | "
      "Jacobian vs FD (rel.) | eigenvalues vs python-control `damp` |")
    a("|---|---|---|---|---|---|---|---|---|")
    for sch, r in s["prop1"]["linear"].items():
        a(f"| {sch} | {r['n_unstable']} | {g(r['max_real'])} | {g(r['min_zeta'])} | "
          f"{g(r['max_wn'])} | {g(r['spearman_participation'])} / "
          f"{g(r['spearman_participation_slowest'])} | {r['n_indefinite_blocks']} | "
          f"{g(r['jacobian_fd_rel_err'])} | {g(r['control_pole_mismatch'])} |")
    a("")
    a(f"![Prop. 1 (b)]({fig['prop1_kick']})")
    a("")
    a("| schedule | outer/inner RMS ratio | outer/inner peak ratio | ρ(radius, RMS) | seeds "
      "with ratio > 1 | min distance [m] |")
    a("|---|---|---|---|---|---|")
    for sch in ("fixed", "segmented"):
        r = s["prop1"]["kick"][sch]
        a(f"| {sch} | {ci(r['ratio_rms'])} | {ci(r['ratio_peak'])} | {ci(r['rho_rms'])} | "
          f"{g(100 * r['frac_ratio_above_1'])} % | {g(r['min_distance'])} |")
    a("")
    a(f"Paired by seed, segmented/fixed mean amplitude ratio "
      f"{ci(s['prop1']['kick']['segmented_vs_fixed_amplitude'])}; segmented/fixed ratio of "
      f"the outer/inner ratios {ci(s['prop1']['kick']['segmented_vs_fixed_ratio'])}.")
    a("")
    a("## Cruise stage")
    a("")
    a(f"![cruise]({fig['cruise']})")
    a("")
    a(f"Chattering over the second half of the run (t ≥ {s['chattering']['tail_start']:g} s), "
      f"{prof['seeds']} seeds, N = 20 double integrators:")
    a("")
    a("| law | band max abs(s) | TV(a_cmd)/s per UAV | zero crossings of s /s | HF power (> 5 Hz) "
      "| reaching time [s] |")
    a("|---|---|---|---|---|---|")
    for law, r in s["chattering"]["laws"].items():
        a(f"| {law} | {ci(r['band'])} | {ci(r['tv_rate'])} | {ci(r['zero_crossings'])} | "
          f"{ci(r['hf_power'])} | {ci(r['reaching_time'])} |")
    a("")
    a("Monte-Carlo through the sweep engine (`sweeps/mc-cruise`, summary metrics: chattering "
      "window from each run's reaching time):")
    a("")
    a("| law | TV/s (all UAVs) | reaching time [s] | paired TV ratio vs exp | paired reaching "
      "diff vs exp [s] | min distance [m] |")
    a("|---|---|---|---|---|---|")
    mc = s["monte_carlo"]
    for law, r in mc["cruise"].items():
        pr = mc["cruise_paired"].get(law)
        a(f"| {law} | {ci(r['cruise_tv_rate'])} | {ci(r['cruise_reaching_time'])} | "
          + (f"{ci(pr['tv_ratio'])} | {ci(pr['reaching_diff'])}" if pr else "1 | 0")
          + f" | {ci(r['min_distance'])} |")
    a("")
    a("## Cluster stage")
    a("")
    a(f"![cluster]({fig['cluster']})")
    a("")
    a("| schedule | final C | final C̄ [1/m] | osc. p-p [m] | velocity RMS [m/s] | min distance "
      "[m] | settling [s] | paired C̄ ratio vs fixed | paired osc. ratio vs fixed |")
    a("|---|---|---|---|---|---|---|---|---|")
    for sch, r in mc["cluster"].items():
        pr = mc["cluster_paired"].get(sch)
        a(f"| {sch} | {ci(r['final_C'])} | {ci(r['final_C_bar'])} | {ci(r['osc_ptp_mean'])} | "
          f"{ci(r['osc_velocity_rms_mean'])} | {ci(r['min_distance'])} | "
          f"{ci(r['settling_time'])} | "
          + (f"{ci(pr['cbar_ratio'])} | {ci(pr['osc_ratio'])}" if pr else "1 | 1") + " |")
    a("")
    a("## Full mission")
    a("")
    a(f"![mission]({fig['mission']})")
    a("")
    a("| metric | mean [95 % CI] |")
    a("|---|---|")
    for k, r in mc["mission"].items():
        a(f"| {k} | {ci(r)} |")
    a("")
    a("## Regime maps")
    a("")
    a(f"![maps]({fig['maps']})")
    a("")
    a(f"Claim 1: Tc × ε (ε of both laws), {m1['seeds']} seeds per cell, cruise "
      f"{prof['map_cruise_duration']:g} s, cell ✓ when the TV-ratio upper bound is < "
      f"{th['claim1_tv_ratio']} and the mean reaching slowdown ≤ "
      f"{th['claim1_reach_slowdown']:.0%}. Claim 2: damping c × kick size (fixed η), "
      f"{m2['seeds']} seeds per cell, ✓ when the ratio's lower bound > {th['claim2_ratio']}. "
      f"Claim 3: Tc × cluster gain k, {m3['seeds']} seeds per cell, cluster "
      f"{prof['map_cluster_duration']:g} s, ✓ when C̄ improves and the oscillation ratio's "
      "upper bound is < 1 (the small label is the oscillation ratio).")
    a("")
    for key, val, lab in (("claim1", "tv_ratio", "TV ratio"), ("claim1", "reach_slowdown",
                                                              "reaching slowdown"),
                          ("claim2", "ratio", "outer/inner ratio"),
                          ("claim3", "cbar_ratio", "C̄ ratio"), ("claim3", "osc_ratio",
                                                                 "osc. ratio")):
        mp = s["maps"][key]
        a(f"{key} — {lab} (rows {mp['y']}, columns {mp['x']}):")
        a("")
        a(f"| {mp['y']} \\ {mp['x']} | " + " | ".join(g(x) for x in mp["xs"]) + " |")
        a("|---|" + "---|" * len(mp["xs"]))
        for i, y in enumerate(mp["ys"]):
            a(f"| {g(y)} | " + " | ".join(
                g(mp[val][i][j]) + (" ✓" if mp["holds"][i][j] else "")
                for j in range(len(mp["xs"]))) + " |")
        a("")
    a("Claims 1 and 3 run through the sweep engine (`DIR/sweeps/map-claim1`, `map-claim3`, "
      "TOML files there). Claim 2's settle-then-kick experiment is not a scenario (the engine "
      "starts from seeded random positions, not from a settled equilibrium), so its cells run "
      "as tasks on the same Dask cluster.")
    a("")
    a("## Physical or numerical? (plant-step convergence)")
    a("")
    if "dt_convergence" in s:
        dc = s["dt_convergence"]
        a("Key cases rerun with the plant step halved (RK4 substeps n_sub 4 → 8, same Tc) and, "
          "for the cruise, with Tc halved (0.025 s):")
        a("")
        a("| case | metric | n_sub = 4 | n_sub = 8 | max per-seed change | Tc = 0.025 |")
        a("|---|---|---|---|---|---|")
        for law, r in dc["cruise"].items():
            for k, v in r.items():
                a(f"| cruise {law} | {k} (median) | {g(v['n_sub4'])} | {g(v['n_sub8'])} | "
                  f"{g(v['max_rel_change_nsub'])} (rel.) | {g(v['Tc_half'])} |")
        for sch, r in dc["cluster"].items():
            for k, v in r.items():
                a(f"| cluster {sch} | {k} (mean) | {g(v['n_sub4'])} | {g(v['n_sub8'])} | "
                  f"{g(v['max_abs_change'])} (abs.) | |")
        a("")
        a("The residual chattering of the cruise stage is unchanged by the plant step and "
          "scales with Tc (exponential band ∝ Tc, CL-RCO ∝ Tc²): it is a physical property of "
          "the sampled-data loop (zero-order hold at Tc), not an integration artefact. The "
          "cluster-stage metrics are likewise unchanged with n_sub; the small residual "
          "velocity of the segmented schedule (its speed curve is ragged, the figure) comes "
          "from pairs sitting on the jumps of η at the segment edges, present at every n_sub.")
    else:
        a("(not run in this profile)")
    a("")
    a("## Reproduce")
    a("")
    a("```bash")
    a("uavswarm figures --out figs/ --docs docs      # full profile, writes this page")
    a("uavswarm figures --out /tmp/figs --quick     # pipeline check, ~1 min, not evidence")
    a("pytest tests/test_claims.py                  # the claims as seeded statistical tests")
    a("pytest -m slow tests/test_claims.py          # + figures smoke test (tiny profile)")
    a("```")
    a("")
    a("Step times of this run [s]: " + ", ".join(f"{k} {v}" for k, v in
                                                 m["step_seconds"].items()) + ".")
    a("")
    return "\n".join(L)
