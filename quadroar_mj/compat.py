"""Names kept at their old homes for one release: a module lists what moved where, and its ``__getattr__``
resolves an old name with a DeprecationWarning that says the new home."""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Mapping


def moved(module: str, names: Mapping[str, str]) -> Callable[[str], object]:
    """A module ``__getattr__`` for the names (name -> the module that has it now) that left `module`."""

    def __getattr__(name: str):
        if name in names:
            warnings.warn(f"{module}.{name} moved to {names[name]}", DeprecationWarning, 2)
            return getattr(importlib.import_module(names[name]), name)
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__
