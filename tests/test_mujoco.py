"""The MuJoCo model and its fluid: model files, both drag paths, the callback's isolation, and agreement
with the analytic solver (closed forms to 0.5 %, the paper's orbits to 1 % of their size)."""

import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from quadroar_mj import analytic, cli, lie, paper, resistance
from quadroar_mj import regime as settings
from quadroar_mj.fluid import FreeSpace
from quadroar_mj.mj import build
from quadroar_mj.mj import drag as mjfluid
from quadroar_mj.mj import regime as mjregime
from quadroar_mj.mj import run as mb
from quadroar_mj.programs import Continuous, PiecewiseLinear
from quadroar_mj.swimmer import Swimmer

ROOT = Path(__file__).resolve().parent.parent
PAPER = Swimmer()


def assert_no_warnings(data):
    counts = {mujoco.mjtWarning(i).name: data.warning[i].number for i in range(len(data.warning))}
    assert not any(counts.values()), counts


@pytest.mark.parametrize("path", sorted((ROOT / "models").glob("*.xml")), ids=lambda p: p.name)
def test_every_model_file_compiles_and_steps_without_warnings(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    d.ctrl[:] = 0.3
    for _ in range(200):
        mujoco.mj_step(m, d)
    assert np.isfinite(d.qpos).all()
    assert_no_warnings(d)


#: What the viewer file must agree on with the sources, compiled (MuJoCo's XML writer changes its text
#: from version to version; the model it describes must not).
VIEWER_FIELDS = (
    "body_pos",
    "body_quat",
    "body_mass",
    "body_inertia",
    "geom_type",
    "geom_size",
    "geom_pos",
    "geom_quat",
    "site_pos",
    "site_size",
    "jnt_type",
    "jnt_range",
    "actuator_gainprm",
    "actuator_biasprm",
    "actuator_gear",
    "actuator_trnid",
    "dof_armature",
    "dof_damping",
)


def test_viewer_file_is_generated_from_the_sources():
    stale = "models/quadroar_free_space.xml is stale: run python -m quadroar_mj.mj.build"
    file = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "quadroar_free_space.xml"))
    generated = mujoco.MjModel.from_xml_string(build.viewer_xml())
    for field in VIEWER_FIELDS:
        np.testing.assert_allclose(
            getattr(file, field), getattr(generated, field), rtol=1e-9, atol=1e-12, err_msg=f"{stale} ({field})"
        )
    assert file.opt.timestep == pytest.approx(generated.opt.timestep, rel=1e-12), stale
    names = [[m.names[a:].split(b"\0", 1)[0] for a in m.name_geomadr] for m in (file, generated)]
    assert names[0] == names[1], stale


def test_viewer_file_has_the_drag():
    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "quadroar_free_space.xml"))
    names = [m.actuator(i).name for i in range(m.nu)]
    assert sum(n.endswith(tuple(mjfluid.DRAG_AXES)) for n in names) == 24
    d = mujoco.MjData(m)
    d.qvel[2] = 1.0  # the whole swimmer moving along x3 is resisted by the four disks broadside
    mujoco.mj_forward(m, d)
    assert d.qfrc_actuator[2] == pytest.approx(-4 * 16.0, rel=1e-9)


@pytest.mark.parametrize("sw", [PAPER, Swimmer(a=0.5, b=3.0, l=7.0, mu=2.0), Swimmer(a=2.0, b=4.5, l=3.0)])
def test_geometry_comes_from_the_swimmer(sw):
    built = build.build(sw, FreeSpace(sw.mu), timestep=0.05)
    m = built.model
    d = mujoco.MjData(m)
    d.qpos[built.shape_qpos] = [0.4, 0.4, 0.3, -0.2, 1.0, 2.0]
    mujoco.mj_forward(m, d)
    disks = mjfluid.find_disks(m)
    assert disks.names == ("D1", "D2", "D3", "D4")
    np.testing.assert_allclose(d.site_xpos[disks.site_ids], sw.disk_positions(0.4), atol=1e-12)
    np.testing.assert_allclose(disks.radii, sw.a)
    for n, th in enumerate([0.3, -0.2, 1.0, 2.0]):
        normal = d.site_xmat[disks.site_ids[n]].reshape(3, 3)[:, 2]
        np.testing.assert_allclose(normal, [math.sin(th), 0, math.cos(th)], atol=1e-12)
    np.testing.assert_allclose(m.jnt_range[m.joint("body_slide_front").id], [sw.stroke_min, sw.stroke_max])


@pytest.mark.parametrize("scene", ["free", "tank"])
def test_simulation_models_go_without_textures_and_step_the_same(scene):
    """prepare's models drop the scene's textures (seen only in pictures, most of a compile's time): the
    same bodies, geoms and materials' colours, and a step of the textured model gives the same state."""
    textured = build.build(PAPER, FreeSpace(1.0), timestep=0.05, scene=scene)
    bare = build.build(PAPER, FreeSpace(1.0), timestep=0.05, scene=scene, textures=False)
    assert textured.model.ntex > 0 and bare.model.ntex == 0
    assert (bare.model.nbody, bare.model.ngeom, bare.model.nmat) == (
        textured.model.nbody,
        textured.model.ngeom,
        textured.model.nmat,
    )
    np.testing.assert_array_equal(bare.model.mat_rgba, textured.model.mat_rgba)
    states = []
    for built in (textured, bare):
        d = random_state(built.model, built, np.random.default_rng(3))
        with mjfluid.drag_callback(built, FreeSpace(1.0)):
            for _ in range(5):
                mujoco.mj_step(built.model, d)
        states.append(np.concatenate([d.qpos, d.qvel]))
    np.testing.assert_array_equal(states[0], states[1])
    t = np.linspace(0.0, 1.0, 3)
    run = mb.prepare(PAPER, PiecewiseLinear((0.0, 1.0), ((0.0,) * 5, (0.1,) * 5)), t, scene=scene)
    assert run.built.model.ntex == 0


def random_state(m, built, rng):
    d = mujoco.MjData(m)
    q = rng.normal(size=4)
    d.qpos[:3] = rng.normal(size=3) * 5
    d.qpos[3:7] = q / np.linalg.norm(q)
    d.qpos[built.shape_qpos] = np.concatenate([[rng.uniform(-1, 3)] * 2, rng.uniform(-3, 3, 4)])
    d.qvel[:] = rng.normal(size=m.nv)
    return d


def test_callback_and_actuators_give_the_same_forces():
    fluid = FreeSpace(1.7)
    sw = Swimmer(a=0.8, mu=1.7)
    fast = build.build(sw, fluid, timestep=0.05, drag="actuators")
    ref = build.build(sw, fluid, timestep=0.05, drag="callback")
    drag_ids = [fast.model.actuator(n).id for n in fast.drag_actuators]
    rng = np.random.default_rng(7)
    worst = 0.0
    with mjfluid.PassiveDrag(ref.model, fluid):
        for _ in range(20):
            state = rng.bit_generator.state
            d_fast = random_state(fast.model, fast, rng)
            rng.bit_generator.state = state
            d_ref = random_state(ref.model, ref, rng)
            mujoco.mj_forward(fast.model, d_fast)
            mujoco.mj_forward(ref.model, d_ref)
            moment = np.zeros((fast.model.nu, fast.model.nv))
            mujoco.mju_sparse2dense(
                moment, d_fast.actuator_moment, d_fast.moment_rownnz, d_fast.moment_rowadr, d_fast.moment_colind
            )
            qfrc_drag = moment[drag_ids].T @ d_fast.actuator_force[drag_ids]
            scale = np.abs(d_ref.qfrc_passive).max()
            worst = max(worst, np.abs(qfrc_drag - d_ref.qfrc_passive).max() / scale)
    assert worst < 1e-10


def test_drag_matrix_is_the_grand_resistance():
    """On the free joint, the fluid's damping in world components is the paper's 6x6 A (shape at rest)."""
    built = build.build(PAPER, FreeSpace(1.0), timestep=0.05)
    m = built.model
    d = mujoco.MjData(m)
    shape = np.array([0.7, 0.3, -1.1, 2.0, 0.4])
    d.qpos[built.shape_qpos] = shape[mb.SERVO_SHAPE]
    mujoco.mj_forward(m, d)
    C = mjregime.drag_matrix(m, d, FreeSpace(1.0))
    A, _ = resistance.grand_resistance(PAPER, shape)
    # MuJoCo's free joint: linear velocity in world (= body here), angular in the body frame.
    np.testing.assert_allclose(C[:6, :6], A, rtol=1e-12, atol=1e-12 * np.abs(A).max())


@pytest.mark.parametrize("kind", [mjfluid.PassiveDrag, mjfluid.NativeDrag])
def test_drag_callbacks_are_per_model_and_restore_the_previous_callback(kind):
    fluid = FreeSpace(1.0)
    a = build.build(PAPER, fluid, timestep=0.05, drag="callback").model
    b = build.build(PAPER, fluid, timestep=0.05, drag="callback").model
    calls = []

    def foreign(m, d):
        calls.append(m._address)

    mujoco.set_mjcb_passive(foreign)
    try:
        da, db = mujoco.MjData(a), mujoco.MjData(b)
        da.qvel[2] = db.qvel[2] = 1.0
        with kind(a, fluid):
            mujoco.mj_forward(a, da)
            mujoco.mj_forward(b, db)
            assert mujoco.get_mjcb_passive() is not foreign
        assert da.qfrc_passive[2] == pytest.approx(-64.0, rel=1e-12)
        assert db.qfrc_passive[2] == 0.0  # b is not dragged by a's fluid ...
        assert calls == [b._address]  # ... and still reaches the callback installed before
        assert mujoco.get_mjcb_passive() is foreign
        with pytest.raises(RuntimeError):
            with kind(a, fluid), mjfluid.PassiveDrag(a, fluid):
                pass
        assert mujoco.get_mjcb_passive() is foreign
    finally:
        mujoco.set_mjcb_passive(None)


def test_native_and_python_drag_side_by_side():
    """Two models in one process, one on each callback path, a third with none: each sees only its own."""
    fluid = FreeSpace(1.0)
    models = [build.build(PAPER, fluid, timestep=0.05, drag="callback").model for _ in range(3)]
    datas = [mujoco.MjData(m) for m in models]
    for d in datas:
        d.qvel[2] = 1.0
    assert mujoco.get_mjcb_passive() is None
    with mjfluid.NativeDrag(models[0], fluid), mjfluid.PassiveDrag(models[1], fluid):
        for m, d in zip(models, datas, strict=True):
            mujoco.mj_forward(m, d)
    assert mujoco.get_mjcb_passive() is None
    assert datas[0].qfrc_passive[2] == pytest.approx(-64.0, rel=1e-12)
    assert datas[1].qfrc_passive[2] == pytest.approx(-64.0, rel=1e-12)
    assert datas[2].qfrc_passive[2] == 0.0


def test_other_disks_are_found_by_name():
    xml = """<mujoco><option integrator="implicitfast" gravity="0 0 0"/><worldbody>
      <body name="rod"><freejoint/><geom type="capsule" fromto="-2 0 0 2 0 0" size="0.1" mass="1e-3"/>
        <body name="disk_a" pos="2 0 0"><geom type="cylinder" size="0.5 0.05" mass="1e-3"/>
          <site name="D1" size="0.5"/></body>
        <body name="disk_b" pos="-2 0 0" euler="0 1.2 0"><geom type="cylinder" size="1.5 0.05" mass="1e-3"/>
          <site name="D2" size="1.5"/></body>
        <site name="not_a_disk" size="0.2"/>
      </body></worldbody></mujoco>"""
    fluid = FreeSpace(1.0)
    spec = mujoco.MjSpec.from_string(xml)
    names = mjfluid.attach_actuators(spec, fluid)
    assert len(names) == 12
    fast = spec.compile()
    ref = mujoco.MjModel.from_xml_string(xml)
    assert mjfluid.find_disks(ref).names == ("D1", "D2")
    df, dr = mujoco.MjData(fast), mujoco.MjData(ref)
    df.qvel[:] = dr.qvel[:] = [0.3, -1.0, 0.5, 0.2, 0.7, -0.4]
    mujoco.mj_forward(fast, df)
    with mjfluid.PassiveDrag(ref, fluid):
        mujoco.mj_forward(ref, dr)
    np.testing.assert_allclose(df.qfrc_actuator, dr.qfrc_passive, rtol=1e-10, atol=1e-12)
    assert fast.actuator_biasprm[fast.actuator("D2_drag_fz").id, 2] == pytest.approx(-16 * 1.5)


def test_missing_disks_is_a_clear_error():
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='1'/></body></worldbody></mujoco>"
    )
    with pytest.raises(ValueError, match="no disk sites"):
        mjfluid.find_disks(m)


def stroke(shape0, rate, duration):
    shape0 = np.asarray(shape0, float)
    return PiecewiseLinear(
        (0.0, duration), (tuple(shape0), tuple(shape0 + np.asarray(rate) * duration)), unit=2 * math.pi
    )


def run_both(program, t, drag="native", **regime):
    mj = mb.integrate(PAPER, program, t, regime=settings.Regime(**regime), drag=drag)
    an = analytic.integrate(PAPER, program, t)
    return mj, an


CLOSED = {
    # name: (shape at start, rates, component of the result, closed form of the change over the stroke)
    "direct": ([0, 0, 0, math.pi / 2, -math.pi / 2], [1, 0, 0, 0, 0], "x1", lambda: 2.0 / 5),
    "transverse": (
        [0, -0.6, -0.6, 0.6, 0.6],
        [1, 0, 0, 0, 0],
        "x3",
        lambda: paper.cycle_displacement(PAPER, "transverse", 1.0, 0.6),
    ),
    "yaw": ([0, -math.pi / 2, 0, 0, math.pi / 2], [1, 0, 0, 0, 0], "psi", lambda: paper.yaw_angle(PAPER, 2.0)),
    "roll": (
        [0, -0.6, 0.6, 0.6, -0.6],
        [1, 0, 0, 0, 0],
        "phi",
        lambda: paper.cycle_displacement(PAPER, "roll", 1.0, 0.6),
    ),
    "pitch": ([0, 0, 0, 0, 0], [0, 1, 1, 1, 1], "theta", None),
}


def test_yaw_closed_form_integral():
    """The yaw entry integrates W3 = b / (5b^2 + 4a^2 + 4(l + s)^2) over s from 0 to 2 (b = l = 5, a = 1)."""
    s = np.linspace(0, 2, 200001)
    w = 5 / (125 + 4 + 4 * (5 + s) ** 2)
    assert np.trapezoid(w, s) == pytest.approx(CLOSED["yaw"][3](), rel=1e-9)


def rotation_about(q, axis):
    """Signed rotation angle of unit quaternions q that turn about one body axis (0, 1, 2)."""
    return 2 * np.arctan2(q[..., 1 + axis], q[..., 0])


@pytest.mark.parametrize("drag", ["native", "actuators"])
@pytest.mark.parametrize("name", list(CLOSED))
def test_closed_form_rates_in_mujoco(name, drag):
    shape0, rate, what, closed = CLOSED[name]
    duration = math.pi if name == "pitch" else 2.0
    prog = stroke(shape0, rate, duration)
    t = np.linspace(0, duration, 9)
    mj, an = run_both(prog, t, drag)
    if closed is None:  # pitch: the integral of the closed-form W2 over one half-turn of the disks
        th = np.linspace(0, math.pi, 200001)
        expected = np.trapezoid(paper.pitch_rate(PAPER, th), th)
    else:
        expected = closed()
    axis = {"x1": 0, "x3": 2, "phi": 0, "theta": 1, "psi": 2}[what]
    if what.startswith("x"):
        got_mj, got_an = mj.position[-1, axis], an.position[-1, axis]
        others = np.delete(mj.position[-1], axis)
        assert lie.rotation_angle(mj.quaternion[-1], [1, 0, 0, 0]) < 1e-3 * abs(expected)
    else:
        got_mj = rotation_about(mj.quaternion[-1], axis)
        got_an = rotation_about(an.quaternion[-1], axis)
        others = mj.position[-1]
    assert got_an == pytest.approx(expected, rel=1e-9)
    assert got_mj == pytest.approx(expected, rel=5e-3)
    assert np.abs(others).max() < 5e-3 * abs(expected) * PAPER.length_scale


@pytest.mark.parametrize("drag", ["native", "actuators"])
def test_k2_step_in_mujoco(drag):
    prog = Continuous(omega=1.0, s0=1.0, nu=(0.5, 0.5, -0.5, -0.5))
    t = np.arange(6) * prog.period
    mj, _ = run_both(prog, t, drag)
    steps = np.diff(mj.position[:, 2])
    np.testing.assert_allclose(steps[1:], paper.k2_step(prog.s0), rtol=5e-3)


@pytest.mark.parametrize("drag", ["native", "actuators"])
@pytest.mark.parametrize(
    "nu", [(0.5, 0.5, -1 / 2.007, -1 / 2.007), (0.5, 1 / 2.002, -0.5, -1 / 1.998)], ids=["fig5a", "fig8"]
)
def test_paper_orbits_over_50_periods(nu, drag):
    s0 = 2 * PAPER.l / 3 if nu[0] == nu[1] else PAPER.l / 2
    prog = Continuous(omega=1.0, s0=s0, nu=nu)
    t = analytic.sample_times(prog, periods=50, samples_per_period=4)
    mj, an = run_both(prog, t, drag)
    size = np.ptp(an.position, axis=0).max()
    assert size > PAPER.a
    assert np.abs(mj.position - an.position).max() < 0.01 * size
    assert lie.rotation_angle(mj.quaternion, an.quaternion).max() < 0.02


def test_python_reference_path_matches_the_native_path():
    prog = Continuous(omega=1.0, s0=2.5, nu=(0.5, 1 / 2.002, -0.5, -1 / 1.998))
    t = analytic.sample_times(prog, periods=2, samples_per_period=4)
    fast = mb.integrate(PAPER, prog, t, drag="native")
    ref = mb.integrate(PAPER, prog, t, drag="callback")
    np.testing.assert_allclose(ref.position, fast.position, rtol=0, atol=1e-10)
    assert lie.rotation_angle(ref.quaternion, fast.quaternion).max() < 1e-10


def test_native_and_python_callbacks_give_the_same_forces():
    fluid = FreeSpace(0.7)
    sw = Swimmer(a=1.3, b=4.0, mu=0.7)
    built = build.build(sw, fluid, timestep=0.05, drag="native")
    rng = np.random.default_rng(11)
    for _ in range(20):
        state = rng.bit_generator.state
        d_native = random_state(built.model, built, rng)
        rng.bit_generator.state = state
        d_python = random_state(built.model, built, rng)
        with mjfluid.NativeDrag(built.model, fluid):
            mujoco.mj_forward(built.model, d_native)
        with mjfluid.PassiveDrag(built.model, fluid):
            mujoco.mj_forward(built.model, d_python)
        scale = np.abs(d_python.qfrc_passive).max()
        assert scale > 0
        assert np.abs(d_native.qfrc_passive - d_python.qfrc_passive).max() < 1e-10 * scale


@pytest.mark.parametrize("drag", ["native", "actuators"])
def test_shape_tracking_is_reported_and_small(drag):
    prog = Continuous(omega=1.0, s0=2.5, nu=(0.5, 0.5, -0.5, -0.5))
    t = analytic.sample_times(prog, periods=3, samples_per_period=8)
    traj = mb.integrate(PAPER, prog, t, drag=drag)
    err = traj.extra["tracking_error"]
    assert err.shape == (t.size, 6)
    assert err[:, :2].max() < 1e-3 * prog.s0 and err[:, 2:].max() < 1e-3


def test_regime_checks():
    prog = Continuous(omega=1.0, s0=1.0, nu=(0.5, 0.5, -0.5, -0.5))
    t = np.arange(3) * prog.period
    run = mb.prepare(PAPER, prog, t, drag="actuators")
    assert 0 < run.stokes < mjregime.ST_WARN and not run.notes
    with pytest.warns(mjregime.RegimeWarning, match="Stokes number"):
        mb.prepare(PAPER, prog, t, regime=settings.Regime(disk_mass=0.5), drag="actuators")
    with pytest.raises(ValueError, match="inertia is not negligible"):
        mb.prepare(PAPER, prog, t, regime=settings.Regime(disk_mass=50.0, frame_mass=50.0), drag="actuators")
    matched = mb.prepare(PAPER, prog, t)
    assert matched.built.inertia == "matched" and not matched.notes
    # Matched inertia: every mode relaxes by |1 - lambda dt| <= 0.2 per step, so St ~ dt / T.
    dt_over_T = matched.built.model.opt.timestep / prog.period
    assert 0.5 * dt_over_T < matched.stokes < 1.5 * dt_over_T
    with pytest.warns(mjregime.RegimeWarning, match="steps per period"):
        mb.prepare(PAPER, prog, t, regime=settings.Regime(steps_per_period=8))
    fast_disks = Continuous(omega=1.0, s0=1.0, nu=(40.0, 40.0, -40.0, -40.0))
    with pytest.warns(mjregime.RegimeWarning, match="disks turn"):
        mb.prepare(PAPER, fast_disks, t)


def test_stokes_number_scales_with_mass():
    prog = Continuous(omega=1.0, s0=1.0, nu=(0.5, 0.5, -0.5, -0.5))
    t = np.arange(2) * prog.period
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mjregime.RegimeWarning)
        st1 = mb.prepare(
            PAPER, prog, t, regime=settings.Regime(disk_mass=1e-3, frame_mass=1e-3), drag="actuators"
        ).stokes
        st10 = mb.prepare(
            PAPER, prog, t, regime=settings.Regime(disk_mass=1e-2, frame_mass=1e-2), drag="actuators"
        ).stokes
    assert st10 / st1 == pytest.approx(10, rel=1e-6)


def test_cli_mujoco_backend(tmp_path, capsys):
    scn = tmp_path / "k2.yaml"
    scn.write_text((ROOT / "scenarios" / "fig4_k2.yaml").read_text().replace("{periods: 20}", "{periods: 3}"))
    out = tmp_path / "mj.npz"
    code = cli.main(["run", str(scn), "--backend", "mujoco", "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 0, err
    assert "Stokes number" in err and "tracking error" in err and "plugin drag" in err
    with np.load(out) as z:
        assert z["position"].shape == (121, 3) and z["quaternion"].shape == (121, 4)
        assert z["shape"].shape == (121, 5)
        assert z["position"][-1, 2] == pytest.approx(-3 * 0.3173653060065984, rel=5e-3)


def test_cli_mujoco_bad_setting(tmp_path, capsys):
    scn = tmp_path / "bad.yaml"
    scn.write_text((ROOT / "scenarios" / "fig4_k2.yaml").read_text() + "mujoco: {disk_mass: -1}\n")
    code = cli.main(["run", str(scn), "--backend", "mujoco", "--out", str(tmp_path / "o.npz")])
    _, err = capsys.readouterr()
    assert code == 2 and "mujoco.disk_mass" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.npz").exists()


def test_native_callback_builds_from_source(tmp_path):
    """A fresh cache builds drag.c with the system compiler against the mujoco wheel's headers."""
    env = dict(os.environ, XDG_CACHE_HOME=str(tmp_path))
    code = "from quadroar_mj.mj import native; print(native.library()._name)"
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    built = Path(proc.stdout.strip())
    assert built.parent == tmp_path / "quadroar_mj" and built.is_file()
    assert list(built.parent.iterdir()) == [built]  # the objects and the table's C went with their folder


def test_a_failed_native_build_names_the_step_and_leaves_nothing(tmp_path, monkeypatch):
    """The sources compile side by side (one compiler process each); one that fails raises NativeBuildError
    with its command and the compiler's message, and the cache holds no library, object or folder after."""
    from quadroar_mj.mj import native

    cc = tmp_path / "cc"
    cc.write_text(
        '#!/bin/sh\ncase "$*" in *disk_walls.c*) echo "disk_walls.c:1: error: made to fail" >&2; exit 1;; esac\n'
        'exec gcc "$@"\n'
    )
    cc.chmod(0o755)
    cache = tmp_path / "cache"
    monkeypatch.setenv("CC", str(cc))
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))
    native.library.cache_clear()
    try:
        with pytest.raises(native.NativeBuildError, match="made to fail") as err:
            native.library()
    finally:
        native.library.cache_clear()
    assert "disk_walls.c" in str(err.value).splitlines()[1]
    assert list((cache / "quadroar_mj").iterdir()) == []


@pytest.mark.parametrize("path", ["plugin", "callback"])
def test_light_inertia_on_an_explicit_drag_path_is_refused_naming_the_key(tmp_path, capsys, path):
    """Light masses against an explicit drag need tens of thousands of steps a period: before, the run went
    bad (mjWARN_BADQACC) after every refinement and said "check the scales". Now one line naming
    mujoco.inertia, exit 2, nothing written; on the implicit actuator path light inertia still runs."""
    out = tmp_path / "o.npz"
    sets = ["--set", "mujoco.inertia=light", "--set", f"mujoco.drag={path}", "--set", "duration.periods=1"]
    code = cli.main(["run", "fig4_k2", "--backend", "mujoco", *sets, "-o", str(out), "-q"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "mujoco.inertia" in err[0] and not out.exists(), err
    sets[3] = "mujoco.drag=actuators"
    assert cli.main(["run", "fig4_k2", "--backend", "mujoco", *sets, "-o", str(out), "-q"]) == 0 and out.exists()
