"""Parameter models: the base of every scenario table and of every registered entry's own
parameters (reaching laws, baselines, plants, stages).

:class:`Strict` is a pydantic model that forbids unknown keys, NaN and ±inf, and the coercions
of pydantic's lax mode (``true`` for a number, ``"yes"`` for a boolean).  :func:`resolve_params`
validates a free parameter table (``cruise.law_params``, ``baseline.params``, ``plant.params``)
against the model its registry entry declares, with one-line errors that name the key.
"""

from __future__ import annotations

import math
import types
import typing
from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError, ValidationInfo, field_validator

from uavswarm.errors import shorten


def leaf_types(ann: Any) -> set[type]:
    """Scalar types an annotation accepts (through unions, lists, tuples, dicts, Literal)."""
    origin = typing.get_origin(ann)
    if origin is typing.Annotated:
        return leaf_types(typing.get_args(ann)[0])
    if origin is typing.Literal:
        return {type(a) for a in typing.get_args(ann)}
    if origin in (typing.Union, types.UnionType, list, tuple, dict):
        out: set[type] = set()
        args = typing.get_args(ann)
        for a in args[1:] if origin is dict else args:  # a dict's values, not its keys
            if a is not Ellipsis:
                out |= leaf_types(a)
        return out
    return {ann} if isinstance(ann, type) else {object}


def punning_error(value: Any, annotation: Any) -> str | None:
    """Why ``value`` is the wrong kind for ``annotation`` although pydantic's lax mode would
    coerce it: a boolean for a number, or a non-boolean for a boolean; else ``None``."""
    leaves = leaf_types(annotation)
    if object in leaves or Any in leaves:
        return None
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, list | tuple):
            stack.extend(v)
            continue
        if isinstance(v, dict):
            stack.extend(v.values())
            continue
        numeric = bool(leaves & {int, float}) and not leaves & {bool, str}
        if isinstance(v, bool) and numeric:
            return "a boolean, not a number; give a number"
        if isinstance(v, str) and numeric:
            try:
                float(v)
            except ValueError:
                return "not a valid number"
            return "a number in quotes (text); give it without quotes"
        if leaves == {bool} and not isinstance(v, bool):
            return "not a boolean; give true or false"
    return None


class NoPunning(BaseModel):
    """Rejects what pydantic's lax mode would coerce: ``true`` for a number, ``"yes"`` or ``1``
    for a boolean (:func:`punning_error`)."""

    @field_validator("*", mode="before")
    @classmethod
    def _no_punning(cls, v: Any, info: ValidationInfo) -> Any:
        f = cls.model_fields.get(info.field_name or "")
        msg = punning_error(v, f.annotation) if f is not None else None
        if msg is not None:
            raise ValueError(msg)
        return v


class Strict(NoPunning):
    """A scenario table: unknown keys, NaN and ±inf refused, no type punning."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)


def params_error(model: type[BaseModel], raw: Mapping[str, Any]) -> str | None:
    """The first raw parameter of a registered entry that is the wrong kind
    (:func:`punning_error`), as ``"name = value: why"``."""
    for name, v in raw.items():
        f = model.model_fields.get(name)
        msg = punning_error(v, f.annotation) if f is not None else None
        if msg is not None:
            return f"{name} = {shorten(v)}: {msg}"
    return None


def nonfinite_error(params: BaseModel) -> str | None:
    """The first parameter of ``params`` that is NaN or ±inf, unless it is ``+inf`` where the
    default is ``+inf`` ("no limit")."""
    for name, f in type(params).model_fields.items():
        v = getattr(params, name)
        if isinstance(v, float) and not math.isfinite(v) and not (v == f.default == math.inf):
            return f"{name} = {v}: must be a finite number"
    return None


def lower_first(msg: str) -> str:
    """pydantic's message with a lower-case first letter (it follows a colon)."""
    return msg[:1].lower() + msg[1:] if msg else msg


def resolve_params(model: type[BaseModel], raw: Mapping[str, Any], prefix: str, owner: str
                   ) -> BaseModel:
    """``model(**raw)``, or a ``ValueError`` of one line naming the key: ``prefix.key``
    (``prefix`` e.g. ``"law_params"``), and the entry it belongs to (``owner``, e.g.
    ``"law 'clrco'"``); an unknown key lists the allowed ones."""
    bad = params_error(model, raw)
    if bad is not None:
        raise ValueError(f"{prefix}.{bad} ({owner})")
    try:
        resolved = model(**raw)
    except ValidationError as e:
        err = e.errors()[0]
        name = ".".join(str(x) for x in err["loc"])
        if err["type"] == "extra_forbidden":
            allowed = ", ".join(model.model_fields) or "none"
            raise ValueError(f"{prefix}.{name}: not a parameter of {owner} (allowed: {allowed})"
                             ) from None
        msg = err["msg"].removeprefix("Value error, ")
        raise ValueError(f"{prefix}.{name} = {shorten(err.get('input'))}: "
                         f"{lower_first(msg)} ({owner})") from None
    bad = nonfinite_error(resolved)
    if bad is not None:
        raise ValueError(f"{prefix}.{bad} ({owner})")
    return resolved
