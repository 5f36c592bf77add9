"""Fluid models, one module each behind the contract of ``base.FluidModel``, and their registry.

MODELS maps a scenario's ``fluid.model`` to its class; ``check`` and ``make`` read what each class says of
itself (where it applies, whether it takes fluid.resolution, how it is made from a scenario), so a new
model is a module here and one line in MODELS. ``fidelity`` (how far each model is from Stokes flow) is
imported on its own.
"""

from __future__ import annotations

import types

from .. import checks
from ..checks import ParameterError
from .base import Bounds, FluidModel
from .disk_walls import DiskWalls
from .free_space import FreeSpace
from .oseen import Oseen
from .plane_walls import PlaneWalls, WallModel
from .stokes import Stokes

#: The models a scenario's ``fluid.model`` can name, in the order of the docs' table.
MODELS: types.MappingProxyType[str, type[FluidModel]] = types.MappingProxyType(
    {cls.name: cls for cls in (FreeSpace, PlaneWalls, DiskWalls, Oseen, Stokes)}
)
#: The models for unbounded fluid only (scene: free), and those that need walls (built from MODELS).
UNBOUNDED = tuple(name for name, cls in MODELS.items() if cls.applies is Bounds.FREE)
BOUNDED = tuple(name for name, cls in MODELS.items() if cls.applies is Bounds.WALLS)

__all__ = [
    "BOUNDED",
    "MODELS",
    "UNBOUNDED",
    "Bounds",
    "DiskWalls",
    "FluidModel",
    "FreeSpace",
    "Oseen",
    "PlaneWalls",
    "Stokes",
    "WallModel",
    "check",
    "check_spacing",
    "make",
]


def check(name, resolution=None, *, bounded: bool) -> None:
    """The rules of a scenario's fluid section, in one place (make and the scenario call it): a model of
    MODELS, applied where it applies (near walls, in unbounded fluid), and fluid.resolution for a model
    that takes one. Raises ParameterError naming fluid.model or fluid.resolution."""
    cls = MODELS[checks.choice("fluid.model", name, MODELS)]
    if cls.applies is Bounds.WALLS and not bounded:
        raise ParameterError(
            "fluid.model", f"{name} needs a scene with walls: a named scene with walls, or walls given in YAML"
        )
    if cls.applies is Bounds.FREE and bounded:
        raise ParameterError(
            "fluid.model", f"{name} is for unbounded fluid so far: scene: free (or fluid.model: {BOUNDED[0]})"
        )
    if resolution is not None:
        if not cls.takes_resolution:
            takers = " or ".join(n for n, c in MODELS.items() if c.takes_resolution)
            raise ParameterError("fluid.resolution", f"is a setting of fluid.model {takers}, not of {name}")
        cls.check_resolution(resolution)


def check_spacing(name, swimmer, stroke: tuple[float, float], resolution=None, *, bounded: bool) -> None:
    """The model's accuracy for the swimmer's closest disks over a stroke range (lo, hi): the two disks of a
    flange 2 b apart (key geometry.b), the front and rear ones 2 (l + lo) (geometry.l), in radii
    (FluidModel.check_spacing; ParameterError naming the key)."""
    pairs = (("geometry.b", 2.0 * swimmer.b / swimmer.a), ("geometry.l", 2.0 * (swimmer.l + stroke[0]) / swimmer.a))
    MODELS[name].check_spacing(pairs, resolution, bounded)


def make(name: str, *, mu: float, walls=None, resolution: int | None = None, swimmer=None) -> FluidModel:
    """The fluid model a scenario's ``fluid.model`` names (walls: the scene's planes, rows n1, n2, n3,
    offset; resolution: the model's own, its default if None; swimmer: the one it will move, whose frame
    stokes couples with the disks in free space: geometry.frame_radius > 0). The rules are check's."""
    bounded = walls is not None and len(walls) > 0
    check(name, resolution, bounded=bounded)
    return MODELS[name].from_settings(mu, walls if bounded else None, resolution, swimmer)
