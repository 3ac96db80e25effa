"""``python -m uavswarm``: the ``uavswarm`` command."""

from uavswarm.cli import main

main()
