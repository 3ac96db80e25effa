"""`uavswarm compare --plugin`: a plug-in's baseline is a compare method, its summarised metric a
compare metric and its registered compare scenario a scenario, with no change to compare; the
plug-ins load before the names are checked.  Fresh processes (the registries stay clean for the
other tests); about 20 s on 2 cores."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]

PLUGIN = '''
"""A test plug-in: a baseline, a summarised metric and a small compare scenario."""
import numpy as np
from pydantic import Field

from uavswarm.control.apf import ApfController
from uavswarm.control.baselines import Baseline, BaselineParams, baselines
from uavswarm.metrics import metric_functions
from uavswarm.studies.compare import CompareScenario, compare_scenarios


class DampedParams(BaselineParams):
    damping: float = Field(0.5, ge=0)


baselines.register("damped_apf_xyz", Baseline(
    DampedParams, lambda prm, field, p_o, k_a: ApfController(field, p_o, k_a, prm.damping),
    "plain APF with damping 0.5 (test plug-in)"))


@metric_functions.register("spread_xyz", summary="final_spread_xyz")
def spread(p):
    """Largest distance of a UAV from the swarm's centre."""
    return np.max(np.linalg.norm(p - p.mean(axis=-2, keepdims=True), axis=-1), axis=-1)


compare_scenarios.register("tiny_xyz", CompareScenario(
    "tiny_xyz", "4 UAVs in a 10 m square about p_O, 5 s",
    {"n_agents": 4, "initial": {"center": [0.0, 0.0], "side": 10.0, "speed": 0.0,
                                "heading": "random"},
     "time": {"duration": 5.0}, "metrics": {"cluster_radius": 10.0},
     "disturbance": {"wind_accel": [0.0, 0.0], "wind_drift": [0.0, 0.0]}}, "near"))
'''


def _compare(cwd: Path, *args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "uavswarm.cli", "compare", *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=300)


def _plugin(tmp_path: Path) -> Path:
    (tmp_path / "cmp_plugin_xyz.py").write_text(PLUGIN)
    return tmp_path


def test_a_plugin_method_metric_and_scenario_run_in_compare(tmp_path: Path) -> None:
    cwd = _plugin(tmp_path)
    r = _compare(cwd, "--plugin", "cmp_plugin_xyz", "--methods", "damped_apf_xyz,apf",
                 "--metrics", "final_spread_xyz,final_C_bar", "--scenarios", "tiny_xyz",
                 "--seeds", "1", "--workers", "1", "--no-progress", "--out", "out")
    assert r.returncode == 0, r.stdout + r.stderr
    tab = pd.read_csv(cwd / "out" / "comparison.csv")
    assert set(tab["method"]) == {"damped_apf_xyz", "apf"}
    assert set(tab["metric"]) == {"final_spread_xyz", "final_C_bar"}
    assert set(tab["scenario"]) == {"tiny_xyz"}
    spread = tab[(tab["method"] == "damped_apf_xyz") & (tab["metric"] == "final_spread_xyz")]
    assert len(spread) == 1 and spread["n"].iloc[0] == 1 and 0 < spread["mean"].iloc[0] < 50
    md = (cwd / "out" / "comparison.md").read_text()
    assert "| metric | damped_apf_xyz | APF, fixed η |" in md
    assert "final_spread_xyz (no direction declared: not ranked)" in md
    # the sweep file names the plug-in, so `uavswarm sweep` reruns the same cases
    assert "cmp_plugin_xyz" in (cwd / "out" / "compare_sweep.toml").read_text()


def test_list_shows_the_plugin_names_and_a_bad_name_is_exit_2(tmp_path: Path) -> None:
    cwd = _plugin(tmp_path)
    r = _compare(cwd, "--plugin", "cmp_plugin_xyz", "--list")
    assert r.returncode == 0, r.stdout + r.stderr
    for name in ("damped_apf_xyz", "final_spread_xyz", "tiny_xyz", "paper", "smc_sat",
                 "final_C_bar", "mission_n50"):
        assert f"  {name}  " in r.stdout, name
    for flag, value, allowed in (("--methods", "nope_xyz", "damped_apf_xyz"),
                                 ("--metrics", "final_spread", "final_spread_xyz"),
                                 ("--scenario", "moon", "tiny_xyz")):
        bad = _compare(cwd, "--plugin", "cmp_plugin_xyz", flag, value, "--out", "no")
        lines = [ln for ln in (bad.stdout + bad.stderr).splitlines() if ln.strip()]
        assert bad.returncode == 2 and len(lines) == 1, bad.stdout + bad.stderr
        assert f"{flag} {value!r}: unknown" in lines[0] and allowed in lines[0], lines[0]
        assert not (cwd / "no").exists()
