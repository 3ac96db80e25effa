"""The results page is rendered from summary.json: parameters come from the configuration as
run, and every sentence that compares or concludes flips when the numbers do."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path

import pytest

from uavswarm.studies.results.prose import facts, trend
from uavswarm.studies.results.report import render_results
from uavswarm.studies.results.verdicts import overall

ROOT = Path(__file__).resolve().parents[1]
SUMMARY = ROOT / "docs" / "img" / "results" / "summary.json"


@pytest.fixture(scope="module")
def summary() -> dict:
    return json.loads(SUMMARY.read_text())


def _flip_ratio(r: dict) -> None:
    """Invert a ratio interval (b/a -> a/b)."""
    lo, hi, m = r["lo"], r["hi"], r["mean"]
    r.update(mean=1 / m, lo=1 / hi, hi=1 / lo)


def test_docs_page_is_the_rendering_of_its_summary(summary: dict) -> None:
    """docs/results.md is exactly what the template makes of the committed summary.json (plus
    the marked sections other commands own, e.g. ``uavswarm robustness --docs``)."""
    from uavswarm.io.sections import compose, sections

    text = (ROOT / "docs" / "results.md").read_text()
    assert text == compose(render_results(summary, img_prefix="img/results/"), sections(text))


def test_parameters_in_prose_come_from_the_config(summary: dict) -> None:
    """Defect: "N = 20" was typed into sentences although --quick runs N = 10."""
    s = copy.deepcopy(summary)
    s["setup"]["cruise"]["n_agents"] = 37
    s["setup"]["cruise"]["Tc"] = 0.0625
    s["setup"]["cluster"]["n_agents"] = 41
    s["setup"]["mission"]["n_agents"] = 43
    s["setup"]["mission"]["start_distance"] = 123.0
    text = render_results(s)
    assert "N = 37 double integrators, Tc = 0.0625 s" in text
    assert "N = 41 unicycles" in text
    assert "N = 43 from" in text and "123 m from p_O" in text
    assert "1/(k k_a)" not in text  # no derived constant typed into prose


def test_chattering_trend_sentence_follows_the_map(summary: dict) -> None:
    """Defect: "the chattering ratio shrinks with Tc·ε" was printed whatever the map said
    (it grows).  Reverse the map and the sentence reverses."""
    s = copy.deepcopy(summary)
    m = s["maps"]["claim1"]
    for i, tc in enumerate(m["ys"]):
        for j, e in enumerate(m["xs"]):
            m["tv_ratio"][i][j] = 0.01 * tc * e
    assert "TV ratio grows with Tc·ε" in render_results(s)
    for i, tc in enumerate(m["ys"]):
        for j, e in enumerate(m["xs"]):
            m["tv_ratio"][i][j] = 0.01 / (tc * e)
    assert "TV ratio shrinks with Tc·ε" in render_results(s)


def test_claim3_oscillation_sentence_flips(summary: dict) -> None:
    s = copy.deepcopy(summary)
    r = s["monte_carlo"]["cluster"]["paired"]["segmented"]["osc_ratio"]
    r.update(mean=0.5, lo=0.4, hi=0.6)
    assert "segmented swarm oscillates less" in render_results(s)
    _flip_ratio(r)
    assert "segmented swarm oscillates more" in render_results(s)
    r.update(mean=1.0, lo=0.8, hi=1.2)
    assert "oscillates neither measurably more nor less" in render_results(s)


def test_claim2_sentences_flip(summary: dict) -> None:
    """Defect: "the APF equilibrium is stable ... outer-ring UAVs do not oscillate more" was
    fixed text."""
    s = copy.deepcopy(summary)
    k = s["prop1"]["kick"]["fixed"]
    k["ratio_rms"].update(mean=2.0, lo=1.5, hi=2.5)
    s["prop1"]["linear"]["fixed"]["n_unstable"] = 0
    k["frac_minimum"] = 1.0
    text = render_results(s)
    assert "outer UAVs oscillate\nmore than" in text or "outer UAVs oscillate more than" in \
        text.replace("\n", " ")
    assert "stable in every seed" in text
    k["ratio_rms"].update(mean=0.5, lo=0.4, hi=0.6)
    s["prop1"]["linear"]["fixed"]["n_unstable"] = 3
    text = render_results(s).replace("\n", " ")
    assert "outer UAVs oscillate less than" in text
    assert "stable in every seed" not in text


def test_continuous_reaching_sentence_follows_the_numbers(summary: dict) -> None:
    s = copy.deepcopy(summary)
    c = s["fig5"]["continuous"]
    c["clrco_slower_below"], c["crossover_s0"] = True, 7.5
    text = render_results(s).replace("\n", " ")
    assert re.search(r"CL-RCO is slower than the exponential law from \|s0\| below 7.5 and "
                     r"faster", text)
    c["clrco_slower_below"] = False
    text = render_results(s).replace("\n", " ")
    assert re.search(r"CL-RCO is faster than the exponential law from \|s0\| below 7.5 and "
                     r"slower", text)


def test_claim4_contribution_sentence(summary: dict) -> None:
    s = copy.deepcopy(summary)
    m = s["maps"]["claim4"]
    for row_c, row_e in zip(m["pass_frac"]["clrco"], m["pass_frac"]["exponential"],
                            strict=True):
        for j in range(len(row_c)):
            row_c[j], row_e[j] = 1.0, 0.5
    assert facts(s)["4"]["clrco_better_cells"] == len(m["ys"]) * len(m["xs"])
    assert "does better than the exponential cruise" in render_results(s).replace("\n", " ")


def test_trend_and_verdict_words() -> None:
    assert trend([1, 2, 3, 4], [1, 2, 3, 5])["word"] == "grows"
    assert trend([1, 2, 3, 4], [5, 3, 2, 1])["word"] == "shrinks"
    assert trend([1, 2, 3, 4], [1, 3, 1, 3])["word"] == "shows no monotone trend"
    assert overall({"a": "yes"}, [["yes", "yes"]]) == "holds"
    assert overall({"a": "yes"}, [["yes", "no"]]) == "holds only when"
    assert overall({"a": "undecided"}, [["undecided"]]) == "undecided"
    assert overall({"a": "yes", "b": "no"}, [["no"]]) == "holds only in part"
    assert overall({"a": "no"}, [["no", "undecided"]]) == \
        "does not hold under our reconstruction"


def test_claim4_is_ours_and_graded_with_its_map(summary: dict) -> None:
    """Defect: claim 4 was graded "holds" without a regime map and labelled as the paper's."""
    from uavswarm.studies.results.verdicts import verdicts

    s = copy.deepcopy(summary)
    raw = s["monte_carlo"]["mission"]["raw"]
    n = len(raw["collision_samples"])
    raw.update(collision_samples=[0.0] * n, final_max_radius=[1.0] * n,
               osc_detrended_rms_mean=[1e-4] * n)
    m = s["maps"]["claim4"]
    m["grade"]["clrco"] = [["yes"] * len(m["xs"]) for _ in m["ys"]]
    v = verdicts(s)["4"]
    assert v["source"] == "ours" and v["verdict"] == "holds"
    m["grade"]["clrco"][0][0] = "no"
    assert verdicts(s)["4"]["verdict"] == "holds only when"
    assert "| 4. two-stage mission: settled compact cluster, no collision | ours |" in \
        render_results(s)


def test_plots_draw_config_values() -> None:
    """Defect: the cluster plot drew d_s with a hard-coded axhline(0.3)."""
    import numpy as np

    from uavswarm.studies.results.common import SCHEDULES
    from uavswarm.studies.results.plots import plot_cluster

    t = np.linspace(0, 1, 5)
    sch = {k: {"t": t, "C_t": t, "Cbar_t": t, "speed_t": t + 1, "tmin": t, "dmin_t": t + 1}
           for k in SCHEDULES}
    fig = plot_cluster({"schedules": sch, "d_s": 0.7})
    ys = [ln.get_ydata()[0] for ln in fig.axes[3].get_lines() if ln.get_linestyle() == ":"]
    assert ys == [0.7]
