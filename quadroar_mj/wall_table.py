"""Kept for one release: disk_walls' table is quadroar_mj.fluids.wall_table and its coupled kernels are in
quadroar_mj.fluids.disk_walls; their public names are re-exported here."""

from .fluids.disk_walls import coupled_cfunc, coupled_resistance, coupled_wrench, resistance_cfunc  # noqa: F401
from .fluids.wall_table import *  # noqa: F403
