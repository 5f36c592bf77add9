"""own_table: a lone disk's reduced own block near one wall, looked up instead of computed.

The table is held to fresh solves of the same solver (on the table's finer rule, at random gaps, tilts,
azimuths, mirrors, radii and viscosities), to the stored nodes' own solves (a stale table fails), and on
the swimmer's path near a wall; the solver takes it only where it serves. The C path's agreement with
this one is in test_stokes_walls_native.py (both paths, every case).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadroar_mj import lie
from quadroar_mj.fluids.stokes import discretization, near_wall, own_table, wall_rules

FLOOR = [0.0, 0.0, 1.0, 0.0]
SIDE = [1.0, 0.0, 0.0, -3.0]

#: The table's interpolation error, of R over the geometric mean of its diagonal entries, measured against
#: fresh solves on the table's rule: 1.9e-7 at random points, 3.2e-6 at the worst edge of a patch (the
#: graded rule's tilt at the floor of the table, 0.1 a). The default rule's own error there is 1e-5 to
#: 3e-3.
INTERPOLATION = 1e-5


def _rel(X, Y) -> float:
    d = np.sqrt(np.outer(np.diag(Y), np.diag(Y)))
    return float(np.max(np.abs(X - Y) / d))


def _about_normal(psi: float) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _disk(gap, theta, psi, spin, radius, offset=(0.0, 0.0)):
    """A disk at rim gap `gap` (radii) and tilt theta above the floor, its axes turned by psi about its
    normal and the whole by spin about the floor's normal: (centres (1, 3), frames (1, 3, 3), radii (1,))."""
    E = _about_normal(spin) @ own_table.frame(theta) @ _about_normal(-psi)
    centre = np.array([offset[0], offset[1], radius * (gap + math.sin(theta))])
    return centre[None], E[None], np.array([radius])


def _random_disks(seed, count):
    rng = np.random.default_rng(seed)
    for (g_lo, g_hi), (t_lo, t_hi), _, _, _ in own_table.patches():
        for _ in range(count):
            gap = math.exp(rng.uniform(math.log(g_lo), math.log(g_hi)))
            theta = rng.uniform(t_lo, t_hi)
            theta = math.pi - theta if rng.random() < 0.5 else theta  # the mirror
            yield _disk(gap, theta, rng.uniform(0, 2 * math.pi), rng.uniform(0, 2 * math.pi), rng.uniform(0.5, 2.0))


@pytest.fixture(scope="module")
def solvers():
    mu = 1.3
    return {
        "table": near_wall.WallSolver(mu, [FLOOR]),
        "fine": near_wall.WallSolver(mu, [FLOOR], refine=own_table.REFINE, table=False),
        "direct": near_wall.WallSolver(mu, [FLOOR], table=False),
    }


def test_the_table_equals_fresh_solves_anywhere_in_it(solvers):
    """Random gaps, tilts (either side of the disk), azimuths, spins and radii in every patch: the looked-up
    block gives the fresh solve's R on the table's rule to the interpolation error; the solver's default
    rule is farther off (its quadrature error)."""
    assert solvers["table"].table and not solvers["fine"].table
    worst = worst_direct = 0.0
    for disk in _random_disks(20261223, 4):
        fine = solvers["fine"].resistance(*disk)
        worst = max(worst, _rel(solvers["table"].resistance(*disk), fine))
        worst_direct = max(worst_direct, _rel(solvers["direct"].resistance(*disk), fine))
    assert worst < 1e-6  # measured 1.9e-7 at most
    assert worst_direct > 10 * worst


@pytest.mark.parametrize("gap", [own_table.FLOOR, 0.149999, 0.15, 0.3, 0.4, 1.0, 1.999])
@pytest.mark.parametrize("theta", [0.0, wall_rules.GRADED_TILT, 0.5 * math.pi, math.pi])
def test_the_table_at_its_edges(solvers, gap, theta):
    """At the patches' edges and corners (flat, edge-on, the graded rule's tilt, the degree's gaps)."""
    disk = _disk(gap, theta, 0.3, 1.1, 1.0)
    assert _rel(solvers["table"].resistance(*disk), solvers["fine"].resistance(*disk)) < INTERPOLATION


def test_the_stored_nodes_are_the_solvers():
    """A few stored nodes solved again (own_table.solve, as the table was made): equal to round-off, so a
    change to the solver that leaves the table stale fails here (regenerate: scripts/make_own_table.py)."""
    with np.load(own_table.FILE) as z:
        rows, cols, values = z["rows"], z["cols"], z["values"]
    at = 0
    for p, (_, _, gaps, tilts, _) in enumerate(own_table.patches()):
        for i, j in [(0, 0), (gaps.size - 1, tilts.size // 2)] if p in (1, 6, 7) else []:
            A = own_table.solve(*own_table.node(own_table.patches()[p], i, j))
            stored = values[at + i * tilts.size + j]
            np.testing.assert_allclose(A[rows, cols], stored, rtol=0, atol=1e-11 * np.abs(stored).max())
        at += gaps.size * tilts.size
    assert at == values.shape[0]


def test_each_patch_is_one_degree_and_rule():
    """serves() picks the patch of the solver's own tests (the degree's gaps, the graded rule's tilt), each
    patch one degree throughout; beyond the table, none."""
    for index, ((g_lo, g_hi), (t_lo, _), _, _, degree) in enumerate(own_table.patches()):
        tilted = t_lo > 0
        for g in (g_lo, math.sqrt(g_lo * g_hi), g_hi * (1 - 1e-12)):
            assert own_table.serves(own_table.packed(), g, tilted) == index
            assert wall_rules.disk_degree(own_table.TOP, g, tilted) == degree
    for g in (0.0999, wall_rules.MIDDLE, 5.0):
        assert own_table.serves(own_table.packed(), g, False) == -1
    assert own_table.serves(np.empty(0), 0.5, False) == -1


def test_the_solver_takes_the_table_only_where_it_serves():
    """One wall and the default settings; not in a corner, at another resolution or refinement, on the
    uniform rule, or when asked not to."""
    assert near_wall.WallSolver(1.0, [FLOOR]).table
    res = discretization.Resolution(discretization.DEFAULT_WALL_DEGREE + 1)
    for solver in (
        near_wall.WallSolver(1.0, [FLOOR, SIDE]),
        near_wall.WallSolver(1.0, [FLOOR], res),
        near_wall.WallSolver(1.0, [FLOOR], refine=1.5),
        near_wall.WallSolver(1.0, [FLOOR], graded=False),
        near_wall.WallSolver(1.0, [FLOOR], table=False),
    ):
        assert not solver.table and solver.params[4] == 0.0


def _swimmer_near_wall(height, seed):
    """Four disks of a Quadroar-like frame (b = l = 5), one flange's disks `height` radii above the floor."""
    rng = np.random.default_rng(seed)
    centres = np.array([[5.0, 5.0, 0.0], [-5.0, 5.0, 0.0], [5.0, -5.0, 0.0], [-5.0, -5.0, 0.0]])
    frames = np.array([lie.quat_to_matrix(q / np.linalg.norm(q)) for q in rng.normal(size=(4, 4))])
    extent = np.sqrt(np.maximum(0.0, 1.0 - frames[:, 2, 2] ** 2))
    centres[:, 2] = extent + np.array([height, height, 6.0, 6.0])
    return centres, frames, np.ones(4)


@pytest.mark.parametrize("height", [0.12, 0.5, 1.5])
def test_the_swimmers_resistance_near_a_wall(solvers, height):
    """The whole swimmer's R (the lone disks' blocks looked up, their interactions solved): the fresh
    solve's on the table's rule to the interpolation error."""
    for seed in range(3):
        disks = _swimmer_near_wall(height, seed)
        assert _rel(solvers["table"].resistance(*disks), solvers["fine"].resistance(*disks)) < 1e-6


def test_a_wrong_table_fails():
    """Negative control: the patches' values shifted by one node (a stale or misread table) put R 1e-4 or
    more off, far above the interpolation error."""
    solver = near_wall.WallSolver(1.0, [FLOOR])
    disk = _disk(0.5, 0.4, 0.3, 0.0, 1.0)
    good = solver.resistance(*disk)
    params = solver.params.copy()
    start = int(params[4])
    table = params[start:]
    nnz = int(table[1])
    first = start + int(table[2 + 2 * nnz + 2 * 36 + 6])  # the first patch's values
    params[first : params.size - nnz] = params[first + nnz :]  # every node takes the next one's
    R = np.empty_like(good)
    assert near_wall.wall_resistance(disk[0], disk[1], disk[2], 1.0, params, R) == 0
    assert _rel(R, good) > 1e-4
