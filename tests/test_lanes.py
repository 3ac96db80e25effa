"""The lane kernels for batches of small swarms (issue 17, :mod:`uavswarm.kernels.lanes`) and the
branch-free trigonometry they use (:mod:`uavswarm.kernels.trig`): each against its reference --
the C library, Python's ``%`` wrap, the NumPy controller and RK4 -- to rounding; a member's
result independent of the batch it runs in and of the thread count; the paths the engine takes."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from numba import njit

from uavswarm import kernels
from uavswarm.config import load_scenario
from uavswarm.control.cluster import ClusterController
from uavswarm.fields import make_schedule
from uavswarm.kernels.trig import TRIG_LIMIT, atan2, sin_cos, sin_cos_small, wrap_angle
from uavswarm.models import rk4_step, unicycle_rhs
from uavswarm.pairs import PairField
from uavswarm.sim.mission import run_scenario


@njit
def _sin_cos_all(x, s, c, small):
    for i in range(x.size):
        s[i], c[i] = sin_cos_small(x[i]) if small else sin_cos(x[i])


@njit
def _atan2_all(y, x, out):
    for i in range(x.size):
        out[i] = atan2(y[i], x[i])


@njit
def _wrap_all(a, out):
    for i in range(a.size):
        out[i] = wrap_angle(a[i])


def _ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    return np.abs(got - want) / np.spacing(np.maximum(np.abs(want), np.finfo(float).tiny))


@pytest.mark.parametrize("limit", [1.0, 10.0, 1e5])
def test_sin_cos_within_one_ulp_of_libm(limit: float) -> None:
    x = np.random.default_rng(0).uniform(-limit, limit, 200_000)
    k = np.arange(-100, 101)
    x[:k.size] = np.clip(k * (np.pi / 2), -limit, limit)  # next to the zeros: relative accuracy
    s, c = np.empty_like(x), np.empty_like(x)
    _sin_cos_all(x, s, c, False)
    assert _ulps(s, np.array([math.sin(v) for v in x])).max() <= 1.0
    assert _ulps(c, np.array([math.cos(v) for v in x])).max() <= 1.0


def test_sin_cos_small_within_one_ulp_of_libm() -> None:
    x = np.random.default_rng(1).uniform(-np.pi / 4, np.pi / 4, 200_000)
    s, c = np.empty_like(x), np.empty_like(x)
    _sin_cos_all(x, s, c, True)
    assert _ulps(s, np.sin(x)).max() <= 1.0
    assert _ulps(c, np.cos(x)).max() <= 1.0


@pytest.mark.parametrize("scale", [1e-200, 1e-3, 1.0, 1e3, 1e200])
def test_atan2_within_two_ulp_of_libm(scale: float) -> None:
    rng = np.random.default_rng(2)
    y, x = rng.normal(size=(2, 200_000)) * scale
    got = np.empty_like(x)
    _atan2_all(y, x, got)
    want = np.array([math.atan2(a, b) for a, b in zip(y, x, strict=True)])
    assert _ulps(got, want).max() <= 2.0


def test_atan2_axes_and_origin() -> None:
    y = np.array([0.0, 1.0, -1.0, 0.0, 5.0, -5.0, 3.0, np.nan, 1.0, np.nan])
    x = np.array([0.0, 0.0, 0.0, -1.0, -5.0, 5.0, 3.0, 1.0, np.nan, np.nan])
    got = np.empty_like(x)
    _atan2_all(y, x, got)
    np.testing.assert_allclose(got, np.arctan2(y, x), rtol=2.3e-16, atol=0)  # NaN where NaN


def test_wrap_angle_is_pythons_wrap() -> None:
    """Bit-identical to ``π - (π - a) % 2π`` for ``|q| ≤ 1``, including the arguments next to
    the wrap points where the rounded quotient is off by one; to rounding beyond."""
    rng = np.random.default_rng(3)
    edges = np.array([np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 5 * np.pi, 0.0, 2 * np.pi])
    steps = np.arange(-40, 41)
    near = (edges[:, None] + steps[None, :] * np.spacing(np.maximum(np.abs(edges), 1.0))[:, None])
    a = np.concatenate([near.ravel(), rng.uniform(-3 * np.pi, 5 * np.pi, 100_000)])
    got = np.empty_like(a)
    _wrap_all(a, got)
    np.testing.assert_array_equal(got, np.pi - (np.pi - a) % (2 * np.pi))
    far = rng.uniform(-1e4, 1e4, 10_000)
    got = np.empty_like(far)
    _wrap_all(far, got)
    np.testing.assert_allclose(got, np.pi - (np.pi - far) % (2 * np.pi), rtol=0, atol=2e-12)
    assert np.all((got > -np.pi) & (got <= np.pi))


def _controller(backend: str, precision: str = "float64", **kw) -> ClusterController:
    field = PairField(make_schedule(kw.pop("schedule", "segmented")), backend=backend,
                      precision=precision)
    return ClusterController(field=field, p_o=np.array([3.0, -2.0]), **kw)


def _swarm(b: int, n: int, seed: int = 5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.uniform(-12, 12, (b, n, 2)), rng.uniform(-np.pi, np.pi, (b, n, 1))],
                       axis=-1)
    x[0, 0, :2] = [3.0, -2.0]  # at p_O and far from the rest: inside the dead-band
    x[0, 1:, :2] += 40.0
    return x


@pytest.mark.parametrize("v_nonneg", [False, True])
@pytest.mark.parametrize("schedule", ["segmented", "continuous"])
def test_lane_controller_matches_numpy_controller(v_nonneg: bool, schedule: str) -> None:
    """The lane kernel (pairs + form-P laws, members in lanes) against the NumPy controller on
    the ``allpairs`` backend, over several samples (previous-bearing path, dead-band), with a
    batch that is not a multiple of the lane count, a member holding a NaN and a heading beyond
    the polynomials' range (the scalar fix-up)."""
    b, n = kernels.LANES + 5, 12
    fast = _controller("compiled_allpairs", v_nonneg=v_nonneg, schedule=schedule)
    ref = _controller("allpairs", v_nonneg=v_nonneg, schedule=schedule)
    x = _swarm(b, n)
    x[2, 3, 2] = 3.0 * TRIG_LIMIT
    x[4, 1, 0] = np.nan
    p, theta = x[..., :2], x[..., 2]
    assert fast.field.lane_table(p) is not None and ref.field.lane_table(p) is None
    s_fast, s_ref = fast.init(p, theta), ref.init(p, theta)
    for _ in range(3):
        with np.errstate(invalid="ignore"):
            u, new, sig = fast.step(s_fast, 0.0, p, theta)
            u_r, new_r, sig_r = ref.step(s_ref, 0.0, p, theta)
        scale = np.nanmax(np.abs(sig_r["force"]))
        np.testing.assert_allclose(sig["force"], sig_r["force"], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(u[..., 0], u_r[..., 0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(u[..., 1], u_r[..., 1], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(new["theta_r"], new_r["theta_r"], rtol=0, atol=1e-14)
        # wrap(θ_r - θ) rounds like its argument: 1e-12 rad, relative to |θ| for the huge one
        bound = 1e-12 * np.maximum(1.0, np.abs(theta))
        assert np.all(np.abs(sig["alpha_r"] - sig_r["alpha_r"])[~np.isnan(sig_r["alpha_r"])]
                      <= bound[~np.isnan(sig_r["alpha_r"])])
        np.testing.assert_array_equal(np.isnan(sig["alpha_r"]), np.isnan(sig_r["alpha_r"]))
        np.testing.assert_array_equal(new["valid"], new_r["valid"])
        assert np.isnan(sig["force"][4]).all() and not np.isnan(sig["force"][3]).any()
        assert not new["valid"][0, 0] and u[0, 0, 1] == 0.0
        # the engine's minimum distance of the same positions: the kernel's, exact
        dm = fast.field.min_distance(p)
        np.testing.assert_array_equal(dm, ref.field.min_distance(p))
        s_fast, s_ref = new, new_r
        x = x.copy()
        x[..., 2] += 0.05 * u_r[..., 1]
        p, theta = x[..., :2], x[..., 2]


def test_lane_controller_member_independent_of_batch_and_threads() -> None:
    """A member's command is bit-identical whether it runs alone, in a batch, or with any thread
    count (lanes never mix members; padding lanes repeat a member and are not written)."""
    b, n = 2 * kernels.LANES + 3, 9
    x = _swarm(b, n, seed=8)
    ctrl = _controller("compiled_allpairs")
    p, theta = x[..., :2], x[..., 2]
    threads = numba.get_num_threads()
    outs = []
    for t in sorted({1, threads}):
        numba.set_num_threads(t)
        outs.append(ctrl.step(ctrl.init(p, theta), 0.0, p, theta)[0])
    numba.set_num_threads(threads)
    np.testing.assert_array_equal(outs[0], outs[-1])
    for m in (0, kernels.LANES, b - 1):
        alone = x[m:m + 1]
        u1 = ctrl.step(ctrl.init(alone[..., :2], alone[..., 2]), 0.0, alone[..., :2],
                       alone[..., 2])[0]
        np.testing.assert_array_equal(u1[0], outs[0][m])


def test_lane_controller_float32_error() -> None:
    """``precision = "float32"``: the pair pass in float32 on coordinates relative to each
    member's corner, the laws in float64; the commands within the float32 error of the pairs."""
    x = _swarm(40, 20, seed=9)
    p, theta = x[..., :2], x[..., 2]
    f64 = _controller("compiled_allpairs")
    f32 = _controller("compiled_allpairs", precision="float32")
    _, _, s64 = f64.step(f64.init(p, theta), 0.0, p, theta)
    _, _, s32 = f32.step(f32.init(p, theta), 0.0, p, theta)
    scale = np.abs(s64["force"]).max()
    err = np.abs(s32["force"] - s64["force"]).max() / scale
    assert 0 < err < 1e-4  # float32 differs, by its rounding
    extent = np.ptp(p, axis=1).max()  # float32 rounds coordinates to about 2^-24 of it
    np.testing.assert_allclose(f32.field.min_distance(p), f64.field.min_distance(p), rtol=0,
                               atol=4 * np.finfo(np.float32).eps * extent)


@pytest.mark.parametrize("n_sub", [4, 3])
def test_lane_rk4_matches_models(n_sub: int) -> None:
    """The vectorised unicycle RK4 (the unrolled default ``n_sub = 4`` and the general loop)
    against :func:`uavswarm.models.rk4_step`, over a batch that is not a multiple of the chunk,
    with a heading and a turn rate beyond the polynomials' range (the scalar fix-up) and a
    NaN."""
    rng = np.random.default_rng(6)
    x = rng.normal(size=(7, 61, 3))
    vw = rng.normal(size=(7, 61, 2))
    dist = 0.1 * rng.normal(size=(7, 61, 2))
    x[1, 2, 2] = 2.0 * TRIG_LIMIT
    vw[3, 4, 1] = 400.0  # hω/2 = 2.5 > π/4
    x[5, 5, 0] = np.nan
    want = x
    for _ in range(n_sub):
        want = rk4_step(unicycle_rhs, want, vw, dist, 0.0125)
    got = np.empty_like(x)
    kernels.unicycle_rk4_lanes(x, vw, dist, 0.0125, n_sub, got)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    ok = ~np.isnan(want)
    np.testing.assert_allclose(got[ok], want[ok], rtol=1e-13, atol=1e-13)


def test_same_contents_and_copy_into() -> None:
    q = np.random.default_rng(7).normal(size=(3, 5, 3))
    assert kernels.same_contents(q[..., :2].copy(), q[..., :2])
    r = q.copy()
    r[2, 4, 1] = np.nextafter(r[2, 4, 1], np.inf)  # one ulp, in the last member
    assert not kernels.same_contents(q[..., :2], r[..., :2])
    r = q.copy()
    r[0, 0, 0] = np.nan
    assert not kernels.same_contents(r, r)  # NaN is never equal, as np.array_equal
    assert not kernels.same_contents(q[:2], q)
    z = np.zeros((3, 5, 2))
    kernels.copy_into(z, q[..., :2])
    np.testing.assert_array_equal(z, q[..., :2])


def test_engine_on_the_lane_path_matches_numpy_path() -> None:
    """A batched clustering-stage run on the lane kernels against the same run on the NumPy
    reference path: the trajectories agree to rounding (amplified over 40 samples), the
    minimum distances likewise, collisions identical."""
    sets = ["time.duration=2.0", "time.record_every=5", "n_agents=12"]
    seeds = list(range(kernels.LANES + 3))
    fast = run_scenario(load_scenario(preset="paper-cluster", overrides=[
        *sets, 'field.backend="compiled_allpairs"']), seeds=seeds)
    ref = run_scenario(load_scenario(preset="paper-cluster", overrides=[
        *sets, 'field.backend="allpairs"']), seeds=seeds)
    np.testing.assert_allclose(fast.result.x, ref.result.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.result.min_distance, ref.result.min_distance, rtol=1e-9)
    np.testing.assert_array_equal(fast.result.events["violation_samples"],
                                  ref.result.events["violation_samples"])


def test_unicycle_velocity_vectorised_matches_numpy() -> None:
    from uavswarm.plants import COMPILED_PLANT_UAVS, unicycle_velocity

    rng = np.random.default_rng(11)
    theta = rng.uniform(-50, 50, (3, COMPILED_PLANT_UAVS))
    theta[1, 7] = 5 * TRIG_LIMIT  # the C library's branch
    speed = rng.normal(size=theta.shape)
    got = unicycle_velocity(theta, speed)
    want = speed[..., None] * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    np.testing.assert_allclose(got, want, rtol=0, atol=4.5e-16 * np.abs(speed).max())
