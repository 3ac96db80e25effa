"""Summary metrics of a finished run: one flat ``{name: float}`` dict per batch member.

This is what ``metrics.json`` and the sweep tables hold.  Every entry is computed from the
recorded trajectory by the array functions of :mod:`uavswarm.metrics`; windows (*ours*):

* cruise chattering: the last ``tail_fraction`` of the post-reaching part of the cruise stage,
  i.e. of ``[t_r, t_end]`` where ``t_r`` is the reaching time (``max|s|`` stays below
  ``metrics.s_band`` from then on) -- late enough that ``sup|s|`` measures the residual band, not
  the reaching threshold; if ``s`` never reaches the band, the last ``tail_fraction`` of the
  cruise stage;
* reaching into the law's own band: ``cruise_reaching_time_own``, the time after which
  ``max|s|`` stays below ``cruise_reach_band = max(s_band, 2 sup|s|)`` (sup over the last
  ``tail_fraction`` of the cruise), a criterion a law with a wide residual band still meets;
* oscillation: the last ``tail_fraction`` of the final stage (``osc_ptp_*``, ``osc_rms_*``),
  and each run's settled window, decided from its data (:func:`settled_oscillation`);
* connectivity and deviation energy: the proximity graph of radius 1.5 (connectivity) or 1.2
  (deviation energy, Olfati-Saber's ``r = 1.2 d``) times the final mean nearest-neighbour
  distance, which is also the reference spacing ``d`` of the deviation energy.

Users add entries with :func:`register_summary`: a function ``(ctx) -> dict[str, array (B,)]``
(registry :data:`summary_entries`), or register a snapshot metric in
:data:`uavswarm.metrics.metric_functions` with a ``summary`` key.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, cast

import numpy as np

from uavswarm import metrics as M
from uavswarm import resilience as R
from uavswarm.registry import Registry
from uavswarm.sim.mission import Run, leg_of, velocities_of

Array = np.ndarray


@dataclass(frozen=True)
class Context:
    """What a summary entry may read: the run and its recorded arrays ``(B, T, ...)``."""

    run: Run
    t: Array
    p: Array
    v: Array
    cruise: Array  # (B, T) bool: sample belongs to the cruise stage
    final_stage: Array  # (B, T) bool: sample belongs to the final stage


SummaryEntry = Callable[[Context], dict[str, Array]]
summary_entries: Registry[SummaryEntry] = Registry("summary entry")
"""Summary entries ``(ctx) -> {name: (B,)}`` by name, computed in registration order."""


def register_summary(fn: SummaryEntry) -> SummaryEntry:
    """Add a summary entry under its function's name (decorator)."""
    return summary_entries.register(fn.__name__, fn)


def _masked(x: Array, mask: Array) -> Array:
    m = mask.reshape(mask.shape + (1,) * (x.ndim - mask.ndim))
    return np.where(m, x, np.nan)


@register_summary
def swarm_final(ctx: Context) -> dict[str, Array]:
    cfg = ctx.run.cfg
    pf = ctx.p[:, -1]
    c_final, c_bar_final = M.clustering_metrics(pf)
    out = {
        "final_C": c_final,
        "final_C_bar": c_bar_final,
        "initial_C": M.clustering_metric(ctx.p[:, 0]),
        "final_mean_nn_distance": M.mean_nearest_neighbour_distance(pf),
        "final_cohesion_radius": M.cohesion_radius(pf),
        "final_max_radius": np.max(np.linalg.norm(pf - np.asarray(cfg.field.p_o), axis=-1),
                                   axis=-1),
    }
    nn = out["final_mean_nn_distance"]
    # proximity graph of radius 1.5 x the mean nearest-neighbour distance (d_0 would make the
    # settled swarm a complete graph, lambda_2 = N, which says nothing)
    out["final_algebraic_connectivity"] = np.array([
        M.algebraic_connectivity(pf[b], 1.5 * float(nn[b])) for b in range(pf.shape[0])])
    out["final_deviation_energy"] = np.array([
        M.deviation_energy(pf[b], float(nn[b]), 1.2 * float(nn[b])) for b in range(pf.shape[0])])
    return out


@register_summary
def safety(ctx: Context) -> dict[str, Array]:
    res = ctx.run.result
    d_s = ctx.run.cfg.field.d_s
    count, first = M.safety_violations(res.min_distance, d_s, res.t_samples)
    return {"min_distance": np.min(res.min_distance, axis=-1),
            "collision_samples": count.astype(float), "first_collision_time": first}


@register_summary
def failure(ctx: Context) -> dict[str, Array]:
    """``failed`` (1 if the member's state went non-finite; it was frozen there) and the time
    it did (NaN otherwise)."""
    ev = ctx.run.result.events
    return {"failed": np.asarray(ev["failed"], dtype=float), "failure_time": ev["failure_time"]}


@register_summary
def convergence(ctx: Context) -> dict[str, Array]:
    cfg = ctx.run.cfg
    mc = cfg.metrics
    p_fin = _masked(ctx.p, ctx.final_stage)
    return {
        "switch_time": ctx.run.switch_time,
        "time_to_cluster": M.time_to_cluster(ctx.p, ctx.t, np.asarray(cfg.field.p_o),
                                             mc.cluster_radius),
        "settling_time": M.settling_time(p_fin, ctx.t, mc.settle_band),
    }


def _tail_start(t: Array, mask: Array, fraction: float) -> Array:
    """Per member: start of the last ``fraction`` of the masked span."""
    out = np.full(mask.shape[0], np.nan)
    for b in range(mask.shape[0]):
        k = np.flatnonzero(mask[b])
        if k.size:
            t0, t1 = t[k[0]], t[k[-1]]
            out[b] = t1 - fraction * (t1 - t0)
    return out


@register_summary
def oscillation(ctx: Context) -> dict[str, Array]:
    frac = ctx.run.cfg.metrics.tail_fraction
    t0 = _tail_start(ctx.t, ctx.final_stage, frac)
    keys = ("osc_ptp_max", "osc_ptp_mean", "osc_rms_mean", "osc_velocity_rms_mean")
    out = {k: np.full(ctx.p.shape[0], np.nan) for k in keys}
    for b in range(ctx.p.shape[0]):
        if not np.isfinite(t0[b]):
            continue
        pb = _masked(ctx.p[b], ctx.final_stage[b])
        vb = _masked(ctx.v[b], ctx.final_stage[b])
        ptp = M.position_peak_to_peak(pb, ctx.t, t0[b])
        out["osc_ptp_max"][b] = np.nanmax(ptp)
        out["osc_ptp_mean"][b] = np.nanmean(ptp)
        out["osc_rms_mean"][b] = np.nanmean(M.position_rms(pb, ctx.t, t0[b]))
        out["osc_velocity_rms_mean"][b] = np.nanmean(M.velocity_rms(vb, ctx.t, t0[b]))
    return out


#: Shortest settled window [s] on which the settled-oscillation entries are computed.
SETTLED_MIN_WINDOW = 10.0


@register_summary
def settled_oscillation(ctx: Context) -> dict[str, Array]:
    """Oscillation *as oscillation*, on each run's settled window ``[t_settle, t_end]`` of the
    final stage, ``t_settle`` its settling time (every UAV stays within ``settle_band`` of its
    final position), decided per run from the data; NaN when that window is shorter than
    :data:`SETTLED_MIN_WINDOW` (the run has not settled):

    * ``osc_detrended_rms_mean`` -- RMS about a cubic trend (:func:`metrics.detrended_rms`);
    * ``osc_reversal_rate`` -- velocity direction reversals per UAV per second;
    * ``drift_mean`` -- net displacement over the window (the end of the approach), reported
      separately from the oscillation."""
    mc = ctx.run.cfg.metrics
    p_fin = _masked(ctx.p, ctx.final_stage)
    v_fin = _masked(ctx.v, ctx.final_stage)
    t_set = M.settling_time(p_fin, ctx.t, mc.settle_band)
    keys = ("settled_window", "osc_detrended_rms_mean", "osc_reversal_rate", "drift_mean")
    out = {k: np.full(ctx.p.shape[0], np.nan) for k in keys}
    for b in range(ctx.p.shape[0]):
        k = np.flatnonzero(ctx.final_stage[b])
        if not k.size or not np.isfinite(t_set[b]):
            continue
        win = float(ctx.t[k[-1]] - t_set[b])
        out["settled_window"][b] = win
        if win < SETTLED_MIN_WINDOW:
            continue
        out["osc_detrended_rms_mean"][b] = np.nanmean(M.detrended_rms(p_fin[b], ctx.t, t_set[b]))
        out["osc_reversal_rate"][b] = np.nanmean(M.direction_reversal_rate(v_fin[b], ctx.t,
                                                                           t_set[b]))
        out["drift_mean"][b] = np.nanmean(M.net_displacement(p_fin[b], ctx.t, t_set[b]))
    return out


@register_summary
def cruise_chattering(ctx: Context) -> dict[str, Array]:
    sig = ctx.run.result.signals
    keys = ("cruise_reaching_time", "cruise_window_start", "cruise_tv_rate", "cruise_band",
            "cruise_zero_crossing_rate", "cruise_hf_power", "cruise_hf_ratio",
            "cruise_reach_band", "cruise_reaching_time_own")
    out = {k: np.full(ctx.p.shape[0], np.nan) for k in keys}
    if "s" not in sig or not ctx.cruise.any():
        return out
    mc = ctx.run.cfg.metrics
    s = _masked(sig["s"], ctx.cruise)
    a = _masked(sig["a_cmd"], ctx.cruise)
    t_reach = M.reaching_time(s, ctx.t, mc.s_band)
    t_tail = _tail_start(ctx.t, ctx.cruise, mc.tail_fraction)
    t_end = np.array([ctx.t[np.flatnonzero(c)[-1]] if c.any() else np.nan for c in ctx.cruise])
    post = t_end - mc.tail_fraction * (t_end - t_reach)
    start = np.where(np.isfinite(t_reach), post, t_tail)
    out["cruise_reaching_time"] = t_reach
    # reaching into the law's own band (a criterion every law can meet): max|s| stays below
    # twice its sup over the last tail_fraction of the cruise, and below s_band at least
    s_max = np.max(np.abs(s), axis=-1)
    for b in range(ctx.p.shape[0]):
        if np.isfinite(t_tail[b]):
            tail = s_max[b][ctx.t >= t_tail[b]]
            out["cruise_reach_band"][b] = max(mc.s_band, 2.0 * float(np.nanmax(tail)))
    out["cruise_reaching_time_own"] = np.array([
        M.reaching_time(s[b], ctx.t, out["cruise_reach_band"][b])
        if np.isfinite(out["cruise_reach_band"][b]) else np.nan for b in range(s.shape[0])])
    out["cruise_window_start"] = start
    for b in range(ctx.p.shape[0]):
        if not np.isfinite(start[b]):
            continue
        out["cruise_tv_rate"][b] = M.total_variation_rate(a[b], ctx.t, start[b])
        out["cruise_band"][b] = M.quasi_sliding_band(s[b], ctx.t, start[b])
        out["cruise_zero_crossing_rate"][b] = M.zero_crossing_rate(s[b], ctx.t, start[b])
        hf, ratio = M.hf_power(a[b], ctx.t, start[b], mc.hf_cutoff)
        out["cruise_hf_power"][b], out["cruise_hf_ratio"][b] = hf, ratio
    return out


@register_summary
def resilience(ctx: Context) -> dict[str, Array]:
    """Lost UAVs and limited sensing (:mod:`uavswarm.resilience`): ``C̄`` of the members before
    the first loss and at the end, the loss and re-clustering times, and the sensing graph's
    components over time.  Only for runs with a sensing model or faults (none otherwise)."""
    sig = ctx.run.result.signals
    if "uav_status" not in sig and "sensing_components" not in sig:
        return {}
    status = sig.get("uav_status", np.zeros(ctx.p.shape[:3], dtype=np.int8))
    return R.resilience_metrics(ctx.t, ctx.p, status, sig.get("sensing_components"))


@register_summary
def registered_metrics(ctx: Context) -> dict[str, Array]:
    """Every metric of :data:`uavswarm.metrics.metric_functions` registered with a
    ``summary`` key, on each member's final snapshot."""
    snap = {"p": ctx.p[:, -1], "v": ctx.v[:, -1]}
    return {m.summary: np.asarray(m.fn(snap[m.of]), dtype=float)
            for _, m in M.metric_functions.items() if m.summary is not None}


class VehicleGeometry(Protocol):
    """What :func:`vehicle_realism` reads of a plant that records ``nn_distance_3d`` (the
    vehicle plants, :class:`uavswarm.plants.VehiclePlant`)."""

    @property
    def radius(self) -> float: ...  # collision radius [m]
    @property
    def z0(self) -> float: ...  # flight altitude [m]


@register_summary
def vehicle_realism(ctx: Context) -> dict[str, Array]:
    """A quadrotor plant's extras (:mod:`uavswarm.plants.quadrotor`): 3-D collisions at the
    inner rate against twice the vehicle radius (a recorded sample counts when some UAV's
    smallest neighbour distance over the period before it fell below ``2 · plant.radius``),
    the fraction of inner steps with a saturated actuator, the largest tilt and altitude error."""
    sig = ctx.run.result.signals
    if "nn_distance_3d" not in sig:
        return {}
    plant = cast(VehicleGeometry, ctx.run.plant)  # a vehicle plant: it records nn_distance_3d
    nn = np.asarray(sig["nn_distance_3d"], float)[:, 1:]  # sample 0 precedes any inner step
    hit = np.any(nn < 2.0 * plant.radius, axis=-1)
    t = ctx.t[1:]
    first = np.array([t[np.flatnonzero(h)[0]] if h.any() else np.nan for h in hit])
    out = {"min_distance_3d": np.min(nn, axis=(-1, -2)),
           "collision_samples_3d": hit.sum(axis=-1).astype(float),
           "first_collision_time_3d": first,
           "vehicle_radius": np.full(nn.shape[0], float(plant.radius)),
           "motor_saturated_fraction": np.mean(np.asarray(sig["motor_saturated"])[:, 1:],
                                               axis=(-1, -2)),
           "max_tilt": np.max(np.asarray(sig["tilt"]), axis=(-1, -2))}
    if "altitude" in sig:
        out["max_altitude_error"] = np.max(np.abs(np.asarray(sig["altitude"]) - plant.z0),
                                           axis=(-1, -2))
    return out


def context(run: Run) -> Context:
    """The arrays a summary entry reads; the stage masks come from the run's stage entries
    (:data:`uavswarm.stages.stages`): cruise samples are those of a stage with
    ``cruise_metrics``, final-stage samples those of the last stage."""
    res = run.result
    p = run.plant.positions(res.x)
    b, t_n = p.shape[:2]
    legs = [leg_of(name) for name in run.stage_names]
    # the recorded stage index of a multi-stage run, else the one stage throughout
    index = res.signals["stage"] if len(legs) > 1 else np.zeros((b, t_n), dtype=int)
    cruise = np.isin(index, [i for i, leg in enumerate(legs) if leg.cruise_metrics])
    final = index == len(legs) - 1
    return Context(run, res.t, p, velocities_of(run), cruise, final)


def summarize(run: Run) -> list[dict[str, float]]:
    """Summary metrics of every batch member of ``run`` (NaN where a metric does not apply)."""
    ctx = context(run)
    cols: dict[str, Any] = {"seed": np.asarray(run.seeds, dtype=float)}
    for _, fn in summary_entries.items():
        cols.update(fn(ctx))
    n = len(run.seeds)
    return [{k: float(np.asarray(v, dtype=float).reshape(n)[b]) for k, v in cols.items()}
            for b in range(n)]


def aggregate(per_seed: list[dict[str, float]]) -> dict[str, Any]:
    """Mean and Student-t 95 % interval (:func:`uavswarm.stats.mean_ci`) of every metric over
    the seeds, finite values only (``None`` where no seed has a finite value)."""
    from uavswarm.stats import mean_ci

    keys = [k for k in per_seed[0] if k != "seed"]
    mean: dict[str, Any] = {}
    ci: dict[str, Any] = {}
    for k in keys:
        vals = np.array([r[k] for r in per_seed], dtype=float)
        vals = vals[np.isfinite(vals)]
        if vals.size == 0:
            mean[k], ci[k] = None, None
            continue
        r = mean_ci(vals)
        mean[k] = r["mean"]
        ci[k] = [r["lo"], r["hi"]]
    return {"mean": mean, "ci95": ci, "n_seeds": len(per_seed)}


NONFINITE_JSON = {"inf": float("inf"), "-inf": float("-inf")}
"""How ``metrics.json`` writes what JSON has no number for: NaN (a metric that does not apply,
e.g. a settling time of a run that never settled) as ``null``; ``+inf`` and ``-inf`` as the
strings ``"inf"`` and ``"-inf"`` (``float("inf")`` reads them back)."""


def encode_metrics(obj: Any) -> Any:
    """``obj`` with NaN -> ``None`` and ±inf -> ``"inf"``/``"-inf"`` (:data:`NONFINITE_JSON`),
    so strict JSON keeps them apart."""
    if isinstance(obj, float | np.floating) and not np.isfinite(obj):
        return None if np.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, dict):
        return {k: encode_metrics(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [encode_metrics(v) for v in obj]
    return obj


def decode_metric(value: Any) -> float:
    """A ``metrics.json`` value as a float (``None`` -> NaN, ``"inf"``/``"-inf"`` -> ±inf)."""
    if value is None:
        return float("nan")
    if isinstance(value, str):
        return NONFINITE_JSON[value]
    return float(value)
