"""Plug-ins from a fresh process: ``uavswarm run --plugin`` and a Dask sweep over a plug-in's
reaching law, both from the repository root without editing the package."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from uavswarm.sweep.tasks import run_task

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["--set", "time.duration=2.0", "--set", "n_agents=6", "--set", "initial.side=20"]


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "uavswarm.cli", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


def test_run_with_a_plugin_law_plant_and_metric(tmp_path: Path):
    out = tmp_path / "run"
    r = _cli("run", "--plugin", "examples.plugin", "--preset", "paper-cruise", *SHORT,
             "--set", 'cruise.law="smooth_exponential"', "--set", 'plant.name="quadratic_drag"',
             "--out", str(out), "--quiet", "--no-plots")
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["final_mean_speed"] > 0 and m["peak_speed"] >= m["final_mean_speed"]
    assert "examples.plugin" in (out / "config.toml").read_text()
    # without the plug-in the law is unknown: one line, exit 2, nothing written
    r2 = _cli("run", "--preset", "paper-cruise", "--set", 'cruise.law="smooth_exponential"',
              "--out", str(tmp_path / "no"), "--quiet")
    assert r2.returncode == 2 and "unknown reaching law 'smooth_exponential'" in r2.stderr
    r3 = _cli("run", "--plugin", "no_such_module_xyz", "--preset", "paper-cruise",
              "--out", str(tmp_path / "no"), "--quiet")
    assert r3.returncode == 2 and "no_such_module_xyz" in r3.stderr
    assert not (tmp_path / "no" / "metrics.json").exists()


def test_dask_sweep_over_a_plugin_law(tmp_path: Path):
    sweep = tmp_path / "law.toml"
    sweep.write_text(
        'name = "plugin-law"\nplugins = ["examples.plugin"]\nseeds = 2\n'
        '[base]\npreset = "paper-cruise"\n'
        'set = ["time.duration=2.0", "n_agents=6", "initial.side=20", '
        '"cruise.law=\\"smooth_exponential\\""]\n'
        '[grid]\n"cruise.law_params.phi" = [0.05, 0.2]\n')
    out = tmp_path / "out"
    r = _cli("sweep", str(sweep), "--out", str(out), "--workers", "1", "--no-progress")
    assert r.returncode == 0, r.stderr
    import pandas as pd

    df = pd.concat(pd.read_parquet(p) for p in (out / "results").glob("part-*.parquet"))
    assert len(df) == 4 and set(df["status"]) == {"done"}, df[["status", "error"]]
    assert df["metric.final_mean_speed"].notna().all()
    assert df.groupby("param.cruise.law_params.phi")["metric.cruise_band"].mean().nunique() == 2


@pytest.mark.parametrize("broken", [{"cruise": {"law": "nope"}}, {"plugins": ["no_such_xyz"]}])
def test_a_case_that_cannot_be_set_up_on_a_worker_is_a_failed_row(broken):
    from uavswarm.config import PRESETS

    task = {"config": {**PRESETS["paper-cruise"], **broken}, "group_id": "g",
            "params": {}, "cases": [["c0", 0], ["c1", 1]], "retries": 1,
            "trajectories": False, "decimate": 1, "plugins": []}
    rows = run_task(task)["rows"]
    assert [r["status"] for r in rows] == ["failed", "failed"]
    assert all(r["error"] for r in rows)
