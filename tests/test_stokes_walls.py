"""The Stokes model near no-slip plane walls (stokes_walls.py): Blake's image system in the Galerkin kernel.

Held to the kernel's defining properties, to a converged solution of one disk near a wall (regularized
Stokeslets with Blake's regularized images, converged to <= 0.5 % at gaps >= 0.2 a: its ratios to the
sphere-factor model of walls.py, for five orientations and six gaps), to its own convergence, to the far
field of Blake's point-force reflection, to free space far from the walls, and to the swimmer's drift
toward a wall that only disk-disk image interactions give.
"""

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from quadroar_mj import analytic, fluid, lie, paths, resistance, scenario, stokes, stokes_walls, walls
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.fluids import plane_walls
from quadroar_mj.fluids.stokes import images, near_wall, wall_rules
from quadroar_mj.swimmer import Swimmer

FLOOR = np.array([[0.0, 0.0, 1.0, 0.0]])  # the plane z = 0, fluid above


def tilted(tilt):
    """A disk frame whose normal is tilted by `tilt` from the wall normal (+z), about +y."""
    out = np.empty((3, 3))
    resistance.disk_frame(tilt, out)
    return out


def one_disk(gap, tilt, degree=stokes.DEFAULT_WALL_DEGREE, refine=1.0, a=1.0):
    E = tilted(tilt)
    centre = np.array([[0.1, -0.2, gap + a * abs(np.sin(tilt))]])
    solver = stokes_walls.WallSolver(1.0, FLOOR, stokes.Resolution(degree), refine=refine)
    return solver.resistance(centre, E[None], np.array([a])), centre, E


def test_the_kernel_vanishes_on_the_wall_and_is_reciprocal():
    rng = np.random.default_rng(0)
    wall = np.array([[0.3, -0.2, 1.0, 0.7]])
    wall[0, :3] /= np.linalg.norm(wall[0, :3])
    frames, offsets, n = stokes_walls.wall_frames(wall), wall[:, 3].copy(), wall[0, :3]
    G, H = np.empty((3, 3)), np.empty((3, 3))
    for _ in range(5):
        y = rng.normal(size=3)
        y += (rng.uniform(0.1, 3.0) - (n @ y - offsets[0])) * n
        x = rng.normal(size=3)
        x -= (n @ x - offsets[0]) * n  # on the wall
        stokes_walls.image_kernel(x, y, frames, offsets, G)
        d = x - y
        r = np.linalg.norm(d)
        assert np.abs(G + np.eye(3) / r + np.outer(d, d) / r**3).max() < 1e-12  # no slip
        x += rng.uniform(0.1, 3.0) * n
        stokes_walls.image_kernel(x, y, frames, offsets, G)
        stokes_walls.image_kernel(y, x, frames, offsets, H)
        assert np.abs(G - H.T).max() < 1e-13  # Lorentz reciprocity


# walls.py's sphere-factor model over the converged Stokes solution, per rim gap / a (0.1 .. 5):
# (tilt of the normal from the wall normal, entry of R, ratios); at gap 0.1 the first two are bounds.
REFERENCE = {
    "flat disk, broadside (approach)": (0.0, (2, 2), "0.034 0.10 0.37 0.68 0.90 1.00"),
    "flat disk, tilting about a diameter": (0.0, (3, 3), "0.025 0.11 0.47 0.80 0.96 1.00"),
    "flat disk, sliding": (0.0, (0, 0), "0.54 0.74 0.93 1.02 1.04 1.03"),
    "edge-on disk, toward the wall": (np.pi / 2, (2, 2), "4.9 3.1 1.9 1.5 1.2 1.1"),
    "45 degrees, toward the wall": (np.pi / 4, (2, 2), "2.7 1.9 1.4 1.2 1.1 1.06"),
}
GAPS = (0.1, 0.2, 0.5, 1.0, 2.0, 5.0)


@pytest.mark.parametrize("name", list(REFERENCE))
def test_one_disk_near_a_wall_matches_a_converged_solution(name):
    """Every ratio within half a unit of the reference's last printed digit plus 1 % (its own convergence
    and ours), the bounds at gap 0.1 kept (measured: within 0.3 % of the printed values where they have
    three digits)."""
    tilt, (i, j), printed = REFERENCE[name]
    for k, (gap, text) in enumerate(zip(GAPS, printed.split(), strict=True)):
        expected = float(text)
        digits = len(text.split(".")[1])
        R, centre, E = one_disk(gap, tilt)
        model = np.empty((1, 6, 6))
        plane_walls.disk_resistance_walls_many(np.ones(1), 1.0, E[None].copy(), centre, FLOOR, model)
        ratio = model[0, i, j] / R[i, j]
        if k == 0 and expected < 0.05:
            assert ratio <= expected, (gap, ratio)
        else:
            assert abs(ratio - expected) <= 0.5 * 10.0**-digits + 0.01 * expected, (gap, ratio, expected)


def normalised_error(R, ref):
    return np.max(np.abs(R - ref) / np.sqrt(np.outer(np.diag(ref), np.diag(ref))))


@pytest.mark.parametrize("gap", [0.1, 0.15, 0.4, 0.5])
def test_the_default_resolution_is_within_one_percent_of_converged_near_a_wall(gap):
    """Every entry of R (over the geometric mean of its diagonal entries) at the default degrees and rule
    against degree 8 with a rule 1.5 times finer, at the gaps where the degree steps down (6 in the film,
    5 from 0.15 a, 4 from 0.4 a): measured 0.13-0.28 % at gap 0.1 a, 0.12-0.17 % at 0.15 a, 0.15 % at 0.4 a,
    0.05 % at 0.5 a (the issue asks for 2 % at gaps >= 0.1 a)."""
    for tilt in (0.0, 0.6, np.pi / 2):
        ref, _, _ = one_disk(gap, tilt, degree=8, refine=1.5)
        R, _, _ = one_disk(gap, tilt)
        assert normalised_error(R, ref) < (1e-2 if gap < 0.15 else 2.5e-3)


def test_far_from_the_wall_it_is_blakes_point_force_reflection():
    """K_wall = (I - K W)^-1 K, W = diag(3/32, 3/32, 3/16) / (pi mu h): the disk as a point force with its
    own K reflected by the wall (Blake 1971), with an error falling like (a/h)^2 against the wall's
    correction."""
    E = lie.quat_to_matrix(lie.rpy_to_quat(np.array([0.4, 0.7, 0.1])))
    K = E @ np.diag([32 / 3, 32 / 3, 16.0]) @ E.T
    errors = []
    for h in (10.0, 20.0, 40.0):
        R = stokes_walls.WallSolver(1.0, FLOOR).resistance(np.array([[0.3, 0.1, h]]), E[None], np.ones(1))[:3, :3]
        W = np.diag([3 / 32, 3 / 32, 3 / 16]) / (np.pi * h)
        errors.append(np.abs(R - np.linalg.solve(np.eye(3) - K @ W, K)).max() / np.abs(R - K).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(np.abs(orders - 2.0) < 0.15), errors
    assert errors[0] < 0.01


def swimmer_disks(sw, shape, Q=np.eye(3), x=np.zeros(3)):
    frames = np.array([Q @ tilted(th) for th in shape[1:]])
    return x + sw.disk_positions(shape[0]) @ Q.T, frames, np.full(4, sw.a)


def test_far_walls_are_free_space():
    """Far from the walls the wall solver is the free-space one: the same degree and the same rule (the
    12-point symmetric rule at degree 2), so that the difference is the wall's image alone, falling like
    a/h (1e-7 at h = 1e7 a, 1e-9 at 1e9 a); with the 16-point product rule it stopped at 6e-9."""
    sw = Swimmer()
    disks = swimmer_disks(sw, np.array([1.0, 0.3, -0.4, 1.2, 0.2]))
    free = fluid.Stokes(1.0).resistance(*disks)

    def off(h):
        far = fluid.Stokes(1.0, walls=[[0.0, 0.0, 1.0, -h]]).resistance(*disks)
        return np.abs(far - free).max() / np.abs(free).max()

    near, far = off(1e7), off(1e9)
    assert near < 1e-6 and far < 2e-9 and near / far > 50, (near, far)


def test_every_disk_s_degree_rises_with_the_resolution_so_interactions_away_from_walls_converge():
    """Disks away from the walls have a lower degree than those in the film's reach, but every step of the
    resolution past the default raises them too: two disks 2.5 radii apart, 3 radii above the wall, with
    the interaction part of R converging geometrically from resolution 6 (their degree 2) through 7 to 8.
    At the defaults the degrees are 6, 5, 4 and 2 (film, near, middle, far)."""
    degrees = {
        top: [stokes_walls.WallSolver(1.0, FLOOR, stokes.Resolution(top)).degree(g) for g in (0.1, 0.3, 1.5, 3.0)]
        for top in range(1, stokes.MAX_DEGREE + 1)
    }
    assert degrees[6] == [6, 5, 4, 2] and degrees[8] == [8, 7, 6, 4] and degrees[2] == [2, 2, 2, 2]
    for top in range(1, stokes.MAX_DEGREE):
        assert all(a <= b for a, b in zip(degrees[top], degrees[top + 1], strict=True)), degrees
    centres = np.array([[0.0, 0.0, 3.0], [2.5, 0.3, 3.2]])
    frames = np.array([tilted(0.3), tilted(-1.0)])

    def R(top):
        return stokes_walls.WallSolver(1.0, FLOOR, stokes.Resolution(top)).resistance(centres, frames, np.ones(2))

    ref, six, seven = R(8), R(6), R(7)
    scale = np.abs(ref[:6, 6:]).max()
    e6, e7 = np.abs(six - ref).max() / scale, np.abs(seven - ref).max() / scale
    assert 1e-7 < e6 < 1e-2 and e7 < e6 / 4, (e6, e7)  # measured: 1.0e-3 and 1.0e-4


def near_wall_swimmer(ba, gap, shape, Q=np.eye(3)):
    """The swimmer (b = l = ba a) with its lowest rim `gap` radii above FLOOR."""
    centres, frames, radii = swimmer_disks(Swimmer(a=1.0, b=ba, l=ba), np.asarray(shape, dtype=float), Q)
    gaps = np.empty(4)
    walls.rim_gaps_many(radii, frames, centres, FLOOR, gaps)
    return centres + np.array([0.0, 0.0, gap - gaps.min()]), frames, radii


def test_a_disks_own_image_block_summed_by_reciprocity_is_the_full_sum():
    """_own_block visits half the point pairs (G_cd(x, y) = G_dc(y, x)); it equals the block summed over
    every pair (_block with a disk against itself) to round-off, for one wall and a corner, at every degree
    a disk near a wall takes, tilted and turned about its normal."""
    rng = np.random.default_rng(3)
    corner = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, -1.5]])
    for wall in (FLOOR, corner):
        solver = stokes_walls.WallSolver(1.0, wall)
        p = solver.params
        W, top = int(p[0]), int(p[2])
        o = near_wall._HEAD + near_wall._ROW * top
        wframes, offsets = p[o + 4 * W : o + 13 * W].reshape((W, 3, 3)), p[o + 13 * W : o + 14 * W]
        for degree, gap in ((2, 3.0), (4, 0.45), (5, 0.3), (6, 0.12)):
            E = lie.quat_to_matrix(lie.rpy_to_quat(rng.uniform(-np.pi, np.pi, 3)))
            centre = np.array([0.3, -0.2, 0.0])
            centre[2] = gap + np.hypot(E[2, 0], E[2, 1])  # the rim's lowest point `gap` above the floor
            C, _, _, _, radial, angular = near_wall._unpack(p, degree)
            xi, eta, w = wall_rules.product_rule(*wall_rules.refined_rule(radial, angular, gap, 1.0))
            X, Wp = wall_rules.disk_points(centre, E, 1.0, degree, xi, eta, w, C)
            half, full = np.zeros((2, 3 * C.shape[1], 3 * C.shape[1]))
            images.own_image_block(X, Wp, E, 0.04, wframes, offsets, half)
            images.image_block(X, X, Wp, Wp, E, E, 0.04, wframes, offsets, full, False)
            assert np.abs(half - full).max() < 1e-13 * np.abs(full).max(), (W, degree)


def own_rule_resistance(solver, centre, E, degree, rule):
    """One disk's R at a degree with its own image block on a given rule (xi, eta, w): the assembly of
    wall_galerkin for one disk, so that two rules can be compared at the same degree."""
    p = solver.params
    W, top = int(p[0]), int(p[2])
    o = near_wall._HEAD + near_wall._ROW * top
    wframes, offsets = p[o + 4 * W : o + 13 * W].reshape((W, 3, 3)), p[o + 13 * W : o + 14 * W]
    C, A0, mom = near_wall._unpack(p, degree)[:3]
    X, Wp = wall_rules.disk_points(centre, E, 1.0, degree, *rule, C)
    image = np.zeros((3 * C.shape[1], 3 * C.shape[1]))
    images.own_image_block(X, Wp, E, 1.0 / (8.0 * np.pi), wframes, offsets, image)
    B = near_wall._rigid_loads(E, 1.0, mom)
    return B.T @ np.linalg.solve(0.5 * (A0 + A0.T) + 0.5 * (image + image.T), B)


def test_the_graded_rule_agrees_with_the_uniform_one_and_serves_tilted_disks_only():
    """A disk tilted by 0.8 rad or more near one wall takes the graded rule (crowding towards its rim
    point nearest the wall) wherever it has fewer points than the uniform one: at the same degree its R is
    within 3e-5 of the uniform rule refined 1.5 times (measured up to 2.2e-5 at 0.2 a and 0.8 rad, 5.5e-6
    edge-on at 0.05 a), on 80 points at 0.2 a instead of 240, 196 at 0.1 a instead of 900. Nearly flat
    disks, and disks near two walls, keep the uniform rule."""
    rng = np.random.default_rng(5)
    solver = stokes_walls.WallSolver(1.0, FLOOR)
    top = int(solver.params[2])
    for gap, tilts in ((0.05, [np.pi / 2]), (0.1, [0.8, np.pi / 2]), (0.2, [0.8, 1.2, np.pi / 2]), (0.3, [1.0])):
        degree = wall_rules.disk_degree(top, gap)
        radial, angular = near_wall._unpack(solver.params, degree)[4:]
        for tilt in tilts:
            spin = lie.quat_to_matrix(lie.rpy_to_quat(np.array([0.0, 0.0, rng.uniform(-np.pi, np.pi)])))
            E = spin @ tilted(tilt) @ spin.T  # turned about the wall's normal and about its own
            centre = np.array([0.1, -0.2, gap + np.hypot(E[2, 0], E[2, 1])])
            _, tilted_, sin_tilt, phi0 = wall_rules.nearest_wall(centre, E, 1.0, FLOOR)
            rule = wall_rules.own_rule(gap, radial, angular, 1.0, tilted_, sin_tilt, phi0)
            fine = wall_rules.product_rule(*wall_rules.refined_rule(radial, angular, gap, 1.0 if gap < 0.1 else 1.5))
            R = own_rule_resistance(solver, centre, E, degree, rule)
            ref = own_rule_resistance(solver, centre, E, degree, fine)
            assert rule[2].size < fine[2].size / 2
            assert normalised_error(R, ref) < 3e-5, (gap, tilt, normalised_error(R, ref))

    def points(walls, gap, tilt):
        E = tilted(tilt)
        centre = np.array([0.0, 0.0, gap + np.sin(tilt)])
        p = stokes_walls.WallSolver(1.0, walls).params
        top = int(p[2])
        radial, angular = near_wall._unpack(p, wall_rules.disk_degree(top, gap))[4:]
        _, tilted_, sin_tilt, phi0 = wall_rules.nearest_wall(centre, E, 1.0, np.asarray(walls))
        return wall_rules.own_rule(gap, radial, angular, 1.0, tilted_, sin_tilt, phi0)[2].size

    assert points(FLOOR, 0.2, np.pi / 2) == 80 and points(FLOOR, 0.1, np.pi / 2) == 196
    assert points(FLOOR, 0.2, 0.5) == 240 and points(FLOOR, 0.1, 0.0) == 900  # the uniform rule
    corner = np.array([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, -1.0]])  # the second wall a radius from the disk
    assert points(corner, 0.2, np.pi / 2) == 240


def test_a_tilted_disk_takes_one_degree_less_where_it_stays_more_accurate_than_a_flat_one():
    """From 0.3 a to 2 a a disk tilted by 0.8 rad or more from the wall takes one degree less (4 to 0.4 a,
    3 beyond): against degree 8 with a 1.5 times finer uniform rule its error stays below the flat disk's
    at the same gap (measured: 1.5e-4 against 3.9e-4 at 0.3 a, 5.4e-4 against 1.5e-3 at 0.4 a, 2.1e-4
    against 5.2e-4 at 0.5 a, 8e-6 against 1e-5 at a radius). Those are the rule the degrees were set on, the
    default quadrature (table=False); a lone disk near one wall takes its block from own_table, on a finer
    rule, where the flat disk's error falls to its degree's (1.3e-4 at 0.3 a): every tilt stays within the
    stated accuracy there too."""
    solver = stokes_walls.WallSolver(1.0, FLOOR, table=False)
    looked_up = stokes_walls.WallSolver(1.0, FLOOR)
    assert [solver.degree(g, tilted=True) for g in (0.2, 0.3, 0.5, 2.5)] == [5, 4, 3, 2]
    assert [solver.degree(g) for g in (0.2, 0.3, 0.5, 2.5)] == [5, 5, 4, 2]
    reference = stokes_walls.WallSolver(1.0, FLOOR, stokes.Resolution(8), refine=1.5, graded=False)
    for gap in (0.3, 0.4, 0.5, 1.0):
        errors, table_errors = {}, []
        for tilt in (0.0, 0.85, 1.2, np.pi / 2):
            E = tilted(tilt)
            centre = np.array([[0.1, -0.2, gap + np.sin(tilt)]])
            expected = reference.resistance(centre, E[None], np.ones(1))
            errors[tilt] = normalised_error(solver.resistance(centre, E[None], np.ones(1)), expected)
            table_errors.append(normalised_error(looked_up.resistance(centre, E[None], np.ones(1)), expected))
        flat = errors.pop(0.0)
        assert max(errors.values()) < flat < 2.5e-3, (gap, flat, errors)
        assert max(table_errors) < 2.5e-3, (gap, table_errors)


def test_the_higher_densities_eliminated_on_each_disk_leave_r_unchanged():
    """A disk's densities above the far degree couple to its own alone when no disk is close, so they are
    eliminated on the disk (Schur complement): the reduced system (72 unknowns for the swimmer) gives the
    full system's R (up to 252 unknowns) to round-off; two close disks (b/a = 1.4) keep all theirs. On the
    direct quadrature (table=False): own_table's blocks are this reduction on a finer rule."""
    solver = stokes_walls.WallSolver(1.0, FLOOR, table=False)
    cases = ((5.0, 0.12, [0, 0, 0, 0, 0]), (5.0, 0.3, [0.8, 0.5, -0.7, 1.2, -0.3]), (1.4, 0.3, [0, 0.2, 0, 0, 0]))
    for ba, gap, shape in cases:
        disks = near_wall_swimmer(ba, gap, shape)
        A, B = solver.galerkin(*disks)
        Af, Bf = solver.galerkin(*disks, reduce=False)
        R = solver.resistance(*disks)
        full = Bf.T @ np.linalg.solve(Af, Bf)
        assert np.abs(R - full).max() < 1e-12 * np.abs(full).max()
        assert np.abs(B.T @ np.linalg.solve(A, B) - full).max() < 1e-12 * np.abs(full).max()
        assert A.shape[0] == (72 if ba > 2 else Af.shape[0]) and Af.shape[0] > 72


def test_disks_that_are_not_close_interact_at_the_far_degree_near_a_wall():
    """Between disks farther apart than CLOSE, the densities interact at the degree of a disk far from the
    walls (2 at the default), whatever the disks' own degrees near the wall: against resolution 8 with a
    1.5 times finer rule (its disks at degrees 6-8, interacting at 4), the swimmer's disk-disk blocks of R
    are within 1e-5 of the diagonal at b/a = 5 and 1e-4 at b/a = 3 (measured 4.5e-6 and 4.7e-5, the
    free-space solver's own accuracy at those spacings) and every entry within 0.3 %, as for one disk."""
    for ba, bound in ((5.0, 1e-5), (3.0, 1e-4)):
        for gap, shape in ((0.2, [0.8, 0.5, -0.7, 1.2, -0.3]), (0.5, [0, 0, 0, 0, 0])):
            disks = near_wall_swimmer(ba, gap, shape)
            ref = stokes_walls.WallSolver(1.0, FLOOR, stokes.Resolution(8), refine=1.5).resistance(*disks)
            R = stokes_walls.WallSolver(1.0, FLOOR).resistance(*disks)
            scaled = np.abs(R - ref) / np.sqrt(np.outer(np.diag(ref), np.diag(ref)))
            assert scaled.max() < 3e-3, (ba, gap)
            own = np.kron(np.eye(4), np.ones((6, 6))) > 0
            assert scaled[~own].max() < bound, (ba, gap, scaled[~own].max())


@settings(max_examples=12, deadline=None)
@given(
    height=st.floats(1.5, 8.0),
    thetas=st.lists(st.floats(-np.pi, np.pi), min_size=4, max_size=4),
    rpy=st.lists(st.floats(-0.4, 0.4), min_size=3, max_size=3),
    turn=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
)
def test_it_is_symmetric_positive_definite_and_frame_indifferent(height, thetas, rpy, turn):
    """The swimmer above a wall: R symmetric positive definite; turning the swimmer and the wall together
    turns R with them."""
    sw = Swimmer(a=1.0, b=3.0, l=3.0)
    shape = np.array([0.5, *thetas])
    Q = lie.quat_to_matrix(lie.rpy_to_quat(np.asarray(rpy)))
    centres, frames, radii = swimmer_disks(sw, shape, Q, np.array([0.0, 0.0, height + 3.0]))
    R = fluid.Stokes(1.0, walls=FLOOR).resistance(centres, frames, radii)
    assert np.abs(R - R.T).max() < 1e-12 * np.abs(R).max()
    assert np.linalg.eigvalsh(R).min() > 0
    T = lie.quat_to_matrix(lie.rpy_to_quat(np.asarray(turn)))
    wall = np.append(T @ FLOOR[0, :3], 0.0)[None]
    R2 = fluid.Stokes(1.0, walls=wall).resistance(centres @ T.T, T @ frames, radii)
    big = np.kron(np.eye(8), T)
    np.testing.assert_allclose(big.T @ R2 @ big, R, atol=1e-9 * np.abs(R).max())


@pytest.mark.parametrize("height", [5.0, 10.0])
def test_the_swimmer_parallel_to_a_wall_drifts_toward_it(height):
    """Direct stroke at s = 0, b = l = 5 a, the I-frame parallel to the wall: in Stokes flow the swimmer
    drifts toward the wall at V3 ~ -0.02 per unit stroke rate and its forward speed rises from the paper's
    0.2 to ~0.23 (a converged regularized-Stokeslet solution); the isolated-disk models give no drift."""
    sw = Swimmer()
    model = fluid.Stokes(1.0, walls=[[0.0, 0.0, 1.0, -height]])
    rate = analytic.PoseTwist(sw, model)
    dx, _ = rate(np.zeros(3), np.array([1.0, 0, 0, 0]), np.array([0.0, 0, 0, np.pi / 2, -np.pi / 2]), np.eye(5)[0])
    assert -0.025 < dx[2] < -0.018
    assert 0.22 < dx[0] < 0.24
    assert abs(dx[1]) < 1e-9


def test_both_backends_agree_with_stokes_near_a_wall():
    """The swimmer lying parallel to the wall X1 = 15, three radii from it, direct strokes: MuJoCo (the
    native callback, mj/native/stokes_walls.c) against the analytic solver over 10 periods, within 0.5 % of
    the path (before any contact: the disks stay 2.7 a or more from the wall)."""
    data = yaml.safe_load((paths.SCENARIOS / "wall_stokes.yaml").read_text())
    scn = scenario.from_dict(data)
    t = analytic.sample_times(scn.program, periods=10, samples_per_period=4)
    model = scn.fluid()
    an = analytic.integrate(scn.swimmer, scn.program, t, fluid=model, position=scn.position, quaternion=scn.quaternion)
    assert scn.mujoco.drag == "plugin"
    mj = mjb.simulate(scn, t)
    size = np.ptp(an.position, axis=0).max()
    assert np.abs(mj.position - an.position).max() < 0.005 * size
    assert lie.rotation_angle(mj.quaternion, an.quaternion).max() < 0.005
    assert mj.extra["wall_gap"].min() > 2.0


def film_ratios(gap):
    """A flat disk's approach and tilting resistances over their thin-film limits (Reynolds lubrication,
    pressure zero at the rim): F = (3 pi / 2) mu a^4 U / h^3 and T = (pi / 8) mu a^6 Omega / h^3."""
    R, _, _ = one_disk(gap, 0.0)
    return R[2, 2] / (1.5 * np.pi / gap**3), R[3, 3] / (np.pi / 8 / gap**3)


def test_a_flat_disk_tends_to_its_thin_film_limits():
    """The ratios fall toward 1 as the gap shrinks (measured 1.68, 1.29, 1.13 for the approach at 0.2, 0.1,
    0.05 a; 2.32, 1.50, 1.21 for the tilting; the first also 1.66 in the converged reference at 0.2 a)."""
    ratios = np.array([film_ratios(g) for g in (0.2, 0.1, 0.05)])
    assert np.all(np.diff(ratios, axis=0) < 0) and np.all(ratios > 1.0)
    assert ratios[0, 0] == pytest.approx(1.66, abs=0.03)
    assert ratios[-1, 0] < 1.2 and ratios[-1, 1] < 1.3


@pytest.mark.slow
def test_a_flat_disk_is_within_ten_percent_of_its_thin_film_limits_at_a_fiftieth_of_a_radius():
    """Gap 0.02 a, the default resolution: measured 1.047 (approach) and 1.061 (tilting); about 50 s."""
    approach, tilting = film_ratios(0.02)
    assert 1.0 < approach < 1.1 and 1.0 < tilting < 1.1
