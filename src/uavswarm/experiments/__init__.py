"""Experiments that test the paper's claims (issue 4); each returns plain dicts of numbers.

* :mod:`uavswarm.experiments.prop1` -- Proposition 1 (Eqs. 7-16): linear analysis of the settled
  second-order APF swarm and the settle-kick-measure simulation.
"""
