"""Walls: the near-wall hydrodynamic model (far-field limit, monotone growth), the analytic backend's
refusal, and the swimmer pushing into a wall in MuJoCo (symmetry, no penetration, no instability)."""

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadroar_mj import analytic, cli, lie, mjfluid, model, scenario, walls
from quadroar_mj import mujoco_backend as mb
from quadroar_mj.fluid import FreeSpace, PlaneWalls
from quadroar_mj.swimmer import Swimmer

ROOT = Path(__file__).resolve().parent.parent
WALL = [[0.0, 0.0, 1.0, 0.0]]  # the plane z = 0, fluid above


def frame_from(angles):
    q = lie.rpy_to_quat(np.asarray(angles))
    return lie.quat_to_matrix(q)


def resistance_at(height, angles, a=1.0, fluid=None):
    fluid = fluid or PlaneWalls(1.3, WALL)
    return fluid.resistance(np.array([[0.3, -0.2, height]]), frame_from(angles)[None], np.array([a]))[0]


orientations = st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3)


@settings(max_examples=60, deadline=None)
@given(angles=orientations, a=st.floats(0.2, 3.0))
def test_far_from_the_wall_it_is_free_space(angles, a):
    free = FreeSpace(1.3).resistance(np.zeros((1, 3)), frame_from(angles)[None], np.array([a]))[0]
    far = resistance_at(1e7 * a, angles, a)
    assert np.abs(far - free).max() <= 1e-6 * np.abs(free).max()
    # and the correction decays like a / h, the first-order (Stokeslet image) decay
    r1 = np.abs(resistance_at(100 * a, angles, a) - free).max()
    r2 = np.abs(resistance_at(1000 * a, angles, a) - free).max()
    assert 8 < r1 / r2 < 12


@settings(max_examples=60, deadline=None)
@given(angles=orientations)
def test_the_correction_grows_monotonically_as_the_gap_shrinks(angles):
    heights = np.geomspace(1.06, 40.0, 40)  # rim gap from ~0.06 a (just above the floor) outwards
    previous = None
    for h in heights[::-1]:
        R = resistance_at(h, angles)
        np.testing.assert_allclose(R, R.T, atol=1e-12 * np.abs(R).max())
        assert np.linalg.eigvalsh(R).min() > 0
        if previous is not None:
            assert np.linalg.eigvalsh(R - previous).min() >= -1e-12 * np.abs(R).max()  # grows in every direction
        previous = R
    factors = np.array([walls.wall_factors(1.0, g) for g in np.geomspace(walls.GAP_FLOOR, 100, 200)])
    assert np.all(np.diff(factors, axis=0) <= 0) and np.all(factors >= 1)


def test_normal_factor_has_the_lubrication_limit():
    for gap in (1e-2, 3e-2):
        lam_perp = walls.wall_factors(1.0, max(gap, walls.GAP_FLOOR))[1]
        assert lam_perp == pytest.approx(1.0 / max(gap, walls.GAP_FLOOR), rel=0.2)


def test_several_walls_add_their_corrections():
    free = FreeSpace(1.0).resistance(np.zeros((1, 3)), np.eye(3)[None], np.ones(1))[0]
    one = PlaneWalls(1.0, [[0, 0, 1, -2.0]]).resistance(np.zeros((1, 3)), np.eye(3)[None], np.ones(1))[0]
    two = PlaneWalls(1.0, [[0, 0, 1, -2.0], [0, 0, -1, -2.0]]).resistance(
        np.zeros((1, 3)), np.eye(3)[None], np.ones(1)
    )[0]
    np.testing.assert_allclose(two - free, 2 * (one - free), rtol=1e-12, atol=1e-12)


def test_analytic_backend_refuses_walls(tmp_path, capsys):
    code = cli.main(["run", str(ROOT / "scenarios" / "wall_headon.yaml"), "--out", str(tmp_path / "o.npz")])
    err = capsys.readouterr().err
    assert code == 2 and "--backend mujoco" in err and "walls" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.npz").exists()


def test_walls_are_read_from_the_scene():
    for name, count in (("wall", 1), ("tank", 6), ("corner", 2)):
        built = model.build(Swimmer(), None, timestep=0.05, drag="none", scene=name)
        planes = model.walls_of(built.model)
        assert planes.shape == (count, 4)
        np.testing.assert_allclose(np.linalg.norm(planes[:, :3], axis=1), 1)
        assert np.all(planes[:, 3] < 0)  # the origin is in the fluid: n . 0 > offset for every wall


def geom_clearance(m, d, swimmer_geoms, wall_geoms):
    """Smallest signed distance between the swimmer's collision geoms and the walls."""
    fromto = np.zeros(6)
    return min(mujoco.mj_geomDistance(m, d, g, w, 10.0, fromto) for g in swimmer_geoms for w in wall_geoms)


def test_pushing_head_on_into_a_wall_for_100_periods():
    scn = scenario.load(ROOT / "scenarios" / "wall_headon.yaml")
    regime, drag = mb.settings_from(scn)
    assert drag == "native" and not regime.extrapolate
    t = analytic.sample_times(scn.program, periods=100, samples_per_period=4)
    traj = mb.simulate(scn, t, settings=(regime, drag))
    assert np.isfinite(traj.position).all() and np.isfinite(traj.quaternion).all()
    # symmetric: no sideways drift, no spurious rotation
    assert np.abs(traj.position[:, 1:]).max() < 1e-6
    assert lie.rotation_angle(traj.quaternion, scn.quaternion).max() < 1e-6
    # it reached the wall and stays out of it: no collision geom deeper than 1 % of a
    built = model.build(scn.swimmer, None, timestep=0.05, drag="none", scene="wall")
    m, d = built.model, mujoco.MjData(built.model)
    mine = [i for i in range(m.ngeom) if m.geom(i).name.endswith("_collision")]
    wall = [m.geom("wall").id]
    clearance = []
    for i in range(0, t.size, 4):
        model.set_pose(m, d, traj.position[i], traj.quaternion[i], traj.shape[i])
        mujoco.mj_forward(m, d)
        clearance.append(geom_clearance(m, d, mine, wall))
    assert min(clearance) > -0.01 * scn.swimmer.a
    assert min(clearance) < 0.5 * scn.swimmer.a  # it did get there


def test_native_and_python_wall_drag_agree():
    scn = scenario.load(ROOT / "scenarios" / "wall_45.yaml")
    regime, _ = mb.settings_from(scn)
    t = analytic.sample_times(scn.program, periods=30, samples_per_period=4)
    native = mb.simulate(scn, t, settings=(regime, "native"))
    python = mb.simulate(scn, t, settings=(regime, "callback"))
    assert np.abs(native.position[:, 0]).max() > 13  # it reaches the wall
    np.testing.assert_allclose(native.position, python.position, atol=1e-8)
    assert lie.rotation_angle(native.quaternion, python.quaternion).max() < 1e-8


def test_native_wall_forces_equal_the_python_ones():
    fluid = PlaneWalls(0.8, [[-1.0, 0.0, 0.0, -15.0], [0.0, 0.0, 1.0, -10.0]])
    built = model.build(Swimmer(), fluid, timestep=0.05, drag="native", scene="corner")
    m = built.model
    rng = np.random.default_rng(3)
    for _ in range(10):
        qvel = rng.normal(size=m.nv)
        forces = []
        for drag in (mjfluid.NativeDrag, mjfluid.PassiveDrag):
            d = mujoco.MjData(m)
            model.set_pose(m, d, [11.0, 0.3, -7.0], [1, 0, 0, 0], [0.5, 0.3, -0.4, 1.2, -1.1])
            d.qvel[:] = qvel
            with drag(m, fluid):
                mujoco.mj_forward(m, d)
            forces.append(d.qfrc_passive.copy())
        scale = np.abs(forces[1]).max()
        assert scale > 0 and np.abs(forces[0] - forces[1]).max() < 1e-10 * scale


def test_wall_run_has_no_mujoco_warnings():
    scn = scenario.load(ROOT / "scenarios" / "wall_headon.yaml")
    regime, drag = mb.settings_from(scn)
    t = analytic.sample_times(scn.program, periods=100, samples_per_period=1)
    fluid = mb.scenario_fluid(scn)
    assert isinstance(fluid, PlaneWalls) and fluid.walls.shape == (1, 4)
    run = mb.prepare(
        scn.swimmer,
        scn.program,
        t,
        regime=regime,
        fluid=fluid,
        drag=drag,
        position=scn.position,
        quaternion=scn.quaternion,
        scene="wall",
    )
    m = run.built.model
    data = mujoco.MjData(m)
    state = mb._initial_state(run.built, scn.program, 0.0, scn.position, scn.quaternion)
    ctrl = mb._controls(run, scn.program, 0.0, int(mb.substeps(run, t).sum()), run.built.timestep)
    mb._step_python(m, data, state, ctrl, model.drag_callback(run.built, fluid), rematch=run)
    assert not any(w.number for w in data.warning), [w.number for w in data.warning]


WALL_SCENARIOS = ["wall_headon", "wall_45", "wall_slide", "wall_orbit", "corner"]


@pytest.mark.parametrize("name", WALL_SCENARIOS)
def test_wall_scenarios_render(name, tmp_path, capsys):
    out = tmp_path / f"{name}.mp4"
    code = cli.main(
        [
            "render",
            str(ROOT / "scenarios" / f"{name}.yaml"),
            "-o",
            str(out),
            "--camera",
            "fixed",
            "--speed",
            "4",
            "--max-frames",
            "8",
            "-q",
        ]
    )
    assert code == 0, capsys.readouterr().err
    from quadroar_mj import render

    assert render.count_frames(out) == (8, (640, 480))


def test_contact_without_wall_hydrodynamics_warns(tmp_path):
    data = (
        (ROOT / "scenarios" / "wall_headon.yaml")
        .read_text()
        .replace("fluid: {model: walls}", "fluid: {model: free_space}")
    )
    path = tmp_path / "contact_only.yaml"
    path.write_text(data)
    scn = scenario.load(path)
    t = analytic.sample_times(scn.program, periods=1, samples_per_period=4)
    with pytest.warns(model.RegimeWarning, match="not robust"):
        mb.simulate(scn, t)
