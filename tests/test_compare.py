"""`uavswarm compare` (issue 5): a tiny end-to-end run on the sweep engine, failure reporting,
bad input.  About 20-30 s on 2 cores (one Dask worker)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import typer
from typer.testing import CliRunner

from uavswarm.cli.compare import compare_cmd
from uavswarm.config import ConfigError
from uavswarm.errors import MAX_LINE
from uavswarm.studies import compare as C


def _app() -> typer.Typer:
    app = typer.Typer(add_completion=False)
    app.command()(compare_cmd)
    return app


def _invoke(args: list[str]):
    return CliRunner().invoke(_app(), args)


# ------------------------------------------------------------------------------ definitions
def test_every_pair_resolves_to_its_config_and_the_sweep_round_trips() -> None:
    sel = C.select(None, None, 3)
    sweep = C.build_sweep(sel)  # parses the generated TOML with the sweep engine
    assert len(sweep.groups) == len(sel.pairs())
    assert len(sweep.cases) == 3 * len(sel.pairs())
    by_name = {g["name"]: g for g in sweep.groups.values()}
    paper = by_name["mission/paper"]
    assert paper["stage"] == "mission" and paper["cruise"]["law"] == "clrco"
    assert paper["field"]["schedule"] == "segmented" and paper["cluster"]["form"] == "P"
    assert by_name["cluster_start/paper"]["stage"] == "cluster"
    apf = by_name["mission/apf"]
    assert apf["stage"] == "baseline" and apf["field"]["schedule"] == "fixed"
    assert apf["baseline"]["params"] == {}  # the tuned defaults
    assert by_name["mission/apf_amax5"]["baseline"]["params"] == {"a_max": C.A_MAX}
    assert by_name["cruise/smc_super_twisting"]["cruise"]["law"] == "super_twisting"
    assert by_name["mission_n50/boids"]["n_agents"] == 50
    assert by_name["mission_n50/boids"]["metrics"]["cluster_radius"] == pytest.approx(
        5 * math.sqrt(50))
    dist = by_name["disturbed/olfati_saber_2"]["disturbance"]
    assert dist["gusts"][0]["dv"] == [2.0, 0.0] and dist["accel_noise_std"] > 0
    # the same gust on the unicycle plant (no velocity state) is a displacement
    uni = by_name["disturbed/paper"]["disturbance"]
    assert uni["gusts"][0]["dp"] == [1.0, 0.0] and uni["gusts"][0]["dv"] is None
    assert uni["wind_drift"] == [0.1, 0.0] and uni["drift_noise_std"] > 0
    # the cruise-law methods run on the cruise scenario only, the others everywhere else
    assert {m for s, m in sel.pairs() if s == "cruise"} == {
        "smc_clrco", "smc_exponential", "smc_sat", "smc_super_twisting"}


def test_the_tables_read_the_registries() -> None:
    # (other tests may have registered baselines or metrics in this process: keys compared)
    assert C.method_table()["paper"].kinds == C.WHOLE
    assert set(C.scenario_table()) == set(C.compare_scenarios.names())
    first = next(iter(C.metric_table().values())).row()
    assert first == ("final_C_bar", "C̄ = 1/mean d_ij (final)", "1/m", "high")
    assert list(C.metric_table())[:24] == list(C.compare_metrics)


def test_failure_reasons() -> None:
    ok = {"status": "done", "metric.collision_samples": 0.0, "metric.time_to_cluster": 3.0,
          "metric.groups": 1.0, "metric.cruise_reaching_time": 1.0}
    assert C.failure_reasons(ok, "travel") == []
    assert C.failure_reasons({**ok, "metric.collision_samples": 2.0}, "travel") == ["collision"]
    assert C.failure_reasons({**ok, "metric.time_to_cluster": np.nan}, "near") == [
        "no convergence within R"]
    assert C.failure_reasons({**ok, "metric.groups": 3.0}, "travel") == ["fragmented"]
    assert C.failure_reasons({**ok, "metric.cruise_reaching_time": np.nan}, "cruise") == [
        "|s| never reaches band"]
    assert C.failure_reasons({"status": "failed", "error": "ValueError: x"}, "travel") == [
        "error: ValueError: x"]


def test_winners_skip_failing_methods_and_mark_ties() -> None:
    rows = []
    for m, mean, status in (("paper", 0.2, "PASS"), ("boids", 0.3, "FAIL"), ("apf", 0.1, "PASS"),
                            ("olfati_saber_2", 0.2, "PASS")):
        for key in C.metric_table():
            rows.append({"scenario": "mission", "method": m, "metric": key, "n": 5, "seeds": 5,
                         "mean": mean, "ci95_lo": mean - 0.01, "ci95_hi": mean + 0.01,
                         "status": status})
    w = C.winners(pd.DataFrame(rows), "mission")
    # paper and Olfati-Saber equal; boids has a better mean but fails: said so, not a winner
    assert (w["final_C_bar"].method, w["final_C_bar"].better_failing) == ("tie", "boids")
    assert set(w["final_C_bar"].tied) == {"paper", "olfati_saber_2"}
    assert w["final_C_bar"].text().startswith("tie: ")
    assert (w["settling_time"].method, w["settling_time"].overlap) == ("apf", False)
    assert w["settling_time"].better_failing == ""
    only = C.winners(pd.DataFrame([r for r in rows if r["method"] in ("paper", "boids")]),
                     "mission")["final_C_bar"]
    assert only.method == "paper" and only.only and "only passing" in only.text()


# ------------------------------------------------------------------------------ bad input
@pytest.mark.parametrize("args, text", [
    (["--methods", "nope"], "--methods 'nope': unknown method"),
    (["--scenario", "moon"], "--scenario 'moon': unknown scenario"),
    (["--seeds", "0"], "--seeds 0: must be >= 1"),
    (["--methods", "smc_sat", "--scenario", "mission"], "no method of smc_sat runs on"),
    (["--workers", "0"], "--workers 0: must be >= 1"),
])
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, args, text) -> None:
    out = tmp_path / "cmp"
    res = _invoke([*args, "--out", str(out)])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and text in lines[0], res.output
    assert not out.exists()


def test_out_is_required_unless_listing() -> None:
    res = _invoke(["--methods", "apf"])
    assert res.exit_code == 2 and res.output.strip() == (
        "error: --out: missing; give the output directory"), res.output
    listing = _invoke(["--list"])
    assert listing.exit_code == 0 and "  olfati_saber_2  [travel, near]" in listing.output
    assert "  cruise  [cruise]" in listing.output and "  final_C_bar  [higher" in listing.output


def test_out_is_a_file(tmp_path) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    res = _invoke(["--methods", "apf", "--scenario", "cluster_start", "--seeds", "1",
                   "--out", str(f)])
    assert res.exit_code == 2 and "is a file" in res.output
    assert f.read_text() == "x"


def test_unknown_name_lists_what_fits_closest_first() -> None:
    assert C.unknown_name("--methods", "x", ["a", "b"], "method") == (
        "--methods 'x': unknown method; allowed: a, b")
    many = [f"metric_number_{i:02d}" for i in range(40)] + ["final_spread"]
    msg = C.unknown_name("--metrics", "final_sprad", many, "metric")
    assert len(msg) <= MAX_LINE and msg.startswith(
        "--metrics 'final_sprad': unknown metric; allowed: final_spread, ")
    assert msg.endswith(", … (41 in all: uavswarm compare --list)")


def test_select_raises_config_error() -> None:
    with pytest.raises(ConfigError):
        C.select(["paper"], ["nope"], 1)


# ------------------------------------------------------------------------------ end to end
def test_tiny_compare_end_to_end_reports_failure_and_never_drops(tmp_path) -> None:
    out = tmp_path / "cmp"
    res = _invoke(["--methods", "paper,olfati_saber_1,olfati_saber_2", "--scenario",
                   "mission_n10", "--seeds", "2", "--workers", "1", "--no-progress",
                   "--out", str(out)])
    assert res.exit_code == 0, res.output
    for name in ("comparison.csv", "comparison.md", "per_seed.csv", "compare_sweep.toml",
                 "compare.json", "overlay_mission_n10.png"):
        assert (out / name).is_file(), name
    tab = pd.read_csv(out / "comparison.csv")
    # every method, every metric, present (none dropped)
    assert set(tab["method"]) == {"paper", "olfati_saber_1", "olfati_saber_2"}
    for m in ("paper", "olfati_saber_1", "olfati_saber_2"):
        assert set(tab[tab["method"] == m]["metric"]) == set(C.metric_table())
    st = tab.groupby("method")["status"].first()
    # Algorithm 1 has no γ-agent: it never reaches p_O and breaks up (Olfati-Saber's
    # "regular fragmentation"); it is reported as FAIL with its reasons, not dropped
    assert st["olfati_saber_1"] == "FAIL"
    reason = tab[tab["method"] == "olfati_saber_1"]["fail_reason"].iloc[0]
    assert "no convergence within R 2/2" in reason and "fragmented" in reason
    assert st["paper"] == "PASS" and st["olfati_saber_2"] == "PASS"
    cb = tab[(tab["method"] == "paper") & (tab["metric"] == "final_C_bar")].iloc[0]
    assert cb["n"] == 2 and cb["ci95_lo"] <= cb["mean"] <= cb["ci95_hi"]
    md = (out / "comparison.md").read_text()
    assert "**FAIL** (no convergence within R 2/2" in md and "## Winner per metric" in md
    assert "Olfati-Saber Alg. 1" in md and "paper (CL-RCO + segmented)" in md
    per_seed = pd.read_csv(out / "per_seed.csv")
    assert len(per_seed) == 6
    # a rerun skips the finished cases and rewrites the same table
    res2 = _invoke(["--methods", "paper,olfati_saber_1,olfati_saber_2", "--scenario",
                    "mission_n10", "--seeds", "2", "--workers", "1", "--no-progress",
                    "--out", str(out)])
    assert res2.exit_code == 0 and "0 ran" in res2.output, res2.output
    pd.testing.assert_frame_equal(pd.read_csv(out / "comparison.csv"), tab)
