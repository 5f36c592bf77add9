"""The I-frame's rods coupled with the disks in Stokes flow (fluids/stokes/rods.py): the system's algebra
against the disks and the resistive rods side by side, its symmetry and frame indifference, the cached
blocks against the computed ones, the rules' and the degree's convergence, and an independent solution of
the whole swimmer, disks and rods, by regularized Stokeslets on their surfaces."""

from __future__ import annotations

import numpy as np
import pytest
from test_frame import cylinder_points, stokeslet_system
from test_stokes import ring_points

from quadroar_mj import fluids, lie, resistance
from quadroar_mj.fluids.stokes import discretization, rods, solver
from quadroar_mj.swimmer import FRONT_SIGN, Swimmer

SHAPE = np.array([1.3, 0.4, -0.5, 0.9, 0.2])
RATES = np.array([0.7, 0.5, 0.5, -0.5, -0.5])


def disks(sw: Swimmer, shape=SHAPE):
    """Body-frame centres, frames and radii of the swimmer's disks."""
    frames = np.empty((4, 3, 3))
    for n in range(4):
        resistance.disk_frame(shape[1 + n], frames[n])
    return sw.disk_positions(shape[0]), frames, np.full(4, sw.a)


def coupled(sw: Swimmer, **kw) -> solver.Solver:
    return solver.Solver(sw.mu, frame_radius=sw.frame_radius, flange=(2 * sw.b, sw.a), **kw)


def test_without_its_cross_blocks_the_system_is_the_disks_and_the_resistive_rods():
    """With the rods' blocks with the disks and with each other left out, B^T A^-1 B less the rods'
    resistive part (rods.uncouple) is the frameless disks' resistance to round-off (measured 8e-16): the
    rods' self blocks, loads and the part taken out are one model, the resistive one every caller adds.
    With the blocks in, the disks' resistance changes by half of its size (the rods' shielding)."""
    sw = Swimmer(frame_radius=0.05)
    c, F, one = disks(sw)
    A, B = coupled(sw).galerkin(c, F, one)
    n = A.shape[0] - rods.UNKNOWNS
    bare = A.copy()
    bare[:n, n:], bare[n:, :n] = 0.0, 0.0
    for r in range(3):
        for s in range(3):
            if r != s:
                bare[n + 6 * r : n + 6 * r + 6, n + 6 * s : n + 6 * s + 6] = 0.0
    R = B.T @ np.linalg.solve(bare, B)
    rods.uncouple(c, one, 1.0, sw.frame_radius, R)
    R0 = solver.Solver(1.0).resistance(c, F, one)
    assert np.abs(R - R0).max() < 1e-13 * np.abs(R0).max()
    assert np.abs(coupled(sw).resistance(c, F, one) - R0).max() > 0.2 * np.abs(R0).max()


def test_the_coupled_frame_is_symmetric_positive_and_frame_indifferent():
    """The disks' resistance with the frame coupled in is symmetric; with the rods' own part added back
    (the 6x6 system) the swimmer's is positive definite; turned and moved, it turns with the disks
    (measured 2.6e-15)."""
    sw = Swimmer(frame_radius=0.05)
    c, F, one = disks(sw)
    S = coupled(sw)
    R = S.resistance(c, F, one)
    assert np.array_equal(R, R.T)
    A, f = np.empty((6, 6)), np.empty(6)
    resistance.quadroar_system_coupled(sw.b, sw.l, sw.frame, SHAPE, np.zeros(5), R, A, f, resistance.workspace())
    assert np.linalg.eigvalsh(0.5 * (A + A.T)).min() > 0
    rng = np.random.default_rng(3)
    for _ in range(3):
        Q = lie.quat_to_matrix(lie.rpy_to_quat(rng.uniform(-3, 3, 3)))
        Rw = S.resistance(c @ Q.T + rng.normal(size=3) * 3, Q[None] @ F, one)
        T = np.kron(np.eye(8), Q)
        assert np.abs(T.T @ Rw @ T - R).max() < 1e-13 * np.abs(R).max()


def test_the_cached_blocks_of_a_flange_and_its_disks_are_the_computed_ones():
    """A flange's rod and its own disks: the block cached in the disks' axes (rods.own_block) and turned into
    the world is the one computed at each configuration, to round-off, at every hinge angle (3e-16); for a
    swimmer of another b the cache does not apply and the solver computes it."""
    sw = Swimmer(frame_radius=0.05)
    rng = np.random.default_rng(4)
    computed, cached, other = (
        solver.Solver(1.0, frame_radius=0.05),
        coupled(sw),
        coupled(Swimmer(b=4.0, frame_radius=0.05)),
    )
    for _ in range(3):
        c, F, one = disks(sw, np.array([rng.uniform(-1, 4), *rng.uniform(-np.pi, np.pi, 4)]))
        R = computed.resistance(c, F, one)
        assert np.abs(cached.resistance(c, F, one) - R).max() < 1e-13 * np.abs(R).max()
        assert np.array_equal(other.resistance(c, F, one), R)


@pytest.mark.parametrize("radius", [0.01, 0.2])
def test_the_rods_rules_and_the_degree_converge(radius):
    """The coupling (R with the frame less R without) against itself on rules refined twice (the rods') and
    1.5 times more (the disks' graded towards the rods): within 3e-4 of its size (measured 5e-5 at radius
    0.01, where the disks' rule is graded for a gap of RIM_SCALE and not for the rod's radius, and 2.5e-8
    at 0.2). Against degree 8, the default degree 2 is within 4e-3 (measured 2.0e-3 and 2.5e-3, degree 4
    7e-4 and 6e-4): the rod meets the rim,
    so the degree converges algebraically (its steps fall by 0.4-0.7), not geometrically."""
    sw = Swimmer(frame_radius=radius)
    c, F, one = disks(sw)
    part = {}
    for key, kw in {"default": {}, "refined": {"rod_refine": 2.0, "pair_refine": 3.0}}.items():
        part[key] = coupled(sw, **kw).resistance(c, F, one) - solver.Solver(1.0).resistance(c, F, one)
    size = np.abs(part["refined"]).max()
    assert np.abs(part["default"] - part["refined"]).max() < 3e-4 * size
    steps = []
    for p in (2, 4, 8):
        res = discretization.Resolution(p)
        R = coupled(sw, resolution=res).resistance(c, F, one) - solver.Solver(1.0, res).resistance(c, F, one)
        steps.append(R)
    assert np.abs(steps[0] - steps[2]).max() < 4e-3 * size
    assert np.abs(steps[1] - steps[2]).max() < 0.5 * np.abs(steps[0] - steps[2]).max()


def _swimmer_points(sw: Swimmer, h: float, frame: bool):
    """Points about h apart on the four disks and (frame) the rods' closed cylinders, and their own
    velocities at SHAPE with RATES (the hinges, the slide, the link's stretch)."""
    c, F, _ = disks(sw)
    loc, _ = ring_points(round(1 / h))
    X, U = [], []
    for n in range(4):
        P = c[n] + loc[:, :1] * F[n][:, 0] + loc[:, 1:] * F[n][:, 1]
        X.append(P)
        U.append(FRONT_SIGN[n] * RATES[0] * np.eye(3)[0] + np.cross(RATES[1 + n] * np.eye(3)[1], P - c[n]))
    if frame:
        half = sw.l + SHAPE[0]
        P = cylinder_points(2 * half, sw.frame_radius, h)
        X.append(P)
        U.append(P[:, :1] * (RATES[0] / half) * np.eye(3)[0])
        for sign in (1.0, -1.0):
            P = cylinder_points(2 * (sw.b - sw.a), sw.frame_radius, h)[:, [1, 0, 2]] + [sign * half, 0.0, 0.0]
            X.append(P)
            U.append(np.tile(sign * RATES[0] * np.eye(3)[0], (len(P), 1)))
    return np.concatenate(X), np.concatenate(U)


def test_regularized_stokeslets_of_the_whole_swimmer_confirm_the_coupled_frame():
    """An independent solution of the actual geometry: the four disks and the three rods (closed cylinders
    of radius 0.2 at b = l = 5) covered with regularized Stokeslets 1/6 apart (1882 points), every point
    moving with its body. Two quantities, each as frame against frameless from the same method:
    - the rigid swimmer's added resistance (the 6x6 diagonal with the frame less without): the coupled
      rods within 8 % of the Stokeslets (measured 4.3 %; the Stokeslets move by 2.5 % as their spacing
      falls to 1/8), the resistive rods, uncoupled, 105 % off: they ignore that the disks shield them;
    - the swimming twist at one shape state and its rates: its sideways velocity V2 grows threefold with
      the frame in both (Stokeslets 3.07, coupled 2.90); the uncoupled rods say it falls to 0.35.
    Control: the uncoupled rods, as today's model was, fail both."""
    sw = Swimmer(frame_radius=0.2)
    h = 1 / 6
    A, f = stokeslet_system(*_swimmer_points(sw, h, True), h)
    A0, f0 = stokeslet_system(*_swimmer_points(sw, h, False), h)
    theirs = np.diag(A - A0)
    c, F, one = disks(sw)
    R0 = solver.Solver(1.0).resistance(c, F, one)
    uncoupled = fluids.make("stokes", mu=1.0)
    uncoupled.frame_radius = sw.frame_radius  # the resistive rods in Stokes flow, as before the coupling
    added = {}
    for name, R in (("coupled", coupled(sw).resistance(c, F, one)), ("uncoupled", R0)):
        six, rhs = np.empty((6, 6)), np.empty(6)
        resistance.quadroar_system_coupled(
            sw.b, sw.l, sw.frame, SHAPE, np.zeros(5), R, six, rhs, resistance.workspace()
        )
        bare = np.empty((6, 6))
        resistance.quadroar_system_coupled(sw.b, sw.l, None, SHAPE, np.zeros(5), R0, bare, rhs, resistance.workspace())
        added[name] = np.abs(np.diag(six - bare) - theirs).max() / np.abs(theirs).max()
    assert added["coupled"] < 0.08 and added["uncoupled"] > 0.5, added
    ratio = np.linalg.solve(A, f)[1] / np.linalg.solve(A0, f0)[1]
    frameless = fluids.make("stokes", mu=1.0).swimmer_twists(Swimmer(), SHAPE[None], RATES[None])[0, 1]
    ours = fluids.make("stokes", mu=1.0, swimmer=sw).swimmer_twists(sw, SHAPE[None], RATES[None])[0, 1] / frameless
    old = uncoupled.swimmer_twists(sw, SHAPE[None], RATES[None])[0, 1] / frameless
    assert ratio > 2.5 and abs(ours / ratio - 1) < 0.1 and old < 0.5, (ratio, ours, old)


@pytest.mark.parametrize("walls", [None, [[0.0, 0.0, 1.0, -1.2]]], ids=["free", "wall"])
def test_mujocos_noise_with_the_coupled_frame_is_the_swimmers_resistance(walls):
    """MuJoCo draws thermal noise per body. With the frame coupled in, the disks' resistance less the rods'
    resistive part is not positive definite on its own for thick frames in free space (its smallest
    eigenvalue -2.9 at radius 0.2; with a wall 1.2 a below the frame it is +10), so the disks take it with
    that part added back
    (mj.thermal.noise_resistance) and the rods keep only their spin's noise (rod_roots). Through the
    swimmer's rigid motions the two together are the analytic 6x6 resistance, the frame's spin included,
    to round-off, in free space and near the wall: the noise on the pose is the fluctuation-dissipation
    one. Control: the disks' noise resistance with the rods' whole resistance on top (as the rods' noise
    would add it) counts the frame's drag twice."""
    from quadroar_mj.mj import frame, thermal

    sw = Swimmer(frame_radius=0.2)
    c, F, one = disks(sw)
    fluid = fluids.make("stokes", mu=1.0, swimmer=sw, walls=walls)
    assert fluid.couples_frame and (walls is not None or np.linalg.eigvalsh(fluid.resistance(c, F, one)).min() < 0)
    R = thermal.noise_resistance(fluid, c, F, one)
    assert np.linalg.eigvalsh(R).min() > 0
    lengths = np.array([2 * (sw.l + SHAPE[0]), 2 * (sw.b - sw.a), 2 * (sw.b - sw.a)])
    axes, none = np.array([0, 1, 1]), np.full((3, 2), -1)
    rods = frame.Rods(("link", "front", "rear"), np.arange(3), np.arange(3), axes, lengths, none, none, 0.2, 1.0)
    whole, spins = (thermal.rod_roots(rods, np.zeros(8), coupled) ** 2 for coupled in (False, True))
    on_axis = np.zeros((3, 6), dtype=bool)
    on_axis[np.arange(3), 3 + axes] = True
    assert np.array_equal(spins, np.where(on_axis, whole, 0.0)) and np.all(whole > 0)
    J = np.zeros((24, 6))  # the disks' twists from the body twist (V, W), the shape still
    for n in range(4):
        x, y, z = c[n]
        J[6 * n : 6 * n + 3] = np.hstack([np.eye(3), -np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])])
        J[6 * n + 3 : 6 * n + 6, 3:] = np.eye(3)
    noise = J.T @ R @ J
    for k in range(3):
        noise[3 + axes[k], 3 + axes[k]] += spins[k, 3 + axes[k]]
    A, twice, f = np.empty((6, 6)), np.empty((6, 6)), np.empty(6)
    work = resistance.workspace()
    resistance.quadroar_system_coupled(
        sw.b, sw.l, sw.frame, SHAPE, np.zeros(5), fluid.resistance(c, F, one), A, f, work
    )
    assert np.abs(noise - A).max() < 1e-12 * np.abs(A).max()
    resistance.quadroar_system_coupled(sw.b, sw.l, sw.frame, SHAPE, np.zeros(5), R, twice, f, work)
    assert np.abs(twice - A).max() > 0.1 * np.abs(A).max()
