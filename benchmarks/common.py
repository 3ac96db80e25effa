"""Shared helpers: jittered-lattice swarms, timing (median of repeats, wall and CPU), tables,
JSON and a description of the machine."""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

DENSITIES = {"paper": 2.5, "sparse": 4.5}
"""Settled spacing [m] of the two densities of the issue (d_0 = 14.3)."""


def jittered_lattice(n: int, spacing: float, seed: int = 0, b: int = 1) -> np.ndarray:
    """``(b, n, 2)`` square lattice of pitch ``spacing`` centred on the origin, each point
    jittered uniformly by ``±spacing/4`` per axis (seeded)."""
    rng = np.random.default_rng(seed)
    m = int(np.ceil(np.sqrt(n)))
    g = np.stack(np.meshgrid(np.arange(m), np.arange(m), indexing="ij"), -1).reshape(-1, 2)[:n]
    g = (g - (m - 1) / 2.0) * spacing
    return g[None] + rng.uniform(-0.25, 0.25, (b, n, 2)) * spacing


def timeit(fn: Callable[[], Any], repeats: int, min_time: float = 0.0) -> dict[str, float]:
    """Median wall and CPU (process) seconds of ``repeats`` calls after one warm-up call;
    repeats continue until ``min_time`` seconds of wall time have been spent."""
    fn()
    walls, cpus = [], []
    t_start = time.perf_counter()
    while len(walls) < repeats or time.perf_counter() - t_start < min_time:
        c0, w0 = time.process_time(), time.perf_counter()
        fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
        if len(walls) >= 50:
            break
    return {"wall_s": float(np.median(walls)), "cpu_s": float(np.median(cpus)),
            "repeats": len(walls)}


def machine() -> dict[str, Any]:
    """CPU model, cores, load average, library versions."""
    import numba
    import scipy

    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "load_avg_1_5_15": list(os.getloadavg()),
            "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__,
            "numba_threads": numba.config.NUMBA_NUM_THREADS,
            "platform": platform.platform()}


def print_table(title: str, columns: list[str], rows: list[list[Any]]) -> None:
    """A Rich table if Rich is installed, else plain text."""
    fmt = [[_fmt(v) for v in r] for r in rows]
    try:
        from rich.console import Console
        from rich.table import Table

        t = Table(title=title)
        for c in columns:
            t.add_column(c, justify="right")
        for r in fmt:
            t.add_row(*r)
        Console(width=200).print(t)
    except ImportError:  # pragma: no cover
        print(title)
        print(" | ".join(columns))
        for r in fmt:
            print(" | ".join(r))


def markdown_table(columns: list[str], rows: list[list[Any]]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        if v != v:
            return "–"
        if abs(v) >= 1e5 or (0 < abs(v) < 1e-2):
            return f"{v:.3g}"
        return f"{v:.4g}" if abs(v) < 100 else f"{v:.1f}"
    return str(v)


def write_json(out: Path, name: str, payload: dict[str, Any]) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{name}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=2, default=float))
    tmp.replace(path)
    return path
