"""The Stokes model where disks nearly touch: the rule between close disks that resolves their gap, the
distances from which each degree is within 1e-4 (discretization.NEAR_REACH), the refusal nearer than that,
and two independent methods' word on it."""

from __future__ import annotations

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj.fluids.stokes.discretization import LEGENDRE_FROM, NEAR_REACH, PLAIN_REACH, Resolution
from quadroar_mj.fluids.stokes.solver import GRADED_MARGIN, PAIR_REFINE, Solver
from quadroar_mj.scenario import ScenarioError


def _pair(d: float, res: Resolution, twist: float = 0.0, tilt: float = 0.0) -> np.ndarray:
    """R of two unit disks d apart at a resolution (_pair_with, the solver of its defaults)."""
    return _pair_with(d, Solver(1.0, res), twist, tilt)


#: degree p on the rule between close disks refined twice, taken at every distance (its own error: below)
def _reference(p: int = 8) -> Solver:
    return Solver(1.0, Resolution(p), pair_refine=2 * PAIR_REFINE, graded_below=100.0)


def _pair_with(d: float, solver: Solver, twist: float, tilt: float) -> np.ndarray:
    """R of two unit disks d apart along x1, rims facing in one plane; the second turned by `twist` about
    the line of their centres (how a flange's two disks turn on their hinges), both tilted by `tilt`
    across it, in opposite senses (the front and rear disks on their hinges)."""
    c, s = np.cos(twist), np.sin(twist)
    A = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    c, s = np.cos(tilt), np.sin(tilt)
    B = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return solver.resistance(np.array([[0.0, 0, 0], [d, 0, 0]]), np.stack([B.T, A @ B]), np.ones(2))


def _degree_error(d, twist, tilt, scale, top=8):
    """Degree top's own error at d, estimated from its last two steps (top - 2 -> top - 1 -> top) as a
    geometric tail, and the steps' ratio."""
    r6, r7, r8 = (_pair_with(d, _reference(p), twist, tilt) for p in (top - 2, top - 1, top))
    s6, s7 = np.abs(r7 - r6).max() / scale, np.abs(r8 - r7).max() / scale
    q = s7 / s6
    assert q < 0.9, (d, q)  # converging
    return s7 * q / (1 - q), q


ORIENTATIONS = [(0.0, 0.0), (1.0, 0.0), (1.57, 0.0), (0.5, 0.4), (0.0, 0.8)]
#: the orientations the default run takes: a disk turned about the line of centres (the hardest) and one
#: turned and tilted; the others run with -m slow (the suite's time: each is 10-20 s)
DEFAULT_RUN = {(1.57, 0.0), (0.5, 0.4)}


def orientations(chosen=ORIENTATIONS, default=DEFAULT_RUN):
    return [o if o in default else pytest.param(*o, marks=pytest.mark.slow) for o in chosen]


@pytest.mark.parametrize(("twist", "tilt"), orientations())
def test_each_degree_is_within_1e_4_from_its_reach(twist, tilt):
    """The interaction part (R less the isolated disks') at each degree's reach (NEAR_REACH), against degree
    8 on the refined rule, plus degree 8's own error: the worst measured over these orientations: 7.7e-4 at
    4 a is degree 1's at 8 a's neighbour; 3.8e-5 (2 at 4 a), 8.8e-5 (3 at 3 a), 5.9e-5 (4 at 2.75 a),
    4.4e-5 (5 at 2.6 a), 5.9e-5 (6 at 2.45 a), 7.8e-5 (7 at 2.35 a) and 7.2e-5 (8 at 2.3 a, nearly all of it
    degree 8's own). A disk turned about the line of centres is the hardest. Where the default rule still
    serves (PLAIN_REACH, from which nothing changed) it is the one taken."""
    isolated = _pair(1e6, Resolution(2))
    for d in sorted(set(NEAR_REACH.values())):
        ref = _pair_with(d, _reference(), twist, tilt)
        scale = np.abs(ref - isolated).max()
        own = _degree_error(d, twist, tilt, scale)[0] if d < 2.6 else 0.0  # below 2e-6 from 2.6 a
        for p, reach in NEAR_REACH.items():
            if reach == d and p <= 8:
                err = np.abs(_pair(d, Resolution(p), twist, tilt) - ref).max() / scale + own
                assert err < 1e-4, (p, d, err)


@pytest.mark.parametrize(("twist", "tilt"), orientations([(0.0, 0.0), (1.57, 0.0), (0.5, 0.4)], {(1.57, 0.0)}))
def test_degrees_9_to_11_reach_2_2_a(twist, tilt):
    """Past degree 8 (the Legendre-product basis, LEGENDRE_FROM) the reach goes on: 9 and 10 from 2.25 a,
    11 from 2.2 a, against degree 11 on the refined rule plus its own error from its last steps. The worst
    over five orientations (docs/stokes.md): 9.3e-5 and 5.2e-5 at 2.25 a, 8.2e-5 at 2.2 a, nearly all of
    it degree 11's own tail with one disk turned about the line of centres (its steps falling by 0.6)."""
    assert {p: NEAR_REACH[p] for p in (9, 10, 11)} == {9: 2.25, 10: 2.25, 11: 2.2}
    isolated = _pair(1e6, Resolution(2))
    for d in (2.25, 2.2):
        ref = _pair_with(d, _reference(11), twist, tilt)
        scale = np.abs(ref - isolated).max()
        own = _degree_error(d, twist, tilt, scale, top=11)[0]
        for p in (9, 10, 11):
            if NEAR_REACH[p] <= d:
                err = np.abs(_pair(d, Resolution(p), twist, tilt) - ref).max() / scale + own
                assert err < 1e-4, (p, d, err)


def test_nearer_the_degree_limits_not_the_rule():
    """Issue 29 put the 3.4 % error at 2.2 a (54 % at 2.05 a) on the rule between the disks. With a rule
    that resolves the gap (solver.near_pair_block) the rule converges: at 2.2 a and 2.05 a it is within
    1e-7 of itself refined twice with the rims in one plane (measured 2e-10 and 7e-8; 1.1e-9 and
    1.2e-7 with one disk turned), and at 2.2 a within 1e-9 of an independent
    rule, the uniform product rule of 24 x 96 points a disk (degree 6: 8.5e-11). What is left is the
    degree's: its steps fall by a factor of about 0.56 a degree with one disk turned about the line of
    centres, and degree 8 is 3.8e-4 off at 2.2 a, about 6e-3 at 2.05 a. At 2.2 a degree 11 reaches 1e-4 (the
    test above); at 2.05 a no degree does (test_at_2_05_a_even_degree_11_is_far_from_1e_4, slow), and the
    scenario is refused (below). Regularized Stokeslets
    extrapolated to zero spacing (tests/test_stokes.py), a third method, agree with degree 8 on the disks'
    mutual mobility at 2.2 a to 2.8e-3 (their own accuracy) and put the old default rule 2.9e-2 off."""
    from test_stokes import regularized_stokeslet_resistance

    isolated = _pair(1e6, Resolution(2))
    for d in (2.2, 2.05):
        for twist in (0.0, 1.57):
            default = _pair_with(d, Solver(1.0, Resolution(8), graded_below=100.0), twist, 0.0)
            scale = np.abs(default - isolated).max()
            if twist == 0.0:
                rule = np.abs(default - _pair_with(d, _reference(), twist, 0.0)).max()
                assert rule < 1e-7 * scale, (d, rule / scale)
            else:  # the degree's steps, on the default rule between close disks (its error is 1e-7 of them)
                r6, r7 = (_pair(d, Resolution(p), twist, 0.0) for p in (6, 7))
                s6, s7 = np.abs(r7 - r6).max() / scale, np.abs(default - r7).max() / scale
                q = s7 / s6
                assert s7 * q / (1 - q) > 1e-4 and 0.45 < q < 0.75, (d, s7, q)
    d = 2.2
    uniform = _pair_with(d, Solver(1.0, Resolution(6, radial=24, angular=96), graded_below=0.0), 1.57, 0.0)
    graded = _pair_with(d, Solver(1.0, Resolution(6), graded_below=100.0), 1.57, 0.0)
    assert np.abs(uniform - graded).max() < 1e-9 * np.abs(graded - isolated).max()
    # the third method, at 2.2 a in one plane
    centres, frames = np.array([[0.0, 0, 0], [d, 0, 0]]), np.stack([np.eye(3)] * 2)
    hs = np.array([1 / 6, 1 / 9, 1 / 12])
    runs = [np.linalg.inv(regularized_stokeslet_resistance(centres, frames, round(1 / h))) for h in hs]
    fit = np.stack([np.ones(3), hs, hs**2], axis=1)
    rs = np.linalg.solve(fit, np.stack(runs).reshape(3, -1))[0].reshape(12, 12)[:6, 6:]
    mobility = np.linalg.inv(_pair(d, Resolution(8)))[:6, 6:]
    old = np.linalg.inv(Solver(1.0, Resolution(2), graded_below=0.0).resistance(centres, frames, np.ones(2)))[:6, 6:]
    top = np.abs(mobility).max()
    assert np.abs(rs - mobility).max() < 5e-3 * top and np.abs(old - mobility).max() > 2e-2 * top


@pytest.mark.slow  # 12 s: degrees 9-11 at 2.05 a
def test_at_2_05_a_even_degree_11_is_far_from_1e_4():
    """The refusal nearer than 2.2 a (below) rests on this: at 2.05 a with one disk turned about the line
    of centres, even degree 11's steps fall by only 0.8 a degree, and its own error is estimated at 3e-3."""
    isolated = _pair(1e6, Resolution(2))
    r9, r10, r11 = (_pair(2.05, Resolution(p), 1.57, 0.0) for p in (9, 10, 11))
    scale = np.abs(r11 - isolated).max()
    s9, s10 = np.abs(r10 - r9).max() / scale, np.abs(r11 - r10).max() / scale
    assert s10 * (s10 / s9) / (1 - s10 / s9) > 1e-3, (s9, s10)


def test_the_rule_between_close_disks_changes_nothing_where_the_default_served():
    """From just inside each degree's PLAIN_REACH on (GRADED_MARGIN) the solver takes the default rule, bit
    for bit as before (at the reach itself, where every stroke's shortest puts the front and rear disks at
    degree 2, a rotated frame once picked the other rule: test_stokes' frame indifference); nearer, the
    gap's rule, whose quadrature error (against the same degree on it refined twice) is far below the
    default rule's."""
    for p in (2, 6, 8):
        reach = PLAIN_REACH[p]
        plain = Solver(1.0, Resolution(p), graded_below=0.0)
        for d in (reach, reach - 0.5 * GRADED_MARGIN):
            assert np.array_equal(_pair(d, Resolution(p)), _pair_with(d, plain, 0.0, 0.0))
        d = reach - 0.2
        ref = _pair_with(d, _reference(p), 1.0, 0.0)
        new = np.abs(_pair(d, Resolution(p), 1.0, 0.0) - ref).max()
        old = np.abs(_pair_with(d, plain, 1.0, 0.0) - ref).max()
        assert new < 1e-3 * old, (p, new, old)


@pytest.mark.parametrize("degree", [8, 9, 11])
def test_the_compiled_basis_is_the_python_one_on_both_sides_of_legendre_from(degree):
    """wall_rules.disk_points (compiled: the rule between close disks, the near-wall solver) evaluates the
    basis as discretization.basis_values does: monomials below LEGENDRE_FROM, Legendre products from it on.
    A mismatch would pair one basis in the self block with another in the blocks between disks."""
    from quadroar_mj.fluids.stokes import discretization, wall_rules

    xi, eta, w = wall_rules.graded_rule(7, 28, 0.1, 1.0, 0.3)
    E = np.eye(3)
    X, Wp = wall_rules.disk_points(np.zeros(3), E, 1.5, degree, xi, eta, w, discretization.basis(degree))
    expected = 1.5**2 * w[:, None] * discretization.basis_values(degree, xi, eta)
    assert np.abs(Wp - expected).max() < 1e-12 * np.abs(expected).max()
    assert np.allclose(X[:, :2], 1.5 * np.stack([xi, eta], axis=1)) and (degree >= LEGENDRE_FROM) == (degree > 8)


def test_the_rule_between_close_disks_is_frame_indifferent():
    """The gap's rule is oriented by each disk's direction to the other, so R of two close disks in any
    orientation, in a rotated and shifted frame, is the rotated R to round-off (measured 3.6e-15), face to
    face (no direction in either disk's plane) included."""
    from quadroar_mj import lie

    def rot(v):
        return lie.quat_to_matrix(lie.rpy_to_quat(np.asarray(v)))

    rng = np.random.default_rng(1)
    solver = Solver(1.0, Resolution(4))
    for k in range(20):
        d = rng.uniform(2.1, 2.7)
        frames = np.stack([rot(rng.uniform(-np.pi, np.pi, 3)), rot(rng.uniform(-np.pi, np.pi, 3))])
        if k == 0:
            frames = np.stack([rot([0.0, np.pi / 2, 0.0])] * 2)
        centres = np.array([[0.0, 0, 0], [d, 0, 0]])
        R0 = solver.resistance(centres, frames, np.ones(2))
        Q, x = rot(rng.uniform(-np.pi, np.pi, 3)), rng.normal(size=3)
        R1 = solver.resistance(centres @ Q.T + x, np.einsum("ij,njk->nik", Q, frames), np.ones(2))
        T = np.kron(np.eye(4), Q)
        assert np.abs(T.T @ R1 @ T - R0).max() < 1e-13 * np.abs(R0).max(), (k, d)


def test_a_scenario_with_disks_too_close_is_refused_naming_what_reaches_it():
    base = {"fluid.model": "stokes"}
    with pytest.raises(ScenarioError) as err:  # 3.6 a: degree 2 reaches 4 a, degree 3 reaches 3 a
        qm.load("fig4_k2", overrides={**base, "geometry.b": 1.8})
    assert err.value.key == "fluid.resolution" and "fluid.resolution 3" in str(err.value)
    qm.load("fig4_k2", overrides={**base, "geometry.b": 1.8, "fluid.resolution": 3})
    with pytest.raises(ScenarioError) as err:  # 2.3 a: degree 8 only (it reached 2.5 a on the default rule)
        qm.load("fig4_k2", overrides={**base, "geometry.b": 1.15})
    assert err.value.key == "fluid.resolution" and "fluid.resolution 8" in str(err.value)
    qm.load("fig4_k2", overrides={**base, "geometry.b": 1.15, "fluid.resolution": 8})
    with pytest.raises(ScenarioError) as err:  # 2.2 a (issue 29's b/a = 1.1): degree 11 only
        qm.load("fig4_k2", overrides={**base, "geometry.b": 1.1})
    assert err.value.key == "fluid.resolution" and "fluid.resolution 11" in str(err.value)
    qm.load("fig4_k2", overrides={**base, "geometry.b": 1.1, "fluid.resolution": 11})
    with pytest.raises(ScenarioError) as err:  # 2.1 a: no resolution
        qm.load("fig4_k2", overrides={**base, "geometry.b": 1.05})
    assert err.value.key == "geometry.b" and "move the disks apart" in str(err.value)
    assert "the polynomial degree limits it, 11 at most" in str(err.value)
    with pytest.raises(ScenarioError) as err:  # the front and rear disks at the stroke's shortest
        qm.load("fig4_k2", overrides={**base, "geometry.l": 1.8, "program.s0": 0.3})
    assert err.value.key == "fluid.resolution" and "3.6 a" in str(err.value)
    qm.load("fig4_k2", overrides={"geometry.b": 1.1})  # the paper's model has no interactions to get wrong
