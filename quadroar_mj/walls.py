"""Near-wall hydrodynamics: the disks' resistance grows as they approach plane walls.

Model. Each disk keeps its free-space tensors K (anisotropic) and G; each wall adds, in its own normal
(n) and tangential (P = I - n n) directions,
    dK = (lam_perp - 1) (n.K.n) n n + (lam_par - 1) P K P,
    dG = (lam_rot_perp - 1) g n n + (lam_rot_par - 1) g P        (G = g I),
with the correction factors of a sphere of radius a whose surface is as far from the wall as the
disk's nearest rim point (gap delta):
    lam_perp     = (6 d^2 + 9 a d + 2 a^2) / (6 d^2 + 2 a d)             Bevan & Prieve, J. Chem. Phys.
                   113, 1228 (2000): Brenner's (1961) exact series to within 1 %, and the lubrication
                   limit a / d at contact;
    lam_par      = 1 / (1 - 9/16 x + 1/8 x^3 - 45/256 x^4 - 1/16 x^5)    Faxen (Happel & Brenner 7-4.28);
    lam_rot_par  = 1 / (1 - 5/16 x^3)                                      Goldman, Cox & Brenner (1967);
    lam_rot_perp = 1 / (1 - 1/8 x^3)                                       Jeffery (1915);
where x = a / (a + d). Several walls add their corrections (first-order reflections).

Range of validity: the far field (d >~ a), to first order in a/h; every factor tends to 1 as the wall
recedes, so free space is the limit, and every factor grows monotonically as the gap shrinks. Near
contact only the normal factor diverges (lubrication); the tangential and rotational ones stay finite
(the true ones diverge logarithmically), and the disk's shape enters only through its free-space K and
the rim gap; translation-rotation coupling near the wall (O(x^4)) is left out. The gap is floored at
GAP_FLOOR a: hard contact, not hydrodynamics, keeps the disks out of the walls.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import jit
from .resistance import MATCHED_SIG, RESISTANCE_SIG, disk_resistance, native_entry

#: Smallest gap the hydrodynamic model sees, in disk radii (lam_perp there is about 21).
GAP_FLOOR = 0.05


@jit.helper
def wall_factors(a, gap):
    """(lam_par, lam_perp, lam_rot_par, lam_rot_perp) at a gap (surface to wall) for radius a."""
    d = max(gap, GAP_FLOOR * a)
    x = a / (a + d)
    x3 = x * x * x
    lam_par = 1.0 / (1.0 - 9.0 / 16.0 * x + x3 / 8.0 - 45.0 / 256.0 * x3 * x - x3 * x * x / 16.0)
    lam_perp = (6.0 * d * d + 9.0 * a * d + 2.0 * a * a) / (6.0 * d * d + 2.0 * a * d)
    lam_rot_par = 1.0 / (1.0 - 5.0 / 16.0 * x3)
    lam_rot_perp = 1.0 / (1.0 - x3 / 8.0)
    return lam_par, lam_perp, lam_rot_par, lam_rot_perp


@jit.helper
def rim_gap(a, frame, centre, wall):
    """The gap between a plane wall (n, offset) and a disk's nearest rim point: the centre's height
    above the wall minus the disk's extent along n, a sqrt(1 - (n.i3)^2); negative if the disk crosses
    it. frame: (3, 3), columns the disk axes; centre: (3,)."""
    n0, n1, n2 = wall[0], wall[1], wall[2]
    h = n0 * centre[0] + n1 * centre[1] + n2 * centre[2] - wall[3]
    c = n0 * frame[0, 2] + n1 * frame[1, 2] + n2 * frame[2, 2]
    return h - a * math.sqrt(max(0.0, 1.0 - c * c))


@jit.helper
def rim_gaps_many(radii, frames, centres, walls, out):
    """out (N,): each disk's smallest rim_gap over the walls (N, 4)."""
    for n in range(radii.shape[0]):
        out[n] = math.inf
        for w in range(walls.shape[0]):
            out[n] = min(out[n], rim_gap(radii[n], frames[n], centres[n], walls[w]))


@jit.helper
def disk_resistance_walls(a, mu, frame, centre, walls, out):
    """Fill out (6, 6) with a disk's resistance near plane walls (N, 4), world components.

    frame: (3, 3), columns the disk axes (i1, i2, i3) in world components; centre: (3,). Written without
    temporaries: the native callback calls it for every disk and step.
    """
    i30, i31, i32 = frame[0, 2], frame[1, 2], frame[2, 2]
    disk_resistance(a, mu, i30, i31, i32, out)
    g = out[3, 3]
    k00, k01, k02 = out[0, 0], out[0, 1], out[0, 2]
    k11, k12, k22 = out[1, 1], out[1, 2], out[2, 2]
    for w in range(walls.shape[0]):
        n0, n1, n2 = walls[w, 0], walls[w, 1], walls[w, 2]
        gap = rim_gap(a, frame, centre, walls[w])
        lam_par, lam_perp, lam_rot_par, lam_rot_perp = wall_factors(a, gap)
        # Kn = K n, knn = n.K.n; P K P = K - n (Kn)^T - (Kn) n^T + knn n n^T
        m0 = k00 * n0 + k01 * n1 + k02 * n2
        m1 = k01 * n0 + k11 * n1 + k12 * n2
        m2 = k02 * n0 + k12 * n1 + k22 * n2
        knn = n0 * m0 + n1 * m1 + n2 * m2
        nv = (n0, n1, n2)
        mv = (m0, m1, m2)
        kv = ((k00, k01, k02), (k01, k11, k12), (k02, k12, k22))
        for i in range(3):
            for j in range(3):
                nn = nv[i] * nv[j]
                pkp = kv[i][j] - nv[i] * mv[j] - mv[i] * nv[j] + knn * nn
                out[i, j] += (lam_perp - 1.0) * knn * nn + (lam_par - 1.0) * pkp
                p = (1.0 if i == j else 0.0) - nn
                out[3 + i, 3 + j] += (lam_rot_perp - 1.0) * g * nn + (lam_rot_par - 1.0) * g * p


@jit.helper
def disk_resistance_walls_many(radii, mu, frames, centres, walls, out):
    for n in range(radii.shape[0]):
        disk_resistance_walls(radii[n], mu, frames[n], centres[n], walls, out[n])


class Boundaries:
    """No-slip plane walls as an object: rows (n1, n2, n3, offset), the plane n.x = offset with the fluid
    on n.x > offset (unit normals), and each disk's clearance to them. A scene owns its boundaries
    (scene.Scene.boundaries); fluid models near walls keep their own for their hydrodynamics, and solvers
    without contact (the analytic one) stop where a clearance reaches zero."""

    def __init__(self, walls):
        self.walls = normalise_walls(walls)
        self.walls.flags.writeable = False

    def __len__(self) -> int:
        return len(self.walls)

    def clearance(self, centres, frames, radii) -> np.ndarray:
        """(N,) each disk's distance from its rim to the nearest wall, negative across one."""
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        out = np.empty(radii.size)
        rim_gaps_many(
            radii,
            np.ascontiguousarray(frames, dtype=float),
            np.ascontiguousarray(centres, dtype=float),
            np.ascontiguousarray(self.walls),
            out,
        )
        return out

    def __repr__(self):
        return f"Boundaries({self.walls.tolist()!r})"


def normalise_walls(walls) -> np.ndarray:
    """(N, 4) planes (n, offset) with unit normals pointing into the fluid."""
    walls = np.atleast_2d(np.asarray(walls, dtype=float))
    if walls.ndim != 2 or walls.shape[1] != 4:
        raise ValueError("walls must be rows (n1, n2, n3, offset): the plane n.x = offset, fluid on n.x > offset")
    norms = np.linalg.norm(walls[:, :3], axis=1)
    if np.any(norms == 0):
        raise ValueError("a wall's normal is zero")
    return walls / norms[:, None]


@jit.helper
def sym3_spread(A):
    """(q, p, p1) of the symmetric 3x3 matrix A: its mean eigenvalue q = trace / 3, the spread
    p = |A - q I|_F / sqrt(6), so that its eigenvalues are q + 2 p cos(phi + 2 pi k / 3) (Smith 1961) and
    all lie within q -+ 2 p, and p1 the sum of its squared off-diagonal entries."""
    p1 = A[0, 1] * A[0, 1] + A[0, 2] * A[0, 2] + A[1, 2] * A[1, 2]
    q = (A[0, 0] + A[1, 1] + A[2, 2]) / 3.0
    p2 = (A[0, 0] - q) ** 2 + (A[1, 1] - q) ** 2 + (A[2, 2] - q) ** 2 + 2.0 * p1
    return q, math.sqrt(p2 / 6.0), p1


@jit.helper
def _sym3_angle(A):
    """(q, p, phi, diagonal) of the symmetric 3x3 matrix A: its eigenvalues are q + 2 p cos(phi + 2 pi k / 3),
    k = 0 the largest, k = 1 the smallest (Smith 1961); diagonal: A is diagonal to round-off (then its
    diagonal entries are the eigenvalues and p, phi are not computed). Near a double eigenvalue phi is
    ill-conditioned and the eigenvalues keep about half the digits (8e-9 of the largest, measured; a test):
    enough for the cap and the matched inertia, which use them."""
    q, p, p1 = sym3_spread(A)
    if p1 <= 1e-30 * (q * q + 1e-300):
        return q, 0.0, 0.0, True
    # r = det((A - q I) / p) / 2, with one division
    b00, b11, b22 = A[0, 0] - q, A[1, 1] - q, A[2, 2] - q
    b01, b02, b12 = A[0, 1], A[0, 2], A[1, 2]
    det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02)
    r = min(1.0, max(-1.0, 0.5 * det / (p * p * p)))
    return q, p, math.acos(r) / 3.0, False


@jit.helper
def sym3_largest(A):
    """The largest eigenvalue of the symmetric 3x3 matrix A (closed form, Smith 1961)."""
    q, p, phi, diagonal = _sym3_angle(A)
    if diagonal:
        return max(A[0, 0], A[1, 1], A[2, 2])
    return q + 2.0 * p * math.cos(phi)


@jit.helper
def sym3_extremes_mean(A):
    """The mean of the smallest and largest eigenvalue of the symmetric 3x3 matrix A: q + p cos(phi + pi/3),
    their two cosines (_sym3_angle) summed into one."""
    q, p, phi, diagonal = _sym3_angle(A)
    if diagonal:
        d0, d1, d2 = A[0, 0], A[1, 1], A[2, 2]
        return 0.5 * (min(d0, d1, d2) + max(d0, d1, d2))
    return q + p * math.cos(phi + math.pi / 3.0)


@jit.helper
def matched_mass(R, dt):
    """(mass, inertia) matching a disk's 6x6 resistance R: dt x the mean of the extreme eigenvalues of
    its translational and of its rotational block (mj/regime.py, "matched" inertia)."""
    return dt * sym3_extremes_mean(R[:3, :3]), dt * sym3_extremes_mean(R[3:, 3:])


# Native entry points, called by mj/native/drag.c for every disk and step (no GIL, no Python).
@native_entry(RESISTANCE_SIG)
def resistance_cfunc(a, mu, xmat, xpos, params, nparams, out):
    """out (36, row major) = disk_resistance_walls for a disk at xpos with site matrix xmat (row major,
    columns the disk axes); params: the walls, (nparams / 4, 4)."""
    disk_resistance_walls(
        a,
        mu,
        numba.carray(xmat, (3, 3)),
        numba.carray(xpos, (3,)),
        numba.carray(params, (nparams // 4, 4)),
        numba.carray(out, (6, 6)),
    )


@native_entry(MATCHED_SIG)
def matched_cfunc(R, dt, out):
    """out[0], out[1] = matched_mass of the 6x6 (row major) resistance R."""
    mass, inertia = matched_mass(numba.carray(R, (6, 6)), dt)
    o = numba.carray(out, (2,))
    o[0] = mass
    o[1] = inertia
