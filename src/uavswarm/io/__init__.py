"""Results on disk: trajectories, the ``--out`` directory rule, marked sections of docs pages."""
