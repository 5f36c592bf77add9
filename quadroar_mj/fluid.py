"""Kept for one release: the fluid models are the package quadroar_mj.fluids (this name is that package)."""

import sys

from . import fluids

sys.modules[__name__] = fluids
