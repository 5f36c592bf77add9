"""Kept for one release: the Stokes model lives in quadroar_mj.fluids.stokes (discretization, solver);
their public names are re-exported here."""

from .fluids.stokes.discretization import *  # noqa: F403
from .fluids.stokes.solver import *  # noqa: F403
