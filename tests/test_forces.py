"""Each disk's fluid force and torque (forces.py): in every run of both backends, balanced on a free
swimmer, and equal to the fluid's resistance at the solver's own twists."""

import numpy as np
import pytest

from quadroar_mj import forces, lie, resistance, runner, scenario
from quadroar_mj.trajectory import Trajectory


def _scale(traj):
    return np.abs(traj.extra["disk_force"]).max()


@pytest.mark.parametrize(
    "name, fluid",
    [("fig4_k2", None), ("roll", None), ("fig4_k2", "oseen"), ("fig5a", "stokes"), ("wall_slide", "disk_walls")],
)
def test_analytic_loads_balance_to_round_off(name, fluid):
    """No net force or torque on a free swimmer: the four disks' wrenches sum to zero (force, and torque
    about X_c) to round-off, in every fluid, near a wall too."""
    overrides = {"duration.periods": 1}
    if fluid:
        overrides["fluid.model"] = fluid
    scn = scenario.load(name, overrides)
    traj = runner.run(scn, "analytic")
    assert traj.extra["disk_force"].shape == (traj.t.size, 4, 3)
    assert traj.extra["disk_torque"].shape == (traj.t.size, 4, 3)
    force, torque = forces.net(traj, scn.swimmer)
    scale = _scale(traj)
    assert scale > 0
    assert np.abs(force).max() < 1e-12 * scale
    assert np.abs(torque).max() < 1e-12 * scale * scn.swimmer.length_scale


def test_analytic_loads_are_the_paper_tensors_at_the_solver_twist():
    """Independently of forces.analytic_loads' batched path: at a sample, the body twist from
    resistance.body_twist, each disk's twist from the body kinematics, its wrench -K_n(th_n) xi_n with the
    paper's block, turned to the world."""
    scn = scenario.load("fig5a", {"duration.periods": 1})
    traj = runner.run(scn, "analytic")
    shape, rates = scn.program.shape(traj.t)
    sw = scn.swimmer
    for k in (3, 17, traj.t.size - 1):
        twist = resistance.body_twist(sw, shape[k], rates[k])
        xi = resistance.disk_twists(sw, shape[k], rates[k], twist)
        Q = lie.quat_to_matrix(traj.quaternion[k])
        for n in range(4):
            w = -resistance.disk_tensors(sw, shape[k, 1 + n]) @ xi[n]
            np.testing.assert_allclose(traj.extra["disk_force"][k, n], Q @ w[:3], atol=1e-12 * _scale(traj))
            np.testing.assert_allclose(traj.extra["disk_torque"][k, n], Q @ w[3:], atol=1e-12 * _scale(traj))


def test_batched_disk_twists_equal_one_at_a_time():
    rng = np.random.default_rng(4)
    sw = scenario.load("fig4_k2").swimmer
    shapes, rates, twists = rng.normal(size=(5, 5)), rng.normal(size=(5, 5)), rng.normal(size=(5, 6))
    batched = resistance.disk_twists(sw, shapes, rates, twists)
    for k in range(5):
        one = resistance.disk_twists(sw, shapes[k], rates[k], twists[k])
        np.testing.assert_array_equal(batched[k], one)
        assert one.shape == (4, 6)


def test_free_space_loads_twists_are_the_generic_blocks_path_at_the_fluids_viscosity():
    """The free-space loads take their twists from the integrator's kernel (FreeSpace.swimmer_twists).
    They equal the general path, the fluid's own blocks at the disks' world poses turned to the body and
    solved in the 6x6 system (resistance.twists_from_blocks), to round-off: at random poses, with the
    frame's rods, and at a viscosity other than the swimmer's. The swimmer's own viscosity gives other
    twists, so the check can fail."""
    from quadroar_mj.fluids import FreeSpace

    scn = scenario.load("fig5a", {"duration.periods": 1, "geometry.frame_radius": 0.05})
    sw, fluid = scn.swimmer, FreeSpace(2.5 * scn.swimmer.mu)
    t = scn.sample_times()[::7]
    shapes, rates = (np.ascontiguousarray(a) for a in scn.program.shape(t))
    rng = np.random.default_rng(3)
    q = rng.normal(size=(t.size, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    loads = forces.state_loads(sw, fluid, rng.normal(size=(t.size, 3)), q, shapes, rates)
    Q, R = loads.Q, loads.R
    D = np.zeros((t.size, 6, 6))
    D[:, :3, :3], D[:, 3:, 3:] = Q, Q
    Rb = np.ascontiguousarray(np.swapaxes(D, -1, -2)[:, None] @ R @ D[:, None])
    generic = np.empty((t.size, 6))
    resistance.twists_from_blocks(sw.b, sw.l, sw.frame, shapes, rates, Rb, generic)
    scale = np.abs(generic).max()
    np.testing.assert_allclose(loads.twist, generic, rtol=0, atol=1e-12 * scale)
    other = resistance.body_twist(sw, shapes, rates)  # the swimmer's viscosity: the frame's share differs
    assert np.abs(other - generic).max() > 1e-3 * scale


def test_loads_in_chunks_equal_one_batch(monkeypatch):
    scn = scenario.load("fig4_k2", {"duration.periods": 1, "fluid.model": "oseen"})
    traj = runner.run(scn, "analytic")
    whole = forces.analytic_loads(scn.swimmer, scn.fluid(), traj, scn.program)
    monkeypatch.setattr(forces, "CHUNK", 7)
    chunked = forces.analytic_loads(scn.swimmer, scn.fluid(), traj, scn.program)
    for key in forces.ARRAYS:
        np.testing.assert_array_equal(whole[key], chunked[key])


def _mujoco(n, periods=2):
    scn = scenario.load(
        "fig4_k2",
        {
            "duration.periods": periods,
            "mujoco.steps_per_period": n,
            "mujoco.tolerance": 0,
            "mujoco.extrapolate": False,
        },
    )
    return scn, runner.run(scn, "mujoco")


def test_mujoco_loads_converge_to_the_analytic_ones_at_first_order():
    """MuJoCo's drag at its sampled states: the net force is the inertia the regime keeps (O(dt/T)), and
    both it and the difference from the analytic loads halve with the step."""
    scn = scenario.load("fig4_k2", {"duration.periods": 2})
    reference = runner.run(scn, "analytic")
    net, off = [], []
    for n in (128, 256, 512):
        scn, traj = _mujoco(n)
        assert traj.extra["disk_force"].shape == (traj.t.size, 4, 3)
        scale = _scale(traj)
        force, _ = forces.net(traj, scn.swimmer)
        net.append(np.abs(force[5:]).max() / scale)
        off.append(np.abs(traj.extra["disk_force"][5:] - reference.extra["disk_force"][5:]).max() / scale)
    assert off[-1] < 0.01 and net[-1] < 0.015
    for series in (net, off):
        assert series[1] < 0.65 * series[0] and series[2] < 0.65 * series[1], series


def test_loads_survive_a_saved_file(tmp_path):
    scn = scenario.load("fig4_k2", {"duration.periods": 1})
    traj = runner.run(scn, "analytic")
    traj.save(tmp_path / "run.npz")
    back = Trajectory.load(tmp_path / "run.npz")
    for key in forces.ARRAYS:
        np.testing.assert_array_equal(back.extra[key], traj.extra[key])
