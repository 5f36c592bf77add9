"""The resistive model, written once: disk resistance tensors and the 6x6 grand resistance system.

Every backend uses these functions: the analytic solver calls the compiled kernels in bulk, the MuJoCo
fluid models take their coefficients and forces from here, and the tests rebuild the paper's closed forms
on top of them.

Conventions (shared/DESIGN.md section 1): body frame x1 along the body link, x2 along the flanges,
x3 normal to the I-frame; disk n at r_n = (l_n, b_n, 0); disk angle th_n is a right-handed rotation
about +x2 with th_n = 0 putting the disk in the I-frame plane (normal along x3).
A *twist* is (V, W): velocity of the reference point and angular velocity, translation first.
A *wrench* is (F, tau): force and torque, force first.
"""

from __future__ import annotations

import functools
import math

import numba
import numpy as np

from . import jit
from .swimmer import FRONT_SIGN, SIDE_SIGN, Swimmer

# Happel & Brenner (1965) eq. 5-4.29 and the rotation tensor quoted in the paper, section III:
# a thin disk of radius a has translation resistance (32/3) mu a edgewise, 16 mu a broadside,
# and the isotropic rotation resistance (32/3) mu a^3.
EDGEWISE = 32.0 / 3.0
BROADSIDE = 16.0
ROTATION = 32.0 / 3.0


@jit.helper
def disk_principal_resistance(a, mu):
    """Resistances along the disk's own axes (i1, i2, i3): translation (edge, edge, broadside), rotation.

    Returns (6,): mu a (32/3, 32/3, 16) followed by mu (32/3) a^3 three times (paper eq. K and G).
    """
    out = np.empty(6)
    out[0] = mu * EDGEWISE * a
    out[1] = mu * EDGEWISE * a
    out[2] = mu * BROADSIDE * a
    rot = mu * ROTATION * a * a * a
    out[3] = rot
    out[4] = rot
    out[5] = rot
    return out


@jit.helper
def disk_resistance(a, mu, n1, n2, n3, out):
    """Fill ``out`` (6, 6) with the resistance of a disk of radius a and unit normal n about its centre.

    Translation K = k_e I + (k_b - k_e) n n (edgewise k_e, broadside k_b), rotation G = k_r I; a disk
    about its own centre has no translation-rotation coupling. Components are those of n (body or world).
    With n = i3 = (sin th, 0, cos th), a disk turned by th about +x2, K is the paper's printed
    K_n = (8a/3) mu [[5 - cos 2th, 0, sin 2th], [0, 4, 0], [sin 2th, 0, 5 + cos 2th]].
    """
    edge = mu * EDGEWISE * a
    extra = mu * BROADSIDE * a - edge
    rot = mu * ROTATION * a * a * a
    for i in range(6):
        for j in range(6):
            out[i, j] = 0.0
    out[0, 0] = edge + extra * n1 * n1
    out[0, 1] = extra * n1 * n2
    out[0, 2] = extra * n1 * n3
    out[1, 0] = extra * n2 * n1
    out[1, 1] = edge + extra * n2 * n2
    out[1, 2] = extra * n2 * n3
    out[2, 0] = extra * n3 * n1
    out[2, 1] = extra * n3 * n2
    out[2, 2] = edge + extra * n3 * n3
    out[3, 3] = rot
    out[4, 4] = rot
    out[5, 5] = rot


@jit.helper
def disk_resistance_block(a, mu, theta, out):
    """Body-frame resistance (6, 6) of a Quadroar disk turned by theta about +x2 (normal (sin, 0, cos))."""
    disk_resistance(a, mu, math.sin(theta), 0.0, math.cos(theta), out)


@jit.helper
def disk_resistance_many(radii, mu, normals, out):
    """Resistances (N, 6, 6) of N disks with radii (N,) and unit normals (N, 3)."""
    for n in range(radii.shape[0]):
        disk_resistance(radii[n], mu, normals[n, 0], normals[n, 1], normals[n, 2], out[n])


@jit.helper
def accumulate_pair(A, f, rm, rn, R, u, work):
    """Add the share of the resistance block R = R_mn (the wrench on disk m per twist of disk n) to the
    grand resistance system A xi = f.

    Disk n's centre rn (body components) moves with v = V + W x rn + u[:3] and turns with w = W + u[3:]:
    its twist is J_n xi + u with J_n = [[I, -[rn]x], [0, I]]. With the wrench -R_mn (J_n xi + u) on disk
    m, force and torque balance about the reference point give A += J_m^T R_mn J_n and
    f -= J_m^T R_mn u. work: scratch (7, 6).
    """
    # RJ = R J_n: J_n's columns are e_k for k < 3, and (e_k x rn ; e_k) for k >= 3 (W x rn = -[rn]x W).
    RJ = work[:6]
    Ru = work[6]
    for i in range(6):
        RJ[i, 0] = R[i, 0]
        RJ[i, 1] = R[i, 1]
        RJ[i, 2] = R[i, 2]
        RJ[i, 3] = R[i, 3] - R[i, 1] * rn[2] + R[i, 2] * rn[1]
        RJ[i, 4] = R[i, 4] + R[i, 0] * rn[2] - R[i, 2] * rn[0]
        RJ[i, 5] = R[i, 5] - R[i, 0] * rn[1] + R[i, 1] * rn[0]
        acc = 0.0
        for j in range(6):
            acc += R[i, j] * u[j]
        Ru[i] = acc
    # J_m^T RJ: rows 0..2 are RJ's force rows; rows 3..5 are rm x (force rows) + torque rows.
    for j in range(6):
        A[0, j] += RJ[0, j]
        A[1, j] += RJ[1, j]
        A[2, j] += RJ[2, j]
        A[3, j] += rm[1] * RJ[2, j] - rm[2] * RJ[1, j] + RJ[3, j]
        A[4, j] += rm[2] * RJ[0, j] - rm[0] * RJ[2, j] + RJ[4, j]
        A[5, j] += rm[0] * RJ[1, j] - rm[1] * RJ[0, j] + RJ[5, j]
    f[0] -= Ru[0]
    f[1] -= Ru[1]
    f[2] -= Ru[2]
    f[3] -= rm[1] * Ru[2] - rm[2] * Ru[1] + Ru[3]
    f[4] -= rm[2] * Ru[0] - rm[0] * Ru[2] + Ru[4]
    f[5] -= rm[0] * Ru[1] - rm[1] * Ru[0] + Ru[5]


@jit.helper
def accumulate_disk(A, f, r, R, u, work):
    """One disk's own share, J^T R J and -J^T R u (paper eqs. force-balance, torque-balance; Appendix A's
    C_ab and f_a are this sum for four disks): accumulate_pair with m = n."""
    accumulate_pair(A, f, r, r, R, u, work)


@jit.helper
def solve_spd6(A, f, out):
    """Solve the 6x6 symmetric positive-definite system A x = f by Cholesky (A is overwritten)."""
    n = 6
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        if d <= 0.0:
            raise ValueError("grand resistance matrix is not positive definite")
        d = math.sqrt(d)
        A[j, j] = d
        for i in range(j + 1, n):
            acc = A[i, j]
            for k in range(j):
                acc -= A[i, k] * A[j, k]
            A[i, j] = acc / d
    for i in range(n):
        acc = f[i]
        for k in range(i):
            acc -= A[i, k] * out[k]
        out[i] = acc / A[i, i]
    for i in range(n - 1, -1, -1):
        acc = out[i]
        for k in range(i + 1, n):
            acc -= A[k, i] * out[k]
        out[i] = acc / A[i, i]


@jit.helper
def _clear_system(A, f, u, r):
    for i in range(6):
        f[i] = 0.0
        u[i] = 0.0
        for j in range(6):
            A[i, j] = 0.0
    r[2] = 0.0


@jit.helper
def disk_kinematics(n, b, l, shape, rates, r, u):
    """Disk n's centre r (body components) and its twist u relative to the frame, from the shape and its
    rates: the slide moves it along x1 by s, its hinge turns it about x2 (r[2] and u's other entries stay
    zero)."""
    r[0] = FRONT_SIGN[n] * (l + shape[0])
    r[1] = SIDE_SIGN[n] * b
    u[0] = FRONT_SIGN[n] * rates[0]
    u[4] = rates[1 + n]


@jit.helper
def quadroar_system(a, mu, b, l, shape, rates, A, f, work):
    """Fill A (6, 6) and f (6,) for the Quadroar at shape (s, th_1..th_4) with rates (s', th_1'..th_4').

    work: scratch (15, 6) from `workspace()`.
    """
    R = work[:6]
    r = work[6, :3]
    u = work[7]
    _clear_system(A, f, u, r)
    for n in range(4):
        disk_resistance_block(a, mu, shape[1 + n], R)
        disk_kinematics(n, b, l, shape, rates, r, u)
        accumulate_disk(A, f, r, R, u, work[8:])


@jit.helper
def quadroar_system_blocks(b, l, shape, rates, R, A, f, work):
    """quadroar_system with the four disks' resistance blocks R (4, 6, 6, body components) given: for
    fluids whose resistance depends on more than the shape (walls)."""
    r = work[6, :3]
    u = work[7]
    _clear_system(A, f, u, r)
    for n in range(4):
        disk_kinematics(n, b, l, shape, rates, r, u)
        accumulate_disk(A, f, r, R[n], u, work[8:])


@jit.helper
def quadroar_system_coupled(b, l, shape, rates, R, A, f, work):
    """quadroar_system for a fluid that couples the disks: R (24, 24, body components) is the full
    resistance, the wrench on disk m per twist of disk n in rows 6m.., columns 6n.. (hydrodynamic
    interactions)."""
    rm = work[6, :3]
    rn = np.zeros(3)
    u = work[7]
    un = np.zeros(6)
    zero = np.zeros(5)
    _clear_system(A, f, u, rm)
    for m in range(4):
        disk_kinematics(m, b, l, shape, zero, rm, u)
        for n in range(4):
            disk_kinematics(n, b, l, shape, rates, rn, un)
            accumulate_pair(A, f, rm, rn, R[6 * m : 6 * m + 6, 6 * n : 6 * n + 6], un, work[8:])


@jit.helper
def twist_from_blocks(b, l, shape, rates, R, out):
    """Body twist (V, W) (6,) at one shape state, with the disks' resistance blocks R (4, 6, 6) given."""
    A = np.empty((6, 6))
    f = np.empty(6)
    quadroar_system_blocks(b, l, shape, rates, R, A, f, workspace())
    solve_spd6(A, f, out)


@jit.helper
def twist_from_coupled(b, l, shape, rates, R, out):
    """Body twist (V, W) (6,) at one shape state, with the full coupled resistance R (24, 24) given."""
    A = np.empty((6, 6))
    f = np.empty(6)
    quadroar_system_coupled(b, l, shape, rates, R, A, f, workspace())
    solve_spd6(A, f, out)


@jit.helper
def workspace():
    """Scratch space for quadroar_system, so the hot loop allocates nothing."""
    return np.empty((15, 6))


@jit.helper
def quadroar_twists(a, mu, b, l, shapes, rates, out):
    """Body twists (V, W) for many shape states: shapes, rates (M, 5) -> out (M, 6), body components."""
    A = np.empty((6, 6))
    f = np.empty(6)
    work = workspace()
    for m in range(shapes.shape[0]):
        quadroar_system(a, mu, b, l, shapes[m], rates[m], A, f, work)
        solve_spd6(A, f, out[m])


@jit.helper
def disk_frame(theta, out):
    """Fill out (3, 3) with a disk's axes (i1, i2, i3) as columns, body components: the rotation by theta
    about +x2, so that i3 = (sin th, 0, cos th) is the normal of disk_resistance_block."""
    c, s = math.cos(theta), math.sin(theta)
    out[0, 0], out[0, 1], out[0, 2] = c, 0.0, s
    out[1, 0], out[1, 1], out[1, 2] = 0.0, 1.0, 0.0
    out[2, 0], out[2, 1], out[2, 2] = -s, 0.0, c


def disk_tensors(swimmer: Swimmer, theta: float) -> np.ndarray:
    """The 6x6 body-frame resistance block of one disk at angle theta (numpy convenience)."""
    out = np.empty((6, 6))
    disk_resistance_block(swimmer.a, swimmer.mu, float(theta), out)
    return out


def grand_resistance(swimmer: Swimmer, shape, rates=None) -> tuple[np.ndarray, np.ndarray]:
    """(A, f) of the 6x6 system A (V, W) = f at one shape state (body components)."""
    shape = np.ascontiguousarray(shape, dtype=float).reshape(5)
    rates = np.zeros(5) if rates is None else np.ascontiguousarray(rates, dtype=float).reshape(5)
    A = np.empty((6, 6))
    f = np.empty(6)
    quadroar_system(swimmer.a, swimmer.mu, swimmer.b, swimmer.l, shape, rates, A, f, workspace())
    return A, f


def body_twist(swimmer: Swimmer, shape, rates) -> np.ndarray:
    """Body twist (V, W) for shape states (..., 5) and their rates (..., 5); returns (..., 6)."""
    shape = np.asarray(shape, dtype=float)
    rates = np.asarray(rates, dtype=float)
    lead = np.broadcast_shapes(shape.shape[:-1], rates.shape[:-1])
    s2 = np.ascontiguousarray(np.broadcast_to(shape, lead + (5,)).reshape(-1, 5))
    r2 = np.ascontiguousarray(np.broadcast_to(rates, lead + (5,)).reshape(-1, 5))
    out = np.empty((s2.shape[0], 6))
    quadroar_twists(swimmer.a, swimmer.mu, swimmer.b, swimmer.l, s2, r2, out)
    return out.reshape(lead + (6,))


def disk_twists(swimmer: Swimmer, shape, rates, twist) -> np.ndarray:
    """Each disk's twist (v_n, w_n) in body components, (4, 6), for a body twist (V, W)."""
    shape = np.asarray(shape, dtype=float)
    rates = np.asarray(rates, dtype=float)
    twist = np.asarray(twist, dtype=float)
    r = swimmer.disk_positions(shape[0])
    out = np.empty((4, 6))
    out[:, :3] = twist[:3] + np.cross(twist[3:], r)
    out[:, 0] += FRONT_SIGN * rates[0]
    out[:, 3:] = twist[3:]
    out[:, 4] += rates[1:]
    return out


def dissipation(swimmer: Swimmer, shape, rates, twist) -> float:
    """Power dissipated in the fluid, sum over disks of (v_n, w_n) . R_n (v_n, w_n); never negative."""
    total = 0.0
    for n, xi in enumerate(disk_twists(swimmer, shape, rates, twist)):
        total += xi @ disk_tensors(swimmer, shape[1 + n]) @ xi
    return float(total)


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


@jit.helper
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


# --- native entry points ----------------------------------------------------------------------------
def native_entry(signature):
    """Decorator: the function as a C entry point for MuJoCo's native callback (a numba cfunc), compiled
    on first use rather than at import (cached on disk like the kernels): ``f()`` is the compiled CFunc,
    ``f().address`` its address. Importing the package stays cheap in a fresh environment."""

    def wrap(py):
        @functools.cache
        def compiled():
            return jit.entry(signature)(py)

        compiled.__doc__, compiled.__name__, compiled.__wrapped__ = py.__doc__, py.__name__, py
        return compiled

    return wrap


# --- the native entry points' signatures (mj/native/drag.c calls them; no GIL, no Python) ------------
_F64P = numba.types.CPointer(numba.types.float64)
#: A per-disk model's entry point (qm_resistance_fn): radius, mu, the site matrix (9, row major, columns
#: the disk axes), the centre (3), the model's params and their count, and out: the disk's 6x6 world
#: resistance, row major.
RESISTANCE_SIG = numba.types.void(
    numba.types.float64, numba.types.float64, _F64P, _F64P, _F64P, numba.types.int32, _F64P
)
#: A coupled model's entry point (qm_coupled_fn): n disks, radii (n,), mu, site matrices (n x 9),
#: centres (n x 3), twists (n x 6: each disk's world velocity and angular velocity), the model's params and
#: their count; out: the wrench R twist (n x 6, force then torque) and R's diagonal blocks (n x 36, row
#: major; the matched inertia's), R the full (6n x 6n) world resistance (interacting_wrench,
#: wrench_from_resistance).
COUPLED_SIG = numba.types.void(
    numba.types.int32,
    _F64P,
    numba.types.float64,
    _F64P,
    _F64P,
    _F64P,
    _F64P,
    numba.types.int32,
    _F64P,
    _F64P,
)
#: The inertia re-match (qm_matched_fn): a disk's 6x6 resistance, the step, out: (mass, inertia).
MATCHED_SIG = numba.types.void(_F64P, numba.types.float64, _F64P)


@jit.helper
def _oseen_mobility(centres, frames, radii, mu, own, T):
    """fluid.Oseen's grand mobility, as interacting_resistance takes it: own (N, 6, 6) the disks' own
    resistances, T (3N, 3N) the Oseen tensor (I + d d^T / |d|^2) / (8 pi mu |d|) between the translations
    of different disks (T's diagonal blocks are left to interacting_resistance)."""
    n = radii.shape[0]
    for k in range(n):
        disk_resistance(radii[k], mu, frames[k, 0, 2], frames[k, 1, 2], frames[k, 2, 2], own[k])
        for j in range(k):
            d = centres[k] - centres[j]
            r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            c = 1.0 / (8.0 * math.pi * mu * math.sqrt(r2))
            for a in range(3):
                for b in range(3):
                    T[3 * k + a, 3 * j + b] = T[3 * j + b, 3 * k + a] = c * (
                        (1.0 if a == b else 0.0) + d[a] * d[b] / r2
                    )


@jit.kernel
def oseen_resistance(centres, frames, radii, mu, R):
    """R (6N, 6N) = M^-1 of fluid.Oseen (its docstring): the disks' own mobilities (the inverse of
    disk_resistance) on the diagonal, the Oseen tensor between the translations of different disks
    (_oseen_mobility, interacting_resistance). Returns False if M is not positive definite (disks too
    close for the first reflection)."""
    n = radii.shape[0]
    own = np.empty((n, 6, 6))
    T = np.zeros((3 * n, 3 * n))
    _oseen_mobility(centres, frames, radii, mu, own, T)
    return interacting_resistance(own, T, R)


@native_entry(COUPLED_SIG)
def oseen_cfunc(n, radii, mu, xmat, xpos, twist, params, nparams, wrench, diag):
    """fluid.Oseen's native entry point (no params): interacting_wrench of its mobility; NaN if the disks
    are too close."""
    own = np.empty((n, 6, 6))
    T = np.zeros((3 * n, 3 * n))
    _oseen_mobility(numba.carray(xpos, (n, 3)), numba.carray(xmat, (n, 3, 3)), numba.carray(radii, (n,)), mu, own, T)
    out = numba.carray(wrench, (6 * n,))
    Sinv, m33, y = np.empty((3 * n, 3 * n)), np.empty((3 * n + 1, 3, 3)), np.empty(3 * n)
    if not interacting_wrench(own, T, numba.carray(twist, (6 * n,)), out, numba.carray(diag, (n, 6, 6)), Sinv, m33, y):
        out[:] = np.nan
