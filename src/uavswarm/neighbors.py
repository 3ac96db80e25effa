"""Former name of :mod:`uavswarm.pairs` (the pair interactions moved into the core); kept so
code written against it still imports."""

from uavswarm.pairs import *  # noqa: F403
from uavswarm.pairs import __all__  # noqa: F401
