"""The near-wall Stokes model's compiled entry points with the frame's rods coupled in (rods.py,
rod_images.py), which the near-wall C (mj/native/stokes_walls.c) does not have: the coupled one that
MuJoCo's plugin and native callback step (wall_rods_cfunc) and R itself (wall_rods_resistance_cfunc, the
analytic backend's and MuJoCo's own evaluations), both near_wall.wall_resistance from
WallSolver.native_params(rods=True)."""

from __future__ import annotations

import ctypes
import functools

import numba
import numpy as np

from ... import jit
from .near_wall import wall_resistance


@jit.native_entry(jit.FULL_RESISTANCE_SIG)
def wall_rods_resistance_cfunc(n, radii, mu, xmat, xpos, params, nparams, R):
    """wall_rods_cfunc's R itself (FluidModel.native_resistance_entry): wall_resistance's status."""
    return _with_rods(n, radii, mu, xmat, xpos, params, nparams, numba.carray(R, (6 * n, 6 * n)))


@jit.kernel
def _with_rods(n, radii, mu, xmat, xpos, params, nparams, R):
    """wall_resistance into R from the entry points' pointers (params: WallSolver.native_params(rods=True))."""
    flat = numba.carray(params, (nparams,))
    size = int(flat[0])
    centres, frames = numba.carray(xpos, (n, 3)), numba.carray(xmat, (n, 3, 3))
    return wall_resistance(centres, frames, numba.carray(radii, (n,)), mu, flat[1 : 1 + size], R, flat[1 + size :])


@functools.cache
def rods_resistance_entry():
    """wall_rods_resistance_cfunc as a ctypes function (NativeResistance calls it as the library's own)."""
    proto = ctypes.CFUNCTYPE(
        ctypes.c_int, ctypes.c_int, ctypes.c_void_p, ctypes.c_double, *[ctypes.c_void_p] * 3, ctypes.c_int,
        ctypes.c_void_p,
    )  # fmt: skip
    return proto(wall_rods_resistance_cfunc().address)


@jit.native_entry(jit.COUPLED_SIG)
def wall_rods_cfunc(n, radii, mu, xmat, xpos, twist, params, nparams, wrench, diag):
    """The entry point for the native callback and the plugin (mj/native/drag.c, jit.COUPLED_SIG): R twist
    and R's diagonal 6x6 blocks; NaN where the resistance fails."""
    m = 6 * n
    R = np.empty((m, m))
    out, dg = numba.carray(wrench, (m,)), numba.carray(diag, (36 * n,))
    if _with_rods(n, radii, mu, xmat, xpos, params, nparams, R) != 0:  # wall_resistance failed
        out[:] = np.nan
        dg[:] = np.nan
        return
    xi = numba.carray(twist, (m,))
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += R[i, j] * xi[j]
        out[i] = acc
    for k in range(n):
        for i in range(6):
            for j in range(6):
                dg[36 * k + 6 * i + j] = R[6 * k + i, 6 * k + j]
