"""Studies: each subpackage is one study (its experiments, the initialisations and learners
only it uses, its selection commands), and registers them when imported.

:func:`load` imports every study found in this folder — the one place registration happens,
called by the command line (and by tests); the engine and the analysis never import a study.
Deleting a study's folder removes its entries and nothing else (a study that builds on another
says so in its ``__init__``; delete it with the one it builds on).
"""

from __future__ import annotations

import importlib
import pkgutil

from interrobot.registry import add_plugin_module


def load() -> list[str]:
    """Import every study package in this folder (sorted by name; a study imports the one it
    builds on itself) and record it as a plugin module, so worker processes import it too."""
    names = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.ispkg:
            name = f"{__name__}.{info.name}"
            importlib.import_module(name)
            add_plugin_module(name)
            names.append(name)
    return names
