"""A name → entry table for each pluggable kind: robots, learners, maps, initialisations and
experiments.

Each kind keeps one :class:`Registry`; its entries are added beside their code (a module plus one
``REGISTRY.add(...)`` line), and everything that offers a choice reads the registry: the CLI's
``choices``, :class:`~interrobot.engine.runs.RunSpec` validation, the runner and the report.
No other module spells an entry's name.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Iterator
from typing import Generic, TypeVar

from interrobot.exceptions import InvalidParameterError

T = TypeVar("T")


class Registry(Generic[T]):
    """Named entries of one kind.

    Args:
        kind: What an entry is, for messages ("learner", "initialisation", ...).
        error: Exception class raised for an unknown name (a subclass of
            :class:`~interrobot.exceptions.InterrobotError`).
        fallback: Optional ``name -> entry or None`` for names derived from other registries
            (``transfer-<map>`` for every registered map); derived names are listed by
            ``derived_names``.
    """

    def __init__(
        self,
        kind: str,
        error: type[Exception] = InvalidParameterError,
        fallback: Callable[[str], T | None] | None = None,
        derived_names: Callable[[], list[str]] | None = None,
    ) -> None:
        self.kind = kind
        self._error = error
        self._entries: dict[str, T] = {}
        self._fallback = fallback
        self._derived = derived_names

    def add(self, name: str, entry: T, *, replace: bool = False) -> T:
        """Register ``entry`` under ``name`` and return it (a second entry of the same name is a
        mistake unless ``replace``)."""
        if not isinstance(name, str) or not name:
            raise InvalidParameterError(
                f"a {self.kind} name must be a non-empty string, got {name!r}"
            )
        if name in self._entries and not replace:
            raise InvalidParameterError(f"a {self.kind} named {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def remove(self, name: str) -> None:
        """Unregister ``name`` (tests register toys and take them away again)."""
        self._entries.pop(name, None)

    def get(self, name: str) -> T:
        """The entry of ``name``; an unknown name lists the valid ones."""
        if name in self._entries:
            return self._entries[name]
        if self._fallback is not None and isinstance(name, str):
            entry = self._fallback(name)
            if entry is not None:
                return entry
        raise self._error(
            f"unknown {self.kind} {name!r}; valid {self.kind}s are: {', '.join(self.names())}"
        )

    __getitem__ = get

    def names(self) -> list[str]:
        """Registered names (and derived ones), in registration order."""
        derived = self._derived() if self._derived is not None else []
        return list(dict.fromkeys([*self._entries, *derived]))

    def __contains__(self, name: object) -> bool:
        try:
            self.get(name)  # type: ignore[arg-type]
        except Exception:
            return False
        return True

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def items(self) -> list[tuple[str, T]]:
        return [(n, self.get(n)) for n in self.names()]


#: Modules whose import registers entries beyond the package's own (the studies, a user's
#: plugins): worker processes import them before their first task.
_PLUGIN_MODULES: list[str] = []


def add_plugin_module(name: str) -> None:
    """Record ``name`` (an imported module that registers entries) for worker processes."""
    if name not in _PLUGIN_MODULES:
        _PLUGIN_MODULES.append(name)


def remove_plugin_module(name: str) -> None:
    """Forget ``name`` (a test's toy study, removed again)."""
    if name in _PLUGIN_MODULES:
        _PLUGIN_MODULES.remove(name)


def plugin_modules() -> tuple[str, ...]:
    """The modules recorded by :func:`add_plugin_module`, in order."""
    return tuple(_PLUGIN_MODULES)


def import_plugins(names: Iterable[str]) -> None:
    """Import each named module (a worker's start: its entries get registered there too)."""
    for name in names:
        importlib.import_module(name)
        add_plugin_module(name)
