"""Limited sensing and faults (issue 16): defaults change nothing; each key does what it says."""

from __future__ import annotations

import numpy as np
import pytest

from uavswarm.config import ConfigError, load_scenario
from uavswarm.faults import FROZEN, OBSTACLE, REMOVED
from uavswarm.sensing import SensingModel, k_nearest, observe, sense, sensed_repulsion
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize

D0 = 14.3


def _run(preset: str, sets: list[str], seeds: list[int]):
    return run_scenario(load_scenario(preset=preset, overrides=sets), seeds=seeds)


def _assert_same(a, b) -> None:
    np.testing.assert_array_equal(a.x, b.x)
    assert set(a.signals) == set(b.signals)
    for k in a.signals:
        np.testing.assert_array_equal(a.signals[k], b.signals[k])
    np.testing.assert_array_equal(a.min_distance, b.min_distance)


IDEAL = [f"sensing.range={D0}", "sensing.noise_std=0.0", "sensing.delay_steps=0",
         "sensing.drop_prob=0.0", "faults.lose=[]", "faults.freeze=[]", "faults.actuator=[]"]
CASES = [("paper-mission", ["n_agents=6", "time.duration=25"]),
         ("paper-cluster", ["n_agents=6", "time.duration=5", "disturbance.drift_noise_std=0.1",
                            "disturbance.position_noise_std=0.05"]),
         ("paper-cluster", ["n_agents=6", "time.duration=5", "stage='baseline'",
                            "baseline.name='olfati_saber_2'"])]


@pytest.mark.parametrize(("preset", "sets"), CASES)
def test_default_sensing_is_bit_identical(preset, sets):
    """``sensing.range = d_0`` and no noise, delay, drop or fault: the very same arrays as a
    scenario without the tables (no view is built)."""
    _assert_same(_run(preset, sets, [0, 1]).result, _run(preset, sets + IDEAL, [0, 1]).result)


@pytest.mark.parametrize(("preset", "sets"), CASES)
def test_ideal_view_equals_exact_sensing(preset, sets):
    """The view path itself with ideal sensing (forced by a no-op actuator fault, gain 1) flies
    the same swarm as exact sensing, to summation-order rounding."""
    a = _run(preset, sets, [0, 1]).result
    b = _run(preset, [*sets, "faults.actuator=[{t=0.0, agents=[0], gain=1.0}]"], [0, 1]).result
    assert "sensing_components" in b.signals and "uav_status" in b.signals
    np.testing.assert_allclose(b.x, a.x, rtol=0, atol=1e-8)


def _swarm(rng, b=2, n=30, dim=2, side=20.0):
    return side * rng.random((b, n, dim)), rng.normal(size=(b, n, dim))


def test_range_and_k_nearest():
    rng = np.random.default_rng(1)
    p, v = _swarm(rng)
    dist = np.linalg.norm(p[:, None] - p[:, :, None], axis=-1)
    off = ~np.eye(p.shape[1], dtype=bool)
    view = sense(SensingModel(range=6.0), p, v, p, v)
    np.testing.assert_array_equal(view.seen, (dist <= 6.0) & off)
    np.testing.assert_allclose(view.rel, p[:, None] - p[:, :, None])
    np.testing.assert_allclose(view.rel_v, v[:, None] - v[:, :, None])
    one = sense(SensingModel(range=np.inf, max_neighbours=1), p, v, p, v)
    assert (one.seen.sum(axis=-1) == 1).all()
    nearest = np.argmin(np.where(off, dist, np.inf), axis=-1)
    assert one.seen[np.arange(2)[:, None], np.arange(30)[None], nearest].all()
    k3 = sense(SensingModel(range=6.0, max_neighbours=3), p, v, p, v)
    assert (k3.seen.sum(-1) == np.minimum(3, view.seen.sum(-1))).all()
    assert not (k3.seen & ~view.seen).any()
    assert k_nearest(np.array([[np.inf, 2.0, 1.0, 2.0]]), 2).tolist() == [[False, True, True,
                                                                          False]]


def test_delay_shifts_neighbour_data_by_exactly_k_samples():
    rng = np.random.default_rng(2)
    k = 3
    model = SensingModel(range=np.inf, delay_steps=k)
    ps = [_swarm(rng, n=5) for _ in range(10)]
    buf = None
    for n, (p, v) in enumerate(ps):
        view, buf = observe(model, buf, p, v, None, [])
        src_p, src_v = ps[max(n - k, 0)]
        np.testing.assert_array_equal(view.rel, src_p[:, None] - p[:, :, None])
        np.testing.assert_array_equal(view.rel_v, src_v[:, None] - v[:, :, None])


def test_drop_rate_and_noise_statistics():
    p, v = _swarm(np.random.default_rng(3), b=2, n=60)
    q, sigma = 0.3, 0.2
    model = SensingModel(range=np.inf, noise_std=sigma, drop_prob=q)
    rngs = [np.random.default_rng(s) for s in (10, 11)]
    dropped, err = [], []
    for _ in range(5):
        view, _ = observe(model, None, p, v, None, rngs)
        off = ~np.eye(60, dtype=bool)
        dropped.append(1 - view.seen[:, off].mean())
        err.append((view.rel - (p[:, None] - p[:, :, None]))[:, off])
    m = 5 * 2 * 60 * 59
    assert abs(np.mean(dropped) - q) < 4 * np.sqrt(q * (1 - q) / m)
    e = np.concatenate(err).ravel()
    assert abs(e.mean()) < 4 * sigma / np.sqrt(e.size)
    assert abs(e.std() / sigma - 1) < 4 / np.sqrt(2 * e.size)


def test_sensed_repulsion_sees_only_seen_pairs():
    from uavswarm.fields import make_schedule, repulsion

    sch = make_schedule("segmented", eta0=1.0, d_s=0.3, d0=D0, n=7, rule="A", table=None)
    p, v = _swarm(np.random.default_rng(4), n=12)
    full = sense(SensingModel(range=D0), p, v, p, v)
    np.testing.assert_allclose(sensed_repulsion(full, sch), repulsion(p, sch), atol=1e-12)
    none = sense(SensingModel(range=1e-6), p, v, p, v)
    assert not none.seen.any() and np.all(sensed_repulsion(none, sch) == 0)


def test_member_result_does_not_depend_on_its_batch():
    sets = ["n_agents=8", "time.duration=4", "sensing.noise_std=0.1", "sensing.drop_prob=0.3",
            "sensing.delay_steps=2", "faults.lose=[{t=1.0, count=2}]"]
    batch = _run("paper-cluster", sets, [5, 7]).result
    alone = _run("paper-cluster", [*sets, "field.backend='allpairs'"], [7]).result
    np.testing.assert_array_equal(alone.x[0], batch.x[1])
    np.testing.assert_array_equal(alone.signals["uav_status"][0], batch.signals["uav_status"][1])


def _status_run(sets, preset="paper-cluster", extra=("n_agents=8", "time.duration=6")):
    return _run(preset, [*extra, *sets], [0, 1]).result


def test_lose_remove_obstacle_freeze_and_actuator():
    cruise = ("n_agents=8", "time.duration=6", "disturbance.wind_accel=[0.0, 0.0]")
    t_k = 2.0
    rem = _status_run([f"faults.lose=[{{t={t_k}, agents=[0, 1]}}]"], "paper-cruise", cruise)
    k = round(t_k / 0.05)
    st = rem.signals["uav_status"]
    assert (st[:, k:, :2] == REMOVED).all() and (st[:, :k] == 0).all()
    # stopped where it was lost; never in the collision count (that pair would be at d = 0)
    np.testing.assert_array_equal(rem.x[:, k:, 0, :2], rem.x[:, k:k + 1, 0, :2].repeat(
        rem.x.shape[1] - k, 1))
    obs = _status_run([f"faults.lose=[{{t={t_k}, agents=[0]}}]", "faults.mode='obstacle'"],
                      "paper-cruise", cruise)
    assert (obs.signals["uav_status"][:, k:, 0] == OBSTACLE).all()
    assert np.ptp(obs.x[:, k:, 0, :2], axis=1).max() == 0.0
    fr = _status_run([f"faults.freeze=[{{t={t_k}, agents=[2]}}]"], "paper-cruise", cruise)
    assert (fr.signals["uav_status"][:, k:, 2] == FROZEN).all()
    vel = fr.x[:, k:, 2, 2:]  # no command, no wind: the frozen double integrator coasts
    np.testing.assert_allclose(vel, vel[:, :1].repeat(vel.shape[1], 1), atol=1e-12)
    act = _status_run(["faults.actuator=[{t=0.0, agents=[3], saturation=0.5}]"],
                      "paper-cruise", cruise)
    base = _status_run([], "paper-cruise", cruise)
    dv = np.linalg.norm(np.diff(act.x[:, :, 3, 2:], axis=1), axis=-1) / 0.05
    assert dv.max() <= 0.5 + 1e-9 < np.linalg.norm(np.diff(base.x[:, :, 3, 2:], axis=1),
                                                     axis=-1).max() / 0.05


def test_removed_uav_is_not_seen_and_obstacle_is():
    from uavswarm.faults import FaultState, initial_fault_state

    p, v = _swarm(np.random.default_rng(5), n=6)
    st = initial_fault_state(2, 6)
    status = st.status.copy()
    status[:, 0], status[:, 1] = REMOVED, OBSTACLE
    st = FaultState(status, st.gain, st.limit)
    view = sense(SensingModel(range=np.inf), p, v, p, v, st.present)
    assert not view.seen[:, :, 0].any() and view.seen[:, 2:, 1].all()


def test_loss_metrics_in_summary():
    sets = ["n_agents=10", "time.duration=40", "faults.lose=[{t=20.0, count=3}]"]
    rows = summarize(_run("paper-cluster", sets, [0, 1]))
    for r in rows:
        assert r["loss_time"] == 20.0 and 0 <= r["recluster_time"] < 20.0
        assert r["C_bar_after_loss"] > 0 and r["C_bar_before_loss"] > 0
        assert r["components_max"] >= 1 and 0 <= r["connected_fraction"] <= 1
    assert "recluster_time" not in summarize(_run("paper-cluster", sets[:2], [0]))[0]


@pytest.mark.parametrize(("sets", "needle"), [
    (["faults.lose=[{t=1.0, agents=[0], count=1}]"], "exactly one of agents"),
    (["faults.lose=[{t=1.0, agents=[40]}]"], "faults.lose.0.agents must lie in [0, 20)"),
    (["faults.freeze=[{t=1.0, count=21}]"], "exceeds n_agents"),
    (["sensing.drop_prob=1.0"], "sensing.drop_prob"),
    (["sensing.max_neighbours=0"], "sensing.max_neighbours"),
    (["faults.mode='vanish'"], "faults.mode"),
    (["sensing.noise_std=0.1", "cluster.theta_rate='analytic'"], "theta_rate"),
])
def test_bad_sensing_and_fault_keys(sets, needle):
    with pytest.raises(ConfigError) as e:
        load_scenario(preset="paper-cluster", overrides=sets)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_graph_components_match_scipy_per_graph():
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    from uavswarm.sensing import graph_components

    rng = np.random.default_rng(0)
    for n in (9, 70):  # closure and sparse paths
        a, m = rng.random((50, n, n)) < 1.2 / n, rng.random((50, n)) < 0.8
        ref = [connected_components(csr_matrix((a[k] | a[k].T)[np.ix_(m[k], m[k])]),
                                    directed=False)[0] if m[k].any() else 0 for k in range(50)]
        assert graph_components(a, m).tolist() == ref and len(set(ref)) > 2


def test_view_too_large_fails_at_once():
    cfg = load_scenario(preset="paper-cluster", overrides=[
        "n_agents=1000", "initial.side=400.0", "sensing.drop_prob=0.1"])
    with pytest.raises(ConfigError, match="fewer seeds per batch"):
        run_scenario(cfg, seeds=list(range(21)))
