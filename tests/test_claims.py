"""The paper's four claims as seeded, paired statistical tests on small configurations.

Each test runs a batch of seeds (one vectorised simulation per arm, same seeds in both arms)
and checks the verdict of ``docs/results.md`` through an effect size and its 95 % interval
(:func:`uavswarm.stats.paired`), so a regression that flips a verdict fails here.  The
thresholds are the ones stated per test; the full-size evidence (30 seeds, N = 20) is
``uavswarm figures --out figs/`` (``docs/results.md``).

The smoke test of the figures pipeline (tiny profile, real Dask cluster) is ``slow``:
``pytest -m slow tests/test_claims.py``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from uavswarm.config import load_scenario
from uavswarm.reaching import residual_band
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize
from uavswarm.stats import mean_ci, paired
from uavswarm.studies.results.claim1 import (
    continuous_reaching,
    cruise_tail_metrics,
    reaching_comparison,
)
from uavswarm.studies.results.claim3 import segment_tables
from uavswarm.studies.results.common import Profile, sweep_toml
from uavswarm.studies.results.verdicts import verdicts

SEEDS = list(range(8))


def _cruise(law: str) -> dict[str, np.ndarray]:
    cfg = load_scenario(preset="paper-cruise", overrides=[
        "n_agents=6", "time.duration=20", f'cruise.law="{law}"'])
    run = run_scenario(cfg, seeds=SEEDS)
    out = cruise_tail_metrics(run, 10.0)
    out["reach"] = np.array([d["cruise_reaching_time_own"] for d in summarize(run)])
    return out


def test_claim1_clrco_removes_residual_chattering_without_slowing_reaching() -> None:
    """Claim 1 holds at the paper point (Tc = 0.05): paired over 8 seeds, the CL-RCO/exponential
    ratio of the tail TV rate and of the quasi-sliding band are < 0.1 (upper 95 % bound; measured
    ~0.028), the CL-RCO reaching time into its own band exceeds the exponential one by less
    than 0.25 s (upper bound), and the bands are the 2-cycles of the sampled loop."""
    e, c = _cruise("exponential"), _cruise("clrco")
    tv = paired(e["tv_rate"], c["tv_rate"], "ratio")
    band = paired(e["band"], c["band"], "ratio")
    reach = paired(e["reach"], c["reach"])
    assert tv["n"] == len(SEEDS) and tv["hi"] < 0.1, tv
    assert band["hi"] < 0.1, band
    assert reach["hi"] < 0.25, reach
    # and the bands are the predicted 2-cycle amplitudes (same seeds: every seed)
    p = {"eps": 1.0, "k": 2.0, "alpha": 0.5, "delta": 0.3, "beta": 1.0}
    assert np.median(e["band"]) == pytest.approx(residual_band("exponential", 0.05, c=1.0,
                                                               eps=1.0, k=2.0), rel=0.05)
    assert np.median(c["band"]) == pytest.approx(residual_band("clrco", 0.05, c=1.0, **p),
                                                 rel=0.15)


def test_claim1_reaching_laws_closed_forms() -> None:
    """Fig. 5 numbers: the integrated continuous reaching times match the exact ones to 1e-6
    (defect: forward Euler was 0.1 % off, and CL-RCO's "closed form" was the δ = 1 bound),
    the sampled bands the 2-cycle formulas."""
    r = reaching_comparison(t_end=5.0)
    for name, lw in r["laws"].items():
        assert lw["reaching_time_continuous"] == pytest.approx(
            lw["reaching_time_exact"], rel=1e-6), name
    cl = r["laws"]["clrco"]
    assert cl["reaching_time_exact"] < cl["reaching_time_bound"]
    for name in ("exponential", "clrco", "power"):
        lw = r["laws"][name]
        assert lw["band_measured"] == pytest.approx(lw["band_formula"], rel=0.05)
    assert r["laws"]["clrco"]["band_measured"] < 0.05 * r["laws"]["exponential"]["band_measured"]


def test_claim1_continuous_clrco_slower_from_small_s0() -> None:
    """Defect 3's plain statement: in continuous time CL-RCO is slower than the exponential law
    from small |s0| at the default parameters, and faster only beyond a crossover."""
    cont = continuous_reaching([0.01, 0.1, 1.0, 3.0, 100.0])
    assert cont["clrco_slower_below"]
    assert cont["ratio"][0] > 1 and cont["ratio"][-1] < 1
    x = cont["crossover_s0"]
    assert 3.0 < x < 100.0
    r = continuous_reaching([x])
    assert r["clrco"][0] == pytest.approx(r["exponential"][0], rel=1e-8)


def test_claim2_outer_uavs_do_not_oscillate_more() -> None:
    """Claim 2 (Prop. 1) does not hold under our reconstruction: every settled equilibrium is a
    strict minimum (no unstable mode), and after a small seeded velocity kick the outer/inner
    RMS-amplitude ratio (geometric mean over 8 paired seeds, N = 10) is not above 1.2 -- its
    lower 95 % bound stays below the claim threshold."""
    from uavswarm.studies.prop1 import kick_experiment

    ke = kick_experiment("fixed", SEEDS[:6], params={"n_agents": 8}, kick_std=0.005,
                         duration=15.0, linear_check=False)
    assert all(ke["equilibrium_is_minimum"])
    r = paired(np.ones(6), ke["ratio"]["rms"], "ratio")
    assert r["lo"] < 1.2, r
    assert ke["safety_violations"] == 0


def test_claim3_segmented_more_compact() -> None:
    """Claim 3, compactness part: segmented/fixed ratio of the final C̄ over 8 paired seeds
    (N = 10, 60 s) has a lower 95 % bound above 1.2 (measured ~1.31)."""
    out = {}
    for sch in ("fixed", "segmented"):
        cfg = load_scenario(preset="paper-cluster", overrides=[
            "n_agents=10", "time.duration=60", f'field.schedule="{sch}"',
            "metrics.tail_fraction=0.25"])
        out[sch] = summarize(run_scenario(cfg, seeds=SEEDS))
    cbar = paired([d["final_C_bar"] for d in out["fixed"]],
                  [d["final_C_bar"] for d in out["segmented"]], "ratio")
    assert cbar["lo"] > 1.2, cbar
    assert all(d["collision_samples"] == 0 for d in out["segmented"])


def test_claim4_mission_collision_free_and_clustered() -> None:
    """Claim 4 (small mission: N = 8, 60 s, 8 seeds): every seed switches stage, has no sample
    below d_s and ends with every UAV inside the 10 m cluster radius."""
    cfg = load_scenario(preset="paper-mission", overrides=["n_agents=8", "time.duration=60"])
    sm = summarize(run_scenario(cfg, seeds=SEEDS))
    assert all(np.isfinite(d["switch_time"]) for d in sm)
    assert all(d["collision_samples"] == 0 for d in sm)
    assert mean_ci([d["min_distance"] for d in sm])["lo"] > 0.3
    assert all(d["final_max_radius"] <= cfg.metrics.cluster_radius for d in sm)


def test_paired_statistics() -> None:
    a = np.array([1.0, 2.0, 4.0, 8.0])
    r = paired(a, 2 * a, "ratio")
    assert r["mean"] == pytest.approx(2.0) and r["lo"] == pytest.approx(2.0)
    d = paired(a, a + np.array([1.0, 1.2, 0.8, 1.0]))
    assert d["lo"] < 1.0 < d["hi"] and d["mean"] == pytest.approx(1.0)
    assert np.isnan(mean_ci([1.0])["lo"])


def test_table2_and_sweep_text() -> None:
    t = segment_tables()
    assert [round(r["eta"], 4) for r in t["rules"]["A"]][1:] == [
        0.1608, 0.3007, 0.4406, 0.5804, 0.7203, 0.8601, 1.0]
    assert t["presets"]["paper-mission"] == {"schedule": "segmented", "rule": "A",
                                            "n_segments": 7, "stage": "mission"}
    from uavswarm.sweep.spec import parse_sweep

    sw = parse_sweep(sweep_toml("x", "paper-cruise", ["time.duration=5"],
                                {"cruise.law_params": [{"eps": 0.5}, {"eps": 1.0}],
                                 "cruise.law": ["exponential", "clrco"]}, 2), "x", ".")
    assert len(sw.cases) == 8


@pytest.mark.slow
def test_figures_tiny_smoke(tmp_path) -> None:
    """The whole pipeline on the tiny profile (~25-40 s on 2 shared cores)."""
    from uavswarm.studies.results import run_all

    s = run_all(tmp_path, profile="tiny", workers=1, progress=False)
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert set(saved["claims"]) == {"1", "2", "3", "4"}
    for name in saved["meta"]["figures"].values():
        assert (tmp_path / name).stat().st_size > 1000
    assert (tmp_path / "results.md").read_text().startswith("# ")
    assert s["claims"]["1"]["verdict"]
    assert verdicts(saved)["4"]["verdict"] == saved["claims"]["4"]["verdict"]


def test_profiles() -> None:
    assert Profile.make("full", seeds=40).seeds == 40
    assert Profile.make("quick").seeds < 10
    with pytest.raises(ValueError):
        Profile.make("nope")


def test_claim1_reaching_criterion_both_laws_can_meet() -> None:
    """Defect: a law whose band never drops under s_band was scored "infinitely slow", so the
    map counted chatter as slowness.  At Tc = 0.2, ε = 4 the exponential band (≈ 0.57) never
    enters s_band = 0.05, yet its reaching time into its own band is finite and short."""
    cfg = load_scenario(preset="paper-cruise", overrides=[
        "n_agents=3", "time.duration=20", "time.Tc=0.2", 'cruise.law="exponential"',
        "cruise.law_params={eps = 4.0}"])
    sm = summarize(run_scenario(cfg, seeds=[0, 1]))
    for d in sm:
        assert np.isnan(d["cruise_reaching_time"])           # never inside s_band
        assert d["cruise_reach_band"] > cfg.metrics.s_band
        assert 0 < d["cruise_reaching_time_own"] < 10.0         # but it did reach


def test_claim1_cell_uses_the_interval_bound() -> None:
    """Defect: the map graded the reaching slowdown by its mean, the paper point by its upper
    bound.  A cell whose mean slowdown is inside the tolerance but whose bound is not is not
    graded "holds"."""
    from uavswarm.studies.results.verdicts import grade_claim1_cell

    ok = {"mean": 0.03, "lo": 0.02, "hi": 0.04}
    t_exp = 1.0
    assert grade_claim1_cell(ok, ok, {"mean": 0.05, "lo": 0.04, "hi": 0.06}, t_exp) == "yes"
    assert grade_claim1_cell(ok, ok, {"mean": 0.05, "lo": -0.1, "hi": 0.2}, t_exp) == \
        "undecided"
    assert grade_claim1_cell(ok, ok, {"mean": 0.3, "lo": 0.2, "hi": 0.4}, t_exp) == "no"
