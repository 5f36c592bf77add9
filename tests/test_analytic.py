"""The analytic solver: the paper's continuous modes, the scallop theorem, symmetries, and accuracy."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from quadroar_mj import analytic, lie, paper, resistance
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer

PAPER = Swimmer()


def kmode(k, s0=1.0, omega=1.0):
    w = omega / k
    return Continuous(omega=omega, s0=s0, nu=(w, w, -w, -w))


def fig8(eps=0.002):
    return Continuous(omega=1.0, s0=2.5, nu=(0.5, 1 / (2 + eps), -0.5, -1 / (2 - eps)))


def at_periods(program, periods, per=1):
    return np.arange(periods * per + 1) * program.period / per


def test_k2_step_is_the_closed_form():
    s0 = PAPER.l / 5
    prog = kmode(2, s0)
    traj = analytic.integrate(PAPER, prog, at_periods(prog, 10))
    steps = np.diff(traj.position[:, 2])
    np.testing.assert_allclose(steps, paper.k2_step(s0), rtol=1e-10)
    assert np.abs(traj.position[:, :2]).max() < 1e-12
    assert lie.rotation_angle(traj.quaternion, [1, 0, 0, 0]).max() < 1e-12


def test_k2_closed_form_X3_of_t():
    """The paper's X3(t) for k = 2 (with the sign of its integral, and s' = s0 w sin(wt) / 2)."""
    s0, omega = 0.8, 1.3
    prog = kmode(2, s0, omega)
    t = np.linspace(0, 3 * prog.period, 301)[1:] - 1e-3  # off the poles of tan(wt/2)
    traj = analytic.integrate(PAPER, prog, np.concatenate([[0.0], t]))
    np.testing.assert_allclose(traj.position[1:, 2], paper.k2_x3(t, s0, omega), atol=1e-10 * s0)


@pytest.mark.parametrize("k", [1, 3, 5])
def test_odd_k_no_net_drift(k):
    prog = kmode(k, s0=PAPER.l / 5)
    traj = analytic.integrate(PAPER, prog, at_periods(prog, 3 * k, per=8))
    cycle = traj.position[:: 8 * k]
    assert np.abs(cycle).max() < 1e-10
    swing = np.abs(traj.position[:, 2]).max()
    assert swing > 1e-3  # it does move within the cycle, by O(a)


def test_k4_drifts():
    prog = kmode(4, s0=PAPER.l / 5)
    traj = analytic.integrate(PAPER, prog, at_periods(prog, 8))
    per_cycle = np.diff(traj.position[::2, 2])
    assert np.all(np.abs(per_cycle) > 0.01 * prog.s0)
    np.testing.assert_allclose(per_cycle, per_cycle[0], rtol=1e-9)
    assert abs(per_cycle[0]) < abs(paper.k2_step(prog.s0)) * 2  # k = 2 is the fastest


@dataclasses.dataclass(frozen=True)
class Reciprocal:
    """Shape path P(tau) run forward then backward: tau = (1 - cos(2 pi t / T)) / 2 goes 0 -> 1 -> 0."""

    coeffs: np.ndarray  # (5, modes): P_i(tau) = sum_j c_ij sin((j + 1) pi tau / 2)
    period: float = 2 * math.pi

    def _tau(self, t):
        w = 2 * math.pi / self.period
        return 0.5 * (1 - np.cos(w * t)), 0.5 * w * np.sin(w * t)

    def shape(self, t):
        tau, dtau = self._tau(np.asarray(t, float))
        j = np.arange(self.coeffs.shape[1]) + 1
        arg = tau[..., None] * j * np.pi / 2
        shape = np.sin(arg) @ self.coeffs.T
        rates = (np.cos(arg) * j * np.pi / 2) @ self.coeffs.T * dtau[..., None]
        return shape, rates

    def breakpoints(self, t0, t1):
        return np.empty(0)

    def stroke_range(self, t0, t1):
        return (-1.0, 1.0)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-0.5, 0.5), min_size=15, max_size=15))
def test_scallop_theorem(c):
    """Any reciprocal shape cycle returns the swimmer to its start (Purcell's scallop theorem)."""
    coeffs = np.array(c).reshape(5, 3)
    coeffs[1:] *= 4  # disk angles sweep a few radians, s stays within +-1.5
    prog = Reciprocal(coeffs)
    traj = analytic.integrate(
        PAPER, prog, np.array([0, 0.37, 0.5, 1.0]) * prog.period, settings=analytic.Settings(steps_per_period=256)
    )
    assert np.abs(traj.position[-1]).max() < 1e-10 * (1 + np.abs(traj.position).max())
    assert lie.rotation_angle(traj.quaternion[-1], [1, 0, 0, 0]) < 1e-9


def random_pose(seed):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=4)
    return rng.normal(size=3) * 10, q / np.linalg.norm(q)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_pose_equivariance(seed):
    """Rotating/translating the initial pose rotates/translates the whole trajectory."""
    x0, q0 = random_pose(seed)
    prog = fig8()
    t = at_periods(prog, 30, per=4)
    ref = analytic.integrate(PAPER, prog, t)
    moved = analytic.integrate(PAPER, prog, t, position=x0, quaternion=q0)
    expected_x = x0 + ref.position @ lie.quat_to_matrix(q0).T
    np.testing.assert_allclose(moved.position, expected_x, atol=1e-10 * np.abs(expected_x).max())
    expected_q = lie.quat_multiply(q0, ref.quaternion)
    assert lie.rotation_angle(moved.quaternion, expected_q).max() < 1e-10


def test_mirror_symmetry_x2():
    """Swapping disks 1<->2 and 3<->4 mirrors the motion through the X1-X3 plane."""
    base = Continuous(omega=1.0, s0=2.0, nu=(0.5, 0.47, -0.52, -0.49), theta0=(0.1, -0.3, 0.2, 0.4))
    mirror = Continuous(omega=1.0, s0=2.0, nu=(0.47, 0.5, -0.49, -0.52), theta0=(-0.3, 0.1, 0.4, 0.2))
    t = at_periods(base, 40, per=4)
    a = analytic.integrate(PAPER, base, t)
    b = analytic.integrate(PAPER, mirror, t)
    M = np.diag([1.0, -1.0, 1.0])
    np.testing.assert_allclose(b.position, a.position @ M, atol=1e-10 * np.abs(a.position).max())
    qa = a.quaternion * np.array([1, -1, 1, -1])  # M Q M for the reflection x2 -> -x2
    assert lie.rotation_angle(b.quaternion, qa).max() < 1e-10
    # A program symmetric under that mirror stays in the plane.
    sym = Continuous(omega=1.0, s0=3.0, nu=(0.5, 0.5, -0.49, -0.49))
    c = analytic.integrate(PAPER, sym, at_periods(sym, 40))
    assert np.abs(c.position[:, 1]).max() < 1e-11 * np.abs(c.position).max()
    assert np.abs(c.quaternion[:, [1, 3]]).max() < 1e-11


def test_pitch_through_vertical_is_smooth():
    """Synchronous disks pitch the swimmer past theta = 90 degrees without gimbal lock."""
    nu = 1.0
    prog = Continuous(omega=1.0, s0=0.0, nu=(nu, nu, nu, nu))
    t = np.linspace(0, 60 * 2 * math.pi, 6001)
    traj = analytic.integrate(PAPER, prog, t)
    a, l = PAPER.a, PAPER.l

    def w2(th):
        return -4 * a**2 * nu / (4 * a**2 + l**2 * (5 + np.cos(2 * th)))

    # angle(t) = integral of W2 over t: exact over whole disk half-turns, quadrature in between.
    fine = np.linspace(0, t[-1], 600001)
    vals = w2(nu * fine)
    cum = np.concatenate([[0], np.cumsum(0.5 * (vals[1:] + vals[:-1]) * np.diff(fine))])
    angle = np.interp(t, fine, cum)
    assert angle.min() < -2 * math.pi  # several full turns, through +-90 degrees many times
    expected = np.stack([np.cos(angle / 2), 0 * angle, np.sin(angle / 2), 0 * angle], -1)
    assert lie.rotation_angle(traj.quaternion, expected).max() < 1e-7
    assert np.abs(traj.position).max() < 1e-12
    # The roll-pitch-yaw display passes +-90 degrees in pitch; the quaternion path itself is smooth.
    rpy = traj.rpy
    assert np.abs(rpy[:, 1]).max() > math.radians(89.5)
    assert np.abs(np.diff(traj.quaternion, axis=0)).max() < 0.02


def test_quaternion_norm_drift_fig8():
    prog = fig8()
    traj = analytic.integrate(PAPER, prog, at_periods(prog, 15000, per=2))
    assert np.abs(np.linalg.norm(traj.quaternion, axis=1) - 1).max() < 1e-12


def scipy_reference(sw, prog, t, rtol=1e-12):
    def rhs(tt, y):
        shape, rates = prog.shape(np.array([tt]))
        xi = resistance.body_twist(sw, shape, rates)[0]
        q = y[3:] / np.linalg.norm(y[3:])
        dx = lie.quat_to_matrix(q) @ xi[:3]
        dq = 0.5 * lie.quat_multiply(q, np.concatenate([[0], xi[3:]]))
        return np.concatenate([dx, dq])

    sol = solve_ivp(rhs, (t[0], t[-1]), [0, 0, 0, 1, 0, 0, 0], method="DOP853", t_eval=t, rtol=rtol, atol=rtol)
    return sol.y[:3].T, sol.y[3:].T


def test_against_scipy_dop853():
    prog = fig8()
    t = at_periods(prog, 12, per=4)
    x_ref, q_ref = scipy_reference(PAPER, prog, t)
    traj = analytic.integrate(PAPER, prog, t)
    scale = np.abs(x_ref).max()
    assert np.abs(traj.position - x_ref).max() < 1e-9 * scale
    assert lie.rotation_angle(traj.quaternion, q_ref / np.linalg.norm(q_ref, axis=1)[:, None]).max() < 1e-9


def test_sixth_order_convergence():
    prog = fig8()
    t = np.array([0, 30 * prog.period])
    errs = []
    ref = analytic.integrate(PAPER, prog, t, settings=analytic.Settings(256)).position[-1]
    for n in (6, 12):
        errs.append(np.abs(analytic.integrate(PAPER, prog, t, settings=analytic.Settings(n)).position[-1] - ref).max())
    assert errs[0] / errs[1] > 40  # 2^6 = 64 for a sixth-order method


def test_steps_end_on_breakpoints():
    starts, h, record = analytic.step_grid(np.array([0.0, 0.25, 1.0, 1.1]), 0.3)
    np.testing.assert_allclose(np.cumsum(h), [0.25, 0.5, 0.75, 1.0, 1.1])
    np.testing.assert_allclose(starts, [0, 0.25, 0.5, 0.75, 1.0])
    assert list(record) == [1, -1, -1, 2, 3]


def test_batch_equals_single_runs():
    progs = [fig8(eps) for eps in np.linspace(0.001, 0.01, 6)]
    t = at_periods(progs[0], 20, per=5)
    done = []
    batch = analytic.integrate_batch(PAPER, progs, t, workers=2, progress=done.append)
    assert sorted(done) == list(range(1, 7))
    for prog, traj in zip(progs, batch, strict=True):
        single = analytic.integrate(PAPER, prog, t)
        np.testing.assert_array_equal(traj.position, single.position)
        np.testing.assert_array_equal(traj.quaternion, single.quaternion)


def test_rejects_bad_sample_times():
    with pytest.raises(ValueError, match="increasing"):
        analytic.integrate(PAPER, fig8(), np.array([0.0, 1.0, 1.0]))


def test_advance_pieces_is_integrate_over_each_copys_piece():
    """The batched step (the vector environment's) is integrate on each copy's two-knot program, bit for bit."""
    from quadroar_mj.programs import PiecewiseLinear

    rng = np.random.default_rng(7)
    sw = Swimmer()
    n, step = 5, 0.7
    x0 = rng.normal(size=(n, 3))
    q0 = rng.normal(size=(n, 4))
    q0 /= np.linalg.norm(q0, axis=1)[:, None]
    s0 = np.column_stack([rng.uniform(-1, 2, n), rng.uniform(-3, 3, (n, 4))])
    s1 = s0 + rng.uniform(-0.5, 0.5, (n, 5))
    t0 = rng.uniform(0, 50, n)
    t1 = t0 + step
    x, q, shape = analytic.advance_pieces(sw, x0, q0, s0, s1, t0, t1, 2 * np.pi / 16)
    for i in range(n):
        program = PiecewiseLinear((t0[i], t1[i]), (tuple(s0[i]), tuple(s1[i])), unit=2 * np.pi)
        traj = analytic.integrate(sw, program, np.array([t0[i], t1[i]]), position=x0[i], quaternion=q0[i])
        assert np.array_equal(x[i], traj.position[-1]) and np.array_equal(q[i], traj.quaternion[-1])
        assert np.array_equal(shape[i], traj.shape[-1])
    assert np.abs(x - x0).max() > 1e-3  # the copies moved
    with pytest.raises(ValueError, match="different numbers of steps"):
        analytic.advance_pieces(sw, x0[:2], q0[:2], s0[:2], s1[:2], t0[:2], t0[:2] + [step, 3 * step], 2 * np.pi / 16)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_disk_poses_of_a_trajectory_are_the_steppers(seed):
    """analytic.disk_poses_at (numpy, the post-processing's) against _disk_poses (compiled, the coupled
    fluids' steps) to round-off, and both against the geometry itself: each centre is X + Q r_n with Q
    from lie.quat_to_matrix (another formula) and r_n = swimmer.disk_positions, and each frame is Q times
    the rotation by theta_n about x2 (i3 = Q (sin th, 0, cos th), the normal)."""
    rng = np.random.default_rng(seed)
    sw = Swimmer(b=float(rng.uniform(2.5, 6.0)), l=float(rng.uniform(3.0, 8.0)))
    n = 7
    x = rng.normal(size=(n, 3)) * 10.0
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    shape = rng.uniform(-1.5, 1.5, (n, 5))
    centres, frames = analytic.disk_poses_at(sw, x, q, shape)
    Q, c1, f1 = np.empty((3, 3)), np.empty((4, 3)), np.empty((4, 3, 3))
    for k in range(n):
        analytic._disk_poses(x[k], q[k], sw.b, sw.l, shape[k], Q, c1, f1)
        assert np.abs(c1 - centres[k]).max() <= 1e-15 * 20.0
        assert np.abs(f1 - frames[k]).max() <= 1e-15
    R = lie.quat_to_matrix(q)
    expected = x[:, None] + np.einsum("nij,nkj->nki", R, sw.disk_positions(shape[:, 0]))
    assert np.abs(centres - expected).max() < 1e-13
    th = shape[:, 1:]
    normal = np.stack([np.sin(th), np.zeros_like(th), np.cos(th)], -1)
    assert np.abs(frames[..., 2] - np.einsum("nij,nkj->nki", R, normal)).max() < 1e-14
    assert np.abs(frames[..., 1] - R[:, None, :, 1]).max() < 1e-14  # the hinge axis is the body's x2
    eye = np.einsum("nkji,nkjl->nkil", frames, frames)
    assert np.abs(eye - np.eye(3)).max() < 1e-14
