"""fluid.model walls, near-wall hydrodynamics from a sphere's factors: the disks' resistance grows as they
approach plane walls.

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

import numba
import numpy as np

from .. import jit
from ..resistance import disk_resistance
from ..walls import GAP_FLOOR, Boundaries, rim_gap
from .base import Bounds, FluidModel
from .free_space import FreeSpace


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


# Native entry points, called by mj/native/drag.c for every disk and step (no GIL, no Python).
@jit.native_entry(jit.RESISTANCE_SIG)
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


class WallModel(FluidModel):
    """What the near-wall models share: the walls (rows n1, n2, n3, offset, the plane n.x = offset with the
    fluid on the side n.x > offset), each disk's clearance to them, and a compiled kernel
    kernel(radii, mu, frames, centres, params, out) that fills the resistance (subclasses set it)."""

    pose_dependent = True
    applies = Bounds.WALLS

    def __init__(self, mu: float, walls):
        self.free = FreeSpace(mu)
        self.mu = self.free.mu
        self.boundaries = Boundaries(walls)
        self.walls = self.boundaries.walls

    @classmethod
    def from_settings(cls, mu, walls=None, resolution=None, swimmer=None):
        return cls(mu, walls)

    def fill(self, centres, frames, radii, params, out):
        """out from the model's compiled kernel (self.kernel) with its params."""
        self.kernel(
            np.ascontiguousarray(radii, dtype=float).reshape(-1),
            self.mu,
            np.ascontiguousarray(frames, dtype=float),
            np.ascontiguousarray(centres, dtype=float),
            params,
            out,
        )
        return out

    def clearance(self, centres, frames, radii):
        return self.boundaries.clearance(centres, frames, radii)

    def __repr__(self):
        return f"{type(self).__name__}(mu={self.mu!r}, walls={self.walls.tolist()!r})"


class PlaneWalls(WallModel):
    """Disks near plane walls: free-space drag plus the sphere-factor wall corrections above (pose
    dependent, block diagonal)."""

    name = "walls"
    analytic_cost = (16.0, 16.0)

    def __init__(self, mu: float, walls):
        super().__init__(mu, walls)
        self.kernel = disk_resistance_walls_many

    def resistance(self, centres, frames, radii):
        return self.fill(centres, frames, radii, self.walls, np.empty((len(radii), 6, 6)))

    def native_kernel(self):
        return resistance_cfunc().address, np.ascontiguousarray(self.walls.ravel())
