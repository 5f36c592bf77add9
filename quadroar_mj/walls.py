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

from .resistance import disk_resistance

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")

#: Smallest gap the hydrodynamic model sees, in disk radii (lam_perp there is about 21).
GAP_FLOOR = 0.05


@_jit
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


@_jit
def rim_gap(a, normal3, centre, wall):
    """Distance from the plane wall (n, offset: n.x = offset, fluid on n.x > offset) to the disk's
    nearest point: the centre's height minus the disk's extent along n, a sqrt(1 - (n.i3)^2)."""
    h = wall[0] * centre[0] + wall[1] * centre[1] + wall[2] * centre[2] - wall[3]
    c = wall[0] * normal3[0] + wall[1] * normal3[1] + wall[2] * normal3[2]
    return h - a * math.sqrt(max(0.0, 1.0 - c * c))


@_jit
def disk_resistance_walls(a, mu, frame, centre, walls, out):
    """Fill out (6, 6) with a disk's resistance near plane walls (N, 4), world components.

    frame: (3, 3), columns the disk axes (i1, i2, i3) in world components; centre: (3,).
    """
    i3 = np.empty(3)
    for k in range(3):
        i3[k] = frame[k, 2]
    disk_resistance(a, mu, i3[0], i3[1], i3[2], out)
    g = out[3, 3]
    K = out[:3, :3].copy()
    for w in range(walls.shape[0]):
        n = walls[w, :3]
        lam_par, lam_perp, lam_rot_par, lam_rot_perp = wall_factors(a, rim_gap(a, i3, centre, walls[w]))
        Kn = K @ n
        knn = n @ Kn
        # P K P = K - n (Kn)^T - (Kn) n^T + knn n n^T
        for i in range(3):
            for j in range(3):
                nn = n[i] * n[j]
                pkp = K[i, j] - n[i] * Kn[j] - Kn[i] * n[j] + knn * nn
                out[i, j] += (lam_perp - 1.0) * knn * nn + (lam_par - 1.0) * pkp
                p = (1.0 if i == j else 0.0) - nn
                out[3 + i, 3 + j] += (lam_rot_perp - 1.0) * g * nn + (lam_rot_par - 1.0) * g * p


@_jit
def disk_resistance_walls_many(radii, mu, frames, centres, walls, out):
    for n in range(radii.shape[0]):
        disk_resistance_walls(radii[n], mu, frames[n], centres[n], walls, out[n])


def normalise_walls(walls) -> np.ndarray:
    """(N, 4) planes (n, offset) with unit normals pointing into the fluid."""
    walls = np.atleast_2d(np.asarray(walls, dtype=float))
    if walls.ndim != 2 or walls.shape[1] != 4:
        raise ValueError("walls must be rows (n1, n2, n3, offset): the plane n.x = offset, fluid on n.x > offset")
    norms = np.linalg.norm(walls[:, :3], axis=1)
    if np.any(norms == 0):
        raise ValueError("a wall's normal is zero")
    return walls / norms[:, None]
