"""Fluid models: what the fluid does to all the disks at once, independent of any backend.

A fluid model maps the disks' configuration (centres, orientations, radii, in world components) to a
resistance R; the fluid's wrench on the disks is -R times their twists (Stokes flow is linear in the
velocities). A model sees every disk together, so models that couple the disks to each other
(hydrodynamic interactions) or to walls fit the same slot:

- ``coupled = False``: R is block diagonal and ``resistance`` returns the blocks (N, 6, 6);
  ``coupled = True``: ``resistance`` returns the full (6N, 6N) matrix, disk n in rows 6n..6n+5.
- ``pose_dependent = True`` when R depends on where the swimmer is (walls): the analytic solver then
  solves the 6x6 system at the current pose at every stage of a Runge-Kutta step
  (analytic.integrate(fluid=...)) instead of composing pose-free twists.
- ``clearance`` (models with boundaries): each disk's distance to them, where solvers without contact
  (the analytic one) stop.
- ``principal_resistance(radius)`` is offered by models that are, per disk, constant and diagonal in the
  disk's own axes (free space): MuJoCo then applies them as implicit velocity-bias actuators (fast path).

Twists are (v, w) about each disk centre, wrenches (F, tau), translation first.
"""

from __future__ import annotations

import abc

import numpy as np

from . import resistance


class FluidModel(abc.ABC):
    """The interface every drag model implements (see the module docstring)."""

    name: str = "fluid"
    coupled: bool = False
    pose_dependent: bool = False

    @abc.abstractmethod
    def resistance(self, centres: np.ndarray, frames: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """R for N disks: centres (N, 3), frames (N, 3, 3) with columns (i1, i2, i3) (i3 the disk
        normal), radii (N,). Returns (N, 6, 6) blocks, or (6N, 6N) when ``coupled``."""

    def wrenches(self, centres, frames, radii, twists: np.ndarray) -> np.ndarray:
        """The fluid's wrenches (N, 6) on disks moving with twists (N, 6): -R twist."""
        R = self.resistance(centres, frames, radii)
        twists = np.asarray(twists, dtype=float)
        if self.coupled:
            return -(R @ twists.reshape(-1)).reshape(-1, 6)
        return -np.einsum("nij,nj->ni", R, twists)

    def clearance(self, centres, frames, radii) -> np.ndarray | None:
        """(N,) distance from each disk's rim to the nearest boundary, negative if it crosses one;
        None for a fluid without boundaries. Solvers without contact stop where it reaches zero."""
        return None

    def principal_resistance(self, radius: float) -> np.ndarray | None:
        """(6,) resistances along the disk's own axes, if the model is that simple; else None."""
        return None

    def native_kernel(self):
        """(cfunc address, params (float64 array)) of a compiled per-disk resistance, for the native
        callback's general path (native/drag.c: qm_resistance_fn), or None."""
        return None


class FreeSpace(FluidModel):
    """Isolated disks in unbounded fluid: Happel & Brenner 5-4.29, the paper's K_n and G (no interactions)."""

    name = "free_space"

    def __init__(self, mu: float = 1.0, walls=None):
        """walls: optional plane walls (rows n1, n2, n3, offset) that bound the fluid without changing
        the drag: they only give the disks a clearance (free-space drag in a scene with walls)."""
        if not mu > 0:
            raise ValueError(f"viscosity must be positive, got {mu!r}")
        self.mu = float(mu)
        if walls is not None and len(walls):
            from .walls import normalise_walls

            self.walls = normalise_walls(walls)
        else:
            self.walls = None

    def clearance(self, centres, frames, radii):
        if self.walls is None:
            return None
        from . import walls as _walls

        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        out = np.empty(radii.size)
        _walls.rim_gaps_many(
            radii,
            np.ascontiguousarray(frames, dtype=float),
            np.ascontiguousarray(centres, dtype=float),
            self.walls,
            out,
        )
        return out

    def resistance(self, centres, frames, radii):
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        normals = np.ascontiguousarray(np.asarray(frames, dtype=float)[:, :, 2])
        out = np.empty((radii.size, 6, 6))
        resistance.disk_resistance_many(radii, self.mu, normals, out)
        return out

    def principal_resistance(self, radius):
        return resistance.disk_principal_resistance(float(radius), self.mu)

    def __repr__(self):
        walls = "" if self.walls is None else f", walls={self.walls.tolist()!r}"
        return f"FreeSpace(mu={self.mu!r}{walls})"


class PlaneWalls(FluidModel):
    """Disks near plane walls: free-space drag plus the wall corrections of walls.py (pose dependent).

    walls: rows (n1, n2, n3, offset), the plane n.x = offset with the fluid on the side n.x > offset.
    """

    name = "walls"
    pose_dependent = True

    def __init__(self, mu: float, walls):
        from . import walls as _walls

        self.free = FreeSpace(mu, walls)
        self.mu = self.free.mu
        self.walls = _walls.normalise_walls(walls)
        self._kernel = _walls.disk_resistance_walls_many

    def resistance(self, centres, frames, radii):
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        out = np.empty((radii.size, 6, 6))
        self._kernel(
            radii,
            self.mu,
            np.ascontiguousarray(frames, dtype=float),
            np.ascontiguousarray(centres, dtype=float),
            self.walls,
            out,
        )
        return out

    def clearance(self, centres, frames, radii):
        return self.free.clearance(centres, frames, radii)

    def native_kernel(self):
        from . import walls as _walls

        return _walls.resistance_cfunc.address, np.ascontiguousarray(self.walls.ravel())

    def __repr__(self):
        return f"PlaneWalls(mu={self.mu!r}, walls={self.walls.tolist()!r})"


def make(name: str, *, mu: float, walls=None) -> FluidModel:
    """The fluid model a scenario's ``fluid.model`` names (walls: the scene's planes, for "walls")."""
    if name == "free_space":
        return FreeSpace(mu, walls)
    if name == "walls":
        if walls is None or len(walls) == 0:
            raise ValueError("fluid.model walls needs a scene with walls (scene: wall, tank or corner)")
        return PlaneWalls(mu, walls)
    raise ValueError(f"unknown fluid model {name!r}")
