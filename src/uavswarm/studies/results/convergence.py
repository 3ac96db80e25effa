"""Physical or numerical?  The key metrics of the cruise stage, the cluster stage and the
mission rerun with the plant step halved (``n_sub`` 4 -> 8, same ``Tc``) and with the control
period halved (``Tc`` -> ``Tc/2``), paired by seed.

Under zero-order hold RK4 integrates the held-input plant almost exactly, so the ``n_sub``
column mostly checks the integrator; the ``Tc`` column says which metrics belong to the sampled
loop (they move with ``Tc``: the residual chattering) and which are properties of the
continuous-time swarm (they converge as ``Tc`` shrinks: compactness, clearance, times).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uavswarm.stats import paired
from uavswarm.studies.results.common import Profile, run_preset

STAGES: dict[str, tuple[str, tuple[str, ...]]] = {
    "cruise exponential": ("paper-cruise", ("cruise_band", "cruise_tv_rate",
                                            "cruise_reaching_time_own")),
    "cruise clrco": ("paper-cruise", ("cruise_band", "cruise_tv_rate",
                                      "cruise_reaching_time_own")),
    "cluster segmented": ("paper-cluster", ("final_C_bar", "min_distance", "settling_time",
                                            "osc_detrended_rms_mean")),
    "mission": ("paper-mission", ("switch_time", "final_C_bar", "min_distance",
                                  "time_to_cluster", "osc_detrended_rms_mean")),
}


def _metrics(preset: str, sets: list[str], seeds: list[int], keys: tuple[str, ...]
             ) -> dict[str, np.ndarray]:
    from uavswarm.sim.summary import summarize

    summ = summarize(run_preset(preset, sets, seeds))
    return {k: np.array([d[k] for d in summ]) for k in keys}


def dt_convergence(prof: Profile, Tc: float = 0.05, n_sub: int = 4, n_seeds: int = 10
                   ) -> dict[str, Any]:
    """Per stage and metric: the seed-mean at (``Tc``, ``n_sub``), at ``2 n_sub`` and at
    ``Tc/2``, and the paired relative change ``b/a - 1`` (geometric mean, 95 % interval)."""
    seeds = list(range(min(n_seeds, prof.seeds)))
    durations = {"paper-cruise": prof.cruise_duration, "paper-cluster": prof.cluster_duration,
                 "paper-mission": prof.mission_duration}
    out: dict[str, Any] = {"Tc": Tc, "n_sub": n_sub, "seeds": len(seeds), "stages": {}}
    for name, (preset, keys) in STAGES.items():
        base = prof.base_sets(durations[preset])
        if name.startswith("cruise"):
            base.append(f'cruise.law="{name.split()[1]}"')
        if name.startswith("cluster"):
            base.append(f'field.schedule="{name.split()[1]}"')
        runs = {lab: _metrics(preset, [*base, f"time.Tc={tc}", f"time.n_sub={ns}"], seeds,
                              keys)
                for lab, (tc, ns) in {"base": (Tc, n_sub), "n_sub2": (Tc, 2 * n_sub),
                                      "Tc_half": (Tc / 2, n_sub)}.items()}
        out["stages"][name] = {
            k: {"base": float(np.nanmean(runs["base"][k])),
                "n_sub2": float(np.nanmean(runs["n_sub2"][k])),
                "Tc_half": float(np.nanmean(runs["Tc_half"][k])),
                "n_sub2_ratio": paired(runs["base"][k], runs["n_sub2"][k], "ratio"),
                "Tc_half_ratio": paired(runs["base"][k], runs["Tc_half"][k], "ratio")}
            for k in keys}
    return out
