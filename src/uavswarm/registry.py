"""The one named registry of the package: reaching laws, schedules, baselines, plants, stages,
neighbour backends, metrics and summary entries are all :class:`Registry` instances.

``@registry.register("name")`` (or ``registry.register("name", entry)``) adds an entry;
``registry["name"]`` looks it up and raises a ``KeyError`` that lists what is available.  A
registry built with ``make`` stores ``make(name, obj, **meta)`` for a registered ``obj`` (e.g.
a reaching law wraps its function with its parameter model) and the decorator returns ``obj``
itself, so a decorated function stays a plain function."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any, Generic, TypeVar

T = TypeVar("T")


class Registry(Generic[T]):
    """Mapping from a name to an entry, with a decorator to add entries."""

    def __init__(self, kind: str, make: Callable[..., T] | None = None) -> None:
        self.kind = kind
        self.make = make
        self._entries: dict[str, T] = {}

    def register(self, name: str, entry: Any = None, **meta: Any) -> Any:
        """Register ``entry`` under ``name``; used as a decorator when ``entry`` is None.
        ``meta`` goes to the registry's ``make`` (an error without one)."""
        if meta and self.make is None:
            raise TypeError(f"{self.kind} registry takes no options ({', '.join(meta)})")
        if entry is not None:
            self._add(name, entry, meta)
            return entry

        def deco(obj: Any) -> Any:
            self._add(name, obj, meta)
            return obj

        return deco

    def _add(self, name: str, obj: Any, meta: dict[str, Any]) -> None:
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = self.make(name, obj, **meta) if self.make is not None else obj

    def __getitem__(self, name: str) -> T:
        try:
            return self._entries[name]
        except KeyError:
            raise KeyError(
                f"unknown {self.kind} {name!r}; available: {', '.join(sorted(self._entries))}"
            ) from None

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def names(self) -> list[str]:
        return sorted(self._entries)

    def items(self) -> list[tuple[str, T]]:
        """``(name, entry)`` in registration order."""
        return list(self._entries.items())
