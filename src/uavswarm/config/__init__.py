"""Scenario configuration at the edge: the schema (:mod:`.schema`), TOML loading with ``--set``
overrides and one-line errors (:mod:`.load`), the presets (:mod:`.presets`), the sensing and
fault tables (:mod:`.tables`), the input guards (:mod:`.guards`) and plug-in loading
(:mod:`.plugins`).  Validation happens here, once: the core trusts its inputs.
"""

from uavswarm.config.load import (
    apply_overrides,
    build_scenario,
    deep_update,
    first_error,
    format_validation_error,
    load_scenario,
    parse_override,
    parse_toml_text,
    read_toml,
    schema_rows,
)
from uavswarm.config.presets import PRESETS
from uavswarm.config.schema import (
    MAX_LENGTH,
    DisturbanceConfig,
    FieldConfig,
    GustConfig,
    InitialConfig,
    MetricsConfig,
    OutputConfig,
    PlantConfig,
    RLConfig,
    Scenario,
    TimeConfig,
    scenario_model,
)
from uavswarm.control.apf import ApfConfig
from uavswarm.control.baselines import BaselineConfig
from uavswarm.control.cluster import ClusterConfig
from uavswarm.control.cruise import CruiseConfig
from uavswarm.errors import ConfigError
from uavswarm.stages import MissionConfig

__all__ = [
    "MAX_LENGTH", "PRESETS", "ApfConfig", "BaselineConfig", "ClusterConfig", "ConfigError",
    "CruiseConfig", "DisturbanceConfig", "FieldConfig", "GustConfig", "InitialConfig",
    "MetricsConfig", "MissionConfig", "OutputConfig", "PlantConfig", "RLConfig", "Scenario",
    "TimeConfig", "apply_overrides", "build_scenario", "deep_update", "first_error",
    "format_validation_error", "load_scenario", "parse_override", "parse_toml_text",
    "read_toml", "scenario_model", "schema_rows",
]
