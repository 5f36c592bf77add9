"""The Stokes model's dense linear algebra: a Cholesky factor two columns at a time, and the Gram product
R = B^T A^-1 B that gives the grand resistance from the Galerkin system (solver.py, near_wall.py)."""

from __future__ import annotations

import math

import numpy as np

from ... import jit


@jit.kernel(fastmath=jit.FINITE)
def cholesky(L):
    """L (n, n), holding a symmetric matrix on and below its diagonal, becomes its lower Cholesky factor
    there (above the diagonal it is not read); False if the matrix is not positive definite.

    Left-looking, two columns (j, j + 1) and four rows at a time: each pass over a row's earlier entries
    serves eight dot products (1.2x the one-column version at n = 72, 1.5x at n = 204)."""
    n = L.shape[0]
    j = 0
    while j < n:
        if j + 1 == n:  # the last column of an odd size
            d = L[j, j]
            for k in range(j):
                d -= L[j, k] * L[j, k]
            if d <= 0.0:
                return False
            L[j, j] = math.sqrt(d)
            break
        # views of the two rows' earlier entries, indexed from 0 (the sums vectorize)
        rj, rk = L[j, :j], L[j + 1, :j]
        d0, e, d1 = L[j, j], L[j + 1, j], L[j + 1, j + 1]
        for k in range(j):
            a, b = rj[k], rk[k]
            d0 -= a * a
            e -= b * a
            d1 -= b * b
        if d0 <= 0.0:
            return False
        d0 = math.sqrt(d0)
        L[j, j] = d0
        inv0 = 1.0 / d0
        e *= inv0
        L[j + 1, j] = e
        d1 -= e * e
        if d1 <= 0.0:
            return False
        d1 = math.sqrt(d1)
        L[j + 1, j + 1] = d1
        inv1 = 1.0 / d1
        i = j + 2
        while i + 3 < n:
            r0, r1, r2, r3 = L[i, :j], L[i + 1, :j], L[i + 2, :j], L[i + 3, :j]
            a0, a1, a2, a3 = L[i, j], L[i + 1, j], L[i + 2, j], L[i + 3, j]
            b0, b1, b2, b3 = L[i, j + 1], L[i + 1, j + 1], L[i + 2, j + 1], L[i + 3, j + 1]
            for k in range(j):
                f, g = rj[k], rk[k]
                x0, x1, x2, x3 = r0[k], r1[k], r2[k], r3[k]
                a0 -= x0 * f
                a1 -= x1 * f
                a2 -= x2 * f
                a3 -= x3 * f
                b0 -= x0 * g
                b1 -= x1 * g
                b2 -= x2 * g
                b3 -= x3 * g
            a0, a1, a2, a3 = a0 * inv0, a1 * inv0, a2 * inv0, a3 * inv0
            L[i, j], L[i + 1, j], L[i + 2, j], L[i + 3, j] = a0, a1, a2, a3
            L[i, j + 1] = (b0 - a0 * e) * inv1
            L[i + 1, j + 1] = (b1 - a1 * e) * inv1
            L[i + 2, j + 1] = (b2 - a2 * e) * inv1
            L[i + 3, j + 1] = (b3 - a3 * e) * inv1
            i += 4
        for r in range(i, n):
            row = L[r, :j]
            a, b = L[r, j], L[r, j + 1]
            for k in range(j):
                a -= row[k] * rj[k]
                b -= row[k] * rk[k]
            a *= inv0
            L[r, j] = a
            L[r, j + 1] = (b - a * e) * inv1
        j += 2
    return True


@jit.kernel(fastmath=jit.FINITE)
def cholesky_solve_gram(A, B, R):
    """R = B^T A^-1 B for A symmetric positive definite (destroyed): R = Y^T Y with L Y = B, L the Cholesky
    factor. Returns False if A is not positive definite.

    The unknowns whose rows of B are zero (on a disk, the densities of degree 2 and up: the rigid motions
    load only those of degree <= 1) are ordered first; Y is zero on them, so the substitution and the Gram
    product run over the loaded rows alone. Inner loops run along rows (contiguous)."""
    n = A.shape[0]
    m = B.shape[1]
    loaded = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for c in range(m):
            if B[i, c] != 0.0:
                loaded[i] = True
                break
    order = np.empty(n, dtype=np.int64)  # the unloaded rows, then the loaded ones, each in their order
    h = n - loaded.sum()
    lo, hi = 0, h
    for i in range(n):
        if loaded[i]:
            order[hi] = i
            hi += 1
        else:
            order[lo] = i
            lo += 1
    if h > 0:
        L = np.empty((n, n))
        for i in range(n):
            for j in range(i + 1):
                L[i, j] = A[order[i], order[j]]
    else:
        L = A
    if not cholesky(L):
        return False
    # Y^T over the loaded rows (the substitution runs along rows); a column of B is zero above its first
    # loaded row (a disk's loads are on its own rows), and so is its column of Y: both sums skip the zeros
    first = np.full(m, n, dtype=np.int64)
    for col in range(m):
        for i in range(h, n):
            if B[order[i], col] != 0.0:
                first[col] = i
                break
    Y = np.zeros((m, n - h))
    c = 0
    while c + 3 < m:  # four right-hand sides at a time share the loads of L's row
        f = min(min(first[c], first[c + 1]), min(first[c + 2], first[c + 3]))
        for i in range(f, n):
            r = order[i]
            a0, a1, a2, a3 = B[r, c], B[r, c + 1], B[r, c + 2], B[r, c + 3]
            # views from the first nonzero on, indexed from 0 (numba then knows the index is not negative,
            # and the sums vectorize)
            row = L[i, f:i]
            y0, y1, y2, y3 = (
                Y[c, f - h : i - h],
                Y[c + 1, f - h : i - h],
                Y[c + 2, f - h : i - h],
                Y[c + 3, f - h : i - h],
            )
            for k in range(i - f):
                g = row[k]
                a0 -= g * y0[k]
                a1 -= g * y1[k]
                a2 -= g * y2[k]
                a3 -= g * y3[k]
            inv = 1.0 / L[i, i]
            Y[c, i - h], Y[c + 1, i - h], Y[c + 2, i - h], Y[c + 3, i - h] = a0 * inv, a1 * inv, a2 * inv, a3 * inv
        c += 4
    for col in range(c, m):
        f = first[col]
        for i in range(f, n):
            acc = B[order[i], col]
            for k in range(f, i):
                acc -= L[i, k] * Y[col, k - h]
            Y[col, i - h] = acc / L[i, i]
    for a in range(m):
        for b in range(a, m):
            lo = max(first[a], first[b]) - h
            ya, yb = Y[a, lo:], Y[b, lo:]
            acc = 0.0
            for k in range(n - h - lo):
                acc += ya[k] * yb[k]
            R[a, b] = acc
            R[b, a] = acc
    return True


@jit.kernel(fastmath=jit.FINITE)
def cholesky_apply_gram(A, B, t, out):
    """out = B^T A^-1 B t for A symmetric positive definite (destroyed: its lower Cholesky factor), one
    right-hand side: R t without R (cholesky_solve_gram makes R itself, 24 right-hand sides). False if A
    is not positive definite."""
    n, m = B.shape
    if not cholesky(A):
        return False
    z = np.empty(n)
    for i in range(n):  # L z = B t
        acc = 0.0
        for c in range(m):
            acc += B[i, c] * t[c]
        row = A[i, :i]
        for k in range(i):
            acc -= row[k] * z[k]
        z[i] = acc / A[i, i]
    for i in range(n - 1, -1, -1):  # L^T y = z, in place
        acc = z[i]
        for k in range(i + 1, n):
            acc -= A[k, i] * z[k]
        z[i] = acc / A[i, i]
    for c in range(m):
        acc = 0.0
        for i in range(n):
            acc += B[i, c] * z[i]
        out[c] = acc
    return True
