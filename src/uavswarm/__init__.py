"""uavswarm: simulate and control UAV swarms that cruise to a target and cluster there without
oscillating -- the method of Li, Fu, Gao & Li, "Control of UAV Swarms to Cruise and Cluster While
Considering Rhythmless Coupled Oscillation", Drones 2025, 9(4), 271, with the classical
alternatives to compare it against.

Layers (docs/architecture.md): core math (fields, reaching, models, control, metrics,
stability) -> engine (engine, neighbors) -> edges (config, mission, io, summary, viz, cli).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("uavswarm")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
