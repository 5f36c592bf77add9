"""Stokes flow of thin rigid disks, solved to a chosen accuracy: a Galerkin boundary method for the disks'
grand resistance, every interaction between them included.

The flow of N rigid disks in unbounded fluid is the single-layer potential of a force density f on the
disks, u(x) = sum_n int_{D_n} S(x - y) f(y) dA_y with the Stokeslet S = (I/r + r r^T/r^3) / (8 pi mu), and
the no-slip condition u = v_n + w_n x (x - c_n) on every disk (Kim & Karrila 1991, ch. 15; Pozrikidis 1992,
ch. 4). On each disk the density is expanded as

    f(y) = sum_{alpha, i} c_{alpha i} e_alpha P_i(xi, eta) / sqrt(1 - rho^2),

with (xi, eta) = ((y - c) . i1, (y - c) . i2) / a the disk's own coordinates, rho^2 = xi^2 + eta^2, e_alpha
the disk's axes (i1, i2, i3) and P_i the polynomials of total degree <= `degree` that are orthonormal for
the weight (1 - rho^2)^-1/2 on the unit disk. The weight is the density's true edge singularity: an
isolated disk's six rigid motions have exactly such densities with degree <= 1 (Happel & Brenner 1965,
sec. 5-4; Tanzosh & Stone 1996), so an isolated disk is solved exactly at every resolution, and the
disturbance one disk makes on another, smooth on it, is resolved with errors that fall geometrically with
the degree.

The Galerkin equations (test functions = trial functions) A c = B xi give the grand resistance
R = B^T A^-1 B (6N, 6N): symmetric, and positive definite because the single layer is (Hsiao & Wendland
2008, ch. 5). The self block of A, the same for every disk up to the factor a^3 / mu, uses the disk's
mapping property (Galin's theorem, here for the Stokeslet: the velocity of a density P(xi, eta) e_beta
(1 - rho^2)^-1/2 is, on the disk, a polynomial of the same degree): the velocity is integrated at interior
points in polar coordinates about each point, where the substitution r + L' = (L + L') sin^2(gamma) takes
both the 1/r singularity and the rim's square root out, and fitted by the basis (the fit's residual is
round-off, which `self_block` checks). The blocks between disks are product Gauss rules on each disk
(t = arcsin rho Gauss-Legendre, the angle trapezoidal), which converge geometrically for disks that do not
touch; two close disks (nearer than the degree's discretization.PLAIN_REACH) take a rule graded towards
their facing rims instead, which resolves the gap between them (solver.near_pair_block).

Conventions are fluids.base's: world components, disk n's twist (v, w) about its centre in entries 6n..6n+5,
the fluid's wrench on the disks is -R times their twists.

- ``discretization``: the densities' basis, quadrature rules, moments, the exact self block;
- ``solver``: free space (Solver, coupled_wrench_cfunc);
- ``images``, ``wall_rules``, ``near_wall``: near no-slip walls (Blake's images, each disk's rule, WallSolver).
"""

from __future__ import annotations

import math

import numpy as np

from ... import checks
from ...checks import ParameterError
from ...walls import Boundaries
from ..base import FluidModel, NativeResistance
from . import discretization, near_wall, solver, wall_entries, wall_rules

#: The near-wall model's entry point in the native library (mj/native/stokes_walls.c: near_wall.wall_resistance
#: in C, tests/test_stokes_walls_native.py), by name, as fluids.disk_walls.NATIVE_ENTRY.
NEAR_WALL_ENTRY = "qm_stokes_walls_coupled"

#: Its R itself (FluidModel.native_resistance_entry), for the MuJoCo backend's own evaluations.
NEAR_WALL_RESISTANCE = "qm_stokes_walls_resistance"

#: In free space (frameless): R in C (the same file, solver.py's assembly and solve), also at batches of the
#: analytic solver's shapes (swimmer_resistances).
FREE_RESISTANCE = "qm_stokes_free_resistance"


class Stokes(FluidModel):
    """Disks in Stokes flow, solved to a chosen accuracy (solver.py): the single layer of the thin rigid
    disks by a Galerkin method whose densities carry the disk's edge singularity, so that an isolated disk
    is exact (16 mu a, 32/3 mu a, 32/3 mu a^3) and every interaction between the disks (translation and
    rotation, all reflections) converges geometrically with ``degree``. With walls (rows n1, n2, n3,
    offset, as PlaneWalls) the kernel is Blake's image system of a no-slip plane (near_wall.py).

    Accuracy at the default degree: in free space (2) the interaction part of R within 4.4e-5 of its
    converged value at b/a = l/a = 3, 3.3e-6 at 5; near walls (6) every entry within 0.3 % at rim gaps
    >= 0.1 a (docs/stokes.md). R is symmetric positive definite; in free space it depends, in body
    components, on the shape only.
    """

    name = "stokes"
    warm_kernels = ("cholesky_gram",)
    analytic_cost = (25.0, 170.0)  # near walls at the default degree (6): one resistance is ~160 us
    coupled = True
    takes_resolution = True

    @classmethod
    def from_settings(cls, mu, walls=None, resolution=None, swimmer=None):
        return cls(mu, resolution, walls, swimmer)

    @classmethod
    def check_resolution(cls, resolution: int) -> None:
        checks.integer("fluid.resolution", resolution)
        if resolution > discretization.MAX_DEGREE:
            raise ParameterError(
                "fluid.resolution",
                f"expected a polynomial degree from 1 to {discretization.MAX_DEGREE}, got {resolution!r}",
            )

    @classmethod
    def check_spacing(cls, pairs, resolution, bounded):
        """The degree that serves two disks far from the walls (the resolution's in free space; its far
        degree near walls) must reach the closest pair's distance: discretization.NEAR_REACH in free space,
        where close disks take a rule that resolves their gap; PLAIN_REACH near walls, where they do not."""
        reach = discretization.PLAIN_REACH if bounded else discretization.NEAR_REACH
        for key, distance in pairs:
            if distance >= reach[cls._spacing_degree(resolution, bounded)] - 1e-9:
                continue
            top = discretization.MAX_DEGREE
            enough = [r for r in range(1, top + 1) if reach[cls._spacing_degree(r, bounded)] <= distance + 1e-9]
            where = f"two disks come within {distance:.3g} a of each other (centre to centre)"
            if enough:
                raise ParameterError(
                    "fluid.resolution",
                    f"{where}: the Stokes interactions there are within 1e-4 from fluid.resolution {enough[0]} on "
                    f"(the resolution asked for reaches {reach[cls._spacing_degree(resolution, bounded)]:g} a)",
                )
            raise ParameterError(
                key,
                f"{where}: no fluid.resolution resolves Stokes interactions that close to 1e-4 (from "
                f"{min(reach.values()):g} a on; {cls._limit(bounded)}): move the disks apart",
            )

    @staticmethod
    def _limit(bounded) -> str:
        if bounded:
            return "near walls the rule between the disks limits it"
        return f"the polynomial degree limits it, {discretization.MAX_DEGREE} at most"

    @staticmethod
    def _spacing_degree(resolution, bounded) -> int:
        top = resolution or (discretization.DEFAULT_WALL_DEGREE if bounded else discretization.DEFAULT_DEGREE)
        return wall_rules.disk_degree(top, math.inf) if bounded else top

    def __init__(self, mu: float = 1.0, degree: int | None = None, walls=None, swimmer=None):
        """swimmer: the one the model will move; its frame's rods (geometry.frame_radius > 0) are coupled
        with the disks (solver.Solver, rods.py), near walls with their images too (near_wall.WallSolver)."""
        frame_radius = 0.0 if swimmer is None else swimmer.frame_radius
        flange = None if swimmer is None else (2.0 * swimmer.b, swimmer.a)
        bounded = walls is not None and len(walls) > 0
        if degree is None:
            degree = discretization.DEFAULT_WALL_DEGREE if bounded else discretization.DEFAULT_DEGREE
        self.degree = degree
        resolution = discretization.Resolution(degree)
        if bounded:
            self.solver = near_wall.WallSolver(mu, walls, resolution, frame_radius=frame_radius, flange=flange)
            self.walls = self.solver.walls
            self.boundaries = Boundaries(self.walls)
            self.pose_dependent = True
        else:
            self.solver = solver.Solver(mu, resolution, frame_radius=frame_radius, flange=flange)
            self.walls = None
        self.frame_radius = float(frame_radius)
        self._native = None  # the C resistance (NativeResistance) once use_native hands it over
        self.couples_frame = self.frame_radius > 0.0
        self.mu = self.solver.mu

    def resistance(self, centres, frames, radii):
        if self._native is None or not self._native.takes(len(radii)):
            return self.solver.resistance(centres, frames, radii)
        status, R = self._native(centres, frames, radii)
        if status == 0:
            return R
        if self.walls is None:
            raise ValueError(solver.OVERLAP if status == 1 else f"the Stokes resistance failed (status {status})")
        raise self.solver.refusal(status, *(np.asarray(x, dtype=float) for x in (centres, frames, radii)))

    @classmethod
    def runs_natively(cls, bounded: bool) -> bool:
        # free: the compiled resistance (solver.coupled_wrench_cfunc); near walls: C (NEAR_WALL_ENTRY)
        return True

    def clearance(self, centres, frames, radii):
        return None if self.walls is None else self.boundaries.clearance(centres, frames, radii)

    def native_coupled_kernel(self):
        if self.walls is not None and self.couples_frame:  # the rods near walls: compiled (no C)
            return wall_entries.wall_rods_cfunc().address, self._entry_params()
        if self.walls is not None:  # in C (mj/native/stokes_walls.c): a first run compiles no kernel for it
            return NEAR_WALL_ENTRY, self.solver.native_params()
        # in free space the disks' inertia is never re-matched (pose_dependent is False): R twist alone
        entry = solver.coupled_wrench_rods_cfunc if self.couples_frame else solver.coupled_wrench_cfunc
        return entry().address, self.solver.native_params()

    def _entry_params(self):
        """The params the entry points read: with the rods near walls, the walls' and the rods' together."""
        if self.walls is not None and self.couples_frame:
            return self.solver.native_params(rods=True)
        return self.solver.native_params()

    def native_resistance_entry(self):
        if self.couples_frame:  # the frame's rods are not in the C: near walls their compiled entry
            return None if self.walls is None else wall_entries.rods_resistance_entry()
        return FREE_RESISTANCE if self.walls is None else NEAR_WALL_RESISTANCE

    def use_native(self, library) -> bool:
        name = self.native_resistance_entry()
        if name is None:
            return False
        self._native = NativeResistance(library, name, self.mu, self._entry_params())
        # nothing of its own to compile beside a first run but, in free space, the twists from its batches
        self.warm_kernels = () if self.walls is not None else ("coupled_twists",)
        return True

    def swimmer_resistances(self, swimmer, shapes):
        """With the native library in free space (use_native): the coupled resistances (M, 24, 24) of the
        swimmer's disks at their body-frame poses for shape states (M, 5), in C, split over two threads
        (the calls release the GIL); analytic._ShapeTwist turns them into twists in the one 6x6 system.
        None without it (then swimmer_twists)."""
        if self._native is None or self.walls is not None:
            return None
        return self._native.shapes(swimmer, shapes, solver.OVERLAP)

    def swimmer_twists(self, swimmer, shapes, rates):
        """The Quadroar's body twists (M, 6) at shape states and rates (M, 5), compiled: the analytic
        solver's path in unbounded fluid (the same numbers as resistance() in the 6x6 system)."""
        if self.walls is not None:
            raise ValueError("near walls the twist depends on the pose: use resistance() at the pose")
        if swimmer.frame_radius != self.frame_radius:
            raise ValueError(
                f"the swimmer's frame_radius {swimmer.frame_radius!r} is not this model's, {self.frame_radius!r}: "
                "make the model with the swimmer (fluids.make(..., swimmer=...))"
            )
        return self.solver.swimmer_twists(swimmer, shapes, rates)

    def __repr__(self):
        walls = "" if self.walls is None else f", walls={self.walls.tolist()!r}"
        frame = f", frame_radius={self.frame_radius!r}" if self.frame_radius else ""
        return f"Stokes(mu={self.mu!r}, degree={self.degree!r}{walls}{frame})"
