"""The claims' verdicts, with every threshold behind a word in one place (:data:`THRESHOLDS`).

Each comparison is read three ways from its 95 % interval (:func:`uavswarm.stats.decide`):
``yes`` (the whole interval on the claim's side of the threshold), ``no`` (the whole interval
on the other side) or ``undecided`` (it straddles the threshold, or too few seeds).  A claim's
verdict combines the paper point with the cells of its regime map:

* **holds** -- the paper point and every map cell say ``yes``;
* **holds only when** -- the paper point or some cells say ``yes`` (the map says where);
* **holds only in part** -- one part of a two-part claim says ``yes`` at the paper point;
* **undecided** -- nothing says ``yes`` and the paper point is undecided;
* **does not hold under our reconstruction** -- otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from uavswarm.stats import Decision, decide, wilson

#: Effect-size thresholds behind each verdict (ours; stated in docs/results.md).
THRESHOLDS: dict[str, float] = {
    # claim 1: CL-RCO/exponential TV-rate and band ratios below this (upper bound) ...
    "claim1_tv_ratio": 0.1,
    # ... and the CL-RCO reaching time may exceed the exponential one by at most this fraction
    # of the exponential reaching time (upper bound of the paired difference)
    "claim1_reach_slowdown": 0.10,
    # claim 2: outer/inner amplitude ratio above this (lower bound)
    "claim2_ratio": 1.2,
    # claim 3: segmented/fixed C̄ ratio above this (lower bound) and detrended-oscillation
    # ratio below this (upper bound)
    "claim3_cbar_ratio": 1.0,
    "claim3_osc_ratio": 1.0,
    # claim 4 (ours): settled-window oscillation about the trend below this [m]
    "claim4_osc_rms": 0.05,
}


def combine(parts: Iterable[Decision]) -> Decision:
    """``no`` if any part is ``no``, ``yes`` if all are ``yes``, else ``undecided``."""
    ps = list(parts)
    if "no" in ps:
        return "no"
    return "yes" if all(p == "yes" for p in ps) else "undecided"


def grade_claim1_cell(tv: dict, band: dict, reach_diff: dict, t_exp: float) -> Decision:
    """Claim 1 at one point: both chattering ratios below the threshold and the reaching-time
    difference's upper bound within the tolerated slowdown."""
    th = THRESHOLDS
    return combine([decide(tv, th["claim1_tv_ratio"], "below"),
                    decide(band, th["claim1_tv_ratio"], "below"),
                    decide(reach_diff, th["claim1_reach_slowdown"] * t_exp, "below")])


def grade_claim2_cell(ratio: dict) -> Decision:
    return decide(ratio, THRESHOLDS["claim2_ratio"], "above")


def grade_claim3_cell(cbar: dict, osc: dict) -> Decision:
    return combine([decide(cbar, THRESHOLDS["claim3_cbar_ratio"], "above"),
                    decide(osc, THRESHOLDS["claim3_osc_ratio"], "below")])


def mission_passes(collision_samples: Any, final_max_radius: Any, osc_rms: Any,
                   cluster_radius: float) -> np.ndarray:
    """Per seed, claim 4's three conditions: no sample below ``d_s``, every UAV inside the
    cluster radius at the end, and settled (a settled window exists) with its oscillation
    about the trend below ``claim4_osc_rms``."""
    col = np.asarray(collision_samples, float)
    rad = np.asarray(final_max_radius, float)
    osc = np.asarray(osc_rms, float)
    with np.errstate(invalid="ignore"):
        return (col == 0) & (rad <= cluster_radius) & np.isfinite(osc) & (
            osc < THRESHOLDS["claim4_osc_rms"])


def _counts(grades: Any) -> dict[str, int]:
    g = np.asarray(grades, dtype=object).ravel()
    return {k: int(np.sum(g == k)) for k in ("yes", "no", "undecided")}


def overall(point: dict[str, Decision], grades: Any) -> str:
    """The verdict word from the paper point's parts and the map cells' grades."""
    p = combine(point.values())
    c = _counts(grades)
    total = sum(c.values())
    if p == "yes" and c["yes"] == total:
        return "holds"
    if p == "yes" or c["yes"] > 0:
        return "holds only when"
    if len(point) > 1 and any(v == "yes" for v in point.values()):
        return "holds only in part"
    if p == "undecided":
        return "undecided"
    return "does not hold under our reconstruction"


def verdicts(s: dict[str, Any]) -> dict[str, Any]:
    """The four claims from the summary numbers (``s``: the summary dict of the pipeline)."""
    th = THRESHOLDS
    out: dict[str, Any] = {}
    # claim 1 (paper): the paper point from the Monte-Carlo sweep, the map with the same test
    cp = s["monte_carlo"]["cruise"]
    pr = cp["paired"]["clrco"]
    ch = s["chattering"]["clrco_vs_exponential"]
    t_exp = cp["laws"]["exponential"]["cruise_reaching_time_own"]["mean"]
    p1 = {"chattering_removed": combine([decide(pr["tv_ratio"], th["claim1_tv_ratio"], "below"),
                                         decide(ch["band_ratio"], th["claim1_tv_ratio"],
                                                "below")]),
          "not_slower": decide(pr["reaching_diff"], th["claim1_reach_slowdown"] * t_exp,
                               "below")}
    m1 = s["maps"]["claim1"]
    out["1"] = {"verdict": overall(p1, m1["grade"]), "point": p1, "source": "paper",
                "tv_ratio": pr["tv_ratio"], "band_ratio": ch["band_ratio"],
                "reaching_diff": pr["reaching_diff"], "reach_exp_mean": t_exp,
                "map": _counts(m1["grade"])}
    # claim 2 (paper, Proposition 1)
    k = s["prop1"]["kick"]["fixed"]
    p2 = {"outer_more": grade_claim2_cell(k["ratio_rms"])}
    m2 = s["maps"]["claim2"]
    out["2"] = {"verdict": overall(p2, m2["grade"]), "point": p2, "source": "paper",
                "ratio_rms": k["ratio_rms"], "rho_rms": k["rho_rms"],
                "n_unstable": s["prop1"]["linear"]["fixed"]["n_unstable"],
                "frac_minimum": k["frac_minimum"], "map": _counts(m2["grade"])}
    # claim 3 (paper)
    kp = s["monte_carlo"]["cluster"]["paired"]["segmented"]
    p3 = {"more_compact": decide(kp["cbar_ratio"], th["claim3_cbar_ratio"], "above"),
          "less_oscillating": decide(kp["osc_ratio"], th["claim3_osc_ratio"], "below")}
    m3 = s["maps"]["claim3"]
    out["3"] = {"verdict": overall(p3, m3["grade"]), "point": p3, "source": "paper",
                "cbar_ratio": kp["cbar_ratio"], "osc_ratio": kp["osc_ratio"],
                "drift_ratio": kp["drift_ratio"], "map": _counts(m3["grade"])}
    # claim 4 (ours: the paper states the two-stage mission, the test is ours)
    mr = s["monte_carlo"]["mission"]["raw"]
    ok = mission_passes(mr["collision_samples"], mr["final_max_radius"],
                        mr["osc_detrended_rms_mean"], s["mission"]["cluster_radius"])
    n = int(ok.size)
    nocol = int(np.sum(np.asarray(mr["collision_samples"], float) == 0))
    inside = int(np.sum(np.asarray(mr["final_max_radius"], float)
                        <= s["mission"]["cluster_radius"]))
    settled = int(np.sum(np.isfinite(np.asarray(mr["osc_detrended_rms_mean"], float))))
    p4: dict[str, Decision] = {"all_seeds_pass": "yes" if ok.all() else "no"}
    m4 = s["maps"]["claim4"]
    out["4"] = {"verdict": overall(p4, m4["grade"]["clrco"]), "point": p4, "source": "ours",
                "passing": wilson(int(ok.sum()), n), "collision_free": wilson(nocol, n),
                "clustered": wilson(inside, n), "settled": wilson(settled, n),
                "min_distance": s["monte_carlo"]["mission"]["stats"]["min_distance"],
                "osc_rms": s["monte_carlo"]["mission"]["stats"]["osc_detrended_rms_mean"],
                "map": _counts(m4["grade"]["clrco"]),
                "map_exponential": _counts(m4["grade"]["exponential"])}
    return out
