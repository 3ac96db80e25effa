"""CPU time of starting uavswarm (issue 21's target: ``uavswarm --version`` under 0.3 s).

Each command runs ``--repeat`` times in a fresh process; the CPU time (user + system of the
child, from ``os.wait4``) is the robust figure on a shared machine, the wall time is given
beside it.  Side by side, in one run: ``uavswarm --version``, ``import uavswarm`` (the public
API, resolved lazily), ``import uavswarm.sim.mission`` (what a run needs) and the bare
interpreter, so the package's own share can be read off.

    .venv/bin/python -m benchmarks.bench_startup [--repeat 10] [--out bench-results/]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from benchmarks.common import machine, print_table, write_json

COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "uavswarm --version": [shutil.which("uavswarm") or "uavswarm", "--version"],
    "import uavswarm": [sys.executable, "-c", "import uavswarm"],
    "import uavswarm.sim.mission": [sys.executable, "-c", "import uavswarm.sim.mission"],
}


def cpu_seconds(cmd: list[str]) -> tuple[float, float]:
    """``(CPU s, wall s)`` of one run of ``cmd`` in a fresh process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {proc.returncode}")
    return usage.ru_utime + usage.ru_stime, wall


def run(repeat: int = 10) -> dict[str, Any]:
    rows = []
    for name, cmd in COMMANDS.items():
        cpu, wall = zip(*(cpu_seconds(cmd) for _ in range(repeat)), strict=True)
        rows.append({"command": name, "cpu_s_min": min(cpu), "cpu_s_median": sorted(cpu)[
            len(cpu) // 2], "wall_s_median": sorted(wall)[len(wall) // 2]})
    return {"repeat": repeat, "rows": rows}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--out", type=Path, default=Path("bench-results"))
    args = ap.parse_args(argv)
    res = run(args.repeat)
    print_table("startup (fresh process each time)", ["command", "CPU s (min)",
                "CPU s (median)", "wall s (median)"],
                [[r["command"], r["cpu_s_min"], r["cpu_s_median"], r["wall_s_median"]]
                 for r in res["rows"]])
    write_json(args.out, "startup", {"machine": machine(), **res})


if __name__ == "__main__":
    main()
