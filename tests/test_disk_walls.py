"""The cheap near-wall model made from the Stokes model (fluid.model disk_walls: wall_table.py): its table
against fresh Stokes solutions, its walls' superposition, its floor and far field, its point-force
interactions (Oseen in free space, against stokes on the swimmer near a wall), its native path, and its
runs in both backends."""

import math

import numpy as np
import pytest
import yaml
from hypothesis import example, given, settings
from hypothesis import strategies as st

from quadroar_mj import analytic, lie, paths, resistance, scenario, stokes, stokes_walls, wall_table
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.fluid import DiskWalls, FreeSpace
from quadroar_mj.swimmer import Swimmer

WALL = [[0.0, 0.0, 1.0, 0.0]]  # the plane z = 0, fluid above


@settings(max_examples=30, deadline=None)
@given(
    gap=st.floats(wall_table.GAP_FLOOR * 1.2, 15.0),
    q=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.1),
    a=st.floats(0.3, 3.0),
)
@example(gap=1.0, q=[0.0, 0.9375, 0.3125, 0.0], a=1.0)  # a flat disk upside down: |n . i3| = 1 - 2e-16
@example(gap=0.0625, q=[0.0, 0.0, 0.5, 0.0078125], a=1.0)  # nearly flat, upside down, in the film (found)
def test_the_table_is_the_stokes_model(gap, q, a):
    """One disk near a wall, any gap in the table and any orientation: the interpolated table against a
    fresh Stokes solution, every entry within 0.1 % of the geometric mean of its diagonal entries (measured
    4.2e-4 at worst over 300 random configurations, a quarter of them nearly flat; with 17 tilts instead of
    33 this test found 2.3e-3 at gap 0.0625 a, a nearly flat disk upside down)."""
    E = lie.quat_to_matrix(np.asarray(q) / np.linalg.norm(q))
    centre = np.array([[0.2, -0.4, a * (gap + math.sqrt(max(0.0, 1.0 - E[2, 2] ** 2)))]])
    # the table's solver: its resolution, orientation-blind (wall_table._entry)
    solver = stokes_walls.WallSolver(0.7, WALL, stokes.Resolution(wall_table.DEGREE), graded=False)
    exact = solver.resistance(centre, E[None], np.array([a]))
    table = DiskWalls(0.7, WALL).resistance(centre, E[None], np.array([a]))  # one disk: its block
    scale = np.sqrt(np.outer(np.diag(exact), np.diag(exact)))
    assert np.max(np.abs(table - exact) / scale) < 1e-3


def flat_disk(height, walls=WALL):
    return DiskWalls(1.0, walls).resistance(np.array([[0.3, -0.2, height]]), np.eye(3)[None], np.ones(1))


def test_below_the_table_the_film_is_held_at_the_floor_and_far_away_it_is_free_space():
    """Closer than the floor a flat disk keeps the floor's resistance (contact keeps it out), 1.13 times
    the squeeze film's thin-film limit there; far away the correction decays like a / h to free space."""
    floor = flat_disk(wall_table.GAP_FLOOR)
    np.testing.assert_allclose(flat_disk(0.3 * wall_table.GAP_FLOOR), floor, rtol=1e-12)
    assert floor[2, 2] / (1.5 * math.pi / wall_table.GAP_FLOOR**3) == pytest.approx(1.13, abs=0.01)
    free = FreeSpace(1.0).resistance(np.zeros((1, 3)), np.eye(3)[None], np.ones(1))[0]
    r1, r2 = (np.abs(flat_disk(h) - free).max() for h in (100.0, 1000.0))
    assert 8 < r1 / r2 < 12
    assert np.abs(flat_disk(1e8) - free).max() < 1e-6 * np.abs(free).max()


@pytest.mark.parametrize("tilt", [0.0, 0.8, 0.5 * math.pi])
def test_beyond_the_table_the_correction_follows_the_stokes_model(tilt):
    """Beyond the table's top (20 a) the correction is continued by its leading orders (wall_table._far):
    continuous at the top, and within 1e-3 of the correction of fresh Stokes solutions out to 100 a
    (measured 2e-5 to 3.7e-4; the a/g continuation first shipped was 1-4 % off, growing with the distance,
    and fails this)."""
    frame = np.empty((3, 3))
    resistance.disk_frame(tilt, frame)
    solver = stokes_walls.WallSolver(1.0, WALL, stokes.Resolution(stokes.DEFAULT_WALL_DEGREE))
    model = DiskWalls(1.0, WALL)
    free = FreeSpace(1.0).resistance(np.zeros((1, 3)), frame[None], np.ones(1))[0]

    def at(fluid, gap):
        return fluid.resistance(np.array([[0.0, 0.0, gap + math.sin(tilt)]]), frame[None], np.ones(1))

    top = float(wall_table.GAPS[-1])
    assert np.abs(at(model, top * (1 + 1e-9)) - at(model, top * (1 - 1e-9))).max() < 1e-8
    for gap in (25.0, 50.0, 100.0):
        exact = at(solver, gap) - free
        assert np.abs(at(model, gap) - free - exact).max() < 1e-3 * np.abs(exact).max()


def test_several_walls_add_their_corrections():
    """A disk between the floor and a lid adds the two walls' corrections; their translation-rotation
    couplings, opposite by symmetry, cancel."""
    disk = (np.zeros((1, 3)), np.eye(3)[None], np.ones(1))
    free = FreeSpace(1.0).resistance(*disk)[0]
    below = DiskWalls(1.0, [[0, 0, 1, -2.0]]).resistance(*disk)
    above = DiskWalls(1.0, [[0, 0, -1, -2.0]]).resistance(*disk)
    two = DiskWalls(1.0, [[0, 0, 1, -2.0], [0, 0, -1, -2.0]]).resistance(*disk)
    np.testing.assert_allclose(two - free, (below - free) + (above - free), rtol=1e-12, atol=1e-12)
    assert np.abs(below[:3, 3:]).max() > 0.01 * np.abs(below).max()  # each wall couples them
    assert np.abs(two[:3, 3:]).max() < 1e-12 * np.abs(two).max()


def test_the_resistance_grows_as_the_wall_nears():
    """Less fluid, more dissipation (Helmholtz): as the wall moves in, R grows in every direction, here
    for a disk tilted by 0.6 rad, up to the table's interpolation error (1e-3 of R)."""
    E = lie.quat_to_matrix(lie.rpy_to_quat(np.array([0.0, 0.6, 0.3])))
    previous = None
    for h in np.geomspace(0.7, 30.0, 30)[::-1]:
        R = DiskWalls(1.0, WALL).resistance(np.array([[0.0, 0.0, h]]), E[None], np.ones(1))
        assert np.linalg.eigvalsh(R).min() > 0
        if previous is not None:
            assert np.linalg.eigvalsh(R - previous).min() >= -1e-3 * np.abs(R).max()
        previous = R


def test_far_from_walls_the_interactions_are_oseens():
    from quadroar_mj.fluid import Oseen

    sw = Swimmer()
    frames = np.array([lie.quat_to_matrix(lie.rpy_to_quat(np.array([0.1 * k, 0.5, -0.3 * k]))) for k in range(4)])
    centres = sw.disk_positions(1.0)
    far = DiskWalls(1.0, [[0.0, 0.0, 1.0, -1e8]]).resistance(centres, frames, np.ones(4))
    np.testing.assert_allclose(far, Oseen(1.0).resistance(centres, frames, np.ones(4)), atol=1e-6 * np.abs(far).max())


@pytest.mark.parametrize(("name", "periods", "bound"), [("wall_slide", 6, 0.005), ("wall_stokes", 10, 0.006)])
def test_the_swimmer_near_a_wall_follows_the_stokes_model(name, periods, bound):
    """Analytic runs near a wall against fluid.model stokes: within a fraction of a percent of the path
    (measured 0.22 % and 0.33 %; the sphere-factor model walls: 19 % and 4.5 %; the table without the
    point-force interactions: 3.7 % and 2.8 %)."""
    data = yaml.safe_load((paths.SCENARIOS / f"{name}.yaml").read_text())
    runs = {}
    for fl in ("disk_walls", "stokes"):
        scn = scenario.from_dict({**data, "fluid": {"model": fl}})
        t = analytic.sample_times(scn.program, periods=periods, samples_per_period=4)
        runs[fl] = analytic.integrate(
            scn.swimmer, scn.program, t, fluid=scn.fluid(), position=scn.position, quaternion=scn.quaternion
        )
    size = np.ptp(runs["stokes"].position, axis=0).max()
    assert np.abs(runs["disk_walls"].position - runs["stokes"].position).max() < bound * size


def test_native_forces_equal_the_python_ones(native_vs_python):
    fluid = DiskWalls(0.8, [[-1.0, 0.0, 0.0, -15.0], [0.0, 0.0, 1.0, -10.0]])
    assert native_vs_python(fluid, [8.0, 0.3, -8.0], [0.5, 0.3, -0.4, 1.2, -1.1], scene="corner") < 1e-10


def test_both_backends_agree_before_contact():
    """The swimmer parallel to a wall three radii away (scenarios/wall_stokes.yaml with disk_walls):
    MuJoCo's native coupled path (inertia re-matched every step) against the analytic solver over 10
    periods, within 0.5 % of the path."""
    data = yaml.safe_load((paths.SCENARIOS / "wall_stokes.yaml").read_text())
    data["fluid"] = {"model": "disk_walls"}
    scn = scenario.from_dict(data)
    t = analytic.sample_times(scn.program, periods=10, samples_per_period=4)
    an = analytic.integrate(
        scn.swimmer, scn.program, t, fluid=scn.fluid(), position=scn.position, quaternion=scn.quaternion
    )
    assert scn.mujoco.drag == "plugin"
    mj = mjb.simulate(scn, t)
    size = np.ptp(an.position, axis=0).max()
    assert np.abs(mj.position - an.position).max() < 0.005 * size
    assert np.isinf(mj.extra["wall_gap"]).all()


def test_scenario_key():
    data = yaml.safe_load((paths.SCENARIOS / "wall_headon.yaml").read_text())
    data["fluid"] = {"model": "disk_walls"}
    assert isinstance(scenario.from_dict(data).fluid(), DiskWalls)
    with pytest.raises(scenario.ScenarioError, match="fluid.model"):
        scenario.from_dict({**data, "scene": "free"})


def reference_coupled(fluid, centres, frames, radii):
    """disk_walls' coupled resistance written out in numpy (wall_table.coupled_resistance's docstring):
    each disk's table resistance inverted on the diagonal of the mobility, the Stokeslet and Blake's images
    between translations, each capped at 0.5 / (N - 1) of the geometric mean of the two disks' smallest
    translational mobilities; R its inverse. Also returns how many couplings the cap shortened."""
    n = len(radii)
    blocks = np.empty((n, 6, 6))
    wall_table.disk_resistance_table_many(radii, fluid.mu, frames, centres, fluid.params, blocks)
    mob = [np.linalg.inv(B) for B in blocks]
    soft = [np.linalg.eigvalsh(m[:3, :3]).min() for m in mob]
    walls = np.asarray(fluid.walls, dtype=float).reshape(-1, 4)
    wframes, offsets = stokes_walls.wall_frames(walls), walls[:, 3].copy()
    M = np.zeros((6 * n, 6 * n))
    capped = 0
    for i in range(n):
        M[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = (mob[i] + mob[i].T) / 2
        for j in range(i + 1, n):
            G = np.empty((3, 3))
            stokes_walls.image_kernel(centres[i], centres[j], wframes, offsets, G)
            d = centres[i] - centres[j]
            r = np.linalg.norm(d)
            G = (G + np.eye(3) / r + np.outer(d, d) / r**3) / (8 * np.pi * fluid.mu)
            limit = 0.5 / (n - 1) * np.sqrt(soft[i] * soft[j])
            if np.linalg.norm(G) > limit:
                G *= limit / np.linalg.norm(G)
                capped += 1
            M[6 * i : 6 * i + 3, 6 * j : 6 * j + 3] = G
            M[6 * j : 6 * j + 3, 6 * i : 6 * i + 3] = G.T
    return np.linalg.inv(M), capped


def test_the_coupled_resistance_is_its_definition_where_the_cap_bites_and_where_it_does_not():
    """The compiled coupled resistance (the translations' Schur complement, and the cap's exact mobility
    computed only where a cheap lower bound of it does not settle the cap) against its definition in
    numpy, on the swimmer at random poses from 0.1 a to 10 a off a wall and in a corner, and on pairs of
    disks close together in the film, where the cap shortens couplings."""
    rng = np.random.default_rng(5)
    sw = Swimmer()
    counts = {"capped": 0, "free": 0}
    for walls in (WALL, [[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, -12.0]]):
        fluid = DiskWalls(0.9, walls)
        for k in range(60):
            if k % 3 == 0:  # two disks side by side, just off the wall
                E = lie.quat_to_matrix(lie.rpy_to_quat(rng.uniform(-0.3, 0.3, 3)))
                frames = np.array([E, E])
                centres = np.array([[0.0, 0.0, 0.15], [rng.uniform(2.1, 3.0), 0.0, 0.15]])
                radii = np.ones(2)
            else:
                q = lie.rpy_to_quat(rng.uniform(-np.pi, np.pi, 3))
                Q = lie.quat_to_matrix(q)
                body = np.array([np.eye(3)] * 4)
                th = rng.uniform(-np.pi, np.pi, 4)
                for n in range(4):
                    resistance.disk_frame(th[n], body[n])
                frames = Q @ body
                offsets = sw.disk_positions(rng.uniform(-2.0, 5.0)) @ Q.T
                # lift the lowest rim to the wanted gap above the floor, 12 a inside the side wall
                rims = offsets[:, 2] - np.sqrt(np.maximum(0.0, 1.0 - frames[:, 2, 2] ** 2))
                centres = offsets + [0.0, 0.0, rng.uniform(0.1, 10.0) - rims.min()]
                radii = np.ones(4)
            exact, capped = reference_coupled(fluid, centres, frames, radii)
            counts["capped" if capped else "free"] += 1
            R = fluid.resistance(centres, frames, radii)
            assert np.abs(R - exact).max() < 1e-10 * np.abs(exact).max()
    assert counts["capped"] >= 20 and counts["free"] >= 20, counts
