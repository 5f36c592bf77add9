"""Thin rigid disks in Stokes flow bounded by no-slip plane walls: stokes.py's Galerkin method with the
wall's image system in its kernel.

The kernel is Blake's (1971) Green's function of a point force above a no-slip plane: the Stokeslet, its
mirror image, a Stokes doublet and a source doublet at the mirror point. For a force F at y, height h above
the wall, with r = x - y and R = x - y* (y* the mirror point), in the wall's frame (x3 along its normal):

    8 pi mu u_i = F_j [ S0_ij(r) - S0_ij(R) + 2 h s_j D_ij(R) ],   S0_ij(r) = delta_ij / r + r_i r_j / r^3,
    D_ij = h (delta_ij / R^3 - 3 R_i R_j / R^5) + delta_i3 R_j / R^3 - (delta_ij R_3 + R_i delta_3j) / R^3
           + 3 R_i R_3 R_j / R^5,   s = (1, 1, -1),

which vanishes on the wall and is reciprocal (G_ij(x, y) = G_ji(y, x)), so the Galerkin matrix stays
symmetric positive definite. The free-space part of a disk's own block is stokes.self_block (exact); its
image part, smooth on the disk but varying on the scale of the disk's height above the wall, and every
block between two disks, are quadratures on the disks: each disk's default rule at its degree, the
free-space solver's own (stokes.Resolution(d).rule(): the 12-point symmetric rule at degree 2, product Gauss
rules above), so that far from the walls the two solvers agree to the walls' images; a disk's own image
block near a wall uses a product rule (stokes.disk_rule) refined as it nears the wall, or, for a disk
tilted from the wall, a product rule graded towards its rim point nearest the wall (_graded_rule), and
such a disk takes one degree less between 0.3 a and 2 a (_degree). Between
disks that are not close the densities interact at the degree of a disk far from the walls, so each disk's
higher densities are eliminated on the disk before the solve (wall_galerkin). Several walls add
their images (exact for one wall; for a box or a corner the images of each wall are superposed, the first
reflection between walls).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import jit, stokes
from .resistance import COUPLED_SIG, native_entry, wrench_from_resistance
from .walls import rim_gap, rim_gaps_many


def wall_frames(walls: np.ndarray) -> np.ndarray:
    """(W, 3, 3): for each wall (n, offset), an orthonormal frame with columns (t1, t2, n)."""
    out = np.empty((len(walls), 3, 3))
    for k, row in enumerate(np.asarray(walls, dtype=float)):
        n = row[:3] / np.linalg.norm(row[:3])
        t = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        t /= np.linalg.norm(t)
        out[k] = np.column_stack([t, np.cross(n, t), n])
    return out


@jit.kernel(fastmath=jit.FINITE, inline=True)
def _image_entries(R0, R1, R2, h):
    """The walls' image kernel G in the wall's frame (module docstring), times 8 pi mu, for a source at
    height h and R = x - y* (y* its mirror point): its eight distinct entries g00, g01 (= g10), g11, g02,
    g12, g20, g21, g22. G_ij = -(delta_ij / R + R_i R_j / R^3) + 2 h s_j D_ij."""
    rr = R0 * R0 + R1 * R1 + R2 * R2
    iR = 1.0 / math.sqrt(rr)
    iR3 = iR / rr
    iR5 = iR3 / rr
    h2 = 2.0 * h
    c3 = 3.0 * iR5 * (R2 - h)  # the R_i R_j terms of D: 3 R_i R_j (R_3 - h) / R^5
    d0 = h * iR3 - R2 * iR3  # the delta_ij terms of D: (h - R_3) / R^3
    return (
        -(iR + R0 * R0 * iR3) + h2 * (d0 + c3 * R0 * R0),
        -(R0 * R1 * iR3) + h2 * (c3 * R0 * R1),
        -(iR + R1 * R1 * iR3) + h2 * (d0 + c3 * R1 * R1),
        -(R0 * R2 * iR3) - h2 * (c3 * R0 * R2 - R0 * iR3),
        -(R1 * R2 * iR3) - h2 * (c3 * R1 * R2 - R1 * iR3),
        -(R2 * R0 * iR3) + h2 * (c3 * R2 * R0 + R0 * iR3),
        -(R2 * R1 * iR3) + h2 * (c3 * R2 * R1 + R1 * iR3),
        -(iR + R2 * R2 * iR3) - h2 * (d0 + c3 * R2 * R2),
    )


@jit.kernel(fastmath=jit.REASSOC, inline=True)
def wall_coordinates(x, frames, offsets, out):
    """out (W, 3): the point x in each wall's frame (t1, t2, n), its height above the wall last."""
    for k in range(frames.shape[0]):
        Q = frames[k]
        for c in range(3):
            out[k, c] = Q[0, c] * x[0] + Q[1, c] * x[1] + Q[2, c] * x[2]
        out[k, 2] -= offsets[k]


@jit.kernel(fastmath=jit.REASSOC, inline=True)
def image_kernel_local(X, Y, frames, out):
    """image_kernel of x and y given in each wall's coordinates (wall_coordinates), for callers that couple
    many pairs: each wall's kernel in its own frame is _image_entries', turned into world components
    (out = sum over walls of Q G Q^T)."""
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.0
    for k in range(frames.shape[0]):
        Q = frames[k]
        h = Y[k, 2]
        g00, g01, g11, g02, g12, g20, g21, g22 = _image_entries(X[k, 0] - Y[k, 0], X[k, 1] - Y[k, 1], X[k, 2] + h, h)
        for i in range(3):
            # (Q G)_i, then out_ij += (Q G)_i . Q_j
            q0, q1, q2 = Q[i, 0], Q[i, 1], Q[i, 2]
            a0 = q0 * g00 + q1 * g01 + q2 * g20
            a1 = q0 * g01 + q1 * g11 + q2 * g21
            a2 = q0 * g02 + q1 * g12 + q2 * g22
            for j in range(3):
                out[i, j] += a0 * Q[j, 0] + a1 * Q[j, 1] + a2 * Q[j, 2]


@jit.kernel(fastmath=jit.REASSOC)
def image_kernel(x, y, frames, offsets, out):
    """out (3, 3, world components) = 8 pi mu times the walls' image part of the velocity at x per unit
    force at y (Blake 1971, less the free-space Stokeslet); x and y above every wall."""
    X = np.empty((frames.shape[0], 3))
    Y = np.empty((frames.shape[0], 3))
    wall_coordinates(x, frames, offsets, X)
    wall_coordinates(y, frames, offsets, Y)
    image_kernel_local(X, Y, frames, out)


@jit.kernel(fastmath=jit.FINITE, inline=True)
def _to_disk_axes(Hw, Am, An, inv8pimu, U, out):
    """out_(a i),(b j) += sum_cd Am_ca Hw_(c i),(d j) An_db / (8 pi mu): a block in a wall's frame (rows
    (c, i), K of them a component, columns (d, j), Kn) turned into the disks' axes (Am, An: their axes in
    the wall's frame, as columns); U (3, K, 3 Kn) scratch."""
    K, Kn = Hw.shape[0] // 3, Hw.shape[1] // 3
    for a in range(3):
        for i in range(K):
            for dj in range(3 * Kn):
                U[a, i, dj] = Am[0, a] * Hw[i, dj] + Am[1, a] * Hw[K + i, dj] + Am[2, a] * Hw[2 * K + i, dj]
    for a in range(3):
        for i in range(K):
            for b in range(3):
                for j in range(Kn):
                    val = An[0, b] * U[a, i, j] + An[1, b] * U[a, i, Kn + j] + An[2, b] * U[a, i, 2 * Kn + j]
                    out[a * K + i, b * Kn + j] += val * inv8pimu


@jit.kernel(fastmath=jit.FINITE)
def _block(X, Y, Wm, Wn, Em, En, inv8pimu, frames, offsets, out, free=False):
    """out (3K, 3Kn) += sum_qs Wm_qi e_alpha^m . G(X_q, Y_s) e_beta^n Wn_sj, G the walls' image part
    (image_kernel, inlined in each wall's frame), points X (Q, 3) and Y (S, 3) in world components.

    free: add the free-space Stokeslet too (written in the first wall's frame, where it has the same
    form), so that a block between two disks takes one pass over the basis moments, not two.
    A disk's own block has a sum of its own (_own_block), half as long by reciprocity.

    The sums run in the wall's frame and the result is turned into the disks' axes once per wall."""
    Q, K = Wm.shape
    Kn = Wn.shape[1]
    S = Y.shape[0]
    Xl = np.empty((Q, 3))
    YlT = np.empty((3, S))
    WnT = np.ascontiguousarray(Wn.T)
    Am = np.empty((3, 3))
    An = np.empty((3, 3))
    g = np.empty((3, 3, S))
    WmT = np.ascontiguousarray(Wm.T)
    V = np.empty((9, Kn, Q))  # every test point's kernel moments (stokes.kernel_moments)
    L = np.empty((9, K, Kn))
    Hw = np.empty((3 * K, 3 * Kn))  # the block in the wall's frame: rows (c, i), columns (d, j)
    U = np.empty((3, K, 3 * Kn))
    for k in range(frames.shape[0]):
        F = frames[k]
        for c in range(3):
            for q in range(Q):
                Xl[q, c] = F[0, c] * X[q, 0] + F[1, c] * X[q, 1] + F[2, c] * X[q, 2]
            for s in range(S):
                YlT[c, s] = F[0, c] * Y[s, 0] + F[1, c] * Y[s, 1] + F[2, c] * Y[s, 2]
            for a in range(3):  # the disks' axes in the wall's frame
                Am[c, a] = F[0, c] * Em[0, a] + F[1, c] * Em[1, a] + F[2, c] * Em[2, a]
                An[c, a] = F[0, c] * En[0, a] + F[1, c] * En[1, a] + F[2, c] * En[2, a]
        for q in range(Q):
            Xl[q, 2] -= offsets[k]
        for s in range(S):
            YlT[2, s] -= offsets[k]
        for q in range(Q):
            x0, x1, x2 = Xl[q, 0], Xl[q, 1], Xl[q, 2]
            for s in range(S):
                h = YlT[2, s]
                R0 = x0 - YlT[0, s]
                R1 = x1 - YlT[1, s]
                R2 = x2 + h
                g00, g01, g11, g02, g12, g20, g21, g22 = _image_entries(R0, R1, R2, h)
                g10 = g01
                if free and k == 0:  # the Stokeslet delta_ij / r + r_i r_j / r^3, r = x - y
                    r2 = x2 - h
                    ir = 1.0 / math.sqrt(R0 * R0 + R1 * R1 + r2 * r2)
                    ir3 = ir * ir * ir
                    g00 += ir + R0 * R0 * ir3
                    g11 += ir + R1 * R1 * ir3
                    g22 += ir + r2 * r2 * ir3
                    g01 += R0 * R1 * ir3
                    g10 += R0 * R1 * ir3
                    g02 += R0 * r2 * ir3
                    g20 += R0 * r2 * ir3
                    g12 += R1 * r2 * ir3
                    g21 += R1 * r2 * ir3
                g[0, 0, s] = g00
                g[0, 1, s] = g01
                g[0, 2, s] = g02
                g[1, 0, s] = g10
                g[1, 1, s] = g11
                g[1, 2, s] = g12
                g[2, 0, s] = g20
                g[2, 1, s] = g21
                g[2, 2, s] = g22
            stokes.kernel_moments(g, WnT, V, q)
        stokes.test_sums(WmT, V, L)
        for c in range(3):
            for d in range(3):
                for i in range(K):
                    for j in range(Kn):
                        Hw[c * K + i, d * Kn + j] = L[3 * c + d, i, j]
        _to_disk_axes(Hw, Am, An, inv8pimu, U, out)


@jit.kernel(fastmath=jit.FINITE)
def _own_block(X, Wp, E, inv8pimu, frames, offsets, out):
    """out (3K, 3K) += a disk's own image block, sum_qs Wp_qi e_alpha . G(X_q, X_s) e_beta Wp_sj, G the walls'
    image part: _block's sum over one disk's points X (Q, 3) and weighted basis Wp (Q, K), axes E.

    By reciprocity, G_cd(x, y) = G_dc(y, x), the pairs s > q follow from the pairs s < q: with
    L_cd = sum_{s <= q} Wp_qi G_cd(X_q, X_s) Wp_sj (the coincident pair at half weight), the block in the
    wall's frame is L_cd + L_dc^T, so only half the point pairs are visited, and of the nine entries of G
    eight are distinct (G_01 = G_10 in the wall's frame)."""
    Q, K = Wp.shape
    Xl = np.empty((3, Q))
    WT = np.ascontiguousarray(Wp.T)  # (K, Q): contiguous in s
    Am = np.empty((3, 3))
    g = np.empty((8, Q))  # g00, g01, g11, g02, g12, g20, g21, g22 from test point q to s <= q
    # V[m, j, q] = sum_{s <= q} g_m(X_q, X_s) Wp_sj, contiguous in q, summed over q by stokes.test_sums
    V = np.empty((8, K, Q))
    L = np.empty((8, K, K))
    Hw = np.empty((3 * K, 3 * K))  # the block in the wall's frame: rows (c, i), columns (d, j)
    U = np.empty((3, K, 3 * K))
    # (c, d) -> the kernel m of G_cd, row-major
    which = np.array([0, 1, 3, 1, 2, 4, 5, 6, 7])
    for k in range(frames.shape[0]):
        F = frames[k]
        for c in range(3):
            for q in range(Q):
                Xl[c, q] = F[0, c] * X[q, 0] + F[1, c] * X[q, 1] + F[2, c] * X[q, 2]
            for a in range(3):
                Am[c, a] = F[0, c] * E[0, a] + F[1, c] * E[1, a] + F[2, c] * E[2, a]
        for q in range(Q):
            Xl[2, q] -= offsets[k]
        for q in range(Q):
            x0, x1, x2 = Xl[0, q], Xl[1, q], Xl[2, q]
            for s in range(q + 1):
                h = Xl[2, s]
                R0 = x0 - Xl[0, s]
                R1 = x1 - Xl[1, s]
                R2 = x2 + h
                e = _image_entries(R0, R1, R2, h)
                g[0, s], g[1, s], g[2, s], g[3, s] = e[0], e[1], e[2], e[3]
                g[4, s], g[5, s], g[6, s], g[7, s] = e[4], e[5], e[6], e[7]
            for m in range(8):
                g[m, q] *= 0.5
                j = 0
                while j + 4 <= K:  # four basis functions a pass over the kernel's row
                    a0 = a1 = a2 = a3 = 0.0
                    for s in range(q + 1):
                        gs = g[m, s]
                        a0 += gs * WT[j, s]
                        a1 += gs * WT[j + 1, s]
                        a2 += gs * WT[j + 2, s]
                        a3 += gs * WT[j + 3, s]
                    V[m, j, q], V[m, j + 1, q], V[m, j + 2, q], V[m, j + 3, q] = a0, a1, a2, a3
                    j += 4
                for jj in range(j, K):
                    acc = 0.0
                    for s in range(q + 1):
                        acc += g[m, s] * WT[jj, s]
                    V[m, jj, q] = acc
        stokes.test_sums(WT, V, L)  # L_m[i, j] = sum_q Wp_qi V_m[j, q]
        for c in range(3):
            for d in range(3):
                m, mt = which[3 * c + d], which[3 * d + c]
                for i in range(K):
                    for j in range(K):
                        Hw[c * K + i, d * K + j] = L[m, i, j] + L[mt, j, i]
        _to_disk_axes(Hw, Am, Am, inv8pimu, U, out)


#: Rim gaps (in radii) that set a disk's degree near walls (_degree): the full degree in the film, one less
#: to NEAR, two less to MIDDLE, four less beyond.
FILM, NEAR, MIDDLE = 0.15, 0.4, 2.0
#: From this rim gap (radii) to MIDDLE a tilted disk (_nearest_wall) takes one degree less (_degree).
TILTED_FROM = 0.3
#: The free-space degree (stokes.DEFAULT_DEGREE), a constant of the compiled code.
_FAR_DEGREE = stokes.DEFAULT_DEGREE
#: Two disks whose centres are nearer than CLOSE times the sum of their radii interact at their full degrees;
#: any others at the degree of a disk far from the walls (wall_galerkin).
CLOSE = 2.5


class WallSolver:
    """The grand resistance of disks in Stokes flow above no-slip plane walls (module docstring).

    walls: rows (n1, n2, n3, offset), the plane n.x = offset with the fluid on n.x > offset (walls.py).
    Each disk's degree follows its rim gap g to the nearest wall (_degree): resolution.degree for g < FILM a,
    one less for g < NEAR a and two less for g < MIDDLE a (at least 4 both), four less (at least
    stokes.DEFAULT_DEGREE) beyond, where the walls' effect on the density is smooth; at the default every
    entry of one disk's R is then within 0.28 % of the converged value at g = 0.1 a, 0.17 % at 0.15-0.4 a
    and 0.15 % at 0.4-2 a (docs/stokes.md), and raising the resolution past 6 raises every disk's degree. Its own
    image block uses a rule refined as it nears a wall: about 1.5 / g radial and 6 / g angular points,
    half as many again as g falls from 0.1 to 0.02 (the film), times `refine`. With graded (the default), a
    disk tilted by GRADED_TILT or more from the one wall near it (_nearest_wall) takes the graded rule
    instead where that has fewer points (80 at 0.2 a instead of 240, 196 at 0.1 a instead of 900, 400 at
    0.05 a instead of 5400, times refine squared), within 3e-5 of the uniform one, and one degree less from
    TILTED_FROM to MIDDLE, where its error stays below a flat disk's at the same gap. graded=False: the
    uniform rule and the gap's degree at every tilt (the reference; wall_table's solver).

    The assembly and the solve are compiled end to end (wall_resistance, from the flat ``params``), the
    same code for the analytic solver and for MuJoCo's native callback (wall_cfunc).
    """

    def __init__(
        self,
        mu: float,
        walls,
        resolution: stokes.Resolution = stokes.Resolution(stokes.DEFAULT_WALL_DEGREE),
        *,
        refine: float = 1.0,
        graded: bool = True,
    ):
        from .walls import normalise_walls

        if not mu > 0:
            raise ValueError(f"viscosity must be positive, got {mu!r}")
        self.mu = float(mu)
        self.resolution = resolution
        self.walls = normalise_walls(walls)
        self.refine = float(refine)
        self.graded = bool(graded)
        self.params = _pack(self.walls, wall_frames(self.walls), self.refine, resolution.degree, self.graded)

    def degree(self, gap: float, tilted: bool = False) -> int:
        """The density's degree on a disk whose rim is `gap` radii from the nearest wall; tilted: the disk
        is tilted by GRADED_TILT or more from that wall, the others MIDDLE radii or more off (with
        graded)."""
        return _degree(self.resolution.degree, gap, tilted and self.graded)

    def gaps(self, centres, frames, radii) -> np.ndarray:
        """(N,) each disk's rim gap to the nearest wall (walls.rim_gap), negative if it crosses one."""
        from . import walls as _walls

        out = np.empty(len(radii))
        _walls.rim_gaps_many(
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
        """(A, B) as stokes.Solver.galerkin, with the walls' images, each disk at its own degree: R is
        B^T A^-1 B. reduce: a disk's densities above the far degree eliminated where they couple to its own
        alone (wall_galerkin); False: the full system."""
        centres, frames, radii = self._inputs(centres, frames, radii)
        A, B, status = wall_galerkin(centres, frames, radii, self.mu, self.params, reduce)
        if status == _TOUCH:
            raise ValueError("a disk touches or crosses a wall: the Stokes solution needs a gap")
        if status == _INDEFINITE:
            raise ValueError("the near-wall Galerkin matrix is not positive definite: raise refine")
        return A, B

    def resistance(self, centres, frames, radii) -> np.ndarray:
        """R (6N, 6N), symmetric positive definite: the wrenches on the disks are -R times their twists."""
        centres, frames, radii = self._inputs(centres, frames, radii)
        R = np.empty((6 * radii.size, 6 * radii.size))
        status = wall_resistance(centres, frames, radii, self.mu, self.params, R)
        if status == _TOUCH:
            raise ValueError("a disk touches or crosses a wall: the Stokes solution needs a gap")
        if status == _INDEFINITE:
            gap = self.gaps(centres, frames, radii).min()
            raise ValueError(
                f"the near-wall Galerkin matrix is not positive definite at a rim gap of {gap:.3g}: the image "
                f"quadrature is too coarse there (refine = {self.refine:g}); raise refine, or keep the disks "
                "farther from the walls"
            )
        return R

    def native_params(self) -> np.ndarray:
        """The flat array wall_cfunc reads (the same as wall_resistance's)."""
        return self.params


# --- the compiled path ----------------------------------------------------------------------------------
# params (flat float64): W, refine, the largest degree pf, graded (1: the graded rule where it serves,
# _own_rule; 0: the uniform one always); for each degree d = 1..pf the offsets of its
# basis coefficients C (K x K, monomials to the orthonormal basis), self block A0 (3K x 3K), moments
# (3 x K) and default rule's points (xi, eta, w: 3 x Q, stokes.Resolution(d).rule(), the free-space
# solver's own), Q, and the product rule (radial, angular) the refined image rules start from: seven
# numbers; then the walls (W x 4), their frames (W x 3 x 3) and offsets (W); then the degrees' arrays.
_HEAD = 4
_ROW = 7
_OK, _TOUCH, _INDEFINITE = 0, 1, 2


def _pack(walls: np.ndarray, frames: np.ndarray, refine: float, top: int, graded: bool = True) -> np.ndarray:
    head = [float(len(walls)), float(refine), float(top), 1.0 if graded else 0.0]
    table, data = [], []
    start = _HEAD + _ROW * top + walls.size + frames.size + len(walls)
    for d in range(1, top + 1):
        rule = np.concatenate(stokes.Resolution(d).rule())
        parts = [stokes.basis(d).ravel(), stokes.self_block(d).ravel(), stokes.moments(d).ravel(), rule]
        offsets = np.cumsum([0] + [p.size for p in parts[:-1]]) + start + sum(x.size for x in data)
        table += [*offsets.tolist(), rule.size // 3, *stokes.default_points(d)]
        data += parts
    flat = np.concatenate([head, table, walls.ravel(), frames.ravel(), walls[:, 3], *data])
    return np.ascontiguousarray(flat, dtype=float)


@jit.kernel
def _degree(top, gap, tilted=False):
    """The density's degree on a disk `gap` radii from the nearest wall, at resolution `top`: top within
    FILM, one less within NEAR and two less within MIDDLE (at least 4), four less beyond (at least the
    free-space degree), never above top. At the default top 6 that is 6, 5, 4 and 2; each step of the
    resolution past 6 raises every disk's degree, so that the whole solution, interactions far from the
    walls included, converges. tilted (a disk tilted by GRADED_TILT or more from the one wall near it,
    _nearest_wall): one less from TILTED_FROM to MIDDLE (at least the far degree), where its error stays
    below a flat disk's at the same gap (docs/stokes.md)."""
    if gap < FILM:
        return top
    far = min(top, max(_FAR_DEGREE, top - 4))
    if gap >= MIDDLE:
        return far
    d = min(top, max(4, top - 1)) if gap < NEAR else min(top, max(4, top - 2))
    if tilted and gap >= TILTED_FROM:
        return max(far, d - 1)
    return d


@jit.kernel
def _nearest_wall(centre, E, a, walls):
    """(rim gap, in radii, to the nearest wall; tilted: the disk is tilted by GRADED_TILT or more from that
    wall and every other wall is MIDDLE radii or more off; the sine of the tilt; phi0, the angle in the
    disk's axes of its rim point nearest that wall)."""
    nearest, best, second = 0, math.inf, math.inf
    for w in range(walls.shape[0]):
        g = rim_gap(a, E, centre, walls[w]) / a
        if g < best:
            second, best, nearest = best, g, w
        elif g < second:
            second = g
    n0, n1, n2 = walls[nearest, 0], walls[nearest, 1], walls[nearest, 2]
    c = n0 * E[0, 2] + n1 * E[1, 2] + n2 * E[2, 2]
    sin_tilt = math.sqrt(max(0.0, 1.0 - c * c))
    d0 = n0 * E[0, 0] + n1 * E[1, 0] + n2 * E[2, 0]  # the normal in the disk's axes: the rim point
    d1 = n0 * E[0, 1] + n1 * E[1, 1] + n2 * E[2, 1]  # nearest the wall lies along its opposite
    tilted = sin_tilt >= math.sin(GRADED_TILT) and second >= MIDDLE
    return best, tilted, sin_tilt, math.atan2(-d1, -d0)


@jit.kernel
def _rule(radial, angular, gap, refine):
    """The own image block's rule at a rim gap (radii): refined below a radius, more so in the film."""
    g = min(max(gap, 1e-3), 1.0)
    # below a tenth of a radius the film between disk and wall needs half as many points again by 0.02 a
    # (the squeeze film 1.13 times its thin-film limit at 0.02 a on the plain rule, 1.05 on the finer)
    film = 1.0 + 0.5 * min(1.0, max(0.0, math.log(0.1 / g) / math.log(5.0)))
    scale = refine * film / g
    return max(radial, math.ceil(1.5 * scale)), max(angular, 2 * math.ceil(3.0 * scale))


@jit.kernel
def gauss_legendre(n):
    """The n-point Gauss-Legendre rule on [-1, 1] (nodes ascending, weights), by Newton's method on the
    three-term recurrence: numpy.polynomial.legendre.leggauss to round-off, inside compiled code."""
    x = np.empty(n)
    w = np.empty(n)
    for i in range((n + 1) // 2):
        z = math.cos(math.pi * (i + 0.75) / (n + 0.5))
        dp = 1.0
        for _ in range(100):
            p1, p0 = 1.0, 0.0
            for j in range(1, n + 1):
                p1, p0 = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j, p1
            dp = n * (z * p1 - p0) / (z * z - 1.0)
            step = p1 / dp
            z -= step
            if abs(step) < 1e-16:
                break
        x[i], x[n - 1 - i] = -z, z
        w[i] = w[n - 1 - i] = 2.0 / ((1.0 - z * z) * dp * dp)
    return x, w


@jit.kernel
def _product_rule(radial, angular):
    """stokes.disk_rule(radial, angular) compiled: points (xi, eta) and weights w, radial x angular."""
    v, wv = gauss_legendre(2 * radial)
    Q = radial * angular
    xi, eta, w = np.empty(Q), np.empty(Q), np.empty(Q)
    q = 0
    for i in range(radial, 2 * radial):  # the positive nodes
        rho = math.sqrt(1.0 - v[i] * v[i])
        for j in range(angular):
            phi = (j + 0.5) * (2.0 * math.pi / angular)
            xi[q], eta[q], w[q] = rho * math.cos(phi), rho * math.sin(phi), wv[i] * (2.0 * math.pi / angular)
            q += 1
    return xi, eta, w


#: A disk's own image block takes the graded rule (_graded_rule) when its normal is tilted by at least
#: GRADED_TILT (radians) from the nearest wall's, every other wall is at least MIDDLE radii off, and the
#: graded rule has fewer points than the uniform one (_rule): below about 0.4 a.
GRADED_TILT = 0.8


@jit.kernel
def _graded_points(gap, refine):
    """(radial, angular) of the graded rule at a rim gap (radii): 3 x 16 from 0.3 a, 4 x 20 from 0.2 a, then
    the radial points growing like 3 log2(0.2 a / gap) and the angular ones four times as many (10 x 40 at
    0.05 a); times refine."""
    if gap >= 0.3:
        return math.ceil(refine * 3.0), math.ceil(refine * 16.0)
    radial = 4.0 if gap >= 0.2 else 4.0 + 3.0 * math.log2(0.2 / max(gap, 1e-3))
    radial = math.ceil(refine * radial)
    return radial, max(math.ceil(refine * 20.0), 4 * radial)


@jit.kernel
def _graded_rule(radial, angular, gap, sin_tilt, phi0):
    """A product rule on the unit disk (xi, eta, w) crowding towards the rim point nearest the wall (at
    angle phi0 in the disk's axes) of a disk tilted by asin(sin_tilt) from the wall: there the disk's height
    above the wall is gap + sin_tilt (v^2 + dphi^2) / 2 to leading order (v^2 = 1 - rho^2), so the image
    kernel is nearly singular at a distance b = sqrt(2 gap / sin_tilt) in both v and phi. Radially
    v = b sinh(mu u), mu = asinh(1 / b), Gauss-Legendre in u; angularly phi = phi0 + 2 atan(lam tan(t / 2)),
    lam = min(b, 1), the trapezoidal rule in t: the standard maps that keep a nearly singular integral's
    rule converging at a rate independent of b. One disk edge-on to 45 degrees, at gaps 0.05-0.4 a, within
    2.3e-5 of the uniform rule refined 1.5 times (docs/stokes.md), on 48-400 points instead of 56-5400."""
    b = math.sqrt(2.0 * max(gap, 1e-3) / sin_tilt)
    lam = min(b, 1.0)
    mu = math.asinh(1.0 / b)
    u, wu = gauss_legendre(2 * radial)
    Q = radial * angular
    xi, eta, w = np.empty(Q), np.empty(Q), np.empty(Q)
    dt = 2.0 * math.pi / angular
    q = 0
    for i in range(radial, 2 * radial):  # the positive nodes (the integrand is even in v)
        v = b * math.sinh(mu * u[i])
        wv = wu[i] * b * mu * math.cosh(mu * u[i])
        rho = math.sqrt(max(0.0, 1.0 - v * v))
        for j in range(angular):
            t = (j + 0.5) * dt - math.pi
            c, sn = math.cos(0.5 * t), math.sin(0.5 * t)
            phi = phi0 + 2.0 * math.atan2(lam * sn, c)
            xi[q], eta[q] = rho * math.cos(phi), rho * math.sin(phi)
            w[q] = wv * dt * lam / (c * c + lam * lam * sn * sn)
            q += 1
    return xi, eta, w


@jit.kernel
def _own_rule(gap, radial, angular, refine, tilted, sin_tilt, phi0):
    """The rule of a disk's own image block at its rim gap (radii) to the nearest wall: the uniform product
    rule refined near the walls (_rule), or, for a tilted disk (_nearest_wall: tilted, sin_tilt, phi0), the
    graded one (_graded_rule) where it has fewer points."""
    rad, ang = _rule(radial, angular, gap, refine)
    if tilted:
        gr, ga = _graded_points(gap, refine)
        if gr * ga < rad * ang:
            return _graded_rule(gr, ga, gap, sin_tilt, phi0)
    return _product_rule(rad, ang)


@jit.kernel
def _disk_points(centre, E, a, degree, rxi, reta, rw, C):
    """A disk's rule (points rxi, reta, weights rw on the unit disk) in world points X (Q, 3) and the
    weighted basis a^2 w P (Q, K) of a degree (C: monomials to the orthonormal basis, stokes.basis)."""
    K = C.shape[1]
    Q = rw.shape[0]
    X = np.empty((Q, 3))
    Wp = np.zeros((Q, K))
    mono = np.empty(K)
    px = np.empty(degree + 1)
    py = np.empty(degree + 1)
    for q in range(Q):
        xi, eta = rxi[q], reta[q]
        px[0] = py[0] = 1.0
        for d in range(1, degree + 1):
            px[d] = px[d - 1] * xi
            py[d] = py[d - 1] * eta
        m = 0
        for d in range(degree + 1):
            for p in range(d, -1, -1):
                mono[m] = px[p] * py[d - p]
                m += 1
        wq = a * a * rw[q]
        for m in range(K):  # Wp[q] = wq mono @ C, along C's rows
            f = wq * mono[m]
            for k in range(K):
                Wp[q, k] += f * C[m, k]
        for c in range(3):
            X[q, c] = centre[c] + a * (xi * E[c, 0] + eta * E[c, 1])
    return X, Wp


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
    if not stokes.cholesky(L):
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
def wall_galerkin(centres, frames, radii, mu, p, reduce=True):
    """(A, B, status) of disks above the walls in params (WallSolver), each disk at its own degree; status
    _OK, _TOUCH (a disk touches or crosses a wall: A, B empty) or _INDEFINITE.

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
    far = _degree(top, math.inf)
    Kf = (far + 1) * (far + 2) // 2
    degrees = np.empty(n, dtype=np.int64)
    tilted = np.zeros(n, dtype=np.bool_)  # each disk's tilt to the wall near it (_nearest_wall)
    sin_tilt = np.empty(n)
    phi0 = np.empty(n)
    for k in range(n):
        if not gaps[k] > 0.0:
            return np.empty((0, 0)), np.empty((0, 0)), _TOUCH
        _, t, sin_tilt[k], phi0[k] = _nearest_wall(centres[k], frames[k], radii[k], walls)
        tilted[k] = t and graded
        degrees[k] = _degree(top, gaps[k] / radii[k], tilted[k])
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
    start = np.zeros(n + 1, dtype=np.int64)
    for k in range(n):
        K = (degrees[k] + 1) * (degrees[k] + 2) // 2
        start[k + 1] = start[k] + 3 * (Kf if reduce and lone[k] and degrees[k] > far else K)
    A = np.zeros((start[n], start[n]))
    B = np.zeros((start[n], 6 * n))
    inv8pimu = 1.0 / (8.0 * math.pi * mu)
    # each disk's points and weighted basis on the default rule of its degree (full), and of the degree it
    # has towards disks that are not close (far; the basis is hierarchical, its first functions the lower
    # degree's, so these are the first columns)
    full_points = []
    full_weighted = []
    far_points = []
    far_weighted = []
    for k in range(n):
        C, _, _, rule, _, _ = _unpack(p, degrees[k])
        X, Wp = _disk_points(centres[k], frames[k], radii[k], degrees[k], rule[0], rule[1], rule[2], C)
        full_points.append(X)
        full_weighted.append(Wp)
        if degrees[k] > far:
            C, _, _, rule, _, _ = _unpack(p, far)
            X, Wp = _disk_points(centres[k], frames[k], radii[k], far, rule[0], rule[1], rule[2], C)
        far_points.append(X)
        far_weighted.append(Wp)
    for k in range(n):
        a, E, d = radii[k], frames[k], degrees[k]
        C, A0, mom, _, radial, angular = _unpack(p, d)
        Kk = C.shape[1]
        lo = start[k]
        # the own block: the free-space part exact (A0), the images on a rule refined near the walls
        rad, ang = _rule(radial, angular, gaps[k] / a, refine)
        if rad == radial and ang == angular:
            X, Wp = full_points[k], full_weighted[k]
        else:
            rxi, reta, rw = _own_rule(gaps[k] / a, radial, angular, refine, tilted[k], sin_tilt[k], phi0[k])
            X, Wp = _disk_points(centres[k], E, a, d, rxi, reta, rw, C)
        blk = np.zeros((3 * Kk, 3 * Kk))
        _own_block(X, Wp, E, inv8pimu, wframes, offsets, blk)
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
                _block(Xk, Xm, Wk, Wm, frames[k], frames[m], inv8pimu, wframes, offsets, blk, True)
            else:
                blk = np.zeros((3 * Km, 3 * Kk))
                _block(Xm, Xk, Wm, Wk, frames[m], frames[k], inv8pimu, wframes, offsets, blk, True)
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
    return A, B, _OK


@jit.kernel
def wall_resistance(centres, frames, radii, mu, p, R):
    """R (6N, 6N) = B^T A^-1 B near the walls; returns _OK, _TOUCH (a disk touches or crosses a wall) or
    _INDEFINITE (the Galerkin matrix is not positive definite)."""
    A, B, status = wall_galerkin(centres, frames, radii, mu, p)
    if status != _OK:
        return status
    if not stokes.cholesky_solve_gram(A, B, R):  # A symmetric as assembled
        return _INDEFINITE
    return _OK


@jit.kernel
def _rigid_loads(E: np.ndarray, a: float, mom: np.ndarray) -> np.ndarray:
    """(3K, 6): a disk's rigid-motion loads, as stokes._assemble builds them (axes E as columns): row block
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


@native_entry(COUPLED_SIG)
def wall_cfunc(n, radii, mu, xmat, xpos, twist, params, nparams, wrench, diag):
    """The native callback's coupled entry point near walls (as stokes.coupled_cfunc): params from
    WallSolver.native_params; NaN if a disk touches a wall or the solve fails (MuJoCo flags the state)."""
    R = np.empty((6 * n, 6 * n))
    p = numba.carray(params, (nparams,))
    status = wall_resistance(
        numba.carray(xpos, (n, 3)), numba.carray(xmat, (n, 3, 3)), numba.carray(radii, (n,)), mu, p, R
    )
    if status != _OK:
        R[:] = np.nan
    wrench_from_resistance(
        R, numba.carray(twist, (6 * n,)), numba.carray(wrench, (6 * n,)), numba.carray(diag, (n, 6, 6))
    )
