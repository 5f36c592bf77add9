"""The flow the swimmer drives (flowfield.py): no slip on the disks, a divergence-free field that vanishes on
a wall, the far field of the densities' moments, and the command that draws it."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import cli, flowfield

T = 0.3  # an instant of fig4_k2's stroke with every disk moving


def _at_start(name: str, **overrides):
    scn = qm.load(name, overrides=overrides)
    shape, rates = scn.program.shape(np.array([T]))
    return flowfield.at_state(scn, scn.position, scn.quaternion, shape[0], rates[0])


def _disk_points(disk, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    r, phi = 0.999 * np.sqrt(rng.uniform(0, 1, n)), rng.uniform(0, 2 * np.pi, n)
    return disk.points(r * np.cos(phi), r * np.sin(phi))


def _slip(snap, n: int = 40) -> float:
    """The largest difference between the fluid's and the disks' rigid velocity on the disks, over the
    largest disk speed."""
    top = max(np.linalg.norm(d.twist[:3]) + np.linalg.norm(d.twist[3:]) * d.radius for d in snap.disks)
    worst = 0.0
    for k, disk in enumerate(snap.disks):
        P = _disk_points(disk, n, k)
        rigid = disk.twist[:3] + np.cross(disk.twist[3:], P - disk.centre)
        worst = max(worst, np.abs(snap.velocity(P) - rigid).max())
    return worst / top


def test_stokes_flow_meets_no_slip_on_every_disk_converging_with_the_degree():
    """Measured: 3.2e-4, 2.9e-5, 3.8e-6, 3.5e-7 of the largest disk speed at degrees 1-4 (b/a = 5)."""
    slips = [_slip(_at_start("fig4_k2", **{"fluid.model": "stokes", "fluid.resolution": p})) for p in (1, 2, 3, 4)]
    assert slips[1] < 6e-5 and slips[3] < 1e-6, slips
    assert all(b < a / 4 for a, b in itertools.pairwise(slips)), slips


def test_the_other_models_slip_by_the_interactions_they_leave_out():
    """Each disk's isolated density meets no slip on its own disk exactly; with the others' flow, the
    paper's model slips by 3.5 % and Oseen's by 0.75 % (the interactions each leaves out)."""
    snap = _at_start("fig4_k2")
    for k, disk in enumerate(snap.disks):
        alone = flowfield.Snapshot([disk], snap.mu, None, "free_space")
        P = _disk_points(disk, 20, k)
        rigid = disk.twist[:3] + np.cross(disk.twist[3:], P - disk.centre)
        assert np.abs(alone.velocity(P) - rigid).max() < 1e-13
    paper, oseen = _slip(snap), _slip(_at_start("fig4_k2", **{"fluid.model": "oseen"}))
    assert 0.01 < paper < 0.06 and 0.002 < oseen < paper / 3, (paper, oseen)


def test_near_a_wall_no_slip_on_the_disks_and_on_the_wall():
    """wall_stokes, three radii off the wall: the disks slip by 4e-4 at the default resolution (their far
    degree, 2) and 4e-6 at resolution 8 (degree 4); the wall's velocity is zero, and NaN behind it."""
    default, fine = _at_start("wall_stokes"), _at_start("wall_stokes", **{"fluid.resolution": 8})
    assert _slip(default) < 1e-3 and _slip(fine) < 1e-5
    n, offset = default.walls[0, :3], default.walls[0, 3]
    rng = np.random.default_rng(3)
    centre = np.mean([d.centre for d in default.disks], axis=0)
    on_wall = centre - (centre @ n - offset) * n + rng.uniform(-6, 6, (30, 3)) * (1 - np.abs(n))
    near = default.velocity(on_wall + 0.05 * n)
    assert np.abs(default.velocity(on_wall)).max() < 1e-12 * np.abs(near).max()
    assert np.isnan(default.velocity(on_wall - 0.5 * n)).all()


def divergence(snap, P, h: float = 1e-4):
    """(the field's divergence at points P by central differences of step h, the largest gradient entry)."""
    div, grad = np.zeros(len(P)), 0.0
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        dk = (snap.velocity(P + step) - snap.velocity(P - step)) / (2 * h)
        div += dk[:, k]
        grad = max(grad, np.abs(dk).max())
    return div, grad


def test_field_is_divergence_free_and_its_rules_converge():
    snap = _at_start("fig4_k2", **{"fluid.model": "stokes"})
    rng = np.random.default_rng(1)
    centre = np.mean([d.centre for d in snap.disks], axis=0)
    P = centre + rng.uniform(-8, 8, (400, 3))
    dist = np.min([flowfield.disk_distance(P, d.centre, d.axes[:, 2], d.radius)[0] for d in snap.disks], axis=0)
    P = P[dist > 0.3][:40]
    div, grad = divergence(snap, P)
    assert np.abs(div).max() < 1e-6 * grad  # measured 1.3e-8: the differences' round-off
    # near a disk: each rule against rules refined twice over (16 times the points), and the limit onto the
    # disk: the quadrature's field off the disk extrapolates to the exact own part on it, to O(h^2)
    disk = snap.disks[1]
    n = disk.axes[:, 2]
    top = np.abs(snap.velocity(disk.centre[None])).max()
    for h in (0.2, 0.05, 0.025):
        P = disk.centre + np.array([[0, 0, 0], [0.5, 0.2, 0], [-0.3, 0.9, 0]]) @ disk.axes.T + h * n
        assert np.abs(snap.velocity(P) - snap.velocity(P, refine=2)).max() < 1e-8 * top
    # far from every disk, the coarsest rule (16 points) against the next (48): the tracers' common case
    far = centre + rng.normal(size=(300, 3)) * 12.0
    dist = np.min([flowfield.disk_distance(far, d.centre, d.axes[:, 2], d.radius)[0] for d in snap.disks], axis=0)
    far = far[dist >= flowfield.REACH[0]]
    assert len(far) > 100 and np.abs(snap.velocity(far) - snap.velocity(far, refine=1)).max() < 1e-8 * top
    p0 = disk.centre + 0.5 * disk.axes[:, 0]
    u = [snap.velocity((p0 + h * n)[None])[0] for h in (0.0, 0.025, 0.05, 0.1)]
    coarse, finer = np.abs(2 * u[2] - u[3] - u[0]).max(), np.abs(2 * u[1] - u[2] - u[0]).max()
    assert finer < 1e-2 * top and 3.2 < coarse / finer < 4.8, (coarse, finer)  # measured 7.8e-3, 3.8


def test_far_field_is_the_stresslet_of_a_force_free_swimmer():
    """No net force or torque (the frame carries none); the field falls like 1/r^2 and tends to that of the
    densities' first moment, the difference falling like 1/r; Stokes and Oseen's stresslets agree as the
    disks part, their difference falling like (a/b)^2."""
    snap = _at_start("fig4_k2", **{"fluid.model": "stokes"})
    centre = np.mean([d.centre for d in snap.disks], axis=0)
    F, D = snap.moments(centre)
    assert np.abs(F).max() < 1e-12 and np.abs(D - D.T).max() < 1e-12 * np.abs(D).max()
    rng = np.random.default_rng(2)
    e = rng.normal(size=(20, 3))
    e /= np.linalg.norm(e, axis=1)[:, None]
    errs, scaled = [], []
    for R in (100.0, 200.0, 400.0):
        u = snap.velocity(centre + R * e)
        errs.append(np.abs(u - snap.far_field(centre + R * e, centre)).max() / np.abs(u).max())
        scaled.append(np.abs(u).max() * R**2)
    assert errs[-1] < 0.03 and all(1.8 < a / b < 2.2 for a, b in itertools.pairwise(errs)), errs  # 0.099, 0.049, 0.024
    assert abs(scaled[2] / scaled[1] - 1) < 0.01, scaled

    def stresslet(model, b):
        s = _at_start("fig4_k2", **{"fluid.model": model, "geometry.b": b, "geometry.l": b})
        _, D = s.moments(np.mean([d.centre for d in s.disks], axis=0))
        S = 0.5 * (D + D.T)
        return S - np.trace(S) / 3 * np.eye(3)

    gaps = []
    for b in (5.0, 10.0, 20.0):
        exact = stresslet("stokes", b)
        gaps.append(np.linalg.norm(stresslet("oseen", b) - exact) / np.linalg.norm(exact))
    assert gaps[0] < 0.01 and all(3.0 < a / b < 5.0 for a, b in itertools.pairwise(gaps)), gaps


def test_flow_of_a_scenario_and_of_its_trajectory_agree():
    scn = qm.load("fig4_k2", overrides={"duration.periods": 1})
    traj = qm.run(scn, backend="analytic")
    t = float(traj.t[7])
    points = np.array([[0.0, 8.0, 1.0], [12.0, -3.0, 2.0]])
    # the run to t alone steps on another grid than the whole run's: the poses agree to the solver's error
    assert np.allclose(qm.flow(traj, t, points), qm.flow(scn, t, points), rtol=1e-6, atol=1e-12)
    with pytest.raises(ValueError, match="not a sample"):
        qm.flow(traj, t + 1e-3, points)


def test_the_flow_of_a_pushed_swimmer_is_its_force_stokeslet_far_away():
    """A held swimmer under an external force (at a body offset) pushes the fluid with exactly that force
    and its torque (the disks' loads of its motion M F), and its flow falls onto the force's Stokeslet: 5.6e-3,
    3.2e-4 and 3.3e-5 off at r = 1e2, 1e3, 1e4 (the force dipole next, falling faster by r). Control: the
    free swimmer's flow (no push) is 1e3 times weaker there, and no Stokeslet."""
    text = "program: {kind: hold}\nduration: {periods: 1}\nfluid: {model: stokes}\n"
    push = np.array([0.3, -0.2, -1.0])
    pushed = qm.loads(text + f"external: {{force: {push.tolist()}, offset: [0, 0, -1.0]}}\n")
    snap = flowfield.snapshot(pushed, 0.0)
    F, D = snap.moments()
    torque = np.array([D[2, 1] - D[1, 2], D[0, 2] - D[2, 0], D[1, 0] - D[0, 1]])
    assert np.abs(F - push).max() < 1e-12 and np.abs(torque - np.cross([0, 0, -1.0], push)).max() < 1e-12
    rng = np.random.default_rng(0)
    d = rng.normal(size=(20, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    errors = []
    for r in (1e2, 1e3, 1e4):
        u = snap.velocity(r * d)
        stokeslet = (push + (d @ push)[:, None] * d) / (8.0 * np.pi * r)
        errors.append(np.abs(u - stokeslet).max() / np.abs(stokeslet).max())
    assert errors[-1] < 1e-4 and errors[0] > errors[1] > errors[2], errors
    free = flowfield.snapshot(qm.loads(text), 0.0).velocity(1e4 * d)
    assert np.abs(free).max() < 1e-3 * np.abs(stokeslet).max()


def test_flow_command_draws_and_refuses_bad_input(tmp_path, capsys):
    out = tmp_path / "flow.png"
    argv = ["flow", "fig4_k2", "--set", "fluid.model=stokes", "--time", "0.3", "--grid", "60", "-o", str(out), "-q"]
    assert cli.main(argv) == 0 and out.stat().st_size > 10_000
    for bad, key in (
        (["--grid", "5"], "--grid"),
        (["--time", "-1"], "--time"),
        (["--extent", "nan"], "--extent"),
        (["--plane", "x1x4"], "--plane"),
    ):
        code = cli.main(["flow", "fig4_k2", *bad, "-o", str(tmp_path / "bad.png"), "-q"])
        err = capsys.readouterr().err
        assert code == 2 and key in err and len(err.strip().splitlines()) == 1, err
    # a swimmer under an external force (the gallery's sediment, beside a wall) has its flow too
    assert cli.main(["flow", "sediment", "--grid", "40", "-o", str(tmp_path / "pushed.png"), "-q"]) == 0


def test_tracers_converge_at_fourth_order():
    """RK4 on the swimmer's own motion: over one period of fig4_k2, the error against 64 steps falls 18x
    from 8 to 16 steps (measured 1.1e-5 -> 5.9e-7 a, Stokes flow)."""
    from quadroar_mj import tracers

    scn = qm.load("fig4_k2")
    points = tracers.cloud(scn, 30, seed=1)
    times = np.array([0.0, scn.program.period])
    ends = {n: tracers.advect(scn, points, times, steps_per_period=n)[-1] for n in (8, 16, 64)}
    e8, e16 = (np.abs(ends[n] - ends[64]).max() for n in (8, 16))
    assert e16 < 1e-5 and e8 / e16 > 10, (e8, e16)
    assert np.abs(ends[64] - points).max() > 0.05  # they moved


def test_a_reciprocal_stroke_brings_the_tracers_back_and_far_ones_barely_move(reciprocal):
    """Kinematic reversibility: every shape variable a function of cos(wt) alone, so the stroke retraces its
    path and the fluid returns after a period; the fig4_k2 stroke (not reciprocal) does not bring it back.
    A tracer's excursion falls like 1/r^2 (the stresslet) with its distance."""
    from quadroar_mj import tracers

    scn = reciprocal({"fluid.model": "stokes"})
    points = tracers.cloud(scn, 20, seed=2)
    times = np.array([0.0, 0.5, 1.0]) * scn.program.period
    back = tracers.advect(scn, points, times, steps_per_period=32)
    assert np.abs(back[1] - points).max() > 0.05 and np.abs(back[-1] - points).max() < 1e-6
    loop = qm.load("fig4_k2", overrides={"fluid.model": "stokes"})
    moved = tracers.advect(loop, points, times, steps_per_period=32)[-1]
    assert np.abs(moved - points).max() > 1e4 * np.abs(back[-1] - points).max()
    far = np.array([[20.0, 0.0, 0.0], [0.0, 20.0, 0.0], [80.0, 0.0, 0.0], [0.0, 80.0, 0.0]])
    half = tracers.advect(scn, far, times[:2], steps_per_period=32)[-1] - far
    ratio = np.linalg.norm(half[:2], axis=1) / np.linalg.norm(half[2:], axis=1)
    # at 80 a: 7e-3 a over the half stroke of 2 a (measured), 14-16 times less than at 20 a
    assert np.all((12 < ratio) & (ratio < 20)) and np.abs(half[2:]).max() < 0.01, ratio


def test_mixing_measure_and_drift():
    from quadroar_mj import tracers

    rng = np.random.default_rng(4)
    points = rng.uniform(0, 4, (20000, 3))
    values = np.where(points[:, 2] < 2, -1.0, 1.0)
    assert tracers.scalar_variance(points, values, 1.0) == pytest.approx(1.0 - values.mean() ** 2)
    shuffled = rng.permutation(values)  # fully mixed: about 1 / (312 tracers a cell)
    assert tracers.scalar_variance(points, shuffled, 1.0) < 0.01
    mean, volume = tracers.drift(points, points + [0.1, 0.0, 0.0], 64.0)
    assert np.allclose(mean, [0.1, 0, 0]) and np.allclose(volume, [6.4, 0, 0])


def test_render_draws_the_tracers(tmp_path):
    from quadroar_mj import rendering, tracers

    scn = qm.load("fig4_k2", overrides={"duration.periods": 1})
    out = tmp_path / "tracers.gif"
    assert qm.render(scn, out, backend="analytic", max_frames=3, tracers=40) == 3
    t = rendering.frame_times(scn, fps=30.0, speed=1.0, max_frames=3)
    paths = tracers.paths(scn, t, 40)
    replay = rendering.Replay(scn.swimmer, qm.run(scn, "analytic", t=t), tracers=paths)
    try:
        replay.frame(2)
        kinds = [int(replay.renderer.scene.geoms[k].type) for k in range(replay.renderer.scene.ngeom)]
    finally:
        replay.close()
    import mujoco

    assert kinds.count(int(mujoco.mjtGeom.mjGEOM_SPHERE)) >= 40
    with pytest.raises(ValueError, match="tracers"):
        tracers.paths(scn, t, 0)
    from quadroar_mj.cli import render

    assert render.MAX_TRACERS == tracers.MAX_TRACERS
