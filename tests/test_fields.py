"""Potential field (docs/theory.md §2): every equation against hand-computed values."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from uavswarm import fields as F

D0 = 14.3


def test_attraction_linear():
    p = np.array([[3.0, 4.0]])
    np.testing.assert_allclose(F.attraction(p, np.zeros(2), 0.01), [[-0.03, -0.04]])
    np.testing.assert_allclose(F.attraction_potential(p, np.zeros(2), 0.01), [0.5 * 0.01 * 25])


def test_khatib_f_values():
    # f(1) = (1 - 1/14.3)/1 = 0.93007; f(0.31) = (1/0.31 - 1/14.3)/0.31² = 32.8
    assert F.khatib_f(1.0, D0) == pytest.approx(1 - 1 / 14.3)
    assert F.khatib_f(0.31, D0) == pytest.approx(32.83, abs=0.01)
    assert F.khatib_f(14.3, D0) == pytest.approx(0.0)
    assert F.khatib_f(15.0, D0) == 0.0


def test_khatib_f_prime_matches_mathmd_stiffness():
    # radial stiffness -f'(d): 46.9 at d = 0.5 and 2.86 at d = 1 (docs/theory.md §3)
    assert -F.khatib_f_prime(0.5, D0) == pytest.approx(46.9, abs=0.05)
    assert -F.khatib_f_prime(1.0, D0) == pytest.approx(2.86, abs=0.005)
    # transverse stiffness -f(d)/d is negative: -15.4 at 0.5, -0.93 at 1
    assert -F.khatib_f(0.5, D0) / 0.5 == pytest.approx(-15.4, abs=0.05)
    d = np.linspace(0.5, 14, 50)
    h = 1e-6
    fd = (F.khatib_f(d + h, D0) - F.khatib_f(d - h, D0)) / (2 * h)
    np.testing.assert_allclose(F.khatib_f_prime(d, D0), fd, rtol=1e-6)


def test_segmented_rule_a_table_matches_mathmd():
    sch = F.segmented()
    etas = [row[2] for row in sch.table()[1:]]
    np.testing.assert_allclose(etas, [0.1608, 0.3007, 0.4406, 0.5804, 0.7203, 0.8601, 1.0],
                               atol=5e-5)
    np.testing.assert_allclose(sch.edges, [0.3, 2.3, 4.3, 6.3, 8.3, 10.3, 12.3, 14.3])
    # safety zone keeps eta0, right-closed segments, zero beyond d0
    assert sch(0.2) == 1.0 and sch(0.3) == 1.0
    assert sch(2.3) == pytest.approx(2.3 / 14.3) and sch(2.30001) == pytest.approx(4.3 / 14.3)
    assert sch(14.31) == 0.0
    # rule A (docs/theory.md §2.1) scales the force at 0.31: 32.8 -> 5.28, at 1: 0.93 -> 0.15
    assert sch(0.31) * F.khatib_f(0.31, D0) == pytest.approx(5.28, abs=0.01)
    assert sch(1.0) * F.khatib_f(1.0, D0) == pytest.approx(0.1496, abs=1e-3)


@pytest.mark.parametrize("rule,expected", [
    ("B", [0.1429, 0.2857, 0.4286, 0.5714, 0.7143, 0.8571, 1.0]),
    ("C", [0.0259, 0.0904, 0.1941, 0.3369, 0.5188, 0.7398, 1.0]),
    ("D", [0.0156, 0.0312, 0.0625, 0.125, 0.25, 0.5, 1.0]),
])
def test_segment_rules_bcd(rule, expected):
    etas = [row[2] for row in F.segmented(rule=rule).table()[1:]]
    np.testing.assert_allclose(etas, expected, atol=6e-5)


def test_user_table_and_continuous_and_fixed():
    sch = F.segmented(table=[(5.0, 0.2), (14.3, 0.9)])
    assert sch(0.1) == 1.0 and sch(3.0) == 0.2 and sch(10.0) == 0.9 and sch(20.0) == 0.0
    c = F.continuous()
    assert c(7.15) == pytest.approx(0.5) and c(14.3) == pytest.approx(1.0) and c(15.0) == 0.0
    f = F.fixed(eta0=2.0)
    assert f(0.5) == 2.0 and f(14.4) == 0.0


def test_schedule_registry_is_extensible():
    name = "test_half"
    if name not in F.schedules:
        F.schedules.register(name, lambda **kw: F.fixed(eta0=0.5, d0=kw.get("d0", D0)))
    assert F.make_schedule(name)(1.0) == 0.5
    with pytest.raises(KeyError, match="available"):
        F.make_schedule("nope")


@pytest.mark.parametrize("sch", [F.fixed(), F.segmented(), F.continuous(),
                                 F.segmented(rule="D")])
def test_psi_is_integral_of_eta_f(sch):
    from scipy.integrate import quad

    for d in [0.2, 0.31, 1.0, 2.3, 3.7, 9.0, 14.0]:
        brk = [e for e in sch.edges if e > d]
        ref = sum(quad(lambda r: float(sch(r) * F.khatib_f(r, D0)), a, b)[0]
                  for a, b in zip([d, *brk[:-1]], brk, strict=True))
        assert F.psi(d, sch) == pytest.approx(ref, rel=1e-9, abs=1e-12)
    assert F.psi(15.0, sch) == 0.0
    # continuous across the jumps of eta
    for e in sch.edges[:-1]:
        assert F.psi(e - 1e-9, sch) == pytest.approx(F.psi(e + 1e-9, sch), rel=1e-6)


def test_psi_fixed_equals_khatib_potential():
    d = np.linspace(0.3, 14.3, 30)
    np.testing.assert_allclose(F.psi(d, F.fixed()), F.khatib_potential_unit(d, D0), rtol=1e-10)


positions = arrays(np.float64, st.tuples(st.integers(2, 8), st.just(2)),
                   elements=st.floats(-20, 20, allow_nan=False))


@settings(max_examples=60, deadline=None)
@given(positions, st.sampled_from(["fixed", "segmented", "continuous"]))
def test_pair_forces_equal_and_opposite(p, name):
    _, d = F.pair_geometry(p)
    if np.min(d) < 1e-3:
        return
    pf = F.pair_repulsion(p, F.make_schedule(name))
    np.testing.assert_allclose(pf, -np.swapaxes(pf, 0, 1), atol=1e-9, rtol=1e-12)
    # the net repulsion sums to zero (Newton's third law)
    np.testing.assert_allclose(F.repulsion(p, F.make_schedule(name)).sum(axis=0), 0.0,
                               atol=1e-8 * (1 + np.abs(pf).max()))


def test_net_force_is_minus_gradient_of_swarm_potential():
    rng = np.random.default_rng(3)
    p = rng.uniform(-6, 6, (1, 7, 2))
    for sch in (F.fixed(), F.continuous(), F.segmented()):
        force = F.net_force(p, np.zeros(2), 0.01, sch)
        g = np.zeros_like(p)
        h = 1e-6
        for i in range(7):
            for a in range(2):
                dp = np.zeros_like(p)
                dp[0, i, a] = h
                g[0, i, a] = (F.swarm_potential(p + dp, np.zeros(2), 0.01, sch)
                              - F.swarm_potential(p - dp, np.zeros(2), 0.01, sch))[0] / (2 * h)
        np.testing.assert_allclose(force, -g, rtol=1e-5, atol=1e-8)


def test_pair_jacobian_matches_finite_difference():
    rng = np.random.default_rng(1)
    p = rng.uniform(-4, 4, (5, 2))
    for sch in (F.fixed(), F.continuous(), F.segmented()):
        diff, d = F.pair_geometry(p)
        jac = F.pair_jacobian(diff, d, sch)
        h = 1e-7
        for i, j in [(0, 1), (2, 4), (3, 1)]:
            for a in range(2):
                dp = np.zeros_like(p)
                dp[i, a] = h
                fp = F.pair_repulsion(p + dp, sch)[i, j]
                fm = F.pair_repulsion(p - dp, sch)[i, j]
                np.testing.assert_allclose(jac[i, j][:, a], (fp - fm) / (2 * h), rtol=1e-5,
                                           atol=1e-9)


def test_apf_acceleration():
    p = np.array([[[1.0, 0.0], [-1.0, 0.0]]])
    v = np.array([[[0.5, 0.0], [0.0, 0.0]]])
    sch = F.fixed()
    a = F.apf_acceleration(p, v, np.zeros(2), 0.01, sch, c=0.4)
    f2 = F.khatib_f(2.0, D0)
    np.testing.assert_allclose(a[0, 0], [-0.01 + f2 - 0.2, 0.0])
    np.testing.assert_allclose(a[0, 1], [0.01 - f2, 0.0])
