"""Markdown tables of a benchmark run: ``python -m benchmarks.report bench-results/``
(pasted into docs/performance.md)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.common import markdown_table


def main(folder: str = "bench-results") -> None:
    out = Path(folder)
    for name in ("forces", "montecarlo", "rl", "memory", "backends", "peers", "million"):
        path = out / f"{name}.json"
        if path.exists():
            data = json.loads(path.read_text())
            print(f"### {name}\n")
            print(markdown_table(data["columns"], data["table"]))
            print()
            if name == "peers":
                print(f"float32 error: {data['float32_error']}\n")
    summ = out / "summary.json"
    if summ.exists():
        s = json.loads(summ.read_text())
        m = s["machine"]
        print(f"machine: {m['cpu']}, {m['cores']} cores, numba {m['numba']} "
              f"({m['numba_threads']} threads), numpy {m['numpy']}, scipy {m['scipy']}; load "
              f"average at start {m['load_avg_1_5_15']}, at end {s['load_avg_end']}; "
              f"{s['seconds']:.0f} s in all")


if __name__ == "__main__":
    main(*sys.argv[1:])
