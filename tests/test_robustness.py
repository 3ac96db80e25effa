"""The robustness table (issue 16): verdict words follow the numbers; the pipeline runs."""

from __future__ import annotations

import numpy as np

from uavswarm.studies.robustness import report as RR
from uavswarm.studies.robustness import study as RB

V_OK, V_BAD = RB.Verdict(True, "fine"), RB.Verdict(False, "ratio 1.3 [1.1, 1.5]")


def test_axis_sentence_and_cell_follow_the_verdicts():
    lv = (14.3, 8.0, 5.0, 3.0)
    s = RR.axis_sentence("1", "range", lv, [V_OK, V_OK, V_BAD, V_OK])
    assert s.startswith("holds to 8 m, stops holding at 5 m (ratio 1.3") and "again at 3 m" in s
    assert RR.cell("range", lv, [V_OK, V_OK, V_BAD, V_BAD]) == "✓ to 8 m, ✗ at 5 m"
    assert RR.axis_sentence("1", "range", lv, [V_OK] * 4).startswith("holds at every")
    assert RR.cell("drop", (0.0, 0.5), [V_BAD, V_OK]) == "✗ even exact"


def test_claim_tests_use_their_thresholds():
    n = 6
    exp = {"tv_rate": np.full(n, 80.0), "reach": np.full(n, 1.0)}
    good = {"tv_rate": np.full(n, 2.0), "reach": np.full(n, 1.05)}
    slow = {"tv_rate": np.full(n, 2.0), "reach": np.full(n, 1.2)}
    never = {"tv_rate": np.full(n, 2.0), "reach": np.r_[np.full(n - 1, 1.0), np.nan]}
    assert RB.claim1(good, exp).holds and not RB.claim1(slow, exp).holds
    assert "never reaches" in RB.claim1(never, exp).why
    seg = {"C_bar": np.linspace(1.3, 1.4, n), "osc": np.full(n, 0.1), "collisions": np.zeros(n),
           "max_radius": np.full(n, 3.0), "cluster_radius": np.full(n, 10.0),
           "converge_radius": np.full(n, 15.0), "groups": np.ones(n)}
    fix = {**seg, "C_bar": np.linspace(1.0, 1.1, n), "osc": np.full(n, 0.2)}
    assert RB.claim3(seg, fix).holds and not RB.claim3(fix, seg).holds
    assert RB.claim4(seg).holds and RB.works(seg).holds
    split = {**seg, "groups": np.r_[2.0, np.ones(n - 1)]}
    assert RB.works(split).why == f"1/{n} fragmented"


def test_tiny_table_end_to_end(tmp_path):
    prof = RB.Profile(seeds=3, n_cruise=4, cruise_duration=6.0, n_cluster=5,
                      cluster_duration=8.0, axes={"drop": (0.0, 0.7), "lost": (0, 2)})
    res = RB.run_all(prof, workers=1)
    assert res["data"]["drop"]["0"] is res["data"]["lost"]["0"]  # the ideal level once
    lost = res["data"]["lost"]["2"]["segmented"]
    assert np.all(np.isfinite(lost["C_bar_before"])) and "recluster" in lost
    drop = res["data"]["drop"]["0.7"]["segmented"]["connected"]
    assert drop.mean() < res["data"]["drop"]["0"]["segmented"]["connected"].mean() + 1e-12
    text = RR.report(res, "uavswarm robustness --test")
    assert text.count("\n| 1. CL-RCO") == 1 and "### Along drop rate" in text
    page = tmp_path / "results.md"
    page.write_text("# Results\n\nkept\n")
    RR.write_section(page, text)
    RR.write_section(page, text)
    body = page.read_text()
    assert body.startswith("# Results\n\nkept\n") and body.count("<!-- robustness:begin") == 1
    assert body.endswith("<!-- robustness:end -->\n")
    from uavswarm.io.sections import compose, sections

    assert compose("# Results\n\nkept\n", sections(body)) == body  # what figures --docs keeps


def test_cli_rejects_a_file_as_out(tmp_path):
    from typer.testing import CliRunner

    from uavswarm.cli import app

    f = tmp_path / "f"
    f.write_text("mine")
    r = CliRunner().invoke(app, ["robustness", "--out", str(f), "--quick"])
    assert r.exit_code == 2 and "is a file" in r.output and f.read_text() == "mine"
