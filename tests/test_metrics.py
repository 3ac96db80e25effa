"""Tests of :mod:`uavswarm.metrics` against hand-computed values (docs/theory.md §7 and §11)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from uavswarm import metrics as m
from uavswarm.metrics import distances, graph

SQ2 = math.sqrt(2.0)
TRIANGLE = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3.0) / 2]])
SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def brute_pair_sum(p: np.ndarray) -> np.ndarray:
    d = np.sqrt(np.sum((p[..., :, None, :] - p[..., None, :, :]) ** 2, axis=-1))
    return np.triu(d, 1).sum(axis=(-1, -2))


# --------------------------------------------------------------------------------------------
# Compactness
# --------------------------------------------------------------------------------------------
def test_triangle_and_square_compactness() -> None:
    assert m.pair_distance_sum(TRIANGLE) == pytest.approx(3.0)
    assert m.clustering_metric(TRIANGLE) == pytest.approx(1 / 3)
    assert m.clustering_metric_mean(TRIANGLE) == pytest.approx(1.0)
    assert m.pair_distance_sum(SQUARE) == pytest.approx(4 + 2 * SQ2)
    assert m.clustering_metric(SQUARE) == pytest.approx(1 / (4 + 2 * SQ2))
    assert m.clustering_metric_mean(SQUARE) == pytest.approx(6 / (4 + 2 * SQ2))
    # 3-D: unit-cube corners: 12 edges 1, 12 face diagonals √2, 4 space diagonals √3
    cube = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    assert m.pair_distance_sum(cube) == pytest.approx(12 + 12 * SQ2 + 4 * math.sqrt(3))


def test_degenerate_compactness() -> None:
    one = np.zeros((1, 2))
    assert m.pair_distance_sum(one) == 0.0
    assert np.isnan(m.clustering_metric(one))
    assert np.isnan(m.clustering_metric_mean(one))
    assert np.isinf(m.clustering_metric(np.zeros((3, 2))))


@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_pair_distance_sum_matches_brute_force(backend: str) -> None:
    rng = np.random.default_rng(1)
    p = rng.normal(scale=10.0, size=(2, 3, 300, 2))
    got = m.pair_distance_sum(p, chunk=37, backend=backend)
    assert got.shape == (2, 3)
    np.testing.assert_allclose(got, brute_pair_sum(p), rtol=1e-12)
    q = rng.normal(size=(300, 3))
    np.testing.assert_allclose(m.pair_distance_sum(q, chunk=300, backend=backend),
                               brute_pair_sum(q), rtol=1e-12)


def test_pair_distance_sum_auto_large_n_and_bad_backend() -> None:
    rng = np.random.default_rng(2)
    p = rng.uniform(size=(m.NUMBA_MIN_N + 50, 2))
    ref = m.pair_distance_sum(p, backend="numpy", chunk=512)
    assert m.pair_distance_sum(p) == pytest.approx(ref, rel=1e-12)
    with pytest.raises(ValueError, match="backend"):
        m.pair_distance_sum(p, backend="gpu")


def test_pair_distance_sum_nan() -> None:
    p = np.stack([TRIANGLE, TRIANGLE])
    p[1, 0, 0] = np.nan
    for backend in ("numpy", "numba"):
        got = m.pair_distance_sum(p, backend=backend)
        assert got[0] == pytest.approx(3.0)
        assert np.isnan(got[1])


def _rotation(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


swarms = arrays(np.float64, st.tuples(st.integers(2, 12), st.just(2)),
                elements=st.floats(-50, 50, allow_nan=False))


@settings(max_examples=40, deadline=None)
@given(p=swarms, shift=st.tuples(st.floats(-100, 100), st.floats(-100, 100)),
       angle=st.floats(0, 2 * math.pi))
def test_rigid_motion_invariance(p: np.ndarray, shift: tuple[float, float],
                                 angle: float) -> None:
    q = p @ _rotation(angle).T + np.array(shift)
    perm = np.random.default_rng(0).permutation(p.shape[0])
    for fn in (m.pair_distance_sum, m.min_pairwise_distance, m.cohesion_radius,
               m.mean_nearest_neighbour_distance):
        a, b = fn(p), fn(q[perm])
        assert b == pytest.approx(a, rel=1e-9, abs=1e-9)
    if m.pair_distance_sum(p) > 1e-3:
        assert m.clustering_metric(q) == pytest.approx(m.clustering_metric(p), rel=1e-9)
    # scaling: C̄ ~ 1/scale
    if m.pair_distance_sum(p) > 1e-3:
        assert m.clustering_metric_mean(3 * p) == pytest.approx(
            m.clustering_metric_mean(p) / 3, rel=1e-9)


# --------------------------------------------------------------------------------------------
# Separation and cohesion
# --------------------------------------------------------------------------------------------
def test_nearest_neighbour_and_cohesion_hand_values() -> None:
    np.testing.assert_allclose(m.nearest_neighbour_distance(SQUARE), np.ones(4))
    assert m.min_pairwise_distance(TRIANGLE) == pytest.approx(1.0)
    assert m.mean_nearest_neighbour_distance(SQUARE) == pytest.approx(1.0)
    assert m.cohesion_radius(TRIANGLE) == pytest.approx(1 / math.sqrt(3))
    assert m.cohesion_radius(SQUARE) == pytest.approx(SQ2 / 2)
    line = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [7.0, 0.0]])
    np.testing.assert_allclose(m.nearest_neighbour_distance(line), [1, 1, 2, 4])
    assert m.mean_nearest_neighbour_distance(line) == pytest.approx(2.0)
    assert m.min_pairwise_distance(line) == pytest.approx(1.0)
    assert m.cohesion_radius(line) == pytest.approx(7 - 11 / 4)
    assert np.isinf(m.min_pairwise_distance(np.zeros((1, 2))))
    assert np.isnan(m.mean_nearest_neighbour_distance(np.zeros((1, 2))))


def test_nearest_neighbour_tree_path_matches_dense(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(3)
    p = rng.uniform(0, 10, size=(2, 3, 200, 2))
    p[1, 2, 5] = np.nan
    p[0, 1, 7] = p[0, 1, 8]  # coincident UAVs: d_min = 0
    dense = m.nearest_neighbour_distance(p)
    monkeypatch.setattr(distances, "DENSE_PAIRS_MAX_N", 10)
    tree = m.nearest_neighbour_distance(p)
    assert tree.shape == (2, 3, 200)
    np.testing.assert_allclose(tree, dense, rtol=1e-12)
    dmin = m.min_pairwise_distance(p)
    assert dmin.shape == (2, 3)
    assert dmin[0, 1] == 0.0
    assert np.isnan(dmin[1, 2]) and np.all(np.isfinite(np.delete(dmin.ravel(), 5)))
    i, j = np.triu_indices(200, 1)
    assert dmin[0, 0] == pytest.approx(np.linalg.norm(p[0, 0, i] - p[0, 0, j], axis=-1).min())


def test_velocity_mismatch() -> None:
    v = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 2.0], [0.0, -2.0]])
    assert m.velocity_mismatch(v) == pytest.approx(0.5 * (1 + 1 + 4 + 4))
    assert m.velocity_mismatch(np.tile([3.0, -1.0], (5, 1))) == pytest.approx(0.0)


# --------------------------------------------------------------------------------------------
# r-disk graph metrics
# --------------------------------------------------------------------------------------------
def test_deviation_energy_square() -> None:
    # r = 1.2: the 4 sides only; double sum = 2 · 4 · 0.5² = 2; |E| + 1 = 5
    assert m.deviation_energy(SQUARE, d_ref=0.5, r=1.2) == pytest.approx(0.4)
    # r = 1.5: plus the 2 diagonals
    want = 2 * (4 * 0.25 + 2 * (SQ2 - 0.5) ** 2) / 7
    assert m.deviation_energy(SQUARE, d_ref=0.5, r=1.5) == pytest.approx(want)
    # lattice at the reference distance: zero; edgeless graph: zero
    assert m.deviation_energy(SQUARE, d_ref=1.0, r=1.2) == pytest.approx(0.0)
    assert m.deviation_energy(SQUARE, d_ref=1.0, r=0.5) == 0.0
    # the edge test is strict (d < r, Olfati-Saber)
    assert m.deviation_energy(SQUARE, d_ref=0.0, r=1.0) == 0.0


def test_deviation_energy_tree_path_matches_dense(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(4)
    p = rng.uniform(0, 10, size=(3, 150, 2))
    p[2, 0, 0] = np.nan
    dense = m.deviation_energy(p, d_ref=1.0, r=2.0)
    monkeypatch.setattr(distances, "DENSE_PAIRS_MAX_N", 10)
    monkeypatch.setattr(graph, "DENSE_GRAPH_MAX_N", 10)
    tree = m.deviation_energy(p, d_ref=1.0, r=2.0)
    np.testing.assert_allclose(tree[:2], dense[:2], rtol=1e-12)
    assert dense[0] > 0 and np.isnan(dense[2]) and np.isnan(tree[2])


def test_algebraic_connectivity_known_graphs() -> None:
    n = 8
    path = np.c_[np.arange(n, dtype=float), np.zeros(n)]
    want_path = 2 * (1 - math.cos(math.pi / n))
    assert m.algebraic_connectivity(path, r=1.5) == pytest.approx(want_path, rel=1e-10)
    # complete graph K_n: λ2 = n
    assert m.algebraic_connectivity(path, r=100.0) == pytest.approx(n, rel=1e-10)
    assert m.algebraic_connectivity(TRIANGLE, r=2.0) == pytest.approx(3.0)
    # square with sides only: the 4-cycle, λ2 = 2 - 2cos(2π/4) = 2
    assert m.algebraic_connectivity(SQUARE, r=1.2) == pytest.approx(2.0)
    # disconnected
    assert m.algebraic_connectivity(path, r=0.5) == 0.0
    assert np.isnan(m.algebraic_connectivity(np.zeros((1, 2)), r=1.0))


def test_algebraic_connectivity_sparse_matches_dense() -> None:
    n = 50
    path = np.c_[np.arange(n, dtype=float), np.zeros(n)]
    want = 2 * (1 - math.cos(math.pi / n))
    assert m.algebraic_connectivity(path, r=1.5, method="sparse") == pytest.approx(want,
                                                                                   rel=1e-8)
    rng = np.random.default_rng(5)
    p = rng.uniform(0, 6, size=(2, 120, 2))
    p[1, :60] += 100.0  # two far clusters: disconnected
    dense = m.algebraic_connectivity(p, r=2.0, method="dense")
    sparse = m.algebraic_connectivity(p, r=2.0, method="sparse")
    assert dense[0] > 0.01 and dense[1] == 0.0
    np.testing.assert_allclose(sparse, dense, rtol=1e-8, atol=1e-12)
    with pytest.raises(ValueError, match="method"):
        m.algebraic_connectivity(p, r=1.0, method="magic")


def test_normalised_connectivity() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [10.0, 0.0], [11.0, 0.0], [30.0, 0.0]])
    assert m.normalised_connectivity(pts, r=1.5) == pytest.approx((5 - 3) / 4)
    assert m.normalised_connectivity(pts, r=100.0) == pytest.approx(1.0)
    assert m.normalised_connectivity(pts, r=0.5) == pytest.approx(0.0)


def test_normalised_connectivity_sparse_matches_dense(monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(7)
    p = rng.uniform(0, 8, size=(4, 60, 2))
    p[0, :20] += 50.0
    p[3, 0, 1] = np.nan
    dense = m.normalised_connectivity(p, r=2.0)
    lam_dense = m.algebraic_connectivity(p, r=2.0)
    monkeypatch.setattr(graph, "DENSE_GRAPH_MAX_N", 10)
    sparse = m.normalised_connectivity(p, r=2.0)
    np.testing.assert_array_equal(sparse, dense)
    assert np.isnan(dense[3]) and 0.5 < dense[0] < 1.0
    # λ2 > 0 exactly when the graph is connected (rank L = N - 1)
    np.testing.assert_array_equal(dense[1:3], [1.0, 1.0])
    np.testing.assert_array_equal(lam_dense[:3] > 0, [False, True, True])


# --------------------------------------------------------------------------------------------
# Alignment
# --------------------------------------------------------------------------------------------
def test_order_parameter() -> None:
    assert m.order_parameter(np.array([[2.0, 0.0], [0.5, 0.0]])) == pytest.approx(1.0)
    assert m.order_parameter(np.array([[1.0, 0.0], [-3.0, 0.0]])) == pytest.approx(0.0)
    assert m.order_parameter(np.array([[1.0, 0.0], [0.0, 5.0]])) == pytest.approx(SQ2 / 2)
    # the hovering UAV is excluded
    assert m.order_parameter(np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])) == 1.0
    assert np.isnan(m.order_parameter(np.zeros((3, 2))))
    v = np.array([[[1.0, 0.0], [1.0, 1.0]], [[np.nan, 0.0], [1.0, 0.0]]])
    got = m.order_parameter(v)
    assert got.shape == (2,) and np.isnan(got[1])
    ang = np.array([0.0, 2 * math.pi / 3, 4 * math.pi / 3])
    v3 = np.c_[np.cos(ang), np.sin(ang)]
    assert m.order_parameter(v3) == pytest.approx(0.0, abs=1e-12)


def test_order_parameter_headings() -> None:
    assert m.order_parameter_headings(np.array([0.3, 0.3, 0.3])) == pytest.approx(1.0)
    assert m.order_parameter_headings(np.array([0.0, math.pi / 2])) == pytest.approx(SQ2 / 2)
    th = np.array([[0.0, math.pi], [1.0, 1.0]])
    np.testing.assert_allclose(m.order_parameter_headings(th), [0.0, 1.0], atol=1e-12)


# --------------------------------------------------------------------------------------------
# Time series and registry
# --------------------------------------------------------------------------------------------
def test_over_time_and_batch_shapes() -> None:
    rng = np.random.default_rng(6)
    p = rng.normal(size=(2, 5, 7, 2))  # (B, T, N, dim)
    c = m.over_time(m.clustering_metric, p)
    assert c.shape == (2, 5)
    assert c[1, 3] == pytest.approx(1 / brute_pair_sum(p[1, 3]))
    lam = m.over_time(m.algebraic_connectivity, p, 1.0)
    assert lam.shape == (2, 5)
    assert lam[0, 2] == pytest.approx(float(m.algebraic_connectivity(p[0, 2], 1.0)))
    e = m.over_time(m.deviation_energy, p, d_ref=0.5, r=1.0)
    assert e[1, 4] == pytest.approx(float(m.deviation_energy(p[1, 4], 0.5, 1.0)))

    def centroid_x(q: np.ndarray) -> float:
        assert q.ndim == 2
        return float(q[:, 0].mean())

    cx = m.over_time(centroid_x, p, vectorized=False)
    np.testing.assert_allclose(cx, p[..., 0].mean(axis=-1))
    with pytest.raises(ValueError, match="vectorized=False"):
        m.over_time(lambda q: np.zeros(3), p)
    th = np.zeros((4, 6))  # (T, N) headings
    np.testing.assert_allclose(m.over_time(m.order_parameter_headings, th, event_ndim=1),
                               np.ones(4))
    for fn in (m.pair_distance_sum, m.clustering_metric_mean, m.min_pairwise_distance,
               m.mean_nearest_neighbour_distance, m.cohesion_radius, m.order_parameter,
               m.velocity_mismatch):
        assert fn(p).shape == (2, 5)
    assert m.normalised_connectivity(p, 1.0).shape == (2, 5)


def test_registry() -> None:
    for name in ("clustering_metric", "clustering_metric_mean", "min_pairwise_distance",
                 "mean_nearest_neighbour_distance", "cohesion_radius", "deviation_energy",
                 "algebraic_connectivity", "order_parameter", "order_parameter_headings",
                 "pair_distance_sum"):
        assert name in m.metric_functions
    assert m.metric_functions["clustering_metric"].fn is m.clustering_metric
    with pytest.raises(KeyError, match="cohesion_radius"):
        m.metric_functions["nope"]
    with pytest.raises(ValueError, match="already registered"):
        m.metric_functions.register("cohesion_radius", m.cohesion_radius)


# --------------------------------------------------------------------------------------------
# Safety
# --------------------------------------------------------------------------------------------
def test_safety_violations() -> None:
    t = np.arange(6) * 0.5
    dmin = np.array([[1.0, 0.2, 0.5, 0.1, np.nan, 0.3], [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]])
    count, first = m.safety_violations(dmin, 0.3, t)
    np.testing.assert_array_equal(count, [2, 0])
    assert first[0] == pytest.approx(0.5) and np.isnan(first[1])
    count, first = m.safety_violations(dmin[0], 0.3)
    assert count == 2 and first == 1.0
    with pytest.raises(ValueError):
        m.safety_violations(dmin, 0.3, t[:3])


# --------------------------------------------------------------------------------------------
# Chattering
# --------------------------------------------------------------------------------------------
DT = 1e-3
T_SQ = np.arange(2001) * DT  # 0..2 s


def square_wave(amp: np.ndarray, f: float) -> np.ndarray:
    """``(T, N, dim)`` square waves ``±amp`` of frequency ``f``; edges off the sample grid."""
    ph = np.floor(2 * f * T_SQ + 0.2345) % 2
    return np.where(ph == 0, 1.0, -1.0)[:, None, None] * amp


def test_square_wave_chattering_metrics() -> None:
    amp = np.array([[1.0, 2.0], [0.5, 3.0], [1.5, 0.25]])  # N = 3, dim = 2
    s = square_wave(amp, 5.0)
    # window [1, 2]: 10 edges per channel, each of height 2·amp
    want_tv = 10 * 2 * amp.sum() / 3
    assert m.total_variation_rate(s, T_SQ, 1.0) == pytest.approx(want_tv, rel=1e-9)
    assert m.zero_crossing_rate(s, T_SQ, 1.0) == pytest.approx(10.0, rel=1e-9)
    assert m.quasi_sliding_band(s, T_SQ, 1.0) == pytest.approx(3.0)
    # a constant command: no variation, no crossing
    c = np.ones_like(s)
    assert m.total_variation_rate(c, T_SQ, 1.0) == 0.0
    assert m.zero_crossing_rate(c, T_SQ, 1.0) == 0.0


def test_chattering_batch_and_nan() -> None:
    amp = np.ones((2, 1))
    s = np.stack([square_wave(amp, 5.0), square_wave(amp, 20.0)])  # (B=2, T, N=2, dim=1)
    np.testing.assert_allclose(m.zero_crossing_rate(s, T_SQ, 1.0), [10.0, 40.0])
    np.testing.assert_allclose(m.total_variation_rate(s, T_SQ, 1.0), [20.0, 80.0])
    # the other stage's samples are NaN: the metrics use the valid part only
    s_nan = s.copy()
    s_nan[:, T_SQ < 1.5] = np.nan
    np.testing.assert_allclose(m.total_variation_rate(s_nan, T_SQ, 1.0),
                               m.total_variation_rate(s, T_SQ, 1.5), rtol=1e-12)
    np.testing.assert_allclose(m.zero_crossing_rate(s_nan, T_SQ, 0.0),
                               m.zero_crossing_rate(s, T_SQ, 1.5), rtol=1e-12)
    np.testing.assert_allclose(m.quasi_sliding_band(s_nan * 2, T_SQ, 0.0), [2.0, 2.0])
    assert np.all(np.isnan(m.quasi_sliding_band(s, T_SQ, 5.0)))
    assert np.all(np.isnan(m.total_variation_rate(np.full_like(s, np.nan), T_SQ, 0.0)))


def test_zero_crossing_exact_zeros() -> None:
    t = np.arange(5.0)
    s = np.array([1.0, 0.0, -1.0, 0.0, 1.0]).reshape(5, 1, 1)
    assert m.zero_crossing_rate(s, t, 0.0) == pytest.approx(2 / 4)
    s2 = np.array([1.0, 0.0, 1.0, 0.0, 1.0]).reshape(5, 1, 1)
    assert m.zero_crossing_rate(s2, t, 0.0) == 0.0


T_HF = np.arange(2000) * DT  # window t >= 1: exactly 1000 samples = 1 s


def sine(amp: float, f: float) -> np.ndarray:
    return amp * np.sin(2 * math.pi * f * T_HF)


def test_hf_power_sines() -> None:
    above = (sine(2.0, 20.0) + 7.0).reshape(-1, 1, 1)  # the mean is removed
    p, r = m.hf_power(above, T_HF, 1.0, f_cut=5.0)
    assert p == pytest.approx(2.0, rel=1e-9)  # A²/2
    assert r == pytest.approx(1.0, rel=1e-9)
    below = sine(2.0, 2.0).reshape(-1, 1, 1)
    p, r = m.hf_power(below, T_HF, 1.0, f_cut=5.0)
    assert p == pytest.approx(0.0, abs=1e-12)
    assert r == pytest.approx(0.0, abs=1e-12)
    mixed = (sine(1.0, 2.0) + sine(2.0, 20.0)).reshape(-1, 1, 1)
    p, r = m.hf_power(mixed, T_HF, 1.0, f_cut=5.0)
    assert p == pytest.approx(2.0, rel=1e-9)
    assert r == pytest.approx(2.0 / 2.5, rel=1e-9)
    # per channel, then averaged: channels (above, below) -> P = (2 + 0)/2, R = (1 + 0)/2
    two = np.stack([sine(2.0, 20.0), sine(2.0, 2.0)], axis=-1)[:, None, :]
    p, r = m.hf_power(two, T_HF, 1.0, f_cut=5.0)
    assert p == pytest.approx(1.0, rel=1e-9) and r == pytest.approx(0.5, rel=1e-9)
    # welch: same power within the leakage of its window
    p, r = m.hf_power(above, T_HF, 1.0, f_cut=5.0, method="welch", nperseg=500)
    assert p == pytest.approx(2.0, rel=0.02) and r == pytest.approx(1.0, rel=0.02)


def test_hf_power_ratio_caveat_and_nan() -> None:
    # a tiny chatter tail: the ratio reads 1, the absolute power tells it is negligible
    tiny = 1e-6 * np.sign(np.sin(2 * math.pi * 50.0 * T_HF + 0.1)).reshape(-1, 1, 1)
    p, r = m.hf_power(tiny, T_HF, 1.0, f_cut=5.0)
    assert r == pytest.approx(1.0, rel=1e-3)
    assert p == pytest.approx(1e-12, rel=1e-2)
    # batch + NaN samples of the other stage
    u = np.stack([sine(2.0, 20.0), sine(2.0, 20.0)]).reshape(2, -1, 1, 1).copy()
    u[1, T_HF < 1.5] = np.nan
    p, r = m.hf_power(u, T_HF, 1.0, f_cut=5.0)
    assert p.shape == (2,)
    np.testing.assert_allclose(p, [2.0, 2.0], rtol=1e-9)  # 0.5 s = 10 full periods
    p, r = m.hf_power(np.ones((2000, 1, 1)), T_HF, 1.0, f_cut=5.0)
    assert p == 0.0 and np.isnan(r)
    with pytest.raises(ValueError, match="method"):
        m.hf_power(u, T_HF, 1.0, 5.0, method="fft")


# --------------------------------------------------------------------------------------------
# Oscillation
# --------------------------------------------------------------------------------------------
def test_position_oscillation_metrics() -> None:
    t = np.arange(400) * 0.01  # 0..3.99 s; window [2, 3.99]: 200 samples, 2 periods of 1 Hz
    w = 2 * math.pi * t
    # UAV 0: sine of amplitude 0.3 on x, 0.1 on y; UAV 1: a circle of radius 2 about (5, 5)
    p = np.zeros((t.size, 2, 2))
    p[:, 0, 0] = 1.0 + 0.3 * np.sin(w)
    p[:, 0, 1] = -2.0 + 0.1 * np.sin(w)
    p[:, 1, 0] = 5.0 + 2.0 * np.cos(w)
    p[:, 1, 1] = 5.0 + 2.0 * np.sin(w)
    np.testing.assert_allclose(m.position_peak_to_peak(p, t, 2.0), [0.6, 4.0], rtol=1e-9)
    want_rms0 = math.sqrt((0.3**2 + 0.1**2) / 2)
    np.testing.assert_allclose(m.position_rms(p, t, 2.0), [want_rms0, 2.0], rtol=1e-9)
    v = np.gradient(p, t, axis=0)
    v[:] = [[3.0, 4.0], [0.0, 0.0]]
    np.testing.assert_allclose(m.velocity_rms(v, t, 2.0), [5.0, 0.0])
    # batch dims and NaN samples
    pb = np.stack([p, p]).copy()
    pb[1, t < 3.0] = np.nan
    assert m.position_peak_to_peak(pb, t, 0.0).shape == (2, 2)
    np.testing.assert_allclose(m.position_peak_to_peak(pb, t, 0.0)[1],
                               m.position_peak_to_peak(p, t, 3.0), rtol=1e-12)
    np.testing.assert_allclose(m.position_rms(pb, t, 0.0)[1], m.position_rms(p, t, 3.0),
                               rtol=1e-12)
    with pytest.raises(ValueError):
        m.position_rms(p, t[:-1], 0.0)


# --------------------------------------------------------------------------------------------
# Convergence
# --------------------------------------------------------------------------------------------
T_CV = np.arange(1001) * 0.01  # 0..10 s


def test_reaching_time_decay() -> None:
    s = np.exp(-T_CV)[:, None, None] * np.array([[1.0], [0.5]])  # (T, N=2, dim=1)
    want = math.log(1 / 0.05)  # ≈ 2.996 -> the sample 3.00
    assert m.reaching_time(s, T_CV, 0.05) == pytest.approx(3.0)
    assert abs(m.reaching_time(s, T_CV, 0.05) - want) <= 0.01
    late = s.copy()
    late[500, 1, 0] = -0.1  # leaves the band at t = 5.00
    assert m.reaching_time(late, T_CV, 0.05) == pytest.approx(5.01)
    assert np.isnan(m.reaching_time(s + 1.0, T_CV, 0.05))  # never inside
    assert m.reaching_time(s, T_CV, 10.0) == 0.0  # inside from the start
    # stage NaN at the end (cruise) or at the start (cluster) is skipped
    cut = s.copy()
    cut[T_CV > 8.0] = np.nan
    assert m.reaching_time(cut, T_CV, 0.05) == pytest.approx(3.0)
    head = s.copy()
    head[T_CV < 4.0] = np.nan
    assert m.reaching_time(head, T_CV, 0.05) == pytest.approx(4.0)
    # batch dims kept
    sb = np.stack([s, late, s + 1.0])
    got = m.reaching_time(sb, T_CV, 0.05)
    assert got.shape == (3,)
    np.testing.assert_allclose(got, [3.0, 5.01, np.nan])
    assert np.isnan(m.reaching_time(np.full_like(s, np.nan), T_CV, 0.05))


def test_settling_time_decay() -> None:
    rates = np.array([1.0, 0.5])
    goal = np.array([[3.0, -1.0], [0.0, 2.0]])
    p = goal + np.exp(-rates[None, :] * T_CV[:, None])[..., None] * np.array([1.0, 0.0])
    band = 0.1
    # the slower UAV: e^{-0.5 t} - e^{-5} <= 0.1
    want = -math.log(band + math.exp(-5.0)) / 0.5
    got = m.settling_time(p, T_CV, band)
    assert want <= got <= want + 0.01
    pb = np.stack([p, p]).copy()
    pb[1, T_CV > 6.0] = np.nan  # the final position is the last finite sample
    want_cut = -math.log(band + math.exp(-3.0)) / 0.5
    got = m.settling_time(pb, T_CV, band)
    assert got.shape == (2,)
    assert want_cut <= got[1] <= want_cut + 0.01
    assert np.isnan(m.settling_time(np.full_like(p, np.nan), T_CV, band))


def test_time_to_cluster() -> None:
    p_o = np.array([5.0, 5.0])
    direction = np.array([[0.6, 0.8], [-1.0, 0.0], [0.0, 1.0]])  # unit vectors
    p = p_o + 20.0 * np.exp(-T_CV)[:, None, None] * direction  # (T, N=3, 2)
    want = math.log(10.0)  # 20 e^{-t} <= 2
    got = m.time_to_cluster(p, T_CV, p_o, 2.0)
    assert want <= got <= want + 0.01
    assert np.isnan(m.time_to_cluster(p, T_CV, p_o + 100.0, 2.0))
    # batched cluster points (..., dim)
    pb = np.stack([p, p + 1.0])
    got = m.time_to_cluster(pb, T_CV, np.stack([p_o, p_o + 1.0]), 2.0)
    assert got.shape == (2,)
    assert want <= got[0] <= want + 0.01 and got[1] == got[0]


@pytest.mark.slow
def test_large_swarm_metrics() -> None:
    """N = 100 000: the numba pair sum and the cKDTree / sparse paths run (minutes at most)."""
    rng = np.random.default_rng(8)
    p = rng.uniform(0, 100, size=(20_000, 2))
    assert m.pair_distance_sum(p) == pytest.approx(
        m.pair_distance_sum(p, backend="numpy", chunk=256), rel=1e-10)
    q = rng.uniform(0, 100, size=(100_000, 2))
    assert np.isfinite(m.pair_distance_sum(q))
    dmin = m.min_pairwise_distance(q)
    assert 0 < dmin < m.mean_nearest_neighbour_distance(q)
    assert m.algebraic_connectivity(q, r=1.0) > 0


def test_oscillation_measures_oscillation_not_the_approach():
    """Defect: peak-to-peak over a tail equals the net displacement of a monotone approach
    (claim 3 graded the end of the approach).  Detrended RMS and direction reversals read ~0
    on an exponential approach and recover an added oscillation; drift is reported apart."""
    t = np.arange(0.0, 60.0, 0.05)
    approach = 0.4 * np.exp(-t / 20.0)
    p = np.zeros((2, t.size, 3, 2))
    p[..., 0] = approach[None, :, None]
    amp, per = 0.01, 2.0
    p[1, :, :, 0] += amp * np.sin(2 * np.pi * t / per)[:, None]
    v = np.gradient(p, t, axis=1)
    ptp = m.position_peak_to_peak(p, t, 30.0)
    drift = m.net_displacement(p, t, 30.0)
    np.testing.assert_allclose(ptp[0], drift[0], rtol=1e-9)         # ptp == drift: no oscillation
    osc = m.detrended_rms(p, t, 30.0)
    assert np.all(osc[0] < 1e-3 * amp)  # the approach is not oscillation
    np.testing.assert_allclose(osc[1], amp / np.sqrt(2), rtol=0.05)  # the sinusoid's RMS
    rev = m.direction_reversal_rate(v, t, 30.0)
    assert np.all(rev[0] == 0)
    np.testing.assert_allclose(rev[1], 2 / per, rtol=0.1)
