"""Plane walls as the geometry every model and backend shares: the walls (rows n1, n2, n3, offset, the
plane n.x = offset with the fluid on n.x > offset), each disk's rim gap to them (Boundaries), and the
closed-form 3x3 eigenvalues of the near-wall models' caps (MuJoCo's matched inertia, mj/regime.py, takes
the same closed form in C).
The sphere-factor wall model is fluids/plane_walls.py."""

from __future__ import annotations

import math

import numpy as np

from . import compat, jit

#: Smallest gap the hydrodynamic model sees, in disk radii (lam_perp there is about 21).
GAP_FLOOR = 0.05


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
    enough for the cap, which uses them (and for the matched inertia, whose C has the same closed form)."""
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


#: Names that moved out of this module, kept for one release (with a DeprecationWarning).
MOVED = {
    "wall_factors": "quadroar_mj.fluids.plane_walls",
    "disk_resistance_walls": "quadroar_mj.fluids.plane_walls",
    "disk_resistance_walls_many": "quadroar_mj.fluids.plane_walls",
    "resistance_cfunc": "quadroar_mj.fluids.plane_walls",
    "matched_mass": "quadroar_mj.mj.regime",
}

__getattr__ = compat.moved(__name__, MOVED)
