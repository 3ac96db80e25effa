"""Baseline controllers (docs/theory.md §10) against hand-computed values and the properties
their sources prove: Olfati-Saber (2006) α-lattices, Reynolds boids, the boundary layer of
Slotine & Li and Levant's super-twisting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate
from scipy.sparse.csgraph import connected_components

from uavswarm.config import ConfigError, load_scenario
from uavswarm.control.baselines import (
    BoidsParams,
    OlfatiSaberParams,
    baselines,
    boids_terms,
    clamp_speed,
)
from uavswarm.control.olfati_saber import (
    OlfatiSaberController,
    action_phi,
    adjacency,
    alpha_control,
    bump,
    flocking_potential,
    gamma_control,
    phi_alpha,
    proximity_edges,
    psi_alpha,
    sigma_grad,
    sigma_norm,
    sigma_scalar,
)
from uavswarm.metrics import deviation_energy
from uavswarm.plants import DoubleIntegrator
from uavswarm.reaching import sat, super_twisting
from uavswarm.sim.engine import Disturbance, simulate
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize

D, R = 7.0, 8.4
D_A = (math.sqrt(1 + 0.1 * 49) - 1) / 0.1  # ||7||_σ = 14.28992
R_A = (math.sqrt(1 + 0.1 * 8.4**2) - 1) / 0.1  # ||8.4||_σ = 18.38309


# ------------------------------------------------------------------------- hand values
def test_sigma_norm_and_gradient_by_hand():
    z = np.array([3.0, 4.0])
    # (1/ε)(sqrt(1 + ε·25) - 1) = 10 (sqrt(3.5) - 1)
    assert sigma_norm(z) == pytest.approx(10 * (math.sqrt(3.5) - 1), rel=1e-12)
    assert sigma_norm(z) == pytest.approx(8.708286933869706, rel=1e-12)
    assert sigma_norm(np.zeros(2)) == 0.0
    g = sigma_grad(z)
    np.testing.assert_allclose(g, z / math.sqrt(3.5), rtol=1e-12)
    np.testing.assert_allclose(g, z / (1 + 0.1 * sigma_norm(z)), rtol=1e-12)
    # gradient by central differences
    h = 1e-6
    fd = [(sigma_norm(z + h * e) - sigma_norm(z - h * e)) / (2 * h) for e in np.eye(2)]
    np.testing.assert_allclose(g, fd, rtol=1e-8)
    assert sigma_scalar(7.0) == pytest.approx(D_A, rel=1e-12)
    assert sigma_scalar(8.4) == pytest.approx(R_A, rel=1e-12)
    assert D_A == pytest.approx(14.289916, abs=1e-6)


def test_bump_by_hand():
    zs = np.array([-0.1, 0.0, 0.1, 0.2, 0.4, 0.6, 1.0, 1.2])
    # h = 0.2: 1 on [0, h); ½(1 + cos(π (z-h)/(1-h))) on [h, 1]; 0 elsewhere
    want = [0.0, 1.0, 1.0, 1.0, 0.5 * (1 + math.cos(math.pi / 4)), 0.5, 0.0, 0.0]
    np.testing.assert_allclose(bump(zs, 0.2), want, atol=1e-15)
    assert bump(0.4, 0.2) == pytest.approx(0.8535533905932737)
    # C¹: no jump at h and at 1
    assert bump(0.2 - 1e-9, 0.2) - bump(0.2 + 1e-9, 0.2) < 1e-12
    assert bump(1 - 1e-9, 0.2) < 1e-12


def test_action_function_by_hand():
    # a = b = 5: c = 0 and φ(z) = 5 z / sqrt(1 + z²)
    np.testing.assert_allclose(action_phi(np.array([0.0, 1.0, -1.0])),
                               [0.0, 5 / math.sqrt(2), -5 / math.sqrt(2)], rtol=1e-12)
    # a = 1, b = 4: c = 3/sqrt(16) = 0.75, φ(0) = ½[5·0.75/1.25 - 3] = 0, limits a and -b
    np.testing.assert_allclose(action_phi(np.array([0.0, 1e8, -1e8]), 1.0, 4.0),
                               [0.0, 1.0, -4.0], atol=1e-12)
    # φ_α(0) = ρ_h(0) φ(-d_α) = -5 d_α / sqrt(1 + d_α²)
    assert phi_alpha(0.0, R_A, D_A) == pytest.approx(-5 * D_A / math.sqrt(1 + D_A**2))
    assert phi_alpha(0.0, R_A, D_A) == pytest.approx(-4.987802, abs=1e-6)
    # zero at d_α and from r_α on; repulsive below d_α, attractive in (d_α, r_α)
    assert phi_alpha(D_A, R_A, D_A) == 0.0
    np.testing.assert_array_equal(phi_alpha(np.array([R_A, R_A + 1, 50.0]), R_A, D_A), 0.0)
    z = np.linspace(0.01, D_A - 0.01, 50)
    assert np.all(phi_alpha(z, R_A, D_A) < 0)
    z = np.linspace(D_A + 0.01, R_A - 0.01, 50)
    assert np.all(phi_alpha(z, R_A, D_A) > 0)
    # hand value inside the bump's decay: z = 16, ρ_h(16/r_α) φ(16 - d_α)
    zz = 16.0
    rho = 0.5 * (1 + math.cos(math.pi * (zz / R_A - 0.2) / 0.8))
    want = rho * 5 * (zz - D_A) / math.sqrt(1 + (zz - D_A) ** 2)
    assert phi_alpha(zz, R_A, D_A) == pytest.approx(want, rel=1e-12)


def test_psi_alpha_is_the_integral_of_phi_alpha():
    assert psi_alpha(D_A, R_A, D_A) == pytest.approx(0.0, abs=1e-9)
    quad0 = integrate.quad(lambda s: -phi_alpha(s, R_A, D_A), 0.0, D_A)[0]
    assert psi_alpha(0.0, R_A, D_A) == pytest.approx(quad0, rel=1e-8)
    quad_r = integrate.quad(lambda s: phi_alpha(s, R_A, D_A), D_A, R_A, points=[0.2 * R_A])[0]
    assert psi_alpha(R_A, R_A, D_A) == pytest.approx(quad_r, rel=1e-6)
    # constant beyond r_α, minimum 0 at d_α, derivative φ_α
    assert psi_alpha(40.0, R_A, D_A) == pytest.approx(psi_alpha(R_A, R_A, D_A))
    z = np.linspace(0.0, 30.0, 301)
    assert np.all(psi_alpha(z, R_A, D_A) >= -1e-9)
    zc = np.array([3.0, 10.0, 15.0, 17.0])
    h = 1e-3
    fd = (psi_alpha(zc + h, R_A, D_A) - psi_alpha(zc - h, R_A, D_A)) / (2 * h)
    np.testing.assert_allclose(fd, phi_alpha(zc, R_A, D_A), atol=1e-5)


# ------------------------------------------------------------------------- protocol algebra
def test_alpha_control_two_agents_by_hand():
    c1, c2 = 1.0, 2.0
    for x in (5.0, 7.0, 8.0):
        p = np.array([[[0.0, 0.0], [x, 0.0]]])
        u = alpha_control(p, np.zeros_like(p), c1=c1, c2=c2)
        want = c1 * phi_alpha(sigma_scalar(x), R_A, D_A) * x / math.sqrt(1 + 0.1 * x * x)
        np.testing.assert_allclose(u[0, 0], [want, 0.0], atol=1e-12)
        np.testing.assert_allclose(u[0, 1], -u[0, 0], atol=1e-12)
    assert alpha_control(np.array([[[0.0, 0.0], [5.0, 0.0]]]), np.zeros((1, 2, 2)))[0, 0, 0] < 0
    # consensus: at 1 m the bump is 1 (||1||_σ < h r_α), so u_1 = c1·grad + c2 (v_2 - v_1)
    p = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    v = np.array([[[1.0, 0.0], [0.0, 0.0]]])
    grad = phi_alpha(sigma_scalar(1.0), R_A, D_A) / math.sqrt(1.1)
    np.testing.assert_allclose(alpha_control(p, v, c1=c1, c2=c2)[0, 0], [grad - c2, 0.0],
                               atol=1e-12)
    # out of range (≥ r): nothing
    p = np.array([[[0.0, 0.0], [R, 0.0]]])
    np.testing.assert_array_equal(alpha_control(p, v), 0.0)


def test_alpha_control_is_minus_gradient_plus_laplacian():
    rng = np.random.default_rng(3)
    p = rng.uniform(-10, 10, (2, 8, 2))
    v = rng.normal(size=(2, 8, 2))
    u = alpha_control(p, v, c1=1.0, c2=0.0)
    h = 1e-5
    grad = np.zeros_like(p)
    for i in range(8):
        for k in range(2):
            dp = np.zeros_like(p)
            dp[:, i, k] = h
            grad[:, i, k] = (flocking_potential(p + dp) - flocking_potential(p - dp)) / (2 * h)
    np.testing.assert_allclose(u, -grad, atol=2e-5)
    # consensus part is -L(q) p with the bump adjacency; both parts sum to zero over agents
    cons = alpha_control(p, v, c1=0.0, c2=1.0)
    a = adjacency(p, R)
    lap = np.einsum("bij,bjk->bik", a, v) - a.sum(-1)[..., None] * v
    np.testing.assert_allclose(cons, lap, atol=1e-12)
    np.testing.assert_allclose(alpha_control(p, v).sum(axis=1), 0.0, atol=1e-12)


def test_gamma_control_and_params():
    p = np.array([[[3.0, -4.0]]])
    v = np.array([[[1.0, 2.0]]])
    u = gamma_control(p, v, np.zeros(2), np.zeros(2), c1=0.1, c2=2 * math.sqrt(0.1))
    np.testing.assert_allclose(u[0, 0], [-0.3 - 2 * math.sqrt(0.1), 0.4 - 4 * math.sqrt(0.1)])
    us = gamma_control(p, v, np.zeros(2), np.zeros(2), c1=1.0, c2=0.0, saturated=True)
    np.testing.assert_allclose(us[0, 0], [-3 / math.sqrt(26), 4 / math.sqrt(26)])
    ctrl = baselines["olfati_saber_2"].make(OlfatiSaberParams(c1_alpha=4.0), None, np.zeros(2),
                                            0.01)
    assert ctrl.r == pytest.approx(1.2 * 7) and ctrl.c2_alpha == pytest.approx(4.0)
    assert ctrl.c2_gamma == pytest.approx(2 * math.sqrt(0.1)) and ctrl.gamma
    assert not baselines["olfati_saber_1"].make(OlfatiSaberParams(), None, np.zeros(2), 0.01).gamma
    with pytest.raises(ValueError, match="a <= b"):
        OlfatiSaberParams(a=6.0, b=5.0)


def test_deviation_energy_by_hand():
    # equilateral triangle of side d plus a far agent: exact α-lattice, E = 0
    tri = np.array([[0, 0], [D, 0], [D / 2, D * math.sqrt(3) / 2], [100, 100]])
    assert deviation_energy(tri, D, R) == pytest.approx(0.0, abs=1e-12)
    # three in a row at 6 and 8 m: edges (0,1) and (1,2) only (12 m > r):
    # E = 2·(1² + 1²)/(2 + 1) = 4/3
    row = np.array([[0.0, 0.0], [6.0, 0.0], [14.0, 0.0]])
    assert deviation_energy(row, D, R) == pytest.approx(4 / 3)
    assert proximity_edges(row, R).sum() == 4


# ------------------------------------------------------------------------- flocking runs
def _hex_lattice(rings: int, d: float) -> np.ndarray:
    pts = [[d * (i + 0.5 * j), d * math.sqrt(3) / 2 * j]
           for i in range(-rings, rings + 1) for j in range(-rings, rings + 1)
           if abs(i + j) <= rings]
    return np.array(pts)


def _simulate(ctrl, p0, T, Tc=0.05):
    b, n, dim = p0.shape
    v0 = np.zeros_like(p0)

    def step(cs, t, x):
        return ctrl.step(cs, t, x[..., :dim], x[..., dim:])

    def dmin(p):
        d = np.linalg.norm(p[..., :, None, :] - p[..., None, :, :], axis=-1) + 1e9 * np.eye(n)
        return d.min(axis=(-1, -2))

    return simulate(DoubleIntegrator(dim, n_sub=4), step, ctrl.init(p0, v0),
                    np.concatenate([p0, v0], -1), Tc=Tc, n_steps=round(T / Tc),
                    rngs=[np.random.default_rng(0)] * b, disturbance=Disturbance(),
                    min_distance=dmin, d_s=0.3)


def _edge_lengths(p: np.ndarray, r: float) -> np.ndarray:
    d = np.linalg.norm(p[:, None] - p[None], axis=-1)
    return d[np.triu(proximity_edges(p, r), 1)]


def _n_components(p: np.ndarray, r: float) -> int:
    return connected_components(proximity_edges(p, r))[0]


def _baseline_cfg(name: str, n: int, duration: float, extra: list[str] = ()):
    return load_scenario(preset="paper-cluster", overrides=[
        'stage="baseline"', f'baseline.name="{name}"', f"n_agents={n}",
        f"time.duration={duration}", *extra])


def test_olfati_saber_1_forms_alpha_lattice_from_perturbed_lattice():
    """Algorithm 1: the Hamiltonian H = V(q) + ½Σ|p|² does not increase (Olfati-Saber Thm. 1)
    and a perturbed hexagonal lattice settles into an α-lattice (every edge at d)."""
    rng = np.random.default_rng(1)
    lat = _hex_lattice(2, D)  # 19 agents, 42 edges
    p0 = np.stack([lat + rng.uniform(-0.5, 0.5, lat.shape) for _ in range(2)])
    ctrl = OlfatiSaberController(p_o=np.zeros(2), gamma=False)
    res = _simulate(ctrl, p0, T=30.0)
    p, v = res.x[..., :2], res.x[..., 2:]
    e = deviation_energy(p, D, R)
    assert np.all(e[:, -1] < 1e-3 * e[:, 0])
    assert np.all(e[:, -1] / D**2 < 1e-5)
    ham = flocking_potential(p) + 0.5 * np.sum(v**2, axis=(-1, -2))
    assert np.all(np.diff(ham, axis=1) <= 5e-4 * ham[:, :1])
    assert np.all(ham[:, -1] < ham[:, 0] - 10.0)
    for b in range(2):
        edges = _edge_lengths(p[b, -1], R)
        assert edges.size == 42 and _n_components(p[b, -1], R) == 1
        np.testing.assert_allclose(edges, D, atol=0.02 * D)


def test_olfati_saber_1_regular_fragmentation_from_compact_start():
    """From a random compact start Algorithm 1 generically fragments (Olfati-Saber 2006,
    Sec. VIII): each fragment is still an α-lattice and total momentum is conserved."""
    cfg = _baseline_cfg("olfati_saber_1", 20, 40.0, ["time.record_every=10"])
    run = run_scenario(cfg, [0])
    p, v = run.result.x[0, ..., :2], run.result.x[0, ..., 2:]
    e = deviation_energy(p, D, R)
    assert e[-1] < 1e-2 * e[0]
    edges = _edge_lengths(p[-1], R)
    np.testing.assert_allclose(edges, D, atol=0.02 * D)
    assert _n_components(p[-1], R) > 1  # fragmentation, as the paper predicts
    np.testing.assert_allclose(v.mean(axis=-2), 0.0, atol=1e-9)  # Σ u_i^α = 0
    assert run.result.events["violation_samples"][0] == 0


def test_olfati_saber_2_quasi_lattice_at_the_gamma_agent():
    """Algorithm 2 from a random compact start (paper-cluster, N = 20): a connected quasi
    α-lattice (deviation energy down by > 100x, every edge within 5 % of d), centred on the
    γ-agent at p_O and at rest, without collisions."""
    cfg = _baseline_cfg("olfati_saber_2", 20, 60.0, ["time.record_every=20"])
    run = run_scenario(cfg, [0, 1])
    for b in range(2):
        p, v = run.result.x[b, ..., :2], run.result.x[b, ..., 2:]
        e = deviation_energy(p, D, R)
        assert e[-1] < 1e-2 * e[0] and e[-1] / D**2 < 2e-3
        np.testing.assert_allclose(_edge_lengths(p[-1], R), D, atol=0.05 * D)
        assert _n_components(p[-1], R) == 1
        assert np.linalg.norm(p[-1].mean(axis=0)) < 0.05  # the γ-agent is reached
        assert np.linalg.norm(v[-1], axis=-1).max() < 0.01
    assert np.all(run.result.events["violation_samples"] == 0)
    s = summarize(run)
    assert all(m["collision_samples"] == 0 and m["final_C_bar"] > 0.05 for m in s)


# ------------------------------------------------------------------------- boids
def test_boids_terms_by_hand():
    p = np.array([[[0.0, 0.0], [2.0, 0.0], [20.0, 0.0]]])
    v = np.array([[[1.0, 0.0], [0.0, 1.0], [5.0, 5.0]]])
    tm = boids_terms(p, v, np.array([0.0, 10.0]), r_sep=3.0, r_nb=10.0)
    # agent 0: separation (0-2)/4 = -0.5; its only neighbour is agent 1
    np.testing.assert_allclose(tm["separation"][0, 0], [-0.5, 0.0])
    np.testing.assert_allclose(tm["alignment"][0, 0], [-1.0, 1.0])
    np.testing.assert_allclose(tm["cohesion"][0, 0], [2.0, 0.0])
    np.testing.assert_allclose(tm["goal"][0, 0], [0.0, 10.0])
    # agent 2 is alone: no separation, alignment or cohesion
    for key in ("separation", "alignment", "cohesion"):
        np.testing.assert_array_equal(tm[key][0, 2], 0.0)
    # speed clamp: at v_max no further push along v; turning kept
    a = clamp_speed(np.array([[2.0, 1.0]]), np.array([[5.0, 0.0]]), 5.0, 0.25)
    np.testing.assert_allclose(a, [[0.0, 1.0]])
    a = clamp_speed(np.array([[2.0, 1.0]]), np.array([[1.0, 0.0]]), 5.0, 0.25)
    np.testing.assert_allclose(a, [[2.0, 1.0]])


def test_boids_reach_goal_connected_without_collisions():
    """Separation on: no collisions; cohesion (with the goal term) keeps the r_nb-graph
    connected all the way to the goal 80 m away; speed clamped.  Separation off: collisions."""
    extra = ["initial.center=[80.0, 0.0]", "initial.side=20.0", "time.record_every=10"]
    run = run_scenario(_baseline_cfg("boids", 15, 60.0, extra), [0, 1])
    prm = BoidsParams()
    p, v = run.result.x[..., :2], run.result.x[..., 2:]
    assert np.all(run.result.min_distance > 0.3)
    assert np.all(run.result.events["violation_samples"] == 0)
    for b in range(2):
        assert all(_n_components(p[b, k], prm.r_nb) == 1 for k in range(p.shape[1]))
        assert np.linalg.norm(p[b, -1].mean(axis=0)) < 1.0
    assert np.linalg.norm(v, axis=-1).max() <= 1.01 * prm.v_max
    assert np.linalg.norm(v, axis=-1).max() > 0.9 * prm.v_max  # it did cruise
    off = run_scenario(_baseline_cfg("boids", 15, 60.0, [*extra, "baseline.params.w_sep=0"]),
                       [0])
    assert off.result.events["violation_samples"][0] > 0


# ------------------------------------------------------------------------- sliding modes
def test_super_twisting_finite_time_with_bounded_derivative_disturbance():
    """Levant (1998): for ṡ = u + d with |ḋ| ≤ L, k_2 > L and k_1² ≥ 4L(k_2+L)/(k_2-L),
    s and ṡ reach 0 in finite time; the integral term w converges to -d."""
    L = 1.0
    k2 = 2.0 * L
    k1 = 1.01 * math.sqrt(4 * L * (k2 + L) / (k2 - L))
    dt, T = 4e-4, 6.0
    s = np.array([2.0, -3.0, 0.5, 4.0])
    w = np.zeros_like(s)
    phase = np.array([0.0, 1.0, 2.0, 3.0])
    n = round(T / dt)
    t_axis = np.arange(1, n + 1) * dt
    # |ḋ| ≤ 0.6·1.25 + 0.25 = 1 = L
    dist = (0.6 * np.sin(1.25 * (t_axis - dt)[:, None] + phase)
            + 0.25 * np.sin((t_axis - dt)[:, None] + 2 * phase) + 0.1)
    hist = np.empty((n, s.size))
    w_err = np.empty((n, s.size))
    for k in range(n):
        u, w_dot = super_twisting(s, w=w, k1=k1, k2=k2)
        w_err[k] = w + dist[k]
        s = s + dt * (u + dist[k])
        w = w + dt * w_dot
        hist[k] = s

    def settle(band):  # first time after which |s| stays below band
        outside = np.abs(hist) >= band
        last = np.where(outside.any(axis=0), n - 1 - np.argmax(outside[::-1], axis=0), -1)
        return t_axis[last + 1]

    t3, t5 = settle(1e-3), settle(1e-5)
    assert np.all(t5 < 4.0)
    # finite time: the last two decades cost < 0.1 s in all (the time left from a band shrinks
    # like its square root, by homogeneity); a linear law ṡ = -k s would need ln(100)/k
    assert np.all(t5 - t3 < 0.1)
    tail = t_axis > 4.5
    assert np.abs(hist[tail]).max() < 1e-5  # the discrete-time band is O(dt²)
    assert np.abs(w_err[tail]).max() < 2e-2  # w -> -d: the disturbance is observed


def test_boundary_layer_keeps_s_inside_phi():
    """Slotine & Li: with |d| < ε the layer |s| ≤ Φ is reached in finite time and never left;
    with s = c e + ė the error ends in |e| ≤ Φ/c, |ė| ≤ 2Φ (docs/theory.md §10)."""
    eps, k, phi, c = 1.0, 2.0, 0.05, 1.0
    dt, T = 1e-3, 25.0
    n = round(T / dt)
    e = np.array([3.0, -2.0, 1.0])
    ed = np.array([0.0, 1.0, -2.0])
    phase = np.array([0.0, 2.0, 4.0])
    s_hist = np.empty((n, 3))
    e_hist = np.empty((n, 3))
    ed_hist = np.empty((n, 3))
    for i in range(n):
        t = i * dt
        s = c * e + ed
        d = 0.8 * eps * np.sin(3 * t + phase)  # |d| ≤ 0.8 ε
        a = -c * ed + sat(s, eps=eps, k=k, phi=phi)  # ṡ = R(s) + d
        e, ed = e + dt * ed, ed + dt * (a + d)
        s_hist[i], e_hist[i], ed_hist[i] = s, e, ed
    inside = np.abs(s_hist) <= phi
    first = np.argmax(inside, axis=0)
    assert np.all(inside.any(axis=0))
    s0 = np.abs(s_hist[0])
    # reaching time ≤ (|s_0| - Φ)/(ε - max|d|) (k s only helps)
    assert np.all(first * dt <= (s0 - phi) / (0.2 * eps) + 0.01)
    for j in range(3):
        assert np.all(inside[first[j]:, j])  # once inside, always inside
    tail = slice(round(20.0 / dt), None)
    assert np.abs(e_hist[tail]).max() <= phi / c
    assert np.abs(ed_hist[tail]).max() <= 2 * phi
    # inside the layer ṡ = -(ε/Φ + k) s + d: |s| ≤ max|d|/(ε/Φ + k) < Φ
    assert np.abs(s_hist[tail]).max() <= 0.8 * eps / (eps / phi + k) * 1.01


# ------------------------------------------------------------------------- end-to-end wiring
@pytest.mark.parametrize("name", ["apf", "olfati_saber_1", "olfati_saber_2", "boids"])
def test_every_baseline_runs_through_run_scenario(name):
    extra = ['field.schedule="fixed"'] if name == "apf" else []
    cfg = _baseline_cfg(name, 10, 5.0, extra)
    run = run_scenario(cfg, [0, 1])
    assert run.stage_names == ("baseline",)
    assert run.result.x.shape == (2, 101, 10, 4)
    assert np.all(np.isfinite(run.result.x))
    assert run.result.signals["a_cmd"].shape == (2, 101, 10, 2)
    assert len(summarize(run)) == 2
    assert name in baselines and baselines[name].description


@pytest.mark.parametrize("law", ["sat", "super_twisting"])
def test_smc_baselines_run_as_cruise_laws(law):
    cfg = load_scenario(preset="paper-cruise", overrides=[
        f'cruise.law="{law}"', "n_agents=5", "time.duration=5.0"])
    run = run_scenario(cfg, [0])
    assert np.all(np.isfinite(run.result.signals["s"]))


def test_baseline_params_are_validated_at_the_config_edge():
    with pytest.raises(ConfigError, match="a <= b"):
        _baseline_cfg("olfati_saber_2", 10, 5.0, ["baseline.params.a=6.0"])
    with pytest.raises(ConfigError, match="olfati_saber_2"):
        _baseline_cfg("olfati_saber_2", 10, 5.0, ["baseline.params.c3=1.0"])
    with pytest.raises(ConfigError, match="boids"):
        _baseline_cfg("boids", 10, 5.0, ["baseline.params.v_max=-1.0"])
    cfg = _baseline_cfg("olfati_saber_2", 10, 5.0,
                        ["baseline.params.d=5.0", "baseline.params.a_max=3.0"])
    ctrl = baselines["olfati_saber_2"].make(OlfatiSaberParams(**cfg.baseline.params), None,
                                            np.zeros(2), 0.01)
    assert ctrl.d == 5.0 and ctrl.r == pytest.approx(6.0) and ctrl.a_max == 3.0
