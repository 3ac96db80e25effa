"""Benchmark 4: which neighbour backend is fastest, and does ``backend="auto"`` pick it?

For batches of ``B`` swarms of ``N`` UAVs on a jittered lattice at three spacings (the paper's
2.5 m, the sparse 4.5 m, and a *compact* swarm whose extent is below the cutoff ``d_0``,
where every pair interacts and a grid cannot prune), time what the engine asks of the pair
field per control sample: one repulsion plus one minimum distance, on every backend, through
``PairField`` as a run does (so the 2-D vectorised one-pass kernels where a backend has them;
forces checked equal).  Report the fastest, the auto choice and its regret ``t_auto / t_best``.  The
constants of :data:`uavswarm.pairs.COST_MODEL` are a fit to this table.

    .venv/bin/python -m benchmarks.bench_backends [--quick]
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from benchmarks.common import jittered_lattice, print_table, timeit
from uavswarm.fields import make_schedule
from uavswarm.pairs import PairField, backends, choose_backend

SPACINGS = {"paper": 2.5, "sparse": 4.5, "compact": None}
"""Lattice pitch [m]; ``None``: a pitch that puts the whole swarm inside ``0.7 d_0``."""

NUMPY_MAX_WORK = 2_000_000
"""The NumPy all-pairs backend builds ``(B, N, N, 2)`` arrays: timed only up to this ``B·N²``."""


def _cases(quick: bool) -> list[tuple[int, int]]:
    sizes = [20, 50, 100, 200, 400, 800] if quick else [20, 50, 100, 200, 300, 400, 800, 1600]
    batches = [1, 8, 64]
    return [(b, n) for b in batches for n in sizes if b * n <= (25_600 if quick else 51_200)]


def run(quick: bool = False) -> dict[str, Any]:
    sch = make_schedule("segmented")
    rows: list[dict[str, Any]] = []
    for dens, spacing in SPACINGS.items():
        for b, n in _cases(quick):
            pitch = spacing if spacing is not None else 0.7 * sch.d0 / np.ceil(np.sqrt(n))
            p = jittered_lattice(n, pitch, seed=n, b=b)
            f_cell = backends["celllist"].repulsion(p, sch)
            f_comp = backends["compiled_allpairs"].repulsion(p, sch)
            rel_err = float(np.max(np.abs(f_cell - f_comp)) / max(np.max(np.abs(f_comp)), 1e-300))
            assert rel_err < 1e-9, (dens, b, n, rel_err)
            times: dict[str, float] = {}
            for name in ("allpairs", "compiled_allpairs", "celllist"):
                if name == "allpairs" and b * n * n > NUMPY_MAX_WORK:
                    continue

                def call(name: str = name, p: np.ndarray = p) -> None:
                    field = PairField(sch, backend=name)  # fresh: no pass reused across calls
                    field.repulsion(p)
                    field.min_distance(p)  # from the same pass where the backend has one

                times[name] = timeit(call, 3 if quick else 5, min_time=0.05)["wall_s"] * 1e3
            auto = choose_backend(n, "auto", b, p=p, cutoff=sch.d0)
            best = min(times, key=times.__getitem__)
            rows.append({
                "density": dens, "B": b, "N": n,
                "extent_over_d0": float(np.ptp(p, axis=-2).max() / sch.d0),
                **{f"{k}_ms": v for k, v in times.items()},
                "best": best, "auto": auto, "force_rel_err": rel_err,
                "regret": times.get(auto, np.nan) / times[best],
            })
    cols = ["density", "B", "N", "extent/d0", "allpairs ms", "compiled_allpairs ms",
            "celllist ms", "fastest", "auto", "t_auto / t_best", "t_auto − t_best ms"]
    table = [[r["density"], r["B"], r["N"], r["extent_over_d0"], r.get("allpairs_ms", np.nan),
              r["compiled_allpairs_ms"], r["celllist_ms"], r["best"], r["auto"], r["regret"],
              r[f"{r['auto']}_ms"] - r[f"{r['best']}_ms"]] for r in rows]
    print_table("Benchmark 4: neighbour backend per control sample (repulsion + min distance)",
                cols, table)
    regrets = np.array([r["regret"] for r in rows])
    loss = np.array([t[-1] for t in table])
    print(f"auto is the fastest backend in {int(np.sum(regrets == 1.0))}/{len(rows)} cases; "
          f"median regret {np.median(regrets):.3f}, worst {regrets.max():.3f}; "
          f"largest loss {loss.max():.3f} ms per control sample")
    return {"columns": cols, "table": table, "rows": rows,
            "median_regret": float(np.median(regrets)), "worst_regret": float(regrets.max()),
            "worst_loss_ms": float(loss.max())}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    run(ap.parse_args(argv).quick)


if __name__ == "__main__":
    main()
