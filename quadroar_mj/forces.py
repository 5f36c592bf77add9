"""What the disks feel: each disk's fluid force and torque along a run, in both backends.

The arrays ``disk_force`` and ``disk_torque`` (N, 4, 3) of every trajectory: the wrench the fluid exerts on
disk n at each sample, in world components, the torque about the disk's centre. They come from the fluid
model's own resistance (FluidModel.resistance, the one source of the drag) at the disks' poses and twists:

- analytic: the twists of the solver's 6x6 system at the sample's shape and shape rates (the program's), so
  that on a swimmer with no other load the four wrenches sum to zero, force and torque, to round-off;
- MuJoCo: the twists of MuJoCo's own state at the sample (its joints' velocities, tracking error
  included): the drag its callback applies in the step that follows. They balance the walls' contact
  forces and the tiny inertia that the inertia-negligible regime keeps.
"""

from __future__ import annotations

import numpy as np

from . import analytic, lie, resistance
from .fluids import FluidModel, FreeSpace
from .swimmer import Swimmer
from .trajectory import Trajectory

#: Samples per batch of the per-disk models' resistance (bounds the memory: 36 doubles a disk a sample).
CHUNK = 4096
#: The arrays the loads add to a trajectory.
ARRAYS = ("disk_force", "disk_torque")


def _blockdiag(Q: np.ndarray) -> np.ndarray:
    """diag(Q, Q) (..., 6, 6) of rotations Q (..., 3, 3)."""
    D = np.zeros(Q.shape[:-2] + (6, 6))
    D[..., :3, :3] = Q
    D[..., 3:, 3:] = Q
    return D


def fluid_of(swimmer: Swimmer, fluid: FluidModel | None) -> FluidModel:
    """The fluid model of a run: the paper's isolated disks (FreeSpace) where a backend says None."""
    return FreeSpace(swimmer.mu) if fluid is None else fluid


def wrenches(fluid: FluidModel, centres, frames, radii, twists) -> np.ndarray:
    """The fluid's wrenches (N, K, 6) on K disks at N samples: centres (N, K, 3), frames (N, K, 3, 3) and
    twists (N, K, 6) in world components; radii (K,)."""
    n, k = centres.shape[:2]
    out = np.empty((n, k, 6))
    radii = np.asarray(radii, dtype=float)
    if fluid.coupled:
        for i in range(n):
            out[i] = fluid.wrenches(centres[i], frames[i], radii, twists[i])
        return out
    for lo in range(0, n, CHUNK):
        hi = min(n, lo + CHUNK)
        R = fluid.resistance(centres[lo:hi].reshape(-1, 3), frames[lo:hi].reshape(-1, 3, 3), np.tile(radii, hi - lo))
        out[lo:hi] = -np.einsum("mij,mj->mi", R, twists[lo:hi].reshape(-1, 6)).reshape(hi - lo, k, 6)
    return out


def analytic_loads(swimmer: Swimmer, fluid: FluidModel | None, traj, program) -> dict[str, np.ndarray]:
    """disk_force and disk_torque (N, 4, 3) of an analytic run: the fluid's resistance at the disks' world
    poses, the body twist from the 6x6 system at each sample (resistance.twists_from_blocks, or
    twist_from_coupled), the disks' twists from it (resistance.disk_twists). In batches of CHUNK samples,
    so that the memory beyond the two arrays stays bounded."""
    fluid = fluid_of(swimmer, fluid)
    n = traj.t.size
    force, torque = np.empty((n, 4, 3)), np.empty((n, 4, 3))
    radii = np.full(4, swimmer.a)
    for lo in range(0, n, CHUNK):
        hi = min(n, lo + CHUNK)
        piece = Trajectory(traj.t[lo:hi], traj.position[lo:hi], traj.quaternion[lo:hi], traj.shape[lo:hi])
        shape, rates = (np.ascontiguousarray(a, dtype=float) for a in program.shape(piece.t))
        centres, frames = analytic.disk_poses(swimmer, piece)
        Q = lie.quat_to_matrix(piece.quaternion)
        if fluid.coupled:
            body = np.empty((hi - lo, 4, 6))
            for i in range(hi - lo):
                T = np.kron(np.eye(8), Q[i])  # diag(Q, Q, ...): world to body, for all four disks' twists
                Rb = np.ascontiguousarray(T.T @ fluid.resistance(centres[i], frames[i], radii) @ T)
                twist = np.empty(6)
                resistance.twist_from_coupled(swimmer.b, swimmer.l, shape[i], rates[i], Rb, twist)
                xi = resistance.disk_twists(swimmer, shape[i], rates[i], twist)
                body[i] = -(Rb @ xi.reshape(-1)).reshape(4, 6)
        else:
            R = fluid.resistance(centres.reshape(-1, 3), frames.reshape(-1, 3, 3), np.tile(radii, hi - lo))
            D = _blockdiag(Q)
            Dt = np.swapaxes(D, -1, -2)[:, None]
            Rb = np.ascontiguousarray(Dt @ R.reshape(hi - lo, 4, 6, 6) @ D[:, None])  # D^T R D, disk by disk
            twists = np.empty((hi - lo, 6))
            resistance.twists_from_blocks(swimmer.b, swimmer.l, shape, rates, Rb, twists)
            body = -(Rb @ resistance.disk_twists(swimmer, shape, rates, twists)[..., None])[..., 0]
        force[lo:hi] = (Q[:, None] @ body[..., :3, None])[..., 0]
        torque[lo:hi] = (Q[:, None] @ body[..., 3:, None])[..., 0]
    return {"disk_force": force, "disk_torque": torque}


def net(traj, swimmer: Swimmer) -> tuple[np.ndarray, np.ndarray]:
    """The total fluid force (N, 3) and torque about the swimmer's reference point X_c (N, 3) that the disks'
    loads put on the swimmer: zero on a free swimmer (no net force or torque at zero Reynolds number)."""
    centres, _ = analytic.disk_poses(swimmer, traj)
    force, torque = traj.extra["disk_force"], traj.extra["disk_torque"]
    arm = centres - traj.position[:, None, :]
    return force.sum(1), (np.cross(arm, force) + torque).sum(1)
