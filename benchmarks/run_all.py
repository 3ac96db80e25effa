"""Run every benchmark of issue 6, print the tables, write JSON (and the scaling plot).

    .venv/bin/python -m benchmarks.run_all [--quick] [--out bench-results/] [--plot PATH]

``--quick`` (< 60 s with warm numba caches) runs smaller sizes; the full run is the one quoted
in docs/performance.md and writes docs/img/bench-scaling.png.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from benchmarks import (
    bench_backends,
    bench_forces,
    bench_memory,
    bench_million,
    bench_montecarlo,
    bench_peers,
    bench_rl,
)
from benchmarks.common import machine, write_json


def plot_scaling(forces: dict, path: Path) -> None:
    """Log-log plot of ms per force evaluation and per step against N, both implementations."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for ax, what, title in ((axes[0], "force", "force evaluation"),
                            (axes[1], "step", "clustering-stage control step")):
        for dens, ls in (("paper", "-"), ("sparse", "--")):
            rows = [r for r in forces["rows"] if r["density"] == dens]
            n = [r["N"] for r in rows]
            ax.loglog(n, [r[f"{what}_ms"] for r in rows], "o" + ls, color="C0",
                      label=f"uavswarm ({dens})")
            ax.loglog(n, [r[f"{what}_ref_ms"] for r in rows], "s" + ls, color="C3",
                      label=f"NumPy + cKDTree ({dens})")
        n_all = sorted({r["N"] for r in forces["rows"]})
        base = [r for r in forces["rows"] if r["density"] == "paper"][1][f"{what}_ms"]
        ax.loglog(n_all, [base * x / n_all[1] for x in n_all], ":", color="grey",
                  label="∝ N")
        ax.set_title(title)
        ax.set_xlabel("N (UAVs)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("ms (median wall clock)")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes, < 60 s")
    ap.add_argument("--out", type=Path, default=Path("bench-results"), help="JSON folder")
    ap.add_argument("--plot", type=Path, default=None,
                    help="scaling plot (default: docs/img/bench-scaling.png for a full run, "
                         "OUT/bench-scaling.png with --quick)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    info = machine()
    print(f"machine: {info['cpu']}, {info['cores']} cores, load {info['load_avg_1_5_15']}")
    forces = bench_forces.run(args.quick)
    write_json(args.out, "forces", {"machine": info, "quick": args.quick, **forces})
    # right after the force benchmark, in steady state: after this process has sat idle (the
    # memory benchmark's subprocess), numba's passive OpenMP threads wake much faster for a few
    # hundred calls, which a running simulation never sees
    choice = bench_backends.run(args.quick)
    write_json(args.out, "backends", {"machine": info, "quick": args.quick, **choice})
    mc = bench_montecarlo.run(args.quick)
    write_json(args.out, "montecarlo", {"machine": info, "quick": args.quick, **mc})
    rl = bench_rl.run(args.quick)
    write_json(args.out, "rl", {"machine": info, "quick": args.quick, **rl})
    peers = bench_peers.run(args.quick)
    write_json(args.out, "peers", {"machine": info, "quick": args.quick, **peers})
    mem = bench_memory.run(args.quick)
    write_json(args.out, "memory", {"machine": info, "quick": args.quick, **mem})
    million = bench_million.run(args.quick)
    write_json(args.out, "million", {"machine": info, "quick": args.quick, **million})
    plot = args.plot or (args.out / "bench-scaling.png" if args.quick
                         else Path("docs/img/bench-scaling.png"))
    plot_scaling(forces, plot)
    total = time.perf_counter() - t0
    info_end = machine()
    write_json(args.out, "summary", {"machine": info, "load_avg_end": info_end["load_avg_1_5_15"],
                                     "seconds": total, "quick": args.quick, "plot": str(plot)})
    print(f"wrote {args.out}/{{forces,montecarlo,rl,memory,backends,summary}}.json and {plot} "
          f"in {total:.1f} s (load at end {info_end['load_avg_1_5_15']})")
    names = "forces,backends,montecarlo,peers,memory,million,summary"
    print(f"wrote {args.out}/{{{names}}}.json and {plot} in {total:.1f} s "
          f"(load at end {info_end['load_avg_1_5_15']})")


if __name__ == "__main__":
    main()
