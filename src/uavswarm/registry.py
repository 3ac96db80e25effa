"""The one named registry of the package: reaching laws, schedules, baselines, plants, stages,
neighbour backends, metrics and summary entries are all :class:`Registry` instances.

``@registry.register("name")`` (or ``registry.register("name", entry)``) adds an entry;
``registry["name"]`` looks it up and raises a ``KeyError`` that lists what is available.  A
registry built with ``make`` stores ``make(name, obj, **meta)`` for a registered ``obj`` (e.g.
a reaching law wraps its function with its parameter model) and the decorator returns ``obj``
itself, so a decorated function stays a plain function.

A name is taken once; registering it again is refused, except for a *re-registration*: the
module that registered it executed again (``importlib.reload``, Dask's ``Client.upload_file``,
which imports a shipped plug-in and then reloads it), see :class:`Registry`."""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from types import FrameType
from typing import Any, Generic, TypeVar

T = TypeVar("T")

Origin = tuple[str, ...]
"""Where a registered object comes from (see :func:`origin_of`)."""


@dataclass(frozen=True)
class Caller:
    """The module whose code called :meth:`Registry.register`, and the ``__spec__`` object of
    that execution of it (a fresh one each time the module is imported or reloaded; ``None``
    for a script or code run without a spec)."""

    module: str
    spec: object


def calling_module() -> Caller:
    """The first frame outside this module: the module whose code registers an entry."""
    frame: FrameType | None = inspect.currentframe()
    while frame is not None and frame.f_globals.get("__name__") == __name__:
        frame = frame.f_back
    if frame is None:  # pragma: no cover - always called from outside
        return Caller("?", None)
    return Caller(str(frame.f_globals.get("__name__", "?")), frame.f_globals.get("__spec__"))


def origin_of(obj: Any, caller: Caller) -> Origin:
    """What a registration of ``obj`` by ``caller`` is a registration of.

    * a function or class defined at a module's top level (or in a class): its defining module
      and qualified name, ``("def", __module__, __qualname__)``, whoever registers it;
    * anything else (an instance such as ``Baseline(...)``, a ``functools.partial``, a closure
      whose qualified name holds ``<locals>``): its type (for a closure its qualified name)
      and the registering module, ``("by", module, qualname, caller.module)``."""
    if inspect.isfunction(obj) or inspect.isclass(obj) or inspect.isbuiltin(obj):
        module = str(getattr(obj, "__module__", "?"))
        qualname = str(getattr(obj, "__qualname__", getattr(obj, "__name__", "?")))
        if "<locals>" not in qualname:
            return ("def", module, qualname)
        return ("by", module, qualname, caller.module)
    cls = type(obj)
    return ("by", cls.__module__, cls.__qualname__, caller.module)


@dataclass(frozen=True)
class Registration:
    """One entry's registered object (before ``make``), its :func:`origin_of` and caller."""

    obj: Any
    origin: Origin
    caller: Caller

    def renews(self, old: Registration) -> bool:
        """Whether this registration is ``old`` made again by a re-executed module: the same
        origin, and either a new object with the same qualified name (a top-level function or
        class re-created by the re-execution) or a new execution (another ``__spec__``) of
        the module that registered ``old`` (for an instance, a partial, a closure, or an object
        that module registers but did not create)."""
        if self.origin != old.origin:
            return False
        again = (self.caller.module == old.caller.module and self.caller.spec is not None
                 and self.caller.spec is not old.caller.spec)
        if self.obj is old.obj or self.origin[0] == "by":
            return again
        return True


class Registry(Generic[T]):
    """Mapping from a name to an entry, with a decorator to add entries.

    Registering under a taken name raises ``ValueError`` (``"<kind> 'name' is already
    registered"``), except for a re-registration (:meth:`Registration.renews`), which replaces
    the entry silently:

    * a top-level function or class with the same ``__module__`` and ``__qualname__`` as the
      registered one, but another object: the module was executed again and re-created it;
    * an instance (``Baseline(...)``, a ``Stage``), a ``partial`` or a closure of the same type
      (or closure qualified name) registered by the same module, in a new execution of it;
    * the very object already registered (an alias of another module's entry), registered by
      the same module in a new execution of it.

    The very object registered again otherwise (a second call, not a re-import) is refused."""

    def __init__(self, kind: str, make: Callable[..., T] | None = None) -> None:
        self.kind = kind
        self.make = make
        self._entries: dict[str, T] = {}
        self._registrations: dict[str, Registration] = {}

    def register(self, name: str, entry: Any = None, **meta: Any) -> Any:
        """Register ``entry`` under ``name``; used as a decorator when ``entry`` is None.
        ``meta`` goes to the registry's ``make`` (an error without one)."""
        if meta and self.make is None:
            raise TypeError(f"{self.kind} registry takes no options ({', '.join(meta)})")
        caller = calling_module()
        if entry is not None:
            self._add(name, entry, meta, caller)
            return entry

        def deco(obj: Any) -> Any:
            self._add(name, obj, meta, caller)
            return obj

        return deco

    def _add(self, name: str, obj: Any, meta: dict[str, Any], caller: Caller) -> None:
        new = Registration(obj, origin_of(obj, caller), caller)
        old = self._registrations.get(name)
        if old is not None and not new.renews(old):
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = self.make(name, obj, **meta) if self.make is not None else obj
        self._registrations[name] = new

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
