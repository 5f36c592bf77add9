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

import dataclasses

import numpy as np

from . import analytic, lie, resistance
from .fluids import FluidModel, FreeSpace
from .swimmer import Swimmer

#: Samples per batch of the per-disk models' resistance (bounds the memory: 36 doubles a disk a sample).
CHUNK = 4096
#: The arrays the loads add to a trajectory: each disk's force and torque (N, K, 3), the power (N,).
ARRAYS = ("disk_force", "disk_torque", "power")


def _blockdiag(Q: np.ndarray) -> np.ndarray:
    """diag(Q, Q) (..., 6, 6) of rotations Q (..., 3, 3)."""
    D = np.zeros(Q.shape[:-2] + (6, 6))
    D[..., :3, :3] = Q
    D[..., 3:, 3:] = Q
    return D


def _coupled_to_body(R: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """T^T R T for T = diag(Q, Q, ...): a coupled resistance (24, 24) from world into body components, 3x3
    block by block (analytic.to_body is the same inside the compiled integrator)."""
    k = R.shape[0] // 3
    blocks = R.reshape(k, 3, k, 3)
    return np.ascontiguousarray(np.einsum("ki,akbm,mj->aibj", Q, blocks, Q).reshape(R.shape))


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


@dataclasses.dataclass(frozen=True)
class StateLoads:
    """What state_loads returns: centres (N, 4, 3), frames (N, 4, 3, 3) and R (the fluid's resistance,
    world components: (N, 4, 6, 6) blocks, or (N, 24, 24) for a coupled fluid) of the disks; Q (N, 3, 3)
    the attitudes; twist (N, 6) the body twist; xi (N, 4, 6) the disks' twists and wrench (N, 4, 6) the
    fluid's wrenches on them, both in body components."""

    centres: np.ndarray
    frames: np.ndarray
    R: np.ndarray
    Q: np.ndarray
    twist: np.ndarray
    xi: np.ndarray
    wrench: np.ndarray


def state_loads(swimmer: Swimmer, fluid: FluidModel, position, quaternion, shape, rates, external=None) -> StateLoads:
    """The swimmer at N states, poses (N, 3), (N, 4) and shape states (N, 5) with rates (N, 5): the fluid's
    resistance at the disks' world poses, the body twist from the 6x6 system (resistance.twists_from_blocks,
    or twist_from_coupled; a shape-only fluid's own compiled twists, swimmer_twists, where it has them), the
    disks' twists from it (resistance.disk_twists) and their wrenches -R xi. The one path from a state to
    the disks' loads: the runs' loads and the flow field's disk states both take it. external
    (brownian.External): its motion M F, the 6x6 system's mobility times the force's body wrench, is added
    to the shape's twists (from the same resistance: pushed)."""
    position, quaternion = np.atleast_2d(position), np.atleast_2d(quaternion)
    shape, rates = (np.ascontiguousarray(np.atleast_2d(a), dtype=float) for a in (shape, rates))
    n = shape.shape[0]
    radii = np.full(4, swimmer.a)
    centres, frames = analytic.disk_poses_at(swimmer, position, quaternion, shape)
    Q = lie.quat_to_matrix(quaternion)
    if fluid.coupled:
        R = np.empty((n, 24, 24))
        body, xi, twists = np.empty((n, 4, 6)), np.empty((n, 4, 6)), np.empty((n, 6))
        for i in range(n):
            R[i] = fluid.resistance(centres[i], frames[i], radii)
            Rb = _coupled_to_body(R[i], Q[i])
            resistance.twist_from_coupled(swimmer.b, swimmer.l, swimmer.frame, shape[i], rates[i], Rb, twists[i])
            if external is not None:
                twists[i] += pushed(swimmer, resistance.quadroar_system_coupled, shape[i], Rb, Q[i], external)
            xi[i] = resistance.disk_twists(swimmer, shape[i], rates[i], twists[i])
            body[i] = -(Rb @ xi[i].reshape(-1)).reshape(4, 6)
    else:
        R = fluid.resistance(centres.reshape(-1, 3), frames.reshape(-1, 3, 3), np.tile(radii, n)).reshape(n, 4, 6, 6)
        D = _blockdiag(Q)
        Rb = np.ascontiguousarray(np.swapaxes(D, -1, -2)[:, None] @ R @ D[:, None])  # D^T R D, disk by disk
        compiled = getattr(fluid, "swimmer_twists", None) if analytic.shape_only(fluid) else None
        if compiled is not None:  # the integrator's own kernel: nothing more to compile
            twists = compiled(swimmer, shape, rates)
        else:
            twists = np.empty((n, 6))
            resistance.twists_from_blocks(swimmer.b, swimmer.l, swimmer.frame, shape, rates, Rb, twists)
        if external is not None:
            twists = twists + np.array(
                [pushed(swimmer, resistance.quadroar_system_blocks, shape[i], Rb[i], Q[i], external) for i in range(n)]
            )
        xi = resistance.disk_twists(swimmer, shape, rates, twists)
        body = -(Rb @ xi[..., None])[..., 0]
    return StateLoads(centres=centres, frames=frames, R=R, Q=Q, twist=twists, xi=xi, wrench=body)


def pushed(swimmer: Swimmer, system, shape, Rb, Q, external) -> np.ndarray:
    """(6,) the body twist M F that an external force (brownian.External) adds at one state: the 6x6
    system's mobility times the force's body wrench at attitude Q, the system assembled by ``system``
    (resistance.quadroar_system_coupled or quadroar_system_blocks) from the disks' body resistance Rb."""
    A, f = np.empty((6, 6)), np.empty(6)
    system(swimmer.b, swimmer.l, swimmer.frame, shape, np.zeros(5), Rb, A, f, resistance.workspace())
    return np.linalg.solve(A, external.wrench(Q))


def analytic_loads(swimmer: Swimmer, fluid: FluidModel | None, traj, program, external=None) -> dict[str, np.ndarray]:
    """disk_force and disk_torque (N, 4, 3) of an analytic run, and the power (N,) dissipated in the fluid:
    the disks' wrenches at each sample's pose and shape state (state_loads), turned into world components,
    and the power xi . R xi (with the frame's, resistance.frame_power; the disks' loads then balance the
    frame's drag). external (brownian.External): its motion M F is in the twists (the disks' loads then
    balance the force; a thermal run's noise is not: these are the loads of its deterministic motion). In
    batches of CHUNK samples, so that the memory beyond the arrays stays bounded."""
    fluid = fluid_of(swimmer, fluid)
    n = traj.t.size
    force, torque, power = np.empty((n, 4, 3)), np.empty((n, 4, 3)), np.empty(n)
    for lo in range(0, n, CHUNK):
        hi = min(n, lo + CHUNK)
        shape, rates = program.shape(traj.t[lo:hi])
        pose = (traj.position[lo:hi], traj.quaternion[lo:hi])
        loads = state_loads(swimmer, fluid, *pose, shape, rates, external)
        Q, body, xi = loads.Q, loads.wrench, loads.xi
        force[lo:hi] = (Q[:, None] @ body[..., :3, None])[..., 0]
        torque[lo:hi] = (Q[:, None] @ body[..., 3:, None])[..., 0]
        power[lo:hi] = -(body * xi).sum(axis=(1, 2)) + resistance.frame_power(swimmer, shape, rates, loads.twist)
    return {"disk_force": force, "disk_torque": torque, "power": power}


def net(traj, swimmer: Swimmer) -> tuple[np.ndarray, np.ndarray]:
    """The total fluid force (N, 3) and torque about the swimmer's reference point X_c (N, 3) that the disks'
    loads put on the swimmer: zero on a free swimmer (no net force or torque at zero Reynolds number)."""
    centres, _ = analytic.disk_poses(swimmer, traj)
    force, torque = traj.extra["disk_force"], traj.extra["disk_torque"]
    arm = centres - traj.position[:, None, :]
    return force.sum(1), (np.cross(arm, force) + torque).sum(1)


def mean_power(t: np.ndarray, power: np.ndarray) -> float:
    """The power averaged over [t0, tN] (trapezoidal: spectrally accurate over whole periods)."""
    duration = float(t[-1] - t[0])
    return float(0.5 * np.sum((power[1:] + power[:-1]) * np.diff(t)) / duration) if duration > 0 else 0.0


def body_resistance(swimmer: Swimmer, fluid: FluidModel | None, shape, position, quaternion) -> np.ndarray:
    """The 6x6 resistance (body components, about X_c) of the swimmer frozen at a shape and a pose: the
    fluid's resistance at the disks' poses in the 6x6 system of resistance.py (rates zero)."""
    fluid = fluid_of(swimmer, fluid)
    centres, frames = analytic.disk_poses_at(swimmer, position, quaternion, shape)
    Q = lie.quat_to_matrix(np.asarray(quaternion, dtype=float).reshape(4))
    R = fluid.resistance(centres[0], frames[0], np.full(4, swimmer.a))
    A, f, zero = np.empty((6, 6)), np.empty(6), np.zeros(5)
    s = np.array(shape, dtype=float).reshape(5)  # a writable copy: quadroar_twists's types (one compile)
    if fluid.coupled:
        Rb = _coupled_to_body(R, Q)
        resistance.quadroar_system_coupled(
            swimmer.b, swimmer.l, swimmer.frame, s, zero, Rb, A, f, resistance.workspace()
        )
    else:
        D = _blockdiag(Q)
        Rb = np.ascontiguousarray(D.T[None] @ R @ D[None])
        resistance.quadroar_system_blocks(
            swimmer.b, swimmer.l, swimmer.frame, s, zero, Rb, A, f, resistance.workspace()
        )
    return A


#: The most shapes the towing resistance averages over.
FROZEN_SHAPES = 64


def frozen_resistance(swimmer: Swimmer, fluid: FluidModel | None, shapes, position, quaternion) -> np.ndarray:
    """The 6x6 resistance of the swimmer frozen at its shapes along a stroke, averaged over them (at most
    FROZEN_SHAPES, evenly spaced; at the given pose): the towing resistance of Lighthill's efficiency. The
    average over the stroke rather than the resistance at a mean shape, which disks that turn on (the
    continuous modes) do not have; for small strokes the two agree to first order."""
    shapes = np.atleast_2d(np.asarray(shapes, dtype=float))
    if len(shapes) > 1:  # the last sample of whole periods repeats the first: a uniform average leaves it out
        shapes = shapes[:-1]
    count = min(len(shapes), FROZEN_SHAPES)
    pick = (np.arange(count) * len(shapes)) // count  # evenly spaced in the samples, so in the stroke's phase
    return np.mean([body_resistance(swimmer, fluid, shapes[k], position, quaternion) for k in pick], axis=0)


def energetics(swimmer: Swimmer, fluid: FluidModel | None, traj, period: float) -> dict[str, float | list]:
    """What a run's stroke costs and achieves, from its power array (ARRAYS): the mean power dissipated in
    the fluid (trapezoidal over the run), the energy per body-link period, the mean velocity U and rotation
    rate Omega (body components at the start), and Lighthill's efficiencies: eta = R_tow |U|^2 / P with
    R_tow = u . A_tt u the resistance of the swimmer frozen along its stroke (frozen_resistance, at its
    start pose) towed along u = U / |U|, and the rotational analogue R_rot |Omega|^2 / P with A_rr."""
    t, power = traj.t, np.asarray(traj.extra["power"], float)
    duration = float(t[-1] - t[0])
    average = mean_power(t, power)
    moved = lie.net_move(traj.position, traj.quaternion)
    velocity, rotation = moved[:3] / duration, moved[3:] / duration
    A = frozen_resistance(swimmer, fluid, traj.shape, traj.position[0], traj.quaternion[0])

    def efficiency(rate, block):
        norm = float(np.linalg.norm(rate))
        if norm == 0.0 or not average > 0:
            return 0.0, 0.0
        u = rate / norm
        drag = float(u @ block @ u)
        return drag, drag * norm**2 / average

    towing, eta = efficiency(velocity, A[:3, :3])
    turning, eta_rot = efficiency(rotation, A[3:, 3:])
    return {
        "mean_power": average,
        "energy_per_period": average * period,
        "mean_velocity_body": velocity.tolist(),
        "mean_rotation_rate_body": rotation.tolist(),
        "towing_resistance": towing,
        "lighthill_efficiency": eta,
        "rotational_resistance": turning,
        "rotational_efficiency": eta_rot,
    }
