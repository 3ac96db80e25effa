"""Reaching laws (docs/theory.md): reaching times, residual bands of the sampled loop."""

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.integrate import solve_ivp

from uavswarm.reaching import (
    LawParams,
    clrco_reaching_bound,
    reaching_laws,
    reaching_time,
    residual_band,
    validate_law,
)

CASES = [
    ("constant", {"eps": 0.7}),
    ("exponential", {"eps": 1.0, "k": 2.0}),
    ("power", {"k": 1.2, "alpha": 0.5}),
    ("clrco", {"eps": 0.5, "k": 2.0, "alpha": 0.5, "delta": 1.0 - 1e-12, "beta": 1.0}),
    ("clrco", {"eps": 0.5, "k": 2.0, "alpha": 0.5, "delta": 0.3, "beta": 1.0}),
    ("clrco", {"eps": 1.0, "k": 2.0, "alpha": 0.5, "delta": 0.3, "beta": 1.0}),
    ("fallaha", {"K": 1.0, "delta": 0.3, "beta": 1.0, "p": 1.0}),
]


def integrate_reaching(name, s0, params):
    law = reaching_laws[name]

    def rhs(t, y):
        return law.fn(y, **params)

    # stop at |s| = 1e-10 |s0|: the time left from there to s = 0 is below 1e-4 of the total for
    # every law here (and a solver cannot cross a non-Lipschitz finite-time surface cleanly)
    tol = 1e-10 * abs(s0)

    def hit(t, y):
        return abs(y[0]) - tol

    hit.terminal = True
    sol = solve_ivp(rhs, (0, 20), [s0], events=hit, rtol=1e-10, atol=1e-14, method="LSODA")
    assert sol.t_events[0].size == 1, "the surface was not reached"
    return sol.t_events[0][0]


@pytest.mark.parametrize("name,params", CASES)
@pytest.mark.parametrize("s0", [3.0, -1.5])
def test_reaching_time_closed_forms(name, params, s0):
    t_num = integrate_reaching(name, s0, params)
    t_cf = reaching_time(name, s0, **params)
    assert t_num == pytest.approx(t_cf, rel=1e-3)


def test_reference_values():
    # exponential formula 1.28247 s; CL-RCO (delta = 1) 2.07043 s
    assert reaching_time("clrco", 3.0, eps=0.5, k=2, alpha=0.5, delta=1.0, beta=1) == (
        pytest.approx(2.07043, abs=1e-5))
    assert clrco_reaching_bound(3.0, eps=0.5, k=2, alpha=0.5) == pytest.approx(2.07043, abs=1e-5)


def test_clrco_exact_below_bound_for_delta_lt_one():
    """Defect: at δ < 1 the reaching time was the δ = 1 bound (+1.4 % ... +19.5 %)."""
    for s0 in (0.1, 1.0, 3.0):
        p = {"eps": 0.5, "k": 2.0, "alpha": 0.5, "delta": 0.3, "beta": 1.0}
        t = integrate_reaching("clrco", s0, p)
        assert reaching_time("clrco", s0, **p) == pytest.approx(t, rel=1e-4)
        assert t < clrco_reaching_bound(s0, **p)
    assert integrate_reaching("clrco", 3.0, p) == pytest.approx(1.921, abs=2e-3)


def euler_tail_amplitude(name, params, T, s0=1.0, n=20000):
    s = s0
    fn = reaching_laws[name].fn
    tail = []
    for k in range(n):
        s = s + T * float(fn(np.array(s), **params))
        if k > n - 200:
            tail.append(abs(s))
    return max(tail)


@pytest.mark.parametrize("T", [0.01, 0.001, 0.05])
def test_discrete_band_exponential(T):
    p = {"eps": 1.0, "k": 2.0}
    assert euler_tail_amplitude("exponential", p, T) == pytest.approx(
        residual_band("exponential", T, **p), rel=0.02)


@pytest.mark.parametrize("T", [0.01, 0.001, 0.05])
def test_discrete_band_clrco(T):
    p = {"eps": 1.0, "k": 2.0, "alpha": 0.5, "delta": 0.3, "beta": 1.0}
    amp = euler_tail_amplitude("clrco", p, T)
    assert amp == pytest.approx(residual_band("clrco", T, **p), rel=0.05)
    # residual chattering elimination: orders of magnitude below the exponential law's band
    assert amp < 0.1 * residual_band("exponential", T, eps=1.0, k=2.0)


def test_elementwise_on_any_shape():
    s = np.linspace(-2, 2, 24).reshape(2, 3, 4)
    for name in ("constant", "exponential", "power", "clrco", "fallaha", "sat"):
        params = reaching_laws[name].params().model_dump()
        r = reaching_laws[name].fn(s, **params)
        assert r.shape == s.shape
        assert np.all(np.sign(r[s != 0]) == -np.sign(s[s != 0]))  # always towards s = 0
    rate, wdot = reaching_laws["super_twisting"].fn(s, w=np.zeros_like(s), k1=1.5, k2=1.1)
    assert rate.shape == s.shape and wdot.shape == s.shape


def test_clrco_hand_values():
    # s = 4: N = 0.3 + 0.7 e^-4; rate = -(1/N) * 2 - 2*4
    n = 0.3 + 0.7 * np.exp(-4.0)
    assert reaching_laws["clrco"].fn(np.array(4.0), eps=1, k=2, alpha=0.5, delta=0.3,
                                     beta=1) == pytest.approx(-2 / n - 8)
    assert reaching_laws["sat"].fn(np.array(0.01), eps=1, k=2, phi=0.05) == pytest.approx(
        -0.2 - 0.02)


@pytest.mark.parametrize("name,bad,field", [
    ("clrco", {"alpha": 1.2}, "alpha"),
    ("clrco", {"delta": 0.0}, "delta"),
    ("exponential", {"eps": -1.0}, "eps"),
    ("power", {"alpha": 1.0}, "alpha"),
    ("sat", {"phi": 0.0}, "phi"),
])
def test_parameter_validation(name, bad, field):
    with pytest.raises(ValidationError) as e:
        validate_law(name, bad)
    assert field in str(e.value)


def test_unknown_parameter_and_law():
    with pytest.raises(ValidationError):
        validate_law("exponential", {"alpha": 0.5})
    with pytest.raises(KeyError, match="available"):
        validate_law("nope", {})


def test_registry_accepts_a_user_law():
    from pydantic import Field

    class TanhParams(LawParams):
        eps: float = Field(1.0, gt=0)

    if "tanh_test" not in reaching_laws:
        @reaching_laws.register("tanh_test", params=TanhParams)
        def tanh_law(s, *, eps):
            return -eps * np.tanh(s)

    assert reaching_laws["tanh_test"](np.array(1.0), eps=2.0) == pytest.approx(-2 * np.tanh(1))


@pytest.mark.parametrize("law,params", [
    ("exponential", {"eps": 1.0, "k": 2.0}),
    ("clrco", {"eps": 1.0, "k": 2.0, "alpha": 0.5, "delta": 0.3, "beta": 1.0})])
def test_band_of_the_simulated_loop(law, params):
    """Defect: the predicted band was the scalar law's Euler map, 5-11 % low for the
    zero-order-hold double-integrator loop at Tc = 0.1.  Engine cruise (one UAV, at rest at
    its reference) against the exact 2-cycle with the sliding slope c, at several Tc."""
    from uavswarm.config import load_scenario
    from uavswarm.sim.mission import run_scenario

    for tc in (0.02, 0.05, 0.1):
        cfg = load_scenario(preset="paper-cruise", overrides=[
            "n_agents=1", f'cruise.law="{law}"', f"time.Tc={tc}", "time.duration=40"])
        run = run_scenario(cfg, seeds=[0])
        s = run.result.signals["s"][0, :, 0, :]
        amp = float(np.max(np.abs(s[-int(5 / tc):])))
        want = residual_band(law, tc, c=cfg.cruise.c, **params)
        assert amp == pytest.approx(want, rel=1e-6), (law, tc)
    # the scalar map's formula is not the loop's (the old prediction)
    assert residual_band(law, 0.1, **params) < 0.96 * residual_band(law, 0.1, c=1.0, **params)
