"""Where the time of one N = 10⁵ force evaluation goes (paper density, float64 and float32):
each phase of :func:`uavswarm.kernels.field_2d` timed alone (median CPU and wall time of
repeats), next to the scalar kernel it replaces, with the candidate slots the pair loop runs.

    .venv/bin/python -m benchmarks.profile_force [--n 100000] [--threads 1]
"""

from __future__ import annotations

import argparse

import numba
import numpy as np

from benchmarks.common import jittered_lattice, print_table, timeit
from uavswarm import kernels
from uavswarm.fields import make_schedule
from uavswarm.kernels.celllist import repulsion_newton_2d
from uavswarm.kernels.vector import LANES, cell_starts, dense_offsets, repulsion_soa_2d, unsort_soa


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--threads", type=int, default=0, help="numba threads (0: all)")
    args = ap.parse_args(argv)
    if args.threads:
        numba.set_num_threads(args.threads)
    sch = make_schedule("segmented")
    p = np.ascontiguousarray(jittered_lattice(args.n, 2.5, seed=args.n))
    r = np.full(1, sch.d0 / kernels.REACH)
    rows = []

    def add(name: str, fn, reps: int = 7) -> None:
        t = timeit(fn, reps)
        rows.append([name, 1e3 * t["wall_s"], 1e3 * t["cpu_s"]])

    add("build_cells (bin, sort, CSR)", lambda: kernels.build_cells(p, r))
    keys, order, ps, ncell, *_ = kernels.build_cells(p, r)
    off, size = dense_offsets(ncell, args.n)
    starts = np.empty(size, dtype=np.int64)
    add("cell_starts (row pointers)", lambda: cell_starts(keys, ncell, off, starts))
    add("SoA split of the sorted positions", lambda: (np.ascontiguousarray(ps[..., 0]),
                                                     np.ascontiguousarray(ps[..., 1])))
    for dt in (np.float64, np.float32):
        xs = np.ascontiguousarray(ps[..., 0]).astype(dt)
        ys = np.ascontiguousarray(ps[..., 1]).astype(dt)
        ox, oy, mn = (np.empty_like(xs) for _ in range(3))
        tup = [tuple(dt(v) for v in x) for x in (sch.edges, sch.a, sch.b)]
        add(f"vectorised pair kernel ({np.dtype(dt).name})", lambda xs=xs, ys=ys, ox=ox, oy=oy,
            mn=mn, tup=tup, dt=dt: repulsion_soa_2d(keys, xs, ys, ncell, starts, off,
                                                    kernels.REACH, *tup, dt(sch.d0), ox, oy, mn))
    out = np.empty_like(p)
    add("unsort to UAV order", lambda: unsort_soa(order, ox, oy, out))
    add("whole field_2d (float64)", lambda: kernels.field_2d(p, sch.edges, sch.a, sch.b))
    lut, inv_bw = kernels.schedule_lut(sch.edges)
    os_ = np.empty_like(ps)
    add("previous scalar kernel (repulsion_newton_2d)", lambda: repulsion_newton_2d(
        keys, ps, ncell, kernels.REACH, sch.edges, sch.a, sch.b, lut, inv_bw, sch.d0, os_))
    add("previous exact minimum distance (min_distance_celllist)",
        lambda: kernels.min_distance_celllist(p))
    # candidate slots of the pair loop: per cell, its stencil's forward part padded to LANES
    counts = np.bincount(keys[0])
    nx, ny = ncell[0]
    grid = np.zeros(nx * ny, dtype=np.int64)
    grid[: counts.size] = counts
    grid = grid.reshape(nx, ny)
    reach = kernels.REACH
    pad = np.pad(grid, reach)
    slots = 0
    pairs_seen = 0
    for cx in range(nx):
        for cy in range(ny):
            occ = grid[cx, cy]
            if occ == 0:
                continue
            own = pad[cx + reach, cy + reach: cy + 2 * reach + 1].sum()
            fwd = pad[cx + reach + 1: cx + 2 * reach + 1, cy: cy + 2 * reach + 1].sum()
            tot = own + fwd
            slots += occ * ((tot + LANES - 1) // LANES * LANES)
            pairs_seen += occ * tot
    title = (f"Force at N = {args.n}, paper density, {numba.get_num_threads()} thread(s): "
             f"{slots / 1e6:.2f} M candidate slots ({pairs_seen / 1e6:.2f} M before padding)")
    print_table(title, ["phase", "ms (wall)", "ms (cpu)"], rows)
    kern = next(r for r in rows if r[0].startswith("vectorised pair kernel (float64)"))
    print(f"pair kernel: {1e6 * kern[2] / slots:.2f} ns CPU per candidate slot")


if __name__ == "__main__":
    main()
