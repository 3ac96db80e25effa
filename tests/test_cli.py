"""The `uavswarm` command: the happy path and every bad-input case of the issue, as a user
would meet them (a real subprocess: exit code, one line, no traceback, nothing written)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from uavswarm.cli import app

UAVSWARM = [sys.executable, "-m", "uavswarm.cli"]


def cli_inprocess(*args: str) -> subprocess.CompletedProcess:
    """The same command in this process (faster; used where no subprocess detail matters)."""
    r = CliRunner().invoke(app, list(args), env={"COLUMNS": "200"})
    if r.exception is not None and not isinstance(r.exception, SystemExit):
        raise r.exception
    return subprocess.CompletedProcess(args, r.exit_code, r.stdout, r.stderr)


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "COLUMNS": "200", "MPLBACKEND": "Agg"}
    return subprocess.run([*UAVSWARM, *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=300)


def assert_bad_input(res: subprocess.CompletedProcess, *needles: str) -> None:
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    assert "Traceback" not in res.stderr + res.stdout
    text = " ".join(res.stderr.split())
    for n in needles:
        assert n in text, (n, res.stderr)
    assert len([ln for ln in res.stderr.strip().splitlines() if ln.strip()]) == 1, res.stderr


def test_run_writes_results(tmp_path):
    out = tmp_path / "out"
    res = cli("run", "--preset", "paper-cluster", "--set", "time.duration=5", "--set",
              "n_agents=6", "--out", str(out), "--quiet")
    assert res.returncode == 0, res.stderr
    names = {p.name for p in out.iterdir()}
    assert {"trajectory.nc", "metrics.json", "config.toml", "trajectories.png",
            "clustering.png", "min_distance.png"} <= names
    assert not any(n.startswith(".") for n in names)
    m = json.loads((out / "metrics.json").read_text())
    assert m["scenario"] == "paper-cluster" and m["final_C"] > 0
    shown = cli("show", str(out / "trajectory.nc"))
    assert shown.returncode == 0 and "paper-cluster" in shown.stdout
    # the written config reproduces the run
    again = cli("run", str(out / "config.toml"), "--out", str(tmp_path / "again"), "--quiet",
                "--no-plots")
    assert again.returncode == 0, again.stderr
    m2 = json.loads((tmp_path / "again" / "metrics.json").read_text())
    assert m2["final_C"] == m["final_C"]


def test_run_many_seeds_aggregates(tmp_path):
    res = cli("run", "--preset", "paper-cluster", "--set", "time.duration=3", "--set",
              "n_agents=5", "--seeds", "3", "--out", str(tmp_path), "--quiet", "--no-plots")
    assert res.returncode == 0, res.stderr
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["n_seeds"] == 3 and len(m["per_seed"]) == 3 and "final_C" in m["mean"]


@pytest.mark.parametrize("args,needles", [
    (["--set", "cruise.law_params.alpha=1.2"], ["cruise", "alpha", "1.2", "less than 1"]),
    (["--set", "cluster.k=-1"], ["cluster.k", "-1", "greater than 0"]),
    (["--set", "n_agents=0"], ["n_agents", "0", "greater than or equal to 1"]),
    (["--set", "cluster.bogus=1"], ["unknown key", "cluster.bogus", "allowed here"]),
    (["--set", "time.Tc=\"fast\""], ["time.Tc", "fast", "valid number"]),
    (["--set", "field.schedule=\"wavy\""], ["field.schedule", "wavy", "segmented"]),
    (["--set", "cruise.law=\"magic\""], ["magic", "clrco"]),
    (["--set", "noequals"], ["--set", "key=value"]),
])
def test_bad_config_values(tmp_path, args, needles):
    out = tmp_path / "out"
    res = cli_inprocess("run", "--preset", "paper-mission", *args, "--out", str(out))
    assert_bad_input(res, *needles)
    assert not out.exists() or not any(out.iterdir())


def test_bad_file_inputs(tmp_path):
    out = tmp_path / "out"
    assert_bad_input(cli("run", str(tmp_path / "missing.toml"), "--out", str(out)),
                     "missing.toml", "not found")
    bad = tmp_path / "bad.toml"
    bad.write_text("n_agents = = 3\n")
    assert_bad_input(cli("run", str(bad), "--out", str(out)), "not valid TOML")
    typo = tmp_path / "typo.toml"
    typo.write_text("[cruise]\nlaw = 'clrco'\n[cruise.law_params]\nalpha = 1.2\n")
    assert_bad_input(cli("run", str(typo), "--out", str(out)), "alpha", "1.2")
    wrong_type = tmp_path / "type.toml"
    wrong_type.write_text("n_agents = 'twenty'\n")
    assert_bad_input(cli("run", str(wrong_type), "--out", str(out)), "n_agents", "twenty")
    assert not out.exists()
    assert_bad_input(cli("run", "--preset", "nope", "--out", str(out)), "nope", "paper-mission")
    assert_bad_input(cli("show", str(tmp_path / "nothing.nc")), "nothing.nc")


def test_unwritable_out_and_out_is_a_file(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    assert_bad_input(cli("run", "--preset", "paper-cluster", "--out", str(f)),
                     "existing file")
    assert_bad_input(cli("run", "--preset", "paper-cluster", "--out", str(f / "sub")),
                     "not writable")
    assert f.read_text() == "x"


def test_failed_simulation_leaves_nothing(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("old")
    # a huge gain makes the unicycle loop blow up? no: limits keep it finite; a NaN wind does
    res = cli("run", "--preset", "paper-cruise", "--set", "disturbance.wind_accel=[nan, 0.0]",
              "--out", str(out), "--quiet")
    assert res.returncode == 1
    assert "non-finite state" in res.stderr and "Traceback" not in res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_table_presets_schema():
    t = cli("table")
    assert t.returncode == 0 and "0.1608" in t.stdout and "(this table)" in t.stdout
    assert "0.0156" in cli_inprocess("table", "--rule", "D").stdout
    assert_bad_input(cli_inprocess("table", "--rule", "Z"), "rule", "Z")
    p = cli_inprocess("presets")
    assert all(n in p.stdout for n in ("paper-mission", "paper-cruise", "paper-cluster"))
    s = cli_inprocess("schema", "--markdown")
    assert "`cruise.law_params`" in s.stdout and "`field.d0`" in s.stdout


def test_example_scenario_validates():
    from uavswarm.config import load_scenario

    root = Path(__file__).resolve().parents[1]
    cfg = load_scenario(root / "examples" / "scenario_mission.toml")
    assert cfg.n_agents == 30 and cfg.cruise.law == "clrco" and cfg.time.duration == 150.0
