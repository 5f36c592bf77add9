"""The Stokes model near no-slip walls: the solver (WallSolver) and its compiled path (wall_galerkin,
wall_resistance), with the image kernels of images.py and the rules of wall_rules.py. MuJoCo's native
callback and engine plugin step the same solver in C (mj/native/stokes_walls.c, to round-off)."""

from __future__ import annotations

import functools
import math

import numpy as np

from ... import jit
from ...walls import normalise_walls, rim_gaps_many
from . import discretization, images, own_table, rod_images, rods, solver, wall_rules

#: Two disks whose centres are nearer than CLOSE times the sum of their radii interact at their full degrees;
#: any others at the degree of a disk far from the walls (wall_galerkin).
CLOSE = 2.5


class WallSolver:
    """The grand resistance of disks in Stokes flow above no-slip plane walls (module docstring).

    walls: rows (n1, n2, n3, offset), the plane n.x = offset with the fluid on n.x > offset (walls.py).
    Each disk's degree follows its rim gap g to the nearest wall (disk_degree): resolution.degree for g < FILM a,
    one less for g < NEAR a and two less for g < MIDDLE a (at least 4 both), four less (at least
    discretization.DEFAULT_DEGREE) beyond, where the walls' effect on the density is smooth; at the default every
    entry of one disk's R is then within 0.28 % of the converged value at g = 0.1 a, 0.17 % at 0.15-0.4 a
    and 0.15 % at 0.4-2 a (docs/stokes.md), and raising the resolution past 6 raises every disk's degree. Its own
    image block uses a rule refined as it nears a wall: about 1.5 / g radial and 6 / g angular points,
    half as many again as g falls from 0.1 to 0.02 (the film), times `refine`. With graded (the default), a
    disk tilted by GRADED_TILT or more from the one wall near it (nearest_wall) takes the graded rule
    instead where that has fewer points (80 at 0.2 a instead of 240, 196 at 0.1 a instead of 900, 400 at
    0.05 a instead of 5400, times refine squared), within 3e-5 of the uniform one, and one degree less from
    TILTED_FROM to MIDDLE, where its error stays below a flat disk's at the same gap. graded=False: the
    uniform rule and the gap's degree at every tilt (the reference; wall_table's solver).

    The assembly and the solve are compiled end to end (wall_resistance, from the flat ``params``) for the
    analytic solver; MuJoCo's native callback runs them in C from the same ``params``
    (mj/native/stokes_walls.c, fluids.stokes.NEAR_WALL_ENTRY), so that its first run compiles no kernel.
    """

    def __init__(
        self,
        mu: float,
        walls,
        resolution: discretization.Resolution = discretization.Resolution(discretization.DEFAULT_WALL_DEGREE),
        *,
        refine: float = 1.0,
        graded: bool = True,
        table: bool = True,
        frame_radius: float = 0.0,
        flange: tuple[float, float] | None = None,
        rod_refine: float = 1.0,
        pair_refine: float = solver.PAIR_REFINE,
    ):
        """frame_radius, flange, rod_refine, pair_refine: the I-frame's rods coupled with the disks, as in
        solver.Solver, with the walls' images in every block of theirs (rods.add_rods_at), at the degree of
        a disk far from the walls; 0: no rods."""
        if not mu > 0:
            raise ValueError(f"viscosity must be positive, got {mu!r}")
        if not frame_radius >= 0:
            raise ValueError(f"the frame's radius must be zero or positive, got {frame_radius!r}")
        self.mu = float(mu)
        self.resolution = resolution
        self.walls = normalise_walls(walls)
        self.refine = float(refine)
        self.graded = bool(graded)
        # the lone disks' own blocks from own_table where it serves: one wall, the default settings
        self.table = bool(table) and len(self.walls) == 1 and self.refine == 1.0 and self.graded
        self.table = self.table and resolution.degree == own_table.TOP
        own = own_table.packed() if self.table else None
        self.params = _pack(
            self.walls, images.wall_frames(self.walls), self.refine, resolution.degree, self.graded, own
        )
        self.frame_radius = float(frame_radius)
        far = wall_rules.disk_degree(resolution.degree, math.inf)
        #: the frame's rods (rods.HEAD's layout, at the far degree), None without
        self.rod = rods.parameters(
            self.mu, self.frame_radius, far, discretization.basis(far), flange, float(pair_refine), rod_refine
        )
        self._with_rods = None  # native_params(rods=True)

    def degree(self, gap: float, tilted: bool = False) -> int:
        """The density's degree on a disk whose rim is `gap` radii from the nearest wall; tilted: the disk
        is tilted by GRADED_TILT or more from that wall, the others MIDDLE radii or more off (with
        graded)."""
        return wall_rules.disk_degree(self.resolution.degree, gap, tilted and self.graded)

    def gaps(self, centres, frames, radii) -> np.ndarray:
        """(N,) each disk's rim gap to the nearest wall (walls.rim_gap), negative if it crosses one."""
        out = np.empty(len(radii))
        rim_gaps_many(
            np.ascontiguousarray(radii, dtype=float),
            np.ascontiguousarray(frames, dtype=float),
            np.ascontiguousarray(centres, dtype=float),
            self.walls,
            out,
        )
        return out

    @staticmethod
    def _inputs(centres, frames, radii):
        return (
            np.ascontiguousarray(centres, dtype=float).reshape(-1, 3),
            np.ascontiguousarray(frames, dtype=float).reshape(-1, 3, 3),
            np.ascontiguousarray(radii, dtype=float).reshape(-1),
        )

    def galerkin(self, centres, frames, radii, *, reduce: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) as solver.Solver.galerkin, with the walls' images, each disk at its own degree: R is
        B^T A^-1 B. reduce: a disk's densities above the far degree eliminated where they couple to its own
        alone (wall_galerkin); False: the full system."""
        centres, frames, radii = self._inputs(centres, frames, radii)
        A, B, status = wall_galerkin(centres, frames, radii, self.mu, self.params, reduce, self.rod)
        if status != _OK:
            raise self.refusal(status, centres, frames, radii)
        return A, B

    def resistance(self, centres, frames, radii) -> np.ndarray:
        """R (6N, 6N), symmetric positive definite: the wrenches on the disks are -R times their twists."""
        centres, frames, radii = self._inputs(centres, frames, radii)
        R = np.empty((6 * radii.size, 6 * radii.size))
        status = wall_resistance(centres, frames, radii, self.mu, self.params, R, self.rod)
        if status != _OK:
            raise self.refusal(status, centres, frames, radii)
        return R

    def refusal(self, status: int, centres, frames, radii) -> ValueError:
        """The error for a failed resistance (wall_resistance's status, or the C entry point's: the same
        numbers)."""
        if status == _TOUCH:
            return ValueError("a disk touches or crosses a wall: the Stokes solution needs a gap")
        if status == _ROD_TOUCH:
            return ValueError(
                f"a rod of the frame comes within {rod_images.CLEARANCE:g} of its radii (geometry.frame_radius "
                f"{self.frame_radius:g}) of a wall, where its slender-body images no longer hold: keep the frame "
                "farther from the walls, or make it thinner"
            )
        if status == _INDEFINITE:
            gap = self.gaps(centres, frames, radii).min()
            return ValueError(
                f"the near-wall Galerkin matrix is not positive definite at a rim gap of {gap:.3g}: the image "
                f"quadrature is too coarse there (refine = {self.refine:g}); raise refine, or keep the disks "
                "farther from the walls"
            )
        return ValueError(f"the near-wall resistance failed (status {status}: out of memory)")

    def native_params(self, rods: bool = False) -> np.ndarray:
        """The flat array the C entry point reads (the same as wall_resistance's); rods: wall_rods_cfunc's,
        the size of params, params, then the rods' (rod)."""
        if not rods:
            return self.params
        if self.rod is None:
            raise ValueError("this solver has no rods (frame_radius 0)")
        if self._with_rods is None:  # once: the entry points keep its address
            self._with_rods = np.ascontiguousarray(np.concatenate([[self.params.size], self.params, self.rod]))
        return self._with_rods


# --- the compiled path ----------------------------------------------------------------------------------
# params (flat float64): W, refine, the largest degree pf, graded (1: the graded rule where it serves,
# own_rule; 0: the uniform one always), the offset of own_table's section (0: none); for each degree
# d = 1..pf the offsets of its basis coefficients C (K x K, monomials to the orthonormal basis), self block
# A0 (3K x 3K), moments (3 x K) and default rule's points (xi, eta, w: 3 x Q, discretization.Resolution(d)
# .rule(), the free-space solver's own), Q, and the product rule (radial, angular) the refined image rules
# start from: seven numbers; then the walls (W x 4), their frames (W x 3 x 3) and offsets (W); then the
# degrees' arrays; then own_table.packed(), if the solver takes it.
_HEAD = 5


_ROW = 7


_OK, _TOUCH, _INDEFINITE = 0, 1, 2
#: a rod of the frame comes nearer a wall than rod_images.CLEARANCE of its radii (the numba path alone: the C
#: has no rods)
_ROD_TOUCH = 4


@functools.cache
def _degrees(top: int) -> tuple:
    """Each degree's arrays for params, up to top: (basis, self block, moments, default rule), its rule's
    size and its product rule's points; made once a resolution (a solver a MuJoCo run otherwise spends a
    millisecond on its rules)."""
    out = []
    for d in range(1, top + 1):
        rule = np.concatenate(discretization.Resolution(d).rule())
        parts = (
            discretization.basis(d).ravel(),
            discretization.self_block(d).ravel(),
            discretization.moments(d).ravel(),
            rule,
        )
        out.append((parts, rule.size // 3, discretization.default_points(d)))
    return tuple(out)


def _pack(walls, frames, refine: float, top: int, graded: bool = True, own=None) -> np.ndarray:
    head = [float(len(walls)), float(refine), float(top), 1.0 if graded else 0.0, 0.0]
    table, data = [], []
    start = _HEAD + _ROW * top + walls.size + frames.size + len(walls)
    for parts, Q, points in _degrees(top):
        offsets = np.cumsum([0] + [p.size for p in parts[:-1]]) + start + sum(x.size for x in data)
        table += [*offsets.tolist(), Q, *points]
        data += parts
    flat = np.concatenate([head, table, walls.ravel(), frames.ravel(), walls[:, 3], *data])
    if own is not None:  # own_table's section last, its offset in the head
        flat = np.concatenate([flat, own])
        flat[4] = flat.size - own.size
    return np.ascontiguousarray(flat, dtype=float)


@jit.kernel
def _unpack(p, d):
    """Degree d's (C, A0, moments, default rule (3, Q), radial, angular) from params."""
    K = (d + 1) * (d + 2) // 2
    row = _HEAD + _ROW * (d - 1)
    oc, oa, om, orule, Q = int(p[row]), int(p[row + 1]), int(p[row + 2]), int(p[row + 3]), int(p[row + 4])
    C = p[oc : oc + K * K].reshape((K, K))
    A0 = p[oa : oa + 9 * K * K].reshape((3 * K, 3 * K))
    mom = p[om : om + 3 * K].reshape((3, K))
    rule = p[orule : orule + 3 * Q].reshape((3, Q))
    return C, A0, mom, rule, int(p[row + 5]), int(p[row + 6])


@jit.kernel
def _eliminate(M, nl, K, Kl):
    """M (3K, 3K), a disk's own block in the layout rows (alpha, i), reduced to its low densities
    (i < Kl, nl = 3 Kl of them): the Schur complement S = M_LL - M_LH M_HH^-1 M_HL (nl, nl), or an empty
    array if M is not positive definite. One Cholesky factor of M ordered high densities first: its
    trailing block L22 is S's factor, S = L22 L22^T."""
    n = 3 * K
    nh = n - nl
    order = np.empty(n, dtype=np.int64)
    for al in range(3):
        for i in range(K):
            order[al * Kl + i if i < Kl else nl + al * (K - Kl) + i - Kl] = al * K + i
    L = np.empty((n, n))
    for r in range(n):  # the high densities first
        rr = order[(r + nl) % n]
        for c in range(r + 1):
            L[r, c] = M[rr, order[(c + nl) % n]]
    if not solver.cholesky(L):
        return np.empty((0, 0))
    S = np.empty((nl, nl))
    for a in range(nl):
        ra = L[nh + a, nh:]
        for b in range(a + 1):
            rb = L[nh + b, nh:]
            acc = 0.0
            for k in range(b + 1):
                acc += ra[k] * rb[k]
            S[a, b] = acc
            S[b, a] = acc
    return S


@jit.kernel
def wall_galerkin(centres, frames, radii, mu, p, reduce=True, rod=None):
    """(A, B, status) of disks above the walls in params (WallSolver), each disk at its own degree; status
    _OK, _TOUCH (a disk touches or crosses a wall: A, B empty), _ROD_TOUCH (a rod of the frame does) or
    _INDEFINITE. rod: WallSolver.rod (the frame's rods, rods.py: their rows last; None: none).

    Between two disks that are not close (CLOSE) the densities interact at the degree of a disk far from
    the walls, so a disk's higher densities couple to its own alone when it has no close neighbour; with
    reduce they are eliminated on the disk (its own block's Schur complement, exact: the rigid motions do
    not load them) and the system is that of its lower densities; without, the full system."""
    n = radii.shape[0]
    W, refine, top, graded = int(p[0]), p[1], int(p[2]), p[3] != 0.0
    o = _HEAD + _ROW * top
    walls = p[o : o + 4 * W].reshape((W, 4))
    wframes = p[o + 4 * W : o + 13 * W].reshape((W, 3, 3))
    offsets = p[o + 13 * W : o + 14 * W]
    gaps = np.empty(n)
    rim_gaps_many(radii, frames, centres, walls, gaps)
    far = wall_rules.disk_degree(top, math.inf)
    Kf = (far + 1) * (far + 2) // 2
    degrees = np.empty(n, dtype=np.int64)
    tilted = np.zeros(n, dtype=np.bool_)  # each disk's tilt to the wall near it (nearest_wall)
    sin_tilt = np.empty(n)
    phi0 = np.empty(n)
    for k in range(n):
        if not gaps[k] > 0.0:
            return np.empty((0, 0)), np.empty((0, 0)), _TOUCH
        _, t, sin_tilt[k], phi0[k] = wall_rules.nearest_wall(centres[k], frames[k], radii[k], walls)
        tilted[k] = t and graded
        degrees[k] = wall_rules.disk_degree(top, gaps[k] / radii[k], tilted[k])
    # two disks are close when their centres are nearer than CLOSE times the sum of their radii
    close = np.zeros((n, n), dtype=np.bool_)
    lone = np.ones(n, dtype=np.bool_)  # no close neighbour
    for k in range(n):
        for m in range(k + 1, n):
            dist = math.sqrt(
                (centres[k, 0] - centres[m, 0]) ** 2
                + (centres[k, 1] - centres[m, 1]) ** 2
                + (centres[k, 2] - centres[m, 2]) ** 2
            )
            if dist < CLOSE * (radii[k] + radii[m]):
                close[k, m] = close[m, k] = True
                lone[k] = lone[m] = False
    # each disk's basis size in the system: its far-degree densities alone when the others are eliminated
    # (and a lone disk's reduced own block from own_table where it serves: patch >= 0)
    start = np.zeros(n + 1, dtype=np.int64)
    toff = int(p[4])
    table = p[toff:] if toff > 0 else p[:0]
    patch = np.full(n, -1, dtype=np.int64)
    for k in range(n):
        K = (degrees[k] + 1) * (degrees[k] + 2) // 2
        eliminated = reduce and lone[k] and degrees[k] > far
        start[k + 1] = start[k] + 3 * (Kf if eliminated else K)
        if eliminated:
            patch[k] = own_table.serves(table, gaps[k] / radii[k], tilted[k])
    A = np.zeros((start[n] + rods.unknowns(rod, n), start[n] + rods.unknowns(rod, n)))
    B = np.zeros((A.shape[0], 6 * n))
    inv8pimu = 1.0 / (8.0 * math.pi * mu)
    # each disk's points and weighted basis on the default rule of its degree (full), and of the degree it
    # has towards disks that are not close (far; the basis is hierarchical, its first functions the lower
    # degree's, so these are the first columns); a disk whose own block is the table's needs only the far
    full_points = []
    full_weighted = []
    far_points = []
    far_weighted = []
    for k in range(n):
        d = far if patch[k] >= 0 else degrees[k]
        C, _, _, rule, _, _ = _unpack(p, d)
        X, Wp = wall_rules.disk_points(centres[k], frames[k], radii[k], d, rule[0], rule[1], rule[2], C)
        full_points.append(X)
        full_weighted.append(Wp)
        if d > far:
            C, _, _, rule, _, _ = _unpack(p, far)
            X, Wp = wall_rules.disk_points(centres[k], frames[k], radii[k], far, rule[0], rule[1], rule[2], C)
        far_points.append(X)
        far_weighted.append(Wp)
    nu = np.empty(3)
    for k in range(n):
        a, E, d = radii[k], frames[k], degrees[k]
        lo = start[k]
        if patch[k] >= 0:  # the table's block, and the far degree's loads
            _, _, mom, _, _, _ = _unpack(p, far)
            for c in range(3):
                nu[c] = walls[0, 0] * E[0, c] + walls[0, 1] * E[1, c] + walls[0, 2] * E[2, c]
            M = np.empty((3 * Kf, 3 * Kf))
            own_table.block(table, patch[k], gaps[k] / a, nu, M)
            scale = a**3 / mu
            loads = _rigid_loads(E, a, mom)
            for i in range(3 * Kf):
                for j in range(3 * Kf):
                    A[lo + i, lo + j] = scale * M[i, j]
                for j in range(6):
                    B[lo + i, 6 * k + j] = loads[i, j]
            continue
        C, A0, mom, _, radial, angular = _unpack(p, d)
        Kk = C.shape[1]
        # the own block: the free-space part exact (A0), the images on a rule refined near the walls
        rad, ang = wall_rules.refined_rule(radial, angular, gaps[k] / a, refine)
        if rad == radial and ang == angular:
            X, Wp = full_points[k], full_weighted[k]
        else:
            rxi, reta, rw = wall_rules.own_rule(gaps[k] / a, radial, angular, refine, tilted[k], sin_tilt[k], phi0[k])
            X, Wp = wall_rules.disk_points(centres[k], E, a, d, rxi, reta, rw, C)
        blk = np.zeros((3 * Kk, 3 * Kk))
        images.own_image_block(X, Wp, E, inv8pimu, wframes, offsets, blk)
        scale = a**3 / mu
        M = np.empty((3 * Kk, 3 * Kk))
        for i in range(3 * Kk):
            for j in range(3 * Kk):
                M[i, j] = scale * 0.5 * (A0[i, j] + A0[j, i]) + 0.5 * (blk[i, j] + blk[j, i])
        loads = _rigid_loads(E, a, mom)
        Nk = (start[k + 1] - lo) // 3
        if Nk < Kk:  # the higher densities eliminated: the lower ones' rows (alpha, i < Nk)
            M = _eliminate(M, 3 * Nk, Kk, Nk)
            if M.shape[0] == 0:
                return A, B, _INDEFINITE
        for al in range(3):
            for i in range(Nk):
                for be in range(3):
                    for j in range(Nk):
                        A[lo + al * Nk + i, lo + be * Nk + j] = M[al * Nk + i, be * Nk + j]
                for j in range(6):
                    B[lo + al * Nk + i, 6 * k + j] = loads[al * Kk + i, j]
    # the blocks between disks: two close disks at their full degrees, any others at the far degree (the
    # interaction's higher moments fall off with distance: leaving them out moves R by 5e-6 of its
    # diagonal at b/a = 5, 5e-5 at b/a = 3, docs/stokes.md)
    for k in range(n):
        lo, Nk = start[k], (start[k + 1] - start[k]) // 3  # the disk's basis size: its rows are alpha Nk + i
        for m in range(k + 1, n):
            Nm = (start[m + 1] - start[m]) // 3
            if close[k, m]:
                Xk, Wk, Xm, Wm = full_points[k], full_weighted[k], full_points[m], full_weighted[m]
            else:
                Xk, Wk, Xm, Wm = far_points[k], far_weighted[k], far_points[m], far_weighted[m]
            Kk, Km = Wk.shape[1], Wm.shape[1]
            # the disk with fewer points tests, so that the innermost sums (over the other disk's points)
            # are the long ones; by reciprocity the other order gives the transpose
            if Xk.shape[0] <= Xm.shape[0]:
                blk = np.zeros((3 * Kk, 3 * Km))
                images.image_block(Xk, Xm, Wk, Wm, frames[k], frames[m], inv8pimu, wframes, offsets, blk, True)
            else:
                blk = np.zeros((3 * Km, 3 * Kk))
                images.image_block(Xm, Xk, Wm, Wk, frames[m], frames[k], inv8pimu, wframes, offsets, blk, True)
                blk = blk.T
            for al in range(3):
                for i in range(Kk):
                    r = lo + al * Nk + i
                    for be in range(3):
                        c = start[m] + be * Nm
                        for j in range(Km):
                            v = blk[al * Kk + i, be * Km + j]
                            A[r, c + j] = v
                            A[c + j, r] = v
    # the frame's rods, coupled to every disk's far-degree densities (as disks that are not close are)
    C = _unpack(p, far)[0]
    rods.couple_at(centres, frames, radii, mu, far_points, far_weighted, far, C, rod, start, (wframes, offsets), A, B)
    # the rods' clearance last: numba 0.68 miscompiled this kernel with an early return for it (garbage
    # sizes, a segfault), with rods and without
    return A, B, (_OK if rods.clear_maybe(centres, radii, rod, walls) else _ROD_TOUCH)


@jit.kernel
def wall_resistance(centres, frames, radii, mu, p, R, rod=None):
    """R (6N, 6N) = B^T A^-1 B near the walls, less the rods' resistive part where there are rods
    (rods.uncouple); returns _OK, _TOUCH (a disk touches or crosses a wall), _ROD_TOUCH (a rod does) or
    _INDEFINITE (the Galerkin matrix is not positive definite)."""
    A, B, status = wall_galerkin(centres, frames, radii, mu, p, True, rod)
    if status != _OK:
        return status
    if not solver.cholesky_solve_gram(A, B, R):  # A symmetric as assembled
        return _INDEFINITE
    rods.uncouple_maybe(centres, radii, mu, rod, R)
    return _OK


@jit.kernel
def _rigid_loads(E: np.ndarray, a: float, mom: np.ndarray) -> np.ndarray:
    """(3K, 6): a disk's rigid-motion loads, as solver.assemble builds them (axes E as columns): row block
    alpha is a^2 m0 E_alpha^T | a^3 (m1 (E_0 x E_alpha)^T + m2 (E_1 x E_alpha)^T)."""
    K = mom.shape[1]
    out = np.empty((3 * K, 6))
    c0 = np.empty(3)
    c1 = np.empty(3)
    for alpha in range(3):
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            c0[i] = E[j, 0] * E[k, alpha] - E[k, 0] * E[j, alpha]
            c1[i] = E[j, 1] * E[k, alpha] - E[k, 1] * E[j, alpha]
        for m in range(K):
            row = alpha * K + m
            for i in range(3):
                out[row, i] = a * a * mom[0, m] * E[i, alpha]
                out[row, 3 + i] = a**3 * (mom[1, m] * c0[i] + mom[2, m] * c1[i])
    return out
