"""fluid.model disk_walls: each disk's resistance near each wall from the table (wall_table.py), and the
disks interacting as point forces, directly and through the walls (coupled_resistance)."""

from __future__ import annotations

import math

import numba
import numpy as np

from .. import jit
from ..mobility import interacting_resistance, torque_free_resistance
from ..walls import sym3_largest, sym3_spread
from .base import NativeResistance
from .plane_walls import WallModel
from .stokes.images import image_kernel_local, wall_coordinates
from .wall_table import SCRATCH, disk_resistance_table, disk_table, parameters


@jit.kernel(fastmath=jit.REASSOC)
def _coupled_mobility(radii, mu, frames, centres, params, blocks, T, m33, flat, local):
    """coupled_resistance's grand mobility, as resistance.interacting_resistance takes it: blocks (N, 6, 6)
    each disk's table resistance, T (3N, 3N, zeros on entry) the capped couplings between the disks'
    translations. Scratch (the caller's): m33 (at least 3, 3, 3),
    flat (walls + 2N + SCRATCH numbers), local (N, walls, 3)."""
    n = radii.shape[0]
    nw = int(params[0])
    wframes = params[5 + 4 * nw : 5 + 13 * nw].reshape((nw, 3, 3))
    offsets = flat[:nw]
    for w in range(nw):
        offsets[w] = params[5 + 4 * w + 3]
    G, torque_free, scratch3 = m33[0], m33[1], m33[2]
    # each disk's smallest translational mobility (when torque free), soft, is needed only where the cap may
    # bite: below it is low = 1 / (q + 2 p of R_tt, sym3_spread: a bound of its largest eigenvalue, which
    # bounds the torque-free one's; exact for an axisymmetric R_tt); soft itself is computed where low does
    # not settle the cap (0 until then)
    soft = flat[nw : nw + n]
    soft[:] = 0.0
    low = flat[nw + n : nw + 2 * n]
    scratch = flat[nw + 2 * n : nw + 2 * n + SCRATCH]
    for i in range(n):
        disk_table(radii[i], mu, frames[i], centres[i], params, blocks[i], scratch)
        q, p, _ = sym3_spread(blocks[i, :3, :3])
        low[i] = 1.0 / (q + 2.0 * p * (1.0 + 1e-12))  # (its round-off on the safe side)
    cap = 0.5 / max(1, n - 1)
    # local: the centres in each wall's frame
    for i in range(n):
        wall_coordinates(centres[i], wframes, offsets, local[i])
    for i in range(n):
        for j in range(i + 1, n):  # the (j, i) block is the transpose (reciprocity)
            image_kernel_local(local[i], local[j], wframes, G)
            d0, d1, d2 = centres[i, 0] - centres[j, 0], centres[i, 1] - centres[j, 1], centres[i, 2] - centres[j, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            ir = 1.0 / math.sqrt(r2)
            d = (d0, d1, d2)
            norm = 0.0
            for a in range(3):
                for b in range(3):
                    G[a, b] = (G[a, b] + d[a] * d[b] * ir * ir * ir + (ir if a == b else 0.0)) / (8.0 * math.pi * mu)
                    norm += G[a, b] * G[a, b]
            # point forces are only a first reflection: where a coupling would rival the disks' own
            # mobilities (both in a wall's film) it is capped, which keeps the mobility positive
            norm = math.sqrt(norm)
            scale = 1.0
            if cap * math.sqrt(low[i] * low[j]) < norm:
                for k in (i, j):
                    if soft[k] == 0.0:
                        torque_free_resistance(blocks[k], scratch3, torque_free)
                        soft[k] = 1.0 / sym3_largest(torque_free)  # the torque-free mobility's smallest eigenvalue
                scale = min(1.0, cap * math.sqrt(soft[i] * soft[j]) / norm)
            for a in range(3):
                for b in range(3):
                    T[3 * i + a, 3 * j + b] = scale * G[a, b]
                    T[3 * j + b, 3 * i + a] = scale * G[a, b]


@jit.kernel(fastmath=jit.REASSOC)
def coupled_resistance(radii, mu, frames, centres, params, out):
    """out (6N, 6N): the grand resistance of N disks near the walls of params, world components: the
    grand mobility has each disk's near-wall mobility (the inverse of its table resistance) on its
    diagonal and, between the translations of two disks, the point-force Green's function of the walls
    (the Stokeslet and Blake's images: stokes_walls.image_kernel), each coupling capped at a fraction
    0.5 / (N - 1) of the geometric mean of the two disks' smallest translational mobilities, which keeps
    the mobility positive definite (point forces are too crude where a coupling would rival them: two disks
    in a wall's film, or near several walls whose superposed images overcount); out is its inverse. Should
    the mobility still fail to be positive, the disks are left uncoupled (out block diagonal) and it
    returns False; True otherwise."""
    n, nw = radii.shape[0], int(params[0])
    blocks = np.empty((n, 6, 6))
    T = np.zeros((3 * n, 3 * n))  # the couplings between the disks' translations
    m33, flat, local = np.empty((3, 3, 3)), np.empty(nw + 2 * n + SCRATCH), np.empty((n, nw, 3))
    _coupled_mobility(radii, mu, frames, centres, params, blocks, T, m33, flat, local)
    if interacting_resistance(blocks, T, out):
        return True
    out[:] = 0.0
    for i in range(n):
        for r in range(6):
            for c in range(6):
                out[6 * i + r, 6 * i + c] = blocks[i, r, c]
    return False


@jit.native_entry(jit.RESISTANCE_SIG)
def resistance_cfunc(a, mu, xmat, xpos, params, nparams, out):
    """out (36, row major) = disk_resistance_table for a disk at xpos with site matrix xmat (row major,
    columns the disk axes); params: `parameters` of the walls (nparams numbers), kept alive by the caller."""
    disk_resistance_table(
        a,
        mu,
        numba.carray(xmat, (3, 3)),
        numba.carray(xpos, (3,)),
        numba.carray(params, (nparams,)),
        numba.carray(out, (6, 6)),
    )


#: The native library's entry point for the model (mj/native/disk_walls.c), and the most walls it takes
#: (mj/native/qm.h's QM_MAX_WALLS: its buffers are fixed).
NATIVE_ENTRY = "qm_disk_walls_coupled"


NATIVE_MAX_WALLS = 64

#: R itself in C (qm_disk_walls_resistance: coupled_resistance's, the uncoupled fallback included), for
#: FluidModel.native_resistance_entry.
NATIVE_RESISTANCE = "qm_disk_walls_resistance"


class DiskWalls(WallModel):
    """Disks near plane walls, cheap and right for disks (wall_table.py, coupled_resistance above): each
    disk's resistance near each wall from a table of the Stokes model (its rim gap and tilt,
    translation-rotation coupling included; within 0.05 % of fluid.model stokes for one disk at every gap
    >= 0.06 a and tilt), and the disks interacting as point forces, directly and through the walls (the
    Stokeslet and Blake's images between their centres, as Oseen in free space; couplings capped where
    they would rival the disks' own mobilities). Coupled and pose dependent."""

    name = "disk_walls"
    warm_kernels = ("interacting_resistance",)  # compiled beside the table's kernels on a first run
    analytic_cost = (23.0, 23.0)
    coupled = True

    def __init__(self, mu: float, walls):
        super().__init__(mu, walls)
        self.params = parameters(self.walls)
        self.kernel = coupled_resistance
        self._native = None  # the C resistance once use_native hands it over

    def resistance(self, centres, frames, radii):
        n = len(radii)
        if self._native is None or not self._native.takes(n):
            return self.fill(centres, frames, radii, self.params, np.empty((6 * n, 6 * n)))
        return self._native(centres, frames, radii)[1]  # 0: coupled, or each disk's own block

    def native_resistance_entry(self):
        return None if int(self.params[0]) > NATIVE_MAX_WALLS else NATIVE_RESISTANCE

    def use_native(self, library) -> bool:
        if self.native_resistance_entry() is None:
            return False
        self._native = NativeResistance(library, NATIVE_RESISTANCE, self.mu, self.params)
        self.warm_kernels = ()  # nothing of its own to compile beside a first run
        return True

    @classmethod
    def runs_natively(cls, bounded: bool) -> bool:
        return True  # in C: mj/native/disk_walls.c

    def native_coupled_kernel(self):
        """The C entry point, by its name in the native library (mj/native/disk_walls.c: coupled_resistance's
        R times the twists and its diagonal blocks, line for line in IEEE arithmetic), so that a MuJoCo run
        near walls compiles no kernel for its steps; None past the walls it takes."""
        if int(self.params[0]) > NATIVE_MAX_WALLS:
            return None
        return NATIVE_ENTRY, self.params
