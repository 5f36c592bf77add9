"""Kept for one release: disk_walls' table is quadroar_mj.fluids.wall_table and its coupled kernel is in
quadroar_mj.fluids.disk_walls (its MuJoCo entry point in C: mj/native/disk_walls.c); their public names
are re-exported here."""

from .fluids.disk_walls import coupled_resistance, resistance_cfunc  # noqa: F401
from .fluids.wall_table import *  # noqa: F403
