"""The I-frame in the fluid (geometry.frame_radius): each link a slender rod whose drag joins the disks'.

The rod's resistance (resistance.rod_resistance, Tirado, Martinez & Garcia de la Torre's cylinder) is checked
against slender-body theory's leading terms and against an independent solution of the cylinder's own
Stokes problem (regularized Stokeslets on its surface); its placement in the 6x6 system against an
assembly written here; its power against the dissipation metric; and frame_radius 0 against today's runs."""

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import fluids, forces, gaits, resistance
from quadroar_mj.fluids import fidelity
from quadroar_mj.scenario import ScenarioError
from quadroar_mj.swimmer import Swimmer


def rod(length, radius, mu=1.0):
    """(along, across, turn, spin) from the kernel's 6x6 block of a rod along x1."""
    out = np.empty((6, 6))
    resistance.rod_resistance(mu, radius, length, 0, out)
    assert np.count_nonzero(out - np.diag(np.diag(out))) == 0
    return out[0, 0], out[1, 1], out[4, 4], out[3, 3]


def test_a_rod_has_slender_body_theorys_leading_terms():
    """Written as C / (ln p + g) (C = 2 pi mu L along, 4 pi mu L across, pi mu L^3 / 3 turning), the rod's
    resistances have slender-body theory's logarithm exactly and its constants g for a cylinder (the local
    logarithm averaged over the rod with the force density's weight: ln 4 - 3/2, ln 4 - 1/2, ln 4 - 11/6)
    to the next order: within 0.1, 0.06 and 0.22 at every p from 1e2 to 1e6 (measured 0.09, 0.05, 0.21,
    Tirado's end corrections fitted at p <= 30 against the asymptotic averages). A factor wrong (2 pi for
    4 pi) or a log of the wrong argument moves g by ln 2 or more, or makes it drift with p."""
    L, mu = 10.0, 1.3
    scales = (2 * np.pi * mu * L, 4 * np.pi * mu * L, np.pi * mu * L**3 / 3)
    sbt = (np.log(4) - 1.5, np.log(4) - 0.5, np.log(4) - 11 / 6)
    for p in (1e2, 1e3, 1e4, 1e6):
        along, across, turn, spin = rod(L, 0.5 * L / p, mu)
        for ours, scale, theirs, slack in zip((along, across, turn), scales, sbt, (0.1, 0.06, 0.22), strict=True):
            assert abs(scale / ours - np.log(p) - theirs) < slack, (p, scale / ours - np.log(p), theirs)
        assert spin == pytest.approx(4 * np.pi * mu * (0.5 * L / p) ** 2 * L, rel=1e-14)


def cylinder_points(L, r, h):
    """Points about h apart on a closed cylinder along x1 (side rings, and the two end caps)."""
    nt, nz = max(8, round(2 * np.pi * r / h)), round(L / h)
    th = 2 * np.pi * (np.arange(nt) + 0.5) / nt
    z = -L / 2 + L * (np.arange(nz) + 0.5) / nz
    side = np.stack([np.repeat(z, nt), r * np.tile(np.cos(th), nz), r * np.tile(np.sin(th), nz)], 1)
    caps = []
    for end in (-L / 2, L / 2):
        caps.append([[end, 0.0, 0.0]])
        for k in range(1, max(1, round(r / h)) + 1):
            m = max(6, round(2 * np.pi * r * k / max(1, round(r / h)) / h))
            ph = 2 * np.pi * np.arange(m) / m
            rr = r * k / max(1, round(r / h))
            caps.append(np.stack([np.full(m, end), rr * np.cos(ph), rr * np.sin(ph)], 1))
    return np.concatenate([side, *[np.asarray(c) for c in caps]])


def stokeslet_system(X, U, h, blob=0.3, images=None):
    """Regularized Stokeslets (Cortez, Fauci & Medovikov 2005, blob blob * h; mu = 1) at points X (n, 3)
    of one body moving rigidly about the origin, plus the points' own velocities U (n, 3): (A, f) of its
    6x6 system A xi = f, A the body's resistance and f the wrench the own velocities drive. images: a
    wall's image part of the kernel, images(X) (n, n, 3, 3) times 8 pi mu (test_frame_walls.blake_images)."""
    n, eps2 = len(X), (blob * h) ** 2
    d = X[:, None, :] - X[None, :, :]
    r2 = (d**2).sum(-1)[..., None, None]
    S = ((r2 + 2 * eps2) * np.eye(3) + d[..., :, None] * d[..., None, :]) / (r2 + eps2) ** 1.5
    if images is not None:
        S = S + images(X)
    S = (S / (8 * np.pi)).transpose(0, 2, 1, 3).reshape(3 * n, 3 * n)
    rigid = np.zeros((3 * n, 6))
    for i, x in enumerate(X):
        rigid[3 * i : 3 * i + 3, :3] = np.eye(3)
        rigid[3 * i : 3 * i + 3, 3:] = -np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])
    sol = np.linalg.solve(S, np.concatenate([rigid, np.reshape(U, (-1, 1))], axis=1))
    return rigid.T @ sol[:, :6], -rigid.T @ sol[:, 6]


def stokeslet_resistance(L, r, h, blob=0.3):
    """The cylinder's 6x6 resistance about its centre from regularized Stokeslets at its surface points:
    the forces that move every point rigidly."""
    X = cylinder_points(L, r, h)
    return stokeslet_system(X, np.zeros_like(X), h, blob)[0]


def test_a_rod_matches_an_independent_solution_of_the_cylinders_stokes_problem():
    """A cylinder of L = 10, d = 1 (p = 10, the frame's body link at frame_radius 0.5) solved with
    regularized Stokeslets at spacing r / 3 (1218 points): along, across and turning within 3 % of the rod
    (measured 2.6, 1.5, 0.4 %; the Stokeslets themselves move by up to 1 % from spacing r / 2 to r / 4).
    The bare leading terms (2 pi mu L / ln p, ...), without the end corrections, are 7-35 % off: the check
    can fail."""
    L, r = 10.0, 0.5
    R = stokeslet_resistance(L, r, r / 3)
    ours = rod(L, r)
    theirs = (R[0, 0], R[1, 1], R[4, 4])
    for a, b in zip(ours, theirs, strict=False):
        assert abs(a / b - 1) < 0.03
    p = L / (2 * r)
    bare = (2 * np.pi * L / np.log(p), 4 * np.pi * L / np.log(p), np.pi * L**3 / (3 * np.log(p)))
    assert all(abs(a / b - 1) > 0.05 for a, b in zip(bare, theirs, strict=True))


def cross(c):
    return np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])


def test_the_frames_resistance_is_its_three_rods_moved_to_the_reference_point():
    """A(frame) - A(no frame) = sum over the body link and the flanges (rim to rim) of J^T R_rod J, J the rigid-body map
    from the reference point to the rod's centre (assembled here with cross-product matrices); the drive
    f is unchanged (the shape's rates put no net wrench on the frame)."""
    shape, rates = np.array([1.7, 0.3, -0.2, 0.9, 0.4]), np.array([0.8, 0.1, -0.3, 0.2, 0.5])
    sw0, sw = Swimmer(), Swimmer(frame_radius=0.1, mu=2.0)
    A, f = resistance.grand_resistance(sw, shape, rates)
    A0, f0 = resistance.grand_resistance(Swimmer(mu=2.0), shape, rates)
    half = sw0.l + shape[0]
    expected = np.zeros((6, 6))
    flange = 2 * (sw.b - sw.a)  # rim to rim
    for centre, length, axis in (((0, 0, 0), 2 * half, 0), ((half, 0, 0), flange, 1), ((-half, 0, 0), flange, 1)):
        block = np.empty((6, 6))
        resistance.rod_resistance(2.0, 0.1, length, axis, block)
        J = np.eye(6)
        J[:3, 3:] = -cross(np.array(centre, float))
        expected += J.T @ block @ J
    np.testing.assert_allclose(A - A0, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_array_equal(f, f0)
    assert np.all(np.linalg.eigvalsh(expected) > 0)


def test_the_frames_power_is_its_resistance_and_the_metric_holds_it():
    """With the shape still, the frame's power is the twist through its resistance; over a run, the power
    the loads report (disks and frame) is r'^T G r' with the dissipation metric G at every sample."""
    sw = Swimmer(frame_radius=0.05)
    shape, twist = np.array([0.5, 0.2, 0.1, -0.3, 0.7]), np.array([0.3, -0.2, 0.5, 0.1, 0.04, -0.07])
    A, _ = resistance.grand_resistance(sw, shape)
    A0, _ = resistance.grand_resistance(Swimmer(), shape)
    assert resistance.frame_power(sw, shape, np.zeros(5), twist) == pytest.approx(twist @ (A - A0) @ twist, rel=1e-12)
    # with the shape moving: each rod's own twist (the flanges at +-s' across their axis) through its
    # resistance, and the body link's stretch (x s' / (l + s) along it: along s'^2 / 3), rod by rod
    rates = np.array([0.7, 0.2, -0.1, 0.3, 0.5])
    half = sw.l + shape[0]
    expected = 0.0
    for centre, length, axis, slide in (
        (0.0, 2 * half, 0, 0.0),
        (half, 2 * (sw.b - sw.a), 1, 1.0),
        (-half, 2 * (sw.b - sw.a), 1, -1.0),
    ):
        block = np.empty((6, 6))
        resistance.rod_resistance(sw.mu, sw.frame_radius, length, axis, block)
        xi = np.concatenate([twist[:3] + np.cross(twist[3:], [centre, 0.0, 0.0]) + [slide * rates[0], 0, 0], twist[3:]])
        expected += xi @ block @ xi + (block[0, 0] * rates[0] ** 2 / 3.0 if axis == 0 else 0.0)
    assert resistance.frame_power(sw, shape, rates, twist) == pytest.approx(expected, rel=1e-12)
    scn = qm.load("fig4_k2", overrides={"geometry.frame_radius": 0.05, "duration.periods": 1})
    scn = scn.with_overrides({"output.samples_per_period": 6})
    traj = qm.run(scn)
    loads = forces.analytic_loads(scn.swimmer, None, traj, scn.program)
    shapes, rates = scn.program.shape(traj.t)
    metric = [r @ gaits.dissipation_metric(scn.swimmer, s) @ r for s, r in zip(shapes, rates, strict=True)]
    np.testing.assert_allclose(loads["power"], metric, rtol=1e-10)
    bare = scn.with_overrides({"geometry.frame_radius": 0.0})
    no_frame = forces.analytic_loads(bare.swimmer, None, qm.run(bare), bare.program)
    # the frame adds dissipation wherever the body moves (at s' = 0 here it is still: the disks' spins cancel)
    moving = np.abs(rates[:, 0]) > 1e-9
    assert np.all(loads["power"][moving] > 1.2 * no_frame["power"][moving])
    np.testing.assert_allclose(loads["power"][~moving], no_frame["power"][~moving], rtol=1e-12)


def test_frame_radius_zero_is_todays_swimmer_bit_for_bit():
    for name, extra in (("fig4_k2", {"duration.periods": 2}), ("wall_slide", {"duration.periods": 1})):
        base = qm.run(qm.load(name, overrides=extra))
        zero = qm.run(qm.load(name, overrides={**extra, "geometry.frame_radius": 0}))
        np.testing.assert_array_equal(base.position, zero.position)
        np.testing.assert_array_equal(base.quaternion, zero.quaternion)


def test_a_thicker_frame_slows_every_maneuver_and_the_limit_is_logarithmic():
    """Every maneuver's net motion per cycle falls as the rods thicken (the frame only adds resistance); as
    frame_radius -> 0 it comes back to the paper's, but only like 1 / ln(1 / frame_radius): at 1e-6 a the
    frame still takes 13-25 % of these (the paper's "negligible" frame is not)."""
    radii = (1e-6, 0.01, 0.05, 0.2)
    for quantity in ("direct", "yaw", "pitch"):
        paper = fidelity.net_motion(Swimmer(), quantity, None)
        ratios = [fidelity.net_motion(Swimmer(frame_radius=r), quantity, None) / paper for r in radii]
        assert all(0 < b < a < 1 for a, b in zip(ratios, ratios[1:], strict=False)), (quantity, ratios)
        # 1 - ratio against 1 / ln(1 / r): nearly proportional over six decades of r
        slope = [(1 - q) * np.log(1 / r) for q, r in zip(ratios[:2], radii[:2], strict=True)]
        assert 0.5 < slope[0] / slope[1] < 2.0


def test_the_stokes_model_takes_the_frame_too():
    """The frame adds to the Stokes model's coupled system in the same 6x6 equations (its rods coupled with
    the disks: test_frame_stokes.py): the k = 2 step shrinks by the same kind of factor as in the paper's
    model (measured 0.433 against 0.442). A model made without the swimmer's frame refuses it."""
    models = {r: fluids.make("stokes", mu=1.0, swimmer=Swimmer(frame_radius=r)) for r in (0.0, 0.05)}
    cases = (("none", 0.0), ("thin", 0.05))
    step = {m: fidelity.net_motion(Swimmer(frame_radius=r), "k = 2 step", models[r]) for m, r in cases}
    paper = {m: fidelity.net_motion(Swimmer(frame_radius=r), "k = 2 step", None) for m, r in cases}
    assert 0.3 < step["thin"] / step["none"] < 0.9
    assert step["thin"] / step["none"] == pytest.approx(paper["thin"] / paper["none"], rel=0.1)
    with pytest.raises(ValueError, match="frame_radius"):
        fidelity.net_motion(Swimmer(frame_radius=0.05), "k = 2 step", models[0.0])


@pytest.mark.parametrize(
    "value, words",
    [
        (-0.1, ">= 0"),
        ("thin", ">= 0"),
        (True, ">= 0"),
        (float("nan"), ">= 0"),
        (1.0, "smaller than the disk"),
        (0.9, "slender"),
    ],
)
def test_bad_frame_radii_are_one_line_errors(tmp_path, capsys, value, words):
    with pytest.raises(ScenarioError) as err:
        qm.load("fig4_k2", overrides={"geometry.frame_radius": value, "geometry.l": 4.0})
    assert err.value.key == "geometry.frame_radius" and words in str(err.value)
    assert len(str(err.value).splitlines()) == 1
