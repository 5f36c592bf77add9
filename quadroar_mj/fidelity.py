"""Kept for one release: this module is quadroar_mj.fluids.fidelity."""

import sys

from .fluids import fidelity

sys.modules[__name__] = fidelity
