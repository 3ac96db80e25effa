"""The vectorised cell-list path (issue 17): ``PairField(backend="celllist")`` on 2-D swarms
(:func:`uavswarm.kernels.field_2d`) against the NumPy all-pairs reference -- forces to summation
rounding, the minimum distance of the same pass exactly -- bit-reproducible at any thread count;
the one-pass-per-sample cache; and the float32 option's error, including pairs whose float32
distance lands in the neighbouring segment of the discontinuous schedule."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given

from test_neighbors import KINDS, SETTINGS, cases, force_scale, layout
from uavswarm.fields import khatib_weight, make_schedule
from uavswarm.pairs import PairField, backends

ALL = backends["allpairs"]


def _check_against_allpairs(p: np.ndarray, sch, backend: str) -> None:
    field = PairField(sch, backend=backend)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        want = ALL.repulsion(p, sch)
        scale = force_scale(p, sch)
        want_min = ALL.min_distance(p)
    got = field.repulsion(p)
    got_min = field.min_distance(p)
    np.testing.assert_array_equal(np.isnan(got), np.isnan(want))
    ok = ~np.isnan(want)
    err = np.abs(got - want)[ok]
    bound = (1e-12 * np.broadcast_to(scale[..., None], want.shape) + 1e-300)[ok]
    assert np.all(err <= bound), float(np.max(err / bound))
    np.testing.assert_array_equal(got_min, want_min)  # exact: the same d, min of sqrt


@pytest.mark.parametrize("backend", ["celllist", "compiled_allpairs"])
@pytest.mark.parametrize("kind", KINDS)
def test_vector_path_matches_allpairs(backend, kind) -> None:
    """Every layout of the property tests (random, clustered, near-coincident, huge extent,
    lattices at the edges), the paper's segmented schedule and a fixed one, batches of 2."""
    rng = np.random.default_rng(KINDS.index(kind))
    for sch in (make_schedule("segmented"), make_schedule("fixed")):
        n = 300 if backend == "celllist" else 40
        _check_against_allpairs(layout(kind, rng, 2, n, 2, sch.d0), sch, backend)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["celllist", "compiled_allpairs"])
@SETTINGS
@given(case=cases(max_n=400))
def test_vector_path_matches_allpairs_property(backend, case) -> None:
    p, sch = case
    if backend == "compiled_allpairs":
        p = p[..., :60, :]  # all pairs: small swarms
    _check_against_allpairs(p, sch, backend)


def test_vector_path_is_used_and_thread_count_free() -> None:
    sch = make_schedule("segmented")
    rng = np.random.default_rng(3)
    p = rng.uniform(0, 150, (2, 3000, 2))
    field = PairField(sch, backend="celllist")
    assert field.sample(p) is not None  # 2-D, 8 edges: the vectorised kernel
    threads = numba.get_num_threads()
    out = []
    for t in sorted({1, threads}):
        numba.set_num_threads(t)
        out.append((PairField(sch, backend="celllist").repulsion(p),
                    PairField(sch, backend="celllist").min_distance(p)))
    numba.set_num_threads(threads)
    for f, m in out[1:]:
        np.testing.assert_array_equal(f, out[0][0])
        np.testing.assert_array_equal(m, out[0][1])


def test_sample_cache_never_stale() -> None:
    sch = make_schedule("segmented")
    p = np.random.default_rng(4).uniform(0, 60, (1, 400, 2))
    field = PairField(sch, backend="celllist")
    f1 = field.repulsion(p)
    assert field.sample(p) is field.sample(p.copy())  # equal contents: one pass
    p[0, 0] += 1.0  # changed in place: recomputed
    np.testing.assert_allclose(field.repulsion(p), ALL.repulsion(p, sch), rtol=0,
                               atol=1e-12 * np.abs(f1).max())
    assert field.min_distance(p)[0] == ALL.min_distance(p)[0]
    far = np.array([[[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]]])  # no pair within d0
    assert field.min_distance(far)[0] == 100.0  # computed by the exact search instead


def test_precision_is_checked() -> None:
    with pytest.raises(ValueError, match="precision"):
        PairField(make_schedule("fixed"), precision="float16")


def test_float32_error() -> None:
    """float32: forces within 1e-4 of the float64 force scale, except where a pair's distance
    lies within float32 rounding of a segment edge: there the pair may take the neighbouring
    segment's η, an error of at most that jump's pair force."""
    sch = make_schedule("segmented")
    rng = np.random.default_rng(5)
    p = rng.uniform(0, 200, (1, 4000, 2))
    # pairs straddling every edge by ±1e-7 m (below float32 resolution at 200 m)
    for k, e in enumerate(sch.edges[:-1]):
        for s, sign in enumerate((-1.0, 1.0)):
            base = np.array([250.0 + 20.0 * k, 250.0 + 20.0 * s])
            other = base + np.array([e + sign * 1e-7, 0.0])
            p = np.concatenate([p, [[base, other]]], axis=1)
    f64 = PairField(sch, backend="celllist").repulsion(p)
    f32 = PairField(sch, backend="celllist", precision="float32").repulsion(p)
    err = np.linalg.norm(f32 - f64, axis=-1)[0]
    scale = force_scale(p, sch)[0]
    jump = np.max(np.abs(np.diff(sch.a))) * np.max(
        khatib_weight(sch.edges[:-1], make_schedule("fixed", eta0=1.0)) * sch.edges[:-1])
    assert np.all(err <= 1e-4 * scale + jump), float(np.max(err - 1e-4 * scale))
    smooth = err[:4000]
    assert np.median(smooth / scale[:4000]) < 1e-5
    m64 = PairField(sch, backend="celllist").min_distance(p)
    m32 = PairField(sch, backend="celllist", precision="float32").min_distance(p)
    assert abs(m32[0] - m64[0]) <= 1e-4 * max(m64[0], 1.0)
