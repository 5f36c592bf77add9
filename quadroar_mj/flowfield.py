"""The flow the swimmer drives: the fluid velocity anywhere, at any instant, for every fluid model.

Every model's flow is the single layer of a force density on the disks (quadroar_mj.fluids.stokes),

    u(x) = sum_n int_{D_n} G(x, y) f_n(y) dA_y,

with G the Stokeslet in free space and Blake's Green's function of the no-slip walls near them (the
Stokeslet plus its images, fluids.stokes.images), and on each disk f_n = sum_{alpha, i} c_{n alpha i}
e_alpha P_i(xi, eta) / sqrt(1 - rho^2), the Stokes model's basis. Where the densities come from:

- ``stokes``: its own Galerkin solution at the instant's poses and twists, c = A^-1 B xi, every
  interaction included: the velocity meets no slip on every disk to the solver's accuracy.
- every other model (``free_space``, ``oseen``, ``plane_walls``, ``disk_walls``): each disk carries the
  density of an isolated disk (exact, degree 1) whose wrench on the fluid is the model's, R xi. Its point
  force, torque and stresslet are the model's wrench and the isolated disk's first moment; the flow is
  that of these densities, no slip on each disk to within what the model leaves out (the other disks' flow
  at it; the walls' reflections for the isolated models), and zero on the walls (Blake's kernel).
- the I-frame (geometry.frame_radius > 0, every model): each rod a line of Stokeslets with the frame
  model's resistive density (frame_flow.py), the rods' wrench on the fluid; within 1e-6 of the converged
  line from four node spacings off each axis.

The velocity on a disk is exact for the disk's own part (the mapping property of the disk: a density of
degree d gives a velocity polynomial of degree d on the disk, ``discretization.self_block``'s
coefficients); everything else is a product rule on each disk (Gauss in v = sqrt(1 - rho^2), trapezoidal
in the angle), refined as the point nears the disk or its image: eight rules from 16 to 196,608 points,
each serving the points beyond its REACH. The velocity is within 1e-8 of the largest velocity at every
point 0.025 a or more from every disk (and its images); nearer, the finest rule's error grows (1e-5 at
0.0125 a, 1e-3 at 0.001 a), and on the disk it is exact again. Points behind a wall get NaN.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import math
import os

import numpy as np

from . import forces, frame_flow, jit, runner
from .fluids.stokes import discretization, images, near_wall, wall_rules
from .fluids.stokes import rods as stokes_rods
from .fluids.stokes.solver import Solver
from .scenario import Scenario
from .trajectory import Trajectory
from .walls import normalise_walls

#: The rules' levels: level 0 is the product rule of 2 radial x 8 angular points on a disk, level L >= 1 that
#: of 4 2^(L-1) x 12 2^(L-1), and each serves the points at least REACH[L] radii from the disk (the finest,
#: LEVELS - 1, every point nearer). Measured on the Stokes densities of the swimmer's disks (degrees 2 and 4)
#: against a rule of 64 x 192: within 1e-8 of the largest velocity at each reach (level 0: 3.6e-9 at 8 a,
#: 2.7e-8 at 6 a; level 1: 1.7e-10 at 4.5 a; the finer ones 1e-10 to 4e-8 at 1.6, 0.8, ..., 0.05 a;
#: tests/test_flow.py). Level 0 is a third of level 1's points, for the far points that most tracers are.
REACH = (8.0, 4.5, 1.3, 0.5, 0.2, 0.1, 0.05, 0.025)
LEVELS = len(REACH)
#: The coarsest level whose rule integrates the densities' force and first moment exactly (moments).
MOMENT_LEVEL = 1


#: A point within ON_DISK a of a disk's plane, inside its rim, is on the disk: its own part is exact there.
ON_DISK = 1e-9


def level_points(level: int) -> tuple[int, int]:
    """(radial, angular) of a level's product rule (discretization.disk_rule)."""
    return (2, 8) if level == 0 else (4 << (level - 1), 12 << (level - 1))


@functools.cache
def level_rule(level: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The level's rule (xi, eta, w) on the unit disk, cached."""
    return discretization.disk_rule(*level_points(level))


@functools.cache
def _level_basis(degree: int, level: int) -> np.ndarray:
    """(Q, K): the level's weights times degree's basis at its points, cached: a tracer run asks every disk
    of thousands of snapshots for its point forces, and the basis was most of that."""
    xi, eta, w = level_rule(level)
    return w[:, None] * discretization.basis_values(degree, xi, eta)


def disk_distance(points: np.ndarray, centre, normal, a: float) -> tuple[np.ndarray, np.ndarray]:
    """(distance (P,) from each point to the disk, the flat set of radius a; height (P,) along its normal)."""
    d = points - centre
    h = d @ normal
    rho = np.linalg.norm(d - h[:, None] * normal, axis=1)
    out = np.where(rho <= a, np.abs(h), np.hypot(np.maximum(rho - a, 0.0), h))
    return out, h


@jit.kernel(fastmath=jit.REASSOC)
def _image_sum(points, X, F, inv8pimu, frames, offsets, out):
    """out (3, P) += the walls' image part of the velocity of point forces F_q at X_q (images.image_kernel),
    for points (3, P)."""
    W = frames.shape[0]
    S = X.shape[0]
    Y = np.empty((S, W, 3))
    for q in range(S):
        images.wall_coordinates(X[q], frames, offsets, Y[q])
    Xp = np.empty((W, 3))
    x = np.empty(3)
    G = np.empty((3, 3))
    for p in range(points.shape[1]):
        x[0], x[1], x[2] = points[0, p], points[1, p], points[2, p]
        images.wall_coordinates(x, frames, offsets, Xp)
        u0 = u1 = u2 = 0.0
        for q in range(S):
            images.image_kernel_local(Xp, Y[q], frames, G)
            u0 += G[0, 0] * F[q, 0] + G[0, 1] * F[q, 1] + G[0, 2] * F[q, 2]
            u1 += G[1, 0] * F[q, 0] + G[1, 1] * F[q, 1] + G[1, 2] * F[q, 2]
            u2 += G[2, 0] * F[q, 0] + G[2, 1] * F[q, 1] + G[2, 2] * F[q, 2]
        out[0, p] += u0 * inv8pimu
        out[1, p] += u1 * inv8pimu
        out[2, p] += u2 * inv8pimu


@jit.kernel(fastmath=jit.REASSOC)
def _levels(points, centres, normals, radii, reach, refine, out):
    """out (P, N): each point's rule level for each disk: the coarsest level whose REACH (radii from the
    disk) the point is within, plus refine (a check's finer rules); -1 for a point on the disk (ON_DISK).
    The one rule of levels, for the disks and their images in the walls alike."""
    for p in range(points.shape[0]):
        for n in range(centres.shape[0]):
            a = radii[n]
            d0, d1, d2 = points[p, 0] - centres[n, 0], points[p, 1] - centres[n, 1], points[p, 2] - centres[n, 2]
            h = d0 * normals[n, 0] + d1 * normals[n, 1] + d2 * normals[n, 2]
            t0, t1, t2 = d0 - h * normals[n, 0], d1 - h * normals[n, 1], d2 - h * normals[n, 2]
            rho = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
            dist = abs(h) if rho <= a else math.sqrt((rho - a) ** 2 + h * h)
            if dist <= ON_DISK * a:
                out[p, n] = -1
                continue
            level = reach.shape[0] - 1
            for L in range(reach.shape[0]):
                if dist >= reach[L] * a:
                    level = L
                    break
            out[p, n] = level + refine


@jit.kernel(fastmath=jit.REASSOC)
def _direct(points, levels, begin, X, F, blobs, inv8pimu, out):
    """out (P, 3) += the free-space Stokeslets of every disk's point forces at each point, on the rule of
    its level: columns begin[n, L] to begin[n, L + 1] of X, F (3, M), in rows so that the sums over them
    run over contiguous memory (levels -1: the point is on the disk, skipped). blobs (groups,): each
    group's regularization e^2 (0: the plain Stokeslet; the coupled frame's rods: their radius squared,
    the kernel the solver took for them, fluids/stokes/rods.line_block)."""
    X0, X1, X2, F0, F1, F2 = X[0], X[1], X[2], F[0], F[1], F[2]
    for p in range(points.shape[0]):
        x0, x1, x2 = points[p, 0], points[p, 1], points[p, 2]
        u0 = u1 = u2 = 0.0
        for n in range(levels.shape[1]):
            L = levels[p, n]
            if L < 0:
                continue
            e2 = blobs[n]
            # unsigned bounds: numba then drops its negative-index wrap from the loop (26 % of its time)
            for q in range(np.uint64(begin[n, L]), np.uint64(begin[n, L + 1])):
                d0, d1, d2 = x0 - X0[q], x1 - X1[q], x2 - X2[q]
                r2 = d0 * d0 + d1 * d1 + d2 * d2
                if e2 == 0.0:
                    ir = 1.0 / math.sqrt(r2)
                    dot = (d0 * F0[q] + d1 * F1[q] + d2 * F2[q]) * ir * ir
                    u0 += (F0[q] + d0 * dot) * ir
                    u1 += (F1[q] + d1 * dot) * ir
                    u2 += (F2[q] + d2 * dot) * ir
                else:  # ((r^2 + 2 e^2) F + (d . F) d) / (r^2 + e^2)^(3/2)
                    h = 1.0 / ((r2 + e2) * math.sqrt(r2 + e2))
                    iso = (r2 + 2.0 * e2) * h
                    dot = (d0 * F0[q] + d1 * F1[q] + d2 * F2[q]) * h
                    u0 += F0[q] * iso + d0 * dot
                    u1 += F1[q] * iso + d1 * dot
                    u2 += F2[q] * iso + d2 * dot
        out[p, 0] += u0 * inv8pimu
        out[p, 1] += u1 * inv8pimu
        out[p, 2] += u2 * inv8pimu


@dataclasses.dataclass
class Disk:
    """One disk at an instant: centre (3,), axes (3, 3) as columns (i1, i2, i3), radius, its twist (v, w)
    about the centre (world), and its density's coefficients c (3, K) in its axes, degree d's basis."""

    centre: np.ndarray
    axes: np.ndarray
    radius: float
    twist: np.ndarray
    coefficients: np.ndarray
    degree: int
    cache: dict = dataclasses.field(default_factory=dict, repr=False, compare=False)

    def point_forces(self, level: int) -> tuple[np.ndarray, np.ndarray]:
        """(X (Q, 3), F (Q, 3)): the density on the level's rule as point forces a^2 w_q f(y_q) (cached)."""
        if level not in self.cache:
            xi, eta, _ = level_rule(level)
            forces = self.radius**2 * (_level_basis(self.degree, level) @ self.coefficients.T) @ self.axes.T
            self.cache[level] = (np.ascontiguousarray(self.points(xi, eta)), np.ascontiguousarray(forces))
        return self.cache[level]

    def points(self, xi, eta) -> np.ndarray:
        return self.centre + self.radius * (np.outer(xi, self.axes[:, 0]) + np.outer(eta, self.axes[:, 1]))

    def own_velocity(self, xi, eta, mu: float) -> np.ndarray:
        """The velocity (Q, 3) of the disk's own density (free-space part) at its points, exactly: (a / mu)
        times the self block's coefficients in the basis."""
        A0 = discretization.self_block(self.degree)
        coef = (A0 @ self.coefficients.reshape(-1)).reshape(3, -1)
        return (self.radius / mu) * (discretization.basis_values(self.degree, xi, eta) @ coef.T) @ self.axes.T


@dataclasses.dataclass
class Snapshot:
    """The flow at one instant: the disks with their densities, the viscosity, the walls (rows n, offset;
    None in free space), the fluid model's name, the time and the swimmer's pose. velocity(points) is the
    flow."""

    disks: list[Disk]
    mu: float
    walls: np.ndarray | None
    model: str
    time: float = 0.0
    position: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    quaternion: np.ndarray = dataclasses.field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    #: the frame's rods and their forces on the fluid (frame_flow.frame_flow; None without a frame)
    frame: frame_flow.FrameFlow | None = None

    def __post_init__(self):
        if self.walls is not None:
            self.walls = normalise_walls(self.walls)  # unit normals: heights are n.x - offset

    def velocity(self, points, *, refine: int = 0) -> np.ndarray:
        """The fluid velocity (P, 3) at points (P, 3) (world components); NaN below a wall. refine: every
        point's rule that many levels finer (from level 1 on, each doubles the points in both directions)."""
        points = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
        out = np.zeros_like(points)
        inv8pimu = 1.0 / (8.0 * math.pi * self.mu)
        frames = offsets = None
        if self.walls is not None:
            frames = images.wall_frames(self.walls)
            offsets = np.ascontiguousarray(self.walls[:, 3])
        self._direct(points, refine, inv8pimu, out)
        if self.frame is not None and frames is not None:  # the rods' images, each point on its rule
            level = self.frame.fine_points(points, self.walls).astype(np.int64)
            every = np.ones(len(points), bool)
            _sum_levels(points, every, level, self.frame, _image_sum, (inv8pimu, frames, offsets), out)
        for disk in self.disks if frames is not None else ():
            normals, centres = (np.array(v) for v in zip(*_mirrors(disk, self.walls), strict=True))
            levels = np.empty((points.shape[0], len(centres)), dtype=np.int64)
            _levels(points, centres, normals, np.full(len(centres), disk.radius), np.asarray(REACH), refine, levels)
            level = levels.max(axis=1).clip(refine)  # the nearest image's (on one: a point below the wall, NaN)
            every = np.ones(len(points), bool)
            _sum_levels(points, every, level, disk, _image_sum, (inv8pimu, frames, offsets), out)
        if self.walls is not None:
            height = points @ self.walls[:, :3].T - self.walls[:, 3]
            below = (height < -1e-12 * (1.0 + np.abs(self.walls[:, 3]))).any(axis=1)  # on a wall is in the fluid
            out[below] = np.nan
        return out

    def _direct(self, points, refine: int, inv8pimu: float, out) -> None:
        """out += the free-space part of every disk's density: on the disk, its own part exactly; elsewhere
        each point's rule (one compiled sum over the disks, the points split over the cores)."""
        centres = np.array([d.centre for d in self.disks]).reshape(-1, 3)
        normals = np.array([d.axes[:, 2] for d in self.disks]).reshape(-1, 3)
        radii = np.array([d.radius for d in self.disks], dtype=float)
        levels = np.empty((points.shape[0], len(self.disks)), dtype=np.int64)
        _levels(points, centres, normals, radii, np.asarray(REACH), refine, levels)
        sizes = np.array([r * a for r, a in map(level_points, range(LEVELS + refine))])
        groups = list(self.disks)
        if self.frame is not None:  # the rods: one more group, its levels its coarse and fine rules
            fine = self.frame.fine_points(points).astype(np.int64)
            levels = np.concatenate([levels, fine[:, None]], axis=1)
            groups.append(self.frame)
        parts, begin = [], np.zeros((len(groups), LEVELS + refine + 1), dtype=np.int64)
        count = pairs = 0  # pairs: the (point, point force) pairs
        for n, group in enumerate(groups):
            used = np.bincount(levels[:, n] + 1, minlength=LEVELS + refine + 1)[1:]
            if n < len(self.disks):
                pairs += int(used @ sizes)
            else:  # the rods: level 0 their coarse rule, 1 the fine
                pairs += int(used[0] * group.coarse[0].shape[0] + used[1] * group.fine[0].shape[0])
            for L in range(LEVELS + refine):
                begin[n, L] = count
                if used[L]:
                    parts.append(group.point_forces(L))
                    count += parts[-1][0].shape[0]
            begin[n, LEVELS + refine] = count
        X = np.ascontiguousarray(np.concatenate([p[0] for p in parts]).T) if parts else np.zeros((3, 0))
        F = np.ascontiguousarray(np.concatenate([p[1] for p in parts]).T) if parts else np.zeros((3, 0))
        chunks = _chunks(pairs)
        cuts = np.linspace(0, points.shape[0], chunks + 1).astype(int)
        blobs = np.array([0.0] * len(self.disks) + ([self.frame.blob**2] if self.frame is not None else []))

        def piece(lo, hi):
            _direct(points[lo:hi], levels[lo:hi], begin, X, F, blobs, inv8pimu, out[lo:hi])

        if chunks == 1:
            piece(0, points.shape[0])
        else:
            list(_pool().map(piece, cuts[:-1], cuts[1:]))
        for n, disk in enumerate(self.disks):
            on = levels[:, n] < 0
            if on.any():
                rel = (points[on] - disk.centre) / disk.radius
                out[on] += disk.own_velocity(rel @ disk.axes[:, 0], rel @ disk.axes[:, 1], self.mu)

    def moments(self, origin=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
        """(force (3,), first moment D (3, 3)) of the densities on the fluid: F = sum int f dA and
        D_jk = sum int f_j (y - origin)_k dA. D's antisymmetric part is the torque (T_i = eps_ijk D_kj),
        its symmetric traceless part the stresslet."""
        origin = np.asarray(origin, dtype=float)
        F, D = np.zeros(3), np.zeros((3, 3))
        parts = [disk.point_forces(MOMENT_LEVEL) for disk in self.disks]  # exact for these polynomial moments
        for X, f in parts + ([self.frame.coarse] if self.frame is not None else []):
            F += f.sum(axis=0)
            D += f.T @ (X - origin)
        return F, D

    def far_field(self, points, origin=(0.0, 0.0, 0.0)) -> np.ndarray:
        """The velocity of the densities' force and first moment at `origin` alone, free space: u_i = G_ij F_j
        - d_k G_ij D_jk, the leading terms far from the swimmer (1/r and 1/r^2)."""
        F, D = self.moments(origin)
        r = np.asarray(points, dtype=float).reshape(-1, 3) - np.asarray(origin, dtype=float)
        R = np.linalg.norm(r, axis=1)[:, None]
        e = r / R
        stokeslet = (F + e * (e @ F)[:, None]) / R
        # d_k G_ij D_jk: (-delta_ij r_k + delta_ik r_j + delta_jk r_i) / r^3 - 3 r_i r_j r_k / r^5
        Dk = np.einsum("jk,pk->pj", D, e)  # D_jk e_k
        Dj = np.einsum("jk,pj->pk", D, e)  # e_j D_jk
        tr = np.trace(D)
        eDe = np.einsum("pj,jk,pk->p", e, D, e)[:, None]
        grad = (-Dk + Dj + tr * e - 3.0 * e * eDe) / R**2
        return (stokeslet - grad) / (8.0 * math.pi * self.mu)


def _mirrors(disk: Disk, walls: np.ndarray):
    """(normal, centre) of the disk's mirror image in each wall."""
    for row in walls:
        n = row[:3]
        normal = disk.axes[:, 2] - 2.0 * (disk.axes[:, 2] @ n) * n
        yield normal, disk.centre - 2.0 * (disk.centre @ n - row[3]) * n


def _sum_levels(points, mask, level, disk: Disk, kernel, args, out) -> None:
    """out[mask] += the kernel's sum over the disk's point forces, each point on its level's rule; large
    sets split over the machine's cores (the kernels release the GIL)."""
    for L in np.unique(level[mask]):
        pick = np.flatnonzero(mask & (level == L))
        X, F = (np.ascontiguousarray(v) for v in disk.point_forces(int(L)))
        P = np.ascontiguousarray(points[pick].T)
        part = np.zeros((3, pick.size))
        chunks = _chunks(pick.size * X.shape[0])
        if chunks == 1:
            kernel(P, X, F, *args, part)
        else:
            cuts = np.linspace(0, pick.size, chunks + 1).astype(int)
            bounds = zip(cuts[:-1], cuts[1:], strict=True)
            pieces = [(np.ascontiguousarray(P[:, lo:hi]), np.zeros((3, hi - lo))) for lo, hi in bounds]

            def piece(job, X=X, F=F):
                kernel(job[0], X, F, *args, job[1])

            list(_pool().map(piece, pieces))
            part = np.concatenate([p[1] for p in pieces], axis=1)
        out[pick] += part.T


_WORKERS = max(1, min(4, os.cpu_count() or 1))
#: The (point, point force) pairs a thread sums at least: fewer, and starting it costs more than it saves.
PAIRS_PER_THREAD = 200_000


def _chunks(pairs: int) -> int:
    """How many threads share a sum over this many (point, point force) pairs."""
    return min(_WORKERS, max(1, pairs // PAIRS_PER_THREAD))


@functools.cache
def _pool() -> concurrent.futures.ThreadPoolExecutor:
    """The threads the compiled sums share (they release the GIL), started once: a tracer run asks for
    thousands of fields, and starting threads for each took half of a 10,000-point field's time."""
    return concurrent.futures.ThreadPoolExecutor(_WORKERS, thread_name_prefix="quadroar-flow")


def disk_states(scn: Scenario, position, quaternion, shape, rates, fluid=None):
    """(centres (4, 3), frames (4, 3, 3), twists (4, 6), wrenches on the fluid (4, 6), R, the body twist (6,)
    in body components) of the swimmer at a pose and shape state, world components, in the scenario's fluid
    (or `fluid`, the model it makes): the runs' own loads at one state (forces.state_loads), an external
    force's motion included (the flow of a pushed swimmer carries its force)."""
    fluid = scn.fluid() if fluid is None else fluid
    loads = forces.state_loads(scn.swimmer, fluid, position, quaternion, shape, rates, scn.external)
    Q = loads.Q[0]
    turn = lambda v: np.concatenate([v[:, :3] @ Q.T, v[:, 3:] @ Q.T], axis=1)  # noqa: E731 (body to world)
    return loads.centres[0], loads.frames[0], turn(loads.xi[0]), -turn(loads.wrench[0]), loads.R[0], loads.twist[0]


def densities(scn: Scenario, centres, frames, twists, wrenches, fluid=None):
    """(each disk's density coefficients (3, K) and degree, the rods' modes): the Stokes solution for
    ``stokes``, the isolated disk's density with the model's wrench for the others (module docstring);
    the rods' force and first moment (3, 2, 3) where stokes couples them (frame_flow.frame_flow's modes)."""
    fluid = scn.fluid() if fluid is None else fluid
    radii = np.full(4, scn.swimmer.a)
    if fluid.name == "stokes":
        solver = fluid.solver
        if fluid.walls is None:
            A, B = solver.galerkin(centres, frames, radii)
            degrees = [solver.resolution.degree] * 4
        else:
            A, B = solver.galerkin(centres, frames, radii, reduce=False)
            degrees = [_wall_degree(solver, c, f, a) for c, f, a in zip(centres, frames, radii, strict=True)]
        c = np.linalg.solve(A, B @ twists.reshape(-1))
        sizes = [3 * (d + 1) * (d + 2) // 2 for d in degrees]
        modes = None
        if c.size == sum(sizes) + stokes_rods.UNKNOWNS:  # the rods' (F, N) last, as (rod, component, mode)
            modes = c[sum(sizes) :].reshape(3, 3, 2).transpose(0, 2, 1)[list(stokes_rods.LINK_FIRST)]
            c = c[: sum(sizes)]
        if sum(sizes) != c.size:
            raise ArithmeticError("the Stokes system's layout does not match the disks' degrees")
        parts = np.split(c, np.cumsum(sizes)[:-1])
        return [(p.reshape(3, -1), d) for p, d in zip(parts, degrees, strict=True)], modes
    iso = Solver(fluid.mu, discretization.Resolution(1))
    out = []
    for n in range(4):
        A, B = iso.galerkin(centres[n : n + 1], frames[n : n + 1], radii[:1])
        AB = np.linalg.solve(A, B)
        c = AB @ np.linalg.solve(B.T @ AB, wrenches[n])
        out.append((c.reshape(3, -1), 1))
    return out, None


def _wall_degree(solver: near_wall.WallSolver, centre, frame, a) -> int:
    """A disk's degree in the near-wall solver's system (wall_galerkin's rule)."""
    gap, tilted, _, _ = wall_rules.nearest_wall(
        np.ascontiguousarray(centre), np.ascontiguousarray(frame), float(a), solver.walls
    )
    return int(wall_rules.disk_degree(solver.resolution.degree, gap, tilted and solver.graded))


def at_state(scn: Scenario, position, quaternion, shape, rates, time: float = 0.0, *, fluid=None) -> Snapshot:
    """The flow of the scenario's swimmer at a pose and shape state (shape (5,), rates (5,)); fluid: the model
    the scenario makes (scn.fluid()), made once by a caller that takes many instants."""
    fluid = scn.fluid() if fluid is None else fluid
    centres, frames, twists, wrenches, _, body = disk_states(scn, position, quaternion, shape, rates, fluid)
    dens, modes = densities(scn, centres, frames, twists, wrenches, fluid)
    disks = [Disk(centres[n], frames[n], scn.swimmer.a, twists[n], c, d) for n, (c, d) in enumerate(dens)]
    walls = np.array(scn.scene.walls, dtype=float) if scn.has_walls else None
    return Snapshot(
        disks,
        fluid.mu,
        walls,
        scn.fluid_model,
        float(time),
        np.array(position, dtype=float),
        np.array(quaternion, dtype=float),
        frame_flow.frame_flow(scn.swimmer, position, quaternion, shape, rates, body, modes),
    )


def snapshot(source, t: float, *, scenario: Scenario | None = None) -> Snapshot:
    """The flow at time t of a scenario (run by the analytic solver to t) or of a trajectory (at its
    sample t, with the scenario from its metadata or given)."""
    if isinstance(source, Trajectory):
        scn = scenario or _scenario_of(source)
        k = int(np.argmin(np.abs(source.t - t)))
        if abs(source.t[k] - t) > 1e-9 * scn.program.period:
            raise ValueError(f"t = {t:g} is not a sample of the trajectory (nearest {source.t[k]:g})")
        pose = (source.position[k], source.quaternion[k])
    else:
        scn = source if isinstance(source, Scenario) else _load(source)
        if not (math.isfinite(t) and t >= 0.0):
            raise ValueError(f"t = {t!r}: expected a finite time >= 0")
        if t > 0.0:
            traj = runner.run(dataclasses.replace(scn, thermal=None), "analytic", t=np.array([0.0, t]))
            if traj.t[-1] < t:
                raise ValueError(f"the swimmer reached a wall at t = {traj.t[-1]:g}, before t = {t:g}")
            pose = (traj.position[-1], traj.quaternion[-1])
        else:
            pose = (scn.position, scn.quaternion)
    shape, rates = scn.program.shape(np.array([float(t)]))
    return at_state(scn, *pose, shape[0], rates[0], time=t)


def flow(source, t: float, points, *, scenario: Scenario | None = None) -> np.ndarray:
    """The fluid velocity (P, 3) at points (P, 3) at time t, for a scenario or a trajectory (snapshot)."""
    return snapshot(source, t, scenario=scenario).velocity(points)


def _load(source) -> Scenario:
    from .scenario import load

    return load(str(source))


def _scenario_of(traj: Trajectory) -> Scenario:
    from .scenario import loads

    if "scenario" not in traj.metadata:
        raise ValueError("this trajectory has no scenario in its metadata: pass scenario=")
    return loads(traj.metadata["scenario"], source=traj.metadata.get("scenario_source"))
