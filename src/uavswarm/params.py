"""The base of every scenario table: pydantic models that forbid unknown keys, NaN and ±inf,
and the coercions of pydantic's lax mode (``true`` for a number, ``"yes"`` for a boolean).
Shared by :mod:`uavswarm.config` and the tables it imports (e.g. :mod:`uavswarm.config.tables`).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationInfo, field_validator

from uavswarm.config.guards import punning_error


class NoPunning(BaseModel):
    """Rejects what pydantic's lax mode would coerce: ``true`` for a number, ``"yes"`` or ``1``
    for a boolean (:func:`uavswarm.config.guards.punning_error`)."""

    @field_validator("*", mode="before")
    @classmethod
    def _no_punning(cls, v: Any, info: ValidationInfo) -> Any:
        f = cls.model_fields.get(info.field_name or "")
        msg = punning_error(v, f.annotation) if f is not None else None
        if msg is not None:
            raise ValueError(msg)
        return v


class Strict(NoPunning):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)
