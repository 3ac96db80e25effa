"""``uavswarm animate`` and ``uavswarm report`` on real (small) runs: the files, their frame
counts read back with ffmpeg, streamed Zarr input, the density view, and the --out rule (a
file uavswarm did not write is never replaced without --force)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from uavswarm.cli import app
from uavswarm.viz import animate as anim
from uavswarm.viz.outfile import MARKER, ours
from uavswarm.viz.source import open_view


def cli(*args: str) -> tuple[int, str]:
    r = CliRunner().invoke(app, list(args), env={"COLUMNS": "200"})
    return r.exit_code, r.output


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("small")
    code, text = cli("run", "--preset", "paper-mission", "--set", "n_agents=4", "--set",
                     "time.duration=4", "--seeds", "2", "--out", str(out), "--quiet",
                     "--no-plots")
    assert code == 0, text
    return out


def test_animate_mp4_frames_and_duration(small_run: Path) -> None:
    code, text = cli("animate", str(small_run), "--frames", "8", "--fps", "4", "--quiet")
    assert code == 0, text
    path = small_run / "swarm.mp4"
    frames, secs = anim.probe(path)
    assert (frames, secs) == (8, 2.0)
    assert f"{path}: 8 frames, 2.00 s at 4 fps, simulated 0-4 s" in " ".join(text.split())
    assert ours(path)
    # our own file is replaced without --force; no temporary file is left
    code, text = cli("animate", str(small_run), "--frames", "6", "--fps", "3", "--quiet",
                     "--seed", "1")
    assert code == 0, text
    assert anim.probe(path)[0] == 6
    assert not [p for p in small_run.iterdir() if p.name.startswith(".swarm")]


def test_animate_gif_and_bad_seed(small_run: Path, tmp_path: Path) -> None:
    gif = tmp_path / "a.gif"
    code, text = cli("animate", str(small_run), "--gif", "--out", str(gif), "--frames", "5",
                     "--dpi", "40", "--quiet")
    assert code == 0, text
    assert gif.read_bytes()[:6] == b"GIF89a" and ours(gif)
    assert anim.probe(gif)[0] == 5
    code, text = cli("animate", str(small_run), "--seed", "7", "--out", str(tmp_path / "b.mp4"))
    assert code == 2 and "--seed 7: not in this result (its seeds: 0, 1)" in text
    assert not (tmp_path / "b.mp4").exists()
    code, text = cli("animate", str(small_run), "--out", str(tmp_path / "c.gif"))
    assert code == 2 and "--gif" in text


def test_foreign_files_are_refused_unless_force(small_run: Path, tmp_path: Path) -> None:
    for cmd, name in (("animate", "mine.mp4"), ("report", "mine.html")):
        target = tmp_path / name
        target.write_text("a user's file\n")
        code, text = cli(cmd, str(small_run), "--out", str(target), "--frames", "4")
        assert code == 2, text
        assert "exists and was not written by uavswarm" in " ".join(text.split())
        assert target.read_text() == "a user's file\n"
        code, text = cli(cmd, str(small_run), "--out", str(target), "--frames", "4", "--force",
                         *(["--quiet"] if cmd == "animate" else []))
        assert code == 0, text
        assert ours(target)
    code, text = cli("report", str(small_run), "--out", str(tmp_path / "r.txt"))
    assert code == 2 and ".html" in text
    code, text = cli("report", str(tmp_path / "nowhere"))
    assert code == 2 and "no such file or directory" in text


def test_streamed_zarr_run_density_view(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                        ) -> None:
    out = tmp_path / "z"
    code, text = cli("run", "--preset", "paper-cluster", "--set", "n_agents=30", "--set",
                     "time.duration=2", "--set", 'output.stream="on"', "--set",
                     "output.keep_every=4", "--out", str(out), "--quiet", "--no-plots",
                     "--report")
    assert code == 0, text
    assert (out / "trajectory.zarr").is_dir() and (out / "report.html").is_file()
    view = open_view(out)
    assert view.ds["position"].chunks is not None  # lazy: read chunk by chunk
    monkeypatch.setattr(anim, "MAX_MARKERS", 10)
    info = anim.animate(view, tmp_path / "d.mp4", fps=5, n_frames=5)
    assert info.density and (info.frames, info.seconds) == (5, 1.0)
    html = (out / "report.html").read_text()
    assert f'content="{MARKER} report' in html[:2000]
    assert not re.findall(r"<script[^>]*\bsrc=[^>]*http", html)


def test_report_of_a_chosen_seed(small_run: Path, tmp_path: Path) -> None:
    import json

    out = tmp_path / "s1.html"
    code, text = cli("report", str(small_run), "--seed", "1", "--frames", "3", "--out", str(out))
    assert code == 0, text
    html = out.read_text()
    assert "seed 1 (2 of 2 seeds)" in html
    m = json.loads((small_run / "metrics.json").read_text())
    row = next(r for r in m["per_seed"] if r["seed"] == 1)
    assert "<th class=\"\">seed 1</th>" in html and "mean of 2 seeds" in html
    assert f"<td class=\"\">{row['final_C_bar']:.4g}</td>" in html
