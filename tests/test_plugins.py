"""The example plug-in (examples/plugin: a reaching law, a plant with its parameter model, a
stage with its own table, a baseline, a metric, a compare scenario) from fresh processes, from
the repository root, without editing the package: ``uavswarm run --plugin``, a scenario's
``plugins = [...]``, a local sweep, ``uavswarm compare``; it imports only the public API.
(The same plug-in on an external Dask cluster: tests/test_sweep_cluster_plugins.py.)"""

from __future__ import annotations

import ast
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
             "--set", "plant.params.drag=0.05", "--out", str(out), "--quiet", "--no-plots")
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["final_mean_speed"] > 0 and m["peak_speed"] >= m["final_mean_speed"]
    assert "examples.plugin" in (out / "config.toml").read_text()
    assert "drag = 0.05" in (out / "config.toml").read_text()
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


def test_the_example_imports_only_the_public_api():
    tree = ast.parse((ROOT / "examples" / "plugin" / "__init__.py").read_text())
    mods = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    mods |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert {m for m in mods if m.startswith("uavswarm")} == {"uavswarm"}, mods


def test_a_plugin_stage_reads_its_own_table_and_bad_keys_are_exit_2(tmp_path: Path):
    out = tmp_path / "aligned"
    r = _cli("run", "--plugin", "examples.plugin", "--preset", "paper-cruise", *SHORT,
             "--set", 'stage="aligned"', "--set", "aligned.gamma=2.0", "--out", str(out),
             "--quiet", "--no-plots")
    assert r.returncode == 0, r.stderr
    conf = (out / "config.toml").read_text()
    assert "[aligned]" in conf and "gamma = 2.0" in conf
    assert json.loads((out / "metrics.json").read_text())["final_mean_speed"] > 0
    # a typo in the stage's table or in the plant's params: one line naming the key, exit 2,
    # nothing written
    for bad, words in ((["--set", "aligned.gama=1"], "'aligned.gama' (allowed here: damping, "
                        "gamma)"),
                       (["--set", 'plant.name="quadratic_drag"', "--set",
                         "plant.params.dragg=1"], "plant.params.dragg: not a parameter of plant "
                        "'quadratic_drag' (allowed: drag)"),
                       (["--set", 'plant.name="quadratic_drag"', "--set",
                         "plant.params.drag=-1"], "plant.params.drag = -1: input should be "
                        "greater than or equal to 0")):
        r = _cli("run", "--plugin", "examples.plugin", "--preset", "paper-cruise", *bad,
                 "--out", str(tmp_path / "no"), "--quiet")
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and words in lines[0], r.stderr
    assert not (tmp_path / "no").exists()


def test_a_scenario_file_lists_the_plugin(tmp_path: Path):
    scen = tmp_path / "aligned.toml"
    scen.write_text('plugins = ["examples.plugin"]\nstage = "aligned"\nn_agents = 6\n'
                    '[time]\nduration = 2.0\n[initial]\nside = 20.0\n'
                    '[aligned]\ngamma = 1.5\n'
                    '[plant]\nname = "quadratic_drag"\nparams = {drag = 0.1}\n')
    out = tmp_path / "out"
    r = _cli("run", str(scen), "--out", str(out), "--quiet", "--no-plots")
    assert r.returncode == 0, r.stderr
    conf = (out / "config.toml").read_text()
    assert "gamma = 1.5" in conf and "drag = 0.1" in conf


def test_local_sweep_over_a_plugin_stage_and_plant_and_a_typo_is_exit_2_first(tmp_path: Path):
    sweep = tmp_path / "stage.toml"
    body = ('name = "plugin-stage"\nplugins = ["examples.plugin"]\nseeds = 1\n'
            '[base]\npreset = "paper-cruise"\n'
            'set = ["time.duration=2.0", "n_agents=6", "initial.side=20", '
            '"stage=\\"aligned\\"", "plant.name=\\"quadratic_drag\\""]\n'
            '[grid]\n"aligned.gamma" = [0.0, 2.0]\n"plant.params.{key}" = [0.0, 0.1]\n')
    sweep.write_text(body.format(key="drag"))
    out = tmp_path / "out"
    r = _cli("sweep", str(sweep), "--out", str(out), "--workers", "1", "--no-progress")
    assert r.returncode == 0, r.stderr
    import pandas as pd

    df = pd.concat(pd.read_parquet(p) for p in (out / "results").glob("part-*.parquet"))
    assert len(df) == 4 and set(df["status"]) == {"done"}, df[["status", "error"]]
    by = df.groupby("param.plant.params.drag")["metric.peak_speed"].mean()
    assert by[0.1] < by[0.0]  # the drag is felt
    # a typo in a plant's params is caught at expansion, before any worker starts
    sweep.write_text(body.format(key="dragg"))
    r = _cli("sweep", str(sweep), "--out", str(tmp_path / "typo"), "--workers", "1",
             "--no-progress")
    assert r.returncode == 2 and "plant.params.dragg: not a parameter" in r.stderr, r.stderr
    assert not (tmp_path / "typo").exists()


def test_compare_takes_the_plugin_baseline_metric_and_scenario(tmp_path: Path):
    r = _cli("compare", "--plugin", "examples.plugin", "--methods", "apf_alignment,apf",
             "--metrics", "final_mean_speed,final_C_bar", "--scenarios", "example_small",
             "--seeds", "1", "--workers", "1", "--no-progress", "--out", str(tmp_path / "cmp"))
    assert r.returncode == 0, r.stdout + r.stderr
    import pandas as pd

    tab = pd.read_csv(tmp_path / "cmp" / "comparison.csv")
    assert set(tab["method"]) == {"apf_alignment", "apf"}
    assert set(tab["metric"]) == {"final_mean_speed", "final_C_bar"}
    assert set(tab["scenario"]) == {"example_small"} and tab["mean"].notna().all()
