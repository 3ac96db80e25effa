"""How far the paper's claims survive limited sensing and lost UAVs (``uavswarm robustness``).

Each *axis* degrades one thing, level by level, from exact sensing (the first level of every
axis is the same ideal run): the sensing range, the relative-position noise, the delay of the
neighbour data, the message drop rate and the number of UAVs lost halfway through.  At every
level each *arm* runs as one batch over the same seeds (paired: same start, same streams):

* ``clrco`` / ``exponential``: the cruise stage alone with the CL-RCO and the exponential
  reaching law (claim 1);
* ``segmented`` / ``fixed``: the clustering stage alone from a start near ``p_O`` with the
  segmented and the fixed coefficient (claim 3; the segmented arm is the paper's method of
  claim 4 and of the comparison row);
* ``apf``, ``olfati_saber_1``, ``olfati_saber_2``, ``boids``: the classical baselines of
  ``uavswarm compare`` from the same start (double integrators, their tuned defaults).

Claims and their tests (thresholds of ``docs/results.md``, *ours*): claim 1 holds when the
CL-RCO/exponential ratio of the tail TV rate has an upper 95 % bound < 0.1 and CL-RCO reaches
the ``|s|`` band (every seed, both laws) at most 10 % later (upper bound of the paired
difference against the exponential mean); claim 3 when the segmented/fixed ratio of the final
``C̄`` has a lower bound > 1 and that of the tail oscillation an upper bound < 1; claim 4 when
every seed of the paper's method is collision-free, ends inside ``metrics.cluster_radius`` of
``p_O`` and oscillates less than 0.5 m peak to peak; a method *works* (comparison rows) when
every seed is collision-free, converged (inside ``5 sqrt(N)``) and in one group (``d_0``-disk
graph) at the end.  All metrics are over the UAVs that are left (the lost ones are the first
``m`` indices, random UAVs since the start is random).  The verdict sentences are computed from
the numbers (:mod:`uavswarm.studies.robustness.report`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uavswarm import metrics as M
from uavswarm import resilience as R
from uavswarm.config import load_scenario
from uavswarm.sim.mission import run_scenario
from uavswarm.stats import paired
from uavswarm.studies.compare import convergence_radius

Array = np.ndarray

TV_RATIO_MAX = 0.1
REACH_SLOWDOWN_MAX = 0.10
OSC_PTP_MAX = 0.5

BASELINES = ("apf", "olfati_saber_1", "olfati_saber_2", "boids")


@dataclass(frozen=True)
class Profile:
    """Sizes of a robustness run."""

    seeds: int = 30
    n_cruise: int = 8
    cruise_duration: float = 20.0
    n_cluster: int = 10
    cluster_duration: float = 80.0
    tail_fraction: float = 0.25
    axes: dict[str, tuple[Any, ...]] = field(default_factory=lambda: {
        "range": (14.3, 8.0, 5.0, 3.0),
        "noise": (0.0, 0.1, 0.3, 1.0),
        "delay": (0, 4, 10, 20),
        "drop": (0.0, 0.3, 0.6, 0.9),
        "lost": (0, 1, 3, 5),
    })

    @classmethod
    def quick(cls) -> Profile:
        """A pipeline check (4 seeds, two levels per axis, short runs): not evidence."""
        return cls(seeds=4, n_cruise=5, cruise_duration=12.0, n_cluster=6, cluster_duration=20.0,
                   axes={"range": (14.3, 4.0), "noise": (0.0, 0.5), "delay": (0, 10),
                         "drop": (0.0, 0.8), "lost": (0, 2)})


AXIS_LABEL = {"range": ("sensing range", "m"), "noise": ("position noise std", "m"),
              "delay": ("delay", "periods"), "drop": ("drop rate", ""),
              "lost": ("UAVs lost", "")}


def level_sets(axis: str, level: Any, duration: float) -> list[str]:
    """The ``--set`` overrides of one level of an axis (loss halfway through the run)."""
    if axis == "range":
        return [f"sensing.range={float(level)}"]
    if axis == "noise":
        return [f"sensing.noise_std={float(level)}"]
    if axis == "delay":
        return [f"sensing.delay_steps={int(level)}"]
    if axis == "drop":
        return [f"sensing.drop_prob={float(level)}"]
    if axis == "lost":
        if int(level) == 0:
            return []
        return [f"faults.lose=[{{t={duration / 2}, agents={list(range(int(level)))}}}]"]
    raise ValueError(f"unknown axis {axis!r}")


def _arm_sets(arm: str) -> tuple[str, list[str]]:
    if arm in ("clrco", "exponential"):
        return "paper-cruise", [f"cruise.law='{arm}'"]
    if arm in ("segmented", "fixed"):
        return "paper-cluster", [f"field.schedule='{arm}'"]
    sets = ["stage='baseline'", f"baseline.name='{arm}'"]
    return "paper-cluster", sets + (["field.schedule='fixed'"] if arm == "apf" else [])


ARMS = ("clrco", "exponential", "segmented", "fixed", *BASELINES)


def run_arm(prof: Profile, arm: str, axis: str, level: Any) -> dict[str, Array]:
    """One arm at one level, all seeds in one batch: per-seed metrics over the UAVs left."""
    preset, sets = _arm_sets(arm)
    cruise = preset == "paper-cruise"
    n = prof.n_cruise if cruise else prof.n_cluster
    dur = prof.cruise_duration if cruise else prof.cluster_duration
    sets = [*sets, f"n_agents={n}", f"time.duration={dur}", "field.backend='allpairs'",
            "disturbance.wind_accel=[0.0, 0.0]", "disturbance.wind_drift=[0.0, 0.0]",
            *level_sets(axis, level, dur)]
    cfg = load_scenario(preset=preset, overrides=sets)
    run = run_scenario(cfg, seeds=list(range(prof.seeds)))
    res = run.result
    m = int(level) if axis == "lost" else 0
    left = slice(m, None)
    t = res.t
    p = run.plant.positions(res.x)[:, :, left]
    out: dict[str, Array] = {"collisions": res.events["violation_samples"].astype(float)}
    if cruise:
        t0 = dur / 2
        out["tv_rate"] = M.total_variation_rate(res.signals["a_cmd"][:, :, left], t, t0)
        out["reach"] = M.reaching_time(res.signals["s"][:, :, left], t, cfg.metrics.s_band)
        return out
    member = np.ones(p.shape[:3], dtype=bool)
    cb = R.member_c_bar(p, member)
    t_tail = t[-1] * (1 - prof.tail_fraction)
    out["C_bar"] = cb[:, -1]
    out["osc"] = np.nanmean(M.position_peak_to_peak(p, t, t_tail), axis=-1)
    p_o = np.asarray(cfg.field.p_o)
    out["max_radius"] = np.max(np.linalg.norm(p[:, -1] - p_o, axis=-1), axis=-1)
    out["groups"] = R.disk_components(p[:, -1:], member[:, -1:], cfg.field.d0)[:, 0]
    comp = res.signals.get("sensing_components")
    if comp is None:  # exact sensing: the sensing graph is the d_0-disk graph
        comp = R.disk_components(p, member, cfg.field.d0)
    out["connected"] = (comp == 1).mean(axis=-1)
    out["cluster_radius"] = np.full(prof.seeds, cfg.metrics.cluster_radius)
    out["converge_radius"] = np.full(prof.seeds, convergence_radius(n))
    if m:
        status = res.signals["uav_status"]
        pall = run.plant.positions(res.x)
        full = R.member_c_bar(pall, status <= 1)
        tl = R.loss_time(t, status)
        out["C_bar_before"] = R.value_before(t, full, tl)
        out["recluster"] = R.recluster_time(t, full, tl)
    return out


# ------------------------------------------------------------------------------ verdicts
@dataclass(frozen=True)
class Verdict:
    holds: bool
    why: str  # the numbers behind it (failing part first)


def claim1(a: dict[str, Array], b: dict[str, Array]) -> Verdict:
    """CL-RCO (``a``) vs exponential (``b``)."""
    tv = paired(b["tv_rate"], a["tv_rate"], "ratio")
    if not (np.isfinite(a["reach"]).all() and np.isfinite(b["reach"]).all()):
        k = int(np.sum(~np.isfinite(a["reach"]) | ~np.isfinite(b["reach"])))
        return Verdict(False, f"|s| never reaches its band in {k} seeds; TV ratio "
                       f"{fmt_ci(tv)}")
    slow = paired(b["reach"], a["reach"])
    limit = REACH_SLOWDOWN_MAX * float(np.mean(b["reach"]))
    tv_ok = tv["hi"] < TV_RATIO_MAX
    slow_ok = slow["hi"] <= limit
    why = f"TV ratio {fmt_ci(tv)}; reaching slowdown {fmt_ci(slow)} s (limit {limit:.3g} s)"
    if tv_ok and not slow_ok:
        why = f"reaching slowdown {fmt_ci(slow)} s (limit {limit:.3g} s); TV ratio {fmt_ci(tv)}"
    return Verdict(tv_ok and slow_ok, why)


def claim3(seg: dict[str, Array], fix: dict[str, Array]) -> Verdict:
    cb = paired(fix["C_bar"], seg["C_bar"], "ratio")
    osc = paired(fix["osc"], seg["osc"], "ratio")
    c_ok, o_ok = cb["lo"] > 1.0, osc["hi"] < 1.0
    parts = [f"C̄ ratio {fmt_ci(cb)}", f"oscillation ratio {fmt_ci(osc)}"]
    if c_ok and not o_ok:
        parts.reverse()
    return Verdict(c_ok and o_ok, "; ".join(parts))


def claim4(seg: dict[str, Array]) -> Verdict:
    n = seg["C_bar"].size
    col = int(np.sum(seg["collisions"] > 0))
    out = int(np.sum(~(seg["max_radius"] <= seg["cluster_radius"])))
    osc = int(np.sum(~(seg["osc"] < OSC_PTP_MAX)))
    bad = [s for s, k in ((f"{col}/{n} seeds collide", col),
                          (f"{out}/{n} end outside the cluster radius", out),
                          (f"{osc}/{n} oscillate ≥ {OSC_PTP_MAX} m", osc)) if k]
    ok = not bad
    return Verdict(ok, "; ".join(bad) if bad else
                   f"{n}/{n} collision-free, clustered, p-p mean {np.mean(seg['osc']):.3g} m")


def works(arm: dict[str, Array]) -> Verdict:
    n = arm["collisions"].size
    col = int(np.sum(arm["collisions"] > 0))
    far = int(np.sum(~(arm["max_radius"] <= arm["converge_radius"])))
    split = int(np.sum(arm["groups"] > 1))
    bad = [s for s, k in ((f"{col}/{n} collide", col), (f"{far}/{n} not converged", far),
                          (f"{split}/{n} fragmented", split)) if k]
    return Verdict(not bad, "; ".join(bad) if bad else
                   f"{n}/{n} fine, C̄ {np.mean(arm['C_bar']):.3g}")


def fmt_ci(r: dict[str, Any]) -> str:
    """An interval ``{"mean", "lo", "hi"}`` as ``mean [lo, hi]`` (3 significant digits)."""
    return f"{r['mean']:.3g} [{r['lo']:.3g}, {r['hi']:.3g}]"


CLAIMS: dict[str, tuple[str, Callable[[dict[str, dict[str, Array]]], Verdict]]] = {
    "1": ("1. CL-RCO removes residual chattering without slowing reaching",
          lambda d: claim1(d["clrco"], d["exponential"])),
    "3": ("3. segmented η: more compact, less oscillating than fixed",
          lambda d: claim3(d["segmented"], d["fixed"])),
    "4": ("4. paper method: collision-free stable compact cluster", lambda d: claim4(
        d["segmented"])),
    "paper": ("paper method works (compare criteria)", lambda d: works(d["segmented"])),
    **{b: (f"{b} works (compare criteria)", (lambda name: lambda d: works(d[name]))(b))
       for b in BASELINES},
}


def fmt_level(axis: str, level: Any) -> str:
    unit = AXIS_LABEL[axis][1]
    s = f"{level:g}" if isinstance(level, float) else str(level)
    return f"{s} {unit}".strip()


# ------------------------------------------------------------------------------ running
def _task(args: tuple[Profile, str, str, Any]) -> dict[str, Array]:
    return run_arm(*args)


def run_all(prof: Profile, progress: Callable[[str], None] | None = None, workers: int = 2
            ) -> dict[str, Any]:
    """Every arm at every level (the ideal level once, shared by the axes), ``workers``
    processes at a time (each runs whole batches; results do not depend on it)."""
    t0 = time.time()
    ideal_axis = next(iter(prof.axes))
    tasks = [(prof, arm, axis, lv) for axis, levels in prof.axes.items()
             for j, lv in enumerate(levels) if j > 0 or axis == ideal_axis for arm in ARMS]
    if workers > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
            results = []
            for k, r in enumerate(pool.map(_task, tasks)):
                results.append(r)
                if progress is not None and (k + 1) % len(ARMS) == 0:
                    progress(f"{k + 1}/{len(tasks)} runs done ({time.time() - t0:.0f} s)")
    else:
        results = [_task(t) for t in tasks]
    data: dict[str, dict[str, dict[str, dict[str, Array]]]] = {a: {} for a in prof.axes}
    for (_, arm, axis, lv), r in zip(tasks, results, strict=True):
        data[axis].setdefault(fmt_level(axis, lv), {})[arm] = r
    ideal = data[ideal_axis][fmt_level(ideal_axis, prof.axes[ideal_axis][0])]
    for axis, levels in prof.axes.items():
        data[axis] = {fmt_level(axis, levels[0]): ideal, **{k: v for k, v in data[axis].items()
                                                             if k != fmt_level(axis, levels[0])}}
    return {"profile": prof, "data": data, "elapsed_s": round(time.time() - t0, 1),
            "workers": workers}
