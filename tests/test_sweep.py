"""Sweeps on real Dask: local cluster, external scheduler + workers, killed worker, killed
driver and resume, failing cases, malformed sweep files, the CLI (CliRunner and subprocess)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import typer
from tests.dask_cluster import external_cluster as start_cluster
from tests.dask_cluster import wait_for
from typer.testing import CliRunner

from uavswarm import sweep as sw
from uavswarm.cli.sweep import sweep_app

PY = sys.executable
TINY = """
name = "tiny"
seeds = 6
[base]
preset = "paper-cluster"
set = ["n_agents=5", "time.duration=2"]
[grid]
"field.schedule" = ["segmented", "fixed"]
"""
FAILING = """
name = "failing"
seeds = 3
[base]
preset = "paper-cluster"
set = ["n_agents=5", "time.duration=2", "initial.side=170"]
[grid]
# 5 UAVs 100 m apart in a 170 m square: below the random-placement bound, so the scenario
# validates, but redrawing never finds a spacing: the simulation raises
"initial.min_spacing" = [2.0, 100.0]
[execution]
retries = 1
"""
# slow enough to be interrupted: ~0.2 s per task, one seed per task, a part after each task
SLOW = """
name = "slow"
seeds = 20
[base]
preset = "paper-cluster"
set = ["n_agents=5", "time.duration=10"]
[execution]
batch_size = 1
flush_seconds = 0
"""
runner = CliRunner()


def write(tmp_path: Path, text: str, name: str = "sweep.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def parts(out: Path) -> list[Path]:
    return sorted((out / "results").glob("part-*.parquet"))


def check_exactly_once(out: Path, sweep: sw.Sweep) -> None:
    raw = sw.read_parts(out)
    ids = list(raw["case_id"])
    assert len(ids) == len(set(ids)), "a case was recorded twice"
    assert set(ids) == {c.case_id for c in sweep.cases}
    man = json.loads((out / "sweep.json").read_text())
    assert {c["case_id"] for c in man["cases"]} == set(ids)
    assert not list((out / "results").glob(".*.tmp"))


# ------------------------------------------------------------------------------ schema, pure
def test_expansion_ids_and_batching(tmp_path: Path) -> None:
    text = """
name = "x"
seeds = {start = 10, count = 4}
[base]
preset = "paper-cluster"
[grid]
"cruise.law" = ["clrco", "power"]
"field.schedule" = ["segmented", "fixed", "continuous"]
[[zip]]
"cluster.k" = [1, 2.5]
"cluster.k_omega" = [0.5, 1.0]
"""
    s = sw.parse_sweep(text, "x.toml")
    assert len(s) == 2 * 3 * 2 * 4
    assert len(s.groups) == 12
    assert s.axis_keys == ["cruise.law", "field.schedule", "cluster.k", "cluster.k_omega"]
    assert len({c.case_id for c in s.cases}) == len(s)
    # the ID depends on the resolved config, the seed and the version, nothing else
    s2 = sw.parse_sweep(text.replace('name = "x"', 'name = "y"'), "y.toml")
    assert [c.case_id for c in s2.cases] == [c.case_id for c in s.cases]
    c0 = s.cases[0]
    cfg = s.groups[c0.group_id]
    assert c0.case_id == sw.case_id(cfg, c0.seed, sw.package_version())
    assert c0.case_id != sw.case_id(cfg, c0.seed, "0.0.0-other")
    assert cfg["cruise"]["law"] == "clrco" and cfg["cluster"]["k"] == 1
    assert c0.params["cluster.k"] == 1.0  # mixed int/float axis shown as float
    tasks = sw.plan_tasks(s, s.cases, n_workers=2)
    assert sum(len(t["cases"]) for t in tasks) == len(s)
    assert all(len({t["group_id"]}) == 1 and len(t["cases"]) <= 16 for t in tasks)
    # one seed batch per config when cases are few per worker
    assert max(len(t["cases"]) for t in tasks) == 4


@pytest.mark.parametrize(("text", "needle"), [
    ("seeds = 2\n[base]\npreset = 'nope'\n", "base.preset 'nope' is unknown"),
    ("seeds = 2\n", "base is missing"),
    ("[base]\npreset = 'paper-cluster'\n[grid]\n'cruise.lwa' = ['x']\n",
     "grid key 'cruise.lwa': unknown key 'lwa' in 'cruise'"),
    ("[base]\npreset = 'paper-cluster'\n[grid]\n'cruise.law' = ['clrco', 'bogus']\n",
     "unknown reaching law 'bogus'"),
    ("[base]\npreset = 'paper-cluster'\n[grid]\n'field.schedule' = ['nope']\n",
     "case field.schedule='nope': field.schedule"),
    ("[base]\npreset = 'paper-cluster'\n[[zip]]\n'cluster.k' = [1, 2]\n"
     "'cluster.k_omega' = [1]\n", "zipped lists must have equal lengths"),
    ("[base]\npreset = 'paper-cluster'\n[grid]\n'cluster.k' = []\n", "empty list"),
    ("[base]\npreset = 'paper-cluster'\n[grid]\nseed = [1, 2]\n", "top-level `seeds`"),
    ("seeds = [1, 1]\n[base]\npreset = 'paper-cluster'\n", "duplicate seeds"),
    ("[base]\npreset = 'paper-cluster'\nseeds = 3\n",
     "unknown key 'base.seeds' (allowed here: preset, file, set; top-level keys such as "
     "'seeds' go before the first [table])"),
    ("[base]\npreset = 'paper-cluster'\n[grids]\n'cluster.k' = [1]\n", "unknown key 'grids'"),
    ("[base]\npreset = 'paper-cluster'\n[grid]\n'cluster.k' = [-1.0]\n", "cluster.k = -1.0"),
    ("[base\n", "not valid TOML"),
])
def test_malformed_messages(tmp_path: Path, text: str, needle: str) -> None:
    with pytest.raises(sw.SweepError) as e:
        sw.parse_sweep(text, "bad.toml", tmp_path)
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("bad.toml") and needle in msg, msg


def test_malformed_cli_exit_2_nothing_written(tmp_path: Path) -> None:
    bad = write(tmp_path, "[base]\npreset = 'paper-cluster'\n[grid]\n'cluster.kk' = [1]\n")
    out = tmp_path / "out"
    r = runner.invoke(sweep_app, [str(bad), "--out", str(out)])
    assert r.exit_code == 2
    assert "unknown key 'kk' in 'cluster'" in r.output and "allowed here" in r.output
    assert not out.exists()
    r = runner.invoke(sweep_app, [str(tmp_path / "missing.toml"), "--out", str(out)])
    assert r.exit_code == 2 and "not found" in r.output and not out.exists()
    r = runner.invoke(sweep_app, ["status", str(tmp_path)])
    assert r.exit_code == 2 and "not a sweep output directory" in r.output
    # through the subprocess entry point as well
    p = subprocess.run([PY, "-m", "uavswarm.cli.sweep", str(bad), "--out", str(out)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "cluster.kk" in lines[0]
    assert not out.exists()


def test_sub_app_mounts_as_sweep(tmp_path: Path) -> None:
    """``app.add_typer(sweep_app, name="sweep")`` keeps ``sweep FILE`` / ``sweep table``."""
    app = typer.Typer()

    @app.command()
    def other() -> None:  # a second command so that `app` is a group
        pass

    app.add_typer(sweep_app, name="sweep")
    r = runner.invoke(app, ["sweep", "--help"])
    assert r.exit_code == 0 and "table" in r.output and "status" in r.output
    bad = write(tmp_path, "[base]\npreset = 'nope'\n")
    r = runner.invoke(app, ["sweep", str(bad), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "base.preset 'nope'" in r.output
    r = runner.invoke(app, ["sweep", "status", str(tmp_path)])
    assert r.exit_code == 2 and "not a sweep output directory" in r.output


# ------------------------------------------------------------------------------ local cluster
def test_local_cluster_sweep_cli(tmp_path: Path) -> None:
    """The default path: `sweep FILE --out DIR --workers 2` starts and stops a local cluster;
    rerunning skips everything; table and status read the results."""
    f = write(tmp_path, TINY)
    out = tmp_path / "out"
    r = runner.invoke(sweep_app, [str(f), "--out", str(out), "--workers", "2",
                                  "--no-progress"])
    assert r.exit_code == 0, r.output
    assert "12 cases: 12 ran" in r.output
    s = sw.load_sweep(f)
    check_exactly_once(out, s)
    df = sw.load_results(out)
    assert (df["status"] == "done").all()
    assert not df["worker"].str.endswith(f":{os.getpid()}").any()  # ran in worker processes
    assert df["metric.final_C_bar"].notna().all()
    assert set(df["param.field.schedule"]) == {"segmented", "fixed"}
    # temporaries of a killed sweep are removed by the next run in the same directory
    (out / "trajectories").mkdir()
    stale = [out / "results" / ".part-1-ab.parquet.tmp", out / "trajectories" / ".c.ab.nc.tmp"]
    for p in stale:
        p.write_bytes(b"partial")
    # rerun: nothing to do, nothing duplicated
    r = runner.invoke(sweep_app, ["run", str(f), "--out", str(out), "--no-progress"])
    assert r.exit_code == 0 and "0 ran" in r.output and "12 already finished" in r.output
    check_exactly_once(out, s)
    assert not any(p.exists() for p in stale)
    # another sweep may not take over this directory: refused, the manifest untouched
    before = (out / "sweep.json").read_bytes()
    other = write(tmp_path, TINY.replace('name = "tiny"', 'name = "other"'), "other.toml")
    r = runner.invoke(sweep_app, [str(other), "--out", str(out), "--no-progress"])
    assert r.exit_code == 2 and "holds the results of sweep 'tiny'" in r.output, r.output
    assert (out / "sweep.json").read_bytes() == before
    # nor a directory of the user's files (unless --force, and then beside them)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    r = runner.invoke(sweep_app, [str(f), "--out", str(mine), "--no-progress"])
    assert r.exit_code == 2 and "holds files that no sweep wrote ('notes.txt')" in r.output
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]
    r = runner.invoke(sweep_app, ["status", str(out)])
    assert r.exit_code == 0 and "12/12 done, 0 failed, 0 pending" in r.output
    r = runner.invoke(sweep_app, ["table", str(out), "--metric", "final_C_bar",
                                  "--out", str(tmp_path / "t.csv")])
    assert r.exit_code == 0, r.output
    import pandas as pd

    t = pd.read_csv(tmp_path / "t.csv")
    assert list(t["field.schedule"]) == ["fixed", "segmented"]
    assert (t["n"] == 6).all() and (t["ci95_lo"] < t["mean"]).all()
    assert (t["mean"] < t["ci95_hi"]).all()
    r = runner.invoke(sweep_app, ["table", str(out), "--group-by", "nope"])
    assert r.exit_code == 2 and "not an axis of this sweep" in r.output


def test_local_dashboard_on_loopback_only() -> None:
    from uavswarm.sweep.run import _local_cluster_kwargs

    kw = _local_cluster_kwargs(1)
    assert kw["dashboard_address"].startswith("127.0.0.1:") and kw["host"] == "127.0.0.1"


def test_worker_env_pinned() -> None:
    with sw.open_client(workers=1) as client:
        env = client.run(lambda: {k: os.environ.get(k) for k in sw.THREAD_ENV})
    (vals,) = env.values()
    assert vals == sw.THREAD_ENV


def test_impossible_case_rejected_before_running(tmp_path: Path) -> None:
    """Beyond the random-placement bound a grid point fails validation, before anything runs."""
    f = write(tmp_path, FAILING.replace("initial.side=170", "initial.side=30"))
    with pytest.raises(sw.SweepError, match=r"case initial.min_spacing=100.0: cannot place 5 UAVs"
                       r".* saturates at 1 UAVs; raise initial.side to at least 279 m"):
        sw.load_sweep(f)


def test_failing_case_recorded(tmp_path: Path) -> None:
    """A config that makes the simulation raise: retried, recorded with its message, the
    others complete; visible in status and table."""
    f = write(tmp_path, FAILING)
    out = tmp_path / "out"
    s = sw.load_sweep(f)
    with sw.open_client(workers=2) as client:
        rep = sw.run_sweep(s, out, client=client, progress=False)
        assert (rep.done, rep.failed) == (3, 3)
        check_exactly_once(out, s)
        df = sw.load_results(out)
        bad = df[df["status"] == "failed"]
        assert set(bad["param.initial.min_spacing"]) == {100.0}
        assert bad["error"].str.contains("ConfigError: cannot place 5 UAVs 100.0 m").all()
        assert (bad["attempts"] == 2).all()  # the batch, then one retry alone
        assert (df[df["status"] == "done"]["attempts"] == 1).all()
        # rerun: failed cases count as finished unless --retry-failed
        rep = sw.run_sweep(s, out, client=client, progress=False)
        assert rep.ran == 0
        rep = sw.run_sweep(s, out, client=client, progress=False, retry_failed=True)
        assert (rep.ran, rep.failed) == (3, 3)
        assert len(sw.load_results(out)) == 6
    r = runner.invoke(sweep_app, ["status", str(out)])
    assert r.exit_code == 0
    assert "3/6 done, 3 failed, 0 pending" in r.output
    # the command says so and exits 1 (nothing to run: no cluster is started)
    r2 = runner.invoke(sweep_app, [str(f), "--out", str(out), "--no-progress"])
    assert r2.exit_code == 1 and "error: 3 of 6 cases failed" in r2.output, r2.output
    assert "cannot place 5 UAVs" in r.output
    r = runner.invoke(sweep_app, ["table", str(out), "--metric", "final_C"])
    assert r.exit_code == 0 and "3 failed" in r.output
    t = sw.sweep_table(out, metrics=["final_C"])
    row = t[t["initial.min_spacing"] == 100.0].iloc[0]
    assert row["failed"] == 3 and row["n"] == 0


def test_trajectories_saved(tmp_path: Path) -> None:
    import xarray as xr

    text = TINY.replace("seeds = 6", "seeds = 2") + "[execution]\ntrajectories = true\n" \
        "decimate = 5\n"
    s = sw.parse_sweep(text, "t.toml")
    out = tmp_path / "out"
    with sw.open_client(workers=1) as client:
        sw.run_sweep(s, out, client=client, progress=False)
    files = sorted((out / "trajectories").glob("*.nc"))
    assert {p.stem for p in files} == {c.case_id for c in s.cases}
    with xr.open_dataset(files[0], engine="h5netcdf") as ds:
        assert ds["position"].dims == ("time", "agent", "axis")
        assert ds.sizes["agent"] == 5 and ds.sizes["time"] == 9  # 41 samples / 5, + last
        assert ds.attrs["case_id"] == files[0].stem


# ------------------------------------------------------------------------------ real cluster
@pytest.fixture
def external_cluster(tmp_path: Path):
    """`dask scheduler` and two `dask worker` processes on 127.0.0.1 (tests/dask_cluster.py),
    imports warmed; yields the address and the worker processes."""
    from distributed import Client

    with start_cluster(tmp_path, [{}, {}]) as cluster:
        with Client(cluster.scheduler, timeout=30) as c:
            c.run(lambda: __import__("uavswarm.sim.mission"))  # warm imports
        yield cluster.scheduler, cluster.procs


def test_external_scheduler_by_address(tmp_path: Path, external_cluster) -> None:
    address, _ = external_cluster
    f = write(tmp_path, TINY)
    out = tmp_path / "out"
    r = runner.invoke(sweep_app, [str(f), "--out", str(out), "--scheduler", address,
                                  "--no-progress"])
    assert r.exit_code == 0, r.output
    s = sw.load_sweep(f)
    check_exactly_once(out, s)
    df = sw.load_results(out)
    assert (df["status"] == "done").all()
    assert not df["worker"].str.endswith(f":{os.getpid()}").any()
    r = runner.invoke(sweep_app, [str(f), "--out", str(out), "--scheduler", address,
                                  "--workers", "3"])
    assert r.exit_code == 2 and "--workers applies to the local cluster only" in r.output


def test_unreachable_scheduler_exit_2(tmp_path: Path) -> None:
    f = write(tmp_path, TINY)
    out = tmp_path / "out"
    p = subprocess.run([PY, "-m", "uavswarm.cli.sweep", str(f), "--out", str(out),
                        "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "2"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "cannot connect" in p.stderr, p.stderr
    assert not out.exists()


def test_worker_killed_mid_sweep(tmp_path: Path, external_cluster) -> None:
    """SIGKILL one worker (and its nanny) while tasks run: Dask reruns its tasks on the other
    worker, and every case is recorded exactly once."""
    address, workers = external_cluster
    s = sw.parse_sweep(SLOW, "slow.toml")
    out = tmp_path / "out"
    result: dict = {}

    def go() -> None:
        try:
            result["report"] = sw.run_sweep(s, out, scheduler=address, progress=False)
        except BaseException as e:  # pragma: no cover - reported below
            result["error"] = e

    th = threading.Thread(target=go)
    th.start()
    wait_for(lambda: len(parts(out)) >= 3 if out.exists() else False, 90, "first results")
    os.killpg(workers[0].pid, signal.SIGKILL)
    assert len(sw.read_parts(out)) < len(s), "the kill should land mid-sweep"
    th.join(180)
    assert not th.is_alive() and "error" not in result, result
    rep = result["report"]
    assert rep.done == len(s) and rep.failed == 0
    check_exactly_once(out, s)
    df = sw.load_results(out)
    assert (df["status"] == "done").all()
    # the survivor finished the sweep: the last results all come from one worker process
    assert df.sort_values("finished_at")["worker"].iloc[-3:].nunique() == 1


def test_driver_killed_and_resumed(tmp_path: Path) -> None:
    """SIGKILL the sweep process (and its local cluster) mid-way, rerun the same command: no
    case lost or duplicated, IDs as expected; no temporary file is read as a result."""
    f = write(tmp_path, SLOW)
    out = tmp_path / "out"
    cmd = [PY, "-m", "uavswarm.cli.sweep", str(f), "--out", str(out), "--workers", "2",
           "--no-progress"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         start_new_session=True)
    try:
        wait_for(lambda: len(parts(out)) >= 2 if out.exists() else False, 120,
                 "first results")
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(30)
    s = sw.load_sweep(f)
    first = sw.read_parts(out)
    n_first = len(first)
    assert 0 < n_first < len(s), "the kill should land mid-sweep"
    assert first["case_id"].is_unique
    st = sw.sweep_status(out)
    assert (st.done, st.pending) == (n_first, len(s) - n_first)
    p2 = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert p2.returncode == 0, p2.stdout + p2.stderr
    assert f"{n_first} already finished" in p2.stdout
    check_exactly_once(out, s)
    assert set(first["case_id"]) <= set(sw.read_parts(out)["case_id"])
    assert not (out / ".sweep.lock").exists()
