"""The Romberg table of runs at halved steps (extrapolation.py), on a first-order method whose exact
solution is known to 1e-12: a rigid body stepped by Euler's method in its body twist, the way the MuJoCo
backend's quasi-static step moves the swimmer. The table's column 2 must be third order in both
coordinates (moves and poses), its estimate must track the true error, and misuse must be refused."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from quadroar_mj import extrapolation, lie
from quadroar_mj.trajectory import Trajectory

TIMES = np.linspace(0.0, 100.0, 201)


def twist(t):
    """A body twist (V, W) that depends on time only, as a free swimmer's depends on its shape only."""
    v = np.array([1 + 0.5 * np.cos(t), 0.3 * np.sin(t), 0.1 * np.cos(2 * t)])
    w = np.array([0.05 * np.sin(t), 0.02 * np.cos(t), 0.2 + 0.1 * np.cos(t)])
    return v, w


@functools.cache
def euler(sub: int) -> Trajectory:
    """Euler's method on SE(3), sub steps per sample interval (first order)."""
    x, q = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    xs, qs = [x], [q]
    for a, b in zip(TIMES[:-1], TIMES[1:], strict=True):
        h = (b - a) / sub
        for n in range(sub):
            v, w = twist(a + n * h)
            x = x + h * lie.quat_to_matrix(q) @ v
            q = lie.quat_multiply(q, lie.rotation_quaternion(h * w))
        xs.append(x)
        qs.append(q)
    return Trajectory(TIMES, np.array(xs), np.array(qs), np.zeros((TIMES.size, 5)))


@functools.cache
def exact() -> tuple[np.ndarray, np.ndarray]:
    def f(t, y):
        q = y[3:] / np.linalg.norm(y[3:])
        v, w = twist(t)
        return np.concatenate([lie.quat_to_matrix(q) @ v, 0.5 * lie.quat_multiply(q, np.concatenate([[0.0], w]))])

    y0 = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    sol = solve_ivp(f, (TIMES[0], TIMES[-1]), y0, t_eval=TIMES, rtol=1e-13, atol=1e-13, method="DOP853")
    q = sol.y[3:].T
    return sol.y[:3].T, q / np.linalg.norm(q, axis=1, keepdims=True)


@pytest.mark.parametrize("moves", [True, False], ids=["moves", "poses"])
def test_column_2_is_third_order_and_its_estimate_tracks_the_error(moves):
    x, q = exact()
    table = extrapolation.Romberg(column=2, moves=moves, floor=1.0)
    errors, estimates = [], []
    for k in range(5):
        raw = euler(2 * 2**k)
        table.add(raw)
        assert table.ready == (k >= 2) and table.estimated == (k >= 2)
        if table.ready:
            result = table.result()
            errors.append(np.linalg.norm(result.position - x, axis=1).max())
            assert lie.rotation_angle(result.quaternion, q).max() < 1e-5
            np.testing.assert_array_equal(result.shape, raw.shape)  # the finest run's
        if table.estimated:
            estimate = table.estimate()
            truth = np.linalg.norm(result.position - x, axis=1)
            attitude = lie.rotation_angle(result.quaternion, q)
            if k == 2:
                # the three runs alone: the column below, of the second-order error, above the third-order
                # one by a factor that grows as the steps shrink (here 14 and 38)
                assert truth.max() < estimate.position.max() < 100 * truth.max()
                assert attitude.max() < estimate.attitude.max()
            else:  # the row above: sharp
                estimates.append(estimate.position.max())
                assert estimate.position.max() == pytest.approx(truth.max(), rel=0.1)
                assert estimate.attitude.max() == pytest.approx(attitude.max(), rel=0.1)
            scale = max(np.ptp(result.position, axis=0).max(), 1.0)
            assert estimate.relative == max(estimate.position.max() / scale, estimate.attitude.max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert (ratios > 7.0).all(), ratios  # halving the step divides a third-order error by 8
    raw_ratio = (
        np.linalg.norm(euler(16).position - x, axis=1).max() / np.linalg.norm(euler(32).position - x, axis=1).max()
    )
    assert raw_ratio == pytest.approx(2.0, rel=0.05)  # the runs themselves are first order


def test_column_0_is_the_finest_run_with_the_difference_as_its_estimate():
    table = extrapolation.Romberg(column=0, moves=False, floor=1.0)
    table.add(euler(8))
    assert table.ready and not table.estimated
    table.add(euler(16))
    np.testing.assert_array_equal(table.result().position, euler(16).position)
    estimate = table.estimate()
    np.testing.assert_allclose(estimate.position, np.linalg.norm(euler(16).position - euler(8).position, axis=1))
    truth = np.linalg.norm(euler(16).position - exact()[0], axis=1).max()
    assert estimate.position.max() == pytest.approx(truth, rel=0.1)  # first order: the difference is the error


def test_the_floor_is_the_scale_of_a_path_that_stays_in_place():
    still = Trajectory(TIMES, np.zeros((TIMES.size, 3)), euler(4).quaternion, np.zeros((TIMES.size, 5)))
    table = extrapolation.Romberg(column=0, moves=True, floor=5.0)
    table.add(still)
    table.add(dataclasses.replace(still, position=still.position + [0.0, 0.0, 1e-3]))
    assert table.estimate().scale == 5.0


def test_misuse_is_refused():
    table = extrapolation.Romberg(column=2, moves=True, floor=1.0)
    with pytest.raises(ValueError, match="needs 3 runs"):
        table.result()
    table.add(euler(2))
    with pytest.raises(ValueError, match="needs 3 runs"):
        table.estimate()
    short = Trajectory(TIMES[:10], euler(4).position[:10], euler(4).quaternion[:10], np.zeros((10, 5)))
    with pytest.raises(ValueError, match="same sample times"):
        table.add(short)
    with pytest.raises(ValueError, match="column"):
        extrapolation.Romberg(column=-1, moves=True, floor=1.0)


def test_moves_compose_back_to_the_poses():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(40, 3))
    q = rng.normal(size=(40, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    x2, q2 = lie.compose_increments(x[0], q[0], lie.increments(x, q))
    np.testing.assert_allclose(x2, x, atol=1e-12)
    assert lie.rotation_angle(q2, q).max() < 1e-12
    r = rng.normal(size=(100, 3))
    r *= rng.uniform(0.0, 3.1, size=(100, 1)) / np.linalg.norm(r, axis=1, keepdims=True)  # angles below pi
    r[:3] *= [[0.0], [1e-9], [1e-5]]  # and around the series' switch
    np.testing.assert_allclose(lie.rotation_vector(lie.rotation_quaternion(r)), r, atol=1e-12)
