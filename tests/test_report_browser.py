"""The HTML report in a real browser: Debian's headless Chromium driven by Playwright.

The page must load with no console error and no request leaving it (every request that is not
``file:`` or ``data:`` is aborted and fails the test), hold its traces and frames, advance the
frame when Play is pressed, and render a non-blank picture.  Skipped only where
``/usr/bin/chromium`` is missing (``.ci/run`` installs it).
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from uavswarm.cli import app

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
FRAMES = 12


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report-run")
    r = CliRunner().invoke(app, ["run", "--preset", "paper-mission", "--set", "n_agents=6",
                                 "--set", "time.duration=30", "--out", str(out), "--quiet",
                                 "--no-plots"])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(app, ["report", str(out), "--frames", str(FRAMES), "--force"])
    assert r.exit_code == 0, r.output
    return out / "report.html"


def test_report_is_self_contained(report: Path) -> None:
    html = report.read_text()
    tags = re.findall(r"<(?:script|link)\b[^>]*>", html, flags=re.I)
    assert tags, "no script tag at all"
    assert not [t for t in tags if re.search(r"\b(?:src|href)\s*=", t, flags=re.I)
                and "http" in t.lower()]
    assert "Plotly" in html and 'id="swarm"' in html and 'id="signals"' in html
    for needle in ("Metrics (metrics.json)", "git revision", "[field]", "min_distance"):
        assert needle in html, needle


@pytest.mark.skipif(not CHROMIUM.exists(), reason="chromium is not installed at "
                    "/usr/bin/chromium (apt-get install chromium; .ci/run installs it)")
def test_report_in_headless_chromium(report: Path, tmp_path: Path) -> None:
    from playwright.sync_api import sync_playwright

    errors: list[str] = []
    outside: list[str] = []

    def route(r):
        url = r.request.url
        if url.startswith(("file:", "data:", "blob:")):
            r.continue_()
        else:
            outside.append(url)
            r.abort()

    with sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            str(tmp_path / "profile"), executable_path=str(CHROMIUM), headless=True, args=ARGS,
            viewport={"width": 1200, "height": 900})
        try:
            ctx.route("**/*", route)
            page = ctx.new_page()
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda q: None if q.url.startswith(("file:", "data:", "blob:"))
                    else outside.append(q.url))
            page.goto(report.as_uri(), wait_until="load")
            page.wait_for_function("() => window.Plotly && document.getElementById('swarm')"
                                   " && document.getElementById('swarm')._fullData")
            info = page.evaluate("""() => {
                const gd = document.getElementById('swarm');
                const sg = document.getElementById('signals');
                const ids = [...document.querySelectorAll('[id]')].map(e => e.id);
                return {unique_ids: new Set(ids).size === ids.length,
                        graph_div: gd.classList.contains('plotly-graph-div'),
                        traces: gd.data.length, frames: gd._transitionData._frames.length,
                        points: gd._fullData[0]._length, active: gd._fullLayout.sliders[0].active,
                        signal_traces: sg.data.length,
                        drawn: gd.querySelectorAll('.scatterlayer .point').length};
            }""")
            assert info["unique_ids"] and info["graph_div"]
            assert info["traces"] == 3  # UAVs, target, d_0 ring
            assert info["frames"] == FRAMES
            assert info["points"] == 6 and info["drawn"] >= 6
            assert info["signal_traces"] >= 3 + 2 * 6  # C, C̄, min d, |s| and a_cmd per UAV
            assert info["active"] == 0
            page.locator("#swarm .updatemenu-button").filter(has_text="Play").click()
            page.wait_for_function(
                "() => document.getElementById('swarm')._fullLayout.sliders[0].active >= 2",
                timeout=10_000)
            shot = page.screenshot(full_page=False)
            assert not errors, errors
            assert not outside, outside
            # the guard itself: a page that reaches out is caught
            probe = tmp_path / "probe.html"
            probe.write_text('<img src="http://192.0.2.1/x.png"><script>console.error("x")'
                             "</script>")
            page.goto(probe.as_uri(), wait_until="load")
            page.wait_for_timeout(200)
            assert outside and outside[0].startswith("http://192.0.2.1/") and "x" in errors
        finally:
            ctx.close()
    import matplotlib.image as mpimg

    img = mpimg.imread(io.BytesIO(shot), format="png")[..., :3]
    assert img.shape[0] > 500 and img.shape[1] > 500
    colours = np.unique((img.reshape(-1, 3) * 255).astype(np.uint8), axis=0)
    assert img.std() > 0.05 and len(colours) > 50, (img.std(), len(colours))
