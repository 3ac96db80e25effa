"""``uavswarm report`` on a sweep directory (table, metric-against-parameter plots) and on a
``compare`` directory (tables and bar charts by method)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from uavswarm import sweep as sw
from uavswarm.cli import app

GRID = """
name = "grid"
seeds = 3
[base]
preset = "paper-cluster"
set = ["n_agents=4", "time.duration=1"]
[grid]
"field.schedule" = ["segmented", "fixed"]
"cluster.k" = [2.0, 5.0]
"""


def _report(path: Path) -> str:
    r = CliRunner().invoke(app, ["report", str(path)], env={"COLUMNS": "200"})
    assert r.exit_code == 0, r.output
    assert "report" in r.output
    html = (path / "report.html").read_text()
    assert not re.findall(r"<(?:script|link)\b[^>]*(?:src|href)=[^>]*http", html, flags=re.I)
    return html


def test_sweep_report(tmp_path: Path) -> None:
    from distributed import Client

    out = tmp_path / "sweep"
    with Client(processes=False, n_workers=1, threads_per_worker=1,
                dashboard_address=None) as client:
        sw.run_sweep(sw.parse_sweep(GRID, "grid.toml"), out, client=client, progress=False)
    html = _report(out)
    assert "sweep report: grid" in html and "12/12 done, 0 failed, 0 pending" in html
    for axis in ("field.schedule", "cluster.k"):
        assert f'id="axis-{axis}"' in html
    # the table: one row per group (2 x 2), a mean [interval] per metric
    table = html.split('id="section-table"')[1].split("</table>")[0]
    assert table.count("<tr>") == 1 + 4 and "final_C_bar" in table
    row = re.search(r"<td class=\"l\">fixed</td><td class=\"\">2.0</td><td class=\"\">3</td>",
                    table)
    assert row, table[:2000]


@pytest.mark.slow
def test_compare_report(tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    r = CliRunner().invoke(app, ["compare", "--methods", "paper,olfati_saber_1", "--scenario",
                                 "mission_n10", "--seeds", "2", "--workers", "1",
                                 "--no-progress", "--out", str(out)])
    assert r.exit_code == 0, r.output
    html = _report(out)
    assert "uavswarm compare report" in html and 'id="bars-mission_n10"' in html
    table = html.split('id="section-table-mission_n10"')[1].split("</table>")[0]
    assert "paper (CL-RCO + segmented)" in table and "Olfati-Saber Alg. 1" in table
    assert '<td class=" fail">FAIL</td>' in table and "PASS (2 seeds)" in table
