"""``python -m uavswarm.cli``: the ``uavswarm`` command."""

from uavswarm.cli import main

main()
