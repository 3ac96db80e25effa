"""The realism study's report: the Markdown tables (:func:`render`), the sentences
(:func:`words`, every direction and verdict read off the numbers), the section of
``docs/results.md`` and the files ``realism.json``, ``realism.md``, ``realism-signals.png``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.io.trajectory import atomic_write_text
from uavswarm.stats import mean_ci
from uavswarm.studies.realism.study import LABEL
from uavswarm.studies.results.verdicts import THRESHOLDS

__all__ = ["load", "plot_signals", "render", "section", "words", "write"]

Array = np.ndarray


def _g(x: float, nd: int = 3) -> str:
    """``x`` to ``nd`` significant digits, ``—`` when missing or not finite."""
    return "—" if x is None or not np.isfinite(x) else f"{x:.{nd}g}"


def _ci(r: dict[str, float]) -> str:
    """An interval ``{"mean", "lo", "hi"}`` as ``mean [lo, hi]``."""
    return f"{_g(r['mean'])} [{_g(r['lo'])}, {_g(r['hi'])}]"


def _esc(label: str) -> str:
    """A table label with its ``|`` (absolute values) escaped for Markdown."""
    return label.replace("|", "\\|")


def _m(a: Array) -> str:
    """Mean and 95 % interval of the values ``a`` as ``mean [lo, hi]``."""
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
    """``a_cmd,x`` and ``s_x`` of UAV 0 in the CL-RCO cruise, seed 0, on both plants."""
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
    """``x`` as JSON values (arrays flattened, non-finite -> ``None``), without the plotted
    time series ``t``, ``a0``, ``s0``."""
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items() if k not in ("t", "a0", "s0")}
    if isinstance(x, np.ndarray):
        return [None if not np.isfinite(v) else float(v) for v in x.ravel()]
    if isinstance(x, float | np.floating):
        return None if not np.isfinite(x) else float(x)
    return x


def _nan(x: Any) -> Any:
    """The inverse of :func:`_jsonable` for numbers: lists become arrays, ``None`` NaN."""
    if isinstance(x, dict):
        return {k: _nan(v) for k, v in x.items()}
    if isinstance(x, list):
        return np.array([np.nan if v is None else v for v in x], dtype=float)
    return np.nan if x is None else x


def load(path: Path) -> dict[str, Any]:
    """A ``realism.json`` back as :func:`run_study`'s dict (arrays, NaN for null)."""
    return _nan(json.loads(Path(path).read_text()))
