"""The geometry of strokes: the swimmer's local connection, its curvature and its dissipation metric.

At zero Reynolds number the body twist is linear in the shape's rates: xi = A(r) r', with A (6, 5) the
local connection at the shape r = (s, th_1..th_4), column k the body twist of a unit rate of shape
variable k (resistance.body_twist, or the fluid model's resistance in the same 6x6 system). A small loop
of area a in the (r_i, r_j) plane, traversed anticlockwise, moves the swimmer by

    log(g0^-1 g(T)) = a F_ij(r0) + O(size^3),   F_ij = d_i A_j - d_j A_i + [A_i, A_j],

the curvature of the connection at the loop's centre (the exterior derivative, and the Lie bracket of
se(3) that makes small loops turn as well as translate: [(v1, w1), (v2, w2)] = (w1 x v2 - w2 x v1,
w1 x w2)), in body components at the start. The power a stroke dissipates is r'^T G(r) r', with G (5, 5)
the dissipation metric: the disks' twists for unit shape rates through the fluid's resistance.
"""

from __future__ import annotations

import numpy as np

from . import analytic, resistance
from .fluids import FluidModel
from .forces import fluid_of
from .programs import Fourier
from .swimmer import Swimmer
from .trajectory import Trajectory


def bracket(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The Lie bracket of se(3) in twist components (v, w): the commutator of their 4x4 matrices."""
    v1, w1, v2, w2 = x[:3], x[3:], y[:3], y[3:]
    return np.concatenate([np.cross(w1, v2) - np.cross(w2, v1), np.cross(w1, w2)])


def _body_blocks(swimmer: Swimmer, fluid: FluidModel, shape: np.ndarray) -> np.ndarray:
    """The fluid's resistance at the disks' poses with the swimmer at the origin, unturned (body
    components): (4, 6, 6) blocks, or (24, 24) for a coupled model."""
    frozen = Trajectory(np.zeros(1), np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0, 0.0]]), shape[None])
    centres, frames = analytic.disk_poses(swimmer, frozen)
    return np.ascontiguousarray(fluid.resistance(centres[0], frames[0], np.full(4, swimmer.a)))


def connection(swimmer: Swimmer, shape, fluid: FluidModel | None = None) -> np.ndarray:
    """A (6, 5): the body twist per unit rate of each shape variable at ``shape``. fluid: a fluid model
    whose resistance depends on the shape alone (free space; None: the paper's isolated disks)."""
    shape = np.ascontiguousarray(shape, dtype=float)
    out = np.empty((6, 5))
    if fluid is None:
        for k in range(5):
            out[:, k] = resistance.body_twist(swimmer, shape, np.eye(5)[k])
        return out
    if fluid.pose_dependent or getattr(fluid, "walls", None) is not None:
        raise ValueError(f"fluid model {fluid.name!r} depends on the pose: the connection is the shape's alone")
    R = _body_blocks(swimmer, fluid, shape)
    solve = resistance.twist_from_coupled if fluid.coupled else resistance.twist_from_blocks
    for k in range(5):
        solve(swimmer.b, swimmer.l, shape, np.ascontiguousarray(np.eye(5)[k]), R, out[:, k])
    return out


def curvature(swimmer: Swimmer, shape, i: int, j: int, fluid: FluidModel | None = None, h: float = 1e-4):
    """F_ij (6,) at ``shape``: d_i A_j - d_j A_i (central differences of the connection, step h) plus
    the Lie bracket [A_i, A_j]."""
    shape = np.asarray(shape, dtype=float)

    def column(k, along, step):
        r = shape.copy()
        r[along] += step
        return connection(swimmer, r, fluid)[:, k]

    di_Aj = (column(j, i, h) - column(j, i, -h)) / (2 * h)
    dj_Ai = (column(i, j, h) - column(i, j, -h)) / (2 * h)
    A = connection(swimmer, shape, fluid)
    return di_Aj - dj_Ai + bracket(A[:, i], A[:, j])


def dissipation_metric(swimmer: Swimmer, shape, fluid: FluidModel | None = None) -> np.ndarray:
    """G (5, 5), symmetric positive definite: the power dissipated at shape rates r' is r'^T G r'."""
    shape = np.ascontiguousarray(shape, dtype=float)
    model = fluid_of(swimmer, fluid)
    R = _body_blocks(swimmer, model, shape)
    A = connection(swimmer, shape, fluid)
    xi = np.stack([resistance.disk_twists(swimmer, shape, np.eye(5)[k], A[:, k]).reshape(-1) for k in range(5)])
    if model.coupled:
        return xi @ R @ xi.T
    blocks = np.zeros((24, 24))
    for n in range(4):
        blocks[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] = R[n]
    return xi @ blocks @ xi.T


def small_loop(shape0, i: int, j: int, size: float, omega: float = 1.0) -> Fourier:
    """A circle of radius ``size`` about shape0 in the (r_i, r_j) plane, anticlockwise, once a period:
    r_i = r0_i + size cos(omega t), r_j = r0_j + size sin(omega t), the other variables held."""
    if i == j or not (0 <= i < 5 and 0 <= j < 5):
        raise ValueError(f"expected two different shape variables 0-4, got {i} and {j}")
    r0 = np.asarray(shape0, dtype=float)
    cos, sin = [[0.0] for _ in range(5)], [[0.0] for _ in range(5)]
    cos[i], sin[j] = [size], [size]
    return Fourier(
        omega=omega,
        s_mean=float(r0[0]),
        s_cos=tuple(cos[0]),
        s_sin=tuple(sin[0]),
        theta0=tuple(r0[1:].tolist()),
        th_cos=tuple(tuple(c) for c in cos[1:]),
        th_sin=tuple(tuple(s) for s in sin[1:]),
    )
