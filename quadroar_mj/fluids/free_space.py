"""fluid.model free_space: the paper's isolated disks in unbounded fluid (no interactions)."""

from __future__ import annotations

import numpy as np

from .. import resistance
from .base import FluidModel


class FreeSpace(FluidModel):
    """Isolated disks in unbounded fluid: Happel & Brenner 5-4.29, the paper's K_n and G (no interactions).
    Walls do not change it: a scene's walls bound the swimmer (its Boundaries), not this drag."""

    name = "free_space"

    @classmethod
    def from_settings(cls, mu, walls=None, resolution=None, swimmer=None):
        return cls(mu)  # a scene's walls bound the swimmer but leave this drag as it is

    def __init__(self, mu: float = 1.0):
        if not mu > 0:
            raise ValueError(f"viscosity must be positive, got {mu!r}")
        self.mu = float(mu)

    def resistance(self, centres, frames, radii):
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        normals = np.ascontiguousarray(np.asarray(frames, dtype=float)[:, :, 2])
        out = np.empty((radii.size, 6, 6))
        resistance.disk_resistance_many(radii, self.mu, normals, out)
        return out

    def principal_resistance(self, radius):
        return resistance.disk_principal_resistance(float(radius), self.mu)

    def swimmer_twists(self, swimmer, shapes, rates):
        """The Quadroar's body twists (M, 6) at shape states and rates (M, 5) in this fluid: the paper's
        closed-form system (resistance.body_twist, the analytic solver's own kernel), at this
        fluid's viscosity."""
        return resistance.body_twist(swimmer, shapes, rates, mu=self.mu)

    def __repr__(self):
        return f"FreeSpace(mu={self.mu!r})"
