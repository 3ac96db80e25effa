"""Benchmark 1: force evaluation and one full clustering-stage control step at N = 1e2..1e5 and
two densities, uavswarm against the NumPy + cKDTree reference (:mod:`benchmarks.reference`),
measured side by side in one process, forces checked equal."""

from __future__ import annotations

from dataclasses import replace
from functools import partial
from typing import Any

import numpy as np

from benchmarks import reference as ref
from benchmarks.common import DENSITIES, jittered_lattice, print_table, timeit
from uavswarm.control.cluster import ClusterController
from uavswarm.fields import make_schedule
from uavswarm.pairs import PairField
from uavswarm.plants import Unicycle

TC, N_SUB = 0.05, 4


def package_step(ctrl: ClusterController, x: np.ndarray, state: dict) -> Any:
    """What ``engine.simulate`` does per control sample of the clustering stage: controller
    step (fused kernel on the large-swarm path), min-distance check, ``n_sub`` RK4 substeps of
    the unicycle (``Unicycle.substeps``: compiled for large swarms).  A fresh copy of the field
    per call, so a repeated call on the same ``x`` never reuses the previous call's pass (the
    minimum distance does reuse the controller's, as in a run)."""
    ctrl = replace(ctrl, field=replace(ctrl.field))
    u, state, _ = ctrl.step(state, 0.0, x[..., :2], x[..., 2])
    dmin = ctrl.field.min_distance(x[..., :2])
    d = np.zeros((*x.shape[:-1], 2))
    x = Unicycle().substeps(x, u, d, TC / N_SUB, N_SUB)
    return x, state, dmin


def run(quick: bool = False) -> dict[str, Any]:
    sizes = [100, 1000, 10_000] if quick else [100, 1000, 10_000, 100_000]
    sch = make_schedule("segmented")
    rows: list[dict[str, Any]] = []
    for dens, spacing in DENSITIES.items():
        for n in sizes:
            reps = 3 if quick else (5 if n >= 100_000 else 9)
            ref_reps = 1 if (quick or n >= 100_000) else 3
            p = jittered_lattice(n, spacing, seed=n)
            theta = np.random.default_rng(n).uniform(-np.pi, np.pi, (1, n))
            x = np.concatenate([p, theta[..., None]], axis=-1)
            field = PairField(sch)
            ctrl = ClusterController(field=field, p_o=np.zeros(2), Tc=TC)
            state = ctrl.init(p, theta)
            # correctness first: the same forces as the reference
            f_us = field.repulsion(p)[0]
            f_ref = ref.repulsion(p[0], sch.edges, sch.a, sch.b)
            rel_err = float(np.max(np.abs(f_us - f_ref)) / max(np.max(np.abs(f_ref)), 1e-300))
            assert rel_err < 1e-9, rel_err
            pairs = ref.n_pairs(p[0], sch.d0)
            # a fresh field per call: repeated calls must not reuse the one-pass cache
            t_force = timeit(lambda p=p, field=field: replace(field).repulsion(p), reps)
            t_force_ref = timeit(lambda p=p: ref.repulsion(p[0], sch.edges, sch.a, sch.b),
                                 ref_reps)
            t_step = timeit(partial(package_step, ctrl, x, state), reps)
            x_ref = x[0].copy()
            st_ref = {"theta_r": np.zeros(n), "valid": np.zeros(n, dtype=bool)}
            t_step_ref = timeit(partial(ref.cluster_step, x_ref, st_ref, sch.edges, sch.a, sch.b),
                                ref_reps)
            # the two step implementations agree
            x1, _, dm1 = package_step(ctrl, x, state)
            x3, _, dm3 = ref.cluster_step(x_ref, st_ref, sch.edges, sch.a, sch.b)
            step_err = float(np.max(np.abs(x1[0] - x3)))
            assert step_err < 1e-9 and dm1[0] == dm3, (step_err, dm1, dm3)
            rows.append({
                "density": dens, "spacing_m": spacing, "N": n,
                "backend": field.backend_for(p), "pairs": pairs, "neighbours_mean": 2 * pairs / n,
                "force_ms": 1e3 * t_force["wall_s"], "force_cpu_ms": 1e3 * t_force["cpu_s"],
                "force_ref_ms": 1e3 * t_force_ref["wall_s"],
                "force_ratio": t_force_ref["wall_s"] / t_force["wall_s"],
                "force_pairs_per_s": pairs / t_force["wall_s"],
                "force_ref_pairs_per_s": pairs / t_force_ref["wall_s"],
                "step_ms": 1e3 * t_step["wall_s"], "step_cpu_ms": 1e3 * t_step["cpu_s"],
                "step_ref_ms": 1e3 * t_step_ref["wall_s"],
                "step_ratio": t_step_ref["wall_s"] / t_step["wall_s"],
                "force_rel_err": rel_err, "step_max_abs_diff": step_err,
            })
            print(f"  forces {dens} N={n}: {rows[-1]['force_ms']:.2f} ms vs "
                  f"{rows[-1]['force_ref_ms']:.2f} ms", flush=True)
    cols = ["density", "N", "backend", "nbrs", "force ms", "force cpu ms", "ref ms", "×",
            "Mpairs/s", "ref Mpairs/s", "step ms", "step cpu ms", "ref step ms", "×"]
    table = [[r["density"], r["N"], r["backend"], r["neighbours_mean"], r["force_ms"],
              r["force_cpu_ms"], r["force_ref_ms"], r["force_ratio"],
              r["force_pairs_per_s"] / 1e6, r["force_ref_pairs_per_s"] / 1e6, r["step_ms"],
              r["step_cpu_ms"], r["step_ref_ms"], r["step_ratio"]]
             for r in rows]
    print_table("Benchmark 1: force evaluation and clustering-stage step (median wall time)",
                cols, table)
    return {"rows": rows, "columns": cols, "table": table,
            "notes": "pairs: unordered pairs within d0 = 14.3; times: median wall clock; "
                     "'step' = ClusterController.step + field.min_distance + 4 RK4 substeps "
                     "(package path: the fused kernels kernels.cluster_step_p and "
                     "kernels.unicycle_rk4 on the compiled backends)"}
