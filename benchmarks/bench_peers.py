"""Benchmark 5 (issue 17): N = 10⁵ UAVs at the paper density, side by side in one process --
uavswarm's force and whole clustering-stage control sample in float64 and float32, the plain C
reference cell list (:mod:`benchmarks.cref`) and, when installed, jax-md (float64 and float32)
-- and the float32 option's error, including the pairs whose float32 distance lands in the
neighbouring segment of the discontinuous schedule.  uavswarm and C are timed interleaved (one
call of each per round, median over the rounds) so a noisy machine hits them alike; jax-md in
rounds of its own after them."""

from __future__ import annotations

import time
from dataclasses import replace
from functools import partial
from typing import Any

import numpy as np

from benchmarks import cref
from benchmarks.bench_forces import package_step
from benchmarks.common import jittered_lattice, print_table
from uavswarm.control.cluster import ClusterController
from uavswarm.fields import make_schedule
from uavswarm.pairs import PairField, neighbour_pairs


def _interleaved(fns: dict[str, Any], rounds: int) -> dict[str, dict[str, float]]:
    for fn in fns.values():
        fn()  # warm-up (compilation)
    wall: dict[str, list[float]] = {k: [] for k in fns}
    cpu: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(rounds):
        for k, fn in fns.items():
            c0, w0 = time.process_time(), time.perf_counter()
            fn()
            wall[k].append(time.perf_counter() - w0)
            cpu[k].append(time.process_time() - c0)
    return {k: {"wall_s": float(np.median(wall[k])), "cpu_s": float(np.median(cpu[k])),
                "min_s": float(np.min(wall[k])), "rounds": rounds} for k in fns}


def float32_error(p: np.ndarray, sch: Any) -> dict[str, Any]:
    """float32 against float64 forces of ``p (1, N, 2)``: the error relative to each UAV's force
    scale ``Σ_j |F_ij|``, and the pairs whose float32 distance falls in another segment."""
    f64 = PairField(sch, backend="celllist").repulsion(p)[0]
    f32 = PairField(sch, backend="celllist", precision="float32").repulsion(p)[0]
    pairs = neighbour_pairs(p, sch.d0, "celllist")
    pairs = pairs[pairs[:, 1] < pairs[:, 2]]
    i, j = pairs[:, 1], pairs[:, 2]
    diff = p[0, i] - p[0, j]
    d64 = np.sqrt(np.sum(diff**2, axis=-1))
    q = (p[0] - p[0].min(axis=0)).astype(np.float32)  # what the float32 kernel sees
    dq = q[i] - q[j]
    d32 = np.sqrt(np.sum(dq * dq, axis=-1, dtype=np.float32), dtype=np.float32)
    flipped = sch.segment(d64) != sch.segment(d32.astype(np.float64))
    flips_per_uav = np.bincount(i[flipped], minlength=p.shape[1]) + np.bincount(
        j[flipped], minlength=p.shape[1])
    w = sch(d64) * (1 / d64 - 1 / sch.d0) / d64**3
    scale = np.bincount(i, np.abs(w) * d64, p.shape[1]) + np.bincount(j, np.abs(w) * d64,
                                                                      p.shape[1])
    err = np.linalg.norm(f32 - f64, axis=-1)
    rel = err / scale
    touched = flips_per_uav > 0
    jumps = np.abs(np.diff(sch.a))
    f_at_edge = (1 / sch.edges[:-1] - 1 / sch.d0) / sch.edges[:-1] ** 2
    m64 = PairField(sch, backend="celllist").min_distance(p)[0]
    m32 = PairField(sch, backend="celllist", precision="float32").min_distance(p)[0]
    return {
        "pairs": int(pairs.shape[0]), "pairs_other_segment": int(flipped.sum()),
        "uavs_touched": int(touched.sum()),
        "rel_err_median": float(np.median(rel)), "rel_err_max_untouched":
            float(np.max(rel[~touched])) if (~touched).any() else 0.0,
        "rel_err_max_touched": float(np.max(rel[touched])) if touched.any() else 0.0,
        "abs_err_max_touched": float(np.max(err[touched])) if touched.any() else 0.0,
        "max_pair_jump": float(np.max(jumps * f_at_edge)),
        "d32_minus_d64_max": float(np.max(np.abs(d32 - d64))),
        "min_distance_f64": float(m64), "min_distance_f32": float(m32),
    }


def run(quick: bool = False) -> dict[str, Any]:
    n = 10_000 if quick else 100_000
    rounds = 5 if quick else 9
    sch = make_schedule("segmented")
    p = jittered_lattice(n, 2.5, seed=n)
    theta = np.random.default_rng(n).uniform(-np.pi, np.pi, (1, n))
    x = np.concatenate([p, theta[..., None]], axis=-1)
    out: dict[str, Any] = {"N": n, "density": "paper (2.5 m jittered lattice)"}
    fns: dict[str, Any] = {}
    for prec in ("float64", "float32"):
        field = PairField(sch, precision=prec)
        ctrl = ClusterController(field=field, p_o=np.zeros(2), Tc=0.05)
        state = ctrl.init(p, theta)
        # a fresh field per call: the one-pass cache must not serve the timed force
        fns[f"uavswarm force {prec}"] = partial(lambda f, q: replace(f).repulsion(q), field, p)
        fns[f"uavswarm control sample {prec}"] = partial(package_step, ctrl, x, state)
    c_ref, c_desc = cref.load()
    out["c_reference"] = c_desc
    if c_ref is not None:
        f_c = c_ref.repulsion(p[0], sch.edges, sch.a, sch.b)
        f_us = PairField(sch).repulsion(p)[0]
        out["c_rel_err"] = float(np.max(np.abs(f_us - f_c)) / np.max(np.abs(f_c)))
        assert out["c_rel_err"] < 1e-9, out["c_rel_err"]
        fns["plain C cell list (float64)"] = partial(c_ref.repulsion, p[0], sch.edges, sch.a,
                                                     sch.b)
    t = _interleaved(fns, rounds)
    # jax-md afterwards, in its own rounds: XLA's worker threads keep spinning for a while after
    # each call and would slow whatever ran next (measured: interleaved, every other
    # implementation's median grew 2-4x on this 2-core machine)
    fns = {}
    try:
        import jax

        from benchmarks.peers.jax_force import make_force

        for prec in ("float64", "float32"):
            force, r, desc = make_force(p[0], sch.edges, sch.a, sch.b, prec)
            got = np.asarray(force(r))
            out[f"jaxmd_{prec}_rel_err"] = float(np.max(np.abs(got - PairField(sch).repulsion(
                p)[0])) / np.max(np.abs(got)))
            fns[f"jax-md force {prec}"] = partial(lambda f, q: jax.block_until_ready(f(q)),
                                                  force, r)
            out["jaxmd"] = desc.rsplit(",", 1)[0]
    except ImportError as e:
        out["jaxmd"] = f"not installed ({e}): make bench-extra"
    if fns:
        t.update(_interleaved(fns, rounds))
    out["times"] = t
    c_key = "plain C cell list (float64)"
    rows = []
    for k, v in t.items():
        ratio = v["wall_s"] / t[c_key]["wall_s"] if c_key in t else float("nan")
        rows.append([k, 1e3 * v["wall_s"], 1e3 * v["cpu_s"], 1e3 * v["min_s"], ratio])
    out["ratios_vs_c"] = {r[0]: r[4] for r in rows}
    out["float32_error"] = float32_error(p, sch)
    cols = ["implementation", "ms (median)", "cpu ms", "ms (best)", "× plain C"]
    print_table(f"Benchmark 5: N = {n}, paper density, interleaved, {rounds} rounds", cols,
                rows)
    e = out["float32_error"]
    print(f"float32: {e['pairs_other_segment']} of {e['pairs']} pairs in another segment "
          f"({e['uavs_touched']} UAVs), median relative force error {e['rel_err_median']:.2e}, "
          f"max {e['rel_err_max_untouched']:.2e} elsewhere, {e['rel_err_max_touched']:.2e} on "
          f"those UAVs")
    if "not installed" in str(out["jaxmd"]):
        print(f"jax-md peer: {out['jaxmd']}")
    if c_ref is None:
        print(f"plain C reference: not run ({c_desc})")
    out.update({"columns": cols, "table": rows})
    return out
