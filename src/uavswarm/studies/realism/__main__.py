"""``python -m uavswarm.studies.realism``: :func:`uavswarm.studies.realism.main`."""

from uavswarm.studies.realism import main

main()
