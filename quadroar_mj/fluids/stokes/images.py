"""Thin rigid disks in Stokes flow bounded by no-slip plane walls: stokes.py's Galerkin method with the
wall's image system in its kernel.

The kernel is Blake's (1971) Green's function of a point force above a no-slip plane: the Stokeslet, its
mirror image, a Stokes doublet and a source doublet at the mirror point. For a force F at y, height h above
the wall, with r = x - y and R = x - y* (y* the mirror point), in the wall's frame (x3 along its normal):

    8 pi mu u_i = F_j [ S0_ij(r) - S0_ij(R) + 2 h s_j D_ij(R) ],   S0_ij(r) = delta_ij / r + r_i r_j / r^3,
    D_ij = h (delta_ij / R^3 - 3 R_i R_j / R^5) + delta_i3 R_j / R^3 - (delta_ij R_3 + R_i delta_3j) / R^3
           + 3 R_i R_3 R_j / R^5,   s = (1, 1, -1),

which vanishes on the wall and is reciprocal (G_ij(x, y) = G_ji(y, x)), so the Galerkin matrix stays
symmetric positive definite. The free-space part of a disk's own block is discretization.self_block (exact); its
image part, smooth on the disk but varying on the scale of the disk's height above the wall, and every
block between two disks, are quadratures on the disks: each disk's default rule at its degree, the
free-space solver's own (discretization.Resolution(d).rule(): the 12-point symmetric rule at degree 2, product Gauss
rules above), so that far from the walls the two solvers agree to the walls' images; a disk's own image
block near a wall uses a product rule (discretization.disk_rule) refined as it nears the wall, or, for a disk
tilted from the wall, a product rule graded towards its rim point nearest the wall (graded_rule), and
such a disk takes one degree less between 0.3 a and 2 a (disk_degree). Between
disks that are not close the densities interact at the degree of a disk far from the walls, so each disk's
higher densities are eliminated on the disk before the solve (wall_galerkin). Several walls add
their images (exact for one wall; for a box or a corner the images of each wall are superposed, the first
reflection between walls).
"""

from __future__ import annotations

import math

import numpy as np

from ... import jit
from . import solver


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
def image_block(X, Y, Wm, Wn, Em, En, inv8pimu, frames, offsets, out, free=False):
    """out (3K, 3Kn) += sum_qs Wm_qi e_alpha^m . G(X_q, Y_s) e_beta^n Wn_sj, G the walls' image part
    (image_kernel, inlined in each wall's frame), points X (Q, 3) and Y (S, 3) in world components.

    free: add the free-space Stokeslet too (written in the first wall's frame, where it has the same
    form), so that a block between two disks takes one pass over the basis moments, not two.
    A disk's own block has a sum of its own (own_image_block), half as long by reciprocity.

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
    V = np.empty((9, Kn, Q))  # every test point's kernel moments (solver.kernel_moments)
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
            solver.kernel_moments(g, WnT, V, q)
        solver.test_sums(WmT, V, L)
        for c in range(3):
            for d in range(3):
                for i in range(K):
                    for j in range(Kn):
                        Hw[c * K + i, d * Kn + j] = L[3 * c + d, i, j]
        _to_disk_axes(Hw, Am, An, inv8pimu, U, out)


@jit.kernel(fastmath=jit.FINITE)
def own_image_block(X, Wp, E, inv8pimu, frames, offsets, out):
    """out (3K, 3K) += a disk's own image block, sum_qs Wp_qi e_alpha . G(X_q, X_s) e_beta Wp_sj, G the walls'
    image part: image_block's sum over one disk's points X (Q, 3) and weighted basis Wp (Q, K), axes E.

    By reciprocity, G_cd(x, y) = G_dc(y, x), the pairs s > q follow from the pairs s < q: with
    L_cd = sum_{s <= q} Wp_qi G_cd(X_q, X_s) Wp_sj (the coincident pair at half weight), the block in the
    wall's frame is L_cd + L_dc^T, so only half the point pairs are visited, and of the nine entries of G
    eight are distinct (G_01 = G_10 in the wall's frame)."""
    Q, K = Wp.shape
    Xl = np.empty((3, Q))
    WT = np.ascontiguousarray(Wp.T)  # (K, Q): contiguous in s
    Am = np.empty((3, 3))
    g = np.empty((8, Q))  # g00, g01, g11, g02, g12, g20, g21, g22 from test point q to s <= q
    # V[m, j, q] = sum_{s <= q} g_m(X_q, X_s) Wp_sj, contiguous in q, summed over q by solver.test_sums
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
        solver.test_sums(WT, V, L)  # L_m[i, j] = sum_q Wp_qi V_m[j, q]
        for c in range(3):
            for d in range(3):
                m, mt = which[3 * c + d], which[3 * d + c]
                for i in range(K):
                    for j in range(K):
                        Hw[c * K + i, d * K + j] = L[m, i, j] + L[mt, j, i]
        _to_disk_axes(Hw, Am, Am, inv8pimu, U, out)
