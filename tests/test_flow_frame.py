"""The I-frame's own flow (frame_flow.py): a framed free swimmer's flow is force- and torque-free again and
falls like its stresslet (the disks' alone would not), the rods' line of Stokeslets converges and its coarse
rule holds beyond its reach, a rod carries its velocity to slender-body accuracy, the field stays
divergence free and vanishes on a wall, and the flow command draws it."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
from test_flow import divergence

import quadroar_mj as qm
from quadroar_mj import cli, flowfield, fluids, frame_flow
from quadroar_mj.swimmer import Swimmer

T = 0.3


def _at_start(name: str, **overrides):
    scn = qm.load(name, overrides={"geometry.frame_radius": 0.1, **overrides})
    shape, rates = scn.program.shape(np.array([T]))
    return flowfield.at_state(scn, scn.position, scn.quaternion, shape[0], rates[0])


def _directions(n: int, seed: int) -> np.ndarray:
    e = np.random.default_rng(seed).normal(size=(n, 3))
    return e / np.linalg.norm(e, axis=1)[:, None]


def test_the_framed_swimmers_flow_is_force_free_and_falls_like_its_stresslet():
    """With the rods' forces the swimmer puts no net force or torque on the fluid (they balance the disks'),
    and the field falls like 1/r^2 onto the first moment's, the difference like 1/r. Control: the disks'
    densities alone carry a net force (the frame's drag) and their flow falls like 1/r."""
    for model in ("free_space", "stokes"):
        snap = _at_start("fig4_k2", **{"fluid.model": model})
        centre = snap.position
        F, D = snap.moments(centre)
        disks = dataclasses.replace(snap, frame=None)
        F0, _ = disks.moments(centre)
        assert np.abs(F).max() < 1e-12 * np.abs(F0).max() and np.abs(D - D.T).max() < 1e-12 * np.abs(D).max()
        e = _directions(20, 2)
        scaled, errs, bare = [], [], []
        for R in (1e2, 1e3, 1e4):
            u = snap.velocity(centre + R * e)
            scaled.append(np.abs(u).max() * R**2)
            errs.append(np.abs(u - snap.far_field(centre + R * e, centre)).max() / np.abs(u).max())
            bare.append(np.abs(disks.velocity(centre + R * e)).max() * R)
        # u r^2 converges, its change falling tenfold with r (the 1/r correction)
        assert abs(scaled[2] / scaled[1] - 1) < 0.2 * abs(scaled[1] / scaled[0] - 1) and errs[-1] < 1e-3, (scaled, errs)
        assert all(8 < a / b < 12 for a, b in itertools.pairwise(errs)), errs
        # 1/r: a net force; at r = 1e4 the disks alone are some 50 times the whole flow
        assert abs(bare[2] / bare[1] - 1) < 0.05 and bare[2] / 1e4 > 10 * scaled[2] / 1e8, (bare, scaled)


def _single_rod(n: int, twist=(0.0, 0.0, 1.0, 0.0, 0.0, 0.0), length=10.0):
    """The flow of one rod of radius 0.1 along x1 alone (its line on n nodes) at twist (v, w)."""
    sw = Swimmer(frame_radius=0.1)
    v, w = np.array(twist[:3]), np.array(twist[3:])
    X, F = frame_flow.rod_forces(sw, np.zeros(3), np.eye(3)[0], length, v, w, 0.0, n)
    rod = frame_flow.FrameFlow(np.zeros((1, 3)), np.eye(3)[:1], np.array([length]), (X, F), (X, F))
    return flowfield.Snapshot([], 1.0, None, "free_space", frame=rod)


def test_the_rods_line_converges_and_the_coarse_rule_holds_beyond_its_reach():
    """One rod of L = 10, r = 0.1 against its line on 2048 nodes: on n nodes (spacing h = L / n) within 1e-6
    from 4 h off the axis (measured 2.7e-7 at n = 100), 5e-4 at 2 h; the coarse rule (16 nodes) within 1e-9
    from COARSE_REACH L on (1.9e-12), and 3e-3 off at L / 10 (so the choice of rule matters)."""
    reference = _single_rod(2048)

    def off(n, d):
        x = np.linspace(-4.9, 4.9, 7)
        P = np.concatenate([np.stack([x, 0 * x, d + 0 * x], 1), np.stack([x, d + 0 * x, 0 * x], 1), [[5 + d, 0, 0]]])
        ref = reference.velocity(P)
        return np.abs(_single_rod(n).velocity(P) - ref).max() / np.abs(ref).max()

    assert off(100, 0.4) < 1e-6 and 1e-5 < off(100, 0.2) < 5e-3
    assert off(256, 4 * 10 / 256) < 1e-6
    assert off(frame_flow.MIN_NODES, frame_flow.COARSE_REACH * 10) < 1e-9 and off(frame_flow.MIN_NODES, 1.0) > 1e-3


def test_a_rod_carries_its_velocity_to_slender_body_accuracy():
    """The resistive density's flow on the rod's surface, at mid-length: the rod's velocity within the
    resistive-force approximation's O(1 / ln(L / r)) (p = 50: 0.97-1.18 across, 1.10 along); at twice the
    radius it is slower by about ln 2 / ln(L / r) of it."""
    P = np.array([[0, 0, 0.1], [0, 0.1, 0], [0, 0, 0.2]])
    across = _single_rod(256).velocity(P)[:, 2]
    along = _single_rod(256, (1.0, 0, 0, 0, 0, 0)).velocity(P)[:, 0]
    assert np.all(np.abs(across[:2] - 1) < 0.2) and np.all(np.abs(along[:2] - 1) < 0.2), (across, along)
    assert across[2] < across[0] and along[2] < along[0]


def test_with_the_frame_the_field_is_divergence_free_and_vanishes_on_a_wall():
    snap = _at_start("fig4_k2", **{"fluid.model": "stokes"})
    rng = np.random.default_rng(4)
    P = snap.position + rng.uniform(-7, 7, (400, 3))
    near = snap.frame.fine_points(P)  # keep the points a few radii off the rods and the disks
    dist_rods = np.min(
        [np.linalg.norm(np.cross(P - c, e), axis=1) for c, e in zip(snap.frame.centres, snap.frame.axes, strict=True)],
        axis=0,
    )
    dist = np.min([flowfield.disk_distance(P, d.centre, d.axes[:, 2], d.radius)[0] for d in snap.disks], axis=0)
    P = P[(dist > 0.3) & (dist_rods > 0.6) & near][:30]
    div, grad = divergence(snap, P)
    assert len(P) > 10 and np.abs(div).max() < 1e-6 * grad
    wall = _at_start("wall_stokes")
    n, offset = wall.walls[0, :3], wall.walls[0, 3]
    centre = wall.frame.centres[0]
    on_wall = centre - (centre @ n - offset) * n + rng.uniform(-6, 6, (30, 3)) * (1 - np.abs(n))
    scale = np.abs(wall.velocity(on_wall + 0.5 * n)).max()
    # stokes couples the rods with the disks near walls too, as lines of Stokeslets regularized at their
    # radius e whose images are Blake's singular ones (fluids/stokes/rod_images.py): the wall's no-slip
    # is exact for the disks and the plain lines, and the regularization misses it by O((e / 2 h)^2), the
    # rods h = 3 a above the wall (2.8e-4 at e = 0.1; measured 2.9e-5)
    plain = dataclasses.replace(wall, frame=dataclasses.replace(wall.frame, blob=0.0))
    assert np.abs(plain.velocity(on_wall)).max() < 1e-12 * scale
    h = min(c @ n - offset for c in wall.frame.centres)
    assert np.abs(wall.velocity(on_wall)).max() < (0.1 / (2 * h)) ** 2 * scale


def test_the_flow_command_draws_a_framed_swimmer(tmp_path, capsys):
    out = tmp_path / "flow.png"
    code = cli.main(["flow", "fig4_k2", "--set", "geometry.frame_radius=0.1", "--time", "0.3", "-o", str(out)])
    assert code == 0, capsys.readouterr().err
    assert out.stat().st_size > 10_000


def test_with_the_coupled_frame_the_disks_nearly_meet_no_slip():
    """In stokes the rods' forces are solved with the disks' (fluids/stokes/rods.py), so the disks' no-slip
    holds with the rods' flow in it: at disk points 0.5 a or more from where a flange meets the rim, the
    slip is 6.6e-3 of the largest disk speed (degree 2; 3.2e-3 at degree 6). The resistive rods' flow added
    to the frameless disks' slips by 5.6e-2 there. What is left is the degree's (5.2e-3 at degree 4): a
    rod's force ends at the rim, which the disks' polynomial densities cancel only slowly. The flow's rods
    are the solver's, Stokeslets regularized at their radius (frame_flow.FrameFlow.blob)."""
    from test_flow import _disk_points

    def slip(snap):
        top = max(np.linalg.norm(d.twist[:3]) + np.linalg.norm(d.twist[3:]) * d.radius for d in snap.disks)
        worst = 0.0
        for k, disk in enumerate(snap.disks):
            P = _disk_points(disk, 400, k)
            rim = disk.points(np.array([0.0]), np.array([-1.0 if k in (0, 2) else 1.0]))[0]  # the flange's end
            P = P[np.linalg.norm(P - rim, axis=1) > 0.5]
            rigid = disk.twist[:3] + np.cross(disk.twist[3:], P - disk.centre)
            worst = max(worst, np.abs(snap.velocity(P) - rigid).max())
        return worst / top

    coupled = slip(_at_start("fig4_k2", **{"fluid.model": "stokes", "geometry.frame_radius": 0.05}))
    scn = qm.load("fig4_k2", overrides={"fluid.model": "stokes", "geometry.frame_radius": 0.05})
    resistive = fluids.make("stokes", mu=1.0)
    resistive.frame_radius = 0.05  # the rods' resistive flow on the frameless disks', as before the coupling
    shape, rates = scn.program.shape(np.array([T]))
    old = slip(flowfield.at_state(scn, scn.position, scn.quaternion, shape[0], rates[0], fluid=resistive))
    assert coupled < 1e-2 and old > 5 * coupled, (coupled, old)
