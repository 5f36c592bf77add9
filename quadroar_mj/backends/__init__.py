"""The backends, one module each behind the contract of ``base.Backend``, and their registry.

A new backend is a module here and one line in REGISTRY; the command line's choices, the scenario and
sweep readers' messages and the environments' checks are built from it.
"""

from __future__ import annotations

import types

from .analytic import Analytic
from .base import Backend, Event, Outcome, RunError
from .mujoco import MuJoCo

#: The backends by name, in the order of preference: the default in free space is the first, in a scene
#: with walls the first that has contact, for Brownian dynamics the first that runs it.
REGISTRY: types.MappingProxyType[str, Backend] = types.MappingProxyType(
    {backend.name: backend for backend in (Analytic(), MuJoCo())}
)
NAMES: tuple[str, ...] = tuple(REGISTRY)

__all__ = ["REGISTRY", "NAMES", "Backend", "Event", "Outcome", "RunError", "get", "default_for"]


def get(name: str) -> Backend:
    """The backend of that name; ValueError naming the choices otherwise."""
    if not isinstance(name, str) or name not in REGISTRY:
        raise ValueError(f"unknown backend {name!r}; expected one of {', '.join(NAMES)}")
    return REGISTRY[name]


def default_for(scn) -> str:
    """The first backend in free space; in a scene with walls the first that has contact; for Brownian
    dynamics (thermal noise, an external force) the first that runs it."""
    if scn.brownian:
        return next(name for name, backend in REGISTRY.items() if backend.brownian)
    if scn.has_walls:
        return next(name for name, backend in REGISTRY.items() if backend.contact)
    return NAMES[0]
