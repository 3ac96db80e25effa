"""``uavswarm animate`` and ``uavswarm report`` on a streamed 10⁵-UAV run: wall time and peak
memory of each command, as a user runs them.

    .venv/bin/python -m benchmarks.bench_animate [--n 100000] [--duration 10]

Makes the run with the CLI (``paper-cluster``, the start square widened so that N UAVs fit 2 m
apart, ``time.record_every = 2``, ``output.stream = "on"``: the record goes to
``trajectory.zarr`` during the run), then animates it (default settings: at most 300 frames,
here one per recorded sample) and writes its report, each command in a fresh subprocess whose
peak resident memory (``ru_maxrss`` of the child) is reported.  The paper mission (N = 20,
300 frames) is timed alongside for scale.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from benchmarks.bench_whole_run import _CHILD, _side
from benchmarks.common import print_table


def _measure(*args: str) -> tuple[float, float, str]:
    """Wall seconds, peak RSS [MB] and stdout of ``uavswarm ARGS`` in a fresh process."""
    cli = [sys.executable, "-m", "uavswarm.cli", *args]
    proc = subprocess.run([sys.executable, "-c", _CHILD, *cli], capture_output=True, text=True,
                          check=True)
    rc, wall, peak = proc.stdout.split()[:3]
    if int(rc) != 0:
        raise RuntimeError(f"uavswarm {' '.join(args)} failed: {proc.stderr}")
    return float(wall), float(peak), proc.stdout


def run(n: int = 100_000, duration: float = 10.0) -> dict[str, Any]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        big, small = Path(tmp) / "big", Path(tmp) / "mission"
        steps = [
            ("run (streamed)", ["run", "--preset", "paper-cluster", "--set", f"n_agents={n}",
                                "--set", f"initial.side={_side(n):.0f}", "--set",
                                f"time.duration={duration}", "--set", "time.record_every=2",
                                "--set", 'output.stream="on"', "--out", str(big), "--quiet",
                                "--no-plots"]),
            ("animate", ["animate", str(big), "--quiet"]),
            ("report", ["report", str(big)]),
            ("run paper-mission", ["run", "--preset", "paper-mission", "--out", str(small),
                                   "--quiet", "--no-plots"]),
            ("animate paper-mission", ["animate", str(small), "--quiet"]),
        ]
        for name, args in steps:
            wall, peak, _ = _measure(*args)
            n_of = n if "paper-mission" not in name else 20
            rows.append([name, n_of, round(wall, 1), round(peak)])
        video = big / "swarm.mp4"
        from uavswarm.viz.animate import probe

        frames, secs = probe(video)
        store = sum(f.stat().st_size for f in (big / "trajectory.zarr").rglob("*")
                    if f.is_file())
    cols = ["command", "N", "wall s", "peak RSS MB"]
    print_table(f"animate / report of a streamed N = {n} run ({duration:g} s simulated; "
                f"video: {frames} frames, {secs:.2f} s; Zarr store {store / 1e6:.0f} MB)",
                cols, rows)
    return {"columns": cols, "table": rows, "frames": frames, "seconds": secs,
            "store_mb": store / 1e6}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args(argv)
    run(args.n, args.duration)


if __name__ == "__main__":
    main()
