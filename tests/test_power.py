"""What a stroke costs: the power dissipated in the fluid in every run (forces.py's ``power`` array) and
the energetics in the metadata (mean power, energy per period, Lighthill's efficiency)."""

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import forces, lie, resistance


@pytest.mark.parametrize(
    "name, fluid",
    [("transverse", None), ("yaw", "oseen"), ("fig4_k2", "stokes"), ("wall_slide", "disk_walls"), ("pitch", None)],
)
def test_power_is_never_negative_and_is_the_actuators_work(name, fluid):
    """P = sum of xi_n . R xi_n >= 0; and, the body's net wrench being zero, it equals the work the
    actuators do through the shape: -sum of w_n . u_n, u_n the disks' twists relative to the frame (their
    twists at a zero body twist), both in body components."""
    overrides = {"duration.periods": 2}
    if fluid:
        overrides["fluid.model"] = fluid
    scn = qm.load(name, overrides=overrides)
    traj = qm.run(scn, backend="analytic")
    power = traj.extra["power"]
    assert power.shape == (traj.t.size,)
    assert power.max() > 0 and power.min() >= -1e-12 * power.max()
    shape, rates = scn.program.shape(traj.t)
    relative = resistance.disk_twists(scn.swimmer, shape, rates, np.zeros((traj.t.size, 6)))  # (N, 4, 6)
    Q = lie.quat_to_matrix(traj.quaternion)
    wrench = np.concatenate([traj.extra["disk_force"], traj.extra["disk_torque"]], axis=-1)
    body = np.concatenate([(Q.transpose(0, 2, 1)[:, None] @ wrench[..., k : k + 3, None])[..., 0] for k in (0, 3)], -1)
    actuators = -(body * relative).sum(axis=(1, 2))
    np.testing.assert_allclose(actuators, power, rtol=0, atol=1e-11 * power.max())


def test_energy_per_period_goes_as_one_over_the_period_and_efficiency_does_not_change():
    """Stokes flow is rate independent: the same stroke twice as fast moves the swimmer as far per
    period, dissipates four times the power, twice the energy a period (1/T), at the same efficiency."""
    slow = qm.load("fig4_k2", overrides={"duration.periods": 4, "program.k": 2})  # nu = omega / k (1, 1, -1, -1)
    fast = slow.with_overrides({"program.omega": 2.0})
    a, b = (qm.run(s, backend="analytic") for s in (slow, fast))
    ea, eb = a.metadata["energetics"], b.metadata["energetics"]
    np.testing.assert_allclose(a.position[-1], b.position[-1], rtol=0, atol=1e-12)
    assert eb["mean_power"] == pytest.approx(4 * ea["mean_power"], rel=1e-9)
    assert eb["energy_per_period"] == pytest.approx(2 * ea["energy_per_period"], rel=1e-9)
    assert eb["lighthill_efficiency"] == pytest.approx(ea["lighthill_efficiency"], rel=1e-9)
    assert 0 < ea["lighthill_efficiency"] < 0.05  # a low-Re swimmer: of the order of a per cent


def test_a_reciprocal_stroke_goes_nowhere_and_still_costs():
    """The scallop theorem with its cost: the body link alone, disks fixed, retraces itself each period."""
    scn = qm.load("fig4_k2", overrides={"duration.periods": 3, "program.nu": [0, 0, 0, 0]})
    traj = qm.run(scn, backend="analytic")
    period = int(round(scn.program.period / (traj.t[1] - traj.t[0])))
    np.testing.assert_allclose(traj.position[::period], traj.position[:1].repeat(4, 0), atol=1e-12)
    energy = traj.metadata["energetics"]
    assert energy["mean_power"] > 0 and energy["lighthill_efficiency"] < 1e-10


def test_the_frozen_swimmer_resistance_is_the_paper_system():
    """forces.body_resistance (the fluid model's blocks at the disks' world poses, turned into the body)
    against resistance.grand_resistance (the paper's 6x6 system at the shape), at a rotated pose."""
    sw = qm.load("fig4_k2").swimmer
    rng = np.random.default_rng(1)
    for _ in range(3):
        shape = np.r_[rng.uniform(-1, 3), rng.uniform(-3, 3, 4)]
        q = rng.normal(size=4)
        A = forces.body_resistance(sw, None, shape, rng.normal(size=3), q / np.linalg.norm(q))
        np.testing.assert_allclose(A, resistance.grand_resistance(sw, shape)[0], rtol=0, atol=1e-11 * np.abs(A).max())


def test_mujoco_power_converges_to_the_analytic_one():
    """MuJoCo's drag at its sampled states dissipates the analytic power to first order in the step (from
    the second sample: MuJoCo starts from rest, so its first sample's drag is zero)."""
    scn = qm.load("fig4_k2", overrides={"duration.periods": 2})
    reference = qm.run(scn, backend="analytic").extra["power"][1:]
    off = []
    for n in (128, 256, 512):
        mj = qm.run(
            scn.with_overrides({"mujoco.steps_per_period": n, "mujoco.tolerance": 0, "mujoco.extrapolate": False}),
            backend="mujoco",
        )
        assert mj.extra["power"].min() >= 0 and mj.extra["power"][0] == 0.0
        assert "energetics" in mj.metadata
        off.append(np.abs(mj.extra["power"][1:] - reference).max() / reference.max())
    assert off[-1] < 0.02 and off[1] < 0.7 * off[0] and off[2] < 0.7 * off[1], off


FOURIER_K2 = """
program:
  kind: fourier
  omega: 1.0
  s: {mean: 0.5, cos: [-0.5]}
  theta: {rate: [0.5, 0.5, -0.5, -0.5]}
duration: {periods: 4}
"""


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
def test_a_fourier_program_is_the_papers_continuous_mode_when_it_says_so(backend):
    """s = 1/2 - 1/2 cos(omega t) and the disks' rates of k = 2: the paper's continuous mode, s0 = 1."""
    fourier = qm.loads(FOURIER_K2)
    paper = qm.load("fig4_k2", overrides={"duration.periods": 4, "program.s0": 1.0})
    t = paper.sample_times()
    a, b = qm.run(fourier, backend=backend, t=t), qm.run(paper, backend=backend, t=t)
    np.testing.assert_allclose(a.position, b.position, rtol=0, atol=1e-12)
    assert qm.loads(fourier.to_yaml()) == fourier


def test_a_fourier_stroke_that_retraces_itself_goes_nowhere_and_one_that_loops_goes():
    """A reciprocal stroke (every shape variable a function of cos(omega t) alone: a path that retraces
    itself) gives zero net motion per period; the same amplitudes a quarter period apart enclose an area in
    shape space, and the swimmer moves."""
    base = {"kind": "fourier", "omega": 1.0, "s": {"mean": 1.0, "cos": [-1.0, 0.2]}}
    reciprocal = dict(base, theta={"cos": [[0.4], [0.4], [-0.4], [-0.4]]})
    looping = dict(base, theta={"sin": [[0.4], [0.4], [-0.4], [-0.4]]})
    moved = []
    for program in (reciprocal, looping):
        scn = qm.load("fig4_k2", overrides={"program": program, "duration.periods": 2})
        traj = qm.run(scn, backend="analytic")
        moved.append(np.linalg.norm(traj.position[-1] - traj.position[0]))
        assert traj.metadata["energetics"]["mean_power"] > 0
    assert moved[0] < 1e-12 and moved[1] > 0.05, moved


def test_net_motion_per_loop_does_not_depend_on_how_fast_each_part_is_stroked():
    """Stokes flow's geometric phase: a closed loop in shape space (body link out, disks turned, body link
    in, disks back), stroked with even and with uneven times per side, moves the swimmer by the same
    amount, to the solver's accuracy."""
    from quadroar_mj import analytic
    from quadroar_mj.programs import PiecewiseLinear

    sw = qm.load("fig4_k2").swimmer
    corners = [(0, 0, 0, 0, 0), (2, 0, 0, 0, 0), (2, 0.6, 0.6, -0.6, -0.6), (0, 0.6, 0.6, -0.6, -0.6), (0, 0, 0, 0, 0)]
    ends = []
    for durations in ((1.0, 1.0, 1.0, 1.0), (0.3, 2.5, 1.7, 0.6)):
        times = np.concatenate([[0.0], np.cumsum(durations)])
        prog = PiecewiseLinear(tuple(times), tuple(corners))
        ends.append(analytic.integrate(sw, prog, np.array([0.0, times[-1]])).position[-1])
    assert np.linalg.norm(ends[0]) > 0.01
    np.testing.assert_allclose(ends[0], ends[1], rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    "change, key",
    [
        ({"program.s.cos": [-9.0]}, "program.s"),  # beyond the stroke limits
        ({"program.s.cos": ["a"]}, "program.s.cos"),
        ({"program.s.sin": [0.1] * 40}, "program.s.sin"),
        ({"program.theta.rate": [0.5, 0.5]}, "program.theta.rate"),
        ({"program.theta.cos": [[0.1], [0.1]]}, "program.theta.cos"),
        ({"program.omega": -1.0}, "program.omega"),
        ({"program.s.nothing": 1.0}, "program.s.nothing"),
    ],
)
def test_bad_fourier_programs_name_the_key(change, key):
    with pytest.raises(qm.ScenarioError) as err:
        qm.loads(FOURIER_K2, change)
    assert err.value.key == key and "\n" not in str(err.value)
