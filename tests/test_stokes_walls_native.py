"""The Stokes model near walls in C (quadroar_mj/mj/native/stokes_walls.c), the entry point MuJoCo's runs
near walls step with, against the compiled Python solver the analytic backend uses
(fluids.stokes.near_wall.WallSolver.resistance): the same grand resistance to round-off at seeded random
geometries that take every branch of the assembly (each disk's degree from its gap, the refined and the
graded own rules, the densities eliminated on a lone disk, close pairs at their full degrees, one to three
walls), the same failures, and the constants the C repeats."""

from __future__ import annotations

import ctypes
import re
from pathlib import Path

import numpy as np
import pytest

from quadroar_mj import lie
from quadroar_mj.fluids import stokes
from quadroar_mj.fluids.base import NATIVE_MAX_DISKS
from quadroar_mj.fluids.stokes import discretization, near_wall, own_table, wall_rules
from quadroar_mj.mj import native

SOURCE = Path(native.__file__).with_name("stokes_walls.c")

#: Round-off between two orders of reassociated sums (the C's and numba's vectorised ones). Measured, of R's
#: largest entry: 1.6e-13 under the flat disk 0.3 a above the floor (its squeeze film: the own image
#: block's sums over about 10^3 points nearly cancel the free-space block), 8.6e-15 or less elsewhere; the
#: same C compiled in IEEE arithmetic is within 3.5e-15 of the Python there, so the spread is the
#: summation order's, not the model's.
ROUND_OFF = 1e-12

FLOOR = [0.0, 0.0, 1.0, 0.0]
SIDE = [1.0, 0.0, 0.0, -3.0]
BACK = [0.0, 1.0, 0.0, -4.0]


def _rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    return lie.quat_to_matrix(q / np.linalg.norm(q))


def _tilted(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _c_resistance(solver, centres, frames, radii, entry="qm_stokes_walls_resistance"):
    """(status, R) from a C resistance entry point with the solver's params."""
    n = radii.size
    R = np.full((6 * n, 6 * n), np.nan)
    args = [np.ascontiguousarray(x, dtype=float) for x in (radii, frames, centres, solver.native_params())]
    status = getattr(native.library(), entry)(
        n, args[0].ctypes.data, solver.mu, args[1].ctypes.data, args[2].ctypes.data, args[3].ctypes.data,
        args[3].size, R.ctypes.data,
    )  # fmt: skip
    return status, R


def _c_coupled(solver, centres, frames, radii, twist):
    n = radii.size
    wrench, diag = np.empty(6 * n), np.empty((n, 6, 6))
    args = [np.ascontiguousarray(x, dtype=float) for x in (radii, frames, centres, twist, solver.native_params())]
    native.library().qm_stokes_walls_coupled(
        n, *(a.ctypes.data for a in args[:1]), solver.mu, *(a.ctypes.data for a in args[1:4]),
        args[4].ctypes.data, args[4].size, wrench.ctypes.data, diag.ctypes.data,
    )  # fmt: skip
    return wrench, diag


def _geometries():
    """(walls, centres, frames, radii, what it exercises), seeded: the named cases, then random ones."""
    flat = np.eye(3)
    yield [FLOOR], np.array([[0.2, 0.1, 1.3]]), flat[None], np.ones(1), "one disk, refined own rule"
    yield [FLOOR], np.array([[0.0, 0.0, 0.9 + 0.08]]), _tilted(1.1)[None], np.ones(1), "tilted: graded rule"
    yield [FLOOR], np.array([[0.0, 0.0, 4.0]]), flat[None], np.ones(1), "far: the far degree"
    yield (
        [FLOOR],
        np.array([[0.0, 0.0, 0.3], [2.4, 0.3, 0.5], [9.0, 0.0, 1.5], [9.0, 6.0, 3.0]]),
        np.array([flat, _tilted(0.3), _tilted(1.0), flat]),
        np.array([1.0, 0.9, 1.0, 0.8]),
        "a close pair at full degrees, lone disks eliminated",
    )
    yield (
        [FLOOR, SIDE],
        np.array([[-1.5, 0.0, 1.2], [3.0, 0.0, 0.9]]),
        np.array([flat, _tilted(0.9)]),
        np.ones(2),
        "corner",
    )
    rng = np.random.default_rng(20261223)
    for k in range(10):
        walls = [[FLOOR], [FLOOR, SIDE], [FLOOR, SIDE, BACK]][k % 3]
        n = 1 + k % 4
        radii = rng.uniform(0.7, 1.0, n)
        frames = np.array([_rotation(rng) for _ in range(n)])
        centres = np.column_stack([3.0 * np.arange(n) - 1.0, rng.uniform(-1.0, 1.0, n), np.zeros(n)])
        # each disk's height: its extent along the floor's normal plus a rim gap of 0.05 a to 3 a
        extent = radii * np.sqrt(np.maximum(0.0, 1.0 - frames[:, 2, 2] ** 2))
        centres[:, 2] = extent + radii * rng.choice([0.05, 0.12, 0.3, 0.8, 3.0], n)
        centres[:, 0] += (walls != [FLOOR]) * 4.0  # clear of the side wall
        yield walls, centres, frames, radii, f"random {k}"


CASES = list(_geometries())


@pytest.mark.parametrize("table", [True, False], ids=["own table", "direct"])
@pytest.mark.parametrize("walls, centres, frames, radii, what", CASES, ids=[c[-1] for c in CASES])
def test_c_resistance_matches_the_compiled_python(walls, centres, frames, radii, what, table):
    """With and without own_table (a lone disk's own block looked up near one wall, or computed)."""
    solver = near_wall.WallSolver(1.7, walls, table=table)
    expected = solver.resistance(centres, frames, radii)
    status, R = _c_resistance(solver, centres, frames, radii)
    assert status == 0, what
    assert np.abs(R - expected).max() < ROUND_OFF * np.abs(expected).max(), what
    twist = np.random.default_rng(7).normal(size=6 * radii.size)
    wrench, diag = _c_coupled(solver, centres, frames, radii, twist)
    assert np.abs(wrench - expected @ twist).max() < ROUND_OFF * np.abs(expected @ twist).max()
    for m in range(radii.size):
        np.testing.assert_array_equal(diag[m], R[6 * m : 6 * m + 6, 6 * m : 6 * m + 6])


def test_the_cases_take_every_branch():
    """The geometries above meet each rule of the assembly: every degree from the far one to the top, a
    refined and a graded own rule, a disk eliminated to the far degree, and a close pair."""
    top = discretization.DEFAULT_WALL_DEGREE
    far = wall_rules.disk_degree(top, np.inf)
    degrees, graded, eliminated, close = set(), 0, 0, 0
    for walls, centres, frames, radii, _ in CASES:
        solver = near_wall.WallSolver(1.0, walls)
        gaps = solver.gaps(centres, frames, radii) / radii
        for k in range(radii.size):
            _, tilted, sin_tilt, _ = wall_rules.nearest_wall(centres[k], frames[k], radii[k], solver.walls)
            d = wall_rules.disk_degree(top, gaps[k], tilted)
            degrees.add(d)
            gr, ga = wall_rules.graded_points(gaps[k], 1.0)
            rad, ang = wall_rules.refined_rule(*discretization.default_points(d), gaps[k], 1.0)
            graded += bool(tilted and gr * ga < rad * ang)
            others = [j for j in range(radii.size) if j != k]
            near = [np.linalg.norm(centres[k] - centres[j]) < near_wall.CLOSE * (radii[k] + radii[j]) for j in others]
            eliminated += not any(near) and d > far
            close += any(near)
    assert degrees == set(range(far, top + 1))  # 3: a tilted disk one below the middle band's 4
    assert graded and eliminated and close


def test_c_refuses_as_the_python_does():
    solver = near_wall.WallSolver(1.0, [FLOOR])
    crossing = np.array([[0.0, 0.0, 0.5]]), _tilted(1.2)[None], np.ones(1)
    with pytest.raises(ValueError, match="touches or crosses a wall"):
        solver.resistance(*crossing)
    assert _c_resistance(solver, *crossing)[0] == 1
    wrench, diag = _c_coupled(solver, *crossing, np.ones(6))
    assert np.isnan(wrench).all() and np.isnan(diag).all()  # MuJoCo then flags the state
    many = np.column_stack([3.0 * np.arange(17), np.zeros(17), np.full(17, 2.0)]), np.array([np.eye(3)] * 17)
    assert _c_resistance(solver, *many, np.ones(17))[0] == -1  # past QM_MAX_COUPLED: nothing written
    assert native.library().qm_max_coupled() == NATIVE_MAX_DISKS == 16  # the models' bound is the C's


def test_the_comparison_can_fail():
    """Negative control: the C with the uniform rule where the Python grades it (params' graded flag off)
    is 1e-6 or more away on a tilted disk near the floor, far above ROUND_OFF."""
    walls, centres, frames, radii, _ = CASES[1]
    graded = near_wall.WallSolver(1.0, walls)
    uniform = near_wall.WallSolver(1.0, walls, graded=False)
    expected = graded.resistance(centres, frames, radii)
    status, R = _c_resistance(uniform, centres, frames, radii)
    assert status == 0
    assert np.abs(R - expected).max() > 1e3 * ROUND_OFF * np.abs(expected).max()


def test_c_constants_are_the_python_ones():
    defines = dict(re.findall(r"#define (SW_\w+) ([-\d.e]+)", SOURCE.read_text()))
    python = {
        "SW_HEAD": near_wall._HEAD,
        "SW_ROW": near_wall._ROW,
        "SW_CLOSE": near_wall.CLOSE,
        "SW_FAR_DEGREE": discretization.DEFAULT_DEGREE,
        "SW_LEGENDRE_FROM": discretization.LEGENDRE_FROM,
        "SW_FILM": wall_rules.FILM,
        "SW_NEAR": wall_rules.NEAR,
        "SW_MIDDLE": wall_rules.MIDDLE,
        "SW_TILTED_FROM": wall_rules.TILTED_FROM,
        "SW_GRADED_TILT": wall_rules.GRADED_TILT,
        "SW_TABLE_FLOOR": own_table.FLOOR,
        "SW_TABLE_PATCH": own_table._PATCH,
    }
    assert set(defines) == set(python)
    for name, value in python.items():
        assert float(defines[name]) == value, name


def test_mujoco_steps_the_c_entry_near_walls():
    """A Stokes model near walls hands MuJoCo the C entry point by name (no numba kernel for its steps);
    in free space the compiled kernel as before."""
    model = stokes.Stokes(mu=1.0, walls=[FLOOR])
    entry, params = model.native_coupled_kernel()
    assert entry == stokes.NEAR_WALL_ENTRY
    np.testing.assert_array_equal(params, model.solver.native_params())
    assert native.address(entry) == ctypes.cast(native.library().qm_stokes_walls_coupled, ctypes.c_void_p).value
    assert not isinstance(stokes.Stokes(mu=1.0).native_coupled_kernel()[0], str)


@pytest.mark.parametrize("model", ["stokes", "disk_walls"])
def test_the_analytic_backend_takes_the_c_resistance(model):
    """The analytic backend hands the near-wall models the native library (FluidModel.use_native), for its
    runs and for the runner's energetics, so that its first run near walls compiles no kernel for the
    resistance: the same path over a period as the compiled Python's, to round-off; and none of the
    model's kernels for the warm helper."""
    from quadroar_mj import analytic, backends
    from quadroar_mj import scenario as scenarios
    from quadroar_mj.backends import analytic as analytic_backend

    scn = scenarios.load("wall_stokes", {"fluid.model": model, "duration.periods": 1})
    native_model, compiled = analytic_backend.fluid(scn), scn.fluid()
    assert native_model._native is not None and compiled._native is None and native_model.warm_kernels == ()
    assert backends.get("analytic").fluid(scn)._native is not None
    t = scn.sample_times()
    paths = [
        analytic.integrate(
            scn.swimmer, scn.program, t, fluid=f, position=scn.position, quaternion=scn.quaternion,
            boundaries=scn.scene.boundaries,
        )
        for f in (native_model, compiled)
    ]  # fmt: skip
    moved = np.abs(paths[1].position[-1] - paths[1].position[0]).max()
    assert moved > 0.1 and np.abs(paths[0].position - paths[1].position).max() < 1e-9 * moved
    assert np.abs(paths[0].quaternion - paths[1].quaternion).max() < 1e-9


# --- free space (the same file's second half: solver.py's assembly and solve, frameless) ----------------


def _c_free(solver, centres, frames, radii):
    return _c_resistance(solver, centres, frames, radii, "qm_stokes_free_resistance")


@pytest.mark.parametrize("degree", [1, 2, 3, 4])
def test_c_free_resistance_matches_the_compiled_python(degree):
    """Free space: two to four disks at seeded random poses and radii, some pairs near enough for the rule
    that resolves their gap (near_pair_block), at degrees 1-4: R to round-off (measured 2.1e-15)."""
    from quadroar_mj.fluids.stokes import solver as free

    model = free.Solver(1.3, discretization.Resolution(degree))
    below = model.near[0]
    rng = np.random.default_rng(degree)
    near_pairs = 0
    for k in range(8):
        n = 2 + k % 3
        centres = np.array(
            [[2.4 * m + rng.uniform(0.0, 2.5), rng.uniform(-1, 1), rng.uniform(-1, 1)] for m in range(n)]
        )
        frames = np.array([_rotation(rng) for _ in range(n)])
        radii = rng.uniform(0.85, 1.0, n)
        try:
            expected = model.resistance(centres, frames, radii)
        except ValueError:
            assert _c_free(model, centres, frames, radii)[0] == 1  # both refuse an overlap
            continue
        status, R = _c_free(model, centres, frames, radii)
        assert status == 0 and np.abs(R - expected).max() < ROUND_OFF * np.abs(expected).max()
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
        near_pairs += sum(
            np.linalg.norm(centres[i] - centres[j]) < 0.5 * (radii[i] + radii[j]) * below for i, j in pairs
        )
    assert near_pairs > 0


@pytest.mark.parametrize("name", ["fig5a_stokes", "fig5a_oseen"])
def test_the_analytic_backend_runs_free_coupled_models_in_c(name):
    """fig5a_stokes and fig5a_oseen in the analytic backend: R at the body-frame poses of a batch of
    shapes in C (swimmer_resistances), the twists in the one 6x6 system (analytic.twists_from_coupled):
    the path equals the compiled Python's to round-off."""
    from quadroar_mj import analytic
    from quadroar_mj import scenario as scenarios
    from quadroar_mj.backends import analytic as analytic_backend

    scn = scenarios.load(name, {"duration.periods": 2})
    model = analytic_backend.fluid(scn)
    assert model._native is not None and model.warm_kernels == ("coupled_twists",)
    t = scn.sample_times()
    ours, theirs = (analytic.integrate(scn.swimmer, scn.program, t, fluid=f) for f in (model, scn.fluid()))
    moved = np.abs(theirs.position[-1] - theirs.position[0]).max()
    assert moved > 1.0 and np.abs(ours.position - theirs.position).max() < 1e-12 * moved


def test_free_stokes_in_c_batches_and_refusals():
    """A batch's R is the one-configuration R; a framed swimmer (its rods are not in the C) keeps the
    kernels; coincident disks are refused by both."""
    from quadroar_mj import analytic, fluids
    from quadroar_mj import scenario as scenarios
    from quadroar_mj.backends import analytic as analytic_backend
    from quadroar_mj.fluids.stokes import solver as free

    scn = scenarios.load("fig5a_stokes", {"duration.periods": 2})
    model = analytic_backend.fluid(scn)
    t = scn.sample_times()
    shapes = scn.program.shape(t[:40])[0]
    Rs = model.swimmer_resistances(scn.swimmer, shapes)
    centres, frames = analytic.disk_poses_at(scn.swimmer, np.zeros(3), [1.0, 0, 0, 0], shapes[7])
    one = scn.fluid().resistance(centres[0], frames[0], np.full(4, scn.swimmer.a))
    assert np.abs(Rs[7] - one).max() < ROUND_OFF * np.abs(one).max()
    framed = scenarios.load("fig5a_stokes", {"geometry.frame_radius": 0.05})
    assert framed.fluid().native_resistance_entry() is None and not framed.fluid().use_native(native.library())
    free_model = fluids.make("stokes", mu=1.0)
    assert free_model.use_native(native.library())
    with pytest.raises(ValueError, match=free.OVERLAP):  # coincident disks: their kernel is infinite
        free_model.resistance(np.zeros((2, 3)), np.array([np.eye(3)] * 2), np.ones(2))
    with pytest.raises(ValueError, match=free.OVERLAP):
        scn.fluid().resistance(np.zeros((2, 3)), np.array([np.eye(3)] * 2), np.ones(2))


def test_the_build_flags_are_part_of_the_librarys_key(monkeypatch):
    """A library built with other flags is another library (a cached one built without the flags' change
    once kept a finite-math-only build, under which coincident disks came out as non-finite R, unrefused)."""
    before = native.library_path()
    monkeypatch.setitem(native.FLAGS, "stokes_walls.c", ["-O2"])
    assert native.library_path() != before
