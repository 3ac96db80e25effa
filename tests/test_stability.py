"""Proposition 1 analysis core (docs/theory.md §3): Jacobian, linearisation, modes,
participation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from uavswarm import stability as st
from uavswarm.fields import khatib_f, khatib_f_prime, make_schedule
from uavswarm.studies.prop1 import kick_experiment, linear_analysis, outer_inner_ratio

K_A, D0, C = 0.01, 14.3, 0.5
P_O = np.zeros(2)
SCHEDULES = ("fixed", "segmented", "continuous")


def sched(name: str):
    return make_schedule(name, eta0=1.0, d_s=0.3, d0=D0)


def same_spectrum(a, b, atol):
    """Equal multisets of complex numbers, up to ``atol`` (order-free, unlike a sort)."""
    a, b = np.asarray(a, complex), list(np.asarray(b, complex))
    if len(a) != len(b):
        return False
    for x in a:
        j = int(np.argmin(np.abs(np.asarray(b) - x)))
        if abs(b[j] - x) > atol:
            return False
        b.pop(j)
    return True


def clear_config(schedule, n: int = 7, seed: int = 0, side: float = 8.0, clearance=1e-3):
    """A seeded random configuration whose pair distances stay clear of every schedule edge."""
    rng = np.random.default_rng(seed)
    for _ in range(1000):
        p = side * (rng.random((n, 2)) - 0.5)
        if st.edge_clearance(p, schedule) > clearance and np.min(
                np.linalg.norm(p[:, None] - p[None], axis=-1) + 1e3 * np.eye(n)) > 0.5:
            return p
    raise RuntimeError("no clear configuration found")


@pytest.mark.parametrize("name", SCHEDULES)
def test_analytic_jacobian_matches_finite_differences(name):
    sch = sched(name)
    for seed in range(3):
        p = clear_config(sch, seed=seed)
        k = st.stiffness_matrix(p, P_O, K_A, sch)
        fd = st.jacobian_fd(p, P_O, K_A, sch, h=1e-6)
        rel = np.max(np.abs(fd + k)) / np.max(np.abs(k))
        assert rel < 1e-5, (name, seed, rel)
        assert np.allclose(k, k.T, atol=1e-14)


@pytest.mark.parametrize("name", SCHEDULES)
def test_settled_equilibrium(name):
    sch = sched(name)
    rng = np.random.default_rng(1)
    p0 = 12.0 * (rng.random((10, 2)) - 0.5)
    eq = st.settle_equilibrium(p0, P_O, K_A, sch)
    assert eq.residual < 1e-9
    assert eq.is_minimum and eq.n_negative == 0
    # the rigid rotation about p_O is an exact zero mode of K at an equilibrium
    k = st.stiffness_matrix(eq.p, P_O, K_A, sch)
    r = st.rigid_rotation(eq.p, P_O)
    assert np.linalg.norm(k @ r) < 1e-7


def test_pair_stiffness_signs_and_values():
    fixed = sched("fixed")
    # docs/theory.md §3: radial 46.9 / 2.86, transverse -15.4 / -0.93 at d = 0.5 / 1
    assert st.radial_stiffness(np.array([0.5, 1.0]), fixed) == pytest.approx([46.9, 2.86],
                                                                            abs=0.02)
    assert st.transverse_stiffness(np.array([0.5, 1.0]), fixed) == pytest.approx(
        [-15.44, -0.93], abs=0.01)
    d = np.linspace(0.2, D0 - 1e-6, 400)
    for name in SCHEDULES:
        assert np.all(st.transverse_stiffness(d, sched(name)) < 0), name
    assert np.all(st.radial_stiffness(d, fixed) > 0)
    assert np.all(st.transverse_stiffness(np.array([D0 + 1.0]), fixed) == 0)


def test_two_uav_hand_computed_modes():
    r"""Two UAVs at ``p_O ± r e_x`` with a fixed ``η`` (unit mass, damping ``c``).

    Equilibrium (Eq. 9): ``k_a r = η f(2r)``.  With ``d = 2r``, ``κ = -η f'(d) > 0`` and
    ``τ = η f(d)/d > 0``, ``J_12 = -κ e_x e_xᵀ + τ e_y e_yᵀ`` and ``K_11 = K_22 = k_a I - J_12``,
    ``K_12 = K_21 = J_12``.  Split into sums and differences of ``δp_1, δp_2``:

    * centre of mass, ``δp_1 = δp_2``: ``K_11 + K_12 = k_a I`` → ``λ² + cλ + k_a = 0`` on each
      axis (four eigenvalues);
    * radial breathing, ``δp_1 = -δp_2 ∥ e_x``: ``k_a + 2κ`` → ``ω_n = √(k_a + 2κ)``,
      ``λ² + cλ + k_a + 2κ = 0``;
    * transverse anti-phase, ``δp_1 = -δp_2 ∥ e_y``: ``k_a - 2τ``; the equilibrium gives
      ``τ = η f(2r)/(2r) = k_a/2``, so the stiffness is 0: the rigid rotation, ``λ ∈ {0, -c}``.
    """
    fixed = sched("fixed")
    r = brentq(lambda x: K_A * x - khatib_f(2 * x, D0), 0.05, D0 / 2 - 1e-9)
    eq = st.settle_equilibrium(np.array([[1.0, 0.1], [-1.0, -0.1]]), P_O, K_A, fixed)
    assert np.linalg.norm(eq.p, axis=1) == pytest.approx([r, r], rel=1e-9)
    d = 2 * r
    kappa = -khatib_f_prime(d, D0)
    tau = khatib_f(d, D0) / d
    assert tau == pytest.approx(K_A / 2, rel=1e-9)

    c = 0.1

    def roots(k):
        return list(np.roots([1.0, c, k]))

    expected = np.array(roots(K_A) * 2 + roots(K_A + 2 * kappa) + [0.0, -c], dtype=complex)
    lam = st.modes(st.linearize(eq.p, P_O, K_A, fixed, c)).eigenvalues
    assert same_spectrum(lam, expected, 1e-8)
    # natural frequencies sqrt(k_a) (x4) and sqrt(k_a + 2κ) (x2), ζ = c / (2 ω_n)
    md = st.modes_without_rotation(eq.p, P_O, K_A, fixed, c)
    w_b = np.sqrt(K_A + 2 * kappa)
    assert np.sort(md.wn) == pytest.approx([np.sqrt(K_A)] * 4 + [w_b] * 2, rel=1e-7)
    breathing = md.wn > 1.5 * np.sqrt(K_A)
    assert md.zeta[breathing] == pytest.approx([c / (2 * w_b)] * 2, rel=1e-9)
    # the breathing pair is the least damped; by symmetry each UAV carries half of every mode
    assert set(st.least_damped(md, 2, by="zeta")) == set(np.flatnonzero(breathing))
    assert st.participation(md.eigvecs, np.flatnonzero(breathing)) == pytest.approx([0.5, 0.5])


def test_eigenvalues_match_python_control():
    control = pytest.importorskip("control")
    sch = sched("segmented")
    rng = np.random.default_rng(3)
    eq = st.settle_equilibrium(10.0 * (rng.random((8, 2)) - 0.5), P_O, K_A, sch)
    a = st.linearize(eq.p, P_O, K_A, sch, C)
    n_d = eq.p.size
    sys = control.ss(a, st.input_matrix(8), np.hstack([np.eye(n_d), np.zeros((n_d, n_d))]),
                     np.zeros((n_d, n_d)))
    wn_c, zeta_c, poles_c = control.damp(sys, doprint=False)
    md = st.modes(a)
    # pair each python-control pole with our nearest eigenvalue
    idx = np.argmin(np.abs(poles_c[:, None] - md.eigenvalues[None, :]), axis=1)
    assert np.sort(idx).tolist() == list(range(a.shape[0]))
    assert np.allclose(poles_c, md.eigenvalues[idx], atol=1e-10)
    ok = wn_c > 1e-8  # the rigid-rotation pole λ ≈ 0 has an ill-defined ζ
    assert np.allclose(wn_c, md.wn[idx], atol=1e-10)
    assert np.allclose(zeta_c[ok], md.zeta[idx][ok], atol=1e-8)
    assert same_spectrum(control.poles(sys), md.eigenvalues, 1e-10)


def test_rotation_free_modes_are_the_rest_of_the_spectrum():
    sch = sched("fixed")
    rng = np.random.default_rng(5)
    eq = st.settle_equilibrium(10.0 * (rng.random((9, 2)) - 0.5), P_O, K_A, sch)
    full = st.modes(st.linearize(eq.p, P_O, K_A, sch, C)).eigenvalues
    red = st.modes_without_rotation(eq.p, P_O, K_A, sch, C).eigenvalues
    assert same_spectrum(np.concatenate([red, [0.0, -C]]), full, 1e-9)
    assert np.all(full.real < 1e-9)  # a minimum of U: no unstable mode


def test_participation_and_least_damped():
    sch = sched("fixed")
    rng = np.random.default_rng(6)
    eq = st.settle_equilibrium(10.0 * (rng.random((9, 2)) - 0.5), P_O, K_A, sch)
    md = st.modes_without_rotation(eq.p, P_O, K_A, sch, C)
    idx = st.least_damped(md, 4, by="zeta")
    z = md.zeta[idx]
    assert np.all(z <= np.min(np.delete(md.zeta, idx)) + 1e-12)
    part = st.participation(md.eigvecs, idx)
    assert part.shape == (9,) and part.sum() == pytest.approx(1.0) and np.all(part >= 0)
    slow = st.least_damped(md, 2, by="decay")
    assert np.all(md.decay_rate[slow] <= np.min(np.delete(md.decay_rate, slow)) + 1e-12)


def test_expected_kick_amplitude_long_window_matches_closed_form():
    # stiff attraction so every mode decays within the window
    sch = sched("fixed")
    k_a, c = 0.5, 1.0
    rng = np.random.default_rng(2)
    eq = st.settle_equilibrium(4.0 * (rng.random((5, 2)) - 0.5), P_O, k_a, sch)
    t = np.arange(0.0, 400.0, 0.01)
    got = st.expected_kick_amplitude(eq.p, P_O, k_a, sch, c, t) * np.sqrt(t[-1] + 0.01)
    want = st.linear_amplitudes(eq.p, P_O, k_a, sch, c)["kick"]
    assert got == pytest.approx(want, rel=1e-3)


def test_linear_analysis_small_swarm():
    out = linear_analysis({"n_agents": 8}, "segmented", seed=0, n_modes=4)
    assert out["n_unstable"] == 0
    assert out["equilibrium"]["residual"] < 1e-9
    assert out["eigenvalues"].shape == (32,)
    assert out["eig_quadratic_mismatch"] < 1e-9
    rho, _ = out["spearman_participation"]
    assert -1.0 <= rho <= 1.0
    assert out["participation"].sum() == pytest.approx(1.0)


def test_small_seeded_kick_experiment():
    kw = dict(params={"n_agents": 6, "init_side": 8.0}, kick_std=0.002, duration=8.0)
    out = kick_experiment("fixed", [0, 1], **kw)
    for k, amps in out["amp"].items():
        assert all(np.all(np.isfinite(a)) and np.all(a >= 0) for a in amps), k
    assert max(np.max(a) for a in out["amp"]["rms"]) > 0
    assert max(out["linear_rel_err"]) < 0.05  # small kick: the simulation is linear
    assert all(-1 <= r <= 1 for r in out["rho"]["rms"])
    assert out["safety_violations"] == 0
    again = kick_experiment("fixed", [0, 1], **kw)
    assert np.array_equal(again["amp"]["rms"][0], out["amp"]["rms"][0])  # seeded
    assert outer_inner_ratio(np.arange(6.0), np.array([1, 1, 2, 2, 3, 3.0])) == 3.0


def test_collinear_equilibrium_is_a_saddle_and_is_escaped():
    """A line of UAVs through ``p_O`` is an equilibrium (by symmetry L-BFGS stays on it) but a
    saddle of ``U``: the transverse negative stiffness wins there.  The settle escapes it."""
    fixed = sched("fixed")
    p0 = np.column_stack([np.linspace(-2, 2, 3), np.zeros(3)])
    line = st.settle_equilibrium(p0, P_O, K_A, fixed, escape_saddles=0)
    assert line.residual < 1e-12 and not line.is_minimum and line.n_negative == 1
    lam = st.modes(st.linearize(line.p, P_O, K_A, fixed, C)).eigenvalues
    assert np.sum(lam.real > 1e-9) == 1  # one unstable mode of Eq. (13)
    eq = st.settle_equilibrium(p0, P_O, K_A, fixed)
    assert eq.is_minimum and eq.residual < 1e-12 and eq.potential < line.potential
    assert eq.info["saddle_escapes"] >= 1


def test_eigenvalue_check_is_independent_and_can_fail():
    """Defect: the Prop. 1 check compared the same LAPACK call twice (python-control's damp on
    the same A).  The check now forms the eigenvalues from K alone (eigvalsh + the quadratic
    formula); it agrees with eig(A) and flags a wrong A."""
    sch = sched("fixed")
    rng = np.random.default_rng(3)
    eq = st.settle_equilibrium(4.0 * (rng.random((6, 2)) - 0.5), P_O, 0.01, sch)
    k = st.stiffness_matrix(eq.p, P_O, 0.01, sch)
    a = st.linearize(eq.p, P_O, 0.01, sch, 0.5)
    lam = np.linalg.eigvals(a)
    assert st.eigenvalue_mismatch(lam, st.quadratic_eigenvalues(k, 0.5)) < 1e-9
    assert st.eigenvalue_mismatch(lam, st.quadratic_eigenvalues(k, 0.55)) > 1e-3
    bad = a.copy()
    bad[-1, 0] += 0.05  # a corrupted stiffness entry in A
    assert st.eigenvalue_mismatch(np.linalg.eigvals(bad), st.quadratic_eigenvalues(k, 0.5)) > 1e-4
