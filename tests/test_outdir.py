"""The --out rule (uavswarm.io.outdir, docs/cli.md): a run never replaces or deletes a file it did
not write; a rerun replaces exactly its own files; a publication stopped at any step leaves no
result that reads as complete; stale staging is removed by the next run."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from uavswarm.cli import app
from uavswarm.io import outdir

RUN = ["run", "--preset", "paper-cluster", "--set", "time.duration=2", "--set", "n_agents=5",
       "--quiet"]


def invoke(*args: str):
    r = CliRunner().invoke(app, list(args), env={"COLUMNS": "200"})
    if r.exception is not None and not isinstance(r.exception, SystemExit):
        raise r.exception
    return r


def snapshot(d: Path) -> dict[str, str]:
    """Every path under ``d`` with a hash of its content (or its link target)."""
    out = {}
    for p in sorted(d.rglob("*")):
        rel = str(p.relative_to(d))
        if p.is_symlink():
            out[rel] = "-> " + os.readlink(p)
        elif p.is_file():
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
        else:
            out[rel] = "dir"
    return out


def users_dir(d: Path) -> Path:
    """A directory holding a user's own files, named like outputs of a run."""
    d.mkdir()
    (d / "config.toml").write_text("my own config\n")
    (d / "overview.png").mkdir()
    (d / "overview.png" / "holiday.jpg").write_bytes(b"\xff\xd8 precious")
    (d / "notes.txt").write_text("notes\n")
    return d


def test_users_directory_is_refused_untouched(tmp_path):
    d = users_dir(tmp_path / "mine")
    before = snapshot(d)
    r = invoke(*RUN, "--out", str(d))
    assert r.exit_code == 2 and "holds files that no uavswarm run wrote" in r.stderr
    assert "--force" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert snapshot(d) == before
    # --force writes beside a user's files, but never over one named like an output
    r = invoke(*RUN, "--out", str(d), "--force")
    assert r.exit_code == 2 and "'config.toml' is not a file of an earlier uavswarm run" \
        in r.stderr, r.stderr
    assert snapshot(d) == before
    (d / "config.toml").unlink()
    before = snapshot(d)
    r = invoke(*RUN, "--out", str(d), "--force", "--no-plots")
    assert r.exit_code == 0, r.stderr
    after = snapshot(d)
    assert {k: v for k, v in after.items() if k in before} == before  # the user's files intact
    man = json.loads((d / outdir.MANIFEST).read_text())
    assert set(man["files"]) == {"config.toml", "metrics.json", "trajectory.nc"}
    assert man["complete"] is True
    # plots are named like the user's directory: refused at publication, nothing lost
    before = snapshot(d)
    r = invoke(*RUN, "--out", str(d), "--force")
    assert r.exit_code == 2 and "'overview.png' is not a file of an earlier" in r.stderr
    assert snapshot(d) == before
    assert not any(p.name.startswith(outdir.STAGING_PREFIX) for p in d.iterdir())


def test_rerun_replaces_exactly_its_own_files(tmp_path):
    d = tmp_path / "out"
    assert invoke(*RUN, "--out", str(d)).exit_code == 0
    first = set(json.loads((d / outdir.MANIFEST).read_text())["files"])
    assert {"trajectory.nc", "overview.png", "metrics.json"} <= first
    # a second run without trajectory and plots: the first run's trajectory and plots go,
    # so `show` cannot pair an old trajectory with new metrics
    r = invoke(*RUN, "--out", str(d), "--no-trajectory", "--no-plots", "--set", "seed=4")
    assert r.exit_code == 0, r.stderr
    assert {p.name for p in d.iterdir()} == {"config.toml", "metrics.json", outdir.MANIFEST}
    assert json.loads((d / "metrics.json").read_text())["seed"] == 4
    r = invoke("show", str(d))
    assert r.exit_code == 2 and "no trajectory" in r.stderr


def test_symlink_in_place_of_an_output_is_refused(tmp_path):
    d = tmp_path / "out"
    assert invoke(*RUN, "--out", str(d), "--no-plots").exit_code == 0
    precious = tmp_path / "precious.nc"
    precious.write_bytes(b"user data")
    (d / "trajectory.nc").unlink()
    (d / "trajectory.nc").symlink_to(precious)
    r = invoke(*RUN, "--out", str(d), "--no-plots")
    assert r.exit_code == 2 and "trajectory.nc" in r.stderr
    assert precious.read_bytes() == b"user data" and (d / "trajectory.nc").is_symlink()


def test_empty_out_and_stale_staging(tmp_path):
    r = invoke(*RUN, "--out", "")
    assert r.exit_code == 2 and "--out is empty" in r.stderr
    d = tmp_path / "out"
    assert invoke(*RUN, "--out", str(d), "--no-plots").exit_code == 0
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    host = __import__("socket").gethostname().replace(".", "_")
    stale = d / f"{outdir.STAGING_PREFIX}{host}.{dead}.abc123"
    stale.mkdir()
    (stale / "metrics.json").write_text("{}")
    legacy = d / f"{outdir.STAGING_PREFIX}k2j3h4"  # the name of staging before the manifest
    legacy.mkdir()
    alive = d / f"{outdir.STAGING_PREFIX}{host}.{os.getpid()}.def456"  # a run in progress
    alive.mkdir()
    assert invoke(*RUN, "--out", str(d), "--no-plots").exit_code == 0
    assert not stale.exists() and not legacy.exists() and alive.exists()


def fake_run(d: Path, files: dict[str, bytes], force: bool = False) -> list[Path]:
    """Claim ``d`` and publish ``files`` the way ``uavswarm run`` does (no simulation)."""
    target = outdir.claim(d, force=force)
    for name, data in files.items():
        (target.staging / name).write_bytes(data)
    return target.publish()


OLD = {"metrics.json": b'{"old": true}', "config.toml": b"old", "trajectory.nc": b"old",
       "overview.png": b"old"}
NEW = {"metrics.json": b'{"new": true}', "config.toml": b"new", "extra.png": b"new"}


@pytest.mark.parametrize("stop_at", range(8))
def test_publication_stopped_at_any_step(tmp_path, monkeypatch, stop_at):
    """Kill the publication after ``stop_at`` renames: metrics.json exists only when every
    file of one run (old or new) is in place and the manifest says complete."""
    d = tmp_path / "out"
    fake_run(d, OLD)
    real_replace = os.replace
    calls = {"n": 0}

    class Killed(BaseException):
        pass

    def replace(a, b):
        if calls["n"] == stop_at:
            raise Killed()
        calls["n"] += 1
        return real_replace(a, b)

    target = outdir.claim(d)
    for name, data in NEW.items():
        (target.staging / name).write_bytes(data)
    monkeypatch.setattr(outdir.os, "replace", replace)
    try:
        target.publish()
        finished = True
    except Killed:
        finished = False
    monkeypatch.setattr(outdir.os, "replace", real_replace)
    assert finished == (stop_at >= 7)
    state = outdir.results_state(d)
    visible = {p.name for p in d.iterdir() if not p.name.startswith(".")}
    if (d / "metrics.json").exists():
        assert state == "complete"
        assert set(json.loads((d / outdir.MANIFEST).read_text())["files"]) == visible
        run = OLD if (d / "metrics.json").read_bytes() == OLD["metrics.json"] else NEW
        assert visible == set(run) and all((d / n).read_bytes() == run[n] for n in run)
    else:
        assert state == "incomplete"
    if not finished:  # the killed process is gone: its staging now looks like a dead run's
        os.rename(target.staging, d / f"{outdir.STAGING_PREFIX}killed")
    # the next run repairs the directory: exactly its files, nothing stale, no staging
    fake_run(d, NEW)
    assert outdir.results_state(d) == "complete"
    assert {p.name for p in d.iterdir()} == {*NEW, outdir.MANIFEST}
