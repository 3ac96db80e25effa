"""The runs and verdicts of the realism study: the cruise stage alone for CL-RCO and the
exponential law on the point mass and the ``quad`` plant (claim 1; tail = second half), the
paper mission (150 s) on both plants (claim 4 and the four effects of issue 11), then on
``quad`` with each option (:data:`OPTIONS`); paired by seed (same initial states)."""

from __future__ import annotations

from typing import Any

import numpy as np

from uavswarm import metrics as M
from uavswarm.config import load_scenario
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize
from uavswarm.stats import mean_ci, paired, wilson
from uavswarm.studies.results.verdicts import THRESHOLDS, mission_passes

__all__ = ["LABEL", "OPTIONS", "PLANTS", "claim1", "claim4", "cruise_case",
           "dominant_frequency", "mission_case", "run_study"]

Array = np.ndarray
PLANTS = ("mission_hybrid", "quad")
"""The compared plants: the point mass (the paper's hybrid mission plant) and the quadrotor."""
LABEL = {"mission_hybrid": "point mass", "quad": "quad (Crazyflie)"}
"""How the tables name each plant."""
OPTIONS = {
    "drag feed-forward": ["plant.params.drag_feedforward=true"],
    "tracking-error governor (1 m)": ["cruise.governor_error_scale=1.0"],
    "rate-limited hand-off (2 m/s²)": ["cluster.v_rate_max=2.0"],
}
"""The quadrotor options run on the mission, by name: their config overrides."""


def _sets(plant: str, n: int, duration: float, extra: list[str]) -> list[str]:
    """The overrides of one run: the plant (``auto`` for the point mass), ``N``, the duration
    and ``extra``."""
    name = plant if plant != "mission_hybrid" else "auto"
    return [f"plant.name={name}", f"n_agents={n}", f"time.duration={duration}", *extra]


def cruise_case(plant: str, law: str, seeds: list[int], n: int, duration: float
                ) -> dict[str, Any]:
    """Cruise stage alone: tail (second half) chattering metrics per seed."""
    cfg = load_scenario(preset="paper-cruise",
                        overrides=_sets(plant, n, duration, [f'cruise.law="{law}"']))
    run = run_scenario(cfg, seeds=seeds)
    res, t0 = run.result, duration / 2
    summ = summarize(run)
    out = {"tv_rate": M.total_variation_rate(res.signals["a_cmd"], res.t, t0),
           "band": M.quasi_sliding_band(res.signals["s"], res.t, t0),
           "zero_crossings": M.zero_crossing_rate(res.signals["s"], res.t, t0),
           "hf_power": M.hf_power(res.signals["a_cmd"], res.t, t0, cfg.metrics.hf_cutoff)[0],
           "reaching_time": np.array([d["cruise_reaching_time"] for d in summ]),
           "min_distance": np.array([d["min_distance"] for d in summ]),
           "collision_samples": np.array([d["collision_samples"] for d in summ])}
    if "rotor_speeds" in res.signals:
        out["rotor_tv_rate"] = M.total_variation_rate(res.signals["rotor_speeds"], res.t, t0)
        out["collision_samples_3d"] = np.array([d["collision_samples_3d"] for d in summ])
    out["t"], out["a0"], out["s0"] = res.t, res.signals["a_cmd"][0, :, 0, 0], \
        res.signals["s"][0, :, 0, 0]
    return out


def dominant_frequency(s: Array, t: Array, t_start: Array) -> Array:
    """Per seed ``b``, the frequency [Hz] of the largest periodogram peak of ``s`` (mean
    removed) on ``t >= t_start[b]``, averaged over UAV-axis channels: a limit cycle shows as
    one low peak, sample-to-sample switching at the Nyquist rate ``1/(2 T_c)``."""
    from scipy.signal import periodogram

    out = np.full(s.shape[0], np.nan)
    for b in range(s.shape[0]):
        m = (t >= t_start[b]) & np.all(np.isfinite(s[b]), axis=(-1, -2))
        if m.sum() < 8:
            continue
        w = s[b][m].reshape(int(m.sum()), -1)
        f, pxx = periodogram(w - w.mean(axis=0), fs=1.0 / float(np.median(np.diff(t[m]))),
                             axis=0)
        out[b] = float(np.mean(f[1:][np.argmax(pxx[1:], axis=0)]))
    return out


def mission_case(plant: str, seeds: list[int], n: int, extra: list[str]) -> dict[str, Any]:
    """Paper mission: claim-4 metrics and the four effects, per seed."""
    cfg = load_scenario(preset="paper-mission", overrides=_sets(plant, n, 150.0, extra))
    run = run_scenario(cfg, seeds=seeds)
    res, t = run.result, run.result.t
    summ = summarize(run)
    col = {k: np.array([d.get(k, np.nan) for d in summ]) for k in summ[0]}
    stage = res.signals["stage"]
    cruise = (stage == 0)[..., None, None]
    e = np.where(cruise, res.x[..., :2] - res.signals["p_ref"], np.nan)
    out: dict[str, Any] = {k: col[k] for k in (
        "switch_time", "min_distance", "collision_samples", "final_max_radius", "osc_ptp_mean",
        "osc_detrended_rms_mean",
        "final_C_bar", "settling_time", "cruise_reaching_time", "cruise_band",
        "cruise_tv_rate", "cruise_zero_crossing_rate", "cruise_hf_ratio", "cruise_hf_power")}
    out["governor_lag_max"] = np.nanmax(np.linalg.norm(e, axis=-1), axis=(-1, -2))
    s_cr = np.where(cruise, res.signals["s"], np.nan)
    out["s_dominant_hz"] = dominant_frequency(s_cr, t, col["cruise_window_start"])
    v = run.plant.velocities(res.x) if "velocity" not in res.signals else res.signals["velocity"]
    speed = np.linalg.norm(v, axis=-1)
    win = [(t >= ts) & (t <= ts + 3.0) for ts in col["switch_time"]]
    v_cmd = res.signals["v_cmd"]
    out["handoff_speed_error"] = np.array([np.nanmax(np.abs(speed[b][w] - np.abs(
        v_cmd[b][w]))) if w.any() else np.nan for b, w in enumerate(win)])
    if "tilt" in res.signals:
        for k in ("collision_samples_3d", "min_distance_3d", "max_tilt",
                  "motor_saturated_fraction", "max_altitude_error"):
            out[k] = col[k]
        out["handoff_max_tilt"] = np.array([np.max(res.signals["tilt"][b][w]) if w.any()
                                            else np.nan for b, w in enumerate(win)])
        out["handoff_saturated"] = np.array([np.mean(res.signals["motor_saturated"][b][w])
                                             if w.any() else np.nan
                                             for b, w in enumerate(win)])
    return out


def claim1(cr: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Claim 1 per plant: CL-RCO against the exponential law, paired by seed."""
    th = THRESHOLDS
    out = {}
    for plant in PLANTS:
        ex, cl = cr[plant]["exponential"], cr[plant]["clrco"]
        tv = paired(ex["tv_rate"], cl["tv_rate"], "ratio")
        band = paired(ex["band"], cl["band"], "ratio")
        reach = paired(ex["reaching_time"], cl["reaching_time"], "diff")
        reach_exp = mean_ci(ex["reaching_time"])
        reached = int(np.sum(np.isfinite(ex["reaching_time"]) & np.isfinite(
            cl["reaching_time"])))
        n = len(ex["tv_rate"])
        chat_ok = tv["hi"] < th["claim1_tv_ratio"] and band["hi"] < th["claim1_tv_ratio"]
        slow_ok = reached == n and reach["hi"] <= th["claim1_reach_slowdown"] * reach_exp["mean"]
        row = {"tv_ratio": tv, "band_ratio": band, "reaching_diff": reach,
               "reach_exp": reach_exp, "reached_both": reached, "n": n,
               "reached_exp": int(np.sum(np.isfinite(ex["reaching_time"]))),
               "reached_clrco": int(np.sum(np.isfinite(cl["reaching_time"]))),
               "min_distance": mean_ci(np.minimum(ex["min_distance"], cl["min_distance"])),
               "collision_free": wilson(int(np.sum((ex["collision_samples"] == 0)
                                                   & (cl["collision_samples"] == 0))), n)}
        if "rotor_tv_rate" in cl:
            row["rotor_tv_ratio"] = paired(ex["rotor_tv_rate"], cl["rotor_tv_rate"], "ratio")
        row["verdict"] = ("holds" if chat_ok and slow_ok else
                          "chattering removed, reaching not comparable" if chat_ok and
                          reached < n else "chattering removed, but slower" if chat_ok else
                          "does not hold")
        out[plant] = row
    return out


def claim4(ms: dict[str, Any], cluster_radius: float = 10.0) -> dict[str, Any]:
    """Claim 4 with the point mass's criterion (:func:`results.verdicts.mission_passes`: no
    sample below ``d_s``, inside the cluster radius, settled-window oscillation about the trend
    below ``claim4_osc_rms``); on a quadrotor plant the 3-D inner-rate check must pass too."""
    n = len(ms["min_distance"])
    col = np.asarray(ms["collision_samples"], float)
    if "collision_samples_3d" in ms:
        col = col + np.asarray(ms["collision_samples_3d"], float)
    passes = mission_passes(col, ms["final_max_radius"], ms["osc_detrended_rms_mean"],
                            cluster_radius)
    nocol = int(np.sum(col == 0))
    inside = int(np.sum(np.asarray(ms["final_max_radius"]) <= cluster_radius))
    with np.errstate(invalid="ignore"):
        calm = int(np.sum(np.asarray(ms["osc_detrended_rms_mean"])
                          < THRESHOLDS["claim4_osc_rms"]))
    ok = int(passes.sum()) == n
    return {"verdict": "holds" if ok else "holds only in part" if nocol == n else
            "does not hold", "collision_free": wilson(nocol, n), "clustered": wilson(inside, n),
            "calm": wilson(calm, n), "passes": wilson(int(passes.sum()), n),
            "min_distance": mean_ci(ms["min_distance"]), "osc_ptp": mean_ci(ms["osc_ptp_mean"]),
            "osc_rms": mean_ci(ms["osc_detrended_rms_mean"]),
            "switch_time": mean_ci(ms["switch_time"])}


def run_study(seeds: int = 30, n_agents: int = 10, cruise_duration: float = 40.0,
              option_seeds: int | None = None, progress: Any = print) -> dict[str, Any]:
    """The whole study on seeds ``0..seeds-1`` (the options on the first ``option_seeds``):
    every run's numbers, the verdicts of claims 1 and 4 per plant and the Crazyflie's drag
    figures; ``progress`` is called with a line before each run."""
    sd = list(range(seeds))
    cr: dict[str, dict[str, Any]] = {p: {} for p in PLANTS}
    for plant in PLANTS:
        for law in ("exponential", "clrco"):
            progress(f"cruise {law} on {plant}")
            cr[plant][law] = cruise_case(plant, law, sd, n_agents, cruise_duration)
    ms = {}
    for plant in PLANTS:
        progress(f"mission on {plant}")
        ms[plant] = mission_case(plant, sd, n_agents, [])
    osd = sd[: option_seeds or seeds]
    opts = {}
    for name, extra in OPTIONS.items():
        progress(f"mission on quad with {name}")
        opts[name] = mission_case("quad", osd, n_agents, extra)
    from uavswarm.vehicles.params import vehicle

    cf = vehicle("crazyflie")
    clrco_eps = load_scenario(preset="paper-cruise").cruise.law_kwargs()["eps"]
    return {"seeds": seeds, "option_seeds": len(osd), "n_agents": n_agents,
            "cruise_duration": cruise_duration, "cruise": cr, "mission": ms, "options": opts,
            "claim1": claim1(cr), "claim4": {p: claim4(ms[p]) for p in PLANTS},
            "drag": {"hover_drag_rate": cf.hover_drag_rate,
                     "drag_at_v_cruise": cf.hover_drag_rate * 10.0, "reaching_eps": clrco_eps,
                     "max_horizontal_accel": cf.max_horizontal_accel}}
