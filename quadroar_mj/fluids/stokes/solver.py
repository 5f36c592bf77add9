"""The Stokes model in unbounded fluid: the Galerkin blocks between disks, the assembly and its solve
(Cholesky), compiled end to end (the package docstring has the method)."""

from __future__ import annotations

import math

import numba
import numpy as np

from ... import jit
from ...resistance import disk_frame, twist_from_coupled
from ...swimmer import FRONT_SIGN, SIDE_SIGN
from ..base import split_work
from . import discretization, rods, wall_rules
from .linalg import cholesky, cholesky_apply_gram, cholesky_solve_gram  # noqa: F401 (cholesky: this module's API)


@jit.kernel(fastmath=jit.FINITE)
def _pair_block(X, Y, Wm, Wn, Em, En, inv8pimu, out):
    """out (3K, 3K) += the Galerkin block between disk m (points X (Q, 3), weighted basis Wm (Q, K), axes
    Em (3, 3) as columns) and disk n (Y, Wn, En): sum_qs Wm_qi e_alpha^m . S(X_q - Y_s) e_beta^n Wn_sj.

    In world components the Stokeslet is seven scalar kernels, 1/r and d_c d_d / r^3 (c <= d, d = x - y).
    Each is taken against both bases once (H_k = Wm^T G_k Wn, K x Kn), and the block is turned into the
    disks' axes at the end: out_(a i),(b j) = (e_a^m . e_b^n) H_0 + sum_{c <= d} (Em_ca En_db + [c != d]
    Em_da En_cb) H_cd. Seven kernels instead of the nine entries of the rotated Stokeslet, and the rotation
    once per block instead of once per point pair."""
    Q, K = Wm.shape
    S, Kn = Wn.shape
    YT = np.ascontiguousarray(Y.T)
    WnT = np.ascontiguousarray(Wn.T)  # (Kn, S): contiguous in s
    CS = 7 * S
    G = np.empty((Q, CS))  # G[q, k S + s]: kernel k from test point q to source point s
    for q in range(Q):
        x0, x1, x2 = X[q, 0], X[q, 1], X[q, 2]
        for s in range(S):
            d0 = x0 - YT[0, s]
            d1 = x1 - YT[1, s]
            d2 = x2 - YT[2, s]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            ir = 1.0 / math.sqrt(r2)
            ir3 = ir / r2
            G[q, s] = ir
            G[q, S + s] = d0 * d0 * ir3
            G[q, 2 * S + s] = d0 * d1 * ir3
            G[q, 3 * S + s] = d0 * d2 * ir3
            G[q, 4 * S + s] = d1 * d1 * ir3
            G[q, 5 * S + s] = d1 * d2 * ir3
            G[q, 6 * S + s] = d2 * d2 * ir3
    V = np.zeros((K, CS))  # V = Wm^T G: the test sums first, over rows 7 S long
    for i in range(K):
        for q in range(Q):
            f = Wm[q, i]
            for ks in range(CS):
                V[i, ks] += f * G[q, ks]
    H = np.empty((7, K * Kn))  # H_k = (V_k) Wn
    for i in range(K):
        for k in range(7):
            for j in range(Kn):
                acc = 0.0
                for s in range(S):
                    acc += V[i, k * S + s] * WnT[j, s]
                H[k, i * Kn + j] = acc
    blk = np.empty(K * Kn)
    for a in range(3):
        for b in range(3):
            p0, p1, p2 = Em[0, a], Em[1, a], Em[2, a]
            r0, r1, r2 = En[0, b], En[1, b], En[2, b]
            c0 = (p0 * r0 + p1 * r1 + p2 * r2) * inv8pimu
            c1 = p0 * r0 * inv8pimu
            c2 = (p0 * r1 + p1 * r0) * inv8pimu
            c3 = (p0 * r2 + p2 * r0) * inv8pimu
            c4 = p1 * r1 * inv8pimu
            c5 = (p1 * r2 + p2 * r1) * inv8pimu
            c6 = p2 * r2 * inv8pimu
            for ij in range(K * Kn):
                blk[ij] = (
                    c0 * H[0, ij]
                    + c1 * H[1, ij]
                    + c2 * H[2, ij]
                    + c3 * H[3, ij]
                    + c4 * H[4, ij]
                    + c5 * H[5, ij]
                    + c6 * H[6, ij]
                )
            for i in range(K):
                for j in range(Kn):
                    out[a * K + i, b * Kn + j] += blk[i * Kn + j]


@jit.kernel(fastmath=jit.FINITE, inline=True)
def kernel_moments(ker, WnT, V, q):
    """V[3 a + b, j, q] = sum_s ker[a, b, s] WnT[j, s]: test point q's kernel (3, 3, S) against the other
    disk's weighted basis (Kn, S), contiguous in s; V (9, Kn, Q) holds every test point's (test_sums)."""
    Kn, S = WnT.shape
    for a in range(3):
        for b in range(3):
            m = 3 * a + b
            j = 0
            while j + 4 <= Kn:  # four basis functions a pass over the kernel's row
                a0 = a1 = a2 = a3 = 0.0
                for s in range(S):
                    k = ker[a, b, s]
                    a0 += k * WnT[j, s]
                    a1 += k * WnT[j + 1, s]
                    a2 += k * WnT[j + 2, s]
                    a3 += k * WnT[j + 3, s]
                V[m, j, q], V[m, j + 1, q], V[m, j + 2, q], V[m, j + 3, q] = a0, a1, a2, a3
                j += 4
            for jj in range(j, Kn):
                acc = 0.0
                for s in range(S):
                    acc += ker[a, b, s] * WnT[jj, s]
                V[m, jj, q] = acc


@jit.kernel(fastmath=jit.FINITE, inline=True)
def test_sums(WT, V, out):
    """out[m, i, j] = sum_q WT[i, q] V[m, j, q]: the test functions (K, Q) against every test point's
    kernel moments (V (M, Kn, Q), contiguous in q), as contiguous dot products, four j a pass over WT's
    row. Summing the test points this way rather than adding each one's rank-one share to the block
    streams the block through memory once, not once per test point (a near disk's own image block on
    wall_slide: 77.6 -> 48.8 microseconds)."""
    K, Q = WT.shape
    Kn = V.shape[1]
    for m in range(V.shape[0]):
        for i in range(K):
            wi = WT[i]
            j = 0
            while j + 4 <= Kn:
                v0, v1, v2, v3 = V[m, j], V[m, j + 1], V[m, j + 2], V[m, j + 3]
                a0 = a1 = a2 = a3 = 0.0
                for q in range(Q):
                    w = wi[q]
                    a0 += w * v0[q]
                    a1 += w * v1[q]
                    a2 += w * v2[q]
                    a3 += w * v3[q]
                out[m, i, j], out[m, i, j + 1], out[m, i, j + 2], out[m, i, j + 3] = a0, a1, a2, a3
                j += 4
            for jj in range(j, Kn):
                vj = V[m, jj]
                acc = 0.0
                for q in range(Q):
                    acc += wi[q] * vj[q]
                out[m, i, jj] = acc


#: The refinement of the rule between two close disks (near_pair_block): its points are the graded wall
#: rule's for half their rim gap, times this (Solver's pair_refine).
PAIR_REFINE = 1.5


#: Two disks take that rule from this far (radii) inside their degree's PLAIN_REACH on. The reaches are
#: round numbers that a swimmer meets exactly (the front and rear disks are 4 a apart at every stroke's
#: shortest, degree 2's reach): there a threshold at the reach itself would pick either rule on round-off
#: (a rotated frame: 9e-5 of R apart). The two rules differ there by the default rule's error, below 1e-4
#: of the interaction part, so R jumps by that much where a pair crosses the threshold.
GRADED_MARGIN = 1e-3


@jit.kernel
def near_pair_block(cm, Em, am, cn, En, an, degree, C, refine, inv8pimu, out):
    """out (3K, 3K) += the Galerkin block between two close disks (centres c, axes E as columns, radii a)
    on a rule that resolves their gap: on each disk the graded rule of a disk edge-on to a wall
    (wall_rules.graded_rule) for half the rim gap g, crowding towards the rim point that faces the other
    disk in v = sqrt(1 - rho^2) and in angle at the scale sqrt(g) of the nearly singular kernel there.
    The default rule, fixed by the degree, loses the kernel's peak nearer than the degree's
    discretization.PLAIN_REACH (a 3.4 % error at 2.2 a)."""
    d0, d1, d2 = cn[0] - cm[0], cn[1] - cm[1], cn[2] - cm[2]
    gap = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) / (0.5 * (am + an)) - 2.0
    half = 0.5 * max(gap, 2e-3)
    radial, angular = wall_rules.graded_points(half, refine)
    # the direction to the other disk's centre in each disk's axes: where its rim faces the other disk
    phi_m = math.atan2(d0 * Em[0, 1] + d1 * Em[1, 1] + d2 * Em[2, 1], d0 * Em[0, 0] + d1 * Em[1, 0] + d2 * Em[2, 0])
    phi_n = math.atan2(-d0 * En[0, 1] - d1 * En[1, 1] - d2 * En[2, 1], -d0 * En[0, 0] - d1 * En[1, 0] - d2 * En[2, 0])
    xi, eta, w = wall_rules.graded_rule(radial, angular, half, 1.0, phi_m)
    Xm, Wm = wall_rules.disk_points(cm, Em, am, degree, xi, eta, w, C)
    xi, eta, w = wall_rules.graded_rule(radial, angular, half, 1.0, phi_n)
    Xn, Wn = wall_rules.disk_points(cn, En, an, degree, xi, eta, w, C)
    _pair_block(Xm, Xn, Wm, Wn, Em, En, inv8pimu, out)


@jit.kernel
def assemble(centres, frames, radii, mu, A0, mom, xi, eta, w, P, near, rod, A, B):
    """Fill the Galerkin matrix A (3KN + e, 3KN + e) and the rigid-motion loads B (3KN + e, 6N), world
    components; e = rods.unknowns(rod, N), the I-frame's rods' (rods.add_rods; rod: Solver.rod, None
    without rods), after the disks'. near (Solver.near): the centre distance (in mean radii) below which
    two disks' block takes the rule that resolves their gap (near_pair_block), the degree, that rule's
    refinement and the basis' monomial coefficients."""
    N = radii.shape[0]
    Q, K = P.shape
    M = 3 * K
    X = np.empty((N, Q, 3))
    Wp = np.empty((N, Q, K))
    for n in range(N):
        a = radii[n]
        for q in range(Q):
            for c in range(3):
                X[n, q, c] = centres[n, c] + a * (xi[q] * frames[n, c, 0] + eta[q] * frames[n, c, 1])
            for i in range(K):
                Wp[n, q, i] = a * a * w[q] * P[q, i]
    A[:] = 0.0
    B[:] = 0.0
    inv8pimu = 1.0 / (8.0 * math.pi * mu)
    for m in range(N):
        a = radii[m]
        scale = a * a * a / mu
        for i in range(M):
            for j in range(M):
                A[m * M + i, m * M + j] = scale * A0[i, j]
        # rigid motions of disk m: v + w x (a (xi i1 + eta i2)), tested by P_i e_alpha
        E = frames[m]
        for alpha in range(3):
            for i in range(K):
                row = m * M + alpha * K + i
                for c in range(3):
                    B[row, 6 * m + c] = a * a * E[c, alpha] * mom[0, i]
                # e_alpha . (w x r) = w . (r x e_alpha), r = a (xi i1 + eta i2); (i_1 x e_alpha) etc.
                for c in range(3):
                    cx = E[(c + 1) % 3, 0] * E[(c + 2) % 3, alpha] - E[(c + 2) % 3, 0] * E[(c + 1) % 3, alpha]
                    cy = E[(c + 1) % 3, 1] * E[(c + 2) % 3, alpha] - E[(c + 2) % 3, 1] * E[(c + 1) % 3, alpha]
                    B[row, 6 * m + 3 + c] = a * a * a * (cx * mom[1, i] + cy * mom[2, i])
    below, degree, refine = near[0], int(near[1]), near[2]
    C = near[3:].reshape((K, K))
    for m in range(N):
        for n in range(m + 1, N):
            blk = A[m * M : (m + 1) * M, n * M : (n + 1) * M]
            d0, d1, d2 = centres[n, 0] - centres[m, 0], centres[n, 1] - centres[m, 1], centres[n, 2] - centres[m, 2]
            if math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < 0.5 * (radii[m] + radii[n]) * below:
                cm, cn = centres[m], centres[n]
                near_pair_block(cm, frames[m], radii[m], cn, frames[n], radii[n], degree, C, refine, inv8pimu, blk)
            else:
                _pair_block(X[m], X[n], Wp[m], Wp[n], frames[m], frames[n], inv8pimu, blk)
            for i in range(M):  # the single layer is symmetric
                for j in range(M):
                    A[n * M + i, m * M + j] = blk[j, i]
    rods.couple(centres, frames, radii, mu, X, Wp, degree, C, rod, A, B)


@jit.kernel
def _resistance(centres, frames, radii, mu, A0, mom, xi, eta, w, P, near, rod, A, B, R):
    """Assemble and solve: R (6N, 6N) = B^T A^-1 B, less the rods' resistive part where there are rods
    (rods.uncouple); False if the disks overlap (A not positive)."""
    assemble(centres, frames, radii, mu, A0, mom, xi, eta, w, P, near, rod, A, B)
    if not cholesky_solve_gram(A, B, R):
        return False
    rods.uncouple_maybe(centres, radii, mu, rod, R)
    return True


@jit.kernel
def _swimmer_twists(a, b, l, mu, frame, shapes, rates, A0, mom, xi, eta, w, P, near, rod, out):
    """Body twists (M, 6) of the Quadroar for shape states and rates (M, 5): the disks' resistance at their
    body-frame poses (it depends on the shape only), in the one 6x6 system (resistance.py). Returns False
    if the disks overlap."""
    M = 4 * A0.shape[0] + rods.unknowns(rod, 4)
    centres = np.zeros((4, 3))
    frames = np.empty((4, 3, 3))
    radii = np.full(4, a)
    A = np.empty((M, M))
    B = np.empty((M, 24))
    R = np.empty((24, 24))
    for k in range(shapes.shape[0]):
        for n in range(4):
            centres[n, 0] = FRONT_SIGN[n] * (l + shapes[k, 0])
            centres[n, 1] = SIDE_SIGN[n] * b
            disk_frame(shapes[k, 1 + n], frames[n])
        if not _resistance(centres, frames, radii, mu, A0, mom, xi, eta, w, P, near, rod, A, B, R):
            return False
        twist_from_coupled(b, l, frame, shapes[k], rates[k], R, out[k])
    return True


@jit.kernel
def _unpack(p):
    """(A0, mom, xi, eta, w, P, near, the rods' parameters after them) from Solver.native_params' array."""
    K, Q = int(p[0]), int(p[1])
    M = 3 * K
    o = 2
    A0 = p[o : o + M * M].reshape((M, M))
    o += M * M
    mom = p[o : o + 3 * K].reshape((3, K))
    o += 3 * K
    xi, eta, w = p[o : o + Q], p[o + Q : o + 2 * Q], p[o + 2 * Q : o + 3 * Q]
    o += 3 * Q
    P = p[o : o + Q * K].reshape((Q, K))
    o += Q * K
    return A0, mom, xi, eta, w, P, p[o : o + 3 + K * K], p[o + 3 + K * K :]


@jit.kernel
def _apply(n, radii, mu, xmat, xpos, twist, p, rod, wrench, diag):
    """The free-space entry points' work (rod: the rods' parameters, or None for a frameless solver)."""
    A0, mom, xi, eta, w, P, near, _ = _unpack(p)
    M = n * A0.shape[0] + rods.unknowns(rod, n)
    A = np.empty((M, M))
    B = np.empty((M, 6 * n))
    centres = numba.carray(xpos, (n, 3))
    frames = numba.carray(xmat, (n, 3, 3))
    out = numba.carray(wrench, (6 * n,))
    r, xi6 = numba.carray(radii, (n,)), numba.carray(twist, (6 * n,))
    assemble(centres, frames, r, mu, A0, mom, xi, eta, w, P, near, rod, A, B)
    if not cholesky_apply_gram(A, B, xi6, out):
        out[:] = np.nan
    elif rods.unknowns(rod, n):  # less the rods' resistive part, applied (24 x 24, beside the solve: nothing)
        part = np.zeros((6 * n, 6 * n))
        rods.uncouple_maybe(centres, r, mu, rod, part)
        out += part @ xi6
    numba.carray(diag, (36 * n,))[:] = np.nan


@jit.native_entry(jit.COUPLED_SIG)
def coupled_wrench_cfunc(n, radii, mu, xmat, xpos, twist, params, nparams, wrench, diag):
    """The free-space model's entry point for the native callback and the plugin (mj/native/drag.c): the
    wrench R twist of n disks at xpos with site matrices xmat (row major, columns the disk axes), by one
    solve (linalg.cholesky_apply_gram: B^T A^-1 B twist, without R); params: Solver.native_params. The
    disks' inertia is never re-matched in free space, so nothing reads diag (it is NaN). NaN if the
    disks overlap (MuJoCo then flags the bad state)."""
    _apply(n, radii, mu, xmat, xpos, twist, numba.carray(params, (nparams,)), None, wrench, diag)


@jit.native_entry(jit.COUPLED_SIG)
def coupled_wrench_rods_cfunc(n, radii, mu, xmat, xpos, twist, params, nparams, wrench, diag):
    """coupled_wrench_cfunc with the frame's rods coupled in (rods.py): their parameters after the
    disks' in params (Solver.native_params); a kernel of its own, so that a frameless model's first run
    does not compile the rods."""
    p = numba.carray(params, (nparams,))
    _apply(n, radii, mu, xmat, xpos, twist, p, _unpack(p)[7], wrench, diag)


class Solver:
    """The grand resistance of disks in unbounded Stokes flow at one resolution (stokes.py docstring)."""

    def __init__(
        self,
        mu: float = 1.0,
        resolution: discretization.Resolution = discretization.Resolution(),
        *,
        pair_refine: float = PAIR_REFINE,
        graded_below: float | None = None,
        frame_radius: float = 0.0,
        rod_refine: float = 1.0,
        flange: tuple[float, float] | None = None,
    ):
        """pair_refine: the refinement of the rule between close disks; graded_below: the centre distance
        (in mean radii) below which two disks take it, by default where their degree's default rule stops
        serving (discretization.PLAIN_REACH, less GRADED_MARGIN; 0: never, the default rule everywhere).
        frame_radius: the I-frame's rods' radius (geometry.frame_radius), whose hydrodynamic interactions
        with the disks and each other then enter a Quadroar's resistance (rods.py; 0: none, the disks
        alone); rod_refine: the refinement of the rods' rules; flange: (2 b, a) of the swimmer, whose blocks
        between a flange's rod and its own disks, the same at every hinge angle, are then computed once
        (rods.own_block) rather than at every configuration (a Quadroar state at radius 0.05: 11 ms -> 1.2 ms)."""
        if not mu > 0:
            raise ValueError(f"viscosity must be positive, got {mu!r}")
        if not frame_radius >= 0:
            raise ValueError(f"the frame's radius must be zero or positive, got {frame_radius!r}")
        self.mu = float(mu)
        self.resolution = resolution
        p = resolution.degree
        self._A0 = discretization.self_block(p)
        self._mom = discretization.moments(p)
        self._xi, self._eta, self._w = resolution.rule()
        self._P = discretization.basis_values(p, self._xi, self._eta)
        below = discretization.PLAIN_REACH[p] - GRADED_MARGIN if graded_below is None else float(graded_below)
        self.frame_radius = float(frame_radius)
        C = discretization.basis(p)
        #: the rule between close disks (assemble's near): where it starts, the degree, its refinement, the basis
        self.near = np.concatenate([[below, p, float(pair_refine)], C.ravel()])
        #: the frame's rods (rods.HEAD's layout), None without
        self.rod = rods.parameters(self.mu, self.frame_radius, p, C, flange, float(pair_refine), rod_refine)
        self._args = (self._A0, self._mom, self._xi, self._eta, self._w, self._P, self.near, self.rod)
        self._flat = None  # native_params

    @property
    def unknowns_per_disk(self) -> int:
        return self._A0.shape[0]

    def _inputs(self, centres, frames, radii):
        """Contiguous (centres, frames, radii) and empty (A, B) for them."""
        centres = np.ascontiguousarray(centres, dtype=float).reshape(-1, 3)
        frames = np.ascontiguousarray(frames, dtype=float).reshape(-1, 3, 3)
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        n = radii.size
        M = n * self.unknowns_per_disk + (rods.UNKNOWNS if self.rod is not None and n == 4 else 0)
        return centres, frames, radii, np.empty((M, M)), np.empty((M, 6 * n))

    def galerkin(self, centres, frames, radii) -> tuple[np.ndarray, np.ndarray]:
        """(A, B): the Galerkin matrix and the rigid-motion loads (see the module docstring), with the
        frame's rods' rows last for the four disks of a Quadroar with a frame (rods.add_rods)."""
        centres, frames, radii, A, B = self._inputs(centres, frames, radii)
        assemble(centres, frames, radii, self.mu, *self._args, A, B)
        return A, B

    def resistance(self, centres, frames, radii) -> np.ndarray:
        """R (6N, 6N), symmetric positive definite: the wrenches on the disks are -R times their twists.
        With a frame (four disks in the swimmer's order): the disks' resistance with the frame's rods coupled
        in, less the rods' resistive part that the caller adds (rods.uncouple)."""
        centres, frames, radii, A, B = self._inputs(centres, frames, radii)
        R = np.empty((B.shape[1], B.shape[1]))
        if not _resistance(centres, frames, radii, self.mu, *self._args, A, B, R):
            raise ValueError(OVERLAP)
        return R

    def native_params(self) -> np.ndarray:
        """The flat array coupled_wrench_cfunc reads: K, Q, then the self block, the moments, the rule (xi, eta,
        w), the basis at its points and the close disks' rule (near); then the rods' (rod), if any
        (coupled_wrench_rods_cfunc reads them)."""
        if self._flat is None:  # once: the C entry points read it at every call
            K, Q = self._P.shape[1], self._P.shape[0]
            parts = [[K, Q], self._A0.ravel(), self._mom.ravel(), self._xi, self._eta, self._w, self._P.ravel()]
            parts += [self.near] + ([] if self.rod is None else [self.rod])
            self._flat = np.ascontiguousarray(np.concatenate(parts), dtype=float)
        return self._flat

    def swimmer_twists(self, swimmer, shapes: np.ndarray, rates: np.ndarray, *, workers: int = 2) -> np.ndarray:
        """The Quadroar's body twists (M, 6) at shape states and rates (M, 5), compiled end to end and
        split over `workers` threads (the kernel releases the GIL)."""
        shapes = np.ascontiguousarray(shapes, dtype=float).reshape(-1, 5)
        rates = np.ascontiguousarray(rates, dtype=float).reshape(-1, 5)
        out = np.empty((shapes.shape[0], 6))
        args = self._args
        sw = swimmer

        def part(lo, hi):
            return _swimmer_twists(sw.a, sw.b, sw.l, self.mu, sw.frame, shapes[lo:hi], rates[lo:hi], *args, out[lo:hi])

        if not all(split_work(shapes.shape[0], part, workers)):
            raise ValueError(OVERLAP)
        return out


OVERLAP = "disks overlap or touch: the Stokes single layer is not positive there"
