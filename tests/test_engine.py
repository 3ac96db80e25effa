"""Models and the sampled-data engine: RK4, zero-order hold, events, disturbances."""

import numpy as np
import pytest

from uavswarm.fields import segmented
from uavswarm.models import (
    clip_unicycle,
    double_integrator_rhs,
    rk4_step,
    saturate_norm,
    unicycle_rhs,
)
from uavswarm.pairs import PairField
from uavswarm.plants import DoubleIntegrator, Unicycle
from uavswarm.sim.engine import Disturbance, Gust, SimulationError, simulate


def test_double_integrator_rhs_and_exact_rk4():
    x = np.array([[[1.0, 2.0, 0.5, -1.0]]])
    a = np.array([[[0.2, 0.4]]])
    np.testing.assert_allclose(double_integrator_rhs(x, a, np.zeros((1, 1, 2))),
                               [[[0.5, -1.0, 0.2, 0.4]]])
    # constant input: RK4 is exact for the double integrator
    h = 0.3
    x1 = rk4_step(double_integrator_rhs, x, a, np.zeros((1, 1, 2)), h)
    np.testing.assert_allclose(x1[..., :2], x[..., :2] + h * x[..., 2:] + 0.5 * h**2 * a)


def test_unicycle_circle_rk4_converges():
    # v = 1, omega = 1: a unit circle; after t = pi the UAV is at (0, 2) from (0, 0) heading 0
    x = np.zeros((1, 1, 3))
    u = np.array([[[1.0, 1.0]]])
    for n in (50, 100):
        xs = x.copy()
        for _ in range(n):
            xs = rk4_step(unicycle_rhs, xs, u, np.zeros((1, 1, 2)), np.pi / n)
        err = np.abs(xs[0, 0, :2] - [0.0, 2.0]).max()
        assert err < 1e-6
    # fourth order: halving the step cuts the error ~16x
    errs = []
    for n in (20, 40):
        xs = x.copy()
        for _ in range(n):
            xs = rk4_step(unicycle_rhs, xs, u, np.zeros((1, 1, 2)), np.pi / n)
        errs.append(np.abs(xs[0, 0, :2] - [0.0, 2.0]).max())
    assert 10 < errs[0] / errs[1] < 20


def test_saturations():
    a = np.array([[3.0, 4.0], [0.3, 0.4], [0.0, 0.0]])
    np.testing.assert_allclose(saturate_norm(a, 1.0), [[0.6, 0.8], [0.3, 0.4], [0, 0]])
    v, w = clip_unicycle(np.array([-7.0, 2.0]), np.array([3.0, -0.1]), 5.0, 1.5, True)
    np.testing.assert_allclose(v, [0.0, 2.0])
    np.testing.assert_allclose(w, [1.5, -0.1])
    v, _ = clip_unicycle(np.array([-7.0]), np.array([0.0]), 5.0, 1.5, False)
    assert v[0] == -5.0


def _hold_step(a_of_t):
    def step(cs, t, x):
        a = np.broadcast_to(a_of_t(t), x[..., :2].shape).copy()
        return a, cs, {"a_cmd": a}
    return step


def _run(step, x0, **kw):
    field = PairField(segmented())
    args = dict(Tc=0.1, n_steps=10, rngs=[np.random.default_rng(0)],
                disturbance=Disturbance(), min_distance=field.min_distance, d_s=0.3)
    args.update(kw)
    return simulate(DoubleIntegrator(2, n_sub=2), step, {}, x0, **args)


def test_zero_order_hold_between_samples():
    # a(t) = t sampled at Tc = 0.1 and held: v(1) = sum_k 0.1 * (0.1 k) = 0.45, not 0.5
    x0 = np.zeros((1, 2, 4))
    x0[0, 1, 0] = 5.0
    res = _run(_hold_step(lambda t: np.array([t, 0.0])), x0)
    assert res.x[0, -1, 0, 2] == pytest.approx(0.45)
    assert res.t[-1] == pytest.approx(1.0) and res.t.size == 11


def test_record_every_keeps_last_sample():
    res = _run(_hold_step(lambda t: np.zeros(2)), np.zeros((1, 2, 4)),
               record_every=4)
    np.testing.assert_allclose(res.t, [0.0, 0.4, 0.8, 1.0])


def test_collision_event_recorded():
    x0 = np.zeros((1, 2, 4))
    x0[0, 1, 0] = 1.05
    x0[0, 1, 2] = -1.0  # closing at 1 m/s: d = 0.35 at 0.7 s, 0.25 at 0.8 s
    res = _run(_hold_step(lambda t: np.zeros(2)), x0)
    assert res.events["violation_samples"][0] > 0
    assert res.events["first_violation_time"][0] == pytest.approx(0.8)
    assert res.min_distance[0].min() == pytest.approx(0.05)  # at t = 1.0


def test_non_finite_state_stops_with_message():
    x0 = np.zeros((1, 2, 4))
    x0[0, 1, 0] = 5.0
    with pytest.raises(SimulationError, match=r"non-finite state at t = 0\.500 s"):
        _run(_hold_step(lambda t: np.array([np.inf if t > 0.35 else 0.0, 0.0])), x0)


def test_gust_and_wind_and_noise_are_seeded():
    x0 = np.zeros((1, 2, 4))
    x0[0, 1, 0] = 5.0
    dist = Disturbance(wind=(0.1, 0.0), input_noise_std=0.05,
                       gusts=(Gust(t=0.5, dv=(0.0, 1.0), agents=(1,)),))
    r1 = _run(_hold_step(lambda t: np.zeros(2)), x0, disturbance=dist)
    r2 = _run(_hold_step(lambda t: np.zeros(2)), x0, disturbance=dist)
    np.testing.assert_array_equal(r1.x, r2.x)
    # the gust gave UAV 1 (only) +1 m/s in y from t = 0.5
    assert r1.x[0, -1, 1, 3] == pytest.approx(1.0, abs=0.2)
    assert abs(r1.x[0, -1, 0, 3]) < 0.2
    # wind: mean x-velocity gain 0.1 m/s² * 1 s
    assert r1.x[0, -1, :, 2].mean() == pytest.approx(0.1, abs=0.06)
    r3 = _run(_hold_step(lambda t: np.zeros(2)), x0, disturbance=dist,
              rngs=[np.random.default_rng(1)])
    assert not np.array_equal(r1.x, r3.x)


def test_noise_needs_one_stream_per_member_and_none_without_noise():
    x0 = np.zeros((2, 2, 4))
    x0[:, 1, 0] = 5.0
    step = _hold_step(lambda t: np.zeros(2))
    with pytest.raises(ValueError, match="one random stream per batch member: got 1 for 2"):
        _run(step, x0, disturbance=Disturbance(input_noise_std=0.05))
    with pytest.raises(ValueError, match="got 0 for 2"):
        _run(step, x0, disturbance=Disturbance(position_noise_std=0.01), rngs=[])
    quiet = _run(step, x0, disturbance=Disturbance(wind=(0.1, 0.0)), rngs=[])
    assert Disturbance(input_noise_std=(0.0, 0.1)).is_random
    assert not Disturbance(wind=(0.1, 0.0)).is_random
    np.testing.assert_allclose(quiet.x[:, -1, :, 2], 0.1, rtol=1e-12)


def test_unicycle_plant_positions_and_velocities():
    plant = Unicycle()
    x = np.array([[[1.0, 2.0, np.pi / 2]]])
    u = np.array([[[2.0, 0.0]]])
    np.testing.assert_allclose(plant.positions(x), [[[1.0, 2.0]]])
    np.testing.assert_allclose(plant.velocities(x, u), [[[0.0, 2.0]]], atol=1e-12)


def test_compiled_unicycle_substeps_match_numpy():
    rng = np.random.default_rng(5)
    x = rng.normal(size=(3, 2000, 3))
    u = rng.normal(size=(3, 2000, 2))
    d = 0.1 * rng.normal(size=(3, 2000, 2))
    ref = x.copy()
    for _ in range(4):
        ref = rk4_step(unicycle_rhs, ref, u, d, 0.0125)
    np.testing.assert_allclose(Unicycle().substeps(x, u, d, 0.0125, 4), ref, rtol=1e-12,
                               atol=1e-12)


@pytest.mark.parametrize("backend", ["celllist", "compiled_allpairs"])
def test_fused_cluster_step_matches_numpy(backend: str):
    """``ClusterController.step`` on a compiled backend (the fused kernel) against the NumPy
    path: the same commands, bearing state and signals, from strided views of the state."""
    from uavswarm.control.cluster import ClusterController

    rng = np.random.default_rng(6)
    x = np.concatenate([rng.uniform(-30, 30, (2, 300, 2)),
                        rng.uniform(-np.pi, np.pi, (2, 300, 1))], axis=-1)
    small = ClusterController(PairField(segmented(), backend="allpairs"), np.array([1.0, -2.0]))
    large = ClusterController(PairField(segmented(), backend=backend), np.array([1.0, -2.0]))
    p, theta = x[..., :2], x[..., 2]
    s_small, s_large = small.init(p, theta), large.init(p, theta)
    for _ in range(3):
        u1, s_small, g1 = small.step(s_small, 0.0, p, theta)
        u2, s_large, g2 = large.step(s_large, 0.0, p, theta)
        np.testing.assert_allclose(u1, u2, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(s_small["theta_r"], s_large["theta_r"], atol=1e-12)
        np.testing.assert_array_equal(s_small["valid"], s_large["valid"])
        for key in ("force", "alpha_r", "v_cmd", "omega_cmd"):
            np.testing.assert_allclose(g1[key], g2[key], rtol=1e-9, atol=1e-12)
        x = x.copy()
        x[..., 2] += 0.05 * u1[..., 1]
        p, theta = x[..., :2], x[..., 2]
