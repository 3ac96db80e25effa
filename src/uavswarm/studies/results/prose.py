"""Words computed from numbers: every comparison, direction or conclusion the results page
states is chosen here from the summary's intervals, never typed into the template.

Each helper reads a 95 % interval (``lo``, ``hi``) or a set of map cells and returns the
phrase the data support; :func:`facts` collects them for :mod:`.report`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.stats import spearmanr


def _finite(r: dict[str, Any] | None) -> bool:
    if not r:
        return False
    return all(isinstance(r.get(k), int | float) and math.isfinite(r[k]) for k in ("lo", "hi"))


def vs(r: dict[str, Any] | None, ref: float, above: str, below: str, same: str) -> str:
    """``above`` when the interval lies above ``ref``, ``below`` when below, else ``same``."""
    if not _finite(r):
        return same
    assert r is not None
    return above if r["lo"] > ref else below if r["hi"] < ref else same


def ratio_word(r: dict[str, Any] | None, above: str, below: str, same: str) -> str:
    """A paired ratio against 1."""
    return vs(r, 1.0, above, below, same)


def diff_word(r: dict[str, Any] | None, above: str, below: str, same: str) -> str:
    """A paired difference against 0."""
    return vs(r, 0.0, above, below, same)


def trend(x: Any, y: Any, up: str = "grows", down: str = "shrinks",
          flat: str = "shows no monotone trend") -> dict[str, Any]:
    """Direction of ``y`` against ``x`` over the finite pairs: Spearman ``ρ`` with ``up`` when
    ``ρ ≥ 0.5``, ``down`` when ``ρ ≤ -0.5``, ``flat`` otherwise (or with fewer than 3 pairs)."""
    x = np.asarray(x, float).ravel()
    y = np.asarray(y, float).ravel()
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
        return {"word": flat, "rho": float("nan"), "n": int(ok.sum())}
    rho = float(spearmanr(x[ok], y[ok])[0])
    return {"word": up if rho >= 0.5 else down if rho <= -0.5 else flat, "rho": rho,
            "n": int(ok.sum())}


def _grid(m: dict[str, Any], f: Any) -> np.ndarray:
    ys, xs = np.asarray(m["ys"], float), np.asarray(m["xs"], float)
    return f(ys[:, None] * np.ones((1, xs.size)), xs[None, :] * np.ones((ys.size, 1)))


def _num(v: Any) -> float:
    return float("nan") if v is None else float(v)


def _arr(v: Any) -> np.ndarray:
    return np.array([[_num(c) for c in row] for row in v], float)


def _cells(m: dict[str, Any], grade: Any, want: str) -> list[str]:
    g = np.asarray(grade, dtype=object)
    return [f"{m['y']} = {m['ys'][i]:g}, {m['x']} = {m['xs'][j]:g}"
            for i in range(g.shape[0]) for j in range(g.shape[1]) if g[i, j] == want]


def facts(s: dict[str, Any]) -> dict[str, Any]:
    """Every computed phrase of the results page, by claim (``"1"`` to ``"4"``; ``"dt"`` when
    the summary has the time-step convergence check)."""
    out: dict[str, Any] = {"1": claim1_facts(s), "2": claim2_facts(s), "3": claim3_facts(s),
                           "4": claim4_facts(s)}
    if "dt_convergence" in s:
        out["dt"] = dt_facts(s["dt_convergence"]["stages"])
    return out


def claim1_facts(s: dict[str, Any]) -> dict[str, Any]:
    """Claim 1 (CL-RCO against the exponential reaching law): the TV, band and reaching-time
    words, the trends over ``Tc·ε`` of the map, its cells by grade and the continuous-time
    reaching facts."""
    ch = s["chattering"]["clrco_vs_exponential"]
    mc1 = s["monte_carlo"]["cruise"]["paired"]["clrco"]
    m1 = s["maps"]["claim1"]
    cont = s["fig5"]["continuous"]
    tc_eps = _grid(m1, lambda y, x: y * x)
    tv = _arr(m1["tv_ratio"])
    slow = _arr(m1["reach_slowdown"])
    f1 = s["fig5"]["laws"]
    return {
        "tv": ratio_word(mc1["tv_ratio"], "higher than", "lower than",
                         "not distinguishable from"),
        "band": ratio_word(ch["band_ratio"], "wider than", "narrower than",
                           "not distinguishable from"),
        "reach": diff_word(mc1["reaching_diff"], "later than", "sooner than",
                           "no measurably later or sooner than"),
        "tv_trend": trend(tc_eps, tv),
        "slow_trend": trend(tc_eps, slow),
        "fails": _cells(m1, m1["grade"], "no"),
        "undecided": _cells(m1, m1["grade"], "undecided"),
        "holds_cells": _cells(m1, m1["grade"], "yes"),
        "cont_slower_small": cont["clrco_slower_below"],
        "cont_cross": cont["crossover_s0"],
        "fig5_s0_word": ("slower" if f1["clrco"]["reaching_time_exact"]
                         > f1["exponential"]["reaching_time_exact"] else "faster"),
    }


def claim2_facts(s: dict[str, Any]) -> dict[str, Any]:
    """Claim 2 (Proposition 1, outer UAVs oscillate more): stability, the outer/inner and
    correlation words, segmented against fixed, the map's trends over kick and damping."""
    lf = s["prop1"]["linear"]["fixed"]
    kf = s["prop1"]["kick"]["fixed"]
    m2 = s["maps"]["claim2"]
    stable = lf["n_unstable"] == 0 and kf["frac_minimum"] == 1.0
    return {
        "stable": stable,
        "outer": ratio_word(kf["ratio_rms"], "more", "less", "neither measurably more nor less"),
        "corr": diff_word(kf["rho_rms"], "grows", "falls", "shows no measurable trend"),
        "seg_vs_fixed": ratio_word(s["prop1"]["kick"]["segmented_vs_fixed_amplitude"],
                                   "larger", "smaller", "not distinguishable"),
        "map_trend_kick": trend(_grid(m2, lambda y, x: x), _arr(m2["ratio"])),
        "map_trend_damping": trend(_grid(m2, lambda y, x: y), _arr(m2["ratio"])),
    }


def claim3_facts(s: dict[str, Any]) -> dict[str, Any]:
    """Claim 3 (segmented coefficients, a more compact cluster): the compactness, oscillation,
    drift and reversal words, the map's trends over ``k`` and cells by grade, and the largest
    detrended oscillation (also as a fraction of the settle band)."""
    kp = s["monte_carlo"]["cluster"]["paired"]["segmented"]
    m3 = s["maps"]["claim3"]
    out: dict[str, Any] = {
        "compact": ratio_word(kp["cbar_ratio"], "more", "less", "not measurably more or less"),
        "osc": ratio_word(kp["osc_ratio"], "more", "less", "neither measurably more nor less"),
        "drift": ratio_word(kp["drift_ratio"], "larger", "smaller", "not distinguishable"),
        "reversal": diff_word(kp["reversal_diff"], "more", "fewer",
                              "no measurably different number of"),
        "cbar_trend_k": trend(_grid(m3, lambda y, x: x), _arr(m3["cbar_ratio"])),
        "osc_trend_k": trend(_grid(m3, lambda y, x: x), _arr(m3["osc_ratio"])),
        "fails": _cells(m3, m3["grade"], "no"),
        "undecided": _cells(m3, m3["grade"], "undecided"),
        "holds_cells": _cells(m3, m3["grade"], "yes"),
    }
    sch = s["monte_carlo"]["cluster"]["schedules"]
    osc_max = max(_num(sch[k]["osc_detrended_rms_mean"]["mean"]) for k in ("fixed", "segmented"))
    out["osc_max"] = osc_max
    out["osc_max_frac_band"] = osc_max / s["setup"]["cluster"]["settle_band"]
    return out


def claim4_facts(s: dict[str, Any]) -> dict[str, Any]:
    """Claim 4 (the mission): in how many map cells the CL-RCO cruise passes more or less
    often than the exponential one, the sentence that says so, and the failing cells."""
    m4 = s["maps"]["claim4"]
    pc, pe = _arr(m4["pass_frac"]["clrco"]), _arr(m4["pass_frac"]["exponential"])
    better = int(np.sum(pc > pe))
    worse = int(np.sum(pc < pe))
    return {
        "clrco_better_cells": better, "clrco_worse_cells": worse,
        "contribution": ("does better than the exponential cruise" if better > worse
                         else "does worse than the exponential cruise"
                         if worse > better else
                         "does no better and no worse than the exponential cruise"
                         if better == 0 else "is better in some cells and worse in others"),
        "fails_clrco": _cells(m4, m4["grade"]["clrco"], "no"),
        "fails_exp": _cells(m4, m4["grade"]["exponential"], "no"),
    }


def dt_facts(st: dict[str, Any]) -> dict[str, Any]:
    """The time-step check of the stages ``st``: the largest relative change with ``n_sub = 2``,
    the observed order ``log2(band(Tc) / band(Tc/2))`` of each cruise law's band, and each other
    stage's relative change per metric when ``Tc`` is halved."""
    nsub = [abs(_num(v["n_sub2_ratio"]["mean"]) - 1) for r in st.values() for v in r.values()
            if v["n_sub2_ratio"]["mean"] is not None]
    expo = {}
    for law in ("exponential", "clrco"):
        b = st[f"cruise {law}"]["cruise_band"]
        expo[law] = math.log(_num(b["base"]) / _num(b["Tc_half"])) / math.log(2.0)
    cont_keys = {name: {k: abs(_num(v["Tc_half_ratio"]["mean"]) - 1) for k, v in r.items()}
                 for name, r in st.items() if not name.startswith("cruise")}
    return {"max_nsub_change": max(nsub) if nsub else float("nan"),
            "band_exponent": expo, "Tc_change": cont_keys}
