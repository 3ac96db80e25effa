"""The benchmark suite still runs (``make bench-quick``'s code path) and its results hold what
docs/performance.md reads from them.  Slow: ~1 min; run with ``make test-slow``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from uavswarm.pairs import choose_backend

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_quick_benchmarks_run_and_check_themselves(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    proc = subprocess.run([sys.executable, "-m", "benchmarks.run_all", "--quick", "--out",
                           str(out), "--plot", str(tmp_path / "scaling.png")],
                          cwd=ROOT, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    forces = json.loads((out / "forces.json").read_text())
    assert {r["N"] for r in forces["rows"]} == {100, 1000, 10_000}
    assert all(r["force_rel_err"] < 1e-9 and r["step_max_abs_diff"] < 1e-9
               for r in forces["rows"])
    mc = json.loads((out / "montecarlo.json").read_text())
    auto = mc["batched_auto_backend"]
    assert auto == choose_backend(mc["n_agents"], "auto", mc["seeds"])
    assert mc["batch_vs_single_max_abs_diff"] < 1e-9
    assert mc["loop_s_extrapolated"] > mc["batched_s"][auto]
    rl = json.loads((out / "rl.json").read_text())
    assert {r["batch"] for r in rl["results"]} == {1, 16, 256}
    assert all(r["steps_per_s"] > 0 for r in rl["results"])
    mem = json.loads((out / "memory.json").read_text())
    assert mem["table"] and (tmp_path / "scaling.png").stat().st_size > 0
    choice = json.loads((out / "backends.json").read_text())
    assert choice["rows"] and all(r["force_rel_err"] < 1e-9 for r in choice["rows"])
    # the auto choice is always one of the timed backends, timed no faster than the fastest
    assert all(1.0 <= r["regret"] < float("inf") for r in choice["rows"])
    peers = json.loads((out / "peers.json").read_text())
    assert "uavswarm force float64" in peers["times"]
    assert peers.get("c_rel_err", 0.0) < 1e-9  # the plain C reference agrees where it ran
    assert peers["float32_error"]["rel_err_median"] < 1e-4
    million = json.loads((out / "million.json").read_text())
    assert million["runs"][0]["peak_rss_mb"] > 0 and million["runs"][0]["per_sample_s"] > 0
