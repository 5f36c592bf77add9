"""One disk's resistance near a no-slip plane wall, tabulated from the Stokes model (fluids/stokes/near_wall.py), for
the cheap near-wall model fluid.model disk_walls (fluids.disk_walls): the grid, the canonical frame, the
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
table (g > 20 a) the correction is continued with its leading orders in the centre's height h (_far): the
translations by Blake's point-force reflection of the disk's own tensor, (K^-1 + W)^-1 - K, exact to
first order in a/h, plus the table's remainder at the top falling like (a/h)^2; the translation-rotation
coupling like (a/h)^2 and the rotations like (a/h)^3, from the table's top; continuous at 20 a and within
4e-4 of the correction of fresh Stokes solutions at 25-100 a (the a/g continuation first shipped was 1-4 %
off, growing with the distance). Below the table (g < 0.05 a) it is held at the floor: contact, not the
film, keeps the disks out of the walls. The disks interact as point
forces, directly and through the walls (disk_walls.coupled_resistance: the Stokeslet and Blake's images between their
centres, capped; mobility.interacting_resistance inverts the mobility); fluid.model stokes has every
interaction in full.

Regenerate with `python scripts/make_wall_table.py` (about a minute on two cores; at resolution DEGREE).
"""

from __future__ import annotations

import concurrent.futures
import functools
import math
from pathlib import Path

import numpy as np

from .. import jit
from ..resistance import disk_resistance
from ..walls import rim_gap
from .stokes.discretization import DEFAULT_WALL_DEGREE

#: Rim gaps (radii) of the table; below the first the hydrodynamics is floored (walls.GAP_FLOOR: contact
#: keeps the disks out), above the last the wall's correction is continued by its leading orders (_far).
GAPS = np.geomspace(0.05, 20.0, 33)


#: The tilt coordinate t of the table (see the module docstring).
T = np.linspace(0.0, 1.0, 33)


FILE = Path(__file__).resolve().parents[1] / "data" / "wall_table.npz"


#: The resolution of the table's Stokes solutions: one above the default, so that at every gap each disk's
#: degree is at least the default's; the cost is the table's, not the runs'.
DEGREE = DEFAULT_WALL_DEGREE + 1


def tilt(gap: float, t: float) -> float:
    """The tilt beta (radians) of the table's tilt coordinate t at rim gap `gap` (radii)."""
    return 0.5 * math.pi * min(1.0, gap * ((1.0 + 1.0 / gap) ** t - 1.0))


def _entry(job):
    from .. import resistance
    from .stokes import discretization, near_wall

    gap, t, degree, refine = job
    beta = tilt(gap, t)
    frame = np.empty((3, 3))
    resistance.disk_frame(beta, frame)
    centre = np.array([[0.0, 0.0, gap + math.sin(beta)]])
    # the orientation-blind solver (graded=False: the uniform rule and the gap's degree at every tilt), the
    # finest at every tilt
    solver = near_wall.WallSolver(
        1.0, [[0.0, 0.0, 1.0, 0.0]], discretization.Resolution(degree), refine=refine, graded=False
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


_LOG_TOP = math.log(1.0 + 1.0 / _GAP_TOP)  # the tilt coordinate's scale at the top


@jit.helper
def _lagrange4(x, w):
    """Cubic Lagrange weights w (4,) at x (in stencil units, nodes 0, 1, 2, 3)."""
    w[0] = -(x - 1.0) * (x - 2.0) * (x - 3.0) / 6.0
    w[1] = x * (x - 2.0) * (x - 3.0) / 2.0
    w[2] = -x * (x - 1.0) * (x - 3.0) / 2.0
    w[3] = x * (x - 1.0) * (x - 2.0) / 6.0


@jit.helper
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


@jit.helper
def table_entries(params, gap, beta, work):
    """A unit disk's resistance at rim gap `gap` (radii, within the table; from its top on, the top row) and
    tilt beta (radians, 0 to pi/2), in its canonical frame, interpolated from the table features in params
    (`parameters`: the twelve _KEEP of each node): its nonzero entries, the diagonal then the _PAIRS
    (R_ij = R_ji), in work[20:32]; work: scratch of at least 32 numbers (the caller's, so that a disk near
    several walls allocates once)."""
    nw, ng, nt = int(params[0]), int(params[1]), int(params[2])
    u0, du = params[3], params[4]
    base = 5 + 13 * nw
    wu, wt, f, e = work[:4], work[4:8], work[8 : 8 + _NF], work[8 + _NF : 8 + 2 * _NF]
    if gap >= _GAP_TOP:  # the top row alone: its cubic weights in u are (0, 0, 0, 1)
        iu, first = ng - 4, 3
        wu[3] = 1.0
        t = math.log(1.0 + beta / (0.5 * math.pi) / _GAP_TOP) / _LOG_TOP * (nt - 1)
    else:
        iu, xu = _stencil((math.log(gap) - u0) / du, ng)
        first = 0
        _lagrange4(xu, wu)
        t = math.log(1.0 + beta / (0.5 * math.pi) / gap) / math.log(1.0 + 1.0 / gap) * (nt - 1)
    it, xt = _stencil(t, nt)
    _lagrange4(xt, wt)
    # the twelve sums in locals (f and params may alias, as far as the compiler knows)
    f0 = f1 = f2 = f3 = f4 = f5 = f6 = f7 = f8 = f9 = f10 = f11 = 0.0
    for a in range(first, 4):
        for b in range(4):
            w = wu[a] * wt[b]
            node = params[base + ((iu + a) * nt + it + b) * _NF : base + ((iu + a) * nt + it + b + 1) * _NF]
            f0 += w * node[0]
            f1 += w * node[1]
            f2 += w * node[2]
            f3 += w * node[3]
            f4 += w * node[4]
            f5 += w * node[5]
            f6 += w * node[6]
            f7 += w * node[7]
            f8 += w * node[8]
            f9 += w * node[9]
            f10 += w * node[10]
            f11 += w * node[11]
    f[0], f[1], f[2], f[3], f[4], f[5] = f0, f1, f2, f3, f4, f5
    f[6], f[7], f[8], f[9], f[10], f[11] = f6, f7, f8, f9, f10, f11
    for i in range(6):
        e[i] = math.exp(0.5 * f[i])
    for k in range(len(_PAIRS)):
        i, j = _PAIRS[k]
        e[6 + k] = e[i] * e[j] * f[6 + k]
    for i in range(6):
        e[i] = e[i] * e[i]


#: Scratch numbers disk_table needs (`scratch`): table_entries' work.
SCRATCH = 8 + 2 * _NF


@jit.helper
def _reflection(h, sin_tilt, cos_tilt):
    """The translational correction (c0, c1, c2, c02: the canonical frame's (0, 0), (1, 1), (2, 2) and
    (0, 2) entries) of a unit disk in unit viscosity whose centre is h radii above a wall, to first order in
    1 / h: Blake's point-force reflection of its own tensor K = diag(32/3, 32/3, 16), (K^-1 + W)^-1 - K, W
    the image's mobility at the centre, -3 (I + n n^T) / (32 pi h), n = (-sin, 0, cos) the wall normal."""
    m = -3.0 / (32.0 * math.pi * h)
    a00 = 3.0 / 32.0 + m * (1.0 + sin_tilt * sin_tilt)
    a22 = 1.0 / 16.0 + m * (1.0 + cos_tilt * cos_tilt)
    a02 = -m * sin_tilt * cos_tilt
    det = a00 * a22 - a02 * a02
    return a22 / det - 32.0 / 3.0, 1.0 / (3.0 / 32.0 + m) - 32.0 / 3.0, a00 / det - 16.0, -a02 / det


@jit.helper
def _far(h, q, sin_tilt, cos_tilt, c0, c1, c2, c02):
    """The translational correction beyond the table, centre h radii above the wall, (c0, c1, c2, c02) the
    table's at its top and q = h_top / h: the reflection at h plus the table's remainder over the
    reflection at the top, falling like (a/h)^2 (equal to the table's at the top)."""
    d0, d1, d2, d02 = _reflection(h, sin_tilt, cos_tilt)
    t0, t1, t2, t02 = _reflection(h * q, sin_tilt, cos_tilt)
    q2 = q * q
    return d0 + q2 * (c0 - t0), d1 + q2 * (c1 - t1), d2 + q2 * (c2 - t2), d02 + q2 * (c02 - t02)


@jit.helper
def disk_resistance_table(a, mu, frame, centre, params, out):
    """Fill out (6, 6) with a disk's resistance near the plane walls of params (`parameters`), world
    components: free space plus, for each wall, the table's correction (the module docstring). frame:
    (3, 3), columns the disk axes (i1, i2, i3) in world components; centre: (3,)."""
    disk_table(a, mu, frame, centre, params, out, np.empty(SCRATCH))


@jit.helper
def _turned(c0, c1, c2, c02, x, y, sign):
    """A symmetric block of the canonical frame's sparsity (c0, c1, c2 on the diagonal, c02 off it), F C F^T
    in the disk's axes, F = (i1, i2, i3) with i1 = (x, y, 0), i3 = sign e3: its (0, 0), (1, 1), (0, 1),
    (2, 2), (0, 2) and (1, 2) entries."""
    xx, yy, xy = x * x, y * y, x * y
    return c0 * xx + c1 * yy, c0 * yy + c1 * xx, (c0 - c1) * xy, c2, sign * c02 * x, sign * c02 * y


@jit.kernel(fastmath=jit.REASSOC)
def disk_table(a, mu, frame, centre, params, out, scratch):
    """disk_resistance_table with the caller's scratch (SCRATCH numbers), for callers that fill many.

    Every wall's canonical frame shares the disk's normal (up to its sign) and differs from the disk's
    own axes by a turn about it, so each wall's correction is turned into the disk's axes in closed form
    (its in-plane direction (x, y) and the normal's sign) and summed there, and the sum is turned into
    world axes once."""
    i30, i31, i32 = frame[0, 2], frame[1, 2], frame[2, 2]
    disk_resistance(a, mu, i30, i31, i32, out)
    nw = int(params[0])
    work = scratch
    e = work[8 + _NF : 8 + 2 * _NF]
    # the corrections summed in the disk's axes: translation (t..) and rotation (w..) symmetric, their
    # coupling (x.., row translation, column rotation; its (2, 2) entry is zero)
    t00 = t01 = t11 = t02 = t12 = t22 = 0.0
    w00 = w01 = w11 = w02 = w12 = w22 = 0.0
    x00 = x01 = x02 = x10 = x11 = x12 = x20 = x21 = 0.0
    last_c, beta = -1.0, 0.0
    for w in range(nw):
        wall = params[5 + 4 * w : 9 + 4 * w]
        n0, n1, n2 = wall[0], wall[1], wall[2]
        gap = rim_gap(a, frame, centre, wall) / a
        v0 = n0 * frame[0, 0] + n1 * frame[1, 0] + n2 * frame[2, 0]  # the wall normal in the disk's axes
        v1 = n0 * frame[0, 1] + n1 * frame[1, 1] + n2 * frame[2, 1]
        c = n0 * i30 + n1 * i31 + n2 * i32
        sign = 1.0 if c >= 0.0 else -1.0
        c = abs(c)
        # the canonical frame in the disk's axes: i3 = sign e3, i1 = (x, y, 0) along -(the wall normal's
        # part in the disk plane), i2 = i3 x i1 = sign (-y, x, 0)
        rho = math.sqrt(v0 * v0 + v1 * v1)
        if rho > 1e-9:
            x, y = -v0 / rho, -v1 / rho
        else:  # a flat disk (to 1e-9): any direction in its plane, R is axisymmetric there
            x, y = 1.0, 0.0
        g = max(gap, GAP_FLOOR)
        if c != last_c:  # opposite walls share the tilt
            last_c, beta = c, math.acos(min(c, 1.0))
        table_entries(params, min(g, _GAP_TOP), beta, work)
        # C, the correction over free space in the canonical frame (the free disk there: diag(K, G)), is
        # sparse (mirror symmetry, _PAIRS): translation (c0, c1, c2; c02), coupling (t0-r1, t2-r1, t1-r0,
        # t1-r2), rotation (r0, r1, r2; r02)
        c0, c1, c2, c02 = e[0] - 32.0 / 3.0, e[1] - 32.0 / 3.0, e[2] - 16.0, e[6]
        r0, r1, r2, r02 = e[3] - 32.0 / 3.0, e[4] - 32.0 / 3.0, e[5] - 32.0 / 3.0, e[11]
        a01, a21, a10, a12 = e[7], e[8], e[9], e[10]
        if g > _GAP_TOP:  # beyond the table: its top continued by the leading orders
            sin_tilt = math.sqrt(max(0.0, 1.0 - c * c))
            q = (_GAP_TOP + sin_tilt) / (g + sin_tilt)  # the centres' heights, at the top over here
            c0, c1, c2, c02 = _far(g + sin_tilt, q, sin_tilt, c, c0, c1, c2, c02)
            q2 = q * q
            a01, a21, a10, a12 = q2 * a01, q2 * a21, q2 * a10, q2 * a12
            r0, r1, r2, r02 = q * q2 * r0, q * q2 * r1, q * q2 * r2, q * q2 * r02
        # F C F^T in the disk's axes, F = (i1, i2, i3) above
        d00, d11, d01, d22, d02, d12 = _turned(c0, c1, c2, c02, x, y, sign)
        t00, t11, t01, t22, t02, t12 = t00 + d00, t11 + d11, t01 + d01, t22 + d22, t02 + d02, t12 + d12
        d00, d11, d01, d22, d02, d12 = _turned(r0, r1, r2, r02, x, y, sign)
        w00, w11, w01, w22, w02, w12 = w00 + d00, w11 + d11, w01 + d01, w22 + d22, w02 + d02, w12 + d12
        xx, yy, xy = x * x, y * y, x * y
        s10, s01 = sign * a10, sign * a01  # a10 i2 i1^T + a01 i1 i2^T + a21 i3 i2^T + a12 i2 i3^T
        x00 -= (s10 + s01) * xy
        x11 += (s10 + s01) * xy
        x01 += s01 * xx - s10 * yy
        x10 += s10 * xx - s01 * yy
        x20 -= a21 * y
        x21 += a21 * x
        x02 -= a12 * y
        x12 += a12 * x
    # out += E S E^T block by block, S the sum (scaled to the disk's radius and the viscosity)
    st, sc, sr = mu * a, mu * a * a, mu * a * a * a
    for i in range(3):
        f0, f1, f2 = frame[i, 0], frame[i, 1], frame[i, 2]
        # row i of E S_tt, E S_tr, E S_rr
        u0 = st * (f0 * t00 + f1 * t01 + f2 * t02)
        u1 = st * (f0 * t01 + f1 * t11 + f2 * t12)
        u2 = st * (f0 * t02 + f1 * t12 + f2 * t22)
        p0 = sc * (f0 * x00 + f1 * x10 + f2 * x20)
        p1 = sc * (f0 * x01 + f1 * x11 + f2 * x21)
        p2 = sc * (f0 * x02 + f1 * x12)
        q0 = sr * (f0 * w00 + f1 * w01 + f2 * w02)
        q1 = sr * (f0 * w01 + f1 * w11 + f2 * w12)
        q2 = sr * (f0 * w02 + f1 * w12 + f2 * w22)
        for j in range(3):
            g0, g1, g2 = frame[j, 0], frame[j, 1], frame[j, 2]
            v = p0 * g0 + p1 * g1 + p2 * g2
            out[i, 3 + j] += v
            out[3 + j, i] += v
            if j >= i:  # the symmetric blocks from their upper triangles, mirrored
                v = u0 * g0 + u1 * g1 + u2 * g2
                out[i, j] += v
                if j > i:
                    out[j, i] += v
                v = q0 * g0 + q1 * g1 + q2 * g2
                out[3 + i, 3 + j] += v
                if j > i:
                    out[3 + j, 3 + i] += v


@jit.helper
def disk_resistance_table_many(radii, mu, frames, centres, params, out):
    scratch = np.empty(SCRATCH)
    for n in range(radii.shape[0]):
        disk_table(radii[n], mu, frames[n], centres[n], params, out[n], scratch)


def parameters(walls: np.ndarray) -> np.ndarray:
    """The flat float64 array the kernels read: (number of walls, table gaps, table tilts, log of the first
    gap, its step), the walls (n, offset) row by row, their frames (stokes.images.wall_frames, 9 numbers a
    wall), then the table's features."""
    from .stokes.images import wall_frames

    walls = np.ascontiguousarray(walls, dtype=float).reshape(-1, 4)
    table = load()
    ng, nt = table.shape[:2]
    odd = np.array([6 * i + j for i in range(6) for j in range(6) if (i + j) % 2])  # between the two sets
    if np.abs(table[..., odd]).max() > 1e-9:
        raise RuntimeError(f"{FILE}: entries that mirror symmetry makes zero are not (regenerate it)")
    u = np.log(GAPS)
    head = [len(walls), ng, nt, u[0], u[1] - u[0]]
    return np.concatenate([head, walls.ravel(), wall_frames(walls).ravel(), table[..., _KEEP].ravel()])
