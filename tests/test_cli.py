"""The `uavswarm` command: the happy path and every bad-input case of the issue, as a user
would meet them (a real subprocess: exit code, one line, no traceback, nothing written)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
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
    assert {n for n in names if n.startswith(".")} == {".uavswarm-run.json"}  # the manifest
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
    """A run that diverges (an unlimited APF with a huge attraction: finite input, infinite
    state) exits 1 on one line; --out keeps the user's file only, or is removed again if the run
    created it."""
    diverge = ["run", "--preset", "paper-cruise", "--set", "stage=apf", "--set",
               "field.k_a=1e300", "--quiet", "--no-plots"]
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("old")
    res = cli(*diverge, "--out", str(out), "--force")
    assert res.returncode == 1
    assert "non-finite state" in res.stderr and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    fresh = tmp_path / "new" / "deeper"
    res = cli_inprocess(*diverge, "--out", str(fresh))
    assert res.returncode == 1 and not (tmp_path / "new").exists()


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


def test_version():
    from uavswarm import __version__

    r = cli_inprocess("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"uavswarm {__version__}"


def test_user_text_is_never_markup(tmp_path):
    """`[/]` as a scenario name used to crash after the results were written (exit 1)."""
    out = tmp_path / "o[/x]"
    r = cli_inprocess("run", "--preset", "paper-cluster", "--set", "time.duration=2", "--set",
                      "n_agents=5", "--set", "name=[/]", "--set", "description=[red]x",
                      "--out", str(out), "--quiet", "--no-plots")
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "metrics.json").read_text())["scenario"] == "[/]"
    assert "[/] metrics" in r.stdout and f"to {out}/" in " ".join(r.stdout.split())
    shown = cli_inprocess("show", str(out))
    assert shown.returncode == 0 and "[/]" in shown.stdout and "o[/x]" in shown.stdout
    assert_bad_input(cli_inprocess("run", "--preset", "paper-mission", "--set",
                                   "stage=[red]evil"), "'[red]evil'")
    assert_bad_input(cli_inprocess("run", str(tmp_path / "[/x].toml")), "[/x].toml", "not found")
    # the terminal schema keeps every unit in brackets
    s = cli_inprocess("schema").stdout
    units = {u for _, _, d in __import__("uavswarm.config").config.schema_rows()
             for u in __import__("re").findall(r"\[[^\]]+\]", d)}
    assert {"[m]", "[m/s]", "[s]", "[rad/s]"} <= units
    assert all(u in s for u in units), [u for u in units if u not in s]


def test_collisions_are_stated_and_strict_fails(tmp_path):
    """A safety distance larger than the start spacing: collisions from the first sample."""
    base = ["run", "--preset", "paper-cluster", "--set", "time.duration=2", "--set",
            "n_agents=5", "--quiet", "--no-plots", "--no-trajectory"]
    args = [*base, "--set", "field.d_s=5", "--set", "initial.min_spacing=1"]
    r = cli_inprocess(*args, "--out", str(tmp_path / "a"))
    assert r.returncode == 0
    warning = [ln for ln in r.stderr.splitlines() if ln.startswith("warning: collisions")]
    assert len(warning) == 1 and "d_s = 5 m" in warning[0], r.stderr
    m = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert m["collision_samples"] > 0 and m["first_collision_time"] == 0.0
    r = cli_inprocess(*args, "--strict", "--out", str(tmp_path / "b"))
    assert r.returncode == 3 and (tmp_path / "b" / "metrics.json").exists()
    # no collision, no warning; --strict passes
    r = cli_inprocess(*base, "--strict", "--out", str(tmp_path / "c"))
    assert r.returncode == 0 and "collision" not in r.stderr


def test_metrics_json_keeps_nan_and_infinities_apart(tmp_path):
    from uavswarm.sim.summary import decode_metric, encode_metrics

    body = {"a": float("nan"), "b": float("inf"), "c": -float("inf"), "d": 1.5,
            "e": [float("inf"), 2.0], "f": {"g": float("nan")}}
    text = json.dumps(encode_metrics(body))

    def no_constants(name):
        raise AssertionError(f"non-standard JSON constant {name}")

    back = json.loads(text, parse_constant=no_constants)
    assert back == {"a": None, "b": "inf", "c": "-inf", "d": 1.5, "e": ["inf", 2.0],
                    "f": {"g": None}}
    vals = [decode_metric(back[k]) for k in "abcd"]
    assert np.isnan(vals[0]) and vals[1:] == [np.inf, -np.inf, 1.5]
    # a run's metrics.json is strict JSON: NaN metrics (no collision time) are null
    r = cli_inprocess("run", "--preset", "paper-cluster", "--set", "time.duration=2", "--set",
                      "n_agents=5", "--out", str(tmp_path), "--quiet", "--no-plots",
                      "--no-trajectory")
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "metrics.json").read_text(), parse_constant=no_constants)
    assert m["first_collision_time"] is None


@pytest.mark.parametrize("sets", [
    [], ["stage=apf", "apf.a_max=inf"], ["cruise.law=power", "cruise.law_params={k=3.0}"],
    ["stage=baseline", "baseline.name=olfati_saber_1", "field.table=[[1.0, 0.5], [14.3, 0.2]]"],
])
def test_config_toml_reruns_exactly(sets):
    import tomllib

    import tomli_w

    from uavswarm.cli import rerun_config
    from uavswarm.config import build_scenario, load_scenario

    cfg = load_scenario(preset="paper-mission", overrides=sets)
    text = tomli_w.dumps(rerun_config(cfg))
    again = build_scenario(tomllib.loads(text))
    # the same scenario, with the law's and baseline's defaults written out
    assert rerun_config(again) == rerun_config(cfg)
    assert again.model_copy(update={"cruise": cfg.cruise, "baseline": cfg.baseline}) == cfg
    assert again.cruise.law_kwargs() == cfg.cruise.law_kwargs()
    if "apf.a_max=inf" in sets:
        assert "a_max = inf" in text
    assert tomllib.loads(text)["cruise"]["law_params"] == cfg.cruise.law_kwargs() != {}


def test_docs_list_every_schema_key():
    from uavswarm.cli import schema_markdown

    doc = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    assert schema_markdown() in doc, "docs/cli.md is out of date: paste `uavswarm schema " \
        "--markdown` into its 'Scenario keys' section"


def test_sizes_that_cannot_fit_are_refused_at_load(tmp_path, monkeypatch):
    out = tmp_path / "out"
    r = cli_inprocess("run", "--preset", "paper-mission", "--set", "time.Tc=1e-7", "--out",
                      str(out))
    assert_bad_input(r, "time.Tc", "control periods")
    monkeypatch.setenv("UAVSWARM_MEMORY_BYTES", str(2**30))
    r = cli_inprocess("run", "--preset", "paper-mission", "--set", "n_agents=2000", "--set",
                      "initial.side=2000", "--set", "output.stream=off", "--out", str(out))
    assert_bad_input(r, "GiB", "time.record_every", 'output.stream = "on"')
    r = cli_inprocess("run", "--preset", "paper-cluster", "--seeds", "5000", "--out", str(out))
    assert_bad_input(r, "GiB", "5000 seeds")
    assert not out.exists()


def test_smaller_defects_of_issue_13(tmp_path):
    out = tmp_path / "out"
    r = cli_inprocess("run", "--preset", "paper-mission", "--set", "field.rule=a", "--out",
                      str(out))
    assert_bad_input(r, "field.rule = 'a'", "'A', 'B', 'C' or 'D'")
    assert "'a'," not in r.stderr
    r = cli_inprocess("run", "--preset", "paper-mission", "--set", "cruise=5", "--out", str(out))
    assert_bad_input(r, "cruise = 5", "table")
    assert "config" not in r.stderr.lower().replace("preset", "")
    assert_bad_input(cli_inprocess("run", "--preset", "paper-mission", "--set", "n_agents=true",
                                   "--out", str(out)), "n_agents = True", "boolean")
    assert_bad_input(cli_inprocess("run", str(tmp_path), "--out", str(out)), "is a directory")
    long = "x" * 1_000_000
    r = cli_inprocess("run", "--preset", "paper-mission", "--set", f"field.schedule={long}",
                      "--out", str(out))
    assert_bad_input(r, "field.schedule")
    assert len(r.stderr) < 600
    # a trajectory whose config attribute is not JSON
    import xarray as xr

    xr.Dataset({"x": ("time", [0.0, 1.0])}, coords={"time": [0.0, 1.0]},
               attrs={"config": "{not json"}).to_netcdf(tmp_path / "t.nc", engine="h5netcdf")
    assert_bad_input(cli_inprocess("show", str(tmp_path / "t.nc")), "config attribute")
    assert not out.exists()
