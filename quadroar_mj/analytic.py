"""The paper's resistive-model solver: body twist from the shape in bulk, pose composed on SE(3) afterwards.

The twist (V, W) depends on the shape and its rates only (resistance.py), never on the pose, so it is
evaluated for all integration nodes at once. The pose then follows from dg/dt = g xi(t) by a sixth-order
Magnus integrator on SE(3) (unit quaternion + position, never Euler angles), one exponential per step.

Any other fluid model without boundaries (interacting disks: oseen, stokes) keeps the twist a function of the
shape, on the same Magnus path. A fluid model whose resistance depends on where the disks are (walls)
makes the twist depend on the pose:
integrate(fluid=...) then solves the same 6x6 system (resistance.quadroar_system_blocks) with the fluid's
resistance at the current pose, in every stage of a classical Runge-Kutta step (4th order; the quaternion
is renormalised every step). There is no contact: given boundaries (walls.Boundaries: a scene's walls,
or those of a fluid model near walls), a run stops with ContactError where a disk would reach one.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import os
from collections.abc import Callable, Sequence

import numpy as np

from . import checks, jit, lie, resistance, warm
from .fluids import FluidModel, FreeSpace
from .programs import Program
from .swimmer import Swimmer, disk_frames
from .trajectory import Trajectory

#: Default steps per actuation period: 6e-8 relative position error on the paper's Fig. 8 orbit.
DEFAULT_STEPS_PER_PERIOD = 16
#: About this many steps are composed per chunk (node arrays of ~ 10 MB).
_CHUNK = 1 << 15


@dataclasses.dataclass(frozen=True)
class Settings:
    """Integrator settings: the step is at most period / steps_per_period and ends on every sample."""

    steps_per_period: int = DEFAULT_STEPS_PER_PERIOD

    def __post_init__(self):
        checks.integer("analytic.steps_per_period", self.steps_per_period)


def step_grid(knots: np.ndarray, max_step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Uniform steps inside each knot interval: (step starts, step lengths, record row per step)."""
    gaps = np.diff(knots)
    counts = np.maximum(1, np.ceil(gaps / max_step - 1e-9).astype(np.int64))
    h = np.repeat(gaps / counts, counts)
    first = np.repeat(knots[:-1], counts)
    within = np.arange(h.size) - np.repeat(np.cumsum(counts) - counts, counts)
    starts = first + within * h
    record = np.full(h.size, -1, dtype=np.int64)
    record[np.cumsum(counts) - 1] = np.arange(1, knots.size)
    return starts, h, record


class ContactError(ValueError):
    """A disk reaches a boundary of the fluid, and the analytic solver has no contact. ``trajectory``: the
    samples up to there (set by integrate; None if none was reached)."""

    def __init__(self, time: float, period: float):
        self.time = time
        self.trajectory: Trajectory | None = None
        super().__init__(
            f"a disk reaches a wall at t = {time:.6g} ({time / period:.4g} periods): the analytic solver has "
            "no contact; end the run before that, or run the MuJoCo backend"
        )


def integrate(
    swimmer: Swimmer,
    program: Program,
    t: np.ndarray,
    *,
    position=(0.0, 0.0, 0.0),
    quaternion=(1.0, 0.0, 0.0, 0.0),
    settings: Settings = Settings(),
    progress: Callable[[float], None] | None = None,
    fluid: FluidModel | None = None,
    boundaries=None,
) -> Trajectory:
    """Integrate the swimmer's pose over the sample times t (increasing, t[0] is the initial pose).

    position/quaternion: the pose at t[0] (world components; scalar-first unit quaternion, body to world).
    progress, if given, is called with the fraction done after each chunk.
    fluid: None for the paper's free-space model; any other FluidModel that depends on the shape only
    keeps the Magnus path with its own twist; one that depends on the pose is solved at the current pose
    (the Runge-Kutta path).
    boundaries: walls the swimmer must not cross (walls.Boundaries, a scene's; default: the fluid's own,
    if it has walls): then the Runge-Kutta path, which raises ContactError where a disk would cross one.
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 1 or np.any(np.diff(t) <= 0):
        raise ValueError("sample times must be a non-empty, strictly increasing 1-D array")
    q0 = np.asarray(quaternion, dtype=float)
    q0 = q0 / np.linalg.norm(q0)
    x0 = np.asarray(position, dtype=float).copy()
    breaks = program.breakpoints(t[0], t[-1])
    knots = np.union1d(t, breaks)
    is_sample = np.isin(knots, t)
    max_step = program.period / settings.steps_per_period
    twist = None
    bounds = boundaries if boundaries is not None else getattr(fluid, "boundaries", None)
    if fluid is not None and bounds is None and shape_only(fluid):
        twist = _ShapeTwist(swimmer, fluid)  # the Magnus path below, with this fluid's twist
    elif fluid is not None or bounds is not None:
        fluid = fluid if fluid is not None else FreeSpace(swimmer.mu)
        pos = np.full((knots.size, 3), np.nan)
        quat = np.full((knots.size, 4), np.nan)
        try:
            _integrate_in_fluid(swimmer, program, fluid, bounds, knots, max_step, x0, q0, progress, pos, quat)
        except ContactError as err:
            # the samples reached before the contact: those integrated (pos starts as NaN), and earlier
            done = is_sample & (knots < err.time) & np.isfinite(pos[:, 0])
            if done.sum() >= 1:
                shape, _ = program.shape(knots[done])
                err.trajectory = Trajectory(t=knots[done], position=pos[done], quaternion=quat[done], shape=shape)
            raise
        shape, _ = program.shape(t)
        return Trajectory(t=t, position=pos[is_sample], quaternion=quat[is_sample], shape=shape)

    pos_knots = np.empty((knots.size, 3))
    quat_knots = np.empty((knots.size, 4))
    pos_knots[0], quat_knots[0] = x0, q0
    nodes = lie.MAGNUS_NODES
    x, q = x0, q0
    # Chunks of knot intervals keep the step and node arrays small however long the run.
    steps_per_knot = math.ceil((knots[-1] - knots[0]) / max(1, knots.size - 1) / max_step)
    per_chunk = max(1, _CHUNK // max(1, steps_per_knot))
    # a first run: a helper compiles what comes after the twists while they compile here
    shaped = twist.fluid if isinstance(twist, _ShapeTwist) else None
    warm.start([*warm_kernels(swimmer, shaped), "magnus"], beside=None if twist else resistance.quadroar_twists)
    for lo in range(0, knots.size - 1, per_chunk):
        hi = min(lo + per_chunk, knots.size - 1)
        starts, h, record = step_grid(knots[lo : hi + 1], max_step)
        record[record >= 0] += lo
        tn = starts[:, None] + h[:, None] * nodes
        shape, rates = program.shape(tn)
        twists = resistance.body_twist(swimmer, shape, rates) if twist is None else twist(shape, rates)
        warm.wait("magnus")
        x, q = lie.compose_magnus(x, q, h, twists, record, pos_knots, quat_knots)
        if progress is not None:
            progress(hi / (knots.size - 1))
    shape, _ = program.shape(t)
    return Trajectory(t=t, position=pos_knots[is_sample], quaternion=quat_knots[is_sample], shape=shape)


@jit.kernel
def _disk_poses(x, q, b, l, shape, Q, centres, frames):
    """The disks' world centres (4, 3) and frames (4, 3, 3) at pose (x, q) and shape; Q (3, 3) = the
    attitude's matrix."""
    e = np.zeros(3)
    col = np.empty(3)
    for j in range(3):
        e[:] = 0.0
        e[j] = 1.0
        lie.quat_rotate(q, e, col)
        for i in range(3):
            Q[i, j] = col[i]
    r, u, zero = np.zeros(3), np.zeros(6), np.zeros(5)
    body = np.empty((3, 3))
    for n in range(4):
        resistance.disk_kinematics(n, b, l, shape, zero, r, u)
        resistance.disk_frame(shape[1 + n], body)
        for i in range(3):
            centres[n, i] = x[i] + Q[i, 0] * r[0] + Q[i, 1] * r[1] + Q[i, 2] * r[2]
            for j in range(3):
                frames[n, i, j] = Q[i, 0] * body[0, j] + Q[i, 1] * body[1, j] + Q[i, 2] * body[2, j]


def _attitude_matrices(q) -> np.ndarray:
    """Q (M, 3, 3) of unit quaternions q (M, 4), column j = lie.quat_rotate(q, e_j): the same arithmetic as
    _disk_poses's, vectorised (so that the two give the same numbers)."""
    w, x, y, z = (q[:, k] for k in range(4))
    Q = np.empty((q.shape[0], 3, 3))
    for j in range(3):
        v = np.zeros(3)
        v[j] = 1.0
        cx = y * v[2] - z * v[1]
        cy = z * v[0] - x * v[2]
        cz = x * v[1] - y * v[0]
        Q[:, 0, j] = v[0] + 2.0 * (w * cx + y * cz - z * cy)
        Q[:, 1, j] = v[1] + 2.0 * (w * cy + z * cx - x * cz)
        Q[:, 2, j] = v[2] + 2.0 * (w * cz + x * cy - y * cx)
    return Q


def disk_poses(swimmer: Swimmer, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """The disks' world centres (N, 4, 3) and frames (N, 4, 3, 3) along a trajectory."""
    return disk_poses_at(swimmer, traj.position, traj.quaternion, traj.shape)


def disk_poses_at(swimmer: Swimmer, position, quaternion, shape) -> tuple[np.ndarray, np.ndarray]:
    """The disks' world centres (N, 4, 3) and frames (N, 4, 3, 3) at N poses (N, 3), (N, 4) and shape
    states (N, 5). numpy, in _disk_poses's arithmetic operation for operation (a test holds them to
    round-off): the runs' post-processing (clearances, energetics, overlays) compiles nothing for it,
    2 s of every first run."""
    as_c = lambda a: np.ascontiguousarray(np.atleast_2d(a), dtype=float)  # noqa: E731
    position, quaternion, shape = as_c(position), as_c(quaternion), as_c(shape)
    Q = _attitude_matrices(quaternion)[:, None]  # (N, 1, 3, 3), over the disks
    r = swimmer.disk_positions(shape[:, 0])  # (N, 4, 3), body components (resistance.disk_kinematics)
    centres = position[:, None, :] + Q[..., 0] * r[..., 0:1] + Q[..., 1] * r[..., 1:2] + Q[..., 2] * r[..., 2:3]
    body = disk_frames(shape[:, 1:])  # (N, 4, 3, 3)
    frames = Q[..., :, 0:1] * body[..., 0:1, :] + Q[..., :, 1:2] * body[..., 1:2, :]
    frames = frames + Q[..., :, 2:3] * body[..., 2:3, :]  # the same order of the sums as _disk_poses's
    return centres, frames


def clearances(swimmer: Swimmer, traj: Trajectory, boundaries) -> np.ndarray:
    """(N, 4) each disk's distance from its rim to the nearest of the boundaries (walls.Boundaries) at
    every sample of a trajectory, negative across one."""
    centres, frames = disk_poses(swimmer, traj)
    radii = np.full(4, swimmer.a)
    return np.array([boundaries.clearance(c, f, radii) for c, f in zip(centres, frames, strict=True)])


@jit.kernel
def to_body(Q, R, out):
    """out = T^T R T for T = diag(Q, Q, ...): a resistance (6k, 6k) from world into body components, one
    3x3 block at a time (loops: numba's @ would need SciPy)."""
    for bi in range(0, R.shape[0], 3):
        for bj in range(0, R.shape[1], 3):
            for i in range(3):
                for j in range(3):
                    acc = 0.0
                    for k in range(3):
                        for m in range(3):
                            acc += Q[k, i] * R[bi + k, bj + m] * Q[m, j]
                    out[bi + i, bj + j] = acc


@jit.kernel
def _world_rates(q, twist, dx, dq):
    """(dX/dt, dq/dt) of a body twist (V, W) at attitude q."""
    lie.quat_rotate(q, twist[:3], dx)
    w = np.zeros(4)
    for i in range(3):
        w[1 + i] = twist[3 + i]
    lie.quat_mul(q, w, dq)
    dq *= 0.5


@jit.kernel
def _pose_rates(q, Q, blocks, b, l, frame, shape, rates, dx, dq):
    """(dX/dt, dq/dt) from the disks' world resistance blocks (4, 6, 6): turned into body components,
    solved in the one 6x6 system, the twist moved back to the world."""
    body = np.empty((4, 6, 6))
    for n in range(4):
        to_body(Q, blocks[n], body[n])
    twist = np.empty(6)
    resistance.twist_from_blocks(b, l, frame, shape, rates, body, twist)
    _world_rates(q, twist, dx, dq)


@jit.kernel
def _pose_rates_coupled(q, Q, R, b, l, frame, shape, rates, dx, dq):
    """_pose_rates for a coupled fluid: R (24, 24) in world components."""
    body = np.empty((24, 24))
    to_body(Q, R, body)
    twist = np.empty(6)
    resistance.twist_from_coupled(b, l, frame, shape, rates, body, twist)
    _world_rates(q, twist, dx, dq)


def warm_kernels(swimmer: Swimmer, fluid: FluidModel | None) -> list[str]:
    """The kernels (warm.KERNELS) that a fluid's first twists reach after its own first ones, in the order
    they reach them: the model's (FluidModel.warm_kernels), then for a coupled fluid of a frameless
    swimmer the 6x6 twist (its resistance compiles first: oseen's takes 10 s). The Magnus path adds the
    composition; the analytic backend starts them for its other paths."""
    if fluid is None:
        return []
    coupled = ["coupled_twist"] if fluid.coupled and swimmer.frame is None else []
    if "coupled_twists" in fluid.warm_kernels:  # its resistances come in batches (_ShapeTwist)
        coupled = []
    return [*fluid.warm_kernels, *coupled]


def shape_only(fluid: FluidModel) -> bool:
    """Whether the fluid's resistance in body components depends on the shape alone: unbounded and not
    pose dependent (frame indifference does the rest), so the twist does too."""
    return not fluid.pose_dependent and getattr(fluid, "walls", None) is None


@jit.kernel
def twists_from_coupled(b, l, frame, shapes, rates, Rs, out):
    """resistance.twist_from_coupled at shape states and rates (M, 5), coupled resistances Rs (M, 24, 24)."""
    for k in range(shapes.shape[0]):
        resistance.twist_from_coupled(b, l, frame, shapes[k], rates[k], Rs[k], out[k])


class _ShapeTwist:
    """Body twists of a shape-only fluid: its resistance at the disks' body-frame poses, in the one 6x6
    system (the coupled form for coupled fluids)."""

    def __init__(self, swimmer: Swimmer, fluid: FluidModel):
        self.swimmer, self.fluid = swimmer, fluid
        self.pose = PoseTwist(swimmer, fluid)
        self.origin, self.identity = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])

    def __call__(self, shapes: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """Twists (..., 6) for shape states and rates (..., 5)."""
        lead = shapes.shape[:-1]
        shapes, rates = shapes.reshape(-1, 5), rates.reshape(-1, 5)
        batch = getattr(self.fluid, "swimmer_resistances", None)  # a fluid may offer R at many shapes at once
        Rs = None if batch is None else batch(self.swimmer, shapes)
        if Rs is not None:
            out = np.empty((shapes.shape[0], 6))
            warm.wait("coupled_twists")
            twists_from_coupled(self.swimmer.b, self.swimmer.l, self.swimmer.frame, shapes, rates, Rs, out)
            return out.reshape(lead + (6,))
        compiled = getattr(self.fluid, "swimmer_twists", None)  # a fluid may offer its twists compiled
        if compiled is not None:
            return compiled(self.swimmer, shapes, rates).reshape(lead + (6,))
        out = np.empty((shapes.shape[0], 6))
        b, l, frame = self.swimmer.b, self.swimmer.l, self.swimmer.frame
        for k in range(shapes.shape[0]):
            centres, frames = self.pose.disks(self.origin, self.identity, shapes[k])
            R = np.ascontiguousarray(self.fluid.resistance(centres, frames, self.pose.radii))
            if self.fluid.coupled:
                warm.wait("coupled_twist")
                resistance.twist_from_coupled(b, l, frame, shapes[k], rates[k], R, out[k])
            else:
                resistance.twist_from_blocks(b, l, frame, shapes[k], rates[k], R, out[k])
        return out.reshape(lead + (6,))


class PoseTwist:
    """The pose's rate of change in a fluid model: the fluid's resistance at the disks' world poses, in
    the one 6x6 system of resistance.py."""

    def __init__(self, swimmer: Swimmer, fluid: FluidModel):
        self.swimmer, self.fluid = swimmer, fluid
        self.radii = np.full(4, swimmer.a)
        self.frame = swimmer.frame
        self.Q, self.centres, self.frames = np.empty((3, 3)), np.empty((4, 3)), np.empty((4, 3, 3))

    def disks(self, x, q, shape):
        """World centres (4, 3) and frames (4, 3, 3) of the disks at pose (x, q) and shape (overwritten
        by the next call)."""
        _disk_poses(x, q, self.swimmer.b, self.swimmer.l, shape, self.Q, self.centres, self.frames)
        return self.centres, self.frames

    def __call__(self, x, q, shape, rates):
        """(dX/dt, dq/dt) at pose (x, q) with the shape state (shape, rates)."""
        centres, frames = self.disks(x, q, shape)
        R = np.ascontiguousarray(self.fluid.resistance(centres, frames, self.radii))
        dx, dq = np.empty(3), np.empty(4)
        kernel = _pose_rates_coupled if self.fluid.coupled else _pose_rates
        kernel(q, self.Q, R, self.swimmer.b, self.swimmer.l, self.frame, shape, rates, dx, dq)
        return dx, dq


_RK_NODES = np.array([0.0, 0.5, 1.0 - 1e-10])


def _integrate_in_fluid(swimmer, program, fluid, bounds, knots, max_step, x, q, progress, pos, quat):
    """Classical Runge-Kutta on (position, quaternion) through the knots; the poses at the knots into pos
    (K, 3) and quat (K, 4), knot by knot (those after a ContactError are left as they were)."""
    rate = PoseTwist(swimmer, fluid)
    starts, h, record = step_grid(knots, max_step)
    pos[0], quat[0] = x, q
    report = max(1, h.size // 100)
    for lo in range(0, h.size, _CHUNK):
        hi = min(lo + _CHUNK, h.size)
        # the stages' times; the last one just before the step's end, which can be a phase boundary
        # where the rates jump (programs are right-continuous)
        shapes, rates = program.shape(starts[lo:hi, None] + h[lo:hi, None] * _RK_NODES)
        for k in range(lo, hi):
            sh, rt, dt = shapes[k - lo], rates[k - lo], h[k]
            k1 = rate(x, q, sh[0], rt[0])
            _check_clearance(rate, bounds, starts[k], program.period)  # at the step's start: k1's poses
            k2 = rate(x + 0.5 * dt * k1[0], q + 0.5 * dt * k1[1], sh[1], rt[1])
            k3 = rate(x + 0.5 * dt * k2[0], q + 0.5 * dt * k2[1], sh[1], rt[1])
            k4 = rate(x + dt * k3[0], q + dt * k3[1], sh[2], rt[2])
            x = x + dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            q = q + dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            q = q / np.linalg.norm(q)
            if record[k] >= 0:
                pos[record[k]], quat[record[k]] = x, q
            if progress is not None and (k + 1) % report == 0:
                progress((k + 1) / h.size)
    if h.size:
        rate.disks(x, q, program.shape(knots[-1:])[0][0])
        _check_clearance(rate, bounds, knots[-1], program.period)  # the end pose


def _check_clearance(rate, bounds, time, period):
    """Raise ContactError if a disk crosses a boundary at the poses rate.disks computed last."""
    if bounds is None:
        return
    gaps = bounds.clearance(rate.centres, rate.frames, rate.radii)
    if gaps.min() < 0:
        raise ContactError(time, period)


def integrate_batch(
    swimmer: Swimmer | Sequence[Swimmer],
    programs: Sequence[Program],
    t: np.ndarray,
    *,
    position=(0.0, 0.0, 0.0),
    quaternion=(1.0, 0.0, 0.0, 0.0),
    settings: Settings = Settings(),
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> list[Trajectory]:
    """Integrate many parameter sets over the same sample times, in parallel threads.

    swimmer: one Swimmer for all programs, or one per program. The compiled kernels release the GIL,
    so `workers` threads (default: the machine's cores) run side by side. progress(n) is called with
    the number of finished runs.
    """
    swimmers = [swimmer] * len(programs) if isinstance(swimmer, Swimmer) else list(swimmer)
    if len(swimmers) != len(programs):
        raise ValueError(f"got {len(swimmers)} swimmers for {len(programs)} programs")
    workers = workers or os.cpu_count() or 1
    results: list[Trajectory | None] = [None] * len(programs)

    def run(i):
        return i, integrate(swimmers[i], programs[i], t, position=position, quaternion=quaternion, settings=settings)

    with concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
        for done, future in enumerate(
            concurrent.futures.as_completed([pool.submit(run, i) for i in range(len(programs))]), start=1
        ):
            i, traj = future.result()
            results[i] = traj
            if progress is not None:
                progress(done)
    return results


@jit.kernel
def _compose_each(x, q, h, twists):
    """Compose each copy's pose over its steps, in place: x (N, 3), q (N, 4), h (N, K), twists (N, K, 3, 6)."""
    record = np.full(h.shape[1], -1, dtype=np.int64)
    record[-1] = 0
    pos, quat = np.empty((1, 3)), np.empty((1, 4))
    for n in range(x.shape[0]):
        lie.compose_magnus(x[n], q[n], h[n], twists[n], record, pos, quat)
        for i in range(3):
            x[n, i] = pos[0, i]
        for i in range(4):
            q[n, i] = quat[0, i]


def advance_pieces(swimmer: Swimmer, position, quaternion, shape0, shape1, t0, t1, max_step: float):
    """N copies of the swimmer in the paper's free-space model, each moving its shape at constant rates
    from shape0 (N, 5) at t0 (N,) to shape1 at t1 (N,), from its pose (N, 3), (N, 4): the new poses and
    shapes. The same arithmetic as integrate over the two-knot PiecewiseLinear program of each copy (the
    same step grid, node times, twists and composition: equal to the last bit, tested), on arrays: the
    batched environment's step. Every copy's interval must take the same number of steps of at most
    max_step (true when they all last as long)."""
    x = np.array(position, dtype=float).reshape(-1, 3)
    q = np.array(quaternion, dtype=float).reshape(-1, 4)
    shape0, shape1 = np.asarray(shape0, dtype=float), np.asarray(shape1, dtype=float)
    t0, t1 = np.asarray(t0, dtype=float), np.asarray(t1, dtype=float)
    if x.shape[0] == 0:
        return x, q, shape1.reshape(0, 5)
    gap = t1 - t0
    slopes = (shape1 - shape0) / gap[:, None]  # as PiecewiseLinear.shape
    counts = np.maximum(1, np.ceil(gap / max_step - 1e-9).astype(np.int64))  # as step_grid, per copy
    k = int(counts.max())
    if (counts != k).any():
        raise ValueError("advance_pieces: the copies' intervals take different numbers of steps")
    h = np.repeat((gap / counts)[:, None], k, axis=1)
    starts = t0[:, None] + np.arange(k)[None, :] * h
    tn = starts[:, :, None] + h[:, :, None] * lie.MAGNUS_NODES
    shapes = shape0[:, None, None, :] + slopes[:, None, None, :] * (tn - t0[:, None, None])[..., None]
    twists = resistance.body_twist(swimmer, shapes, np.broadcast_to(slopes[:, None, None, :], shapes.shape))
    for i in range(q.shape[0]):  # as integrate, which normalises its initial quaternion (a 1-D norm)
        q[i] = q[i] / np.linalg.norm(q[i])
    _compose_each(x, q, np.ascontiguousarray(h), np.ascontiguousarray(twists))
    return x, q, shape0 + slopes * gap[:, None]  # the shape at t1 as shape(t1) computes it


def sample_times(
    program: Program, *, periods: float | None = None, time: float | None = None, samples_per_period: int = 20
) -> np.ndarray:
    """Sample times from 0 over a duration given in body-link periods or in time units.

    A regular grid of samples_per_period per period, plus every breakpoint of the program (phase
    boundaries) and the end; of two points closer than 1e-9 of the grid step, the later is kept.
    """
    if (periods is None) == (time is None):
        raise ValueError("give exactly one of periods or time")
    duration = periods * program.period if periods is not None else time
    dt = program.period / samples_per_period
    n = int(math.floor(duration / dt + 1e-9))
    t = np.arange(n + 1) * dt
    extra = np.append(program.breakpoints(0.0, duration), duration)
    t = np.union1d(t, extra[extra <= duration])
    return t[np.concatenate([np.diff(t) > 1e-9 * dt, [True]])]  # of two close points, keep the later
