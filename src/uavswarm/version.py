"""The installed version of uavswarm (``0.0.0+unknown`` in a source tree without installation)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("uavswarm")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
