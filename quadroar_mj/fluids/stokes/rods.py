"""The I-frame's rods in the free-space Galerkin system (geometry.frame_radius > 0): each link a line of
regularized Stokeslets whose force and first moment are unknowns, coupled with the disks' densities
(docs/frame.md, "Coupled with the disks in stokes").

Each rod (the front flange, the rear one, the body link: quadroar_rods) carries a linear force density,
f(s) = F / L + 12 s N / L^3 along it (s from -L/2 to L/2), whose six unknowns (F, N) are tested against
the rod's mean velocity U0 and its velocity's gradient U1 along it: the slender-body Galerkin equations of
the two lowest Legendre modes. Their self block is the rod's own mobility in the resistive model that
every fluid uses (resistance.rod_coefficients: along, across and turning, and the link's stretch,
along L^2 / 12), so that with the cross blocks left out the system is exactly the disks' and the frame's
resistive rods side by side. The cross blocks, rod to disk and rod to rod, are the Stokeslet regularized at
the rod's radius (Cortez, Fauci & Medovikov 2005): S_e(d) = ((r^2 + 2 e^2) I + d d^T) / (r^2 + e^2)^(3/2),
on the rod's graded rule (rod_rule) against each disk's rule (graded towards the rod where it comes
near). The rods touch: the link ends at the flanges' midpoints and the flanges at the disks' rims.

The rods' motion is a function of the disks' translations (a flange's mean velocity is its two disks',
its gradient their difference over their distance; the link's are the flanges'), so their Galerkin rows
load the disks' twists (loads), and the system's B^T A^-1 B is a 24 x 24 resistance of the disks with
the frame, coupled, within it. The solver hands out that resistance less the rods' resistive part
(uncouple), which every caller adds on its own (resistance.accumulate_frame, mj/frame.py): so every
caller keeps its frame, and gets the frame's hydrodynamic interactions through the disks' resistance.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.extending import overload

from ... import jit
from ...resistance import rod_coefficients
from . import rod_images, wall_rules

#: Unknowns of the three rods: each one's force F and first moment N, world components.
UNKNOWNS = 18
#: The rod's rule: panels graded geometrically by this ratio towards both its ends and its middle (where
#: the link meets a flange), down to the rod's radius; Gauss-Legendre nodes a panel, times the refinement.
GRADE = 0.25
PANEL_NODES = 6
#: A disk takes the rule graded towards a rod nearer than this (radii) to its rim; the default rule beyond.
GRADED_WITHIN = 2.0
#: ... and the rule is graded for a gap of at least this (radii)
RIM_SCALE = 0.05

#: The rods' parameters' layout (solver.Solver.rod, None without rods): their radius, their rule's
#: refinement, the disks' graded rules' refinement, the flange's disks' centre distance D and radius a for
#: which the blocks between a flange and its own disks are cached (0: none), then those blocks (2, 3K, 6:
#: own_block at side -1, +1).
HEAD = 5
#: numba's options for the dispatchers below (the kernels' own).
_OPTIONS = {"nogil": True, "error_model": "numpy"}

#: The disks of each rod (the front flange 0-1, the rear one 2-3, the link between the flanges' midpoints).
FLANGES = ((0, 1), (2, 3))
#: This module's rods in frame_flow.rods' order (the link, the front flange, the rear one).
LINK_FIRST = (2, 0, 1)


def unknowns(rod, n):
    """The rods' unknowns in a system of n disks: UNKNOWNS for the four disks of a Quadroar with rods (rod:
    Solver.rod), 0 without (rod None). couple and uncouple_maybe choose as this does, when a kernel is
    compiled (the overloads below), so that a frameless solver's kernels never compile the rods' code: 13 s
    of every first Stokes run (18 s against 31 s)."""
    return UNKNOWNS if rod is not None and n == 4 else 0


def couple(centres, frames, radii, mu, X, Wp, degree, C, rod, A, B):
    """add_rods, for four disks with rods (unknowns)."""
    if unknowns(rod, radii.shape[0]):
        add_rods(centres, frames, radii, mu, X, Wp, degree, C, rod, A, B)


def couple_at(centres, frames, radii, mu, X, Wp, degree, C, rod, start, walls, A, B):
    """add_rods_at, for four disks with rods (unknowns)."""
    if unknowns(rod, radii.shape[0]):
        add_rods_at(centres, frames, radii, mu, X, Wp, degree, C, rod, start, walls, A, B)


def clear_maybe(centres, radii, rod, walls) -> bool:
    """clear_of_walls, for four disks with rods; True without."""
    return not unknowns(rod, radii.shape[0]) or clear_of_walls(centres, radii, rod[0], walls)


def uncouple_maybe(centres, radii, mu, rod, R):
    """uncouple, for four disks with rods."""
    if unknowns(rod, radii.shape[0]):
        uncouple(centres, radii, mu, rod[0], R)


def parameters(mu, frame_radius, degree, C, flange, disk_refine, rod_refine):
    """The rods' parameters (HEAD's layout) for a solver of that degree and basis C (discretization.basis),
    with the own blocks of a flange (2 b, a) cached (own_block; None: none cached), or None for
    frame_radius 0 (no rods)."""
    if not frame_radius > 0.0:
        return None
    own = np.zeros((2, 3 * C.shape[1], 6))
    D, a = (0.0, 0.0) if flange is None else (float(flange[0]), float(flange[1]))
    if D > 0.0:
        for k, side in enumerate((-1, 1)):
            own_block(a, D, side, frame_radius, degree, C, disk_refine, rod_refine, mu, own[k])
    return np.concatenate([[frame_radius, float(rod_refine), float(disk_refine), D, a], own.ravel()])


def _none(rod) -> bool:
    return isinstance(rod, numba.types.NoneType)


@overload(unknowns, jit_options=_OPTIONS)
def _unknowns(rod, n):
    if _none(rod):
        return lambda rod, n: 0
    return lambda rod, n: UNKNOWNS if n == 4 else 0


@overload(couple, jit_options=_OPTIONS)
def _couple(centres, frames, radii, mu, X, Wp, degree, C, rod, A, B):
    if _none(rod):
        return lambda centres, frames, radii, mu, X, Wp, degree, C, rod, A, B: None

    def impl(centres, frames, radii, mu, X, Wp, degree, C, rod, A, B):
        if radii.shape[0] == 4:
            add_rods(centres, frames, radii, mu, X, Wp, degree, C, rod, A, B)

    return impl


@overload(couple_at, jit_options=_OPTIONS)
def _couple_at(centres, frames, radii, mu, X, Wp, degree, C, rod, start, walls, A, B):
    if _none(rod):
        return lambda centres, frames, radii, mu, X, Wp, degree, C, rod, start, walls, A, B: None

    def impl(centres, frames, radii, mu, X, Wp, degree, C, rod, start, walls, A, B):
        if radii.shape[0] == 4:
            add_rods_at(centres, frames, radii, mu, X, Wp, degree, C, rod, start, walls, A, B)

    return impl


@overload(clear_maybe, jit_options=_OPTIONS)
def _clear_maybe(centres, radii, rod, walls):
    if _none(rod):
        return lambda centres, radii, rod, walls: True
    return lambda centres, radii, rod, walls: radii.shape[0] != 4 or clear_of_walls(centres, radii, rod[0], walls)


@overload(uncouple_maybe, jit_options=_OPTIONS)
def _uncouple_maybe(centres, radii, mu, rod, R):
    if _none(rod):
        return lambda centres, radii, mu, rod, R: None

    def impl(centres, radii, mu, rod, R):
        if radii.shape[0] == 4:
            uncouple(centres, radii, mu, rod[0], R)

    return impl


@jit.kernel
def quadroar_rods(centres, radii, rc, rt, rl, coef):
    """The I-frame's three rods from the four disks' centres (the swimmer's order: resistance.disk_kinematics):
    centres rc (3, 3), unit axes rt (3, 3), lengths rl (3,), and coef (3, 2, 4): the rod's mean velocity
    U0 = sum_n coef[r, 0, n] v_n and its gradient along it U1 = sum_n coef[r, 1, n] v_n, from the disks'
    translations v_n. A flange runs from rim to rim along its disks' common diameter; the link from the
    rear flange's midpoint to the front one's."""
    coef[:] = 0.0
    for r in range(2):
        p, q = FLANGES[r]
        D = 0.0
        for c in range(3):
            rc[r, c] = 0.5 * (centres[p, c] + centres[q, c])
            D += (centres[p, c] - centres[q, c]) ** 2
        D = math.sqrt(D)
        for c in range(3):
            rt[r, c] = (centres[p, c] - centres[q, c]) / D
        rl[r] = D - radii[p] - radii[q]
        coef[r, 0, p] = coef[r, 0, q] = 0.5
        coef[r, 1, p], coef[r, 1, q] = 1.0 / D, -1.0 / D
    D = 0.0
    for c in range(3):
        rc[2, c] = 0.5 * (rc[0, c] + rc[1, c])
        D += (rc[0, c] - rc[1, c]) ** 2
    D = math.sqrt(D)
    for c in range(3):
        rt[2, c] = (rc[0, c] - rc[1, c]) / D
    rl[2] = D
    for n in range(4):
        coef[2, 0, n] = 0.25
        coef[2, 1, n] = (0.5 if n < 2 else -0.5) / D


@jit.kernel
def rod_rule(length, eps, refine):
    """(s, w): the rod's rule on [-L/2, L/2], composite Gauss-Legendre on panels graded geometrically
    (GRADE) towards both ends and the middle until the smallest is at most the radius eps, where the
    regularized kernel varies fastest (at the junctions); ceil(PANEL_NODES refine) nodes a panel."""
    H = 0.5 * length
    levels = max(1, math.ceil(math.log(eps / (0.5 * H)) / math.log(GRADE)))
    breaks = np.empty(2 * levels + 3)  # 0, then up to H/2 geometrically, then down to H from H/2
    breaks[0] = 0.0
    for k in range(levels):
        breaks[1 + k] = 0.5 * H * GRADE ** (levels - k)
    breaks[levels + 1] = 0.5 * H
    for k in range(levels):
        breaks[levels + 2 + k] = H - 0.5 * H * GRADE ** (k + 1)
    breaks[2 * levels + 2] = H
    g = math.ceil(PANEL_NODES * refine)
    u, wu = wall_rules.gauss_legendre(g)
    panels = 2 * levels + 2
    s = np.empty(2 * panels * g)
    w = np.empty(2 * panels * g)
    i = 0
    for side in (1.0, -1.0):
        for p in range(panels):
            lo, hi = breaks[p], breaks[p + 1]
            for j in range(g):
                s[i] = side * (0.5 * (lo + hi) + 0.5 * (hi - lo) * u[j])
                w[i] = 0.5 * (hi - lo) * wu[j]
                i += 1
    return s, w


@jit.kernel
def _rod_points(centre, axis, length, eps, refine):
    """The rod's nodes Y (S, 3) and its weighted modes Wr (S, 2): w 1/L and w 12 s / L^3."""
    s, w = rod_rule(length, eps, refine)
    S = s.shape[0]
    Y = np.empty((S, 3))
    Wr = np.empty((S, 2))
    for i in range(S):
        for c in range(3):
            Y[i, c] = centre[c] + s[i] * axis[c]
        Wr[i, 0] = w[i] / length
        Wr[i, 1] = 12.0 * s[i] * w[i] / length**3
    return Y, Wr


#: The upper triangle of a symmetric 3 x 3, row by row (line_block's kernel entries).
_ROW = (0, 0, 0, 1, 1, 2)
_COL = (0, 1, 2, 1, 2, 2)


@jit.kernel(fastmath=jit.FINITE)
def line_block(X, Wm, Em, Y, Wr, eps, inv8pimu, out):
    """out (3K, 6) += the Galerkin block between a body's density (points X (Q, 3), weighted basis
    Wm (Q, K), axes Em (3, 3) as columns) and a rod's (nodes Y (S, 3), weighted modes Wr (S, 2), world
    axes) through the Stokeslet regularized at eps: out_(a K + j),(2 b + k) = sum_qi Wm_qj e_a . S_e(X_q -
    Y_i) e_b Wr_ik. A rod's own points and modes as (X, Wm) with Em the identity give the block between
    two rods, in the rods' layout (2 b + k)."""
    Q = Wm.shape[0]
    S = Y.shape[0]
    e2 = eps * eps
    T = np.empty((3, 3, 2))
    ker = np.empty(6)
    for q in range(Q):
        T[:] = 0.0
        x0, x1, x2 = X[q, 0], X[q, 1], X[q, 2]
        for i in range(S):
            d0, d1, d2 = x0 - Y[i, 0], x1 - Y[i, 1], x2 - Y[i, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            h = 1.0 / ((r2 + e2) * math.sqrt(r2 + e2))
            iso = (r2 + 2.0 * e2) * h
            ker[0], ker[1], ker[2] = iso + d0 * d0 * h, d0 * d1 * h, d0 * d2 * h
            ker[3], ker[4], ker[5] = iso + d1 * d1 * h, d1 * d2 * h, iso + d2 * d2 * h
            for m in range(6):  # the kernel's upper triangle, row by row
                T[_ROW[m], _COL[m], 0] += ker[m] * Wr[i, 0]
                T[_ROW[m], _COL[m], 1] += ker[m] * Wr[i, 1]
        for k in range(2):  # the kernel is symmetric
            T[1, 0, k], T[2, 0, k], T[2, 1, k] = T[0, 1, k], T[0, 2, k], T[1, 2, k]
        rod_images.spread(T, Em, Wm, q, inv8pimu, out)


@jit.kernel
def rod_resistances(mu, radius, length, axis, out, inverse=False):
    """out (2, 3, 3): the rod's resistive model in its two modes, F = out[0] U0 (along and across) and
    N = out[1] U1 (turning across, the stretch along: along L^2 / 12, its along resistance spread as
    the velocity s U1 . t); inverse: their inverses, the rod's mobility in its modes."""
    along, across, turn, _ = rod_coefficients(mu, radius, length)
    par = (along, along * length * length / 12.0)
    perp = (across, turn)
    for k in range(2):
        p, q = (1.0 / par[k], 1.0 / perp[k]) if inverse else (par[k], perp[k])
        for i in range(3):
            for j in range(3):
                tt = axis[i] * axis[j]
                out[k, i, j] = p * tt + q * ((1.0 if i == j else 0.0) - tt)


@jit.kernel
def _self_block(mu, radius, length, axis, out):
    """out (6, 6) = the rod's mobility in its modes (rod_resistances inverted), the rods' layout (2 b + k)."""
    mob = np.empty((2, 3, 3))
    rod_resistances(mu, radius, length, axis, mob, True)
    for i in range(3):
        for j in range(3):
            for k in range(2):
                out[2 * i + k, 2 * j + k] = mob[k, i, j]
                out[2 * i + k, 2 * j + 1 - k] = 0.0


@jit.kernel
def _graded_block(centre, E, a, degree, C, disk_refine, Y, Wr, eps, inv8pimu, out):
    """line_block with the disk on the rule graded towards the rod's nearest node (wall_rules.graded_rule,
    for a gap of at least RIM_SCALE; the default rule beyond GRADED_WITHIN); False if the rod is so far
    that the default rule serves (nothing added)."""
    gap, phi = rod_images.nearest(centre, E, a, Y)
    if gap >= GRADED_WITHIN * a:
        return False
    Xn, Wn = rod_images.graded_disk(centre, E, a, degree, C, disk_refine, max(gap / a, RIM_SCALE), phi)
    line_block(Xn, Wn, E, Y, Wr, eps, inv8pimu, out)
    return True


@jit.kernel
def own_block(a, D, side, eps, degree, C, disk_refine, rod_refine, mu, out):
    """out (3K, 6) = the block between a disk and its own flange's rod in the disk's axes (centre 0): the
    rod runs along the disk's i2 from its rim, its centre at side D / 2 i2 (side -1: the disk on the
    flange's + side). The disk turns about that axis, so the block is the same at every hinge angle: the
    solver caches it (Solver's flange) and turns the rod's components into the world (add_rods)."""
    out[:] = 0.0
    rc = np.zeros(3)
    rc[1] = 0.5 * side * D
    t = np.zeros(3)
    t[1] = 1.0
    Y, Wr = _rod_points(rc, t, D - 2.0 * a, eps, rod_refine)
    inv8pimu = 1.0 / (8.0 * math.pi * mu)
    if not _graded_block(np.zeros(3), np.eye(3), a, degree, C, disk_refine, Y, Wr, eps, inv8pimu, out):
        raise ValueError("a flange's own disk is nearer its rod than GRADED_WITHIN")


@jit.kernel
def _cached(rod, D, a, t, E):
    """Whether rod holds the own blocks for a flange of disks D apart, of radius a, along t, for a disk
    of axes E whose i2 is t."""
    if rod[3] == 0.0 or abs(D - rod[3]) > 1e-9 * D or a != rod[4]:
        return False
    return t[0] * E[0, 1] + t[1] * E[1, 1] + t[2] * E[2, 1] > 1.0 - 1e-12


@jit.kernel
def _mirror(A, i0, j0, m, n):
    """A[j0 + j, i0 + i] = A[i0 + i, j0 + j] for the block m x n at (i0, j0): the system is symmetric."""
    for i in range(m):
        for j in range(n):
            A[j0 + j, i0 + i] = A[i0 + i, j0 + j]


@jit.kernel
def add_rods(centres, frames, radii, mu, X, Wp, degree, C, rod, A, B):
    """Fill the rods' rows and columns of A (3KN + 18) and B (3KN + 18, 24), after the disks' (X, Wp: each
    disk's default rule, solver.assemble): the rods' self blocks, their blocks with the disks and with each
    other, and their rows of B (loads). rod: Solver.rod (HEAD's layout)."""
    M = 3 * Wp.shape[2]
    start = np.arange(radii.shape[0] + 1) * M
    add_rods_at(centres, frames, radii, mu, X, Wp, degree, C, rod, start, (np.zeros((0, 3, 3)), np.zeros(0)), A, B)


@jit.kernel
def add_rods_at(centres, frames, radii, mu, X, Wp, degree, C, rod, start, walls, A, B):
    """add_rods for a system whose disk n has the rows start[n] + alpha N_n + i (N_n = (start[n + 1] -
    start[n]) / 3), the rods' after start[N]: the rods couple to each disk's first K densities (those of
    degree, with the basis C, on the default rule X[n], Wp[n]: arrays or lists), and with walls (frames,
    offsets: images.py; none in free space) every block has the walls' images too (rod_images.py,
    near_wall.wall_galerkin)."""
    eps, refine, disk_refine = rod[0], rod[1], rod[2]
    N = radii.shape[0]
    K = (degree + 1) * (degree + 2) // 2
    M = 3 * K
    own = rod[HEAD : HEAD + 2 * M * 6].reshape((2, M, 6))
    base = start[N]
    inv8pimu = 1.0 / (8.0 * math.pi * mu)
    rc, rt, rl = np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    coef = np.empty((3, 2, 4))
    quadroar_rods(centres, radii, rc, rt, rl, coef)
    eye = np.eye(3)
    wf, wo = walls
    nodes = [_rod_points(rc[r], rt[r], rl[r], eps, refine) for r in range(3)]
    # for the walls' images, smooth along the rod on the scale of its height above them
    nodes_a_panel = math.ceil(PANEL_NODES * refine)
    mirrored = nodes  # unused without walls (line_image_block adds nothing)
    if wf.shape[0] > 0:
        mirrored = [rod_images.image_points(rc[r], rt[r], rl[r], nodes_a_panel, wf, wo) for r in range(3)]
    blk = np.empty((M, 6))
    for r in range(3):
        rows = base + 6 * r
        Y, Wr = nodes[r]
        Yi, Wi = mirrored[r]
        _self_block(mu, eps, rl[r], rt[r], A[rows : rows + 6, rows : rows + 6])
        rod_images.line_image_block(Yi, Wi, eye, Yi, Wi, wf, wo, inv8pimu, A[rows : rows + 6, rows : rows + 6])
        for s in range(r):  # the rods with each other
            cols = base + 6 * s
            rr = A[rows : rows + 6, cols : cols + 6]
            line_block(Y, Wr, eye, nodes[s][0], nodes[s][1], eps, inv8pimu, rr)
            rod_images.line_image_block(Yi, Wi, eye, mirrored[s][0], mirrored[s][1], wf, wo, inv8pimu, rr)
            _mirror(A, rows, cols, 6, 6)
        for n in range(N):  # the disks with the rod
            blk[:] = 0.0
            E = frames[n]
            side = -1 if r < 2 and n == FLANGES[r][0] else (1 if r < 2 and n == FLANGES[r][1] else 0)
            if side != 0 and _cached(rod, rl[r] + 2.0 * radii[n], radii[n], rt[r], E):
                cache = own[(side + 1) // 2]  # the rod's components in the disk's axes, turned into the world
                for b in range(3):
                    for k in range(2):
                        for i in range(M):
                            blk[i, 2 * b + k] += (
                                cache[i, k] * E[b, 0] + cache[i, 2 + k] * E[b, 1] + cache[i, 4 + k] * E[b, 2]
                            )
            elif not _graded_block(centres[n], E, radii[n], degree, C, disk_refine, Y, Wr, eps, inv8pimu, blk):
                line_block(X[n], Wp[n], E, Y, Wr, eps, inv8pimu, blk)
            if wf.shape[0] > 0:
                rod_images.image_block(
                    centres[n],
                    E,
                    radii[n],
                    degree,
                    C,
                    disk_refine,
                    X[n],
                    Wp[n],
                    Yi,
                    Wi,
                    wf,
                    wo,
                    inv8pimu,
                    GRADED_WITHIN,
                    RIM_SCALE,
                    blk,
                )
            Nn = (start[n + 1] - start[n]) // 3
            for al in range(3):
                for j in range(K):
                    for c in range(6):
                        A[start[n] + al * Nn + j, rows + c] = blk[al * K + j, c]
                        A[rows + c, start[n] + al * Nn + j] = blk[al * K + j, c]
        for b in range(3):  # the rod's modes load the disks' translations
            for k in range(2):
                for n in range(4):
                    B[rows + 2 * b + k, 6 * n + b] = coef[r, k, n]


@jit.kernel
def clear_of_walls(centres, radii, eps, walls):
    """Whether the rods of radius eps clear the walls (rod_images.clear)."""
    rc, rt, rl = np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    quadroar_rods(centres, radii, rc, rt, rl, np.empty((3, 2, 4)))
    return rod_images.clear(rc, rt, rl, eps, walls)


@jit.kernel
def uncouple(centres, radii, mu, eps, R):
    """R (24, 24) -= the rods' resistive part, sum over rods of L^T R_rod L (rod_resistances through their
    loads, quadroar_rods): what every caller adds as the frame of its own (resistance.accumulate_frame)."""
    rc, rt, rl = np.empty((3, 3)), np.empty((3, 3)), np.empty(3)
    coef = np.empty((3, 2, 4))
    quadroar_rods(centres, radii, rc, rt, rl, coef)
    Rr = np.empty((2, 3, 3))
    for r in range(3):
        rod_resistances(mu, eps, rl[r], rt[r], Rr)
        for k in range(2):
            for m in range(4):
                for n in range(4):
                    f = coef[r, k, m] * coef[r, k, n]
                    if f == 0.0:
                        continue
                    for i in range(3):
                        for j in range(3):
                            R[6 * m + i, 6 * n + j] -= f * Rr[k, i, j]
