"""disk_walls in C (quadroar_mj/mj/native/disk_walls.c), the entry point MuJoCo's runs near walls step
with, against the compiled Python model the analytic backend uses (fluids.disk_walls.coupled_resistance,
wall_table.disk_resistance_table_many): the same wrenches, diagonal blocks and per-disk table resistances
to round-off, at random geometries, in and beyond the table and below its floor, near many walls, and on
the uncoupled fallback."""

from __future__ import annotations

import ctypes

import mujoco
import numpy as np
import pytest

from quadroar_mj import lie, paths, scenario
from quadroar_mj.fluids import DiskWalls, disk_walls, wall_table
from quadroar_mj.mj import drag as mjdrag
from quadroar_mj.mj import native
from quadroar_mj.walls import rim_gaps_many

#: measured: 2.3e-15 (wrench and blocks) and 1.7e-15 (tables) over the random geometries
ROUND_OFF = 1e-13


def _rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    return lie.quat_to_matrix(q / np.linalg.norm(q))


def _c_wrench(radii, mu, frames, centres, twist, params):
    n = radii.size
    wrench, diag = np.empty(6 * n), np.empty((n, 6, 6))
    args = (radii, np.ascontiguousarray(frames), np.ascontiguousarray(centres), twist, params)
    radii_p, frames_p, centres_p, twist_p, params_p = (a.ctypes.data for a in args)
    code = native.library().qm_disk_walls_wrench(
        n, radii_p, mu, frames_p, centres_p, twist_p, params_p, params.size, wrench.ctypes.data, diag.ctypes.data
    )
    return code, wrench, diag


def _c_resistance(radii, mu, frames, centres, params):
    """R from the C resistance entry (what the analytic backend and MuJoCo's evaluations call)."""
    n = radii.size
    R = np.full((6 * n, 6 * n), np.nan)
    args = [np.ascontiguousarray(a, dtype=float) for a in (radii, frames, centres)]
    code = native.library().qm_disk_walls_resistance(
        n, *(a.ctypes.data for a in args[:1]), mu, *(a.ctypes.data for a in args[1:]), params.ctypes.data,
        params.size, R.ctypes.data,
    )  # fmt: skip
    return code, R


def _c_table(a, mu, frame, centre, params):
    out = np.empty((6, 6))
    frame, centre = np.ascontiguousarray(frame), np.ascontiguousarray(centre)
    native.library().qm_disk_walls_table(
        a, mu, frame.ctypes.data, centre.ctypes.data, params.ctypes.data, out.ctypes.data
    )
    return out


def _check(radii, mu, frames, centres, walls, rng):
    """C against Python at one geometry: returns whether the disks were coupled."""
    params = wall_table.parameters(walls)
    n = radii.size
    R = np.empty((6 * n, 6 * n))
    coupled = disk_walls.coupled_resistance(radii, mu, frames, centres, params, R)
    twist = rng.normal(size=6 * n)
    code, wrench, diag = _c_wrench(radii, mu, frames, centres, twist, params)
    assert code == int(coupled)
    expected = R @ twist
    assert np.abs(wrench - expected).max() < ROUND_OFF * np.abs(expected).max()
    code, Rc = _c_resistance(radii, mu, frames, centres, params)  # R itself: coupled, or each disk's own
    assert code == 0 and np.abs(Rc - R).max() < ROUND_OFF * np.abs(R).max()
    for m in range(n):
        block = R[6 * m : 6 * m + 6, 6 * m : 6 * m + 6]
        assert np.abs(diag[m] - block).max() < ROUND_OFF * np.abs(block).max()
        table = np.empty((1, 6, 6))
        wall_table.disk_resistance_table_many(
            radii[m : m + 1], mu, frames[m : m + 1], centres[m : m + 1], params, table
        )
        assert (
            np.abs(_c_table(radii[m], mu, frames[m], centres[m], params) - table[0]).max()
            < ROUND_OFF * np.abs(table).max()
        )
    return coupled


def test_random_geometries_near_one_to_three_walls():
    """Disks (one to four, radii 0.5-1.5) at random poses, spread from overlapping to 40 radii apart,
    near one to three walls at random; the geometries where a disk crosses a wall are skipped."""
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(400):
        walls = []
        for _ in range(rng.integers(1, 4)):
            normal = rng.normal(size=3)
            walls.append([*(normal / np.linalg.norm(normal)), -rng.uniform(0.0, 3.0)])
        walls = np.array(walls)
        n = int(rng.integers(1, 5))
        frames = np.array([_rotation(rng) for _ in range(n)])
        centres = rng.normal(size=(n, 3)) * rng.choice([0.5, 2.0, 8.0, 40.0])
        radii = rng.uniform(0.5, 1.5, n)
        gaps = np.empty(n)
        rim_gaps_many(radii, frames, centres, walls, gaps)
        if (gaps > 0).all():
            _check(radii, rng.uniform(0.5, 2.0), frames, centres, walls, rng)
            checked += 1
    assert checked >= 80


@pytest.mark.parametrize("gap", [0.01, 0.05, 0.3, 2.0, 19.9, 20.0, 25.0, 400.0])
@pytest.mark.parametrize("tilt", [0.0, 0.7, np.pi / 2])
def test_every_part_of_the_table_below_within_and_beyond(gap, tilt):
    """One disk, and two side by side, at rim gaps below the table's floor (0.05), within it, at its top
    (20) and beyond it (the leading orders' continuation), flat, tilted and edge-on."""
    rng = np.random.default_rng(1)
    c, s = np.cos(tilt), np.sin(tilt)
    frame = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    height = gap + s  # the rim's lowest point at the gap
    walls = np.array([[0.0, 0.0, 1.0, 0.0]])
    one = np.array([[0.3, -0.2, height]])
    _check(np.ones(1), 1.0, frame[None], one, walls, rng)
    two = np.array([[0.0, 0.0, height], [2.5, 0.4, height]])
    assert _check(np.ones(2), 1.0, np.stack([frame, frame]), two, walls, rng)


def test_the_quadroar_in_the_tank():
    """The gallery's tank (its six walls, a closed box) with the Quadroar's four disks at its start."""
    from quadroar_mj import analytic

    scn = scenario.load("tank")
    fluid = scn.fluid()
    assert isinstance(fluid, DiskWalls) and len(fluid.walls) == 6
    centres, frames = analytic.disk_poses_at(scn.swimmer, scn.position, scn.quaternion, scn.program.shape(0.0)[0])
    radii = np.full(4, scn.swimmer.a)
    assert _check(radii, fluid.mu, frames[0], centres[0], fluid.walls, np.random.default_rng(2))
    entry, params = fluid.native_coupled_kernel()  # what MuJoCo registers: the C entry point
    assert native.address(entry) == ctypes.cast(native.library().qm_disk_walls_coupled, ctypes.c_void_p).value
    assert params is fluid.params
    assert native.WALL_TABLE == wall_table.FILE  # the table the library was built from, and keyed on


def test_the_uncoupled_fallback_is_the_same():
    """Where the grand mobility is not positive definite (here a negative viscosity: every block negative)
    both leave the disks uncoupled, each with its own block."""
    rng = np.random.default_rng(4)
    frames = np.stack([np.eye(3)] * 3)
    centres = np.array([[0.0, 0.0, 1.5], [3.0, 0.0, 1.5], [0.0, 3.0, 2.5]])
    assert not _check(np.ones(3), -1.0, frames, centres, np.array([[0.0, 0.0, 1.0, 0.0]]), rng)


def test_too_many_disks_or_walls_are_refused():
    """The C entry point takes up to 16 disks and 64 walls (its fixed buffers); it returns -1 past
    either, and the model offers no native kernel past the walls (the Python callback then)."""
    walls = np.tile([[0.0, 0.0, 1.0, 0.0]], (disk_walls.NATIVE_MAX_WALLS + 1, 1))
    params = wall_table.parameters(walls)
    frames = np.stack([np.eye(3)] * 17)
    centres = np.column_stack([3.0 * np.arange(17), np.zeros(17), np.full(17, 2.0)])
    twist = np.zeros(6 * 17)
    assert _c_wrench(np.ones(1), 1.0, frames[:1], centres[:1], twist[:6], params)[0] == -1
    few = wall_table.parameters(walls[:1])
    assert _c_wrench(np.ones(17), 1.0, frames, centres, twist, few)[0] == -1
    assert DiskWalls(1.0, walls).native_coupled_kernel() is None
    assert DiskWalls(1.0, walls[:1]).native_coupled_kernel() is not None
    assert _c_resistance(np.ones(1), 1.0, frames[:1], centres[:1], params)[0] == -1
    assert _c_resistance(np.ones(17), 1.0, frames, centres, few)[0] == -1
    assert not DiskWalls(1.0, walls).use_native(native.library())  # past the walls: its kernels
    model = DiskWalls(1.0, walls[:1])
    assert model.use_native(native.library()) and model.warm_kernels == ()
    expected = DiskWalls(1.0, walls[:1]).resistance(centres, frames, np.ones(17))  # 17 disks: the kernels
    np.testing.assert_array_equal(model.resistance(centres, frames, np.ones(17)), expected)


def _quadroar_xml(config: dict) -> mujoco.MjModel:
    """models/quadroar.xml with its plugin instance configured so (`import mujoco` registered the plugin)."""
    spec = mujoco.MjSpec.from_file(str(paths.MODELS / "quadroar.xml"))
    spec.plugins[0].config = config
    return spec.compile()


def test_the_plugin_declares_disk_walls_for_any_host():
    """model: disk_walls in the MJCF (the walls in its config, the table compiled into the library): the
    plugin's passive forces at a pose near a wall, over random joint velocities, equal those of the
    package's own registration of DiskWalls (model: host) to round-off."""
    probe = _quadroar_xml({"model": "host"})
    data = mujoco.MjData(probe)
    mujoco.mj_forward(probe, data)
    disks = [mujoco.mj_name2id(probe, mujoco.mjtObj.mjOBJ_SITE, f"D{k}") for k in range(1, 5)]
    floor = data.site_xpos[disks, 2].min() - 1.6  # the lowest disk's rim 0.6 radii above it at most
    walls = np.array([[0.0, 0.0, 1.0, floor], [0.3, -1.0, 0.1, -9.0]])
    text = " ".join(f"{v:.17g}" for v in walls.ravel())
    declared = _quadroar_xml({"viscosity": "1.5", "model": "disk_walls", "walls": text})
    rng = np.random.default_rng(5)
    for _ in range(4):
        qvel = rng.normal(size=probe.nv)
        forces = []
        for model, registered in ((declared, None), (probe, DiskWalls(1.5, walls))):
            d = mujoco.MjData(model)
            d.qvel[:] = qvel
            if registered is None:
                mujoco.mj_forward(model, d)
            else:
                with mjdrag.PluginDrag(model, registered):
                    mujoco.mj_forward(model, d)
            forces.append(d.qfrc_passive.copy())
        assert np.abs(forces[0]).max() > 0
        assert np.abs(forces[0] - forces[1]).max() < 1e-12 * np.abs(forces[1]).max()


@pytest.mark.parametrize(
    ("config", "says"),
    [
        ({"model": "disk_walls"}, "walls must be 4 numbers"),
        ({"model": "disk_walls", "walls": "0 0 1"}, "walls must be 4 numbers"),
        ({"model": "disk_walls", "walls": "0 0 one 0"}, "walls must be 4 finite numbers"),
        ({"model": "disk_walls", "walls": "0 0 0 1"}, "zero normal"),
        ({"walls": "0 0 1 0"}, "walls needs model disk_walls"),
        ({"model": "disk_wall", "walls": "0 0 1 0"}, "model must be free_space, host or disk_walls"),
        ({"model": "disk_walls", "walls": "0 0 1 -5", "spheres": "D1"}, "drags disks only"),
    ],
)
def test_a_bad_disk_walls_declaration_names_its_key(config, says):
    """MuJoCo refuses the model (the plugin's init fails), with the plugin's warning naming the key."""
    with pytest.raises(ValueError) as err:
        _quadroar_xml({"viscosity": "1", **config})
    assert "quadroar.lowre" in str(err.value) and says in str(err.value), err.value


def test_quadroar_xml_swims_beside_a_declared_wall():
    """models/quadroar.xml with model: disk_walls and a wall below it, stepped in plain MuJoCo under its
    servos (their default stroke): it swims, and not along the free-space path."""
    paths_ = {}
    for name, config in (
        ("free", {"viscosity": "1", "inertia": "matched"}),
        ("wall", {"viscosity": "1", "inertia": "matched", "model": "disk_walls", "walls": "0 0 1 -3"}),
    ):
        model = _quadroar_xml(config)
        d = mujoco.MjData(model)
        start = d.qpos[:3].copy()
        for _ in range(400):
            d.ctrl[:] = 0.5 * np.sin(0.5 * d.time + np.arange(model.nu))
            mujoco.mj_step(model, d)
        assert np.isfinite(d.qpos).all()
        paths_[name] = d.qpos[:3] - start
    assert np.linalg.norm(paths_["wall"]) > 1e-3
    assert np.linalg.norm(paths_["wall"] - paths_["free"]) > 1e-3 * np.linalg.norm(paths_["free"])


def _matched_cases(rng, count: int):
    """Symmetric positive 6x6 resistances: random ones, and a free disk's tensors turned at random with a
    little coupling (axisymmetric blocks: a double eigenvalue, where the closed form keeps half its
    digits); each with whether it is axisymmetric."""
    for k in range(count):
        if k % 2:
            B = rng.normal(size=(6, 6))
            R, double = B @ B.T + 0.01 * np.eye(6), False
        else:
            Q = _rotation(rng)
            R = np.zeros((6, 6))
            R[:3, :3] = Q @ np.diag([32 / 3, 32 / 3, 16.0]) @ Q.T
            R[3:, 3:] = (32 / 3) * np.eye(3)
            R[:3, 3:] = 1e-3 * rng.normal(size=(3, 3))
            R[3:, :3] = R[:3, 3:].T
            double = True
        yield np.ascontiguousarray(0.5 * (R + R.T)), double


def _eig_matched(R, dt):
    """The matched (mass, inertia) from numpy's eigenvalues: dt x the mean of each block's extremes."""
    return np.array([dt * np.linalg.eigvalsh(R[k : k + 3, k : k + 3])[[0, -1]].mean() for k in (0, 3)])


def test_the_matched_inertia_is_the_extreme_eigenvalues_mean():
    """qm_matched_mass (C: the one matched inertia, which regime.matched_mass, the native callback and the
    plugin all call) against numpy's eigenvalues: to 1e-12 on random resistances, to 1e-7 on axisymmetric
    ones (the closed form's angle is ill-conditioned at a double eigenvalue: it keeps about half the
    digits, measured 8e-9, which a stability heuristic needs no more than). regime.matched_mass returns
    the C's numbers bit for bit."""
    from quadroar_mj.mj import regime

    lib = native.library()
    for R, double in _matched_cases(np.random.default_rng(6), 200):
        out = np.empty(2)
        lib.qm_matched_mass(R.ctypes.data, 0.05, out.ctypes.data)
        expected = _eig_matched(R, 0.05)
        assert np.abs(out - expected).max() < (1e-7 if double else 1e-12) * np.abs(expected).max()
        assert regime.matched_mass(R, 0.05) == (out[0], out[1])


def test_the_matched_inertia_without_a_c_compiler_is_numpys(monkeypatch):
    """Where the native library cannot be built, regime.matched_mass takes numpy's eigenvalues, and gives
    the C's matched inertia to its half digits at a double eigenvalue."""
    from quadroar_mj.mj import regime

    cases = list(_matched_cases(np.random.default_rng(7), 20))
    c_side = [regime.matched_mass(R, 0.05) for R, _ in cases]

    def unbuildable():
        raise native.NativeBuildError("no C compiler (cc/gcc) found")

    monkeypatch.setattr(native, "library", unbuildable)
    for (R, double), c in zip(cases, c_side, strict=True):
        fallback = np.array(regime.matched_mass(R, 0.05))
        assert np.array_equal(fallback, _eig_matched(R, 0.05))
        assert np.abs(fallback - c).max() < (1e-7 if double else 1e-12) * np.abs(fallback).max()


def test_oseen_in_c_is_the_compiled_pythons():
    """fluid.model oseen in C (disk_walls.c's last part: the same Schur complement, the Oseen tensor for
    the couplings): R at seeded random configurations to round-off (measured 6.5e-16), and the same
    refusal where the disks are too close."""
    from quadroar_mj import fluids
    from quadroar_mj.fluids import oseen

    rng = np.random.default_rng(11)
    refused = 0
    for k in range(40):
        n = 2 + k % 4
        centres, frames = rng.normal(size=(n, 3)) * rng.choice([0.8, 4.0]), np.array([_rotation(rng) for _ in range(n)])
        radii = rng.uniform(0.5, 1.0, n)
        python, c = fluids.make("oseen", mu=1.1), fluids.make("oseen", mu=1.1)
        assert c.use_native(native.library())
        try:
            expected = python.resistance(centres, frames, radii)
        except ValueError:
            with pytest.raises(ValueError, match=oseen.TOO_CLOSE):
                c.resistance(centres, frames, radii)
            refused += 1
            continue
        assert np.abs(c.resistance(centres, frames, radii) - expected).max() < ROUND_OFF * np.abs(expected).max()
    assert refused > 0  # (the analytic backend's path in C: tests/test_stokes_walls_native.py)
