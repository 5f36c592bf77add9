"""The Stokes model (stokes.py, fluid.Stokes): thin rigid disks in unbounded Stokes flow, every interaction.

Held to exact solutions (an isolated disk), to analytic far fields (the Oseen tensor, and with the disks'
Faxen correction), to its own convergence in the resolution, to an independent second method
(regularized Stokeslets, Cortez 2001, extrapolated in the grid spacing), and to a converged spectral
Galerkin reference of the swimmer (the k = 2 step, -0.3414 s0 at b/a = l/a = 5 and s0 = l/2).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadroar_mj import analytic, fluid, lie, paper, resistance, scenario, stokes
from quadroar_mj.mj import run as mb
from quadroar_mj.programs import Continuous
from quadroar_mj.scene import Scene
from quadroar_mj.swimmer import Swimmer


def rotation_about_y(theta):
    out = np.empty((3, 3))
    resistance.disk_frame(theta, out)
    return out


def random_frame(rng):
    q = rng.normal(size=4)
    return lie.quat_to_matrix(q / np.linalg.norm(q))


def swimmer_disks(sw, shape, rpy=(0.0, 0.0, 0.0), x=(0.0, 0.0, 0.0)):
    """World centres, frames and radii of the swimmer's disks at a shape and pose."""
    Q = lie.quat_to_matrix(lie.rpy_to_quat(np.asarray(rpy, dtype=float)))
    frames = np.array([Q @ rotation_about_y(th) for th in shape[1:]])
    return np.asarray(x) + sw.disk_positions(shape[0]) @ Q.T, frames, np.full(4, sw.a)


def off_diagonal(R, n=4):
    out = R.copy()
    for k in range(n):
        out[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = 0.0
    return out


@pytest.mark.parametrize("degree", [1, 2, 4, 6])
def test_an_isolated_disk_is_exact_at_every_resolution(degree):
    """16 mu a broadside, 32/3 mu a edgewise, 32/3 mu a^3 for every rotation, no coupling (Happel &
    Brenner 5-4.29), at any orientation, radius and viscosity."""
    rng = np.random.default_rng(degree)
    a, mu = 1.7, 0.3
    E = random_frame(rng)
    R = stokes.Solver(mu, stokes.Resolution(degree)).resistance([[1.0, -2.0, 0.5]], E[None], [a])
    exact = np.zeros((6, 6))
    exact[:3, :3] = E @ np.diag([32 / 3, 32 / 3, 16.0]) @ E.T * mu * a
    exact[3:, 3:] = np.eye(3) * 32 / 3 * mu * a**3
    assert np.abs(R - exact).max() < 1e-10 * np.abs(exact).max()


def test_the_self_block_is_symmetric_and_rests_on_polynomial_velocities():
    """self_block raises unless each basis density's velocity is a polynomial of its degree on the disk
    (Galin's theorem for the Stokeslet) and the block is symmetric, both to 1e-12; the single layer it
    discretises is positive definite."""
    for degree in (3, 5):
        assert np.linalg.eigvalsh(stokes.self_block(degree)).min() > 0
    # the orthonormal basis: int P_i P_j w dA = delta_ij on a rule finer than the one that built it
    xi, eta, w = stokes.disk_rule(40, 48)
    P = stokes.basis_values(5, xi, eta)
    np.testing.assert_allclose(P.T @ (w[:, None] * P), np.eye(P.shape[1]), atol=1e-12)


def test_the_symmetric_rule_is_exact_to_degree_7_on_12_points_and_is_the_default():
    """symmetric_rule integrates every monomial of degree <= 7 against the edge weight as a fine product
    rule does (and not degree 8: it is no more than it says), with positive weights and points inside the
    disk; the default resolution uses it, a resolution with points given the product rule."""
    x, y, w = stokes.symmetric_rule()
    xf, yf, wf = stokes.disk_rule(12, 40)
    assert x.size == 12 and np.all(w > 0) and np.all(x**2 + y**2 < 1)

    def worst(d):
        return max(abs(w @ (x**i * y ** (d - i)) - wf @ (xf**i * yf ** (d - i))) for i in range(d + 1))

    assert max(worst(d) for d in range(8)) < 1e-14
    assert worst(8) > 1e-3
    assert stokes.Solver(1.0)._w.size == 12
    assert stokes.Solver(1.0, stokes.Resolution(2, 2, 8))._w.size == 16


def test_the_moments_vanish_exactly_past_degree_1_and_the_solve_skips_unloaded_rows():
    """The rigid motions load only the densities of degree <= 1 (their moments past those are zero by
    orthogonality, and set to exact zeros); the solve orders the unloaded rows first and skips them, and
    each column's zeros above its first load. It must equal B^T A^-1 B for any zero rows, and for counts
    that are not multiples of its four-way unrolling."""
    mom = stokes.moments(4)
    x, y, w = stokes.disk_rule(12, 24)  # a finer rule than the one that built them
    P = stokes.basis_values(4, x, y)
    np.testing.assert_allclose(mom, np.stack([w @ P, (w * x) @ P, (w * y) @ P]), atol=1e-13)
    assert not mom[0, 1:].any() and not mom[1:, 3:].any() and np.all(mom[1:, 1:3].any(axis=0))
    rng = np.random.default_rng(5)
    for n, m, zero in ((7, 5, [1, 4]), (9, 3, []), (13, 6, [0, 2, 3, 12]), (6, 6, range(5))):
        M = rng.normal(size=(n, n))
        A = M @ M.T + n * np.eye(n)
        B = rng.normal(size=(n, m))
        B[list(zero)] = 0.0
        B[: n // 2, 0] = 0.0  # a column whose loads start late (a later disk's): its sums skip the zeros
        R = np.empty((m, m))
        assert stokes.cholesky_solve_gram(A.copy(), B, R)
        np.testing.assert_allclose(R, B.T @ np.linalg.solve(A, B), rtol=1e-12, atol=1e-14)
    assert not stokes.cholesky_solve_gram(-np.eye(4), np.ones((4, 2)), np.empty((2, 2)))


def test_the_cholesky_factor_two_columns_at_a_time_is_numpys_and_finds_every_non_positive_pivot():
    """cholesky takes two columns and four rows at a time: it must equal numpy's factor at every size
    (odd sizes end on a single column; row counts that are not multiples of four end on single rows), and
    say False when the pivot fails at the first or the second column of a pair, or at an odd last one."""
    rng = np.random.default_rng(11)
    for n in (*range(1, 10), 72, 73):
        M = rng.normal(size=(n, n))
        A = M @ M.T + n * np.eye(n)
        L = A.copy()
        L[np.triu_indices(n, 1)] = np.nan  # above the diagonal is not read
        assert stokes.cholesky(L)
        np.testing.assert_allclose(np.tril(L), np.linalg.cholesky(A), rtol=1e-12, atol=1e-12)
    for n, bad in ((6, 2), (6, 3), (7, 6), (8, 0)):
        A = np.eye(n)
        A[bad, bad] = -1.0
        assert not stokes.cholesky(A.copy()), (n, bad)


def two_disks(distance, degree, thetas=(0.4, -1.1), direction=(1.0, 0.3, -0.2), radial=None, angular=None):
    d = np.asarray(direction) / np.linalg.norm(direction)
    centres = np.array([[0.0, 0.0, 0.0], distance * d])
    frames = np.array([rotation_about_y(t) for t in thetas])
    return stokes.Solver(1.0, stokes.Resolution(degree, radial, angular)).resistance(centres, frames, np.ones(2))


@pytest.mark.parametrize("distance", [2.5, 4.0, 10.0])
def test_interactions_converge_geometrically_with_the_degree(distance):
    """The interaction part (R less the isolated disks) against a fine solution: each degree divides the
    error by a factor that grows with the distance (measured: 8 at rim gap 0.5 a, 19 at 2 a, 100 at 8 a)."""
    free = two_disks(1e9, 1)
    fine = two_disks(distance, 8, radial=14, angular=28)
    scale = np.abs(fine - free).max()
    errors = [np.abs(two_disks(distance, p) - fine).max() / scale for p in (1, 2, 3, 4, 5)]
    floor = 1e-12
    ratios = [e0 / max(e1, floor) for e0, e1 in zip(errors, errors[1:], strict=False) if e1 > 100 * floor]
    assert ratios and min(ratios) > 4.0, errors
    assert errors[0] < 0.01 and errors[-1] < 1e-5


@pytest.mark.parametrize("ba", [3.0, 5.0])
def test_the_default_resolution_is_within_1e_4_of_converged_on_the_swimmer(ba):
    """At b/a = l/a = 3 and 5, for random shapes over the whole stroke range (the nearest disks 4 a apart
    centre to centre at b/a = 3)."""
    sw = Swimmer(a=1.0, b=ba, l=ba)
    rng = np.random.default_rng(int(ba))
    default = stokes.Solver(1.0)
    fine = stokes.Solver(1.0, stokes.Resolution(7, 12, 24))
    for k in range(5):
        s = sw.stroke_min if k == 0 else rng.uniform(sw.stroke_min, sw.stroke_max)
        disks = swimmer_disks(sw, np.array([s, *rng.uniform(-np.pi, np.pi, 4)]))
        ref = fine.resistance(*disks)
        interaction = np.abs(off_diagonal(ref)).max()
        assert np.abs(default.resistance(*disks) - ref).max() < 1e-4 * interaction


def oseen(d):
    r = np.linalg.norm(d)
    return (np.eye(3) + np.outer(d, d) / r**2) / (8 * np.pi * r)


def in_plane_laplacian(f, x, normal, h=1e-2):
    e1 = np.cross(normal, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    return sum((f(x + h * e) - 2 * f(x) + f(x - h * e)) / h**2 for e in (e1, e2))


def test_the_far_field_is_the_oseen_tensor_with_the_disks_faxen_correction():
    """The translational mobility between two disks, M_12 (from M = R^-1), tends to the Oseen tensor with
    an error falling like (a/d)^2; adding each disk's second moment of its density, (a^2/6) times the
    Laplacian in its own plane (a disk's <xi^2> = a^2/3), leaves an error falling like (a/d)^4."""
    thetas = (0.4, -1.1)
    normals = [rotation_about_y(t)[:, 2] for t in thetas]
    plain, faxen = [], []
    distances = (6.0, 12.0, 24.0)
    for dist in distances:
        d = np.array([-dist, 0.0, 0.0])  # X_1 - X_2
        M12 = np.linalg.inv(two_disks(dist, 6, thetas=thetas, direction=(1.0, 0.0, 0.0)))[:3, 6:9]
        corrected = oseen(d) + sum(in_plane_laplacian(oseen, d, n) for n in normals) / 6.0
        plain.append(np.abs(M12 - oseen(d)).max() / np.abs(oseen(d)).max())
        faxen.append(np.abs(M12 - corrected).max() / np.abs(oseen(d)).max())
    plain_order = np.log2(np.array(plain[:-1]) / plain[1:])
    faxen_order = np.log2(np.array(faxen[:-1]) / faxen[1:])
    assert np.all(np.abs(plain_order - 2.0) < 0.1), plain
    assert np.all(faxen_order > 3.7), faxen
    assert plain[0] < 0.03 and faxen[0] < 1e-3


def test_far_apart_it_is_free_space():
    sw = Swimmer(a=1.0, b=1e6, l=1e6)
    disks = swimmer_disks(sw, np.array([0.5, 0.3, -0.2, 1.0, 2.0]))
    R = fluid.Stokes(1.3).resistance(*disks)
    free = fluid.FreeSpace(1.3).resistance(*disks)
    for n in range(4):
        assert np.abs(R[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] - free[n]).max() < 1e-6 * np.abs(free[n]).max()
    assert np.abs(off_diagonal(R)).max() < 1e-5 * np.abs(R).max()


@settings(max_examples=25, deadline=None)
@given(
    ba=st.sampled_from([3.0, 5.0, 10.0]),
    frac=st.floats(0.0, 1.0),
    thetas=st.lists(st.floats(-np.pi, np.pi), min_size=4, max_size=4),
    rpy=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
)
def test_it_is_symmetric_positive_definite_and_frame_indifferent(ba, frac, thetas, rpy):
    sw = Swimmer(a=1.0, b=ba, l=ba)
    shape = np.array([sw.stroke_min + frac * (sw.stroke_max - sw.stroke_min), *thetas])
    model = fluid.Stokes(1.0)
    R = model.resistance(*swimmer_disks(sw, shape, rpy=rpy, x=(1.0, 2.0, -3.0)))
    assert np.abs(R - R.T).max() < 1e-13 * np.abs(R).max()
    assert np.linalg.eigvalsh(R).min() > 0
    R0 = model.resistance(*swimmer_disks(sw, shape))
    Q = lie.quat_to_matrix(lie.rpy_to_quat(np.asarray(rpy)))
    T = np.kron(np.eye(8), Q)
    np.testing.assert_allclose(T.T @ R @ T, R0, atol=1e-11 * np.abs(R0).max())


# --- an independent second method: regularized Stokeslets (Cortez 2001; Cortez, Fauci & Medovikov 2005)


def ring_points(rings):
    """Points on the unit disk in rings of spacing h = 1/rings (about 2 pi r / h points on ring r)."""
    h = 1.0 / rings
    pts = []
    for k in range(rings):
        r = (k + 0.5) * h
        m = max(1, round(2 * np.pi * r / h))
        phi = (np.arange(m) + 0.5) * 2 * np.pi / m
        pts.append(np.stack([r * np.cos(phi), r * np.sin(phi)], axis=-1))
    return np.concatenate(pts), h


def regularized_stokeslet_resistance(centres, frames, rings, blob=0.3):
    """Grand resistance of unit disks by regularized Stokeslets of size blob * h at ring points: the point
    forces that give every point its disk's rigid velocity."""
    loc, h = ring_points(rings)
    eps2 = (blob * h) ** 2
    X = np.concatenate([c + loc[:, :1] * E[:, 0] + loc[:, 1:] * E[:, 1] for c, E in zip(centres, frames, strict=True)])
    m, n = len(loc), len(centres)
    d = X[:, None, :] - X[None, :, :]
    r2 = (d**2).sum(-1)[..., None, None]
    S = ((r2 + 2 * eps2) * np.eye(3) + d[..., :, None] * d[..., None, :]) / (8 * np.pi * (r2 + eps2) ** 1.5)
    S = S.transpose(0, 2, 1, 3).reshape(3 * m * n, 3 * m * n)
    rigid = np.zeros((3 * m * n, 6 * n))
    for k in range(n):
        for i in range(k * m, (k + 1) * m):
            rel = X[i] - centres[k]
            rigid[3 * i : 3 * i + 3, 6 * k : 6 * k + 3] = np.eye(3)
            rigid[3 * i : 3 * i + 3, 6 * k + 3 : 6 * k + 6] = -np.array(
                [[0, -rel[2], rel[1]], [rel[2], 0, -rel[0]], [-rel[1], rel[0], 0]]
            )
    return rigid.T @ np.linalg.solve(S, rigid)


def test_regularized_stokeslets_agree_on_the_interactions_of_the_swimmers_disks():
    """The interaction part, as the mobility between disks (the off-diagonal blocks of M = R^-1: exactly
    what the disks do to each other), at b/a = l/a = 5 for a random shape: regularized Stokeslets at
    spacings h = 1/6, 1/9, 1/12, extrapolated to h = 0 (error a + b h + c h^2), agree with the Galerkin
    solution to 0.1 %, the unextrapolated finest grid to 0.2 % (measured 0.0006-0.003 % and 0.008-0.03 %;
    the issue asks for 0.5 %). Their isolated disk is still several percent off at these spacings, which is
    why the comparison is on the interactions."""
    sw = Swimmer()
    rng = np.random.default_rng(5)
    centres, frames, _ = swimmer_disks(sw, np.array([rng.uniform(0, sw.l), *rng.uniform(-np.pi, np.pi, 4)]))
    pairs = [(0, 2), (0, 3), (0, 1)]  # front-rear, diagonal, front flange
    Mg = np.linalg.inv(stokes.Solver(1.0, stokes.Resolution(5)).resistance(centres, frames, np.ones(4)))
    hs = np.array([1 / 6, 1 / 9, 1 / 12])
    runs = [np.linalg.inv(regularized_stokeslet_resistance(centres, frames, round(1 / h))) for h in hs]
    fit = np.stack([np.ones(3), hs, hs**2], axis=1)
    extrapolated = np.linalg.solve(fit, np.stack(runs).reshape(3, -1))[0].reshape(Mg.shape)
    for m, n in pairs:
        block = (slice(6 * m, 6 * m + 6), slice(6 * n, 6 * n + 6))
        scale = np.abs(Mg[block]).max()
        assert np.abs(extrapolated[block] - Mg[block]).max() < 1e-3 * scale
        assert np.abs(runs[-1][block] - Mg[block]).max() < 2e-3 * scale


# --- the swimmer in Stokes flow


def test_the_k2_step_matches_a_converged_stokes_solution():
    """s0 = l/2 at b/a = l/a = 5: -0.3414 s0 per period in Stokes flow (a converged spectral Galerkin
    reference of the four disks), against the paper's (5 - 2 sqrt 6) pi s0 = 0.3174 s0, i.e. the
    paper's model is 7.0 % short; the leading-order oseen model is 1.3 % long."""
    sw = Swimmer()
    prog = Continuous(omega=1.0, s0=sw.l / 2, nu=(0.5, 0.5, -0.5, -0.5))
    t = np.array([0.0, prog.period])
    step = {}
    for name in ("stokes", "oseen"):
        traj = analytic.integrate(sw, prog, t, fluid=fluid.make(name, mu=1.0))
        step[name] = traj.position[-1, 2] / prog.s0
    closed = paper.k2_step(1.0)
    assert abs(step["stokes"] / -0.3414 - 1) < 2e-4
    assert abs(closed / step["stokes"] - 1 + 0.070) < 1e-3
    assert abs(step["oseen"] / step["stokes"] - 1 - 0.013) < 1e-3


def test_the_stokes_magnus_path_is_the_runge_kutta_path():
    """A shape-only fluid runs on the Magnus path; the Runge-Kutta path at the current pose, the one walls
    need, gives the same trajectory (checked through a pose-dependent wrapper)."""

    class PoseDependent(fluid.Stokes):
        pose_dependent = True

    sw = Swimmer()
    scn = scenario.load(scenario_path("fig5a_stokes"))
    t = analytic.sample_times(scn.program, periods=3, samples_per_period=4)
    magnus = analytic.integrate(sw, scn.program, t, fluid=fluid.Stokes(1.0))
    rk = analytic.integrate(sw, scn.program, t, fluid=PoseDependent(1.0), settings=analytic.Settings(32))
    size = np.ptp(magnus.position, axis=0).max()
    assert np.abs(magnus.position - rk.position).max() < 1e-6 * size


def scenario_path(name):
    from quadroar_mj import paths

    return paths.SCENARIOS / f"{name}.yaml"


@pytest.mark.parametrize("name", ["direct", "fig5a_stokes"])
def test_both_backends_agree_with_stokes(name):
    """MuJoCo (native and Python callbacks) against the analytic solver with the Stokes model: within
    0.5 % of the path's size over 10 periods (measured 0.25 % on fig5a_stokes)."""
    scn = scenario.load(scenario_path(name))
    t = analytic.sample_times(scn.program, periods=10, samples_per_period=8)
    kw = {"position": scn.position, "quaternion": scn.quaternion}
    model = fluid.Stokes(scn.swimmer.mu)
    an = analytic.integrate(scn.swimmer, scn.program, t, fluid=model, **kw)
    for drag in ("native", "callback"):
        mj = mb.integrate(scn.swimmer, scn.program, t, fluid=model, drag=drag, **kw)
        size = max(np.ptp(an.position, axis=0).max(), scn.swimmer.a)
        assert np.abs(mj.position - an.position).max() < 0.005 * size
        assert lie.rotation_angle(mj.quaternion, an.quaternion).max() < 0.005


def test_scenario_keys():
    base = {
        "fluid": {"model": "stokes"},
        "program": {"kind": "continuous", "omega": 1.0, "s0": 1.0, "nu": [0.5, 0.5, -0.5, -0.5]},
        "duration": {"periods": 1},
    }
    scn = scenario.from_dict(base)
    assert scn.fluid_model == "stokes" and scn.fluid_resolution is None
    assert scn.mujoco.drag == "plugin"  # the compiled entry point (stokes.solver.coupled_wrench_cfunc)
    assert scenario.from_dict({**base, "mujoco": {"drag": "callback"}}).mujoco.drag == "callback"
    with pytest.raises(scenario.ScenarioError, match="mujoco.drag"):
        scenario.from_dict({**base, "mujoco": {"drag": "actuators"}})
    assert scn.fluid().degree == stokes.DEFAULT_DEGREE
    fine = scenario.from_dict({**base, "fluid": {"model": "stokes", "resolution": 5}})
    assert fine.fluid().degree == 5
    for bad, key in [
        ({"fluid": {"model": "stokes", "resolution": 0}}, "fluid.resolution"),
        ({"fluid": {"model": "stokes", "resolution": 12}}, "fluid.resolution"),
        ({"fluid": {"model": "stokes", "resolution": 2.5}}, "fluid.resolution"),
        ({"fluid": {"model": "oseen", "resolution": 3}}, "fluid.resolution"),
    ]:
        with pytest.raises(scenario.ScenarioError, match=key):
            scenario.from_dict({**base, **bad})
    with pytest.raises(ValueError, match="degree"):
        stokes.Resolution(0)
    near = scenario.from_dict({**base, "scene": "wall"})  # near walls: Blake's images, the wall degree
    model = near.fluid()
    assert model.walls is not None and model.pose_dependent and model.degree == stokes.DEFAULT_WALL_DEGREE
    assert near.mujoco.drag == "plugin"  # the near-wall resistance in C (mj/native/stokes_walls.c)
    walled = {**base, "scene": "wall"}
    assert scenario.from_dict({**walled, "mujoco": {"drag": "callback"}}).mujoco.drag == "callback"
    with pytest.raises(scenario.ScenarioError, match="mujoco.drag"):
        scenario.from_dict({**walled, "mujoco": {"drag": "actuators"}})


def _disk_poses(x, shape):
    """The disks' world centres and frames at position (x, 0.3, -0.7), identity attitude, and a shape."""
    from quadroar_mj.trajectory import Trajectory

    traj = Trajectory(np.zeros(1), np.array([[x, 0.3, -0.7]]), np.array([[1.0, 0, 0, 0]]), np.array([shape]))
    centres, frames = analytic.disk_poses(Swimmer(), traj)
    return centres[0], frames[0]


def test_native_coupled_forces_equal_the_python_ones(native_vs_python):
    """The native callback's coupled path (native/drag.c) applies the same forces as the Python reference,
    to round-off: the Stokes model in free space (stokes.solver.coupled_wrench_cfunc, measured 3e-16) and near a wall
    (in C, mj/native/stokes_walls.c; disks 0.3 a to 3 a from it, each at its own degree), and Oseen
    (oseen.oseen_cfunc); a coupled model without a compiled kernel is refused there."""
    from quadroar_mj.mj import build
    from quadroar_mj.mj import drag as mjfluid

    shape = [0.5, 0.3, -0.4, 1.2, -1.1]
    assert native_vs_python(fluid.Stokes(0.8), [1.0, 0.3, -0.7], shape) < 1e-12
    # a flange's disks 2.3 a apart: the rule between close disks (solver.near_pair_block) through the
    # native parameters too
    close = Swimmer(b=1.15, l=3.0)
    assert native_vs_python(fluid.Stokes(0.8, 8), [1.0, 0.3, -0.7], [0.2, 0.3, -0.4, 1.2, -1.1], swimmer=close) < 1e-12
    assert native_vs_python(fluid.Oseen(0.8), [1.0, 0.3, -0.7], shape) < 1e-12
    wall = Scene("wall")
    near = fluid.make("stokes", mu=0.8, walls=wall.walls)
    for x in (8.2, 6.8):  # the wall is the plane x = 15, the fluid below; the front disks' rims 0.3-1.7 a off
        gaps = near.clearance(*_disk_poses(x, [0.5, 0.3, -0.4, 0.2, -0.1]), np.ones(4))
        assert 0.25 < gaps.min() < 2.0
        assert native_vs_python(near, [x, 0.3, -0.7], [0.5, 0.3, -0.4, 0.2, -0.1], scene=wall) < 1e-12

    class Uncompiled(fluid.Oseen):
        def native_coupled_kernel(self):
            return None

    m = build.build(Swimmer(), fluid.Stokes(0.8), timestep=0.05, drag="native").model
    with pytest.raises(ValueError, match="Python callback"):
        mjfluid.NativeDrag(m, Uncompiled(0.8))
