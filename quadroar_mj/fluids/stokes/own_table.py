"""A lone disk's own block near one wall, tabulated: the near-wall Stokes solver's costliest part made a lookup.

A disk with no close neighbour (near_wall.CLOSE) enters the near-wall system through its own block reduced
to its far-degree densities (near_wall._eliminate: the Schur complement of its higher ones, exact). Near one
plane wall that block, in the disk's axes, is fixed by the rim gap g, the tilt theta of the disk's normal
from the wall's and the azimuth psi of the wall's normal in the disk's plane, and it scales as a^3 / mu:
- psi: rotating the disk's axes about its normal by psi turns the block by P = Rz(psi) (x) T(psi), T the
  far-degree basis's own rotation (the polynomials of degree 2 or less map to themselves), exactly;
- theta beyond pi / 2: mirroring the disk's axes in its plane flips the sign of the normal density
  component, D = diag(1, 1, -1) (x) I, exactly.
So the block of any disk is P D S(g, theta) D P^T a^3 / mu with S tabulated over (g, theta in [0, pi / 2])
in the canonical frame (frame), and the direct computation (a refined image quadrature on up to a few
hundred points, the elimination of up to 84 densities) becomes a lookup of a few microseconds.

The table is the solver's own at each node, on a rule twice as fine (REFINE: the reduced block converged
to about 1e-6 of R where the default rule is 3e-3 off for a flat disk at 0.1 a, docs/stokes.md), at the
degree the solver gives that gap and tilt (wall_rules.disk_degree at the default resolution, 6): one patch
per degree's band of gaps (FILM, TILTED_FROM, NEAR, MIDDLE) and tilts (GRADED_TILT), each a tensor grid of
Chebyshev-Lobatto points in log g and theta (NODES), read by barycentric interpolation (smooth within a
patch, where the degree is fixed). It serves gaps from FLOOR to MIDDLE a, one wall and the default settings
(near_wall.WallSolver packs it then); elsewhere (a corner, the film below FLOOR, a disk with a close
neighbour, other resolutions) the solver computes the block directly. scripts/make_own_table.py makes
quadroar_mj/data/own_table.npz; tests/test_own_table.py holds it to fresh solves and to the solver as it is.
"""

from __future__ import annotations

import concurrent.futures
import functools
import math
from pathlib import Path

import numpy as np

from ... import jit
from . import discretization, wall_rules

FILE = Path(__file__).resolve().parents[2] / "data" / "own_table.npz"

#: The resolution the table is made for (the near-wall default) and the far degree its blocks are reduced to.
TOP = discretization.DEFAULT_WALL_DEGREE
FAR = wall_rules.disk_degree(TOP, math.inf)
if FAR != 2:
    raise ImportError("own_table._rotation substitutes the monomials of degree 2: the far degree changed")

#: The rule's refinement of the table's solves (WallSolver's refine).
REFINE = 2.0

#: The smallest rim gap (radii) the table serves; nearer, the solver's own quadrature.
FLOOR = 0.1

#: The patches' edges: rim gaps (radii) where the degree changes, and tilts (rad) where the rule does.
GAP_EDGES = (FLOOR, wall_rules.FILM, wall_rules.TILTED_FROM, wall_rules.NEAR, wall_rules.MIDDLE)
TILT_EDGES = (0.0, wall_rules.GRADED_TILT, 0.5 * math.pi)

#: Chebyshev-Lobatto points of each patch (patches()' order: the bands of gaps, each flat then tilted), in log g
#: and in theta: the fewest that keep R within 1e-7 of fresh solves at random points in the patch (6 x 20
#: at the flat disk's film edge: 6e-7 there, 3e-6 with 16 tilts).
NODES = ((6, 20), (6, 8), (8, 20), (8, 8), (6, 16), (6, 8), (12, 14), (10, 8))

#: The patches' record in the packed table: g_lo, g_hi, theta_lo, theta_hi, gap nodes, tilt nodes, data offset.
_PATCH = 7


def chebyshev(n: int, lo: float, hi: float) -> np.ndarray:
    """n Chebyshev-Lobatto points on [lo, hi], from hi down to lo (the barycentric weights' order)."""
    x = np.cos(np.pi * np.arange(n) / (n - 1))
    return lo + (hi - lo) * 0.5 * (x + 1.0)


#: The solves at a patch's edges are made this fraction of its width inside it: a gap or tilt exactly on an
#: edge could take the other side's degree or rule on round-off.
_INSIDE = 1e-9


def patches():
    """[(gap band, tilt band, gap nodes (radii), tilt nodes (rad), degree)] in the table's order."""
    out = []
    for i in range(len(GAP_EDGES) - 1):
        g_lo, g_hi = GAP_EDGES[i], GAP_EDGES[i + 1]
        for j in range(len(TILT_EDGES) - 1):
            t_lo, t_hi = TILT_EDGES[j], TILT_EDGES[j + 1]
            ng, nt = NODES[2 * i + j]
            gaps = np.exp(chebyshev(ng, math.log(g_lo), math.log(g_hi)))
            degree = wall_rules.disk_degree(TOP, math.sqrt(g_lo * g_hi), j == 1)
            out.append(((g_lo, g_hi), (t_lo, t_hi), gaps, chebyshev(nt, t_lo, t_hi), degree))
    return out


def frame(theta: float) -> np.ndarray:
    """The canonical disk axes (as columns) above the wall z = 0: the wall's normal is (sin theta, 0,
    cos theta) in them."""
    e1 = np.array([math.cos(theta), 0.0, math.sin(theta)])
    e2 = np.array([0.0, 1.0, 0.0])
    return np.stack([e1, e2, np.cross(e1, e2)], axis=1)


def solve(gap: float, theta: float, refine: float = REFINE) -> np.ndarray:
    """The reduced own block (3 K, 3 K) at the far degree of a unit disk, mu = 1, in the canonical frame at
    rim gap `gap` and tilt `theta`, computed directly (table=False) on a rule `refine` times the default."""
    from .near_wall import WallSolver

    solver = WallSolver(1.0, [[0.0, 0.0, 1.0, 0.0]], refine=refine, table=False)
    E = frame(theta)
    # the centre's height as walls.rim_gap takes the disk's extent, so that the rim gap is `gap` to round-off
    centre = np.array([[0.0, 0.0, gap + math.sqrt(max(0.0, 1.0 - E[2, 2] * E[2, 2]))]])
    A, _ = solver.galerkin(centre, E[None], np.ones(1))
    return A


def node(patch, i: int, j: int) -> tuple[float, float]:
    """(gap, tilt) where node (i, j) of a patch (one of patches()) is solved: the node, or just inside the
    patch on an edge where the degree or the rule changes (_INSIDE; not at the flat or the edge-on disk)."""
    (g_lo, g_hi), (t_lo, t_hi), gaps, tilts, _ = patch
    lg, hg = math.log(g_lo), math.log(g_hi)
    u = min(max(math.log(gaps[i]), lg + _INSIDE * (hg - lg)), hg - _INSIDE * (hg - lg))
    inside = _INSIDE * (t_hi - t_lo)
    t = min(max(tilts[j], t_lo + (inside if t_lo > 0 else 0.0)), t_hi - (inside if t_hi < TILT_EDGES[-1] else 0.0))
    return math.exp(u), t


def compute(workers: int = 2, progress=None) -> dict:
    """The table's arrays (scripts/make_own_table.py), from the solver at REFINE."""
    jobs = [node(p, i, j) for p in patches() for i in range(p[2].size) for j in range(p[3].size)]
    blocks = []
    with concurrent.futures.ThreadPoolExecutor(workers) as pool:
        for k, A in enumerate(pool.map(lambda job: solve(*job), jobs)):
            blocks.append(A)
            if progress is not None:
                progress(k + 1, len(jobs))
    blocks = np.array(blocks)
    rows, cols = np.triu_indices(blocks.shape[1])
    values = blocks[:, rows, cols]
    scale = np.abs(values).max()
    # the canonical frame's symmetry (eta -> -eta) zeroes about half the entries: those are not stored
    keep = np.flatnonzero(np.abs(values).max(axis=0) > 1e-13 * scale)
    return {"rows": rows[keep], "cols": cols[keep], "values": values[:, keep], "refine": REFINE}


@functools.cache
def packed() -> np.ndarray:
    """The table as near_wall's params carry it (read once): the patch count, the stored entries' count,
    their rows and columns, the far degree's basis C and its inverse (K x K each), each patch's record
    (_PATCH numbers) and the patches' values (gap node, tilt node, entry); offsets relative to the section's
    start."""
    with np.load(FILE) as z:
        rows, cols, values = z["rows"], z["cols"], z["values"]
    parts = patches()
    if values.shape[0] != sum(p[2].size * p[3].size for p in parts):
        raise RuntimeError(f"{FILE} was made on another grid: regenerate it (scripts/make_own_table.py)")
    C = discretization.basis(FAR)
    head = [float(len(parts)), float(rows.size), *rows.astype(float), *cols.astype(float), *C.ravel()]
    head += [*np.linalg.inv(C).ravel()]
    start = len(head) + _PATCH * len(parts)
    records, at = [], 0
    for (g_lo, g_hi), (t_lo, t_hi), gaps, tilts, _ in parts:
        records += [g_lo, g_hi, t_lo, t_hi, gaps.size, tilts.size, start + at * rows.size]
        at += gaps.size * tilts.size
    return np.ascontiguousarray(np.concatenate([head, records, values.ravel()]), dtype=float)


@jit.kernel
def _weights(n, lo, hi, x, out):
    """The barycentric weights (out[:n]) of the n Chebyshev-Lobatto points on [lo, hi] (chebyshev) at x."""
    t = 2.0 * (x - lo) / (hi - lo) - 1.0
    total = 0.0
    for k in range(n):
        node = math.cos(math.pi * k / (n - 1))
        if t == node:
            for j in range(n):
                out[j] = 0.0
            out[k] = 1.0
            return
        w = (1.0 if k % 2 == 0 else -1.0) * (0.5 if k == 0 or k == n - 1 else 1.0) / (t - node)
        out[k] = w
        total += w
    for k in range(n):
        out[k] /= total


@jit.kernel
def serves(table, gap, tilted):
    """The patch (its index) that serves a disk at rim gap `gap` (radii), tilted as wall_rules.nearest_wall
    says (the degree's own test), or -1."""
    if table.shape[0] == 0 or not (gap >= FLOOR and gap < wall_rules.MIDDLE):
        return -1
    band = 0
    if gap >= wall_rules.FILM:
        band = 1 if gap < wall_rules.TILTED_FROM else (2 if gap < wall_rules.NEAR else 3)
    return 2 * band + (1 if tilted else 0)


@jit.kernel
def block(table, patch, gap, nu, out):
    """out (3 K, 3 K) = the reduced own block of a unit disk (mu = 1) at rim gap `gap` (radii) whose axes
    see the wall's normal as nu (3,), from patch `patch` (serves) of the packed table."""
    nnz = int(table[1])
    K = (FAR + 1) * (FAR + 2) // 2
    n = 3 * K
    rec = 2 + 2 * nnz + 2 * K * K + _PATCH * patch
    g_lo, g_hi, t_lo, t_hi = table[rec], table[rec + 1], table[rec + 2], table[rec + 3]
    ng, nt, at = int(table[rec + 4]), int(table[rec + 5]), int(table[rec + 6])
    sin_tilt = math.sqrt(max(0.0, 1.0 - nu[2] * nu[2]))  # wall_rules.nearest_wall's
    theta = math.atan2(sin_tilt, abs(nu[2]))
    wg = np.empty(ng)
    wt = np.empty(nt)
    _weights(ng, math.log(g_lo), math.log(g_hi), math.log(gap), wg)
    _weights(nt, t_lo, t_hi, theta, wt)
    S = np.zeros((n, n))
    vals = np.zeros(nnz)
    for i in range(ng):
        for j in range(nt):
            w = wg[i] * wt[j]
            base = at + (i * nt + j) * nnz
            for e in range(nnz):
                vals[e] += w * table[base + e]
    mirror = nu[2] < 0.0
    for e in range(nnz):
        r, c = int(table[2 + e]), int(table[2 + nnz + e])
        v = vals[e]
        if mirror and ((r // K == 2) != (c // K == 2)):
            v = -v
        S[r, c] = v
        S[c, r] = v
    # the rotation about the normal from the canonical frame, psi = atan2(nu_1, nu_0): P S P^T with
    # P = Rz (x) T, as T S_cd T^T for each 3 x 3 block (c, d), then mixed by Rz (its five entries)
    rho = math.sqrt(nu[0] * nu[0] + nu[1] * nu[1])
    co, si = (nu[0] / rho, nu[1] / rho) if rho > 0.0 else (1.0, 0.0)
    T = _rotation(table, nnz, K, co, si)
    Y = np.empty((3, 3, K, K))
    tmp = np.empty((K, K))
    for c in range(3):
        for d in range(3):
            for i in range(K):
                for j in range(K):
                    acc = 0.0
                    for k in range(K):
                        acc += T[i, k] * S[c * K + k, d * K + j]
                    tmp[i, j] = acc
            for i in range(K):
                for j in range(K):
                    acc = 0.0
                    for k in range(K):
                        acc += tmp[i, k] * T[j, k]
                    Y[c, d, i, j] = acc
    Rz = np.zeros((3, 3))
    Rz[0, 0], Rz[0, 1], Rz[1, 0], Rz[1, 1], Rz[2, 2] = co, -si, si, co, 1.0
    for a in range(3):
        for b in range(3):
            for i in range(K):
                for j in range(K):
                    acc = 0.0
                    for c in range(3):
                        for d in range(3):
                            acc += Rz[a, c] * Rz[b, d] * Y[c, d, i, j]
                    out[a * K + i, b * K + j] = acc


@jit.kernel
def _rotation(table, nnz, K, co, si):
    """T (K, K) = C^-1 Pm(psi) C: the far-degree basis functions' coefficients of axes turned by psi about
    the normal (cos psi, sin psi = co, si), Pm the monomials' substitution (xi' = Rz(-psi) xi) and C the
    basis (monomials to the orthonormal functions); the densities' P is Rz(psi) (x) T."""
    Pm = np.zeros((K, K))  # monomials 1, x, y, x^2, xy, y^2 (the far degree, 2)
    Pm[0, 0] = 1.0
    Pm[1, 1], Pm[2, 1], Pm[1, 2], Pm[2, 2] = co, si, -si, co
    Pm[3, 3], Pm[4, 3], Pm[5, 3] = co * co, 2.0 * co * si, si * si
    Pm[3, 4], Pm[4, 4], Pm[5, 4] = -co * si, co * co - si * si, co * si
    Pm[3, 5], Pm[4, 5], Pm[5, 5] = si * si, -2.0 * co * si, co * co
    at = 2 + 2 * nnz
    C = table[at : at + K * K].reshape((K, K))
    Ci = table[at + K * K : at + 2 * K * K].reshape((K, K))
    T = np.zeros((K, K))
    for i in range(K):
        for j in range(K):
            acc = 0.0
            for k in range(K):
                for m in range(K):
                    acc += Ci[i, k] * Pm[k, m] * C[m, j]
            T[i, j] = acc
    return T
