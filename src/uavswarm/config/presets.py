"""The built-in scenarios ``uavswarm run --preset NAME`` starts from (raw tables, validated by
:func:`uavswarm.config.load.load_scenario` like a file)."""

from __future__ import annotations

from typing import Any

PRESETS: dict[str, dict[str, Any]] = {
    "paper-mission": {
        "name": "paper-mission",
        "description": "the paper's setting: N = 20 from a 60 m square 150 m away; cruise with "
                       "CL-RCO, then cluster with segmented coefficients (rule A)",
        "stage": "mission",
        # 150 s: the clustering stage settles with time constant ~1/(k k_a) = 20 s; at 100 s
        # the post-settling window would still hold the final approach
        "time": {"duration": 150.0},
    },
    "paper-cruise": {
        "name": "paper-cruise",
        "description": "the paper's cruise stage alone (double integrators, CL-RCO)",
        "stage": "cruise",
        "time": {"duration": 60.0},
    },
    "paper-cluster": {
        "name": "paper-cluster",
        "description": "the paper's clustering stage alone: unicycles from a 30 m square "
                       "around p_O",
        "stage": "cluster",
        "initial": {"center": [0.0, 0.0], "side": 30.0, "speed": 0.0, "heading": "random"},
        "time": {"duration": 60.0},
    },
}


