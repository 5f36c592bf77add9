"""Fluid models: what the fluid does to all the disks at once, independent of any backend.

A fluid model maps the disks' configuration (centres, orientations, radii, in world components) to a
resistance R; the fluid's wrench on the disks is -R times their twists (Stokes flow is linear in the
velocities). A model sees every disk together, so models that couple the disks to each other
(hydrodynamic interactions) or to walls fit the same slot:

- ``coupled = False``: R is block diagonal and ``resistance`` returns the blocks (N, 6, 6);
  ``coupled = True``: ``resistance`` returns the full (6N, 6N) matrix, disk n in rows 6n..6n+5.
- ``pose_dependent = True`` when R depends on where the swimmer is (walls), not only on its shape: MuJoCo
  then re-matches the disks' inertia every step. The analytic solver takes any model other than the
  paper's free space by solving the 6x6 system at the current pose in every stage of a Runge-Kutta step
  (analytic.integrate(fluid=...)).

Models here: FreeSpace (the paper's isolated disks), PlaneWalls (near-wall hydrodynamics from sphere
factors, walls.py), DiskWalls (one disk's Stokes resistance near a wall, tabulated: wall_table.py),
Oseen (the disks feel each other's flow to leading order; coupled) and Stokes (the disks' Stokes flow
solved to a chosen accuracy, every interaction included, near walls with Blake's images; coupled,
stokes.py and stokes_walls.py).
- ``clearance`` (models with boundaries): each disk's distance to them, where solvers without contact
  (the analytic one) stop.
- ``principal_resistance(radius)`` is offered by models that are, per disk, constant and diagonal in the
  disk's own axes (free space): MuJoCo then applies them as implicit velocity-bias actuators (fast path).

Twists are (v, w) about each disk centre, wrenches (F, tau), translation first.
"""

from __future__ import annotations

import abc

import numpy as np

from . import checks, resistance, stokes
from .checks import ParameterError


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
        callback's general path (mj/native/drag.c: qm_resistance_fn), or None."""
        return None

    @classmethod
    def runs_natively(cls, bounded: bool) -> bool:
        """Whether MuJoCo's native callback applies this model (with walls if bounded), known before it is
        built: every per-disk model, and the coupled ones that offer native_coupled_kernel there."""
        return not cls.coupled

    def native_coupled_kernel(self):
        """For a coupled model: (cfunc address, params) of the compiled entry point of the native
        callback's coupled path (mj/native/drag.c: qm_coupled_fn, resistance.COUPLED_SIG: given the disks'
        poses and twists, R times the twists and R's diagonal blocks, R the full resistance), or None (then
        only the Python callback applies it)."""
        return None


class FreeSpace(FluidModel):
    """Isolated disks in unbounded fluid: Happel & Brenner 5-4.29, the paper's K_n and G (no interactions).
    Walls do not change it: a scene's walls bound the swimmer (its Boundaries), not this drag."""

    name = "free_space"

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

    def __repr__(self):
        return f"FreeSpace(mu={self.mu!r})"


class _WallModel(FluidModel):
    """What the near-wall models share: the walls (rows n1, n2, n3, offset, the plane n.x = offset with the
    fluid on the side n.x > offset), each disk's clearance to them, and a compiled kernel
    kernel(radii, mu, frames, centres, params, out) that fills the resistance (subclasses set it)."""

    pose_dependent = True

    def __init__(self, mu: float, walls):
        from . import walls as _walls

        self.free = FreeSpace(mu)
        self.mu = self.free.mu
        self.boundaries = _walls.Boundaries(walls)
        self.walls = self.boundaries.walls

    def _fill(self, centres, frames, radii, params, out):
        self._kernel(
            np.ascontiguousarray(radii, dtype=float).reshape(-1),
            self.mu,
            np.ascontiguousarray(frames, dtype=float),
            np.ascontiguousarray(centres, dtype=float),
            params,
            out,
        )
        return out

    def clearance(self, centres, frames, radii):
        return self.boundaries.clearance(centres, frames, radii)

    def __repr__(self):
        return f"{type(self).__name__}(mu={self.mu!r}, walls={self.walls.tolist()!r})"


class PlaneWalls(_WallModel):
    """Disks near plane walls: free-space drag plus the sphere-factor wall corrections of walls.py (pose
    dependent, block diagonal)."""

    name = "walls"

    def __init__(self, mu: float, walls):
        from . import walls as _walls

        super().__init__(mu, walls)
        self._kernel = _walls.disk_resistance_walls_many

    def resistance(self, centres, frames, radii):
        return self._fill(centres, frames, radii, self.walls, np.empty((len(radii), 6, 6)))

    def native_kernel(self):
        from . import walls as _walls

        return _walls.resistance_cfunc().address, np.ascontiguousarray(self.walls.ravel())


class DiskWalls(_WallModel):
    """Disks near plane walls, cheap and right for disks (wall_table.py): each disk's resistance near each
    wall from a table of the Stokes model (its rim gap and tilt, translation-rotation coupling included;
    within 0.05 % of fluid.model stokes for one disk at every gap >= 0.06 a and tilt), and the disks
    interacting as point forces, directly and through the walls (the Stokeslet and Blake's images between
    their centres, as Oseen in free space; couplings capped where they would rival the disks' own
    mobilities). Coupled and pose dependent."""

    name = "disk_walls"
    coupled = True

    def __init__(self, mu: float, walls):
        from . import wall_table

        super().__init__(mu, walls)
        self._params = wall_table.parameters(self.walls)
        self._kernel = wall_table.coupled_resistance

    def resistance(self, centres, frames, radii):
        n = 6 * len(radii)
        return self._fill(centres, frames, radii, self._params, np.empty((n, n)))

    @classmethod
    def runs_natively(cls, bounded: bool) -> bool:
        return True  # wall_table.coupled_cfunc

    def native_coupled_kernel(self):
        from . import wall_table

        return wall_table.coupled_cfunc().address, self._params


class Oseen(FluidModel):
    """Disks in unbounded fluid that feel each other's flow: hydrodynamic interactions to leading order.

    Each disk is a point force for the others (the first reflection): the grand mobility M has the
    disks' own mobilities on its diagonal (the inverse of their free-space K and G) and, between the
    translations of disks m != n, the Oseen tensor (I + d d^T / |d|^2) / (8 pi mu |d|), d = X_m - X_n
    (Happel & Brenner 1965, sec. 2-10; Kim & Karrila 1991, ch. 2 and 8; the level at which Najafi &
    Golestanian 2004 treat the three-sphere swimmer). R = M^-1, symmetric positive definite.

    Range of validity: well separated disks, a << |d|; the error is second order in a/|d| (the
    rotlet and stresslet terms, translation-rotation and rotation-rotation coupling between disks,
    and the disks' finite size in the others' flow are left out). Far apart it tends to free space.
    The Quadroar's shape alone fixes R's body components, so the twist still depends on the shape only.
    """

    name = "oseen"
    coupled = True

    def __init__(self, mu: float = 1.0):
        self.free = FreeSpace(mu)
        self.mu = self.free.mu

    def resistance(self, centres, frames, radii):
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        R = np.empty((6 * radii.size, 6 * radii.size))
        centres = np.ascontiguousarray(centres, dtype=float).reshape(-1, 3)
        if not resistance.oseen_resistance(centres, np.ascontiguousarray(frames, dtype=float), radii, self.mu, R):
            raise ValueError("disks too close for the Oseen interactions: their mobility is not positive")
        return R

    @classmethod
    def runs_natively(cls, bounded: bool) -> bool:
        return not bounded

    def native_coupled_kernel(self):
        return resistance.oseen_cfunc().address, np.zeros(1)

    def __repr__(self):
        return f"Oseen(mu={self.mu!r})"


class Stokes(FluidModel):
    """Disks in Stokes flow, solved to a chosen accuracy (stokes.py): the single layer of the thin rigid
    disks by a Galerkin method whose densities carry the disk's edge singularity, so that an isolated disk
    is exact (16 mu a, 32/3 mu a, 32/3 mu a^3) and every interaction between the disks (translation and
    rotation, all reflections) converges geometrically with ``degree``. With walls (rows n1, n2, n3,
    offset, as PlaneWalls) the kernel is Blake's image system of a no-slip plane (stokes_walls.py).

    Accuracy at the default degree: in free space (2) the interaction part of R within 4.4e-5 of its
    converged value at b/a = l/a = 3, 3.3e-6 at 5; near walls (6) every entry within 0.3 % at rim gaps
    >= 0.1 a (docs/stokes.md). R is symmetric positive definite; in free space it depends, in body
    components, on the shape only.
    """

    name = "stokes"
    coupled = True

    def __init__(self, mu: float = 1.0, degree: int | None = None, walls=None):
        from . import stokes_walls

        bounded = walls is not None and len(walls) > 0
        if degree is None:
            degree = stokes.DEFAULT_WALL_DEGREE if bounded else stokes.DEFAULT_DEGREE
        self.degree = degree
        resolution = stokes.Resolution(degree)
        if bounded:
            from .walls import Boundaries

            self.solver = stokes_walls.WallSolver(mu, walls, resolution)
            self.walls = self.solver.walls
            self.boundaries = Boundaries(self.walls)
            self.pose_dependent = True
        else:
            self.solver = stokes.Solver(mu, resolution)
            self.walls = None
        self.mu = self.solver.mu

    def resistance(self, centres, frames, radii):
        return self.solver.resistance(centres, frames, radii)

    @classmethod
    def runs_natively(cls, bounded: bool) -> bool:
        return True  # the compiled resistance, free (stokes.coupled_cfunc) and near walls (wall_cfunc)

    def clearance(self, centres, frames, radii):
        return None if self.walls is None else self.boundaries.clearance(centres, frames, radii)

    def native_coupled_kernel(self):
        if self.walls is not None:
            from . import stokes_walls

            return stokes_walls.wall_cfunc().address, self.solver.native_params()
        return stokes.coupled_cfunc().address, self.solver.native_params()

    def swimmer_twists(self, swimmer, shapes, rates):
        """The Quadroar's body twists (M, 6) at shape states and rates (M, 5), compiled: the analytic
        solver's path in unbounded fluid (the same numbers as resistance() in the 6x6 system)."""
        if self.walls is not None:
            raise ValueError("near walls the twist depends on the pose: use resistance() at the pose")
        return self.solver.swimmer_twists(swimmer, shapes, rates)

    def __repr__(self):
        walls = "" if self.walls is None else f", walls={self.walls.tolist()!r}"
        return f"Stokes(mu={self.mu!r}, degree={self.degree!r}{walls})"


#: The models a scenario's ``fluid.model`` can name (make builds them).
MODELS: dict[str, type[FluidModel]] = {
    "free_space": FreeSpace,
    "walls": PlaneWalls,
    "disk_walls": DiskWalls,
    "oseen": Oseen,
    "stokes": Stokes,
}
#: The models for unbounded fluid only (scene: free), and those that need walls.
UNBOUNDED = ("oseen",)
BOUNDED = ("walls", "disk_walls")


def check(name, resolution=None, *, bounded: bool) -> None:
    """The rules of a scenario's fluid section, in one place (make and the scenario call it): a model of
    MODELS, one that needs walls only in a scene with walls and one for unbounded fluid only without,
    and fluid.resolution (stokes' polynomial degree, 1 to stokes.MAX_DEGREE) for stokes alone.
    Raises ParameterError naming fluid.model or fluid.resolution."""
    checks.choice("fluid.model", name, MODELS)
    if name in BOUNDED and not bounded:
        raise ParameterError(
            "fluid.model", f"{name} needs a scene with walls: a named scene with walls, or walls given in YAML"
        )
    if name in UNBOUNDED and bounded:
        raise ParameterError(
            "fluid.model", f"{name} is for unbounded fluid so far: scene: free (or fluid.model: walls)"
        )
    if resolution is not None:
        if name != "stokes":
            raise ParameterError("fluid.resolution", f"is a setting of fluid.model stokes, not of {name}")
        checks.integer("fluid.resolution", resolution)
        if resolution > stokes.MAX_DEGREE:
            raise ParameterError(
                "fluid.resolution", f"expected a polynomial degree from 1 to {stokes.MAX_DEGREE}, got {resolution!r}"
            )


def make(name: str, *, mu: float, walls=None, resolution: int | None = None) -> FluidModel:
    """The fluid model a scenario's ``fluid.model`` names (walls: the scene's planes, rows n1, n2, n3,
    offset; resolution: the Stokes model's polynomial degree, stokes.DEFAULT_DEGREE or, with walls,
    stokes.DEFAULT_WALL_DEGREE if None). The rules are check's."""
    bounded = walls is not None and len(walls) > 0
    check(name, resolution, bounded=bounded)
    if name == "stokes":
        return Stokes(mu, resolution, walls)
    if name == "free_space":
        return FreeSpace(mu)  # a scene's walls bound the swimmer but leave this drag as it is
    if name in BOUNDED:
        return MODELS[name](mu, walls)
    return MODELS[name](mu)
