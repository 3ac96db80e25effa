"""Realistic quadrotor plants: rigid body + rotors + drag under a geometric SE(3) controller.

* :mod:`~uavswarm.vehicles.params` -- the Crazyflie 2.0 and AscTec Hummingbird parameter
  sets (read from rotorpy when it is installed, a copy otherwise);
* :mod:`~uavswarm.vehicles.dynamics` -- compiled equations of motion and SE(3) controller,
  batch over UAVs (the ``quad`` plant's core);
* :mod:`~uavswarm.vehicles.adapters` -- the swarm stages' commands as flat outputs;
* :mod:`~uavswarm.vehicles.plants` -- the ``quad``, ``rotorpy`` and ``lagged`` plants.
"""
