"""Quadrotor plants (issue 11): the compiled equations against rotorpy's own, the adapters, the
``quad``-vs-``rotorpy`` agreement of whole missions, step-size independence and the CLI."""

import json

import numpy as np
import pytest
import xarray as xr

from uavswarm.config import load_scenario
from uavswarm.plants.quadrotor import QuadPlant, rotorpy_available
from uavswarm.sim.mission import run_scenario
from uavswarm.sim.summary import summarize
from uavswarm.vehicles import adapters
from uavswarm.vehicles import dynamics as qd
from uavswarm.vehicles import params as vp

needs_rotorpy = pytest.mark.skipif(
    not rotorpy_available(), reason="rotorpy not installed: pip install 'uavswarm[quad]' "
    "(rotorpy==3.0.0) to run the reference checks")

AGREE_POS = 1e-5  # m; measured 5.8e-8 over the 60 s mission (docs/realism.md)
AGREE_VEL = 1e-5  # m/s; measured 1.5e-7
AGREE_REL = 1e-5  # relative, every summary metric; measured 3.7e-7 (max_altitude_error)


def random_state(rng, v: vp.Vehicle) -> dict:
    q = rng.normal(size=4)
    return {"x": rng.normal(size=3), "v": 3 * rng.normal(size=3), "q": q / np.linalg.norm(q),
            "w": rng.normal(size=3), "wind": rng.normal(size=3),
            "rotor_speeds": v.hover_speed * (1 + 0.2 * rng.normal(size=4))}


@needs_rotorpy
@pytest.mark.parametrize("name", vp.VEHICLES)
def test_equations_and_controller_are_rotorpys(name):
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.vehicles.multirotor import Multirotor

    v = vp.vehicle(name)
    P = vp.pack(v)
    mr, ctl = Multirotor(v.params), SE3Control(v.params)
    rng = np.random.default_rng(1)
    for _ in range(20):
        st = random_state(rng, v)
        cmd = v.hover_speed * (1 + 0.2 * rng.normal(size=4))
        want = mr._s_dot_fn(0.0, Multirotor._pack_state(st), cmd)
        s = np.concatenate([st["x"], st["v"], st["q"], st["w"], st["rotor_speeds"]])
        got = np.empty(17)
        qd.body_rhs(s, cmd, st["wind"], np.zeros(3), P, got)
        want = np.concatenate([want[:13], want[16:]])
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * np.abs(want).max())
        ref = {"x": rng.normal(size=3), "x_dot": rng.normal(size=3),
               "x_ddot": rng.normal(size=3), "yaw": rng.uniform(-3, 3), "yaw_dot": rng.normal()}
        mine = np.empty(4)
        qd.se3_command(s, np.concatenate([ref["x"], ref["x_dot"], ref["x_ddot"],
                                          [ref["yaw"], ref["yaw_dot"]]]), P, mine)
        np.testing.assert_allclose(mine, ctl.update(0.0, st, ref)["cmd_motor_speeds"],
                                   rtol=1e-9)


@needs_rotorpy
@pytest.mark.parametrize("name", vp.VEHICLES)
def test_parameter_copy_is_rotorpys(name):
    import importlib

    theirs = importlib.import_module(vp._MODULES[name]).quad_params
    mine = vp._COPY[name]
    for k, val in mine.items():
        if k == "rotor_pos":
            for r in val:
                np.testing.assert_allclose(val[r], theirs[k][r])
        else:
            np.testing.assert_allclose(val, theirs[k], err_msg=k)


def test_cluster_flat_output_is_consistent():
    """``ẋ_r`` is the derivative of ``x_r`` and ``ẍ_r`` that of ``ẋ_r``; ``ω → 0`` is smooth."""
    rng = np.random.default_rng(2)
    p, th = rng.normal(size=(4, 2)), rng.uniform(-3, 3, 4)
    sp, om = rng.normal(size=4), np.array([0.7, -1.2, 1e-12, 0.0])
    h = 1e-6
    for tau in (0.0, 0.02, 0.04):
        f0 = adapters.cluster_flat_output(p, th, sp, om, tau, 5.0)
        f1 = adapters.cluster_flat_output(p, th, sp, om, tau + h, 5.0)
        np.testing.assert_allclose((f1[:, 0:2] - f0[:, 0:2]) / h, f0[:, 3:5], atol=1e-5)
        np.testing.assert_allclose((f1[:, 3:5] - f0[:, 3:5]) / h, f0[:, 6:8], atol=1e-5)
        np.testing.assert_allclose(f0[:, 2], 5.0)
    a = adapters.cluster_flat_output(p, th, sp, np.full(4, 1e-7), 0.05, 0.0)
    b = adapters.cluster_flat_output(p, th, sp, np.zeros(4), 0.05, 0.0)
    np.testing.assert_allclose(a, b, atol=1e-7)


def _pair(duration: float, n: int, plants=("quad", "rotorpy"), extra=()):
    out = {}
    for pl in plants:
        cfg = load_scenario(preset="paper-mission", overrides=[
            f"plant.name={pl}", f"n_agents={n}", f"time.duration={duration}", *extra])
        run = run_scenario(cfg)
        out[pl] = (run, summarize(run)[0])
    return out


def assert_agree(a, b) -> None:
    (ra, sa), (rb, sb) = a, b
    xa, xb = ra.result.x, rb.result.x
    assert np.abs(xa[..., :2] - xb[..., :2]).max() < AGREE_POS
    assert np.abs(xa[..., 2:4] - xb[..., 2:4]).max() < AGREE_VEL
    assert np.abs(xa[..., 5] - xb[..., 5]).max() < AGREE_POS
    for k in sa:
        assert np.isfinite(sa[k]) == np.isfinite(sb[k]), k
        if np.isfinite(sa[k]):
            assert abs(sa[k] - sb[k]) <= AGREE_REL * max(abs(sb[k]), 1e-3), (k, sa[k], sb[k])


@needs_rotorpy
def test_quad_agrees_with_rotorpy_short():
    """3 s of the paper mission, 3 UAVs (the cruise stage's start: largest tilts)."""
    r = _pair(3.0, 3)
    assert_agree(r["quad"], r["rotorpy"])


@needs_rotorpy
@pytest.mark.slow
def test_quad_agrees_with_rotorpy_60s():
    """60 s of the paper mission, 5 UAVs: cruise, hand-off at ~19 s and clustering."""
    r = _pair(60.0, 5)
    assert np.isfinite(r["quad"][1]["switch_time"])
    assert_agree(r["quad"], r["rotorpy"])


def test_quad_does_not_depend_on_the_rk4_step():
    """The RK4 substeps per inner step are a numerical choice: 2 vs 8 agree to 1e-6."""
    r = _pair(25.0, 4, plants=("quad",), extra=["plant.params.n_rk4=2"])["quad"]
    r8 = _pair(25.0, 4, plants=("quad",), extra=["plant.params.n_rk4=8"])["quad"]
    assert np.abs(r[0].result.x[..., :4] - r8[0].result.x[..., :4]).max() < 1e-6


def test_lagged_transition_is_exact():
    """The lagged plant's step equals the ODE solution (fine RK4) over one inner step."""
    from uavswarm.plants.lagged import lagged_transition

    tau, c, dt = 0.18, 0.25, 0.01
    phi, gu, ge = lagged_transition(tau, c, dt)
    y, u, e = np.array([1.0, -2.0, 0.5]), 3.0, 0.4
    z = y.copy()
    h = dt / 1000
    f = lambda z: np.array([z[1], z[2] - c * z[1] + e, (u - z[2]) / tau])  # noqa: E731
    for _ in range(1000):
        k1 = f(z)
        k2 = f(z + h / 2 * k1)
        k3 = f(z + h / 2 * k2)
        k4 = f(z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(phi @ y + gu * u + ge * e, z, rtol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("name", vp.VEHICLES)
def test_lagged_fit_is_the_stored_one(name):
    from uavswarm.plants.lagged import LAGGED_FIT, fit_lagged

    tau, c_d, rms = fit_lagged(name)
    np.testing.assert_allclose((tau, c_d), LAGGED_FIT[name], rtol=1e-3)
    assert rms < 0.05


def test_plant_input_errors():
    from uavswarm.config import ConfigError

    # checked at load, against the plant's parameter model (before any run or sweep)
    with pytest.raises(ConfigError, match=r"plant\.params\.vehicle = 'blimp': unknown vehicle"):
        load_scenario(preset="paper-mission", overrides=[
            "plant.name=quad", "plant.params.vehicle='blimp'", "n_agents=2"])
    with pytest.raises(ConfigError, match=r"plant\.params\.z_0: not a parameter of plant "
                       r"'lagged' \(allowed: vehicle, z0,"):
        load_scenario(preset="paper-mission", overrides=[
            "plant.name=lagged", "plant.params.z_0=3", "n_agents=2"])


def test_quad_plant_takes_the_stage_command():
    p = QuadPlant()
    assert p.command == "hybrid" and p.n_d == 4
    c = p.for_command("acceleration")
    assert c.command == "acceleration" and c.n_d == 2 and c.radius == p.radius


@pytest.mark.parametrize("plant,duration", [("quad", 22.0), ("lagged", 22.0),
                                            pytest.param("rotorpy", 0.5, marks=needs_rotorpy)])
def test_cli_run_writes_the_extras(tmp_path, plant, duration):
    """``uavswarm run --preset paper-mission --set plant.name=...`` writes the extras (past the
    hand-off at ~19 s for quad and lagged; rotorpy's full run is in docs/realism.md)."""
    from tests.test_cli import cli_inprocess

    res = cli_inprocess("run", "--preset", "paper-mission", "--set", f"plant.name={plant}",
                        "--set", "n_agents=5", "--set", f"time.duration={duration}",
                        "--out", str(tmp_path), "--quiet", "--no-plots")
    assert res.returncode == 0, res.stderr
    m = json.loads((tmp_path / "metrics.json").read_text())
    for k in ("min_distance_3d", "collision_samples_3d", "motor_saturated_fraction", "max_tilt"):
        assert m[k] is not None, k
    with xr.open_dataset(tmp_path / "trajectory.nc", engine="h5netcdf") as ds:
        want = {"tilt", "motor_saturated", "nn_distance_3d"}
        if plant != "lagged":
            want |= {"altitude", "body_rates", "rotor_speeds"}
        assert want <= set(ds.data_vars)
        assert ds.attrs["plant"] == plant
        if plant != "lagged":
            assert ds["rotor_speeds"].shape[-1] == 4
            assert ds["altitude"].attrs["units"] == "m"


@pytest.mark.slow
def test_realism_study_tiny(tmp_path):
    """``uavswarm.studies.realism`` end to end on a tiny case: files, tables, verdicts."""
    from uavswarm.studies import realism

    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "results.md").write_text("# Results\n\nbody\n")
    realism.main(["--out", str(tmp_path), "--seeds", "2", "--n-agents", "3",
                  "--cruise-duration", "6", "--docs", str(docs)])
    md = (tmp_path / "realism.md").read_text()
    assert "claim 1: verdict" in md and "claim 4: verdict" in md
    page = (docs / "results.md").read_text()
    assert page.startswith("# Results\n\nbody\n") and "<!-- realism:end -->" in page
    s = json.loads((tmp_path / "realism.json").read_text())
    assert set(s["options"]) == set(realism.OPTIONS)
    assert s["claim4"]["quad"]["collision_free"]["n"] == 2
    assert (tmp_path / "realism-signals.png").stat().st_size > 0


def _fake_study(tv: float, band: float, verdict: str) -> dict:
    ci = lambda m: {"mean": m, "lo": 0.9 * m, "hi": 1.1 * m}  # noqa: E731
    c1 = {"tv_ratio": ci(tv), "band_ratio": ci(band), "rotor_tv_ratio": ci(tv),
          "reached_exp": 3, "reached_clrco": 5, "n": 5, "verdict": verdict}
    return {"claim1": {"mission_hybrid": c1, "quad": c1},
            "claim4": {"mission_hybrid": {"verdict": "holds"}, "quad": {"verdict": verdict}},
            "drag": {"drag_at_v_cruise": 2.0, "reaching_eps": 1.0}}


def test_realism_sentences_follow_the_numbers():
    """The realism section's directions and verdicts are read off the study: the opposite
    effect flips the sentence."""
    from uavswarm.studies.realism import words

    good = words(_fake_study(0.05, 0.5, "holds"))
    bad = words(_fake_study(20.0, 3.0, "does not hold"))
    assert "CL-RCO cuts the total variation of the command (0.05×" in good
    assert "CL-RCO raises the total variation of the command (20×" in bad
    assert "cuts the band" in good and "raises the band" in bad
    assert "claim 4 holds on the point mass and does not hold on the quadrotor" in bad
    assert "in 3 of 5 seeds, CL-RCO in 5" in good


def test_rate_limited_handoff_slews_the_speed_command():
    """``cluster.v_rate_max``: from the switch on, the speed command moves at most
    ``v_rate_max · T_c`` per sample, starting near the UAVs' speed at the switch."""
    cfg = load_scenario(preset="paper-mission", overrides=[
        "n_agents=3", "time.duration=24", "cluster.v_rate_max=1.0"])
    run = run_scenario(cfg)
    v = run.result.signals["v_cmd"][0]
    k = np.flatnonzero(np.isfinite(v[:, 0]))
    assert k.size > 10
    assert np.max(np.abs(np.diff(v[k], axis=0))) <= 1.0 * cfg.time.Tc + 1e-12
    speed = np.linalg.norm(run.result.x[0, k[0], :, 2:4], axis=-1)  # at the switch
    assert np.all(np.abs(v[k[0]] - speed) <= 1.0 * cfg.time.Tc + 1e-9)


def test_tracking_error_governor_speed():
    from uavswarm.control.cruise import governor_speed

    assert governor_speed(10.0, np.ones((2, 3, 2)), 0.0) == 10.0
    e = np.array([[[3.0, 4.0]]])
    np.testing.assert_allclose(governor_speed(10.0, e, 5.0), [[[5.0]]])
