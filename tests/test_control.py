"""Cruise and cluster controllers: equations by hand, Lyapunov properties in closed loop."""

import numpy as np
import pytest

from uavswarm.config import load_scenario
from uavswarm.control.cluster import (
    angle_law,
    bearing_rate_analytic,
    centroid_lumped_force,
    net_force_rate,
    velocity_law_p,
)
from uavswarm.control.cruise import (
    equilibrium_reference,
    governor_acceleration,
    heading_signals,
    lyapunov_s,
    paper_input,
    sliding_variable,
    smc_acceleration,
    wrap,
)
from uavswarm.fields import fixed, net_force, segmented, swarm_potential
from uavswarm.sim.mission import run_scenario, schedule_of


def test_cruise_equations_by_hand():
    p_o = np.zeros(2)
    f_rep = np.array([[[0.02, -0.01]]])
    np.testing.assert_allclose(equilibrium_reference(p_o, f_rep, 0.01), [[[2.0, -1.0]]])
    # governor: small error -> linear filter omega_f^2 e - 2 zeta omega_f v
    a = governor_acceleration(np.array([[[1.0, 0.0]]]), np.zeros((1, 1, 2)),
                              np.array([[[0.1, 0.0]]]), 0.5, 1.0, 10.0)
    np.testing.assert_allclose(a, [[[0.25 * 1.0 - 1.0 * 0.1, 0.0]]])
    # large error -> speed limited to v_cruise
    a = governor_acceleration(np.array([[[1000.0, 0.0]]]), np.zeros((1, 1, 2)),
                              np.zeros((1, 1, 2)), 0.5, 1.0, 10.0)
    np.testing.assert_allclose(a, [[[1.0 * 10.0, 0.0]]])
    s = sliding_variable(np.array([2.0]), np.array([-0.5]), 1.5)
    assert s[0] == pytest.approx(2.5)
    assert smc_acceleration(np.array([0.1]), np.array([-0.5]), 1.5, np.array([-1.0]))[0] == (
        pytest.approx(0.1 + 0.75 - 1.0))
    u = paper_input(np.array([1.0, 0.0]), np.array([2.0, 0.0]), p_o, 0.01,
                    np.array([0.05, 0.0]))
    np.testing.assert_allclose(u, [1.0 + 0.02 - 0.05, 0.0])
    assert lyapunov_s(np.ones((1, 3, 2)))[0] == pytest.approx(3.0)
    th, th_d, e = heading_signals(np.array([[1.0, 1.0]]), np.array([[1.0, 0.0]]), p_o)
    assert th[0] == 0.0 and th_d[0] == pytest.approx(-3 * np.pi / 4)
    assert e[0] == pytest.approx(-3 * np.pi / 4)
    assert wrap(np.array([3 * np.pi]))[0] == pytest.approx(np.pi)
    assert wrap(np.array([-np.pi]))[0] == pytest.approx(np.pi)


def test_cluster_equations_by_hand():
    force = np.array([[3.0, 4.0]])
    assert velocity_law_p(force, np.array([0.0]), 2.0)[0] == pytest.approx(6.0)
    assert velocity_law_p(force, np.array([np.pi / 2]), 2.0)[0] == pytest.approx(8.0)
    assert angle_law(np.array([0.5]), np.array([0.1]), 2.0)[0] == pytest.approx(1.1)
    # theta_r rate of a force rotating at 1 rad/s
    assert bearing_rate_analytic(np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]]))[0] == 1.0
    # centroid-lumped form: one neighbour at the centroid gives the exact pair force
    p = np.array([[[0.0, 0.0], [2.0, 0.0]]])
    sch = fixed()
    lumped = centroid_lumped_force(p, np.zeros(2), 0.01, np.array([[1, 1]]),
                                   p[:, ::-1], sch, 0.3)
    np.testing.assert_allclose(lumped, net_force(p, np.zeros(2), 0.01, sch), rtol=1e-12)


def test_force_rate_matches_finite_difference():
    rng = np.random.default_rng(2)
    p = rng.uniform(-3, 3, (1, 6, 2))
    pdot = rng.normal(size=(1, 6, 2))
    for sch in (fixed(), segmented()):
        h = 1e-7
        fd = (net_force(p + h * pdot, np.zeros(2), 0.01, sch)
              - net_force(p - h * pdot, np.zeros(2), 0.01, sch)) / (2 * h)
        np.testing.assert_allclose(net_force_rate(p, pdot, 0.01, sch), fd, rtol=1e-5,
                                   atol=1e-9)


def test_cruise_lyapunov_decreases_outside_the_band():
    """V = ½ Σ sᵀs falls at every control sample while max|s| is above the residual band."""
    cfg = load_scenario(preset="paper-cruise", overrides=["time.duration=10"])
    run = run_scenario(cfg, seeds=[0, 1, 2])
    V = run.result.signals["V"]
    s = run.result.signals["s"]
    band = 0.05  # >> the CL-RCO residual band (7e-4 at Tc = 0.05)
    outside = np.abs(s).max(axis=(-1, -2))[:, :-1] > band
    dV = np.diff(V, axis=1)
    assert outside.sum() > 20
    assert np.all(dV[outside] < 0)
    # and the reaching phase ends: |s| is inside the band at the end
    assert np.abs(s[:, -1]).max() < band


@pytest.mark.parametrize("form", ["P"])
@pytest.mark.parametrize("schedule", ["segmented", "fixed", "continuous"])
def test_cluster_potential_non_increasing_form_p(form, schedule):
    """U = Σ ½k_a ρ² + Σ_{i<j} ψ_η(d_ij) never increases under form P (Eq. 52)."""
    cfg = load_scenario(preset="paper-cluster", overrides=[
        f'cluster.form="{form}"', f'field.schedule="{schedule}"', "time.duration=30"])
    run = run_scenario(cfg, seeds=[0, 1])
    p = run.result.x[..., :2]
    U = swarm_potential(p, np.zeros(2), cfg.field.k_a, schedule_of(cfg))
    dU = np.diff(U, axis=1)
    assert np.all(dU <= 1e-12 * np.abs(U[:, :-1]))
    assert np.all(U[:, -1] < 0.5 * U[:, 0])


@pytest.mark.parametrize("form", ["centroid", "G"])
def test_other_cluster_forms_run(form):
    cfg = load_scenario(preset="paper-cluster", overrides=[f'cluster.form="{form}"',
                                                            "time.duration=10"])
    run = run_scenario(cfg)
    assert np.all(np.isfinite(run.result.x))


def test_deadband_holds_heading_when_settled():
    cfg = load_scenario(preset="paper-cluster", overrides=["time.duration=60"])
    run = run_scenario(cfg)
    force = run.result.signals["force"][0, -1]
    omega = run.result.signals["omega_cmd"][0, -1]
    small = np.linalg.norm(force, axis=-1) < cfg.cluster.force_deadband
    assert small.any()
    assert np.all(omega[small] == 0.0)


def test_variant_c2_and_3d_cruise_run():
    cfg = load_scenario(preset="paper-cruise", overrides=['cruise.variant="C2"',
                                                           "time.duration=30"])
    run = run_scenario(cfg)
    assert np.linalg.norm(run.result.x[0, -1, :, :2], axis=-1).max() < 20
    cfg3 = load_scenario(preset="paper-cruise", overrides=[
        "dim=3", "initial.center=[150.0, 0.0, 20.0]", "field.p_o=[0.0, 0.0, 0.0]",
        "time.duration=40"])
    run3 = run_scenario(cfg3)
    assert run3.result.x.shape[-1] == 6
    assert np.linalg.norm(run3.result.x[0, -1, :, :3], axis=-1).max() < 15
