"""What a real vehicle changes: the paper's claims 1 and 4 and the four effects of issue 11 on the
``quad`` plant against the point mass, paired by seed (same initial states).

    python -m uavswarm.studies.realism --out DIR [--seeds 30] [--n-agents 10]
    uavswarm realism --out DIR ...                                  (the same)

writes (each by rename) ``DIR/realism.json`` (every number), ``DIR/realism.md`` (the
tables, verdicts computed from the numbers) and ``DIR/realism-signals.png`` (command and ``s``
of one UAV, point mass vs quadrotor, same seed).  Runs: the cruise stage alone
(``paper-cruise``, ``cruise_duration`` s, tail = second half) for CL-RCO and the exponential
law on both plants (claim 1); the paper mission (150 s) on both plants (claim 4 and the
effects), then on ``quad`` with each option.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm import metrics as M
from uavswarm.config import load_scenario
from uavswarm.io.trajectory import atomic_write_text
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize
from uavswarm.stats import mean_ci, paired, wilson
from uavswarm.studies.results.verdicts import THRESHOLDS, mission_passes

Array = np.ndarray
PLANTS = ("mission_hybrid", "quad")
LABEL = {"mission_hybrid": "point mass", "quad": "quad (Crazyflie)"}
OPTIONS = {
    "drag feed-forward": ["plant.params.drag_feedforward=true"],
    "tracking-error governor (1 m)": ["cruise.governor_error_scale=1.0"],
    "rate-limited hand-off (2 m/s²)": ["cluster.v_rate_max=2.0"],
}


def _sets(plant: str, n: int, duration: float, extra: list[str]) -> list[str]:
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
    sd = list(range(seeds))
    cr = {p: {} for p in PLANTS}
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


def _g(x: float, nd: int = 3) -> str:
    return "—" if x is None or not np.isfinite(x) else f"{x:.{nd}g}"


def _ci(r: dict[str, float]) -> str:
    return f"{_g(r['mean'])} [{_g(r['lo'])}, {_g(r['hi'])}]"


def _esc(label: str) -> str:
    """A table label with its ``|`` (absolute values) escaped for Markdown."""
    return label.replace("|", "\\|")


def _m(a: Array) -> str:
    return _ci(mean_ci(a))


def render(s: dict[str, Any]) -> str:
    """The tables of ``s`` (from :func:`run_study`) as Markdown; every comparison word is
    computed from the numbers."""
    c1, c4 = s["claim1"], s["claim4"]
    lines = [f"N = {s['n_agents']}, {s['seeds']} paired seeds (seed i: same start on every "
             "plant and law); mean [95 % CI]; ratios are paired geometric means.", "",
             "| | point mass | quad (Crazyflie) |", "|---|---|---|"]
    pm, q = "mission_hybrid", "quad"
    rows = [
        ("claim 1: TV(a_cmd) ratio CL-RCO/exp.", _ci(c1[pm]["tv_ratio"]), _ci(c1[q]["tv_ratio"])),
        ("claim 1: band ratio CL-RCO/exp.", _ci(c1[pm]["band_ratio"]), _ci(c1[q]["band_ratio"])),
        ("claim 1: TV(rotor speeds) ratio", "—", _ci(c1[q]["rotor_tv_ratio"])),
        ("claim 1: reaching CL-RCO − exp. [s]", _ci(c1[pm]["reaching_diff"]),
         _ci(c1[q]["reaching_diff"])),
        ("claim 1: seeds reaching the band, exp. / CL-RCO",
         f"{c1[pm]['reached_exp']} / {c1[pm]['reached_clrco']} of {c1[pm]['n']}",
         f"{c1[q]['reached_exp']} / {c1[q]['reached_clrco']} of {c1[q]['n']}"),
        ("claim 1: min distance [m]", _ci(c1[pm]["min_distance"]), _ci(c1[q]["min_distance"])),
        ("claim 1: verdict", c1[pm]["verdict"], c1[q]["verdict"]),
        ("claim 4: collision-free seeds (2-D d_s; quad also 3-D at 100 Hz)",
         f"{c4[pm]['collision_free']['k']} of {c4[pm]['collision_free']['n']}",
         f"{c4[q]['collision_free']['k']} of {c4[q]['collision_free']['n']}"),
        ("claim 4: inside the 10 m cluster radius",
         f"{c4[pm]['clustered']['k']} of {c4[pm]['clustered']['n']}",
         f"{c4[q]['clustered']['k']} of {c4[q]['clustered']['n']}"),
        (f"claim 4: settled, oscillation RMS about the trend < {THRESHOLDS['claim4_osc_rms']} m",
         f"{c4[pm]['calm']['k']} of {c4[pm]['calm']['n']}",
         f"{c4[q]['calm']['k']} of {c4[q]['calm']['n']}"),
        ("claim 4: oscillation RMS about the trend [m]", _ci(c4[pm]["osc_rms"]),
         _ci(c4[q]["osc_rms"])),
        ("claim 4: post-settling peak-to-peak [m]", _ci(c4[pm]["osc_ptp"]), _ci(c4[q]["osc_ptp"])),
        ("claim 4: min distance [m]", _ci(c4[pm]["min_distance"]), _ci(c4[q]["min_distance"])),
        ("claim 4: verdict", c4[pm]["verdict"], c4[q]["verdict"]),
    ]
    lines += [f"| {_esc(a)} | {b} | {c} |" for a, b, c in rows]
    ms, opts = s["mission"], s["options"]
    cols = ["point mass", "quad", *opts]
    data = [ms[pm], ms[q], *opts.values()]
    keys = [("cruise: seeds whose |s| reaches the 0.05 band", None),
            ("cruise: sup|s| in the tail window [m/s]", "cruise_band"),
            ("cruise: max governor lead |p − p_r| [m]", "governor_lag_max"),
            ("cruise: zero crossings of s [1/s]", "cruise_zero_crossing_rate"),
            ("cruise: dominant frequency of s in the tail window [Hz]", "s_dominant_hz"),
            ("cruise: HF ratio of a_cmd (> 5 Hz)", "cruise_hf_ratio"),
            ("cruise: TV(a_cmd) [m/s³]", "cruise_tv_rate"),
            ("hand-off: max | |v| − |v_cmd| | in 3 s [m/s]", "handoff_speed_error"),
            ("hand-off: max tilt in 3 s [rad]", "handoff_max_tilt"),
            ("hand-off: saturated inner steps in 3 s", "handoff_saturated"),
            ("mission: max tilt [rad]", "max_tilt"),
            ("mission: min distance [m]", "min_distance"),
            ("mission: post-settling peak-to-peak [m]", "osc_ptp_mean"),
            ("mission: switch time [s]", "switch_time")]
    lines += ["", f"Effects on the paper mission (options on {s['option_seeds']} seeds):", "",
              "| | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for label, k in keys:
        if k is None:
            cells = [f"{int(np.sum(np.isfinite(d['cruise_reaching_time'])))} of "
                     f"{len(d['cruise_reaching_time'])}" for d in data]
        else:
            cells = [_m(d[k]) if k in d else "—" for d in data]
        lines.append(f"| {_esc(label)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _times(r: dict[str, float], what: str) -> str:
    """``r``'s mean as a multiple of the exponential law's, with the direction chosen from it."""
    m = r["mean"]
    if m is None or not np.isfinite(m):
        return f"its {what} ratio is undefined"
    word = "cuts" if r["hi"] < 1 else "raises" if r["lo"] > 1 else "leaves about unchanged"
    return f"CL-RCO {word} the {what} ({_g(m)}× the exponential law's)"


def words(s: dict[str, Any]) -> str:
    """The section's sentences, every direction and verdict read off ``s``."""
    c1, c4 = s["claim1"], s["claim4"]
    pm, q = "mission_hybrid", "quad"
    parts = [_times(c1[q]["tv_ratio"], "total variation of the command")]
    if "rotor_tv_ratio" in c1[q]:
        parts.append(_times(c1[q]["rotor_tv_ratio"], "total variation of the rotor speeds"))
    parts.append(_times(c1[q]["band_ratio"], "band sup|s| of the cruise's second half"))
    reach = (f"the exponential law ends inside the reaching band in {c1[q]['reached_exp']} of "
             f"{c1[q]['n']} seeds, CL-RCO in {c1[q]['reached_clrco']}")
    drag = s["drag"]
    cmp = ">" if drag["drag_at_v_cruise"] > drag["reaching_eps"] else "≤"
    verdicts = (f"Claim 1 {c1[pm]['verdict']} on the point mass and {c1[q]['verdict']} on the "
                f"quadrotor; claim 4 {c4[pm]['verdict']} on the point mass and "
                f"{c4[q]['verdict']} on the quadrotor.")
    return (f"On the quadrotor {', '.join(parts)}; {reach} (rotor drag at cruise speed "
            f"{_g(drag['drag_at_v_cruise'])} m/s² {cmp} the reaching gain ε = "
            f"{_g(drag['reaching_eps'])} m/s²). {verdicts}\n")


def section(s: dict[str, Any], command: str) -> str:
    """The ``realism`` section of ``docs/results.md``: the tables and the sentences of ``s``."""
    return ("## Claims 1 and 4 on a quadrotor\n\n"
            f"Generated by `{command}` (the `quad` plant: rotorpy's Crazyflie model and SE(3) "
            "controller, against the point mass from the same starts; `docs/realism.md` "
            "explains the models and what changes).\n\n" + render(s) + "\n" + words(s))


def write(s: dict[str, Any], out: Path, command: str, docs: Path | None = None) -> None:
    """``realism.json``, ``realism.md`` and ``realism-signals.png`` into ``out`` (each by
    rename); with ``docs``, the section of ``docs/results.md`` (between its markers)."""
    from uavswarm.io.sections import write_section

    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "realism.json", json.dumps(_jsonable(s), indent=1) + "\n")
    atomic_write_text(out / "realism.md", section(s, command))
    tmp = out / ".realism-signals.partial.png"
    plot_signals(s, tmp)
    tmp.replace(out / "realism-signals.png")
    if docs is not None:
        write_section(docs / "results.md", "realism", section(s, command))


def plot_signals(s: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for plant, style in (("mission_hybrid", "-"), ("quad", "-")):
        c = s["cruise"][plant]["clrco"]
        ax[0].plot(c["t"], c["a0"], style, lw=0.8, label=LABEL[plant])
        ax[1].plot(c["t"], c["s0"], style, lw=0.8, label=LABEL[plant])
    ax[0].set_ylabel("a_cmd,x of UAV 0 [m/s²]")
    ax[1].set_ylabel("s_x of UAV 0 [m/s]")
    ax[1].set_xlabel("t [s]")
    ax[0].legend()
    ax[0].set_title("cruise stage, CL-RCO, seed 0: point mass vs quadrotor")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items() if k not in ("t", "a0", "s0")}
    if isinstance(x, np.ndarray):
        return [None if not np.isfinite(v) else float(v) for v in x.ravel()]
    if isinstance(x, float | np.floating):
        return None if not np.isfinite(x) else float(x)
    return x


def _nan(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _nan(v) for k, v in x.items()}
    if isinstance(x, list):
        return np.array([np.nan if v is None else v for v in x], dtype=float)
    return np.nan if x is None else x


def load(path: Path) -> dict[str, Any]:
    """A ``realism.json`` back as :func:`run_study`'s dict (arrays, NaN for null)."""
    return _nan(json.loads(Path(path).read_text()))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--option-seeds", type=int, default=None)
    ap.add_argument("--n-agents", type=int, default=10)
    ap.add_argument("--cruise-duration", type=float, default=40.0)
    ap.add_argument("--docs", type=Path, default=None)
    a = ap.parse_args(argv)
    s = run_study(a.seeds, a.n_agents, a.cruise_duration, a.option_seeds)
    write(s, a.out, "uavswarm realism " + " ".join(argv or []), a.docs)
    print(section(s, "uavswarm realism"))


if __name__ == "__main__":
    main()
