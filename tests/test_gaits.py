"""Small-amplitude theory of strokes (gaits.py): the connection's curvature predicts what a small loop in
shape space achieves, with a remainder of third order; the dissipation metric gives every run's power."""

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import analytic, gaits, lie
from quadroar_mj.fluids import MODELS

SHAPE0 = np.array([1.0, 0.3, -0.2, 0.5, 0.1])  # a generic shape: no symmetry to make a term vanish


def _loop_motion(sw, i, j, size, fluid=None):
    """The swimmer's net move over one period of the small loop: (body-frame displacement, rotation
    vector), at the start's attitude."""
    prog = gaits.small_loop(SHAPE0, i, j, size)
    traj = analytic.integrate(sw, prog, np.linspace(0.0, prog.period, 33), fluid=fluid)
    Q0 = lie.quat_to_matrix(traj.quaternion[0])
    turn = lie.quat_multiply(lie.quat_conj(traj.quaternion[0]), traj.quaternion[-1])
    return np.concatenate([Q0.T @ (traj.position[-1] - traj.position[0]), lie.rotation_vector(turn)])


@pytest.mark.parametrize("i, j", [(0, 1), (1, 2), (0, 3), (2, 4)])
def test_a_small_loop_moves_the_swimmer_by_its_area_times_the_curvature(i, j):
    """Net move = pi eps^2 F_ij(r0) + O(eps^3): the relative remainder falls at least linearly in eps
    (its order measured 3.4-4.0 over these planes: a circle cancels part of the third), and the curvature
    (finite differences of the connection plus the Lie bracket) is independent of the integrator that
    moves the swimmer."""
    sw = qm.load("fig4_k2").swimmer
    F = gaits.curvature(sw, SHAPE0, i, j)
    assert np.abs(F).max() > 1e-3
    errors = []
    for eps in (0.08, 0.04, 0.02):
        moved = _loop_motion(sw, i, j, eps)
        errors.append(np.abs(moved / (np.pi * eps**2) - F).max() / np.abs(F).max())
    assert errors[-1] < 0.02, errors
    orders = [2 + np.log2(a / b) for a, b in zip(errors[:-1], errors[1:], strict=True)]
    assert min(orders) > 2.8, orders  # the remainder is third order in eps (or better)


def test_without_the_lie_bracket_the_prediction_misses():
    """The control: in the (s, th_1) plane the bracket [A_s, A_1] is 0.24 % of the curvature; a loop of
    radius 0.005 resolves it (measured: 7.8e-5 off with the bracket, 2.3e-3 without)."""
    sw = qm.load("fig4_k2").swimmer
    i, j, eps = 0, 1, 0.005
    A = gaits.connection(sw, SHAPE0)
    F = gaits.curvature(sw, SHAPE0, i, j)
    without = F - gaits.bracket(A[:, i], A[:, j])
    moved = _loop_motion(sw, i, j, eps) / (np.pi * eps**2)
    assert np.abs(moved - without).max() > 10 * np.abs(moved - F).max()


def test_the_connection_in_stokes_flow_is_the_solvers_twist():
    sw = qm.load("fig4_k2").swimmer
    stokes = MODELS["stokes"](1.0)
    A = gaits.connection(sw, SHAPE0, stokes)
    rates = np.array([0.3, -1.0, 0.2, 0.5, 0.7])
    twist = analytic.PoseTwist(sw, stokes)
    dx, dq = twist(np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), SHAPE0, rates)
    np.testing.assert_allclose(A @ rates, np.concatenate([dx, 2 * dq[1:]]), atol=1e-12)
    with pytest.raises(ValueError, match="depends on the pose"):
        gaits.connection(sw, SHAPE0, MODELS["walls"](1.0, np.array([[0.0, 0.0, 1.0, -10.0]])))


@pytest.mark.parametrize("fluid", [None, "oseen", "stokes"])
def test_the_dissipation_metric_gives_every_runs_power(fluid):
    """P(t) = r'^T G(r) r' at every sample of a run (forces.py's power array, computed another way: the
    world-frame wrenches at the solver's twists); G symmetric positive definite."""
    overrides = {"duration.periods": 1}
    if fluid:
        overrides["fluid.model"] = fluid
    scn = qm.load("fig4_k2", overrides=overrides)
    traj = qm.run(scn, backend="analytic")
    shape, rates = scn.program.shape(traj.t)
    model = None if fluid is None else scn.fluid()
    for k in (3, 11, 27):
        G = gaits.dissipation_metric(scn.swimmer, shape[k], model)
        np.testing.assert_allclose(G, G.T, atol=1e-12 * np.abs(G).max())
        assert np.linalg.eigvalsh(G).min() > 0
        assert rates[k] @ G @ rates[k] == pytest.approx(traj.extra["power"][k], rel=1e-10)


def test_small_loop_checks_its_plane():
    with pytest.raises(ValueError, match="two different"):
        gaits.small_loop(SHAPE0, 1, 1, 0.1)


@pytest.mark.parametrize("component", [0, 2, 5])  # x1, x3 and yaw
def test_the_best_small_stroke_is_shapere_and_wilczeks(component):
    """The small-amplitude optimum: the largest eigenvalue of the curvature against the dissipation
    metric (G^-1 F^c), over 2 omega, is the most move per unit energy a small loop gets. The loop it
    names gets it (measured in a run, to 1e-3), the optimiser (scipy's L-BFGS over the loop's ten
    coefficients, each candidate an analytic run) finds it to 1 % (measured: 0.99999, 0.999999, 0.9955),
    and a random loop falls well short (the control)."""
    sw = qm.load("fig4_k2").swimmer
    eps = 0.01
    best, a, b = gaits.shapere_wilczek(sw, SHAPE0, component)
    moved, energy = gaits.move_and_energy(sw, gaits.loop(SHAPE0, a, b, eps), component)
    assert moved > 0 and moved / energy == pytest.approx(best, rel=1e-3)
    found, _, _ = gaits.best_small_loop(sw, SHAPE0, component, eps)
    assert found == pytest.approx(best, rel=0.01) and found <= best * (1 + 1e-3)
    rng = np.random.default_rng(7)
    x = rng.normal(size=10)
    x /= np.linalg.norm(x)
    moved, energy = gaits.move_and_energy(sw, gaits.loop(SHAPE0, x[:5], x[5:], eps), component)
    assert abs(moved / energy) < 0.9 * best
