"""The analysis of a finished comparison: per-seed rows with the two trajectory metrics and the
failure reasons, the long summary table (mean and Student-t 95 % interval over seeds per
scenario, method and metric) and the mean time series for the plots.

A seed *fails* a scenario if it collides (a sample with ``min d_ij < d_s``), does not converge
(never stays within the scenario's ``metrics.cluster_radius`` of ``p_O``; for the cruise stage
also: ``|s|`` never reaches its band), fragments (more than one group at the end) or raises; a
(scenario, method) cell with any failing seed is marked ``FAIL`` with the count per reason.
Nothing is ever dropped."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from uavswarm.stats import mean_ci
from uavswarm.studies.compare.cases import SEP
from uavswarm.studies.compare.selection import Selection, scenario_table

__all__ = ["FAIL", "SWEEP_DIR", "analyse", "failure_reasons", "summary_table", "traj_extras"]

SWEEP_DIR = "sweep"
"""The sweep engine's output directory inside the comparison's ``--out``."""
FAIL = "FAIL"
"""The status of a (scenario, method) cell with a failing seed."""
SERIES = ("C_bar_t", "dmin_t", "rmax_t")
"""The time series of :func:`traj_extras` averaged over seeds for the plots."""


def traj_extras(path: Path, d0: float) -> dict[str, Any]:
    """Metrics and time series from one decimated trajectory: the number of groups
    (connected components of the ``d_0``-disk graph at the end), the mean order parameter
    ``Φ = ||Σ v_i/||v_i|| || / N`` over the first half, and ``C̄(t) = 1/mean d_ij``,
    ``min d_ij(t)``, ``max |p_i - p_O|(t)``."""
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


def _per_seed(out: Path) -> tuple[Any, dict[tuple[str, str], list[dict[str, Any]]]]:
    """The sweep's rows of this comparison with scenario, method, the trajectory metrics and
    the failure reasons; and each (scenario, method)'s trajectory extras, one per seed."""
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
            ex = traj_extras(path, d0)
            series.setdefault((row.scenario, row.method), []).append(ex)
        else:
            ex = {"groups": float("nan"), "transit_order_parameter": float("nan")}
        extra_cols["metric.groups"].append(ex["groups"])
        extra_cols["metric.transit_order_parameter"].append(ex["transit_order_parameter"])
    for k, v in extra_cols.items():
        df[k] = v
    kinds = {s: e.kind for s, e in scenario_table().items()}
    df["fail_reasons"] = ["; ".join(failure_reasons(r, kinds[r["scenario"]]))
                          for r in df.to_dict("records")]
    return df, series


def summary_table(df: Any, sel: Selection) -> Any:
    """The long table: one row per (scenario, method, selected metric) with the number ``n`` of
    finite values over the finished seeds, their mean and 95 % interval, ``PASS``/``FAIL`` and
    the failure counts per reason."""
    import pandas as pd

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
        for key in sel.metrics:
            col = "metric." + key
            vals = ok[col].to_numpy(float) if col in ok else np.array([])
            r = mean_ci(vals)
            records.append({"scenario": s, "method": m, "metric": key, "n": r["n"],
                            "seeds": len(g), "mean": r["mean"], "ci95_lo": r["lo"],
                            "ci95_hi": r["hi"],
                            "status": FAIL if n_fail else "PASS", "failed_seeds": n_fail,
                            "fail_reason": reason})
    return pd.DataFrame(records)


def analyse(out: Path, sel: Selection) -> tuple[Any, Any, dict[Any, Any]]:
    """Per-seed rows (with trajectory extras and failure reasons), the long summary table and
    the mean time series per (scenario, method) for the plots (``dmin_t_min``: the worst seed's
    minimum distance)."""
    df, series = _per_seed(out)
    mean_series = {}
    for key, items in series.items():
        tlen = min(len(x["t"]) for x in items)
        mean_series[key] = {"t": items[0]["t"][:tlen], **{
            k: np.nanmean(np.stack([x[k][:tlen] for x in items]), axis=0) for k in SERIES},
            "dmin_t_min": np.nanmin(np.stack([x["dmin_t"][:tlen] for x in items]), axis=0)}
    return df, summary_table(df, sel), mean_series
