"""Fair comparison of the paper's method with the classical ones (issue 5; theory.md §§10-11, 14).

``run_compare`` runs every selected *method* on every selected *scenario* as **one sweep** on
the Dask sweep engine (:mod:`uavswarm.sweep.run`): each (scenario, method) pair is one resolved
:class:`~uavswarm.config.Scenario` (its ``name`` is ``"scenario/method"``), expressed as a
single ``[[zip]]`` table over the config keys that differ from the ``paper-mission`` preset, and
the seeds are the sweep's seeds.  The generated sweep file is written next to the results
(``DIR/compare_sweep.toml``), so ``uavswarm sweep DIR/compare_sweep.toml --out DIR/sweep``
reruns exactly the same cases; a rerun of ``compare`` skips finished cases.

What is compared (see ``docs/comparison.md`` for the reasoning):

* methods that do the whole job on their own plant: the paper's method (cruise with CL-RCO, then
  the clustering stage with segmented coefficients, velocity-law form P; on a start that is
  already near ``p_O`` only the clustering stage), plain APF with fixed ``η`` (Eq. 6 on the
  double integrator), Olfati-Saber (2006) Algorithms 1 and 2, Reynolds boids; all with the tuned
  defaults of :mod:`uavswarm.control.baselines` (APF and Olfati-Saber unsaturated, boids
  ``|a| ≤ 5``), plus APF and Algorithm 2 with the vehicle's limit ``|a| ≤ 5 m/s²`` (the cruise
  stage's ``a_max``) to show what that limit does to them;
* cruise reaching laws of the desired-position SMC on the cruise stage alone: CL-RCO (the
  paper's) against the exponential law, the boundary-layer ``sat`` law and super-twisting.

Every metric from :func:`uavswarm.sim.summary.summarize` goes in the table, plus two from the
decimated trajectories: the transit order parameter and the number of groups (connected
components of the ``d_0``-disk graph at the end).  A seed *fails* a scenario if it collides
(a sample with ``min d_ij < d_s``), does not converge (never stays within the scenario's
``metrics.cluster_radius`` of ``p_O``; for the cruise stage also: ``|s|`` never reaches its
band), fragments (more than one group at the end) or raises; a (scenario, method) cell with any
failing seed is marked ``FAIL`` with the count per reason.  Nothing is ever dropped.
"""

from __future__ import annotations

import copy
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.config import PRESETS, ConfigError, build_scenario, deep_update
from uavswarm.stats import mean_ci

BASE_PRESET = "paper-mission"
SEP = "/"
A_MAX = 5.0  # the vehicle's acceleration limit (the cruise stage's a_max), for every method
SWEEP_DIR = "sweep"
FAIL = "FAIL"


def convergence_radius(n: int) -> float:
    """'Converged' radius about ``p_O`` for ``n`` UAVs: ``5 sqrt(n)`` m.

    A hexagonal lattice of ``n`` UAVs at spacing ``d`` has radius ``≈ d sqrt(n √3 / (2π))
    ≈ 0.525 d sqrt(n)``; the widest design spacing of the compared methods is Olfati-Saber's
    ``d = 7`` m (radius ``≈ 3.7 sqrt(n)``), so ``5 sqrt(n)`` lets every method's own equilibrium
    count as converged with a margin of about 35 % (N = 20: 22.4 m)."""
    return 5.0 * math.sqrt(n)


# ------------------------------------------------------------------------------ scenarios
@dataclass(frozen=True)
class CompareScenario:
    key: str
    description: str
    data: dict[str, Any]  # deep update of the base preset
    kind: str  # "travel" (far from p_O), "near" (start near p_O), "cruise" (cruise stage)
    unicycle: dict[str, Any] | None = None  # replaces parts of data on the unicycle plant

    @property
    def n_agents(self) -> int:
        return int(self.data.get("n_agents", 20))


_NO_DIST = {"wind_accel": [0.0, 0.0], "wind_drift": [0.0, 0.0]}
GUST_AGENTS = [0, 1, 2, 3, 4]


def _travel(n: int) -> dict[str, Any]:
    return {"n_agents": n, "time": {"duration": 100.0},
            "metrics": {"cluster_radius": convergence_radius(n)}, "disturbance": _NO_DIST}


SCENARIOS: dict[str, CompareScenario] = {s.key: s for s in [
    CompareScenario(
        "mission", "paper mission, N = 20: 60 m square 150 m from p_O, 100 s (theory.md §14)",
        _travel(20), "travel"),
    CompareScenario(
        "mission_n10", "paper mission with N = 10", _travel(10), "travel"),
    CompareScenario(
        "mission_n50", "paper mission with N = 50", _travel(50), "travel"),
    CompareScenario(
        "cluster_start", "paper-cluster start: 30 m square about p_O, at rest, 60 s, N = 20",
        {"initial": dict(PRESETS["paper-cluster"]["initial"]), "time": {"duration": 60.0},
         "metrics": {"cluster_radius": convergence_radius(20)}, "disturbance": _NO_DIST},
        "near"),
    CompareScenario(
        "disturbed", "compact start (14 m square about p_O, at rest), 60 s, N = 20; wind, "
        "noise and a gust on 5 UAVs at t = 30 s (2 m/s impulse; 1 m kick on the unicycle)",
        {"initial": {"center": [0.0, 0.0], "side": 14.0, "speed": 0.0, "heading": "random"},
         "time": {"duration": 60.0},
         "metrics": {"cluster_radius": convergence_radius(20)},
         "disturbance": {"wind_accel": [0.05, 0.0], "wind_drift": [0.1, 0.0],
                         "accel_noise_std": 0.2, "drift_noise_std": 0.1,
                         "position_noise_std": 0.05,
                         "gusts": [{"t": 30.0, "dv": [2.0, 0.0], "agents": GUST_AGENTS}]}},
        "near",
        # the unicycle has no velocity state (its speed is commanded): the same gust acts on
        # it as a displacement, about what 2 m/s does in the 0.5 s before the loop reacts
        unicycle={"disturbance": {"gusts": [{"t": 30.0, "dp": [1.0, 0.0],
                                             "agents": GUST_AGENTS}]}}),
    CompareScenario(
        "cruise", "cruise stage alone (paper-cruise): N = 20 from 150 m, 60 s; the SMC "
        "reaching laws", {"stage": "cruise", "time": {"duration": 60.0},
                          "metrics": {"cluster_radius": convergence_radius(20)},
                          "disturbance": _NO_DIST}, "cruise"),
]}


# ------------------------------------------------------------------------------ methods
@dataclass(frozen=True)
class Method:
    key: str
    label: str
    kinds: tuple[str, ...]  # scenario kinds it runs on
    make: Callable[[CompareScenario], dict[str, Any]]  # config update for a scenario
    description: str = ""


def _paper(s: CompareScenario) -> dict[str, Any]:
    upd: dict[str, Any] = {"stage": "mission" if s.kind == "travel" else "cluster",
                           "cruise": {"law": "clrco"}, "field": {"schedule": "segmented"},
                           "cluster": {"form": "P"}}
    if s.kind == "near" and s.unicycle:  # the clustering stage alone: unicycle plant
        upd = deep_update(upd, s.unicycle)
    return upd


def _baseline(name: str, params: dict[str, Any] | None = None, **extra: Any
              ) -> Callable[[CompareScenario], dict[str, Any]]:
    def make(s: CompareScenario) -> dict[str, Any]:
        upd: dict[str, Any] = {"stage": "baseline",
                               "baseline": {"name": name, "params": dict(params or {})}}
        upd.update(extra)
        return upd
    return make


def _law(law: str) -> Callable[[CompareScenario], dict[str, Any]]:
    return lambda s: {"stage": "cruise", "cruise": {"law": law}}


WHOLE = ("travel", "near")
METHODS: dict[str, Method] = {m.key: m for m in [
    Method("paper", "paper (CL-RCO + segmented)", WHOLE, _paper,
           "cruise (CL-RCO SMC) then clustering (segmented η, rule A, form P); the clustering "
           "stage alone on a start near p_O"),
    Method("apf", "APF, fixed η", WHOLE,
           _baseline("apf", field={"schedule": "fixed"}),
           "plain APF, Eq. 6, fixed η_0 on the double integrator, damping 0.2"),
    Method("apf_amax5", "APF, fixed η, |a| ≤ 5", WHOLE,
           _baseline("apf", {"a_max": A_MAX}, field={"schedule": "fixed"}),
           "plain APF with the vehicle's acceleration limit |a| <= 5 m/s²"),
    Method("olfati_saber_1", "Olfati-Saber Alg. 1", WHOLE, _baseline("olfati_saber_1"),
           "Olfati-Saber (2006) Algorithm 1 (no γ-agent)"),
    Method("olfati_saber_2", "Olfati-Saber Alg. 2", WHOLE, _baseline("olfati_saber_2"),
           "Olfati-Saber (2006) Algorithm 2, static γ-agent at p_O"),
    Method("olfati_saber_2_amax5", "Olfati-Saber Alg. 2, |a| ≤ 5", WHOLE,
           _baseline("olfati_saber_2", {"a_max": A_MAX}),
           "Olfati-Saber Algorithm 2 with the vehicle's acceleration limit |a| <= 5 m/s²"),
    Method("boids", "boids + goal", WHOLE, _baseline("boids"),
           "Reynolds (1987) boids with a goal term at p_O"),
    Method("smc_clrco", "SMC CL-RCO (paper)", ("cruise",), _law("clrco"),
           "cruise SMC, CL-RCO reaching law (the paper's)"),
    Method("smc_exponential", "SMC exponential", ("cruise",), _law("exponential"),
           "cruise SMC, exponential reaching law (Gao & Hung 1993)"),
    Method("smc_sat", "SMC sat (boundary layer)", ("cruise",), _law("sat"),
           "cruise SMC, exponential law with sat(s/Φ), Φ = 0.05 (Slotine & Li 1991)"),
    Method("smc_super_twisting", "SMC super-twisting", ("cruise",), _law("super_twisting"),
           "cruise SMC, super-twisting (Levant 1993), k1 = 1.5, k2 = 1.1"),
]}


# ------------------------------------------------------------------------------ metrics
# (summary key, label, unit, better: "high" | "low" | "" (descriptive), theory.md §11 group)
METRICS: list[tuple[str, str, str, str]] = [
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
]
METRIC_KEYS = [m[0] for m in METRICS]


# ------------------------------------------------------------------------------ planning
@dataclass(frozen=True)
class Selection:
    methods: list[str]
    scenarios: list[str]
    seeds: int

    def pairs(self) -> list[tuple[str, str]]:
        return [(s, m) for s in self.scenarios for m in self.methods
                if SCENARIOS[s].kind in METHODS[m].kinds]


def select(methods: list[str] | None = None, scenarios: list[str] | None = None,
           seeds: int = 30) -> Selection:
    """Validate a selection (``None``: all); raises :class:`ConfigError` with one line."""
    methods = list(dict.fromkeys(methods)) if methods else list(METHODS)
    scenarios = list(dict.fromkeys(scenarios)) if scenarios else list(SCENARIOS)
    for m in methods:
        if m not in METHODS:
            raise ConfigError(f"--methods {m!r}: unknown method; allowed: {', '.join(METHODS)}")
    for s in scenarios:
        if s not in SCENARIOS:
            raise ConfigError(f"--scenario {s!r}: unknown scenario; allowed: "
                              f"{', '.join(SCENARIOS)}")
    if seeds < 1:
        raise ConfigError(f"--seeds {seeds}: must be >= 1")
    sel = Selection(methods, scenarios, seeds)
    if not sel.pairs():
        raise ConfigError(f"no method of {', '.join(methods)} runs on scenario "
                          f"{', '.join(scenarios)} (cruise-law methods smc_* run on 'cruise' "
                          "only; the others on every other scenario)")
    return sel


def case_config(scenario: str, method: str) -> dict[str, Any]:
    """Resolved config (JSON) of one (scenario, method) pair, validated."""
    s, m = SCENARIOS[scenario], METHODS[method]
    data = deep_update(copy.deepcopy(PRESETS[BASE_PRESET]), s.data)
    data = deep_update(data, m.make(s))
    data["name"] = f"{scenario}{SEP}{method}"
    data["description"] = f"{s.description} | {m.description}"
    return build_scenario(data, f"compare {scenario}/{method}").model_dump(mode="json")


def _leaves(d: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    free = {"cruise.law_params", "baseline.params"}
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict) and key not in free:
            out.update(_leaves(v, key + "."))
        else:
            out[key] = v
    return out


def _drop_none(v: Any) -> Any:
    """``None`` entries of dicts nested in a value removed (they are the schema defaults, e.g.
    a gust's ``dv``); TOML has no null."""
    if isinstance(v, dict):
        return {k: _drop_none(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [_drop_none(x) for x in v]
    return v


def sweep_toml(sel: Selection) -> str:
    """The sweep file of a selection: base ``paper-mission``, one ``[[zip]]`` table over every
    key where some case differs from the base, ``seeds = 0..N-1``."""
    import tomli_w

    base = _leaves(build_scenario(copy.deepcopy(PRESETS[BASE_PRESET])).model_dump(mode="json"))
    cases = [_leaves(case_config(s, m)) for s, m in sel.pairs()]
    keys = [k for k in base if k != "seed" and any(c[k] != base[k] for c in cases)]
    for k in keys:
        if any(c[k] is None for c in cases):  # pragma: no cover - guarded by the definitions
            raise ConfigError(f"compare: key {k!r} is None in some case (not expressible)")
    doc = {"name": "compare",
           "description": "uavswarm compare: methods x scenarios (generated by "
                          "uavswarm.studies.compare)",
           "seeds": sel.seeds,
           "base": {"preset": BASE_PRESET},
           "zip": [{k: [_drop_none(c[k]) for c in cases] for k in keys}],
           "execution": {"trajectories": True, "decimate": 10, "retries": 1}}
    return tomli_w.dumps(doc)


def build_sweep(sel: Selection) -> Any:
    """The validated, expanded :class:`~uavswarm.sweep.run.Sweep`; checks every case resolves to
    exactly its (scenario, method) config."""
    from uavswarm.sweep.spec import parse_sweep

    text = sweep_toml(sel)
    sweep = parse_sweep(text, "compare", ".")
    want = {f"{s}{SEP}{m}": {**case_config(s, m), "seed": 0} for s, m in sel.pairs()}
    for cfg in sweep.groups.values():
        if want.get(cfg["name"]) != cfg:  # pragma: no cover - a bug in the zip construction
            raise RuntimeError(f"compare: case {cfg['name']} did not resolve to its config")
    return sweep


# ------------------------------------------------------------------------------ analysis
def _traj_extras(path: Path, d0: float) -> dict[str, Any]:
    """Metrics and time series from one decimated trajectory."""
    import xarray as xr
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial.distance import pdist, squareform

    from uavswarm import metrics as M

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        t = ds["time"].values
        p = ds["position"].values
        v = ds["velocity"].values
    dist = squareform(pdist(p[-1]))
    n_groups, _ = connected_components(dist < d0, directed=False)
    half = t <= 0.5 * t[-1]
    op = M.order_parameter(v[half], v_min=0.05)
    iu = np.triu_indices(p.shape[1], 1)
    d_all = np.linalg.norm(p[:, :, None, :] - p[:, None, :, :], axis=-1)[:, iu[0], iu[1]]
    return {"groups": float(n_groups),
            "transit_order_parameter": float(np.nanmean(op)) if np.isfinite(op).any()
            else float("nan"),
            "t": t, "C_bar_t": 1.0 / d_all.mean(axis=-1), "dmin_t": d_all.min(axis=-1),
            "rmax_t": np.linalg.norm(p, axis=-1).max(axis=-1)}


def failure_reasons(row: dict[str, Any], kind: str) -> list[str]:
    """Why one seed fails its scenario (empty: it passes)."""
    if row.get("status") != "done":
        return [f"error: {row.get('error', '')}"]
    out = []
    if row.get("metric.collision_samples", 0) > 0:
        out.append("collision")
    if not np.isfinite(row.get("metric.time_to_cluster", np.nan)):
        out.append("no convergence within R")
    if kind == "cruise" and not np.isfinite(row.get("metric.cruise_reaching_time", np.nan)):
        out.append("|s| never reaches band")
    if row.get("metric.groups", 1) > 1:
        out.append("fragmented")
    return out


def analyse(out: Path, sel: Selection) -> tuple[Any, Any, dict[str, Any]]:
    """Per-seed rows (with trajectory extras and failure reasons), the long summary table and
    the mean time series per (scenario, method) for the plots."""
    import pandas as pd

    from uavswarm.sweep.store import load_results, read_manifest

    man = read_manifest(out / SWEEP_DIR)
    ids = {c["case_id"] for c in man["cases"]}
    df = load_results(out / SWEEP_DIR)
    df = df[df["case_id"].isin(ids)].copy()
    names = {gid: g["config"]["name"] for gid, g in man["groups"].items()}
    df["scenario"] = [names[g].split(SEP)[0] for g in df["group_id"]]
    df["method"] = [names[g].split(SEP)[1] for g in df["group_id"]]
    series: dict[tuple[str, str], list[dict[str, Any]]] = {}
    extra_cols: dict[str, list[float]] = {"metric.groups": [],
                                          "metric.transit_order_parameter": []}
    for row in df.itertuples(index=False):
        path = out / SWEEP_DIR / "trajectories" / f"{row.case_id}.nc"
        if row.status == "done" and path.is_file():
            d0 = man["groups"][row.group_id]["config"]["field"]["d0"]
            ex = _traj_extras(path, d0)
            series.setdefault((row.scenario, row.method), []).append(ex)
        else:
            ex = {"groups": float("nan"), "transit_order_parameter": float("nan")}
        extra_cols["metric.groups"].append(ex["groups"])
        extra_cols["metric.transit_order_parameter"].append(ex["transit_order_parameter"])
    for k, v in extra_cols.items():
        df[k] = v
    df["fail_reasons"] = ["; ".join(failure_reasons(r, SCENARIOS[r["scenario"]].kind))
                          for r in df.to_dict("records")]
    records = []
    for s, m in sel.pairs():
        g = df[(df["scenario"] == s) & (df["method"] == m)]
        ok = g[g["status"] == "done"]
        n_fail = int((g["fail_reasons"] != "").sum())
        counts: dict[str, int] = {}
        for reasons in g["fail_reasons"]:
            for r in filter(None, reasons.split("; ")):
                key = r if not r.startswith("error") else "error"
                counts[key] = counts.get(key, 0) + 1
        reason = ", ".join(f"{k} {v}/{len(g)}" for k, v in counts.items())
        for key in METRIC_KEYS:
            col = "metric." + key
            vals = ok[col].to_numpy(float) if col in ok else np.array([])
            r = mean_ci(vals)
            n, mean = r["n"], r["mean"]
            records.append({"scenario": s, "method": m, "metric": key, "n": n,
                            "seeds": len(g), "mean": mean, "ci95_lo": r["lo"],
                            "ci95_hi": r["hi"],
                            "status": FAIL if n_fail else "PASS", "failed_seeds": n_fail,
                            "fail_reason": reason})
    table = pd.DataFrame(records)
    mean_series = {}
    for key, items in series.items():
        tlen = min(len(x["t"]) for x in items)
        mean_series[key] = {"t": items[0]["t"][:tlen], **{
            k: np.nanmean(np.stack([x[k][:tlen] for x in items]), axis=0)
            for k in ("C_bar_t", "dmin_t", "rmax_t")},
            "dmin_t_min": np.nanmin(np.stack([x["dmin_t"][:tlen] for x in items]), axis=0)}
    return df, table, mean_series


# ------------------------------------------------------------------------------ reporting
def _fmt(x: float) -> str:
    if not np.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    a = abs(x)
    if a >= 1000 or a < 1e-3:
        return f"{x:.2e}"
    return f"{x:.3g}"


def cell(r: dict[str, Any]) -> str:
    if r["n"] == 0:
        return "n/a"
    s = _fmt(r["mean"])
    if r["n"] > 1 and np.isfinite(r["ci95_lo"]):
        s += f" [{_fmt(r['ci95_lo'])}, {_fmt(r['ci95_hi'])}]"
    if r["n"] < r["seeds"]:
        s += f" (n={r['n']})"
    return s


@dataclass(frozen=True)
class Winner:
    method: str  # a method key, or "tie"
    overlap: bool  # its 95 % interval overlaps the runner-up's
    only: bool = False  # the only passing method with a value
    better_failing: str = ""  # a FAILing method with a better mean, if any
    tied: tuple[str, ...] = ()  # the methods of a tie

    def text(self) -> str:
        lab = METHODS[self.method].label if self.method in METHODS else self.method
        if self.tied:
            lab = "tie: " + " = ".join(METHODS[m].label for m in self.tied)
        notes = []
        if self.only:
            notes.append("only passing method")
        elif self.overlap and self.method != "tie":
            notes.append("CI overlaps runner-up")
        if self.better_failing:
            notes.append(f"{METHODS[self.better_failing].label} better but FAILs")
        return lab + (f" ({'; '.join(notes)})" if notes else "")


def winners(table: Any, scenario: str) -> dict[str, Winner | None]:
    """Per metric with a direction: the best mean among the methods that pass ``scenario``
    (``None`` if none has a value; ``"tie"`` if the best two agree to 0.1 %), whether its 95 %
    interval overlaps the runner-up's, and a failing method with a better mean, if any."""
    out: dict[str, Winner | None] = {}
    sc = table[(table["scenario"] == scenario)]
    for key, _, _, better in METRICS:
        if not better:
            continue
        allrows = sc[(sc["metric"] == key) & (sc["n"] > 0)].sort_values(
            "mean", ascending=(better == "low"))
        rows = allrows[allrows["status"] == "PASS"]
        if rows.empty:
            out[key] = None
            continue
        best = rows.iloc[0]
        bf = ""
        if len(allrows) and allrows.iloc[0]["status"] != "PASS" and (
                allrows.iloc[0]["mean"] != best["mean"]):
            bf = str(allrows.iloc[0]["method"])
        if len(rows) == 1:
            out[key] = Winner(str(best["method"]), False, True, bf)
            continue
        second = rows.iloc[1]
        tol = 1e-3 * max(abs(best["mean"]), abs(second["mean"]))
        if abs(best["mean"] - second["mean"]) <= tol:
            tied = tuple(str(m) for m, v in zip(rows["method"], rows["mean"], strict=True)
                         if abs(v - best["mean"]) <= tol)
            out[key] = Winner("tie", True, False, bf, tied)
            continue
        lo_b, hi_b = sorted([best["ci95_lo"], best["ci95_hi"]])
        lo_s, hi_s = sorted([second["ci95_lo"], second["ci95_hi"]])
        overlap = bool(np.isfinite([lo_b, hi_b, lo_s, hi_s]).all()
                       and lo_b <= hi_s and lo_s <= hi_b)
        out[key] = Winner(str(best["method"]), overlap, False, bf)
    return out


def _esc(text: str) -> str:
    """A Markdown table cell: ``|`` escaped."""
    return text.replace("|", "\\|")


def markdown(table: Any, sel: Selection) -> str:
    """One Markdown table per scenario (metrics x methods) plus a winner list."""
    lines: list[str] = []
    for s in sel.scenarios:
        ms = [m for m in sel.methods if SCENARIOS[s].kind in METHODS[m].kinds]
        if not ms:
            continue
        sub = table[table["scenario"] == s]
        lines += [f"### `{s}` — {SCENARIOS[s].description}", ""]
        lines.append("| metric | " + " | ".join(_esc(METHODS[m].label) for m in ms) + " |")
        lines.append("|---|" + "---|" * len(ms))
        status = []
        for m in ms:
            r = sub[sub["method"] == m].iloc[0]
            status.append(f"**{FAIL}** ({_esc(r['fail_reason'])})" if r["status"] == FAIL
                          else f"PASS ({r['seeds']} seeds)")
        lines.append("| **status** | " + " | ".join(status) + " |")
        for key, label, unit, better in METRICS:
            rows = sub[sub["metric"] == key].set_index("method")
            if all(rows.loc[m, "n"] == 0 for m in ms):
                continue
            arrow = {"high": " ↑", "low": " ↓"}.get(better, "")
            u = f" [{unit}]" if unit else ""
            lines.append(f"| {_esc(label)}{u}{arrow} | "
                         + " | ".join(cell(rows.loc[m].to_dict()) for m in ms) + " |")
        lines.append("")
        w = winners(table, s)
        best = [f"{k}: {v.text()}" for k, v in w.items() if v is not None]
        if best:
            lines += ["Best among passing methods: " + "; ".join(best) + ".", ""]
    return "\n".join(lines)


def winner_summary(table: Any, sel: Selection) -> list[str]:
    """Per metric: the winner in each scenario (passing methods only)."""
    per: dict[str, list[str]] = {}
    for s in sel.scenarios:
        for k, v in winners(table, s).items():
            if v is not None:
                per.setdefault(k, []).append(f"{s}: {v.text()}")
    labels = {m[0]: m[1] for m in METRICS}
    return [f"- **{labels[k]}** — " + "; ".join(v) for k, v in per.items()]


def plots(series: dict[tuple[str, str], dict[str, Any]], sel: Selection, out: Path
          ) -> list[Path]:
    """Overlay plots per scenario: mean C̄(t), mean and worst min distance, max radius."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for s in sel.scenarios:
        keys = [(s, m) for m in sel.methods if (s, m) in series]
        if not keys:
            continue
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.2), constrained_layout=True)
        for key in keys:
            d = series[key]
            lab = METHODS[key[1]].label
            (ln,) = ax[0].plot(d["t"], d["C_bar_t"], label=lab)
            ax[1].semilogy(d["t"], d["dmin_t"], color=ln.get_color(), label=lab)
            ax[1].semilogy(d["t"], d["dmin_t_min"], color=ln.get_color(), ls=":", lw=0.8)
            ax[2].semilogy(d["t"], d["rmax_t"], color=ln.get_color(), label=lab)
        d_s = 0.3
        ax[1].set_ylim(bottom=0.05)  # a seed with UAVs on top of each other: clipped
        ax[1].axhline(d_s, color="k", lw=0.8, ls="--")
        ax[1].text(0, d_s * 1.1, "d_s", fontsize=8)
        r = convergence_radius(SCENARIOS[s].n_agents)
        ax[2].axhline(r, color="k", lw=0.8, ls="--")
        ax[2].text(0, r * 1.1, "R", fontsize=8)
        ax[0].set(xlabel="t [s]", ylabel="C̄ = 1/mean d_ij [1/m]", title="compactness (mean)")
        ax[1].set(xlabel="t [s]", ylabel="min d_ij [m]",
                  title="min distance (mean; dotted: worst seed; axis from 0.05 m)")
        ax[2].set(xlabel="t [s]", ylabel="max |p_i - p_O| [m]", title="swarm radius (mean)")
        ax[0].legend(fontsize=8)
        fig.suptitle(f"{s}: {SCENARIOS[s].description}", fontsize=9)
        p = out / f"overlay_{s}.png"
        fig.savefig(p, dpi=90)
        plt.close(fig)
        paths.append(p)
    return paths


@dataclass
class CompareReport:
    seconds_sweep: float
    seconds_total: float
    sweep_line: str
    cases: int
    files: list[Path]


def run_compare(sel: Selection, out: str | Path, *, workers: int | None = None,
                progress: bool = True) -> CompareReport:
    """Run (or resume) the comparison into ``out`` and write the tables and plots.

    Writes ``out/sweep/`` (the sweep engine's results and trajectories),
    ``out/compare_sweep.toml``, ``out/comparison.csv`` (long: scenario, method, metric, n,
    mean, 95 % interval, status, reason), ``out/per_seed.csv``, ``out/comparison.md``,
    ``out/overlay_<scenario>.png`` and ``out/compare.json`` (timings, selection)."""
    from uavswarm.sweep.run import run_sweep

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {str(out)!r} is a file; give a directory")
    t0 = time.perf_counter()
    sweep = build_sweep(sel)  # validates everything before anything is written
    rep = run_sweep(sweep, out / SWEEP_DIR, workers=workers, progress=progress)
    t1 = time.perf_counter()
    (out / "compare_sweep.toml").write_text(sweep.text)
    df, table, series = analyse(out, sel)
    keep = ["scenario", "method", "seed", "status", "fail_reasons", "error",
            *[c for c in df.columns if c.startswith("metric.")]]
    df[[c for c in keep if c in df.columns]].sort_values(["scenario", "method", "seed"]).to_csv(
        out / "per_seed.csv", index=False)
    table.to_csv(out / "comparison.csv", index=False)
    md = markdown(table, sel)
    win = winner_summary(table, sel)
    (out / "comparison.md").write_text(
        f"# uavswarm compare ({sel.seeds} seeds)\n\n{md}\n## Winner per metric\n\n"
        + "\n".join(win) + "\n")
    figs = plots(series, sel, out)
    t2 = time.perf_counter()
    meta = {"methods": sel.methods, "scenarios": sel.scenarios, "seeds": sel.seeds,
            "cases": len(sweep.cases), "seconds_sweep": t1 - t0, "seconds_total": t2 - t0,
            "sweep": rep.line(), "workers": workers}
    (out / "compare.json").write_text(json.dumps(meta, indent=1))
    files = [out / n for n in ("comparison.csv", "comparison.md", "per_seed.csv",
                               "compare_sweep.toml", "compare.json")] + figs
    return CompareReport(t1 - t0, t2 - t0, rep.line(), len(sweep.cases), files)
