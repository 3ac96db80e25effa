"""Neighbour-search backends give identical results (issue 6): pair sets, repulsion, neighbour
statistics and the minimum distance of the ``celllist`` backend against ``allpairs``, for random,
clustered, coincident-ish, huge-extent and lattice positions and every coefficient schedule;
plus the fused clustering-stage kernels against the NumPy code they replace."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uavswarm import kernels
from uavswarm.control.cluster import ClusterController
from uavswarm.fields import make_schedule, pair_repulsion
from uavswarm.kernels.common import eta_lut
from uavswarm.models import (
    double_integrator_rhs,
    rk4_step,
    unicycle_rhs,
)
from uavswarm.pairs import (
    PairField,
    backend_cost_ms,
    backends,
    choose_backend,
    neighbour_pairs,
    non_finite_members,
    window_fraction,
)
from uavswarm.plants import COMPILED_PLANT_UAVS, DoubleIntegrator, MissionPlant

ALL = backends["allpairs"]
CELL = backends["celllist"]
SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

SCHEDULES = [("fixed", {}), ("continuous", {}), ("segmented", {"rule": "A"}),
             ("segmented", {"rule": "B"}), ("segmented", {"rule": "C"}),
             ("segmented", {"rule": "D"}), ("segmented", {"table": [(3.0, 2.0), (7.5, 0.5)]}),
             ("segmented", {"n": 60})]  # 61 edges: the look-up-table path of the kernels


def layout(kind: str, rng: np.random.Generator, b: int, n: int, dim: int, d0: float
           ) -> np.ndarray:
    """Positions ``(b, n, dim)`` of one of :data:`KINDS` (random, clustered, near-coincident,
    huge extent, lattice at the cut-off and segment edges), for cut-off ``d0``."""
    if kind == "random":
        return rng.uniform(-1, 1, (b, n, dim)) * rng.uniform(0.5, 8.0) * d0
    if kind == "clustered":
        k = max(1, n // 10)
        centres = rng.uniform(-20, 20, (b, k, dim)) * d0
        lab = rng.integers(0, k, (b, n))
        spread = rng.choice([0.05, 0.3, 1.0]) * d0
        return np.take_along_axis(centres, lab[..., None], 1) + spread * rng.normal(
            size=(b, n, dim))
    if kind == "coincident":  # near-duplicates at 1e-9 .. 1e-4 m, some points shared
        base = rng.uniform(-1, 1, (b, max(1, n // 4), dim)) * d0
        lab = rng.integers(0, base.shape[1], (b, n))
        return np.take_along_axis(base, lab[..., None], 1) + 10.0 ** rng.uniform(
            -9, -4) * rng.normal(size=(b, n, dim))
    if kind == "huge":  # a dense core plus outliers up to 1e15 m away
        p = rng.uniform(-1, 1, (b, n, dim)) * 2 * d0
        out = rng.random((b, n)) < 0.1
        p[out] = rng.choice([-1.0, 1.0], size=(out.sum(), dim)) * 10.0 ** rng.uniform(
            3, 15, (out.sum(), dim))
        return p
    # lattice: spacings at, just below and just above the cut-off and the segment edges
    m = int(np.ceil(n ** (1.0 / dim)))
    spacing = rng.choice([d0, d0 / 2, d0 / 3, 2.0, 2.3, 1.0, np.nextafter(d0, 0), 4.3])
    g = np.stack(np.meshgrid(*[np.arange(m)] * dim, indexing="ij"), -1).reshape(-1, dim)[:n]
    p = np.broadcast_to(g * spacing, (b, n, dim)).copy()
    return p + rng.choice([0.0, 1e3, -7.7]) if rng.random() < 0.5 else p


KINDS = ["random", "clustered", "coincident", "huge", "lattice"]


@st.composite
def cases(draw: st.DrawFn, max_n: int = 90) -> tuple[np.ndarray, object]:
    kind = draw(st.sampled_from(KINDS))
    dim = draw(st.sampled_from([2, 2, 3]))
    b = draw(st.integers(1, 3))
    n = draw(st.integers(0, max_n))
    name, params = draw(st.sampled_from(SCHEDULES))
    d0 = draw(st.sampled_from([14.3, 7.5, 1.0, 30.0]))
    if "table" in params:
        d0 = 7.5
    sch = make_schedule(name, d0=d0, **params)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return layout(kind, rng, b, n, dim, sch.d0), sch


def force_scale(p: np.ndarray, sch) -> np.ndarray:
    """``Σ_j |F_ij|`` per UAV: the size of the terms a net force sums (for the rounding bound)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        pf = pair_repulsion(p, sch)
    return np.sum(np.linalg.norm(pf, axis=-1), axis=-1)


@SETTINGS
@given(cases())
def test_pair_sets_identical(case) -> None:
    p, sch = case
    got = neighbour_pairs(p, sch.d0, "celllist")
    want = neighbour_pairs(p, sch.d0, "allpairs")
    assert got.shape == want.shape
    np.testing.assert_array_equal(got, want)


@SETTINGS
@given(cases())
def test_repulsion_identical(case) -> None:
    p, sch = case
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        want = ALL.repulsion(p, sch)
        scale = force_scale(p, sch)
    got = CELL.repulsion(p, sch)
    assert got.shape == want.shape
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    ok = ~np.isnan(want)
    err = np.abs(got - want)[ok]
    bound = (1e-12 * np.broadcast_to(scale[..., None], want.shape) + 1e-300)[ok]
    assert np.all(err <= bound), float(np.max(err / bound))


@SETTINGS
@given(cases())
def test_neighbour_stats_identical(case) -> None:
    p, sch = case
    c_want, m_want = ALL.neighbour_stats(p, sch.d0)
    c_got, m_got = CELL.neighbour_stats(p, sch.d0)
    np.testing.assert_array_equal(c_got, c_want)
    mag = np.max(np.abs(p)) if p.size else 1.0
    np.testing.assert_allclose(m_got, m_want, rtol=0, atol=1e-12 * max(mag, 1.0))


@SETTINGS
@given(cases(max_n=120))
def test_min_distance_identical(case) -> None:
    p, _ = case
    want = ALL.min_distance(p)
    got = CELL.min_distance(p)
    assert got.shape == want.shape
    np.testing.assert_array_equal(got, want)  # the same pair, the same arithmetic


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_min_distance_far_apart_and_degenerate() -> None:
    far = np.array([[[0.0, 0.0], [1e300, -1e300]], [[5.0, 5.0], [5.0, 5.0]]])
    np.testing.assert_array_equal(CELL.min_distance(far), ALL.min_distance(far))
    np.testing.assert_array_equal(CELL.min_distance(np.zeros((2, 1, 2))), [np.inf, np.inf])
    nan = np.array([[[0.0, 0.0], [np.nan, 1.0], [3.0, 3.0]]])
    assert np.isnan(CELL.min_distance(nan)[0])
    # sparse lattice far beyond any cut-off plus one outlier: exact all the same
    g = np.stack(np.meshgrid(np.arange(30), np.arange(30)), -1).reshape(-1, 2) * 50.0
    p = np.concatenate([g, [[1e9, 1e9]]])[None]
    assert CELL.min_distance(p)[0] == ALL.min_distance(p)[0] == 50.0


def test_duplicates_propagate_like_allpairs() -> None:
    p = np.array([[[0.0, 0.0], [0.0, 0.0], [3.0, 0.0], [40.0, 0.0]]])
    sch = make_schedule("segmented")
    with np.errstate(invalid="ignore", divide="ignore"):
        want = ALL.repulsion(p, sch)
    got = CELL.repulsion(p, sch)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    assert np.isnan(got[0, 0]).all() and np.all(got[0, 3] == 0.0)


@pytest.mark.parametrize("dim", [2, 3])
def test_newton_third_law_and_dense_sparse_sort_paths(dim: int) -> None:
    """Net repulsion sums to zero; both the counting-sort (compact) and the merge-sort (huge
    grid) paths of the cell list agree with all pairs."""
    rng = np.random.default_rng(3)
    sch = make_schedule("segmented")
    compact = rng.uniform(0, 40, (2, 400, dim))
    spread = compact.copy()
    spread[:, :5] += 1e7  # grid of ~1e6 cells per axis -> merge sort path
    for p in (compact, spread):
        got = CELL.repulsion(p, sch)
        np.testing.assert_allclose(got, ALL.repulsion(p, sch), rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(got.sum(axis=1), 0.0, atol=1e-8)


def test_leading_batch_shapes_and_empty() -> None:
    sch = make_schedule("fixed")
    p = np.random.default_rng(1).uniform(0, 30, (2, 3, 25, 2))
    got = kernels.repulsion_celllist(p, sch.edges, sch.a, sch.b)
    assert got.shape == p.shape
    np.testing.assert_allclose(got, ALL.repulsion(p, sch), atol=1e-10)
    assert CELL.repulsion(np.zeros((1, 0, 2)), sch).shape == (1, 0, 2)
    assert CELL.neighbour_stats(np.zeros((1, 1, 2)), 14.3)[0].tolist() == [[0]]


def test_schedule_lut_matches_searchsorted() -> None:
    rng = np.random.default_rng(0)
    for name, params in SCHEDULES:
        sch = make_schedule(name, d0=7.5 if "table" in params else 14.3, **params)
        d = np.concatenate([rng.uniform(0, sch.d0 * 1.2, 2000), sch.edges,
                            np.nextafter(sch.edges, 0), np.nextafter(sch.edges, 99)])
        d = d[d <= sch.d0]
        lut, inv_bw = kernels.schedule_lut(sch.edges)
        got = np.array([eta_lut(x, sch.edges, sch.a, sch.b, lut, inv_bw) for x in d])
        np.testing.assert_array_equal(got, sch(d))


@pytest.mark.parametrize("backend", ["allpairs", "celllist", "compiled_allpairs"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_member_gets_nan_forces_on_every_backend(backend: str, bad: float) -> None:
    """A member holding a non-finite position: all its forces NaN, its minimum distance NaN;
    the other members untouched (equal to the NumPy backend)."""
    for sch in (make_schedule("segmented"), make_schedule("segmented", n=60)):
        p = np.random.default_rng(3).uniform(-10, 10, (3, 20, 2))
        p[1, 3, 0] = bad
        with np.errstate(invalid="ignore"):
            f = backends[backend].repulsion(p, sch)
            dmin = backends[backend].min_distance(p)
        assert np.isnan(f[1]).all()
        clean = p[[0, 2]]
        np.testing.assert_allclose(f[[0, 2]], ALL.repulsion(clean, sch), rtol=1e-12,
                                   atol=1e-12)
        assert np.isnan(dmin[1]) and np.isfinite(dmin[[0, 2]]).all()


def test_non_finite_members_mask() -> None:
    big = np.full((2, 3, 2), 1e308)  # huge but finite
    assert not non_finite_members(big).any() and not non_finite_members(np.zeros((2, 3, 2))).any()
    big[1, 0, 0] = -np.inf
    np.testing.assert_array_equal(non_finite_members(big), [False, True])


def test_auto_backend_choice() -> None:
    assert choose_backend(10, "celllist") == "celllist"
    assert choose_backend(20) == "allpairs"  # B·N² ≤ AUTO_NUMPY_WORK
    assert choose_backend(50) == "compiled_allpairs"
    assert choose_backend(20, batch=8) == "compiled_allpairs"
    assert choose_backend(20, batch=1000) == "compiled_allpairs"
    assert choose_backend(200) == "compiled_allpairs"  # one swarm of 200: below the grid's cost
    assert choose_backend(800, batch=64) == "celllist"
    assert choose_backend(100_000) == "celllist"
    field = PairField(make_schedule("segmented"))
    p = np.random.default_rng(2).uniform(0, 300, (1, 1000, 2))
    assert field.backend_for(p) == "celllist"
    np.testing.assert_allclose(field.repulsion(p), ALL.repulsion(p, field.schedule), atol=1e-10)


def test_auto_backend_depends_on_the_cutoff() -> None:
    """The same 8 × 300 UAVs: spread over 20 cutoffs the grid prunes and wins; packed inside one
    cutoff every pair is a candidate and all pairs win (the cost model's crossover)."""
    sch = make_schedule("segmented")
    rng = np.random.default_rng(3)
    spread = rng.uniform(0, 20 * sch.d0, (8, 300, 2))
    packed = rng.uniform(0, 0.7 * sch.d0, (8, 300, 2))
    assert window_fraction(packed, sch.d0) == 1.0
    assert window_fraction(spread, sch.d0) == pytest.approx((2.5 / 20) ** 2, rel=0.05)
    assert choose_backend(300, batch=8, p=spread, cutoff=sch.d0) == "celllist"
    assert choose_backend(300, batch=8, p=packed, cutoff=sch.d0) == "compiled_allpairs"
    # a larger cutoff makes the spread swarm all-pairs too
    assert choose_backend(300, batch=8, p=spread, cutoff=20 * sch.d0) == "compiled_allpairs"
    field = PairField(sch)
    for p in (spread, packed):
        np.testing.assert_allclose(field.repulsion(p), ALL.repulsion(p, sch), atol=1e-9)


def test_window_fraction_edge_cases() -> None:
    line = np.zeros((1, 1000, 2))
    line[0, :, 0] = 2.5 * np.arange(1000)  # zero extent across: that axis does not prune
    assert window_fraction(line, 14.3) == pytest.approx(2.5 * 14.3 / (2.5 * 999))
    bad = np.zeros((2, 5, 2))
    bad[1, 0, 0] = np.nan
    assert window_fraction(bad, 14.3) == 1.0
    with pytest.raises(ValueError, match="cost model"):
        backend_cost_ms("allpairs", 10)


@pytest.mark.parametrize("v_nonneg", [False, True])
def test_fused_cluster_step_matches_controller(v_nonneg: bool) -> None:
    """The fused form-P kernel (attraction added in the kernel) against the NumPy controller,
    over several samples so the previous-bearing path and the dead-band are exercised."""
    rng = np.random.default_rng(5)
    b, n = 3, 60
    field = PairField(make_schedule("segmented"), backend="allpairs")
    p_o = np.array([3.0, -2.0])
    ctrl = ClusterController(field=field, p_o=p_o, v_nonneg=v_nonneg, force_deadband=1e-3)
    x = np.concatenate([rng.uniform(-20, 20, (b, n, 2)), rng.uniform(-np.pi, np.pi, (b, n, 1))],
                       axis=-1)
    x[0, 0, :2] = p_o  # no repulsion reaches it and no attraction: inside the dead-band
    x[0, 1:, :2] += 40.0
    p, theta = x[..., :2], x[..., 2]  # strided views, as the engine passes them
    state = ctrl.init(p, theta)
    for _ in range(3):
        u, new, sig = ctrl.step(state, 0.0, p, theta)
        f_rep = field.repulsion(p)
        force = np.empty((b, n, 2))
        vw = np.empty((b, n, 2))
        thr, al = np.empty((b, n)), np.empty((b, n))
        act = np.empty((b, n), dtype=np.bool_)
        kernels.cluster_step_p(f_rep, p, p_o, ctrl.k_a, theta, state["theta_r"],
                               state["valid"], ctrl.k, ctrl.k_omega, ctrl.v_max, ctrl.omega_max,
                               ctrl.v_nonneg, ctrl.force_deadband, ctrl.Tc, force, vw, thr, al,
                               act)
        np.testing.assert_array_equal(force, sig["force"])
        np.testing.assert_allclose(vw[..., 0], u[..., 0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(vw[..., 1], u[..., 1], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(thr, new["theta_r"], atol=1e-14)
        np.testing.assert_allclose(al, sig["alpha_r"], atol=1e-12)
        np.testing.assert_array_equal(act, new["valid"])
        assert not act[0, 0] and vw[0, 0, 1] == 0.0
        state = new
        x = x.copy()
        x[..., 2] += 0.05 * u[..., 1]
        p, theta = x[..., :2], x[..., 2]


def test_fused_unicycle_rk4_matches_models() -> None:
    rng = np.random.default_rng(6)
    x = rng.normal(size=(2, 40, 3))
    vw = rng.normal(size=(2, 40, 2))
    dist = 0.1 * rng.normal(size=(2, 40, 2))
    want = x
    for _ in range(4):
        want = rk4_step(unicycle_rhs, want, vw, dist, 0.0125)
    got = np.empty_like(x)
    kernels.unicycle_rk4(x, vw, dist, 0.0125, 4, got)
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
    wide = np.concatenate([vw, np.ones_like(vw)], axis=-1)  # (v, ω) as a strided view
    got_view = np.empty_like(x)
    kernels.unicycle_rk4(x, wide[..., :2], dist, 0.0125, 4, got_view)
    np.testing.assert_array_equal(got_view, got)


@pytest.mark.parametrize("dim", [2, 3])
def test_compiled_double_integrator_rk4_matches_models(dim: int) -> None:
    rng = np.random.default_rng(7)
    x = rng.normal(size=(3, 50, 2 * dim))
    a = rng.normal(size=(3, 50, dim))
    d = 0.1 * rng.normal(size=(3, 50, dim))
    want = x
    for _ in range(4):
        want = rk4_step(double_integrator_rhs, want, a, d, 0.0125)
    got = np.empty_like(x)
    kernels.double_integrator_rk4(x, a + d, 0.0125, 4, got)
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
    big = DoubleIntegrator(dim)  # the plant switches to the kernel from COMPILED_PLANT_UAVS UAVs
    xb = rng.normal(size=(2, COMPILED_PLANT_UAVS, 2 * dim))
    ab, db = rng.normal(size=(2, 2, COMPILED_PLANT_UAVS, dim))
    ref = xb
    for _ in range(4):
        ref = rk4_step(big.rhs, ref, ab, db, 0.0125)
    np.testing.assert_allclose(big.substeps(xb, ab, db, 0.0125, 4), ref, rtol=1e-13, atol=1e-13)


def test_compiled_mission_plant_matches_its_rhs() -> None:
    """The hybrid plant's kernel, members in both stages, against RK4 on ``MissionPlant.rhs``."""
    rng = np.random.default_rng(8)
    b, n = 4, COMPILED_PLANT_UAVS // 2  # B·N above the kernel threshold
    x = rng.normal(size=(b, n, 5))
    u = (rng.normal(size=(b, n, 2)), rng.normal(size=(b, n, 2)), np.array([0, 1, 1, 0]))
    d = 0.1 * rng.normal(size=(b, n, 4))
    plant = MissionPlant()
    want = x
    for _ in range(4):
        want = rk4_step(plant.rhs, want, u, d, 0.0125)
    got = plant.substeps(x, u, d, 0.0125, 4)
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(got[1:3, :, 2:4], x[1:3, :, 2:4])  # cluster: v states held
    np.testing.assert_array_equal(got[[0, 3], :, 4], x[[0, 3], :, 4])  # cruise: θ held


@SETTINGS
@given(cases(max_n=120))
def test_compiled_allpairs_identical(case) -> None:
    """The compiled all-pairs backend (batches of small swarms): the same repulsion, repelling
    sets and minimum distance as NumPy ``allpairs``."""
    p, sch = case
    comp = backends["compiled_allpairs"]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        want = ALL.repulsion(p, sch)
        scale = force_scale(p, sch)
    got = comp.repulsion(p, sch)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    ok = ~np.isnan(want)
    bound = (1e-12 * np.broadcast_to(scale[..., None], want.shape) + 1e-300)[ok]
    assert np.all(np.abs(got - want)[ok] <= bound)
    c_want, m_want = ALL.neighbour_stats(p, sch.d0)
    c_got, m_got = comp.neighbour_stats(p, sch.d0)
    np.testing.assert_array_equal(c_got, c_want)
    mag = np.max(np.abs(p)) if p.size else 1.0
    np.testing.assert_allclose(m_got, m_want, rtol=0, atol=1e-12 * max(mag, 1.0))
    np.testing.assert_array_equal(comp.min_distance(p), ALL.min_distance(p))
