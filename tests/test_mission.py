"""The paper mission end to end: convergence, dt-independence, determinism, batching."""

from typing import Any

import numpy as np
import pytest

from uavswarm import metrics
from uavswarm.config import load_scenario
from uavswarm.pairs import choose_backend
from uavswarm.placement import max_spaced_uniform
from uavswarm.sim.mission import run_scenario, spaced_uniform
from uavswarm.sim.summary import summarize

SEEDS = [0, 1, 2, 3]


@pytest.fixture(scope="module")
def mission_runs():
    cfg = load_scenario(preset="paper-mission")
    return cfg, run_scenario(cfg, seeds=SEEDS)


def test_paper_mission_converges_for_several_seeds(mission_runs):
    cfg, run = mission_runs
    p = run.result.x[..., :2]
    final_r = np.linalg.norm(p[:, -1], axis=-1)
    assert np.all(final_r <= cfg.metrics.cluster_radius)          # every UAV inside the radius
    assert np.all(run.result.events["violation_samples"] == 0)    # no collision (d < d_s)
    assert np.all(run.result.min_distance > cfg.field.d_s)
    assert np.all(np.isfinite(run.switch_time))                   # every member switched
    assert np.all(run.switch_time < 40)
    c = np.stack([[1.0 / metrics.pair_distance_sum(pk) for pk in pb] for pb in p])
    assert np.all(c[:, -1] > 3 * c[:, 0])                         # C rising: compact cluster
    k_switch = np.searchsorted(run.result.t, run.switch_time)
    for b in range(len(SEEDS)):                                   # and still rising after switch
        assert c[b, -1] > c[b, k_switch[b]]


def test_summary_has_the_issue_metrics(mission_runs):
    _, run = mission_runs
    rows = summarize(run)
    assert len(rows) == len(SEEDS)
    for key in ("final_C", "final_C_bar", "min_distance", "collision_samples",
                "time_to_cluster", "cruise_tv_rate", "cruise_band", "cruise_zero_crossing_rate",
                "cruise_hf_power", "cruise_hf_ratio"):
        assert key in rows[0], key
        assert all(np.isfinite(r[key]) for r in rows), key


def test_batch_equals_single_runs(mission_runs):
    """A member's result is bit-identical alone or in the batch on the same backend; ``auto``
    may pick another backend for the lone member, which then agrees to rounding."""
    cfg, run = mission_runs
    backend = choose_backend(cfg.n_agents, "auto", len(SEEDS))
    pinned = load_scenario(preset="paper-mission", overrides=[f"field.backend={backend}"])
    single = run_scenario(pinned, seeds=[SEEDS[2]])
    np.testing.assert_array_equal(single.result.x[0], run.result.x[2])
    alone = run_scenario(cfg, seeds=[SEEDS[2]])
    np.testing.assert_allclose(alone.result.x[0], run.result.x[2], rtol=0, atol=1e-9)


def test_same_config_and_seed_give_identical_arrays():
    cfg = load_scenario(preset="paper-mission", overrides=["time.duration=30",
                                                           "disturbance.accel_noise_std=0.05",
                                                           "disturbance.position_noise_std=0.01"])
    a = run_scenario(cfg).result
    b = run_scenario(cfg).result
    np.testing.assert_array_equal(a.x, b.x)
    for k in a.signals:
        np.testing.assert_array_equal(a.signals[k], b.signals[k])
    c = run_scenario(cfg.model_copy(update={"seed": 1})).result
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("preset", ["paper-mission", "paper-cluster"])
def test_results_unchanged_when_plant_step_halved(preset):
    """Refining the plant step alone (n_sub 4 -> 8) changes positions by < 1e-4 m."""
    runs = [run_scenario(load_scenario(preset=preset, overrides=[f"time.n_sub={n}"]),
                         seeds=[0, 1]).result.x[..., :2] for n in (4, 8)]
    assert np.abs(runs[0] - runs[1]).max() < 1e-4


def test_disturbed_mission_still_clusters():
    cfg = load_scenario(preset="paper-mission", overrides=[
        "disturbance.wind_accel=[0.05, 0.0]", "disturbance.wind_drift=[0.02, 0.0]",
        "disturbance.accel_noise_std=0.05", "disturbance.position_noise_std=0.01"])
    run = run_scenario(cfg)
    r = np.linalg.norm(run.result.x[0, -1, :, :2], axis=-1)
    assert r.max() < cfg.metrics.cluster_radius + 2
    assert run.result.events["violation_samples"][0] == 0


def _switch_state(mode: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Any]:
    cfg = load_scenario(preset="paper-mission", overrides=[
        f'mission.switch="{mode}"', "time.duration=45", "n_agents=8"])
    run = run_scenario(cfg, seeds=[0, 1])
    assert np.all(np.isfinite(run.switch_time)), mode
    k = np.searchsorted(run.result.t, run.switch_time)
    idx = np.arange(2)
    x = run.result.x[idx, k]
    dist = np.linalg.norm(x[..., :2] - np.asarray(cfg.field.p_o), axis=-1).max(-1)
    speed = np.linalg.norm(x[..., 2:4], axis=-1).max(-1)
    return run.switch_time, dist, speed, run.result.signals["s"][idx, k - 1], cfg


def test_switch_rules_mean_what_they_say():
    """radius: switch on arrival within r_switch; sliding: in the |s| band *and* at rest at the
    cruise equilibrium (not at t ≈ 1 s while tracking the governor 100 m out); either: the
    first of the two.  The rules differ."""
    t_r, d_r, v_r, _, cfg = _switch_state("radius")
    t_s, d_s, v_s, s_s, _ = _switch_state("sliding")
    t_e, _, _, _, _ = _switch_state("either")
    assert np.all(d_r <= cfg.r_switch)                        # arrived
    assert np.all(v_r > cfg.mission.s_threshold)              # ... still moving
    assert np.all(d_s <= cfg.r_switch)                        # sliding: arrived too
    assert np.all(v_s < cfg.mission.s_threshold)              # ... and stopped
    assert np.all(np.abs(s_s) < cfg.mission.s_threshold)      # ... inside the band
    assert np.all(t_s > t_r + 1.0)                            # the rules differ
    np.testing.assert_allclose(t_e, np.minimum(t_r, t_s))


def test_spaced_uniform_respects_spacing_and_errors():
    rng = np.random.default_rng(0)
    p = spaced_uniform(rng, 50, np.zeros(2), 60.0, 3.0)
    assert metrics.min_pairwise_distance(p) >= 3.0
    from uavswarm.config import ConfigError

    with pytest.raises(ConfigError, match="min_spacing"):
        spaced_uniform(rng, 100, np.zeros(2), 5.0, 3.0)
    # beyond the random-placement saturation it fails at once, naming the side that would do
    with pytest.raises(ConfigError, match=r"saturates at 669 UAVs; raise initial.side to at "
                                          r"least 1070 m"):
        spaced_uniform(rng, 100_000, np.zeros(2), 60.0, 2.0)
    # just below saturation it is allowed to try (and here succeeds)
    assert max_spaced_uniform(2, 60.0, 3.0) == 307
    p = spaced_uniform(rng, 200, np.zeros(2), 60.0, 3.0, max_rounds=2000)
    assert metrics.min_pairwise_distance(p) >= 3.0
