"""The resistive model, written once: disk resistance tensors and the 6x6 grand resistance system.

Every backend uses these functions: the analytic solver calls the compiled kernels in bulk, the MuJoCo
fluid models take their coefficients and forces from here, and the tests rebuild the paper's closed forms
on top of them.

Conventions (the README's Conventions): body frame x1 along the body link, x2 along the flanges,
x3 normal to the I-frame; disk n at r_n = (l_n, b_n, 0); disk angle th_n is a right-handed rotation
about +x2 with th_n = 0 putting the disk in the I-frame plane (normal along x3).
A *twist* is (V, W): velocity of the reference point and angular velocity, translation first.
A *wrench* is (F, tau): force and torque, force first.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.extending import overload

from . import compat, jit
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
def rod_coefficients(mu, radius, length):
    """(along, across, turn, spin): a straight cylinder's translation resistance along and across its
    axis, its rotation resistance about a perpendicular axis through its centre and about its own axis
    (scalars, or numpy arrays of lengths). See rod_resistance."""
    p = 0.5 * length / radius
    logp = np.log(p)
    along = 2.0 * np.pi * mu * length / (logp - 0.207 + 0.980 / p - 0.133 / (p * p))
    across = 4.0 * np.pi * mu * length / (logp + 0.839 + 0.185 / p + 0.233 / (p * p))
    turn = np.pi * mu * length**3 / (3.0 * (logp - 0.662 + 0.917 / p - 0.050 / (p * p)))
    spin = 4.0 * np.pi * mu * radius * radius * length
    return along, across, turn, spin


@jit.helper
def rod_resistance(mu, radius, length, axis, out):
    """Fill ``out`` (6, 6) with the resistance of a straight cylinder about its centre, its axis along body
    axis ``axis`` (0, 1 or 2); a rod about its centre has no translation-rotation coupling.

    Along the axis 2 pi mu L / (ln p + g_par), across it 4 pi mu L / (ln p + g_perp), turning about a
    perpendicular axis pi mu L^3 / (3 (ln p + g_rot)), with p = L / (2 radius) and the end corrections
    g of Tirado, Martinez & Garcia de la Torre (J. Chem. Phys. 81, 2047, 1984): slender-body theory's
    logarithms with finite-length corrections fitted for p from 2 to 30 (docs/frame.md: checked there).
    Spinning about its own axis: 4 pi mu radius^2 L, the infinite cylinder's, without the end caps."""
    along, across, turn, spin = rod_coefficients(mu, radius, length)
    for i in range(6):
        for j in range(6):
            out[i, j] = 0.0
    for i in range(3):
        out[i, i] = along if i == axis else across
        out[3 + i, 3 + i] = spin if i == axis else turn


@jit.kernel
def accumulate_frame(A, frame, b, l, s, work):
    """Add the I-frame's own drag to A (6, 6): the body link (length 2 (l + s) along x1, centred on the
    reference point) and the two flanges (along x2, centred at x1 = +-(l + s), from rim to rim: length
    2 (b - a); the last radius at each end lies along a diameter of its disk, which turns about it, and
    is the disk's) as rigid slender rods (rod_resistance), each on its own (no hydrodynamic interaction
    with the disks or each other).

    frame: (mu, radius, a) (Swimmer.frame); nothing is added at radius 0. The shape's rates drive no net
    frame wrench: the flanges move at -+s' and +-s' along x1 (equal and opposite forces on one line through
    the reference point), and the body link's symmetric stretch pulls its two halves equally along its axis;
    so f is unchanged and the frame only adds resistance. work: scratch (15, 6) from workspace().
    A kernel of its own, not inlined: inlined into every 6x6 kernel it tripled their compile time (4.4 s to
    14.3 s for quadroar_twists); the callers reach it through add_frame, so that a frameless swimmer's
    kernels do not compile it at all."""
    mu, radius = frame[0], frame[1]
    if radius == 0.0:
        return
    R = work[:6]
    r = work[6, :3]
    u = work[7]
    for i in range(6):
        u[i] = 0.0
    r[1], r[2] = 0.0, 0.0
    for rod in range(3):  # the body link, then the flanges at +(l + s) and -(l + s)
        r[0] = 0.0 if rod == 0 else (l + s if rod == 1 else -(l + s))
        rod_resistance(mu, radius, 2.0 * (l + s) if rod == 0 else 2.0 * (b - frame[2]), min(rod, 1), R)
        accumulate_disk(A, u, r, R, u, work[8:])  # u = 0: the f it updates (u itself) stays zero


def add_frame(A, frame, b, l, s, work):
    """accumulate_frame for a frame (mu, radius, a), nothing for None (Swimmer.frame of the paper's
    frameless swimmer). The choice is made when a kernel is compiled (the overload below), so that the
    kernels of a frameless swimmer never compile the frame's code: 2.9 s of every frameless first run."""
    if frame is not None:
        accumulate_frame(A, frame, b, l, s, work)


@overload(add_frame, jit_options={"nogil": True, "error_model": "numpy"})
def _add_frame_compiled(A, frame, b, l, s, work):
    if isinstance(frame, numba.types.NoneType):
        return lambda A, frame, b, l, s, work: None
    return lambda A, frame, b, l, s, work: accumulate_frame(A, frame, b, l, s, work)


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
def quadroar_system(a, mu, b, l, frame, shape, rates, A, f, work):
    """Fill A (6, 6) and f (6,) for the Quadroar at shape (s, th_1..th_4) with rates (s', th_1'..th_4').

    frame: (mu, radius, a) of the I-frame's rods (Swimmer.frame), or None: the paper's, no frame drag.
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
    add_frame(A, frame, b, l, shape[0], work)


@jit.kernel
def quadroar_system_blocks(b, l, frame, shape, rates, R, A, f, work):
    """quadroar_system with the four disks' resistance blocks R (4, 6, 6, body components) given: for
    fluids whose resistance depends on more than the shape (walls)."""
    r = work[6, :3]
    u = work[7]
    _clear_system(A, f, u, r)
    for n in range(4):
        disk_kinematics(n, b, l, shape, rates, r, u)
        accumulate_disk(A, f, r, R[n], u, work[8:])
    add_frame(A, frame, b, l, shape[0], work)


@jit.kernel
def quadroar_system_coupled(b, l, frame, shape, rates, R, A, f, work):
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
    add_frame(A, frame, b, l, shape[0], work)


@jit.helper
def twist_from_blocks(b, l, frame, shape, rates, R, out):
    """Body twist (V, W) (6,) at one shape state, with the disks' resistance blocks R (4, 6, 6) given."""
    A = np.empty((6, 6))
    f = np.empty(6)
    quadroar_system_blocks(b, l, frame, shape, rates, R, A, f, workspace())
    solve_spd6(A, f, out)


@jit.helper
def twist_from_coupled(b, l, frame, shape, rates, R, out):
    """Body twist (V, W) (6,) at one shape state, with the full coupled resistance R (24, 24) given."""
    A = np.empty((6, 6))
    f = np.empty(6)
    quadroar_system_coupled(b, l, frame, shape, rates, R, A, f, workspace())
    solve_spd6(A, f, out)


@jit.helper
def workspace():
    """Scratch space for quadroar_system, so the hot loop allocates nothing."""
    return np.empty((15, 6))


@jit.helper
def quadroar_twists(a, mu, b, l, frame, shapes, rates, out):
    """Body twists (V, W) for many shape states: shapes, rates (M, 5) -> out (M, 6), body components.
    The disks' blocks (their free-space tensors turned by theta_n) go through quadroar_system_blocks, a
    kernel of its own that the energetics' frozen resistance calls too (forces.body_resistance, with the
    same argument types: the shape and the rates copied into buffers of this kernel's), so that a first run
    compiles the 6x6 system once for both: 2 s of every first run. The same arithmetic as quadroar_system's
    (the blocks filled first, then summed in the same order)."""
    A = np.empty((6, 6))
    f = np.empty(6)
    work = workspace()
    R = np.empty((4, 6, 6))
    shape, rate = np.empty(5), np.empty(5)
    for m in range(shapes.shape[0]):
        for k in range(5):
            shape[k] = shapes[m, k]
            rate[k] = rates[m, k]
        for n in range(4):
            disk_resistance_block(a, mu, shape[1 + n], R[n])
        quadroar_system_blocks(b, l, frame, shape, rate, R, A, f, work)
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
    quadroar_system(swimmer.a, swimmer.mu, swimmer.b, swimmer.l, swimmer.frame, shape, rates, A, f, workspace())
    return A, f


def body_twist(swimmer: Swimmer, shape, rates, mu: float | None = None) -> np.ndarray:
    """Body twist (V, W) for shape states (..., 5) and their rates (..., 5); returns (..., 6). mu: the
    fluid's viscosity (default the swimmer's). The arrays reach the kernel as broadcast views (read-only)
    whatever the input, so one compiled signature serves every caller."""
    shape = np.asarray(shape, dtype=float)
    rates = np.asarray(rates, dtype=float)
    lead = np.broadcast_shapes(shape.shape[:-1], rates.shape[:-1])
    s2 = np.ascontiguousarray(np.broadcast_to(shape, lead + (5,)).reshape(-1, 5))
    r2 = np.ascontiguousarray(np.broadcast_to(rates, lead + (5,)).reshape(-1, 5))
    out = np.empty((s2.shape[0], 6))
    mu = swimmer.mu if mu is None else float(mu)
    quadroar_twists(swimmer.a, mu, swimmer.b, swimmer.l, swimmer.frame, s2, r2, out)
    return out.reshape(lead + (6,))


def disk_twists(swimmer: Swimmer, shape, rates, twist) -> np.ndarray:
    """Each disk's twist (v_n, w_n) in body components, (..., 4, 6), for body twists (V, W) (..., 6) at
    shape states (..., 5) with rates (..., 5): v_n = V + W x r_n + s' (front sign) i1, w_n = W + th_n' i2."""
    shape = np.asarray(shape, dtype=float)
    rates = np.asarray(rates, dtype=float)
    twist = np.asarray(twist, dtype=float)
    r = swimmer.disk_positions(shape[..., 0])
    V, W = twist[..., None, :3], twist[..., None, 3:]
    lead = np.broadcast_shapes(shape.shape[:-1], rates.shape[:-1], twist.shape[:-1])
    out = np.empty(lead + (4, 6))
    out[..., :3] = V + np.cross(W, r)
    out[..., 0] += FRONT_SIGN * rates[..., None, 0]
    out[..., 3:] = W
    out[..., 4] += rates[..., 1:]
    return out


@jit.kernel
def twists_from_blocks(b, l, frame, shapes, rates, R, out):
    """Body twists (M, 6) for M shape states (M, 5) with rates (M, 5) and the disks' body-frame resistance
    blocks R (M, 4, 6, 6): twist_from_blocks at each."""
    for m in range(shapes.shape[0]):
        twist_from_blocks(b, l, frame, shapes[m], rates[m], R[m], out[m])


def dissipation(swimmer: Swimmer, shape, rates, twist) -> float:
    """Power dissipated in the fluid, sum over disks of (v_n, w_n) . R_n (v_n, w_n), and the frame's
    (frame_power); never negative."""
    total = float(frame_power(swimmer, shape, rates, twist))
    for n, xi in enumerate(disk_twists(swimmer, shape, rates, twist)):
        total += xi @ disk_tensors(swimmer, shape[1 + n]) @ xi
    return float(total)


@jit.kernel
def _frame_powers(frame, b, l, shapes, rates, twists, out):
    """out (M,): frame_power at M shape states (M, 5), rates (M, 5) and body twists (M, 6)."""
    A = np.empty((6, 6))
    work = workspace()
    mu, radius, a = frame[0], frame[1], frame[2]
    across_flange = rod_coefficients(mu, radius, 2.0 * (b - a))[1]
    for m in range(shapes.shape[0]):
        for i in range(6):
            for j in range(6):
                A[i, j] = 0.0
        accumulate_frame(A, frame, b, l, shapes[m, 0], work)
        along_link = rod_coefficients(mu, radius, 2.0 * (l + shapes[m, 0]))[0]
        acc = 0.0
        for i in range(6):
            for j in range(6):
                acc += twists[m, i] * A[i, j] * twists[m, j]
        ds = rates[m, 0]
        out[m] = acc + (along_link / 3.0 + 2.0 * across_flange) * ds * ds


def frame_power(swimmer: Swimmer, shape, rates, twist) -> np.ndarray:
    """The power (...,) the I-frame's rods dissipate (accumulate_frame's model) at shape states (..., 5)
    with rates (..., 5) and body twists (..., 6); zero for frame_radius 0. Each rod moves rigidly with the
    body, J xi, plus the shape's own motion u: the flanges at +-s' across their axis, the body link's
    stretch (its point at x1 = x moving at x s' / (l + s) along it). The cross terms J^T R u are the
    frame's net wrench from the rates, zero (accumulate_frame), so the power is xi . A_frame xi plus
    s'^2 (2 across_flange + along_link / 3)."""
    shape, rates, twist = (np.asarray(x, dtype=float) for x in (shape, rates, twist))
    lead = np.broadcast_shapes(shape.shape[:-1], rates.shape[:-1], twist.shape[:-1])
    if swimmer.frame_radius == 0.0:
        return np.zeros(lead)
    flat = [
        np.ascontiguousarray(np.broadcast_to(x, lead + x.shape[-1:]).reshape(-1, x.shape[-1]))
        for x in (shape, rates, twist)
    ]
    out = np.empty(flat[0].shape[0])
    _frame_powers(swimmer.frame, swimmer.b, swimmer.l, *flat, out)
    return out.reshape(lead)


#: Names that moved out of this module, kept for one release (with a DeprecationWarning).
MOVED = {
    "inverse3": "quadroar_mj.mobility",
    "torque_free_resistance": "quadroar_mj.mobility",
    "spd_inverse3": "quadroar_mj.mobility",
    "interacting_resistance": "quadroar_mj.mobility",
    "interacting_wrench": "quadroar_mj.mobility",
    "wrench_from_resistance": "quadroar_mj.mobility",
    "native_entry": "quadroar_mj.jit",
    "RESISTANCE_SIG": "quadroar_mj.jit",
    "COUPLED_SIG": "quadroar_mj.jit",
    "oseen_resistance": "quadroar_mj.fluids.oseen",
    "oseen_cfunc": "quadroar_mj.fluids.oseen",
}

__getattr__ = compat.moved(__name__, MOVED)
