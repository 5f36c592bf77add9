"""Walls: the near-wall hydrodynamic model (far-field limit, monotone growth), the analytic backend's
refusal, and the swimmer pushing into a wall in MuJoCo (symmetry, no penetration, no instability)."""

import dataclasses
import functools
import json
import math
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from quadroar_mj import analytic, cli, lie, scenario, walls
from quadroar_mj import scene as scene_lib
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.fluid import DiskWalls, FreeSpace, PlaneWalls
from quadroar_mj.fluids import plane_walls
from quadroar_mj.mj import build, names
from quadroar_mj.mj import regime as mjregime
from quadroar_mj.mj import run as mb
from quadroar_mj.regime import Regime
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
    factors = np.array([plane_walls.wall_factors(1.0, g) for g in np.geomspace(walls.GAP_FLOOR, 100, 200)])
    assert np.all(np.diff(factors, axis=0) <= 0) and np.all(factors >= 1)


def test_normal_factor_has_the_lubrication_limit():
    for gap in (1e-2, 3e-2):
        lam_perp = plane_walls.wall_factors(1.0, max(gap, walls.GAP_FLOOR))[1]
        assert lam_perp == pytest.approx(1.0 / max(gap, walls.GAP_FLOOR), rel=0.2)


def test_several_walls_add_their_corrections():
    free = FreeSpace(1.0).resistance(np.zeros((1, 3)), np.eye(3)[None], np.ones(1))[0]
    one = PlaneWalls(1.0, [[0, 0, 1, -2.0]]).resistance(np.zeros((1, 3)), np.eye(3)[None], np.ones(1))[0]
    two = PlaneWalls(1.0, [[0, 0, 1, -2.0], [0, 0, -1, -2.0]]).resistance(
        np.zeros((1, 3)), np.eye(3)[None], np.ones(1)
    )[0]
    np.testing.assert_allclose(two - free, 2 * (one - free), rtol=1e-12, atol=1e-12)


def analytic_run(name, periods=None, fluid="walls", steps_per_period=16):
    """A gallery wall scenario on the analytic solver, by default with the sphere-factor model (walls),
    whose behaviour these tests pin down, whatever the gallery's files name."""
    data = _scenario_dict(name, fluid)
    if periods:
        data["duration"] = {"periods": periods}
    scn = scenario.from_dict(data)
    t = scn.sample_times()
    kw = {"position": scn.position, "quaternion": scn.quaternion, "settings": analytic.Settings(steps_per_period)}
    fluid, walls = scn.fluid(), scn.scene.boundaries
    return scn, t, analytic.integrate(scn.swimmer, scn.program, t, fluid=fluid, boundaries=walls, **kw), kw


class FreeSpaceAtPose(FreeSpace):
    """Free space declared pose dependent, so that the analytic solver takes its Runge-Kutta path (a
    fluid without boundaries that is not pose dependent runs on the Magnus path)."""

    pose_dependent = True


@pytest.mark.parametrize("name", ["direct", "transverse", "yaw", "fig5a"])
def test_analytic_pose_dependent_path_equals_the_magnus_path_in_free_space(name):
    """The Runge-Kutta path (any fluid model, solved at the current pose) on free space reproduces the
    Magnus path, to the Runge-Kutta method's error at 32 steps per period."""
    scn = scenario.load(ROOT / "scenarios" / f"{name}.yaml")
    t = analytic.sample_times(scn.program, periods=10, samples_per_period=8)
    kw = {"position": scn.position, "quaternion": scn.quaternion}
    magnus = analytic.integrate(scn.swimmer, scn.program, t, **kw)
    rk = analytic.integrate(
        scn.swimmer, scn.program, t, fluid=FreeSpaceAtPose(scn.swimmer.mu), settings=analytic.Settings(32), **kw
    )
    tol = 1e-8 if name != "fig5a" else 1e-6
    assert np.abs(rk.position - magnus.position).max() < tol * scn.swimmer.length_scale
    assert lie.rotation_angle(rk.quaternion, magnus.quaternion).max() < tol


def test_analytic_far_walls_are_free_space():
    scn = scenario.load(ROOT / "scenarios" / "fig5a.yaml")
    t = analytic.sample_times(scn.program, periods=5, samples_per_period=8)
    free = analytic.integrate(scn.swimmer, scn.program, t, fluid=FreeSpaceAtPose(scn.swimmer.mu))
    far = analytic.integrate(scn.swimmer, scn.program, t, fluid=PlaneWalls(scn.swimmer.mu, [[0, 0, 1, -1e7]]))
    assert np.abs(far.position - free.position).max() < 1e-6 * scn.swimmer.length_scale


def test_analytic_head_on_approach_slows_down_and_stays_symmetric():
    scn, t, walls_run, kw = analytic_run("wall_headon", periods=16)
    free = analytic.integrate(scn.swimmer, scn.program, t, **kw)
    assert np.abs(walls_run.position[:, 1:]).max() < 1e-12  # no sideways drift
    assert lie.rotation_angle(walls_run.quaternion, scn.quaternion).max() < 1e-12  # no rotation
    slowdown = free.position[-1, 0] - walls_run.position[-1, 0]
    assert slowdown > 1.0  # the wall's drag holds it back by radii


@pytest.mark.parametrize(("name", "periods"), [("wall_headon", 16), ("wall_45", 14)])
def test_mujoco_near_wall_hydrodynamics_agree_with_the_analytic_solver(name, periods):
    """Before the contact skin is reached, MuJoCo's wall drag (native callback, inertia re-matched every
    step) reproduces the analytic solver's near-wall motion: the wall's effect on the path (1.9 and 0.9
    radii here) to within 2 %, and the path to 0.04 (the step error of the free-space run is similar)."""
    scn, t, an, kw = analytic_run(name, periods=periods)
    an_free = analytic.integrate(scn.swimmer, scn.program, t, **kw)
    regime, drag = scn.mujoco.regime, scn.mujoco.drag
    regime = dataclasses.replace(regime, extrapolate=True, steps_per_period=32)  # no contact yet: smooth
    mj = mjb.simulate(scn, t, regime=regime, drag=drag)
    mj_free = mjb.simulate(
        dataclasses.replace(scn, scene="free", fluid_model="free_space"), t, regime=regime, drag=drag
    )
    assert np.isinf(mj.extra["wall_gap"]).all()  # no contact: hydrodynamics only
    effect = np.abs(an.position - an_free.position).max()
    assert effect > 0.5
    assert np.abs((mj.position - mj_free.position) - (an.position - an_free.position)).max() < 0.02 * effect
    assert np.abs(mj.position - an.position).max() < 0.04


def test_mujoco_wall_drag_converges_to_the_analytic_one_sliding_along_a_wall():
    """Sliding along the wall the wall's effect is small (0.08): MuJoCo's error on it shrinks with the
    step, first order without extrapolation and below 10 % of it at 64 steps per period extrapolated."""
    scn, t, an, kw = analytic_run("wall_slide")
    an_free = analytic.integrate(scn.swimmer, scn.program, t, **kw)
    free_scn = dataclasses.replace(scn, scene="free", fluid_model="free_space")
    errors = []
    for steps, extrapolate in ((32, False), (64, False), (64, True)):
        regime = dataclasses.replace(scn.mujoco.regime, steps_per_period=steps, extrapolate=extrapolate)
        mj = mjb.simulate(scn, t, regime=regime, drag="native")
        mj_free = mjb.simulate(free_scn, t, regime=regime, drag="native")
        assert np.isinf(mj.extra["wall_gap"]).all()
        errors.append(np.abs((mj.position - mj_free.position) - (an.position - an_free.position)).max())
    effect = np.abs(an.position - an_free.position).max()
    assert errors[1] < 0.6 * errors[0] and errors[2] < 0.15 * effect, (errors, effect)


@pytest.mark.parametrize("fluid", ["walls", "free_space"])
def test_analytic_backend_stops_where_a_disk_reaches_a_wall(fluid, tmp_path, capsys):
    """No contact in the analytic solver: it never runs through a wall, with or without the wall
    hydrodynamics. The error carries the samples up to the contact; the CLI writes them, marks where it
    stopped in the metadata (and the npz's stopped_at), and says so in one line."""
    with pytest.raises(analytic.ContactError) as info:
        analytic_run("wall_headon", fluid=fluid)
    period = 2 * math.pi
    assert 14 * period < info.value.time < 25 * period
    partial = info.value.trajectory
    assert partial is not None and partial.t[-1] < info.value.time and np.isfinite(partial.position).all()
    scn = scenario.from_dict(_scenario_dict("wall_headon", fluid))
    assert partial.t[-1] > info.value.time - 2 * period / scn.samples_per_period  # up to the last sample
    path = tmp_path / "headon.yaml"
    path.write_text(yaml.safe_dump(_scenario_dict("wall_headon", fluid)))
    out = tmp_path / "o.npz"
    code = cli.main(["run", str(path), "--backend", "analytic", "--out", str(out)])
    err = capsys.readouterr().err
    lines = [line for line in err.strip().splitlines() if "reaches a wall" in line]
    assert code == 0 and len(lines) == 1 and "--backend mujoco" in lines[0]
    with np.load(out) as z:
        meta = json.loads(str(z["metadata"]))
        assert meta["stopped"]["time"] == pytest.approx(info.value.time) and z["stopped_at"] == meta["stopped"]["time"]
        np.testing.assert_allclose(z["position"], partial.position)


WALL_GALLERY = ("wall_headon", "wall_45", "wall_slide", "wall_orbit", "corner", "tank", "wall_stokes")


@pytest.mark.parametrize("name", WALL_GALLERY)
def test_every_wall_scenario_runs_with_the_plain_command(name, tmp_path, capsys):
    """Issue 12: `quadroar run FILE --out x.npz` without --backend takes the backend the scene needs (MuJoCo,
    with contact) and says so in one line (wall_stokes, Stokes near a wall, cut to 4 periods: it is slow)."""
    path = ROOT / "scenarios" / f"{name}.yaml"
    if name == "wall_stokes":
        data = yaml.safe_load(path.read_text())
        data["duration"] = {"periods": 4}
        path = tmp_path / path.name
        path.write_text(yaml.safe_dump(data))
    out = tmp_path / "x.npz"
    assert cli.main(["run", str(path), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "the MuJoCo backend (contact)" in err
    with np.load(out) as z:
        assert json.loads(str(z["metadata"]))["backend"] == "mujoco" and np.isfinite(z["position"]).all()


def test_clearance_is_the_rim_gap():
    fluid = PlaneWalls(1.0, [[0, 0, 1, 0.0]])  # the floor z = 0
    centres = np.array([[0, 0, 3.0], [0, 0, 3.0], [5, 5, 0.5]])
    broadside, edge_on = np.eye(3), frame_from([math.pi / 2, 0, 0])  # normal along z / in the floor's plane
    gaps = fluid.clearance(centres, np.array([broadside, edge_on, edge_on]), np.array([1.0, 1.0, 1.0]))
    np.testing.assert_allclose(gaps, [3.0, 2.0, -0.5], atol=1e-12)
    assert FreeSpace(1.0).clearance(centres, np.array([broadside] * 3), np.ones(3)) is None


def test_walls_are_read_from_the_scene():
    for name, count in (("wall", 1), ("tank", 6), ("corner", 2)):
        built = build.build(Swimmer(), None, timestep=0.05, drag="none", scene=name)
        planes = build.walls_of(built.model)
        assert planes.shape == (count, 4)
        np.testing.assert_allclose(np.linalg.norm(planes[:, :3], axis=1), 1)
        assert np.all(planes[:, 3] < 0)  # the origin is in the fluid: n . 0 > offset for every wall


def geom_clearance(m, d, swimmer_geoms, wall_geoms):
    """Smallest signed distance between the swimmer's collision geoms and the walls."""
    fromto = np.zeros(6)
    return min(mujoco.mj_geomDistance(m, d, g, w, 10.0, fromto) for g in swimmer_geoms for w in wall_geoms)


def test_pushing_head_on_into_a_wall_for_100_periods():
    scn = scenario.load(ROOT / "scenarios" / "wall_headon.yaml")
    regime, drag = scn.mujoco.regime, scn.mujoco.drag
    assert drag == "plugin" and not regime.extrapolate
    t = analytic.sample_times(scn.program, periods=100, samples_per_period=4)
    traj = mjb.simulate(scn, t, regime=regime, drag=drag)
    assert np.isfinite(traj.position).all() and np.isfinite(traj.quaternion).all()
    # symmetric: no sideways drift, no spurious rotation
    assert np.abs(traj.position[:, 1:]).max() < 1e-6
    assert lie.rotation_angle(traj.quaternion, scn.quaternion).max() < 1e-6
    # it reached the wall and stays out of it: no collision geom deeper than 1 % of a
    built = build.build(scn.swimmer, None, timestep=0.05, drag="none", scene="wall")
    m, d = built.model, mujoco.MjData(built.model)
    mine = [i for i in range(m.ngeom) if m.geom(i).name.endswith("_collision")]
    wall = [m.geom("wall").id]
    clearance = []
    for i in range(0, t.size, 4):
        names.set_pose(m, d, traj.position[i], traj.quaternion[i], traj.shape[i])
        mujoco.mj_forward(m, d)
        clearance.append(geom_clearance(m, d, mine, wall))
    assert min(clearance) > -0.01 * scn.swimmer.a
    assert min(clearance) < 0.5 * scn.swimmer.a  # it did get there


def test_native_and_python_wall_drag_agree():
    """The same path to round-off until the first contact. Contact is not smooth (a geom is in or out
    of the skin), so from there round-off can tip a contact by one step: a difference of the order of
    one step's contact impulse, measured 5e-5, bounded here by 1e-3."""
    scn = scenario.load(ROOT / "scenarios" / "wall_45.yaml")
    regime, _ = scn.mujoco.regime, scn.mujoco.drag
    t = analytic.sample_times(scn.program, periods=30, samples_per_period=4)
    native = mjb.simulate(scn, t, regime=regime, drag="native")
    python = mjb.simulate(scn, t, regime=regime, drag="callback")
    assert np.abs(native.position[:, 0]).max() > 13  # it reaches the wall
    free = np.arange(t.size) < np.argmax(np.isfinite(native.extra["wall_gap"]))  # before the first contact
    assert free.sum() > 50
    np.testing.assert_allclose(native.position[free], python.position[free], atol=1e-8)
    assert lie.rotation_angle(native.quaternion[free], python.quaternion[free]).max() < 1e-8
    np.testing.assert_allclose(native.position, python.position, atol=1e-3)
    assert lie.rotation_angle(native.quaternion, python.quaternion).max() < 1e-3


def test_native_wall_forces_equal_the_python_ones(native_vs_python):
    fluid = PlaneWalls(0.8, [[-1.0, 0.0, 0.0, -15.0], [0.0, 0.0, 1.0, -10.0]])
    shape = [0.5, 0.3, -0.4, 1.2, -1.1]
    assert native_vs_python(fluid, [11.0, 0.3, -7.0], shape, scene="corner", samples=10) < 1e-10


@pytest.mark.parametrize("model", ["walls", "disk_walls"])
def test_wall_run_has_no_mujoco_warnings(model):
    """100 periods pushing into the wall on the Python reference path (the native one is checked by
    the contact tests): no MuJoCo warning, and the walls are those of the scene file."""
    scn = scenario.load(ROOT / "scenarios" / "wall_headon.yaml").with_overrides({"fluid.model": model})
    regime, _ = scn.mujoco.regime, scn.mujoco.drag
    fluid = scn.fluid()
    assert isinstance(fluid, PlaneWalls if model == "walls" else DiskWalls) and fluid.walls.shape == (1, 4)
    t = analytic.sample_times(scn.program, periods=100, samples_per_period=1)
    traj = mjb.simulate(scn, t, regime=regime, drag="callback")
    assert traj.extra["contact_force"].max() > 0 and not traj.extra["mujoco_warnings"].any()


WALL_SCENARIOS = ["wall_headon", "wall_45", "wall_slide", "wall_orbit", "corner", "tank"]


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
    from quadroar_mj import rendering as render

    assert render.count_frames(out) == (8, (640, 480))


def contact_run(name, fluid, *, periods=None, steps_per_period=None, drag=None):
    """A gallery wall scenario with the given fluid model, sampled at every MuJoCo step."""
    data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    data["fluid"] = {"model": fluid}
    section = data.setdefault("mujoco", {})
    if steps_per_period:
        section["steps_per_period"] = steps_per_period
    if drag:
        section["drag"] = drag
    data["output"] = {"samples_per_period": section.get("steps_per_period", mb.WALL_STEPS_PER_PERIOD)}
    if periods:
        data["duration"] = {"periods": periods}
    scn = scenario.from_dict(data, source=f"{name} ({fluid})")
    t = scn.sample_times()
    return scn, t, mjb.simulate(scn, t)


def zigzag(position):
    """Per step, how much the centre zig-zags: sqrt(-D_k . D_k+1) for successive second differences D
    of opposite sign (0 otherwise). A kink (a sudden change of speed) gives one large D, and no zig-zag;
    contact chatter, switching on and off from step to step, gives a string of them."""
    D = position[2:] - 2 * position[1:-1] + position[:-2]
    return np.sqrt(np.maximum(0.0, -np.sum(D[1:] * D[:-1], axis=1)))


#: (scenario, fluid, periods: None for the whole program). The rosette's lobes first reach the wall
#: after 36 periods with the wall hydrodynamics, after 348 without.
CONTACT_CASES = [
    (name, fluid, None)
    for name in ("wall_headon", "wall_45", "corner", "tank")
    for fluid in ("walls", "disk_walls", "free_space")
] + [("wall_orbit", "walls", 60), ("wall_orbit", "free_space", 400)]


@pytest.mark.parametrize(("name", "fluid", "periods"), CONTACT_CASES)
def test_contact_holds_without_bounce_jitter_or_penetration(name, fluid, periods):
    """With and without the near-wall hydrodynamics: the swimmer meets the wall, never goes deeper than
    1 % of a into it (checked at every step, by the contact sensors), is never thrown off it faster than
    its own shape moves (no bounce), and does not chatter (no jitter); MuJoCo raises no warning."""
    scn, t, traj = contact_run(name, fluid, periods=periods)
    a = scn.swimmer.a
    assert np.isfinite(traj.position).all() and np.isfinite(traj.quaternion).all()
    assert not traj.extra["mujoco_warnings"].any()
    gap = traj.extra["wall_gap"]
    assert gap.min() > -0.01 * a  # no penetration
    assert gap.min() < 0.25 * a and traj.extra["contact_force"].max() > 0  # it did meet the wall
    # no bounce: the centre is never faster than twice the fastest point of the shape relative to it
    _, rates = scn.program.shape(0.5 * (t[1:] + t[:-1]))
    shape_speed = np.max(np.abs(rates[:, 0]) + a * np.abs(rates[:, 1:]).max(axis=1))
    speed = np.linalg.norm(np.diff(traj.position, axis=0), axis=1) / np.diff(t)
    assert speed.max() < 2.0 * shape_speed
    # no jitter: hard frictional contact chattered here at 0.13 a (99th percentile); now under 0.06 a
    assert np.percentile(zigzag(traj.position), 99) < 0.1 * a


@pytest.mark.parametrize(("name", "fluid"), [("tank", "disk_walls"), ("corner", "walls"), ("wall_45", "free_space")])
def test_wall_contact_pairs_give_the_runs_of_mujocos_search(name, fluid, monkeypatch):
    """The wall contacts as contact pairs (build._wall_pairs) are the contacts MuJoCo's own search finds:
    every sample and every step's contact record the same, bit for bit, pressed into walls and edges."""
    scn, t, paired = contact_run(name, fluid, periods=30)
    model = mb.prepare(scn.swimmer, scn.program, t[:3], regime=scn.mujoco.regime, scene=scn.scene).built.model
    assert model.npair == 7 * len(scn.scene.walls) and not model.geom_contype.any()
    assert paired.extra["contact_force"].max() > 0  # it met the walls
    monkeypatch.setattr(build, "build", functools.partial(build.build, pairs=False))
    searched = mjb.simulate(scn, t)
    for key in ("position", "quaternion", "shape"):
        np.testing.assert_array_equal(getattr(paired, key), getattr(searched, key))
    for key in ("wall_gap", "contact_force"):
        np.testing.assert_array_equal(paired.extra[key], searched.extra[key])


@pytest.mark.parametrize("pairs", [True, False])
def test_set_timestep_sets_the_servo_armature_and_the_wall_contacts_time_constant(pairs, monkeypatch):
    """set_timestep writes through views found once: the servo dofs' armature kv dt (the others
    untouched) and every wall contact's time constant, max(the scene's, contact_timeconst), on the contact
    pairs or on the wall geoms; a wall with a time constant of its own keeps it where it is longer."""
    sw = Swimmer()
    slow = 0.5  # one wall's own time constant, longer than contact_timeconst's at these steps
    original = build._set_contacts

    def one_slow_wall(spec, *args):
        original(spec, *args)
        spec.geom("wall_z-").solref[0] = slow

    monkeypatch.setattr(build, "_set_contacts", one_slow_wall)
    built = build.build(sw, FreeSpace(sw.mu), timestep=0.02, scene="tank", pairs=pairs, contact_step=0.05)
    m = built.model
    assert built.wall_pairs == pairs
    servo_dofs = m.jnt_dofadr[m.actuator_trnid[built.servo_ids, 0]]
    kv = -m.actuator_biasprm[built.servo_ids, 2] * m.actuator_gear[built.servo_ids, 0] ** 2
    others = np.setdiff1d(np.arange(m.nv), servo_dofs)
    before = m.dof_armature[others].copy()
    for dt in (0.01, 0.003):
        build.set_timestep(built, dt)
        assert m.opt.timestep == dt
        np.testing.assert_array_equal(m.dof_armature[servo_dofs], kv * dt)
        np.testing.assert_array_equal(m.dof_armature[others], before)
        expected = build.contact_timeconst(dt, 0.05)
        if pairs:
            names = [m.geom(int(g)).name for g in m.pair_geom1]
            got = m.pair_solref[:, 0]
        else:
            names = [m.geom(int(g)).name for g in built.wall_geoms]
            got = m.geom_solref[built.wall_geoms, 0]
        for name, value in zip(names, got, strict=True):
            assert value == (max(slow, expected) if name == "wall_z-" else max(0.02, expected)), name


def test_wall_contact_pairs_are_made_only_where_they_are_all_the_contacts():
    """Where the search could find another contact (a geom of the scene's own that collides, a wall that
    does not outrank the swimmer), the spec is left to MuJoCo's search, untouched."""
    regime = Regime()

    def spec_of(edit=None):
        spec = scene_lib.Scene("tank").spec()
        build._set_geometry(spec, Swimmer(), regime)
        build._set_contacts(spec, Swimmer(), regime)
        if edit:
            edit(spec)
        return spec

    spec = spec_of()
    assert build._wall_pairs(spec) and len(spec.pairs) == 6 * 7
    assert not any(g.contype or g.conaffinity for g in spec.geoms)
    pair = next(p for p in spec.pairs if (p.geomname1, p.geomname2) == ("wall_x+", "D1_collision"))
    assert pair.condim == 1 and pair.margin == regime.contact_margin * Swimmer().a

    def obstacle(spec):
        spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[1, 1, 1], pos=[0, 0, -10], conaffinity=2)

    def low_wall(spec):
        spec.geom("wall_z-").priority = 0

    def walls_meet_nothing(spec):
        for g in spec.geoms:
            if g.name.startswith("wall"):
                g.conaffinity = 1

    for edit in (obstacle, low_wall, walls_meet_nothing):
        spec = spec_of(edit)
        colliding = [(g.name, g.contype, g.conaffinity) for g in spec.geoms]
        assert not build._wall_pairs(spec), edit.__name__
        assert len(spec.pairs) == 0 and [(g.name, g.contype, g.conaffinity) for g in spec.geoms] == colliding


@pytest.mark.parametrize("fluid", ["walls", "free_space"])
@pytest.mark.parametrize("name", ["wall_headon", "wall_45"])
def test_contact_converges_as_the_step_shrinks(name, fluid):
    """The contact is resolved, not an artefact of the step: halving it moves the path by less than a
    tenth of a radius over the whole run (a swimmer launched off the wall, as when the constraint solver
    did not see the servo damping, was off by 100 radii). disk_walls converges too, from farther off: the
    next test."""
    _, t, coarse = contact_run(name, fluid, steps_per_period=32)
    fine = mjb.simulate(scenario.from_dict({**_scenario_dict(name, fluid), "mujoco": {"steps_per_period": 64}}), t)
    assert np.abs(fine.position - coarse.position).max() < 0.1
    assert np.abs(fine.position[:, 0]).max() > 13  # both reached the wall


@pytest.mark.parametrize("fluid", ["walls", "disk_walls"])
def test_the_rest_distance_is_no_longer_the_steps_and_the_path_converges_to_first_order(fluid):
    """The contact time constant goes as sqrt(dt) (mj.build.contact_timeconst), so that the contact force is
    the same function of the penetration at every step from 32 a period: pressed against the wall at 45
    degrees the swimmer rests as far from it at 32 as at 256 steps a period (measured: within 0.011 a with
    walls, 0.006 a with disk_walls; with a time constant of 2 dt it rested at 0.131 a at 32 steps and
    0.163 a at 256), and the path converges to first order as the step halves (walls: 0.027, 0.010, 0.005
    a between 32-64, 64-128 and 128-256 steps; disk_walls 0.098, 0.049, 0.027; it stayed at 0.23-0.27 a)."""
    runs = [contact_run("wall_45", fluid, steps_per_period=n)[2] for n in (32, 64, 128, 256)]
    rest = [run.extra["wall_gap"].min() for run in runs]
    assert max(rest) - min(rest) < 0.02, rest
    t = runs[0].t
    paths = [np.array([np.interp(t, run.t, run.position[:, i]) for i in range(3)]).T for run in runs]
    moves = [np.abs(paths[k + 1] - paths[k]).max() for k in range(3)]
    assert moves[1] < 0.7 * moves[0] and moves[2] < 0.7 * moves[1] and moves[2] < 0.05, moves


def _scenario_dict(name, fluid):
    data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    data["fluid"] = {"model": fluid}
    return data


def test_actuator_drag_is_refused_in_wall_scenes(tmp_path, capsys):
    data = _scenario_dict("wall_headon", "free_space")
    data["mujoco"] = {"drag": "actuators"}
    path = tmp_path / "actuators.yaml"
    path.write_text(yaml.safe_dump(data))
    code = cli.main(["run", str(path), "--backend", "mujoco", "--out", str(tmp_path / "o.npz")])
    err = capsys.readouterr().err
    assert code == 2 and "mujoco.drag" in err and "contact solver" in err
    assert not (tmp_path / "o.npz").exists()


def test_a_step_longer_than_the_contact_skin_warns():
    data = _scenario_dict("wall_headon", "walls")
    data["mujoco"] = {"steps_per_period": 32, "contact_margin": 0.1}
    scn = scenario.from_dict(data)
    t = analytic.sample_times(scn.program, periods=1, samples_per_period=4)
    with pytest.warns(mjregime.RegimeWarning, match="contact margin"):
        mjb.simulate(scn, t)
    with warnings.catch_warnings():
        warnings.simplefilter("error", mjregime.RegimeWarning)
        mjb.simulate(scenario.load(ROOT / "scenarios" / "wall_headon.yaml"), t)  # the gallery's skin is enough


def test_contact_diagnostics_reach_the_npz_and_the_log(tmp_path, capsys):
    out = tmp_path / "headon.npz"
    code = cli.main(["run", str(ROOT / "scenarios" / "wall_headon.yaml"), "--backend", "mujoco", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 0, err
    with np.load(out) as z:
        assert z["wall_gap"].shape == z["t"].shape == z["contact_force"].shape
        assert np.isinf(z["wall_gap"][0]) and 0 < z["wall_gap"].min() < 0.25
        assert z["contact_force"].max() > 0 and not z["mujoco_warnings"].any()
    assert "closest approach" in err and "PENETRATION" not in err


def test_mujoco_warnings_are_reported(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warnings to MUJOCO_LOG.TXT in the working directory
    scn = scenario.load(ROOT / "scenarios" / "direct.yaml")
    t = analytic.sample_times(scn.program, periods=1, samples_per_period=4)
    run = mb.prepare(scn.swimmer, scn.program, t)
    run.built.model.body_mass[:] = 1e-300  # no inertia at all: the explicit step blows up
    with pytest.warns(mjregime.RegimeWarning, match="MuJoCo warned"):
        traj = mb.run_trajectory(run, scn.program, t)
    assert traj.extra["mujoco_warnings"].any()


maneuver_steps = st.lists(
    st.fixed_dictionaries(
        {
            "maneuver": st.sampled_from(["direct", "transverse", "yaw", "roll"]),
            "cycles": st.integers(4, 16),
            "stroke": st.floats(1.5, 4.0),
            "reverse": st.booleans(),
        }
    ),
    min_size=2,
    max_size=3,
)


@settings(max_examples=12, deadline=None)
@given(
    steps=maneuver_steps,
    rpy=st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3),
    position=st.lists(st.floats(-7.0, 7.0), min_size=3, max_size=3),
    fluid=st.sampled_from(["walls", "disk_walls", "free_space"]),
)
def test_random_strokes_in_the_tank_stay_out_of_the_walls(steps, rpy, position, fluid):
    """Any maneuvers from any pose in the closed tank: every contact stays clean (no penetration, no
    bounce, no chatter, no MuJoCo warning), as on the gallery's curated cases."""
    data = {
        "scene": "tank",
        "fluid": {"model": fluid},
        "initial": {"position": position, "rpy": rpy},
        "program": {"kind": "maneuvers", "nu_s": 1.0, "nu_disk": 1.0, "steps": steps},
        "output": {"samples_per_period": mb.WALL_STEPS_PER_PERIOD},
    }
    scn = scenario.from_dict(data)
    t = scn.sample_times()
    traj = mjb.simulate(scn, t)
    a = scn.swimmer.a
    assert np.isfinite(traj.position).all() and not traj.extra["mujoco_warnings"].any()
    assert traj.extra["wall_gap"].min() > -0.01 * a
    _, rates = scn.program.shape(0.5 * (t[1:] + t[:-1]))
    shape_speed = np.max(np.abs(rates[:, 0]) + a * np.abs(rates[:, 1:]).max(axis=1))
    assert (np.linalg.norm(np.diff(traj.position, axis=0), axis=1) / np.diff(t)).max() < 2.0 * shape_speed
    assert np.percentile(zigzag(traj.position), 99) < 0.1 * a


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), diagonal=st.booleans())
def test_the_closed_form_eigenvalues_are_numpys(seed, diagonal):
    """sym3_largest (the cap of disk_walls uses it every step) against numpy's eigenvalues, on symmetric
    matrices, diagonal ones included."""
    rng = np.random.default_rng(seed)
    if diagonal:
        A = np.diag(rng.uniform(0.1, 10.0, 3))
    else:
        B = rng.normal(size=(3, 3))
        A = B @ B.T + 0.01 * np.eye(3)
    ev = np.linalg.eigvalsh(A)
    scale = np.abs(ev).max()
    assert abs(walls.sym3_largest(A) - ev[-1]) < 1e-12 * scale


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), double_below=st.booleans())
def test_the_closed_form_eigenvalues_near_a_double_one(seed, double_below):
    """An axisymmetric block (two equal eigenvalues, as a free disk's translational resistance) turned at
    random: the closed form's angle is ill-conditioned there and it keeps about half the digits (measured
    8e-9 of the largest eigenvalue at worst), which the cap needs no more than."""
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(0.1, 10.0, 2)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    A = Q @ np.diag([a, a, b] if double_below else [b, a, a]) @ Q.T
    A = 0.5 * (A + A.T)
    ev = np.linalg.eigvalsh(A)
    scale = np.abs(ev).max()
    assert abs(walls.sym3_largest(A) - ev[-1]) < 1e-7 * scale
