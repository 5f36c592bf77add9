"""The coupled models' linear algebra, written once: 3x3 inverses and eigenvalues aside, the grand
mobility of interacting disks inverted by sweeping its 3x3 blocks (interacting_resistance), the wrench it
gives without forming R (interacting_wrench), and the wrench of a resistance given in full; and a rigid
body's mobility: its centre, the mobility about another point, its orientation's correlation under
thermal noise."""

from __future__ import annotations

import numpy as np

from . import jit
from .resistance import solve_spd6


@jit.helper
def inverse3(A, out):
    """out (3, 3) = A^-1 for A (3, 3) by cofactors (out not A itself); returns A's determinant."""
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    inv = 1.0 / det
    out[0, 0] = c00 * inv
    out[1, 0] = c01 * inv
    out[2, 0] = c02 * inv
    out[0, 1] = (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) * inv
    out[1, 1] = (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) * inv
    out[2, 1] = (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) * inv
    out[0, 2] = (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]) * inv
    out[1, 2] = (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]) * inv
    out[2, 2] = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) * inv
    return det


@jit.helper
def torque_free_resistance(R, P, out):
    """out (3, 3) = R_tt - R_tr R_rr^-1 R_rt for a disk's 6x6 resistance R (translation first): the force
    per unit velocity when the disk is torque free, the inverse of R^-1's translational block; P (3, 3)
    scratch (R_rr^-1)."""
    inverse3(R[3:, 3:], P)
    for i in range(3):
        h0 = R[i, 3] * P[0, 0] + R[i, 4] * P[1, 0] + R[i, 5] * P[2, 0]  # row i of R_tr R_rr^-1
        h1 = R[i, 3] * P[0, 1] + R[i, 4] * P[1, 1] + R[i, 5] * P[2, 1]
        h2 = R[i, 3] * P[0, 2] + R[i, 4] * P[1, 2] + R[i, 5] * P[2, 2]
        for j in range(3):
            out[i, j] = R[i, j] - (h0 * R[3, j] + h1 * R[4, j] + h2 * R[5, j])


@jit.helper
def spd_inverse3(A, out):
    """out = A^-1 for A (3n, 3n) symmetric positive definite, by sweeping its 3 x 3 diagonal blocks in turn
    (Goodnight 1979: sweeping block k turns A_kk into -A_kk^-1, A_kj into A_kk^-1 A_kj and the others
    A_ij into A_ij - A_ik A_kk^-1 A_kj; all blocks swept, A is -A^-1), on the upper blocks alone and
    mirrored; out is exactly symmetric. A is destroyed. The pivot blocks are the successive Schur complements,
    all positive definite if and only if A is: False, out untouched, at the first that is not."""
    n = A.shape[0] // 3
    return _spd_inverse3(A, out, np.empty((3, 3)), np.empty((n, 3, 3)))


@jit.helper
def _spd_inverse3(A, out, P, B):
    """spd_inverse3 with the caller's scratch: P (3, 3) and B (n, 3, 3) (P A_kj)."""
    n = A.shape[0] // 3
    for k in range(n):
        Akk = A[3 * k : 3 * k + 3, 3 * k : 3 * k + 3]
        det = inverse3(Akk, P)  # (P scratch: read only if the block is positive definite)
        if not (Akk[0, 0] > 0.0 and Akk[0, 0] * Akk[1, 1] - Akk[0, 1] * Akk[1, 0] > 0.0 and det > 0.0):
            return False
        for j in range(n):
            if j != k:
                Akj = A[3 * k : 3 * k + 3, 3 * j : 3 * j + 3]
                for a in range(3):
                    for b in range(3):
                        B[j, a, b] = P[a, 0] * Akj[0, b] + P[a, 1] * Akj[1, b] + P[a, 2] * Akj[2, b]
        for i in range(n):
            if i == k:
                continue
            Aki = A[3 * k : 3 * k + 3, 3 * i : 3 * i + 3]  # A_ik = Aki^T
            for j in range(i, n):
                if j == k:
                    continue
                Aij = A[3 * i : 3 * i + 3, 3 * j : 3 * j + 3]
                for a in range(3):
                    for b in range(3):
                        Aij[a, b] -= Aki[0, a] * B[j, 0, b] + Aki[1, a] * B[j, 1, b] + Aki[2, a] * B[j, 2, b]
                        if j > i:  # the lower block mirrored
                            A[3 * j + b, 3 * i + a] = Aij[a, b]
        for j in range(n):
            if j != k:
                for a in range(3):
                    for b in range(3):
                        A[3 * k + a, 3 * j + b] = B[j, a, b]
                        A[3 * j + b, 3 * k + a] = B[j, a, b]
        for a in range(3):
            for b in range(3):
                A[3 * k + a, 3 * k + b] = -0.5 * (P[a, b] + P[b, a])
    for i in range(3 * n):  # (the diagonal blocks' own round-off symmetrised)
        for j in range(i + 1):
            v = -0.5 * (A[i, j] + A[j, i])
            out[i, j] = v
            out[j, i] = v
    return True


@jit.kernel(fastmath=jit.REASSOC)
def _schur(own, T, K, E, Sinv, P, B):
    """The parts interacting_resistance assembles R from (its docstring): K (N, 3, 3), E (N, 3, 3) and
    Sinv (3N, 3N) = S^-1; T destroyed; P (3, 3) and B (N, 3, 3) scratch. False if M is not positive
    definite."""
    n = own.shape[0]
    for m in range(n):
        R = own[m]
        inverse3(R[:3, :3], P)
        for i in range(3):
            for j in range(3):
                K[m, i, j] = P[i, 0] * R[0, 3 + j] + P[i, 1] * R[1, 3 + j] + P[i, 2] * R[2, 3 + j]
        for i in range(3):
            for j in range(3):
                E[m, i, j] = R[3 + i, 3 + j] - (
                    R[3 + i, 0] * K[m, 0, j] + R[3 + i, 1] * K[m, 1, j] + R[3 + i, 2] * K[m, 2, j]
                )
        for i in range(3):
            for j in range(3):
                T[3 * m + i, 3 * m + j] = 0.5 * (P[i, j] + P[j, i])
    return _spd_inverse3(T, Sinv, P, B)


@jit.helper
def _diagonal_block(S, Km, Em, out):
    """out (6, 6): R's diagonal block of a disk from S = (S^-1)_mm, its K_m and E_m (interacting_resistance):
    S, S K_m; K_m^T S; E_m (symmetrised) + K_m^T S K_m, exactly symmetric. interacting_resistance and
    interacting_wrench both fill the diagonal blocks with it."""
    for i in range(3):
        for j in range(3):
            out[i, j] = S[i, j]
            h = S[i, 0] * Km[0, j] + S[i, 1] * Km[1, j] + S[i, 2] * Km[2, j]
            out[i, 3 + j] = h
            out[3 + j, i] = h
    for i in range(3):
        for j in range(i, 3):
            v = (Km[0, i] * out[0, 3 + j] + Km[1, i] * out[1, 3 + j] + Km[2, i] * out[2, 3 + j]) + 0.5 * (
                Em[i, j] + Em[j, i]
            )
            out[3 + i, 3 + j] = v
            out[3 + j, 3 + i] = v


@jit.kernel(fastmath=jit.REASSOC)
def interacting_resistance(own, T, out):
    """out (6N, 6N) = M^-1, the resistance of N disks whose grand mobility M has each disk's own mobility
    own[n]^-1 (own (N, 6, 6): each disk's resistance, symmetric positive definite, translation first) on
    its diagonal and, between disks, couples their translations only: M[t_m, t_n] = T[3m:3m+3, 3n:3n+3]
    for m != n (T (3N, 3N) symmetric; its diagonal blocks are overwritten and T is destroyed). False, out
    untouched, if M is not positive definite.

    The rotations enter M block-diagonally, so the translations' Schur complement does the work at a
    quarter of M's size: with P_n = (own_tt)^-1, K_n = P_n own_tr and E_n = own_rr - own_rt K_n (the
    disk's rotational resistance when it is force free), S = T with P_n on its diagonal is the Schur
    complement, and R_tt = S^-1, R_tr = S^-1 K, R_rr = E + K^T S^-1 K (K and E block diagonal). Exact:
    without couplings it returns own."""
    n = own.shape[0]
    K = np.empty((n, 3, 3))
    E = np.empty((n, 3, 3))
    Sinv = np.empty((3 * n, 3 * n))
    if not _schur(own, T, K, E, Sinv, np.empty((3, 3)), np.empty((n, 3, 3))):
        return False
    H = np.empty((3, 3))
    for m in range(n):
        _diagonal_block(
            Sinv[3 * m : 3 * m + 3, 3 * m : 3 * m + 3], K[m], E[m], out[6 * m : 6 * m + 6, 6 * m : 6 * m + 6]
        )
        for q in range(m + 1, n):
            S = Sinv[3 * m : 3 * m + 3, 3 * q : 3 * q + 3]
            Kq, Km = K[q], K[m]
            for i in range(3):
                for j in range(3):
                    out[6 * m + i, 6 * q + j] = S[i, j]
                    out[6 * q + j, 6 * m + i] = S[i, j]
                    H[i, j] = S[i, 0] * Kq[0, j] + S[i, 1] * Kq[1, j] + S[i, 2] * Kq[2, j]  # (S K)_mq
            for i in range(3):
                for j in range(3):
                    out[6 * m + i, 6 * q + 3 + j] = H[i, j]
                    out[6 * q + 3 + j, 6 * m + i] = H[i, j]
                    # R_tr's (q, m) block is S_qm K_m = (K_m^T S_mq)^T
                    v = Km[0, i] * S[0, j] + Km[1, i] * S[1, j] + Km[2, i] * S[2, j]
                    out[6 * q + j, 6 * m + 3 + i] = v
                    out[6 * m + 3 + i, 6 * q + j] = v
            for i in range(3):
                for j in range(3):
                    v = Km[0, i] * H[0, j] + Km[1, i] * H[1, j] + Km[2, i] * H[2, j]  # (K^T S K)_mq
                    out[6 * m + 3 + i, 6 * q + 3 + j] = v
                    out[6 * q + 3 + j, 6 * m + 3 + i] = v
    return True


@jit.kernel(fastmath=jit.REASSOC)
def interacting_wrench(own, T, twist, wrench, diag, Sinv, m33, y):
    """What the native callback needs of interacting_resistance's R (same arguments), without forming R:
    wrench (6N,) = R twist (twist (6N,): each disk's (velocity, angular velocity), translation first) and
    diag (N, 6, 6), R's diagonal blocks. With y = v + K w: the forces S^-1 y and the torques
    K^T S^-1 y + E w. The caller's scratch, so that a callback step allocates little: Sinv (3N, 3N), m33
    (at least 3N + 1, 3, 3: K, E, the sweep's blocks and one more), y (3N,). False, wrench and diag
    untouched, if M is not positive definite."""
    n = own.shape[0]
    K, E, B, P = m33[:n], m33[n : 2 * n], m33[2 * n : 3 * n], m33[3 * n]
    if not _schur(own, T, K, E, Sinv, P, B):
        return False
    for m in range(n):
        w0, w1, w2 = twist[6 * m + 3], twist[6 * m + 4], twist[6 * m + 5]
        for i in range(3):
            y[3 * m + i] = twist[6 * m + i] + (K[m, i, 0] * w0 + K[m, i, 1] * w1 + K[m, i, 2] * w2)
    for m in range(n):
        for i in range(3):
            acc = 0.0
            for j in range(3 * n):
                acc += Sinv[3 * m + i, j] * y[j]
            wrench[6 * m + i] = acc
        f0, f1, f2 = wrench[6 * m], wrench[6 * m + 1], wrench[6 * m + 2]
        w0, w1, w2 = twist[6 * m + 3], twist[6 * m + 4], twist[6 * m + 5]
        for i in range(3):
            wrench[6 * m + 3 + i] = (K[m, 0, i] * f0 + K[m, 1, i] * f1 + K[m, 2, i] * f2) + (
                E[m, i, 0] * w0 + E[m, i, 1] * w1 + E[m, i, 2] * w2
            )
        _diagonal_block(Sinv[3 * m : 3 * m + 3, 3 * m : 3 * m + 3], K[m], E[m], diag[m])
    return True


@jit.helper
def wrench_from_resistance(R, twist, wrench, diag):
    """interacting_wrench's outputs from a resistance R (6N, 6N) given in full: wrench = R twist and diag
    (N, 6, 6), R's diagonal blocks."""
    n = diag.shape[0]
    for i in range(6 * n):
        acc = 0.0
        for j in range(6 * n):
            acc += R[i, j] * twist[j]
        wrench[i] = acc
    for m in range(n):
        for i in range(6):
            for j in range(6):
                diag[m, i, j] = R[6 * m + i, 6 * m + j]


# --- a rigid body's mobility: its centre, moved, and the orientation's correlation (thermal noise)


def centre_of_mobility(M: np.ndarray) -> np.ndarray:
    """The point (body components, from the reference point) about which the translation-rotation
    coupling of the mobility M (6, 6) is symmetric: r = -(tr(M_rr) I - M_rr)^-1 eps : M_tr."""
    coupling, rot = M[:3, 3:], M[3:, 3:]
    axial = np.array(
        [coupling[1, 2] - coupling[2, 1], coupling[2, 0] - coupling[0, 2], coupling[0, 1] - coupling[1, 0]]
    )
    return -np.linalg.solve(np.trace(rot) * np.eye(3) - rot, axial)


def moved(M: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The mobility about the point r (body components) instead of the reference point: T M T^T with the
    point's velocity v + w x r (generalised forces about r)."""
    T = np.eye(6)
    T[:3, 3:] = -np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    return T @ M @ T.T


def orientation_correlation(M_rr: np.ndarray, kT: float, axis, times) -> np.ndarray:
    """<u(t) . u(0)> of a body-fixed unit vector u (body components) for a free rigid body with the
    rotational mobility M_rr: sum_i (u . e_i)^2 exp(-kT (tr M_rr - m_i) t) over M_rr's eigenpairs."""
    values, vectors = np.linalg.eigh(M_rr)
    weights = (np.asarray(axis, float) @ vectors) ** 2
    rates = kT * (values.sum() - values)
    return np.exp(-np.outer(np.asarray(times, float), rates)) @ weights


@jit.kernel
def em_increment(A, rhs, noise, h, c, out):
    """out (6,) = h A^-1 rhs + c L^-T noise, A = L L^T the 6x6 body resistance (not modified): an
    Euler-Maruyama step's drift and thermal parts (brownian.Dynamics.increment), c = sqrt(2 kT h), so that
    the thermal part has covariance 2 kT h A^-1. One compiled call for numpy's three (a tenth of a
    near-wall step's time went to their overheads)."""
    L = A.copy()
    drive = np.empty(6)
    solve_spd6(L, rhs, drive)  # L: A's Cholesky factor below its diagonal
    for i in range(5, -1, -1):  # L^T y = noise
        acc = noise[i]
        for k in range(i + 1, 6):
            acc -= L[k, i] * out[k]
        out[i] = acc / L[i, i]
    for i in range(6):
        out[i] = h * drive[i] + c * out[i]


@jit.kernel
def mobility_difference(plus, minus, u, out):
    """out (6,) = (plus^-1 - minus^-1) u for two 6x6 body resistances (not modified): the random finite
    difference of the mobility applied to its direction (brownian.Dynamics.divergence)."""
    a, b = np.empty(6), np.empty(6)
    solve_spd6(plus.copy(), u, a)
    solve_spd6(minus.copy(), u, b)
    for i in range(6):
        out[i] = a[i] - b[i]
