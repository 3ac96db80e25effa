"""Plants: the vehicles the controllers fly, behind one protocol, in the :data:`plants` registry.

* :mod:`~uavswarm.plants.base` -- the contract (:class:`Plant`, :class:`PlantBase`,
  :class:`Edit`), the registry of :class:`PlantEntry` and :func:`make_plant`;
* :mod:`~uavswarm.plants.point` -- the paper's point-mass plants: ``double_integrator``,
  ``unicycle``, ``mission_hybrid``;
* :mod:`~uavswarm.plants.quadrotor` -- ``quad`` (native rigid body + SE(3) control) and
  ``rotorpy`` (rotorpy's own vehicle, the reference);
* :mod:`~uavswarm.plants.lagged` -- ``lagged``, the cheap proxy fitted to ``quad``.

Importing the package registers the six built-ins.
"""

from uavswarm.plants.base import (
    COMMANDS,
    COMPILED_PLANT_UAVS,
    Edit,
    Plant,
    PlantBase,
    PlantEntry,
    PlantFactory,
    kernel_serves,
    make_plant,
    plants,
    unicycle_actuate,
)
from uavswarm.plants.lagged import LaggedPlant
from uavswarm.plants.point import DoubleIntegrator, MissionPlant, Unicycle, unicycle_velocity
from uavswarm.plants.quadrotor import QuadPlant, RotorpyPlant, VehiclePlant, rotorpy_available

__all__ = ["COMMANDS", "COMPILED_PLANT_UAVS", "DoubleIntegrator", "Edit", "LaggedPlant",
           "MissionPlant", "Plant", "PlantBase", "PlantEntry", "PlantFactory", "QuadPlant",
           "RotorpyPlant", "Unicycle", "VehiclePlant", "kernel_serves", "make_plant", "plants",
           "rotorpy_available", "unicycle_actuate", "unicycle_velocity"]
