"""The I-frame's own flow (geometry.frame_radius > 0): each rod's drag on the fluid as point forces, for
the flow field (flowfield.py) to add to the disks'.

The frame's model (resistance.accumulate_frame, docs/frame.md) gives each rod its resistances (along,
across, turn, spin) with no interaction with the disks or the other rods: the resistive-force
approximation. Its flow here is that model's. Each rod is a line of Stokeslets along its axis (Gauss-Legendre
nodes, about one a rod radius, from 16 to 256 a rod). Their density is the resistive one, scaled so that
its force and torque are the rod's:

- translation, (along / L) (v . e) e + (across / L) (v - (v . e) e);
- turning, 12 turn / L^3 times omega x sigma e at arc position sigma;
- the body link's stretch, (along / L) (sigma L' / L) e (no net force; its dissipation is along L'^2 / 12,
  as the loads count it);
- spinning about the axis, a torque (spin / L) (omega . e) per length, carried by three tangential point
  forces on the rod's surface at each node.

The rod's twist is the body's rigid motion at its centre, plus the flange's stroke +-s' along x1 and the
link's stretch L' = 2 s'. The point forces are the rod's wrench on the fluid, R u (minus its drag), so the
disks' and the rods' flows together are force- and torque-free for a free swimmer. The line is slender-body
theory's leading order: the field is within 1e-6 of the converged line from four node spacings off each
axis (5e-4 at two), and on the rod itself it is the rod's velocity only to that theory's O(1 / ln(L / r)).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import lie, resistance
from .swimmer import Swimmer

#: Nodes along a rod: about one per rod radius, within these bounds.
MIN_NODES, MAX_NODES = 16, 256


def rods(swimmer: Swimmer, shape, rates) -> list[tuple[np.ndarray, np.ndarray, float, float, float]]:
    """The frame's rods in body components at a shape state (5,) and its rates (5,), the body link and the
    front and rear flanges: (centre (3,), axis (3,), length, the centre's own velocity along x1 from the
    shape (the flange's stroke), the rate of stretch L' (2 s' for the link, 0 for the flanges))."""
    s, ds = float(shape[0]), float(rates[0])
    e1, e2 = np.eye(3)[0], np.eye(3)[1]
    flange = 2.0 * (swimmer.b - swimmer.a)
    return [
        (np.zeros(3), e1, 2.0 * (swimmer.l + s), 0.0, 2.0 * ds),
        ((swimmer.l + s) * e1, e2, flange, ds, 0.0),
        (-(swimmer.l + s) * e1, e2, flange, -ds, 0.0),
    ]


@dataclasses.dataclass(frozen=True)
class FrameFlow:
    """The frame's rods at one instant, world components: centres (3, 3), axes (3, 3) (rows), lengths (3,),
    and their forces on the fluid as point forces on two rules, (X (Q, 3), F (Q, 3)): ``coarse`` (MIN_NODES a
    rod), for the points at least COARSE_REACH rod lengths from every rod, and ``fine`` for the others."""

    centres: np.ndarray
    axes: np.ndarray
    lengths: np.ndarray
    coarse: tuple[np.ndarray, np.ndarray]
    fine: tuple[np.ndarray, np.ndarray]
    #: the Stokeslets' regularization: the rods' radius where the fluid solved their forces with that kernel
    #: (stokes, coupled: fluids/stokes/rods.py), else 0 (the plain line of the resistive density)
    blob: float = 0.0

    def fine_points(self, points, walls=None) -> np.ndarray:
        """(P,) bool: the points nearer than COARSE_REACH rod lengths to a rod's axis segment, or (walls:
        rows (n, offset), unit normals) to its mirror image in a wall."""
        near = np.zeros(points.shape[0], dtype=bool)
        walls = np.zeros((0, 4)) if walls is None else walls
        for c, e, length in zip(self.centres, self.axes, self.lengths, strict=True):
            mirrors = [(c - 2.0 * (c @ w[:3] - w[3]) * w[:3], e - 2.0 * (e @ w[:3]) * w[:3]) for w in walls]
            for centre, axis in [(c, e), *mirrors]:
                d = points - centre
                along = np.clip(d @ axis, -0.5 * length, 0.5 * length)
                near |= np.linalg.norm(d - along[:, None] * axis, axis=1) < COARSE_REACH * length
        return near

    def point_forces(self, level: int) -> tuple[np.ndarray, np.ndarray]:
        """The rule of a level: 0 coarse, 1 fine (what flowfield's sums ask a disk for)."""
        return self.fine if level else self.coarse


#: Points at least this many rod lengths from a rod take its coarse rule (MIN_NODES Gauss-Legendre nodes:
#: within 1e-9 of the fine rule there; tests/test_flow_frame.py).
COARSE_REACH = 0.5


def frame_flow(swimmer: Swimmer, position, quaternion, shape, rates, twist, modes=None) -> FrameFlow | None:
    """The frame's rods and their forces on the fluid (module docstring) for the swimmer at a pose, shape
    state and body twist (V, W) (body components); None for frame_radius 0. modes (3, 2, 3): each rod's
    force and first moment on the fluid (world components, rods' order) where the fluid solved them
    (stokes, coupled with the disks: fluids/stokes/rods.py), in place of the resistive ones."""
    if swimmer.frame_radius == 0.0:
        return None
    Q = lie.quat_to_matrix(np.asarray(quaternion, dtype=float))
    x0 = np.asarray(position, dtype=float)
    V, W = np.asarray(twist[:3], dtype=float), np.asarray(twist[3:], dtype=float)
    parts = {"coarse": ([], []), "fine": ([], [])}
    geometry = rods(swimmer, shape, rates)
    for k, (centre, e, length, stroke, stretch) in enumerate(geometry):
        v = V + np.cross(W, centre) + stroke * np.eye(3)[0]
        fine = int(min(MAX_NODES, max(MIN_NODES, math.ceil(length / swimmer.frame_radius))))
        solved = None if modes is None else np.asarray(modes[k]) @ Q  # body components
        for name, n in (("coarse", MIN_NODES), ("fine", fine)):
            X, F = rod_forces(swimmer, centre, e, length, v, W, stretch, n, solved)
            parts[name][0].append(x0 + X @ Q.T)
            parts[name][1].append(F @ Q.T)
    return FrameFlow(
        x0 + np.array([g[0] for g in geometry]) @ Q.T,
        np.array([g[1] for g in geometry]) @ Q.T,
        np.array([g[2] for g in geometry]),
        *((np.concatenate(X), np.concatenate(F)) for X, F in parts.values()),
        0.0 if modes is None else swimmer.frame_radius,
    )


def rod_forces(swimmer: Swimmer, centre, e, length, v, W, stretch, n, modes=None) -> tuple[np.ndarray, np.ndarray]:
    """(X, F): one rod's forces on the fluid on n Gauss-Legendre nodes and the spin's surface forces, for a
    rod at centre with axis e and length, moving at v (its centre) and turning at W, stretching at L'.
    modes (2, 3): the rod's force F and first moment N on the fluid where the fluid solved them (the
    density F / L + 12 sigma N / L^3 then replaces the resistive one; the spin's stays)."""
    along, across, turn, spin = resistance.rod_coefficients.py_func(swimmer.mu, swimmer.frame_radius, length)
    g, wg = np.polynomial.legendre.leggauss(n)
    sigma, w = 0.5 * length * g, 0.5 * length * wg
    ve = (v @ e) * e
    if modes is None:
        per_length = (along * ve + across * (v - ve)) / length
        turning = (12.0 * turn / length**3) * np.cross(W - (W @ e) * e, e)  # times sigma
        stretching = (along / length) * (stretch / length) * e  # times sigma
    else:
        per_length, turning, stretching = modes[0] / length, 12.0 * modes[1] / length**3, 0.0
    nodes = centre[None, :] + sigma[:, None] * e[None, :]
    X = [nodes]
    F = [w[:, None] * (per_length[None, :] + sigma[:, None] * (turning + stretching)[None, :])]
    # the spin: three tangential forces on the surface at each node, torque (spin / L) (W . e) w_k
    torque = (spin / length) * (W @ e) * w
    u = np.cross(e, np.eye(3)[2] if abs(e[2]) < 0.9 else np.eye(3)[0])
    u /= np.linalg.norm(u)
    r = swimmer.frame_radius
    for k in range(3):
        phi = 2.0 * math.pi * k / 3.0
        radial = math.cos(phi) * u + math.sin(phi) * np.cross(e, u)
        X.append(nodes + r * radial[None, :])
        F.append((torque / (3.0 * r))[:, None] * np.cross(e, radial)[None, :])
    return np.concatenate(X), np.concatenate(F)
