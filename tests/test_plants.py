"""The plant protocol, the plants registry and the ``[plant]`` scenario table."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from uavswarm.config import ConfigError, load_scenario
from uavswarm.plants import DoubleIntegrator, Edit, MissionPlant, Plant, Unicycle, plants
from uavswarm.sim.mission import plant_of, run_scenario

SHORT = ["time.duration=2.0", "n_agents=6", "initial.side=20"]


def test_builtins_satisfy_the_protocol_and_are_registered():
    for name, cls in (("double_integrator", DoubleIntegrator), ("unicycle", Unicycle),
                      ("mission_hybrid", MissionPlant)):
        plant = plants[name](dim=2, n_sub=4)
        assert isinstance(plant, cls) and isinstance(plant, Plant)
        x = plant.init({"p": np.ones((2, 3, 2)), "v": np.full((2, 3, 2), 0.5),
                        "theta": np.zeros((2, 3))})
        assert x.shape == (2, 3, plant.n_x)
        np.testing.assert_array_equal(plant.positions(x), 1.0)


def test_auto_plant_is_the_stage_default():
    for preset, cls in (("paper-cruise", DoubleIntegrator), ("paper-cluster", Unicycle),
                        ("paper-mission", MissionPlant)):
        assert type(plant_of(load_scenario(preset=preset))) is cls


def test_edits_go_through_the_plant():
    di = DoubleIntegrator(2)
    x = np.zeros((2, 3, 4))
    y = di.apply_edit(x, Edit(dp=np.array([1.0, 0.0]), dv=np.array([0.0, 2.0]), agents=(1,),
                              members=np.array([False, True])))
    assert y[1, 1, 0] == 1.0 and y[1, 1, 3] == 2.0 and np.count_nonzero(y) == 2
    assert np.count_nonzero(x) == 0  # a copy
    uni = Unicycle()
    xu = uni.apply_edit(np.zeros((1, 2, 3)), Edit(dv=np.array([1.0, 1.0]),
                                                   heading=np.full((1, 2), 0.3)))
    np.testing.assert_array_equal(xu[..., 2], 0.3)  # dv ignored: no velocity state
    np.testing.assert_array_equal(xu[..., :2], 0.0)


@dataclass(frozen=True)
class _Damped(DoubleIntegrator):
    """A double integrator with linear damping ``v̇ = a - c v + d`` (test plant)."""

    c: float = 1.0
    name: str = "test_damped"


    def rhs(self, x, u, d):
        return np.concatenate([x[..., self.dim:], u + d - self.c * x[..., self.dim:]], axis=-1)


if "test_damped" not in plants:
    plants.register("test_damped", _Damped)


def test_scenario_picks_a_registered_plant_by_name():
    base = load_scenario(preset="paper-cruise", overrides=SHORT)
    damped = load_scenario(preset="paper-cruise",
                           overrides=[*SHORT, 'plant.name="test_damped"', "plant.params.c=3.0"])
    run_d = run_scenario(damped)
    assert isinstance(run_d.plant, _Damped) and run_d.plant.c == 3.0
    run_b = run_scenario(base)
    assert not np.allclose(run_d.result.x[:, -1], run_b.result.x[:, -1])
    # the same plant passed in directly gives the same run
    direct = run_scenario(base, plant=_Damped(2, 4, c=3.0))
    np.testing.assert_array_equal(direct.result.x, run_d.result.x)


def test_plant_errors_are_one_line_config_errors():
    with pytest.raises(ConfigError, match=r"plant\.name.*unknown plant; allowed: auto"):
        load_scenario(preset="paper-cruise", overrides=['plant.name="nope"'])
    cfg = load_scenario(preset="paper-cruise", overrides=['plant.name="unicycle"'])
    with pytest.raises(ConfigError, match=r"takes unicycle commands.*gives acceleration"):
        plant_of(cfg)
    # a plant's params are checked against its model when the scenario is loaded
    with pytest.raises(ConfigError, match=r"plant\.params\.bogus: not a parameter of plant "
                       r"'double_integrator' \(allowed: none\)"):
        load_scenario(preset="paper-cruise", overrides=["plant.params.bogus=1"])
    with pytest.raises(ConfigError, match=r"plant\.params\.inner_rate = -1: .*greater than 0"):
        load_scenario(preset="paper-cruise", overrides=['plant.name="quad"',
                                                        "plant.params.inner_rate=-1"])
