"""``uavswarm figures``' entry points (the pipeline lives in :mod:`uavswarm.results`)."""

from uavswarm.results.common import Profile, sweep_toml
from uavswarm.results.pipeline import run_all, write_docs
from uavswarm.results.report import render_results
from uavswarm.results.verdicts import THRESHOLDS, verdicts

__all__ = ["THRESHOLDS", "Profile", "render_results", "run_all", "sweep_toml", "verdicts",
           "write_docs"]
