"""fluid.model oseen: the disks feel each other's flow to leading order (the first reflection)."""

from __future__ import annotations

import math

import numba
import numpy as np

from .. import jit
from ..mobility import interacting_resistance, interacting_wrench
from ..resistance import disk_resistance
from .base import Bounds, FluidModel, NativeResistance
from .free_space import FreeSpace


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


@jit.native_entry(jit.COUPLED_SIG)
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


#: The model in C (mj/native/disk_walls.c, its last part), and the params it is handed (none read).
NATIVE_RESISTANCE = "qm_oseen_resistance"
NATIVE_PARAMS = np.zeros(1)

TOO_CLOSE = "disks too close for the Oseen interactions: their mobility is not positive"


class Oseen(FluidModel):
    """Disks in unbounded fluid that feel each other's flow: hydrodynamic interactions to leading order.

    Each disk is a point force for the others (the first reflection): the grand mobility M has the
    disks' own mobilities on its diagonal (the inverse of their free-space K and G) and, between the
    translations of disks m != n, the Oseen tensor (I + d d^T / |d|^2) / (8 pi mu |d|), d = X_m - X_n
    (Happel & Brenner 1965, sec. 2-10; Kim & Karrila 1991, ch. 2 and 8; the level at which Najafi &
    Golestanian 2004 treat the three-sphere swimmer). R = M^-1, symmetric positive definite.

    Range of validity: well separated disks, a << |d|; the error is second order in a/|d| (the
    rotlet and stresslet terms, translation-rotation and rotation-rotation coupling between disks,
    and the disks' finite size in the others' flow are left out). Far apart it tends to free space.
    The Quadroar's shape alone fixes R's body components, so the twist still depends on the shape only.
    """

    name = "oseen"
    analytic_cost = (11.0, 11.0)
    coupled = True
    applies = Bounds.FREE

    def __init__(self, mu: float = 1.0):
        self.free = FreeSpace(mu)
        self.mu = self.free.mu
        self._native = None  # the C resistance (NativeResistance) once use_native hands it over

    def resistance(self, centres, frames, radii):
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        R = np.empty((6 * radii.size, 6 * radii.size))
        centres = np.ascontiguousarray(centres, dtype=float).reshape(-1, 3)
        frames = np.ascontiguousarray(frames, dtype=float)
        if self._native is not None and self._native.takes(radii.size):
            status, R = self._native(centres, frames, radii)
            ok = status == 0
        else:
            ok = oseen_resistance(centres, frames, radii, self.mu, R)
        if not ok:
            raise ValueError(TOO_CLOSE)
        return R

    def native_resistance_entry(self):
        return NATIVE_RESISTANCE

    def use_native(self, library) -> bool:
        self._native = NativeResistance(library, NATIVE_RESISTANCE, self.mu, NATIVE_PARAMS)
        self.warm_kernels = ("coupled_twists",)  # the twists from its batches (analytic._ShapeTwist)
        return True

    def swimmer_resistances(self, swimmer, shapes):
        """With the native library (use_native): R (M, 24, 24) at the disks' body-frame poses for shape
        states (M, 5), in C (fluids.base.NativeResistance.shapes); None without it."""
        return None if self._native is None else self._native.shapes(swimmer, shapes, TOO_CLOSE)

    @classmethod
    def runs_natively(cls, bounded: bool) -> bool:
        return not bounded

    def native_coupled_kernel(self):
        return oseen_cfunc().address, NATIVE_PARAMS

    def __repr__(self):
        return f"Oseen(mu={self.mu!r})"
