"""One disk's resistance near a no-slip plane wall, tabulated from the Stokes model (stokes_walls.py), for
the cheap near-wall model fluid.model disk_walls (fluid.DiskWalls): the grid, the canonical frame, the
table's computation, and the compiled interpolation that the Python model and the native callback share.

A disk near one wall is fixed, up to rotations, by its rim gap g (radii) and the tilt beta of its normal
from the wall normal. Its 6x6 resistance about the centre is tabulated in the canonical frame: i3 the
normal on the wall's side (i3 . n >= 0), the wall normal in the (i1, i3) plane pointing towards -i1
(stokes' disk_frame(beta) above the plane z = 0), for a unit disk in unit viscosity, over
u = log g (GAPS) and t in [0, 1] (T) with 2 beta / pi = g ((1 + 1/g)^t - 1): the tilts crowd towards the
flat disk as the gap shrinks, where the film makes the resistance change fastest, and the resistance stays
smooth in t up to the edge-on disk. Stored as features smooth on
the grid: the logarithm of each diagonal entry and the correlation R_ij / sqrt(R_ii R_jj) of the others.

The model: for each wall the disk's rim gap g and tilt beta give, in the canonical frame, its resistance
R_w(g, beta) above that one wall (translation-rotation coupling included), by cubic Lagrange interpolation
in (u, t); the disk's resistance is R_free + sum over walls (R_w - R_free) (exact for one wall). Beyond the
table (g > 20 a) the correction is continued like a / g, its leading order; below it (g < 0.05 a) it is
held at the floor: contact, not the film, keeps the disks out of the walls. Interactions between disks,
directly and through the walls, are left out (fluid.model stokes has them).

Regenerate with `python scripts/make_wall_table.py` (about a minute on two cores; at resolution DEGREE).
"""

from __future__ import annotations

import concurrent.futures
import functools
import math
from pathlib import Path

import numba
import numpy as np

from .resistance import COUPLED_SIG, RESISTANCE_SIG, disk_resistance, native_entry
from .stokes import DEFAULT_WALL_DEGREE, _cholesky_solve_gram
from .stokes_walls import image_kernel
from .walls import rim_gap, sym3_extremes

_jit = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")

#: Rim gaps (radii) of the table; below the first the hydrodynamics is floored (walls.GAP_FLOOR: contact
#: keeps the disks out), above the last the wall's correction is continued like a / h.
GAPS = np.geomspace(0.05, 20.0, 33)
#: The tilt coordinate t of the table (see the module docstring).
T = np.linspace(0.0, 1.0, 33)
FILE = Path(__file__).resolve().parent / "data" / "wall_table.npz"
#: The resolution of the table's Stokes solutions: one above the default, so that at every gap each disk's
#: degree is at least the default's; the cost is the table's, not the runs'.
DEGREE = DEFAULT_WALL_DEGREE + 1


def tilt(gap: float, t: float) -> float:
    """The tilt beta (radians) of the table's tilt coordinate t at rim gap `gap` (radii)."""
    return 0.5 * math.pi * min(1.0, gap * ((1.0 + 1.0 / gap) ** t - 1.0))


def _entry(job):
    from . import resistance, stokes, stokes_walls

    gap, t, degree, refine = job
    beta = tilt(gap, t)
    frame = np.empty((3, 3))
    resistance.disk_frame(beta, frame)
    centre = np.array([[0.0, 0.0, gap + math.sin(beta)]])
    # the orientation-blind solver (graded=False: the uniform rule and the gap's degree at every tilt), the
    # finest at every tilt
    solver = stokes_walls.WallSolver(
        1.0, [[0.0, 0.0, 1.0, 0.0]], stokes.Resolution(degree), refine=refine, graded=False
    )
    world = solver.resistance(centre, frame[None], np.ones(1))
    T = np.kron(np.eye(2), frame)  # into the canonical frame, which is the disk's own here
    return T.T @ world @ T


def compute(degree: int = DEGREE, refine: float = 1.0, workers: int = 2, progress=None) -> np.ndarray:
    """The table's resistances (len(GAPS), len(T), 6, 6) from the Stokes model."""
    jobs = [(float(g), float(t), degree, refine) for g in GAPS for t in T]
    out = []
    with concurrent.futures.ThreadPoolExecutor(workers) as pool:
        for k, R in enumerate(pool.map(_entry, jobs)):
            out.append(R)
            if progress is not None:
                progress(k + 1, len(jobs))
    return np.array(out).reshape(len(GAPS), len(T), 6, 6)


def features(R: np.ndarray) -> np.ndarray:
    """(..., 36): log of the diagonal, correlations off it, of resistances (..., 6, 6)."""
    d = np.sqrt(np.einsum("...ii->...i", R))
    C = R / (d[..., :, None] * d[..., None, :])
    idx = np.arange(6)
    C[..., idx, idx] = 2.0 * np.log(d)
    return C.reshape(R.shape[:-2] + (36,))


@functools.cache
def load() -> np.ndarray:
    """The shipped table's features (len(GAPS), len(T), 36), read once."""
    with np.load(FILE) as z:
        same = z["gaps"].shape == GAPS.shape and z["t"].shape == T.shape
        if not (same and np.allclose(z["gaps"], GAPS) and np.allclose(z["t"], T)):
            raise RuntimeError(f"{FILE} was made on another grid: regenerate it (scripts/make_wall_table.py)")
        return features(z["resistance"])


#: The table's floor and top (radii).
GAP_FLOOR = float(GAPS[0])
_GAP_TOP = float(GAPS[-1])


@_jit
def _lagrange4(x, w):
    """Cubic Lagrange weights w (4,) at x (in stencil units, nodes 0, 1, 2, 3)."""
    w[0] = -(x - 1.0) * (x - 2.0) * (x - 3.0) / 6.0
    w[1] = x * (x - 2.0) * (x - 3.0) / 2.0
    w[2] = -x * (x - 1.0) * (x - 3.0) / 2.0
    w[3] = x * (x - 1.0) * (x - 2.0) / 6.0


@_jit
def _stencil(x, n):
    """First node of the 4-point stencil around grid coordinate x on nodes 0..n-1, and x relative to it."""
    i = min(max(int(math.floor(x)) - 1, 0), n - 4)
    return i, x - i


#: The features mirror symmetry leaves (through the plane of the wall's normal and the disk's axis, i1 and
#: i3 in the canonical frame): the log diagonal, and the correlations within (v1, v3, w2) and within
#: (v2, w1, w3); the others are zero (below 1e-12 in the table; `parameters` checks).
_PAIRS = ((0, 2), (0, 4), (2, 4), (1, 3), (1, 5), (3, 5))
_KEEP = np.array([7 * i for i in range(6)] + [6 * i + j for i, j in _PAIRS])
_NF = len(_KEEP)


@_jit
def table_resistance(params, gap, beta, out, work):
    """out (6, 6) = a unit disk's resistance at rim gap `gap` (radii, within the table) and tilt beta
    (radians, 0 to pi/2), in its canonical frame, interpolated from the table features in params
    (`parameters`: the twelve _KEEP of each node); work: scratch, at least 26 numbers (the caller's, so
    that a disk near several walls allocates once)."""
    nw, ng, nt = int(params[0]), int(params[1]), int(params[2])
    u0, du = params[3], params[4]
    base = 5 + 13 * nw
    u = (math.log(gap) - u0) / du
    t = math.log(1.0 + beta / (0.5 * math.pi) / gap) / math.log(1.0 + 1.0 / gap) * (nt - 1)
    iu, xu = _stencil(u, ng)
    it, xt = _stencil(t, nt)
    wu, wt, f, d = work[:4], work[4:8], work[8 : 8 + _NF], work[8 + _NF : 14 + _NF]
    _lagrange4(xu, wu)
    _lagrange4(xt, wt)
    f[:] = 0.0
    for a in range(4):
        for b in range(4):
            w = wu[a] * wt[b]
            row = base + ((iu + a) * nt + it + b) * _NF
            for e in range(_NF):
                f[e] += w * params[row + e]
    for i in range(6):
        d[i] = math.exp(0.5 * f[i])
    out[:] = 0.0
    for i in range(6):
        out[i, i] = d[i] * d[i]
    for k in range(len(_PAIRS)):
        i, j = _PAIRS[k]
        out[i, j] = out[j, i] = d[i] * d[j] * f[6 + k]


@_jit
def disk_resistance_table(a, mu, frame, centre, params, out):
    """Fill out (6, 6) with a disk's resistance near the plane walls of params (`parameters`), world
    components: free space plus, for each wall, the table's correction (the module docstring). frame:
    (3, 3), columns the disk axes (i1, i2, i3) in world components; centre: (3,)."""
    i30, i31, i32 = frame[0, 2], frame[1, 2], frame[2, 2]
    disk_resistance(a, mu, i30, i31, i32, out)
    nw = int(params[0])
    Rc = np.empty((6, 6))
    F = np.empty((3, 3))
    H = np.empty((3, 3))
    work = np.empty(14 + _NF)
    scale = (mu * a, mu * a * a, mu * a * a * a)  # translation, coupling, rotation blocks
    for w in range(nw):
        wall = params[5 + 4 * w : 9 + 4 * w]
        n0, n1, n2 = wall[0], wall[1], wall[2]
        gap = rim_gap(a, frame, centre, wall) / a
        c = n0 * i30 + n1 * i31 + n2 * i32
        sign = 1.0 if c >= 0.0 else -1.0
        c = abs(c)
        # the canonical frame: i3 the normal on the wall's side, the wall normal towards -i1
        F[0, 2], F[1, 2], F[2, 2] = sign * i30, sign * i31, sign * i32
        # i1 along -(the wall normal's part in the disk plane), orthogonalised again against round-off
        p0, p1, p2 = n0 - c * F[0, 2], n1 - c * F[1, 2], n2 - c * F[2, 2]
        d = p0 * F[0, 2] + p1 * F[1, 2] + p2 * F[2, 2]
        p0, p1, p2 = p0 - d * F[0, 2], p1 - d * F[1, 2], p2 - d * F[2, 2]
        norm = math.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
        if norm > 1e-9:
            F[0, 0], F[1, 0], F[2, 0] = -p0 / norm, -p1 / norm, -p2 / norm
        else:  # a flat disk (to 1e-9): any direction in its plane, R is axisymmetric there
            F[0, 0], F[1, 0], F[2, 0] = frame[0, 0], frame[1, 0], frame[2, 0]
        F[0, 1] = F[1, 2] * F[2, 0] - F[2, 2] * F[1, 0]
        F[1, 1] = F[2, 2] * F[0, 0] - F[0, 2] * F[2, 0]
        F[2, 1] = F[0, 2] * F[1, 0] - F[1, 2] * F[0, 0]
        g = max(gap, GAP_FLOOR)
        far = 1.0
        if g > _GAP_TOP:
            far = _GAP_TOP / g  # the correction's leading order, a / h
            g = _GAP_TOP
        table_resistance(params, g, math.acos(min(c, 1.0)), Rc, work)
        # the correction over free space, in the canonical frame (the free disk there: diag(K, G))
        for i in range(3):
            Rc[i, i] -= 32.0 / 3.0 if i < 2 else 16.0
            Rc[3 + i, 3 + i] -= 32.0 / 3.0
        for bi in range(2):
            for bj in range(2):
                s = scale[bi + bj] * far
                # out block += s F Rc_block F^T, as two 3x3 products (H = Rc_block F^T first)
                for k in range(3):
                    for j in range(3):
                        H[k, j] = (
                            Rc[3 * bi + k, 3 * bj] * F[j, 0]
                            + Rc[3 * bi + k, 3 * bj + 1] * F[j, 1]
                            + Rc[3 * bi + k, 3 * bj + 2] * F[j, 2]
                        )
                for i in range(3):
                    for j in range(3):
                        out[3 * bi + i, 3 * bj + j] += s * (F[i, 0] * H[0, j] + F[i, 1] * H[1, j] + F[i, 2] * H[2, j])


@_jit
def disk_resistance_table_many(radii, mu, frames, centres, params, out):
    for n in range(radii.shape[0]):
        disk_resistance_table(radii[n], mu, frames[n], centres[n], params, out[n])


def parameters(walls: np.ndarray) -> np.ndarray:
    """The flat float64 array the kernels read: (number of walls, table gaps, table tilts, log of the first
    gap, its step), the walls (n, offset) row by row, their frames (stokes_walls.wall_frames, 9 numbers a
    wall), then the table's features."""
    from .stokes_walls import wall_frames

    walls = np.ascontiguousarray(walls, dtype=float).reshape(-1, 4)
    table = load()
    ng, nt = table.shape[:2]
    odd = np.array([6 * i + j for i in range(6) for j in range(6) if (i + j) % 2])  # between the two sets
    if np.abs(table[..., odd]).max() > 1e-9:
        raise RuntimeError(f"{FILE}: entries that mirror symmetry makes zero are not (regenerate it)")
    u = np.log(GAPS)
    head = [len(walls), ng, nt, u[0], u[1] - u[0]]
    return np.concatenate([head, walls.ravel(), wall_frames(walls).ravel(), table[..., _KEEP].ravel()])


@numba.njit(cache=True, nogil=True, error_model="numpy")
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
    n = radii.shape[0]
    nw = int(params[0])
    wframes = params[5 + 4 * nw : 5 + 13 * nw].reshape((nw, 3, 3))
    offsets = np.empty(nw)
    for w in range(nw):
        offsets[w] = params[5 + 4 * w + 3]
    M = np.zeros((6 * n, 6 * n))
    block = np.empty((6, 6))
    inv = np.empty((6, 6))
    eye = np.eye(6)
    G = np.empty((3, 3))
    blocks = np.empty((n, 6, 6))
    soft = np.empty(n)  # each disk's smallest translational mobility
    for i in range(n):
        disk_resistance_table(radii[i], mu, frames[i], centres[i], params, blocks[i])
        block[:] = blocks[i]
        _cholesky_solve_gram(block, eye.copy(), inv)  # the table's blocks are positive definite
        M[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = inv
        soft[i] = sym3_extremes(inv[:3, :3])[0]
    cap = 0.5 / max(1, n - 1)
    for i in range(n):
        for j in range(i + 1, n):  # the (j, i) block is the transpose (reciprocity)
            image_kernel(centres[i], centres[j], wframes, offsets, G)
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
            scale = min(1.0, cap * math.sqrt(soft[i] * soft[j]) / math.sqrt(norm))
            for a in range(3):
                for b in range(3):
                    M[6 * i + a, 6 * j + b] = scale * G[a, b]
                    M[6 * j + b, 6 * i + a] = scale * G[a, b]
    for i in range(n):  # a disk's own block: symmetrise the round-off of its inverse
        for a in range(6):
            for b in range(a + 1, 6):
                v = 0.5 * (M[6 * i + a, 6 * i + b] + M[6 * i + b, 6 * i + a])
                M[6 * i + a, 6 * i + b] = v
                M[6 * i + b, 6 * i + a] = v
    if _cholesky_solve_gram(M, np.eye(6 * n), out):
        return True
    out[:] = 0.0
    for i in range(n):
        out[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = blocks[i]
    return False


@native_entry(COUPLED_SIG)
def coupled_cfunc(n, radii, mu, xmat, xpos, params, nparams, out):
    """The native callback's coupled entry point (mj/native/drag.c): out (6n x 6n, row major) =
    coupled_resistance of n disks at xpos with site matrices xmat (row major, columns the disk axes);
    params: `parameters` of the walls."""
    coupled_resistance(
        numba.carray(radii, (n,)),
        mu,
        numba.carray(xmat, (n, 3, 3)),
        numba.carray(xpos, (n, 3)),
        numba.carray(params, (nparams,)),
        numba.carray(out, (6 * n, 6 * n)),
    )


@native_entry(RESISTANCE_SIG)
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
