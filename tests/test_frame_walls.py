"""The I-frame's rods coupled with the disks near no-slip walls (fluids/stokes/rods.py in
near_wall.WallSolver): the rods' images against slender-body theory near a wall, the free-space coupling
recovered as the wall recedes, symmetry, positivity and frame indifference, the rules' convergence, an
independent solution of the whole swimmer above a wall (regularized Stokeslets with Blake's images, written
here), the refusal of a rod that crosses a wall, and the two backends on one run."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_frame import stokeslet_system
from test_frame_stokes import SHAPE, _swimmer_points, coupled, disks

import quadroar_mj as qm
from quadroar_mj import analytic, fluids, lie, resistance
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.fluids.stokes import images, near_wall, rod_images, rods, solver
from quadroar_mj.mj import drag
from quadroar_mj.swimmer import Swimmer


def walled(sw: Swimmer, walls, **kw) -> near_wall.WallSolver:
    return near_wall.WallSolver(sw.mu, walls, frame_radius=sw.frame_radius, flange=(2 * sw.b, sw.a), **kw)


def _six(sw: Swimmer, R, frame=True, rates=None):
    """The swimmer's 6x6 system (A, f) at SHAPE from the disks' resistance R (body components), with the
    frame's resistive rods added (frame) or not."""
    six, rhs = np.empty((6, 6)), np.empty(6)
    rates = np.zeros(5) if rates is None else rates
    resistance.quadroar_system_coupled(
        sw.b, sw.l, sw.frame if frame else None, SHAPE, rates, R, six, rhs, resistance.workspace()
    )
    return six, rhs


def _rod_image(h: float, L: float = 100.0, refine: float = 1.0) -> np.ndarray:
    """A straight rod's own image block, mode 0 (a uniform force), along, across and normal, for a rod
    along x1 at height h above the wall x3 = 0 (rods.line_image_block on its image rule)."""
    walls = np.array([[0.0, 0.0, 1.0, 0.0]])
    frames, offsets = images.wall_frames(walls), walls[:, 3].copy()
    centre, axis = np.array([0.0, 0.0, h]), np.array([1.0, 0.0, 0.0])
    Y, Wr = rod_images.image_points(centre, axis, L, round(rods.PANEL_NODES * refine), frames, offsets)
    out = np.zeros((6, 6))
    rod_images.line_image_block(Y, Wr, np.eye(3), Y, Wr, frames, offsets, 1 / (8 * np.pi), out)
    return np.array([out[0, 0], out[2, 2], out[4, 4]])


def test_a_rods_images_have_slender_body_theorys_logarithm_near_a_wall():
    """A slender rod parallel to a wall at height h (r << h << L) has the resistances 2 pi mu L / (ln(2 h / r)
    + c) along and 4 pi mu L / (ln(2 h / r) + c') across, parallel or normal to the wall (Katz, Blake &
    Paveri-Fontana 1975; de Mestre & Russel 1975): so its mobility grows by ln 2 / (2 pi mu L) along and
    ln 2 / (4 pi mu L) across as h doubles, whatever the constants. Near walls the rod's self block is its
    free-space mobility plus its images' (rods.add_rods_at), and the images' growth from h to 2 h has
    these logarithms within 3 % at h = 0.25 and 0.5 of L = 100 (measured 1.3 % and 2.5 % along, 0.4 % and
    0.7 % parallel across, 2e-8 normal), the error falling like h / L. Their rule refined twice moves them
    by 3e-15."""
    L = 100.0
    errors = []
    for h in (0.25, 0.5):
        growth = (_rod_image(2 * h, L) - _rod_image(h, L)) * 2 * np.pi * L / math.log(2)
        errors.append(np.abs(growth / [1.0, 0.5, 0.5] - 1).max())
    assert errors[1] < 0.03 and 1.7 < errors[1] / errors[0] < 2.3, errors
    assert np.abs(_rod_image(0.5, L, 2.0) / _rod_image(0.5, L) - 1).max() < 1e-12


def test_as_the_wall_recedes_the_coupling_becomes_free_spaces():
    """The frame's coupling (R with the frame less R without) above a wall H away tends to the free-space
    solver's like 1 / H: H times their difference is the same at H = 100 and 1000 within 10 % (measured
    2.47 and 2.34 of the coupling's size), and at 1000 it is 2.3e-3 of it. The rods near walls before
    this model had no coupling at all: 100 % of it off at every H."""
    sw = Swimmer(frame_radius=0.05)
    c, F, one = disks(sw)
    free = coupled(sw).resistance(c, F, one) - solver.Solver(1.0).resistance(c, F, one)
    size = np.abs(free).max()
    scaled = []
    for H in (100.0, 1000.0):
        walls = [[0.0, 0.0, 1.0, -H]]
        part = walled(sw, walls).resistance(c, F, one) - near_wall.WallSolver(1.0, walls).resistance(c, F, one)
        scaled.append(H * np.abs(part - free).max() / size)
    assert abs(scaled[1] / scaled[0] - 1) < 0.1 and scaled[1] / 1000 < 3e-3, scaled


def test_near_a_wall_the_coupled_frame_is_symmetric_positive_and_frame_indifferent():
    """Above a wall (the disks 0.42-1.0 a off it, the rods 1.2 a) the disks' resistance with the frame coupled
    in is symmetric, the swimmer's 6x6 with the rods' own part added back is positive definite, and the
    whole scene turned and moved, wall included, turns R with it (measured 3e-15)."""
    sw = Swimmer(frame_radius=0.2)
    c, F, one = disks(sw)
    walls = np.array([[0.0, 0.0, 1.0, -1.2]])
    R = walled(sw, walls).resistance(c, F, one)
    assert np.array_equal(R, R.T)
    assert np.linalg.eigvalsh(_six(sw, R)[0]).min() > 0
    rng = np.random.default_rng(5)
    for _ in range(2):
        Q = lie.quat_to_matrix(lie.rpy_to_quat(rng.uniform(-3, 3, 3)))
        shift = rng.normal(size=3) * 3
        turned = np.concatenate([walls[:, :3] @ Q.T, walls[:, 3:] + walls[:, :3] @ Q.T @ shift[:, None]], axis=1)
        Rw = walled(sw, turned).resistance(c @ Q.T + shift, Q[None] @ F, one)
        T = np.kron(np.eye(8), Q)
        assert np.abs(T.T @ Rw @ T - R).max() < 1e-12 * np.abs(R).max()


def test_near_a_wall_the_rules_converge():
    """Flat disks 0.2 a above a wall, so that the flanges run 0.3 a above it (radius 0.05): the coupling
    against itself on the rods' rules refined twice and the disks' graded ones twice more is within 2e-5
    of its size (measured 4.1e-6; 1.5e-6 with the disks 0.5 a off)."""
    sw = Swimmer(frame_radius=0.05)
    c, F, one = disks(sw, np.array([1.3, 0.0, 0.1, -0.1, 0.05]))
    walls = [[0.0, 0.0, 1.0, -0.3]]
    R0 = near_wall.WallSolver(1.0, walls).resistance(c, F, one)
    part = walled(sw, walls).resistance(c, F, one) - R0
    fine = walled(sw, walls, rod_refine=2.0, pair_refine=3.0).resistance(c, F, one) - R0
    assert np.abs(part - fine).max() < 2e-5 * np.abs(fine).max()


def test_a_rod_nearer_a_wall_than_two_of_its_radii_is_refused():
    """The same flat disks with a thick frame (radius 0.2): 0.3 a above the wall the flanges' axes are 1.5
    radii off it, where a rod's own block (its free mobility plus its images') is no longer positive, and
    the solver refuses, naming geometry.frame_radius; the disks themselves clear the wall (0.2 a). 0.45 a
    above it (2.25 radii) it solves. A run that starts with the frame 0.3 a off the wall is refused by both
    backends with that line."""
    sw = Swimmer(frame_radius=0.2)
    c, F, one = disks(sw, np.array([1.3, 0.0, 0.1, -0.1, 0.05]))
    with pytest.raises(ValueError, match="geometry.frame_radius 0.2"):
        walled(sw, [[0.0, 0.0, 1.0, -0.3]]).resistance(c, F, one)
    assert near_wall.WallSolver(1.0, [[0.0, 0.0, 1.0, -0.3]]).gaps(c, F, one).min() > 0.19
    assert np.isfinite(walled(sw, [[0.0, 0.0, 1.0, -0.45]]).resistance(c, F, one)).all()
    # a run that starts there: both backends refuse with the solver's line (MuJoCo's entry point gives NaN,
    # and its first evaluation, the matched inertia, asks the model why: mj.drag.CompiledFluid)
    scn = qm.load("wall_stokes", overrides={"geometry.frame_radius": 0.2, "initial.position": [14.7, 0, 0]})
    for backend in ("analytic", "mujoco"):
        with pytest.raises(qm.RunError, match="geometry.frame_radius 0.2"):
            qm.run(scn, backend=backend)


def blake_images(X, Y, z0):
    """Blake's (1971) image system of a no-slip plane x3 = z0, written here from its classical form: the
    velocity at the points X (n, 3) per unit force at Y (m, 3), less the free-space Stokeslet, times 8 pi
    mu, as (n, m, 3, 3): -S(R) + 2 h (delta_jk - 2 delta_j3 delta_k3) d/dR_k [h R_i / R^3 - (delta_i3 / R +
    R_i R_3 / R^3)], with R = x - y* (y* the mirror point) and h the source's height."""
    h = (Y[:, 2] - z0)[None, :, None, None]
    R = X[:, None, :] - (Y * [1.0, 1.0, -1.0] + [0.0, 0.0, 2.0 * z0])[None]
    r = np.linalg.norm(R, axis=-1)[..., None, None]
    Ri, Rk = R[..., :, None], R[..., None, :]
    I = np.eye(3)
    e3 = I[2][:, None] * np.ones(3)[None]  # delta_i3 (rows)
    R3 = R[..., 2][..., None, None]
    dP = h * (I / r**3 - 3 * Ri * Rk / r**5) + e3 * Rk / r**3 - (I * R3 + Ri * e3.T) / r**3 + 3 * Ri * R3 * Rk / r**5
    return -(I / r + Ri * Rk / r**3) + 2 * h * dP * [1.0, 1.0, -1.0]


def test_blakes_images_written_here_vanish_on_the_wall():
    """The independent image system below (blake_images) cancels the Stokeslet on the wall to round-off,
    and leaves it alone far from the wall: the check of the check."""
    rng = np.random.default_rng(6)
    Y = rng.uniform(-1, 1, (5, 3)) + [0.0, 0.0, 2.0]
    X = np.concatenate([rng.uniform(-3, 3, (7, 2)), np.full((7, 1), -0.5)], axis=1)
    d = X[:, None, :] - Y[None]
    r = np.linalg.norm(d, axis=-1)[..., None, None]
    S = np.eye(3) / r + d[..., :, None] * d[..., None, :] / r**3
    assert np.abs(S + blake_images(X, Y, -0.5)).max() < 1e-14 * np.abs(S).max()
    far = blake_images(Y + [0.0, 0.0, 1e4], Y, -0.5)
    assert np.abs(far).max() < 1e-3


def _stokeslets_above(X, U, h, z0):
    """test_frame.stokeslet_system above the wall x3 = z0, with Blake's images (blake_images)."""
    return stokeslet_system(X, U, h, images=lambda P: blake_images(P, P, z0))


def test_regularized_stokeslets_with_blakes_images_confirm_the_coupled_frame_near_a_wall():
    """An independent solution of the actual geometry above a wall: the four disks and the three rods
    (closed cylinders of radius 0.2, b = l = 5) covered with regularized Stokeslets 1/6 apart, with Blake's
    images written here (blake_images), the wall 1.2 a below the frame (6 rod radii; the disks 0.42-1.0 a
    off it). The rigid swimmer's added resistance, the 6x6 diagonal with the frame less without, each from
    its own method:
    - the coupled rods are within 1 % of the Stokeslets for the motions parallel to the wall (x, y, and
      turning about its normal), 8 % across it and 9 % pitching, and 20 % rolling, where the flanges move
      across the wall with a gradient along them; with the wall 2 a below (10 radii) 0.1-0.9 %, 4.0 %,
      4.2 % and 10.6 %. The Stokeslets move by 1 % or less from 1/6 to 1/8 apart. What is left is the
      rod's: a lone rod 6 radii above the wall is 1-5 % too resistive translating and 10 % turning across
      it (its two modes and slender-body theory's constants there);
    - the resistive rods, uncoupled, as near walls before this model, are 7-63 % off (29 % or more for
      every motion across the wall and turning about its normal)."""
    sw = Swimmer(frame_radius=0.2)
    H, h = 1.2, 1 / 6
    A, _ = _stokeslets_above(*_swimmer_points(sw, h, True), h, -H)
    A0, _ = _stokeslets_above(*_swimmer_points(sw, h, False), h, -H)
    theirs = np.diag(A - A0)
    c, F, one = disks(sw)
    walls = [[0.0, 0.0, 1.0, -H]]
    R0 = near_wall.WallSolver(1.0, walls).resistance(c, F, one)
    bare = _six(sw, R0, frame=False)[0]
    off = {}
    for name, R in (("coupled", walled(sw, walls).resistance(c, F, one)), ("uncoupled", R0)):
        off[name] = np.abs(np.diag(_six(sw, R)[0] - bare) / theirs - 1)
    parallel = [0, 1, 5]
    assert off["coupled"][parallel].max() < 0.02 and off["coupled"].max() < 0.22, off
    assert off["uncoupled"][[2, 4, 5]].min() > 0.25 and off["uncoupled"].max() > 0.5, off


def test_both_backends_run_the_coupled_frame_near_a_wall():
    """wall_stokes with frame_radius 0.1 (the rods 3 a off the wall) over two periods, the analytic solver
    (the compiled WallSolver) against MuJoCo's engine plugin (wall_entries.wall_rods_cfunc): what the frame
    changes in the path agrees within 3 % (measured 1.3 %; the paths themselves 2.9 % apart, 2.0 %
    frameless, MuJoCo's step). Control: the rods resistive near walls, as before this model, change it
    12.6 % differently."""
    scn = qm.load("wall_stokes", overrides={"duration.periods": 2, "geometry.frame_radius": 0.1})
    bare = scn.with_overrides({"geometry.frame_radius": 0.0})
    t = analytic.sample_times(scn.program, periods=2, samples_per_period=4)

    def path(s, fluid=None):
        fluid = s.fluid() if fluid is None else fluid
        return analytic.integrate(s.swimmer, s.program, t, fluid=fluid, position=s.position, quaternion=s.quaternion)

    assert scn.mujoco.drag == "plugin"
    change = path(scn).position - path(bare).position
    mj = mjb.simulate(scn, t).position - mjb.simulate(bare, t).position
    resistive = fluids.make("stokes", mu=scn.swimmer.mu, walls=scn.fluid().walls)  # no swimmer: no coupling
    resistive.frame_radius = scn.swimmer.frame_radius
    before = path(scn, resistive).position - path(bare).position
    size = np.abs(change).max()
    assert np.abs(mj - change).max() < 0.03 * size and np.abs(before - change).max() > 0.08 * size


def test_the_compiled_entry_points_give_the_solvers_resistance():
    """MuJoCo evaluates the rods near walls through compiled entry points (the near-wall C has no rods):
    the coupled one (wall_entries.wall_rods_cfunc, what the plugin applies) and R itself
    (wall_rods_resistance_cfunc, the backend's own evaluations: one call, not 24). Both give the solver's
    R to round-off, and where the solver refuses (a rod too near the wall) the evaluation raises its line."""
    sw = Swimmer(frame_radius=0.1)
    c, F, one = disks(sw, np.array([1.3, 0.0, 0.1, -0.1, 0.05]))
    fluid = fluids.make("stokes", mu=1.0, walls=[[0.0, 0.0, 1.0, -0.5]], swimmer=sw)
    assert fluid.couples_frame and fluid.native_resistance_entry() is not None
    compiled = drag.CompiledFluid(fluid)
    R = fluid.solver.resistance(c, F, one)
    assert np.abs(compiled.resistance(c, F, one) - R).max() < 1e-14 * np.abs(R).max()
    twists = np.random.default_rng(7).normal(size=(4, 6))
    assert (
        np.abs(compiled.wrenches(c, F, one, twists) + (R @ twists.ravel()).reshape(4, 6)).max()
        < 1e-13 * np.abs(R).max()
    )
    near = fluids.make("stokes", mu=1.0, walls=[[0.0, 0.0, 1.0, -0.15]], swimmer=sw)
    with pytest.raises(ValueError, match="geometry.frame_radius 0.1"):
        drag.CompiledFluid(near).resistance(c, F, one)
