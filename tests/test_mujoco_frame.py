"""The I-frame's drag in MuJoCo (mj/frame.py): its rods' wrench against the analytic backend's frame
(resistance.accumulate_frame), the C rods against the Python ones, every drag path alike, MuJoCo's runs and
power against the analytic backend's with the frame, the micro scale, and the one path that refuses it."""

import mujoco
import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import cli, fluids, resistance
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.mj import build, frame
from quadroar_mj.mj import drag as mjdrag
from quadroar_mj.regime import Regime
from quadroar_mj.swimmer import Swimmer

SWIMMER = Swimmer(frame_radius=0.1, mu=1.7)


def random_state(built, rng):
    """data at a random pose, shape and velocities (kinematics and velocities computed)."""
    m = built.model
    data = mujoco.MjData(m)
    data.qpos[:3] = rng.normal(size=3)
    q = rng.normal(size=4)
    data.qpos[3:7] = q / np.linalg.norm(q)
    data.qpos[built.shape_qpos] = np.r_[1.3, 1.3, rng.uniform(-1, 1, 4)]
    data.qvel[:] = rng.normal(size=m.nv)
    mujoco.mj_forward(m, data)
    return data


def test_the_rods_wrench_on_the_swimmer_is_the_analytic_frames():
    """Summed about the frame centre in body axes, the rods' drag at a rigid-body twist xi plus equal
    slide rates (the flanges moving at +-s') is -A_frame xi, A_frame the analytic backend's frame
    (accumulate_frame): the slides' motion drives no net wrench. A frame twice as thick is not."""
    built = build.build(SWIMMER, fluids.FreeSpace(SWIMMER.mu), timestep=0.05, drag="callback")
    m, rng = built.model, np.random.default_rng(3)
    data = random_state(built, rng)
    slides = built.shape_qpos[:2] - 1  # the slides' dofs follow the free joint's 6 (qpos has 7)
    data.qvel[6:] = 0.0
    data.qvel[slides] = 0.8
    mujoco.mj_forward(m, data)
    centres, w, _ = frame.wrenches(m, data, built.rods)
    Q = data.xmat[built.rods.body_ids[0]].reshape(3, 3)
    X = data.xpos[built.rods.body_ids[0]]
    force = w[:, :3].sum(axis=0)
    torque = (w[:, 3:] + np.cross(centres - X, w[:, :3])).sum(axis=0)
    xi = np.r_[Q.T @ data.qvel[:3], data.qvel[3:6]]  # the free joint: world velocity, body angular velocity

    def frame_matrix(sw):
        A = np.zeros((6, 6))
        resistance.accumulate_frame(A, sw.frame, sw.b, sw.l, 1.3, resistance.workspace())
        return A

    body = np.r_[Q.T @ force, Q.T @ torque]
    expected = -frame_matrix(SWIMMER) @ xi
    np.testing.assert_allclose(body, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    thicker = -frame_matrix(Swimmer(frame_radius=0.2, mu=SWIMMER.mu)) @ xi
    assert np.abs(body - thicker).max() > 0.1 * np.abs(expected).max()
    # the power (vectorised over samples in the loads) is minus the wrench times the twist, plus the link's
    # stretch, along L'^2 / 12 with L' the two slides' rates
    along = built.rods.coefficients(data.qpos)[0, 0]
    stretch = along * (2 * 0.8) ** 2 / 12
    _, frames, twists = frame.site_state(m, data, built.rods.site_ids)
    rigid = -(w * twists).sum()
    power = frame.powers(built.rods, frames[None], twists[None], data.qpos[None], data.qvel[None])[0]
    assert abs(power - (rigid + stretch)) < 1e-12 * (rigid + stretch)
    assert stretch > 1e-3 * rigid


@pytest.mark.parametrize("path", ["native", "plugin"])
def test_the_c_rods_apply_the_python_rule(path):
    """The generalised force of the native registry's rods (qm_register_rods, rod_cfunc) equals the Python
    reference callback's (frame.apply) to round-off at random states; without the rods it differs."""
    fluid = fluids.FreeSpace(SWIMMER.mu)
    built = build.build(SWIMMER, fluid, timestep=0.05, drag=path)
    rng = np.random.default_rng(8)
    for _ in range(3):
        data = random_state(built, rng)
        forces = {}
        kinds = {"c": mjdrag.PluginDrag if path == "plugin" else mjdrag.NativeDrag, "python": mjdrag.PassiveDrag}
        for name, kind in kinds.items():
            with kind(built.model, fluid, rods=built.rods):
                mujoco.mj_forward(built.model, data)
                forces[name] = data.qfrc_passive.copy()
        with kinds["c"](built.model, fluid):
            mujoco.mj_forward(built.model, data)
            bare = data.qfrc_passive.copy()
        scale = np.abs(forces["python"]).max()
        np.testing.assert_allclose(forces["c"], forces["python"], rtol=0, atol=1e-12 * scale)
        assert np.abs(bare - forces["python"]).max() > 0.05 * scale


def test_rod_cfunc_is_rod_coefficients():
    f = frame.rod_cfunc()
    out = np.empty(4)
    for length in (6.0, 10.0, 17.5):
        f.ctypes(1.7, 0.1, length, out.ctypes.data_as(f.ctypes.argtypes[-1]))
        np.testing.assert_allclose(out, resistance.rod_coefficients.py_func(1.7, 0.1, length), rtol=1e-14)


@pytest.mark.parametrize("name", ["fig5a", "fig5a_stokes", "wall_slide", "wall_stokes"], ids=lambda s: s)
def test_every_drag_path_runs_the_framed_swimmer_alike(name):
    """Free-space (diagonal), coupled (stokes) and near-wall (general) registrations with the rods: the
    plugin and the native callback to the bit, the Python callback to round-off; the frame slows it."""
    scn = qm.load(name, overrides={"duration.periods": 1, "geometry.frame_radius": 0.1})
    t = np.linspace(0, scn.program.period, 3)
    regime = Regime(steps_per_period=32, extrapolate=False, tolerance=0.0)
    runs = [mjb.simulate(scn, t, regime=regime, drag=path) for path in ("plugin", "native", "callback")]
    assert np.array_equal(runs[0].position, runs[1].position)
    assert np.array_equal(runs[0].quaternion, runs[1].quaternion)
    size = np.abs(runs[0].position).max()
    assert np.abs(runs[0].position - runs[2].position).max() < 1e-12 * size
    bare = mjb.simulate(scn.with_overrides({"geometry.frame_radius": 0.0}), t, regime=regime, drag="plugin")
    assert np.abs(bare.position - runs[0].position).max() > 0.1


def stretch_share(scn, traj):
    """The body link's stretch dissipation, along L'^2 / 12 with L' = 2 s', as a share of the run's power."""
    shape, rates = scn.program.shape(traj.t)
    sw = scn.swimmer
    along = resistance.rod_coefficients.py_func(sw.mu, sw.frame_radius, 2 * (sw.l + shape[:, 0]))[0]
    return float((along * (2 * rates[:, 0]) ** 2 / 12).mean() / traj.extra["power"].mean())


@pytest.mark.parametrize("name", ["fig4_k2", "fig5a_stokes"])
def test_mujoco_with_the_frame_follows_the_analytic_backend(name):
    """With frame_radius 0.1 MuJoCo's default run follows the analytic backend within its own error
    estimate (measured: 5e-6 and 1.9e-4 of the orbit, as without the frame), and dissipates its power within
    0.2 % (its power includes the link's stretch, 3-6 % of the total). Control: the frameless analytic run
    is tens of percent away."""
    scn = qm.load(name, overrides={"duration.periods": 2, "geometry.frame_radius": 0.1})
    an, mj = qm.run(scn, backend="analytic"), qm.run(scn, backend="mujoco")
    size = max(np.ptp(an.position, axis=0).max(), scn.swimmer.a)
    off = np.linalg.norm(mj.position - an.position, axis=1).max() / size
    assert off < mj.extra["step_error"].max() / size and off < scn.mujoco.regime.tolerance
    bare = qm.run(scn.with_overrides({"geometry.frame_radius": 0.0}), backend="analytic")
    assert np.linalg.norm(mj.position - bare.position, axis=1).max() / size > 0.1
    power = mj.extra["power"][1:].mean() / an.extra["power"][1:].mean()
    assert abs(power - 1) < 2e-3 and stretch_share(scn, an) > 0.02, (power, stretch_share(scn, an))


def test_a_framed_micro_scale_run_in_si_units_is_the_analytic_one():
    """The natural units scale the frame's radius with the lengths: a Quadroar of a = 1 um in water with a
    frame of 0.1 um swims in MuJoCo as in the analytic backend (frameless it would go 2.4 times as far)."""
    text = (
        "geometry: {a: 1.0e-6, b: 5.0e-6, l: 5.0e-6, frame_radius: 1.0e-7}\nfluid: {mu: 1.0e-3}\n"
        "program: {kind: continuous, omega: 62.83185307179586, s0: 1.0e-6, k: 2}\nduration: {periods: 2}\n"
    )
    exact, micro = qm.run(qm.loads(text), backend="analytic"), qm.run(qm.loads(text), backend="mujoco")
    moved = np.linalg.norm(exact.position[-1] - exact.position[0])
    assert moved > 1e-8 and np.linalg.norm(micro.position[-1] - exact.position[-1]) < 0.01 * moved


def test_the_actuator_path_refuses_the_frame_naming_the_key(tmp_path, capsys):
    scn = tmp_path / "s.yaml"
    text = qm.load("fig4_k2", overrides={"geometry.frame_radius": 0.05, "mujoco.drag": "actuators"}).to_yaml()
    scn.write_text(text)
    code = cli.main(["run", str(scn), "--backend", "mujoco", "--out", str(tmp_path / "o.npz")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "mujoco.drag" in err[0] and not (tmp_path / "o.npz").exists()
    with pytest.raises(ValueError, match="explicit drag path"):
        build.build(SWIMMER, fluids.FreeSpace(), timestep=0.05, drag="actuators")
