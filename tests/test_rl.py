"""The RL environment (uavswarm.rl): PettingZoo and Gymnasium API checks, observations, rewards,
ends, and the paper policy reproducing ``uavswarm run``."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from uavswarm.config import ConfigError, load_scenario
from uavswarm.rewards import Transition, reward_terms, total_reward
from uavswarm.rl.observations import Layout, nearest_within, observe
from uavswarm.rl.policy import paper_policy, rollout, rollout_run
from uavswarm.rl.vector import SwarmVectorEnv
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

SMALL = ["n_agents=4", "time.duration=5"]


def small(preset: str, *extra: str):
    return load_scenario(preset=preset, overrides=[*SMALL, *extra])


# ------------------------------------------------------------------------------ API tests
@pytest.mark.parametrize("preset", ["paper-cruise", "paper-cluster", "paper-mission"])
def test_pettingzoo_parallel_api_and_seed_tests(preset):
    from pettingzoo.test import parallel_api_test, parallel_seed_test

    from uavswarm.rl.env import SwarmParallelEnv

    env = SwarmParallelEnv(preset=preset, overrides=SMALL)
    parallel_api_test(env, num_cycles=1000)
    parallel_seed_test(lambda: SwarmParallelEnv(preset=preset, overrides=SMALL))
    assert env.possible_agents == [f"uav_{i}" for i in range(4)]


@pytest.mark.parametrize("preset", ["paper-cruise", "paper-mission"])
def test_gymnasium_check_env_on_the_centralised_wrapper(preset):
    from gymnasium.utils.env_checker import check_env

    from uavswarm.rl.wrappers import CentralisedSwarmEnv

    env = CentralisedSwarmEnv(preset=preset, overrides=SMALL)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    # the only warnings are the documented choices: physical units, unbounded positions
    for w in caught:
        msg = str(w.message)
        assert "symmetric and normalized" in msg or "infinity" in msg, msg
    n_u = env.vector.action_size
    assert env.action_space.shape == (4 * n_u,)


# ------------------------------------------------------------------------------ the paper policy
def _assert_same_metrics(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        x, y = a[key], b[key]
        if np.isnan(x):
            assert np.isnan(y), key
        else:
            assert y == pytest.approx(x, rel=1e-9, abs=1e-12), key


INSIDE = ["initial.center=[0.0, 0.0]", "initial.side=10.0"]  # within r_switch from the start


@pytest.mark.parametrize("preset, n, duration, extra", [
    ("paper-cruise", 10, 10.0, []), ("paper-cluster", 6, 10.0, []),
    ("paper-mission", 6, 25.0, []), ("paper-mission", 5, 3.0, INSIDE)])
def test_paper_policy_rollout_matches_uavswarm_run(preset, n, duration, extra):
    cfg = load_scenario(preset=preset, overrides=[
        f"n_agents={n}", f"time.duration={duration}", f"rl.k_neighbours={n - 1}", "seed=3",
        *extra])
    expected = summarize(run_scenario(cfg))[0]
    run = rollout_run(cfg)
    got = summarize(run)[0]
    _assert_same_metrics(expected, got)
    if preset == "paper-mission":  # the hand-off happened inside the episode, not at t = 0
        assert 0 < run.switch_time[0] < duration
        assert run.switch_time[0] == expected["switch_time"]
    assert np.isfinite(got["final_C_bar"]) and got["collision_samples"] == 0


def test_batched_rollout_matches_a_batched_run_with_noise():
    cfg = load_scenario(preset="paper-mission", overrides=[
        "n_agents=5", "time.duration=8", "rl.k_neighbours=4", "initial.side=20",
        "initial.center=[20.0, 0.0]", "disturbance.accel_noise_std=0.2",
        "disturbance.drift_noise_std=0.1", "disturbance.gusts=[{t = 1.0, dv = [1.0, 0.0]}]"])
    expected = summarize(run_scenario(cfg, seeds=[7, 8]))
    run = rollout_run(cfg, seed=7, num_envs=2)
    assert run.seeds == [7, 8]
    for a, b in zip(expected, summarize(run), strict=True):
        _assert_same_metrics(a, b)


def test_paper_policy_with_fewer_neighbours_senses_a_truncated_field():
    """K = 1 < N - 1: the decentralised controller sees one neighbour, so the run differs."""
    base = ["n_agents=6", "time.duration=10", "initial.side=15", "initial.center=[0.0, 0.0]"]
    full = load_scenario(preset="paper-cluster", overrides=[*base, "rl.k_neighbours=5"])
    one = load_scenario(preset="paper-cluster", overrides=[*base, "rl.k_neighbours=1"])
    c_full = summarize(rollout_run(full))[0]["final_C_bar"]
    c_one = summarize(rollout_run(one))[0]["final_C_bar"]
    assert c_full == pytest.approx(summarize(run_scenario(full))[0]["final_C_bar"], rel=1e-12)
    assert abs(c_one - c_full) > 1e-6


# ------------------------------------------------------------------------------ seeds, batches
def test_seeded_reset_is_bit_for_bit_and_batches_use_consecutive_seeds():
    cfg = small("paper-mission", "disturbance.accel_noise_std=0.3",
                "disturbance.position_noise_std=0.05")
    rng = np.random.default_rng(1)
    env = SwarmVectorEnv(cfg, 3)
    acts = rng.uniform(env.action_low, env.action_high, (10, 3, 4, env.action_size))

    def episode(e, seed):
        out = [e.reset(seed)[0]]
        out += [e.step(a)[0] for a in acts[:, : e.num_envs]]
        return np.stack(out)

    first = episode(env, 11)
    assert np.array_equal(first, episode(env, 11))
    assert not np.array_equal(first, episode(env, 12))
    single = SwarmVectorEnv(cfg, 1)
    single_obs = [single.reset(12)[0]] + [single.step(a[1:2])[0] for a in acts]
    assert np.array_equal(first[:, 1:2], np.stack(single_obs))  # member 1 runs seed 12
    env.reset()  # no seed: goes on with unused seeds
    assert list(env.seeds) == [15, 16, 17]  # after seeds 12, 13, 14


def test_autoreset_starts_members_on_fresh_seeds():
    cfg = small("paper-cruise", "time.duration=0.15")  # three control periods
    env = SwarmVectorEnv(cfg, 2, autoreset=True)
    env.reset(seed=0)
    zero = np.zeros((2, 4, env.action_size))
    for _ in range(2):
        _, _, term, trunc, info = env.step(zero)
        assert not (term.any() or trunc.any())
    obs, _, _, trunc, info = env.step(zero)
    assert trunc.all() and list(info["final_seeds"]) == [0, 1] and list(env.seeds) == [2, 3]
    fresh = SwarmVectorEnv(cfg, 2).reset(seed=2)[0]
    assert np.array_equal(obs, fresh)


# ------------------------------------------------------------------------------ observations
def test_observation_holds_k_nearest_within_range_padded_and_masked():
    rng = np.random.default_rng(0)
    p = rng.uniform(-10, 10, (2, 7, 2))
    v = rng.normal(size=(2, 7, 2))
    layout = Layout(dim=2, k=9, heading=False, stage=False)
    obs = observe(layout, p, v, np.array([1.0, -2.0]), r=8.0)
    parts = layout.split(obs)
    assert obs.shape == (2, 7, layout.size)
    assert np.allclose(parts["p_rel"], p - [1.0, -2.0]) and np.array_equal(parts["v"], v)
    for b in range(2):
        for i in range(7):
            d = np.linalg.norm(p[b] - p[b, i], axis=-1)
            d[i] = np.inf
            want = [j for j in np.argsort(d, kind="stable") if d[j] <= 8.0]
            m = int(parts["mask"][b, i].sum())
            assert m == len(want)
            assert np.allclose(parts["dp"][b, i, :m], p[b, want] - p[b, i])
            assert np.allclose(parts["dv"][b, i, :m], v[b, want] - v[b, i])
            assert not parts["dp"][b, i, m:].any() and not parts["mask"][b, i, m:].any()
    lo, hi = layout.bounds()
    assert np.all((obs >= lo) & (obs <= hi))


@pytest.mark.parametrize("dim, n, k", [(2, 7, 3), (2, 7, 9), (3, 12, 5), (2, 1, 2)])
def test_compiled_sensing_equals_the_numpy_reference_bit_for_bit(dim, n, k):
    from uavswarm import metrics as M
    from uavswarm.fields import pair_geometry
    from uavswarm.rl.kernels import sense, sense_serial
    from uavswarm.rl.observations import neighbour_rows

    rng = np.random.default_rng(dim * n + k)
    p = rng.uniform(-10, 10, (3, n, dim))
    p[1, 1 % n] = p[1, 0] + 1.0  # an exact tie at the same distance from agent 0
    p[1, 2 % n] = p[1, 0] - 1.0
    v = rng.normal(size=(3, n, dim))
    rows, near, per = np.empty((3, n, k, 2 * dim + 1)), np.empty((3, n)), np.empty((3, n))
    sense(p, v, 9.0, k, rows, near, per)
    assert np.array_equal(rows, neighbour_rows(p, v, k, 9.0))
    serial = np.empty_like(rows), np.empty_like(near), np.empty_like(per)
    sense_serial(p, v, 9.0, k, *serial)
    assert all(np.array_equal(a, b) for a, b in zip(serial, (rows, near, per), strict=True))
    assert np.array_equal(near, pair_geometry(p)[1].min(axis=-1))  # the allpairs backend's
    assert np.allclose(near, M.nearest_neighbour_distance(p), rtol=1e-15)
    if n > 1:
        assert np.allclose(0.5 * per.sum(-1), M.pair_distance_sum(p), rtol=1e-13)


def test_large_swarms_take_the_kd_tree_path_with_the_same_neighbours():
    p = np.random.default_rng(2).uniform(0, 200, (1, 300, 2))
    idx, dist = nearest_within(p, 6, 12.0)
    d = np.linalg.norm(p[0, :, None] - p[0, None], axis=-1)
    np.fill_diagonal(d, np.inf)
    want = np.sort(d, axis=-1)[:, :6]
    assert np.allclose(dist[0], np.where(want <= 12.0, want, np.inf))
    assert np.all((idx[0] >= 0) == (want <= 12.0))


# ------------------------------------------------------------------------------ rewards, ends
def test_reward_terms_and_their_weighted_sum():
    p = np.array([[[3.0, 4.0], [0.0, 10.0], [0.0, 10.2]]])
    p_next = p * 0.5
    u = np.array([[[0.5, 0.0], [0.0, 1.0], [0.0, 0.0]]])
    near = np.array([[5.0, 0.2, 0.2]])
    tr = Transition(p, p_next, np.zeros(2), u, np.zeros_like(u), near, d_s=0.3)
    assert np.allclose(reward_terms["progress"](tr), [[2.5, 5.0, 5.1]])
    assert np.array_equal(reward_terms["collision"](tr), [[0.0, -1.0, -1.0]])
    assert np.allclose(reward_terms["effort"](tr), [[-0.25, -1.0, 0.0]])
    c = reward_terms["compactness"](tr)
    assert np.allclose(c, c[0, 0]) and c[0, 0] > 0
    total, parts = total_reward(tr, {"progress": 2.0, "collision": 10.0})
    assert np.allclose(total, 2 * parts["progress"] + 10 * parts["collision"])


def test_collision_terminates_unless_told_otherwise():
    over = ["field.d_s=10.0", "initial.min_spacing=0.5", "initial.side=6"]
    env = SwarmVectorEnv(small("paper-cruise", *over), 1)
    env.reset(seed=0)
    _, rew, term, trunc, info = env.step(np.zeros((1, 4, 2)))
    assert term[0] and info["collided"][0] and not trunc[0]
    assert info["reward_terms"]["collision"].min() == -1.0
    assert rew.min() < -9.0  # weight 10 on the collision term
    env = SwarmVectorEnv(small("paper-cruise", *over, "rl.terminate_on_collision=false"), 1)
    env.reset(seed=0)
    assert not env.step(np.zeros((1, 4, 2)))[2][0]


def test_non_finite_state_terminates_with_finite_observations():
    env = SwarmVectorEnv(small("paper-cruise"), 1)
    env.reset(seed=0)
    env.x[0, 1, 2] = np.nan  # a diverged velocity (the scenario schema refuses a nan wind)
    obs, rew, term, _, info = env.step(np.zeros((1, 4, 2)))
    assert term[0] and info["nonfinite"][0]
    assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))


def test_actions_are_clipped_to_the_scenario_limits():
    env = SwarmVectorEnv(small("paper-cluster", "cluster.v_nonneg=true"), 1)
    assert np.allclose(env.action_low, [0.0, -np.pi / 2]) and np.allclose(env.action_high,
                                                                          [5.0, np.pi / 2])
    env.reset(seed=0)
    x0 = env.x.copy()
    env.step(np.tile([-3.0, 9.0], (1, 4, 1)))  # v clipped to 0, ω to ω_max: turns in place
    assert np.allclose(env.x[..., :2], x0[..., :2])
    assert np.allclose(env.x[..., 2] - x0[..., 2], np.pi / 2 * env.cfg.time.Tc)



# ------------------------------------------------------------------------------ input errors
@pytest.mark.parametrize("overrides, words", [
    (["stage=\"apf\""], ["stage = 'apf'", "mission"]),
    (["mission.switch=\"sliding\""], ["mission.switch", "radius"]),
])
def test_scenarios_without_an_environment_are_one_line_errors(overrides, words):
    cfg = load_scenario(preset="paper-mission", overrides=overrides)
    with pytest.raises(ConfigError) as e:
        SwarmVectorEnv(cfg)
    assert all(w in str(e.value) for w in words) and "\n" not in str(e.value)


@pytest.mark.parametrize("override, words", [
    ("rl.reward={speed = 1.0}", ["rl.reward", "unknown reward term 'speed'", "progress"]),
    ("rl.k_neighbours=-1", ["rl.k_neighbours", "-1"]),
    ("rl.sensing_range=0", ["rl.sensing_range"]),
])
def test_bad_rl_keys_name_the_field(override, words):
    with pytest.raises(ConfigError) as e:
        load_scenario(preset="paper-mission", overrides=[override])
    assert all(w in str(e.value) for w in words), str(e.value)


def test_render_draws_the_paths_and_rollout_returns_rewards():
    from uavswarm.rl.env import SwarmParallelEnv

    env = SwarmParallelEnv(small("paper-mission", "time.duration=1"), render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    pol = paper_policy(env)
    while env.agents:
        act = pol(np.stack([obs[a] for a in env.possible_agents])[None])[0]
        obs, *_ = env.step({a: act[i] for i, a in enumerate(env.possible_agents)})
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8 and img.std() > 0
    venv = SwarmVectorEnv(small("paper-cruise", "time.duration=1"), 2)
    rew, sig, act = rollout(venv, paper_policy(venv), seed=0)
    assert rew.shape == (2, 20, 4) and len(sig) == len(act) == 21 and "s" in sig[0]
