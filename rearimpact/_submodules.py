"""Submodules of a package imported on first attribute access (PEP 562).

A package whose ``__init__`` sets ``__getattr__ = submodule_getattr(__name__)`` lets
``import rearimpact; rearimpact.analysis.filters.cfc_filter`` work as when the package
imported its modules eagerly, while ``import rearimpact`` itself stays cheap.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from types import ModuleType


def submodule_getattr(package: str) -> Callable[[str], ModuleType]:
    """Return a module ``__getattr__`` that imports ``package``'s submodule ``name``."""

    def __getattr__(name: str) -> ModuleType:
        if not name.startswith("_") and importlib.util.find_spec(f"{package}.{name}"):
            return importlib.import_module(f"{package}.{name}")
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
