"""Kept for one release: the Stokes model near walls lives in quadroar_mj.fluids.stokes (images,
wall_rules, near_wall); their public names are re-exported here."""

from .fluids.stokes.images import *  # noqa: F403
from .fluids.stokes.near_wall import *  # noqa: F403
from .fluids.stokes.wall_rules import *  # noqa: F403
