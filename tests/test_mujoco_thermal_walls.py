"""Thermal noise in MuJoCo near walls (mj/overdamped.py): fluctuation-dissipation beside a wall, the
Gibbs-Boltzmann distribution of a swimmer pushed onto one, and the backend's keys.

Statistical tests use fixed seeds (none is flaky) and bounds of 5 standard errors (SIGMAS): the false-alarm
rate of one bound for a fresh seed is 6e-7 (Gaussian), about 2e-5 for a test's 8-21 bounds together. Each
has a negative control that the same statistic rejects.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from test_brownian import (
    FREE,
    SHAPE,
    SIGMAS,
    SWIMMER,
    height_tilt_scores,
    mujoco_windows,
    whitened_by_pose,
    whitened_deviation,
)

from quadroar_mj import brownian, fluids, lie, runner, scenario
from quadroar_mj.mj import overdamped, session
from quadroar_mj.mj.regime import RegimeWarning
from quadroar_mj.programs import Hold
from quadroar_mj.scene import Scene, Wall
from quadroar_mj.swimmer import Swimmer
from quadroar_mj.walls import Boundaries

#: The held swimmer's start attitude beside the wall (tilted, so that one disk is nearest).
TILTED = lie.rpy_to_quat([0.2, 0.1, 0.0])


@pytest.mark.parametrize(
    ("model", "windows", "frame", "steps"),
    [
        ("disk_walls", 1000, 0.0, 4),
        ("stokes", 600, 0.0, 4),
        ("disk_walls", 1000, 0.2, 4),
        ("free_space", 1000, 0.0, 40),
    ],
)
def test_mujoco_fluctuation_dissipation_near_a_wall(model, windows, frame, steps):
    """Beside a wall (the nearest disk half a radius off: outside the 0.25 a contact skin) MuJoCo's
    overdamped step moves the held swimmer with covariance 2 kT M tau over windows of four steps, M the
    near-wall mobility at each window's start: disk_walls 2.1 standard errors over 1000 windows, stokes 2.3
    over 600, and disk_walls with the frame's rods (frame_radius 0.2, M the framed swimmer's) 2.7.
    Controls: the mobility without the wall (8.9-9.9 standard errors off), and for the framed swimmer the
    frameless one (14). free_space, whose mobility ignores the wall, keeps thermal.Langevin's explicit
    step beside it (windows of 40 steps, as in free space): 2.7 standard errors, and a kT 30 % off 9.3."""
    swimmer = Swimmer(frame_radius=frame)
    centres, frames = brownian.Dynamics(SWIMMER).pose.disks(np.zeros(3), TILTED, np.array(SHAPE))
    lowest = Boundaries(np.array([[0.0, 0.0, 1.0, 0.0]])).clearance(centres, frames, np.ones(4)).min()
    wall = float(lowest - 0.5)
    walls = np.array([[0.0, 0.0, 1.0, wall]])
    assert abs(Boundaries(walls).clearance(centres, frames, np.ones(4)).min() - 0.5) < 1e-12
    fluid = fluids.make(model, mu=1.0, walls=walls, resolution=None)
    M = brownian.Dynamics(swimmer, fluid).mobility(np.zeros(3), TILTED, np.array(SHAPE))
    kT = 0.01**2 / (2.0 * M[2, 2] * 2.0 * np.pi)  # a normal step of 0.01 a a window (one period)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RegimeWarning)  # four steps a period: for these windows
        inc, traj, scn = mujoco_windows(
            model, wall=wall, quaternion=TILTED, windows=windows, kT=kT, steps=steps, frame=frame
        )
    assert traj.position[:, 2].max() - traj.position[:, 2].min() < 0.5  # it stays beside the wall
    assert whitened_deviation(whitened_by_pose(inc, traj, scn.fluid(), kT, swimmer), np.eye(6)) < SIGMAS
    if model == "free_space":
        assert whitened_deviation(whitened_by_pose(inc, traj, scn.fluid(), 0.7 * kT, swimmer), np.eye(6)) > SIGMAS
        return
    free = fluids.make(FREE[model], mu=1.0, walls=None, resolution=None)
    assert whitened_deviation(whitened_by_pose(inc, traj, free, kT, swimmer), np.eye(6)) > SIGMAS
    if frame > 0:
        assert whitened_deviation(whitened_by_pose(inc, traj, scn.fluid(), kT), np.eye(6)) > SIGMAS


@pytest.mark.slow  # 20-25 s; the analytic backend's own test and MuJoCo's fluctuation-dissipation tests run by default
def test_mujoco_gibbs_boltzmann_near_a_wall(monkeypatch):
    """The analytic backend's test in MuJoCo: a held, bottom-heavy swimmer pushed onto a wall (disk_walls,
    kT / F = a), started from exp(-U / kT) (no disk across the wall), stays in it after 100 time units of
    64 overdamped steps; MuJoCo's contacts keep it off the wall. The histograms of height and tilt are
    within 5 standard errors of an independent weighted sample of the distribution (2.3 at most, over 300
    replicas). Control: without the thermal drift the swimmer piles up at the wall (the lowest height bin
    7.0 standard errors over)."""
    walls = np.array([[0.0, 0.0, 1.0, 0.0]])
    fluid = fluids.make("disk_walls", mu=1.0, walls=walls, resolution=None)
    external = brownian.External((0, 0, -1.0), (0, 0, -1.0))
    dyn = brownian.Dynamics(SWIMMER, kT=1.0, fluid=fluid, boundaries=Boundaries(walls), external=external)
    replicas = 300
    x0, q0 = brownian.equilibrium(dyn, np.zeros(5), replicas, np.random.default_rng(1), pool=20)
    reference = brownian.equilibrium_pool(dyn, np.zeros(5), 40000, np.random.default_rng(2))
    scene = Scene("custom", (Wall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),))
    # built for pieces of 6.25 time units of 4 steps: 64 steps over the 100 time units
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RegimeWarning)  # four steps a 2 pi: for an overdamped step
        run = session.Session(
            SWIMMER, fluid, piece=6.25, steps=4, scene=scene, thermal=brownian.Thermal(1.0), external=external
        )
    assert isinstance(run.forces, overdamped.Overdamped)
    scores = {}
    for drift in (True, False):
        run.forces.drift = drift
        ends = []
        for r in range(replicas):
            run.reset(x0[r], q0[r], np.zeros(5), seed=r)
            ends.append(run.advance(Hold(unit=100.0), 0.0, 100.0)[:2])
        x, q = (np.array(v) for v in zip(*ends, strict=True))
        scores[drift] = height_tilt_scores(x, q, reference)
    assert scores[True].max() < SIGMAS, scores[True]
    assert scores[False][0] > SIGMAS, scores[False]


def test_mujoco_thermal_runs_near_walls():
    """The gallery's sediment runs in MuJoCo (the overdamped step) and its seed is its run, bit for bit,
    with the loads of every run (the fluid's, at its states), the frame's rods included, whatever
    mujoco.drag says; matched inertia is refused there, naming mujoco.inertia. An external force alone (no
    noise) still runs on the fluid's own drag, as the analytic backend does."""
    scn = scenario.load("sediment", {"duration.periods": 4})
    a, b = runner.run(scn, "mujoco"), runner.run(scn, "mujoco")
    assert np.array_equal(a.position, b.position) and np.array_equal(a.quaternion, b.quaternion)
    assert not np.allclose(runner.run(scn.with_overrides({"thermal.seed": 9}), "mujoco").position, a.position)
    assert np.isfinite(a.position).all() and a.position[:, 2].min() > -6.0  # above the dish's bottom
    framed = runner.run(scn.with_overrides({"geometry.frame_radius": 0.1}), "mujoco")
    for run in (a, framed):
        assert np.isfinite(run.extra["power"]).all() and run.extra["disk_force"].shape == (a.t.size, 4, 3)
    assert not np.allclose(framed.position, a.position)
    # the overdamped step drags the disks itself, on light masses, whatever mujoco.drag says
    with pytest.raises(scenario.ScenarioError) as err:
        runner.run(scn.with_overrides({"mujoco.inertia": "matched"}), "mujoco")
    assert err.value.key == "mujoco.inertia" and "overdamped" in err.value.message
    light = runner.run(scn.with_overrides({"mujoco.inertia": "light", "mujoco.drag": "callback"}), "mujoco")
    assert np.array_equal(light.position, a.position)
    cold = scn.with_overrides({"duration.periods": 2}).data
    cold = scenario.from_dict({k: v for k, v in cold.items() if k != "thermal"})
    x, y = runner.run(cold, "analytic"), runner.run(cold, "mujoco")
    assert np.abs(x.position[-1] - y.position[-1]).max() < 0.01 * np.abs(x.position[-1] - x.position[0]).max()


def test_mujoco_overdamped_step_converges_to_the_analytic_path():
    """Without noise (kT 1e-14) the overdamped step is a first-order integrator of the deterministic
    swimmer: on wall_slide (disk_walls, the near disks half a radius from the wall) over two periods its
    path is 7.3e-4 of the excursion from the analytic backend's at 32 steps a period and 3.9e-4 at 64,
    the error halving with the step (2.0e-4 at 128, 1.0e-4 at 256)."""
    base = scenario.load("wall_slide", {"duration.periods": 2})
    ref = runner.run(base, "analytic")
    size = np.abs(ref.position - ref.position[0]).max()
    errors = []
    for steps in (32, 64):
        scn = base.with_overrides({"thermal": {"kT": 1e-14, "seed": 1}, "mujoco.steps_per_period": steps})
        run = runner.run(scn, "mujoco")
        assert run.t.size == ref.t.size
        errors.append(np.abs(run.position - ref.position).max() / size)
    assert errors[1] < 1e-3 and 1.6 < errors[0] / errors[1] < 2.4, errors


def test_near_wall_environment_takes_thermal_noise_in_mujoco():
    """NearWall in MuJoCo with thermal noise (the overdamped step in its session): an episode is its reset
    seed's, bit for bit, another seed another path, and the noise moves it off the noiseless path."""
    from quadroar_mj.envs import core

    def path(env, seed):
        env.reset(seed=seed)
        for action in (0, 1, 2):
            env.step(action)
        return env.position.copy()

    hot = core.NearWallEnv(action="discrete", backend="mujoco", thermal={"kT": 0.05})
    assert isinstance(hot.stepper.forces, overdamped.Overdamped)
    first = path(hot, 3)
    assert np.array_equal(first, path(hot, 3)) and not np.allclose(path(hot, 4), first)
    cold = core.NearWallEnv(action="discrete", backend="mujoco")
    assert not np.allclose(path(cold, 3), first)


def test_the_loads_of_a_pushed_swimmer_agree_between_the_backends():
    """An external force's motion is in the analytic backend's loads: on sediment without noise (kT 0) the
    disks' fluid forces balance the weight to 1e-12 of it, and the power the fluid dissipates is MuJoCo's
    sample by sample within 1e-3 (measured 2e-4; MuJoCo starts at rest, so its first sample's power is 0).
    They were the free swimmer's loads: no net force, and a power of 0."""
    from quadroar_mj import forces

    scn = scenario.load("sediment", {"duration.periods": 2, "thermal.kT": 0.0})
    a, m = runner.run(scn, "analytic"), runner.run(scn, "mujoco")
    weight = np.array(scn.external.force)
    net, _ = forces.net(a, scn.swimmer)
    assert np.abs(net + weight).max() < 1e-12 * np.abs(weight).max()
    assert a.extra["power"].min() > 0.5 and a.t.size == m.t.size
    assert np.abs(m.extra["power"][1:] / a.extra["power"][1:] - 1).max() < 1e-3
