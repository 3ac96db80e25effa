"""uavswarm: simulate and control UAV swarms that cruise to a target and cluster there without
oscillating -- the method of Li, Fu, Gao & Li, "Control of UAV Swarms to Cruise and Cluster While
Considering Rhythmless Coupled Oscillation", Drones 2025, 9(4), 271, with the classical
alternatives to compare it against.

Layers (docs/architecture.md): core (fields, reaching, models, plants, pairs, control,
metrics, stability; numba kernels beneath) -> engine (engine) -> edges (config, mission,
plugins, io, summary, viz, cli).  No core module imports the engine or an edge module.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("uavswarm")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
