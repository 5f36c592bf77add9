"""Thermal noise: overdamped Brownian dynamics of the swimmer's pose on SE(3), the shape on its program.

The actuators hold the shape to its program (they absorb the noise on the shape), so only the pose g =
(x, Q) fluctuates. Its body twist xi (body components, about the reference point) obeys

    A xi = f + F,   A = J^T R J,   M = A^-1,

with R the fluid's grand resistance at the disks, J the swimmer's kinematics and f the shape's drive (the
6x6 system of resistance.py, written once), and F the other generalised forces in body components: the
constant external force (External), the walls' repulsion, and the thermal ones. Euler-Maruyama on the
group (left-invariant, g <- g exp(h xi), lie.se3_exp) with the fluctuation-dissipation noise:

    h xi = h M (f + F) + sqrt(2 kT h) L^-T w + h kT div M,   A = L L^T,   w ~ N(0, I_6),

so that the increments have covariance 2 kT M h. div M_i = sum_j X_j M_ij, along the body-frame generators
X_j, is the thermal drift: with it the generator is kT e^(U/kT) X_j (e^(-U/kT) M_ij X_i) (left-invariant
fields are divergence free for SE(3)'s Haar measure dx dQ), so exp(-U/kT) dx dQ is stationary. It is
computed by a random finite difference (Delong, Balboa Usabiaga & Donev, J. Chem. Phys. 143, 144107, 2015):

    div M ~ (M(g exp(+d S v / 2)) - M(g exp(-d S v / 2))) S^-1 v / d,   v ~ N(0, I_6),

S = diag(a, a, a, 1, 1, 1), d = RFD_DELTA, unbiased to O(d^2). Where the body resistance depends on the
shape alone (free space: frame indifference), div M = 0 and no drift is computed. The shape enters at
each step's midpoint (its rates there), the pose at the step's start (Ito): weak order 1 in the step, the
deterministic motion of a free swimmer second order (the midpoint Magnus step).

Walls stay hard: every disk feels the repulsion U_w = eps exp(-h / sigma) from each wall (h its rim gap,
sigma = SKIN a, eps = 4 (kT + |F_ext| sigma)), on the rim point nearest the wall; it changes the
equilibrium only within a few sigma of the wall (by a factor exp(-U_w / kT): 2e-4 at h = 10 sigma). A step
that still takes a disk across a wall is rejected (the pose stays; the run counts them).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from . import analytic, checks, jit, lie, mobility, resistance
from .fluids import FluidModel, FreeSpace
from .mobility import centre_of_mobility, moved, orientation_correlation  # noqa: F401 (this module's API too)
from .programs import Program
from .swimmer import Swimmer
from .trajectory import Trajectory

#: The walls' contact skin, in disk radii (the repulsion's range).
SKIN = 0.02
#: The random finite difference's step (in disk radii for translations, radians for rotations).
RFD_DELTA = 1e-4
#: Noise numbers drawn per step and replica: six for the thermal forces, six for the drift's difference
#: (always drawn, so that a seed gives the same forces with and without the drift).
DRAWS = 12
#: Steps of the shared run drawn and advanced at a time (its noise: CHUNK x replicas x DRAWS numbers).
CHUNK = 4096


@dataclasses.dataclass(frozen=True)
class Thermal:
    """thermal: the fluid's temperature as kT (viscosity x length^3 / time, the scenario's units) and the
    seed of the noise (a run with the same seed is the same run, bit for bit)."""

    kT: float
    seed: int = 0

    def __post_init__(self):
        object.__setattr__(self, "kT", checks.number("thermal.kT", self.kT, nonnegative=True))
        object.__setattr__(self, "seed", checks.integer("thermal.seed", self.seed, minimum=0))


@dataclasses.dataclass(frozen=True)
class External:
    """external: a constant world-frame force (weight less buoyancy) acting at a body-frame offset from
    the reference point (a bottom-heavy swimmer feels a restoring torque)."""

    force: tuple[float, float, float]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        for key in ("force", "offset"):
            object.__setattr__(self, key, tuple(checks.vector(f"external.{key}", getattr(self, key), 3).tolist()))

    @property
    def magnitude(self) -> float:
        return float(np.linalg.norm(self.force))

    def wrench(self, Q: np.ndarray) -> np.ndarray:
        """The force and its torque about the reference point, in body components, at attitude matrix Q."""
        f = Q.T @ np.asarray(self.force)
        r = self.offset
        return np.array(
            [f[0], f[1], f[2], r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
        )

    def energy(self, position: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Its potential -F . (x + Q offset), for poses (..., 3) and (..., 3, 3)."""
        point = position + np.einsum("...ij,j->...i", Q, np.asarray(self.offset))
        return -point @ np.asarray(self.force)


@jit.kernel
def _system_blocks(Q, R, b, l, frame, shape, rates, A, f):
    """The 6x6 system A xi = f in body components from the disks' world resistance blocks R (4, 6, 6)."""
    body = np.empty((4, 6, 6))
    for n in range(4):
        analytic.to_body(Q, R[n], body[n])
    resistance.quadroar_system_blocks(b, l, frame, shape, rates, body, A, f, resistance.workspace())


@jit.kernel
def _system_coupled(Q, R, b, l, frame, shape, rates, A, f):
    """_system_blocks for a coupled fluid: R (24, 24) in world components."""
    body = np.empty((24, 24))
    analytic.to_body(Q, R, body)
    resistance.quadroar_system_coupled(b, l, frame, shape, rates, body, A, f, resistance.workspace())


@jit.kernel
def _compose(x, q, xi):
    """g <- g exp(xi) in place: x (3,), q (4,) unit, xi (6,) a body twist increment."""
    dq, dx, wdx, qn = np.empty(4), np.empty(3), np.empty(3), np.empty(4)
    lie.se3_exp(xi, dq, dx)
    lie.quat_rotate(q, dx, wdx)
    for i in range(3):
        x[i] += wdx[i]
    lie.quat_mul(q, dq, qn)
    norm = math.sqrt(qn[0] * qn[0] + qn[1] * qn[1] + qn[2] * qn[2] + qn[3] * qn[3])
    for i in range(4):
        q[i] = qn[i] / norm


@jit.kernel
def _shared_run(x, q, M, S, drive, force, offset, h, c, noise, rows, pos, quat):
    """Steps k = 0, 1, ... of N replicas that share their body mobility M[k] (a shape-only fluid without
    walls), in place: h xi = h M (drive + F_ext) + c S w, with S = L^-T and the external force (world, at
    the body offset) turned into each replica's body components; x (N, 3), q (N, 4), noise (K, N, >= 6).
    After step k the poses are recorded in pos (N, T, 3), quat (N, T, 4) at row rows[k] (if >= 0)."""
    conj, fb, wrench, xi = np.empty(4), np.empty(3), np.empty(6), np.empty(6)
    for k in range(M.shape[0]):
        for r in range(x.shape[0]):
            conj[0] = q[r, 0]
            for i in range(1, 4):
                conj[i] = -q[r, i]
            lie.quat_rotate(conj, force, fb)
            for i in range(3):
                wrench[i] = drive[k, i] + fb[i]
            wrench[3] = drive[k, 3] + offset[1] * fb[2] - offset[2] * fb[1]
            wrench[4] = drive[k, 4] + offset[2] * fb[0] - offset[0] * fb[2]
            wrench[5] = drive[k, 5] + offset[0] * fb[1] - offset[1] * fb[0]
            for i in range(6):
                acc = 0.0
                for j in range(6):
                    acc += h[k] * M[k, i, j] * wrench[j] + c[k] * S[k, i, j] * noise[k, r, j]
                xi[i] = acc
            _compose(x[r], q[r], xi)
            if rows[k] >= 0:
                for i in range(3):
                    pos[r, rows[k], i] = x[r, i]
                for i in range(4):
                    quat[r, rows[k], i] = q[r, i]


@jit.kernel
def _systems_blocks(R, b, l, frame, shapes, rates, A, f):
    """A (K, 6, 6), f (K, 6): the 6x6 system at K shape states from the disks' blocks R (K, 4, 6, 6), the
    swimmer at the origin unturned (body components are the world's)."""
    work = resistance.workspace()
    for k in range(shapes.shape[0]):
        resistance.quadroar_system_blocks(b, l, frame, shapes[k], rates[k], R[k], A[k], f[k], work)


@jit.kernel
def _wall_wrench(x, Q, centres, frames, a, walls, eps, sigma, out):
    """Add the walls' repulsion eps exp(-h / sigma) on every disk (radius a, world centres (4, 3) and frames
    (4, 3, 3)), at its rim point nearest each wall, to the body wrench out (6,) about x (attitude Q);
    returns the repulsion's energy."""
    energy = 0.0
    point, push, arm = np.empty(3), np.empty(3), np.empty(3)
    for w in range(walls.shape[0]):
        for i in range(centres.shape[0]):
            dot = 0.0
            for k in range(3):
                dot += walls[w, k] * frames[i, k, 2]
            size = 0.0
            for k in range(3):
                point[k] = walls[w, k] - dot * frames[i, k, 2]  # the wall's normal in the disk's plane
                size += point[k] * point[k]
            size = math.sqrt(size)
            h = -walls[w, 3]
            for k in range(3):
                point[k] = centres[i, k] - (a * point[k] / size if size > 1e-12 else 0.0)
                h += walls[w, k] * point[k]
            u = eps * math.exp(-h / sigma)
            energy += u
            for k in range(3):  # -dU/dh along the normal, and the arm, in body components
                push[k] = u / sigma * (Q[0, k] * walls[w, 0] + Q[1, k] * walls[w, 1] + Q[2, k] * walls[w, 2])
                arm[k] = Q[0, k] * (point[0] - x[0]) + Q[1, k] * (point[1] - x[1]) + Q[2, k] * (point[2] - x[2])
            out[0] += push[0]
            out[1] += push[1]
            out[2] += push[2]
            out[3] += arm[1] * push[2] - arm[2] * push[1]
            out[4] += arm[2] * push[0] - arm[0] * push[2]
            out[5] += arm[0] * push[1] - arm[1] * push[0]
    return energy


class Dynamics:
    """The swimmer's overdamped dynamics in a fluid: its body system, mobility, drift and forces at a pose.

    fluid: None for the paper's model; boundaries (walls.Boundaries) make the walls hard; external: an
    External or None; kT: the temperature; drift=False leaves the thermal drift out (a control only: the
    equilibrium is then wrong wherever the mobility depends on the pose)."""

    def __init__(
        self,
        swimmer: Swimmer,
        fluid: FluidModel | None = None,
        *,
        boundaries=None,
        external: External | None = None,
        kT: float = 0.0,
        drift: bool = True,
    ):
        self.swimmer, self.fluid = swimmer, fluid if fluid is not None else FreeSpace(swimmer.mu)
        self.pose = analytic.PoseTwist(swimmer, self.fluid)
        self.boundaries = boundaries if boundaries is not None else getattr(self.fluid, "boundaries", None)
        self.external, self.kT, self.drift = external, float(kT), drift
        self.shape_only = analytic.shape_only(self.fluid)
        self.scale = np.array([swimmer.a] * 3 + [1.0] * 3)
        force = external.magnitude if external is not None else 0.0
        self.sigma = SKIN * swimmer.a
        self.eps = 4.0 * (self.kT + force * self.sigma)

    def system(self, x, q, shape, rates) -> tuple[np.ndarray, np.ndarray]:
        """(A, f): the body resistance and the shape's drive at pose (x, q) (body components)."""
        centres, frames = self.pose.disks(np.asarray(x, float), np.asarray(q, float), shape)
        R = np.ascontiguousarray(self.fluid.resistance(centres, frames, self.pose.radii))
        A, f = np.empty((6, 6)), np.empty(6)
        kernel = _system_coupled if self.fluid.coupled else _system_blocks
        kernel(self.pose.Q, R, self.swimmer.b, self.swimmer.l, self.pose.frame, shape, rates, A, f)
        return A, f

    def systems(self, shapes, rates) -> tuple[np.ndarray, np.ndarray]:
        """(A (K, 6, 6), f (K, 6)) at K shape states with the swimmer at the origin, unturned: a shape-only
        fluid's body system (the same numbers as system at each), the disks' resistance in one call."""
        K, sw = shapes.shape[0], self.swimmer
        A, f = np.empty((K, 6, 6)), np.empty((K, 6))
        if self.fluid.coupled:
            identity = np.array([1.0, 0.0, 0.0, 0.0])
            for k in range(K):
                A[k], f[k] = self.system(np.zeros(3), identity, shapes[k], rates[k])
            return A, f
        centres, frames = analytic.disk_poses_at(sw, np.zeros((K, 3)), np.tile([1.0, 0, 0, 0], (K, 1)), shapes)
        R = self.fluid.resistance(centres.reshape(-1, 3), frames.reshape(-1, 3, 3), np.full(4 * K, sw.a))
        R = np.ascontiguousarray(R.reshape(K, 4, 6, 6))
        _systems_blocks(R, sw.b, sw.l, self.pose.frame, np.ascontiguousarray(shapes), np.ascontiguousarray(rates), A, f)
        return A, f

    def mobility(self, x, q, shape) -> np.ndarray:
        """M = A^-1 (6, 6) at a pose and shape."""
        A, _ = self.system(x, q, shape, np.zeros(5))
        return np.linalg.inv(A)

    def divergence(self, x, q, shape, v) -> np.ndarray:
        """One random finite difference of div M (its expectation over v ~ N(0, I_6) is div M)."""
        step = RFD_DELTA * self.scale * v
        plus = (np.array(x, float), np.array(q, float))
        minus = (np.array(x, float), np.array(q, float))
        _compose(*plus, 0.5 * step)
        _compose(*minus, -0.5 * step)
        out = np.empty(6)
        ends = [self.system(*end, shape, np.zeros(5))[0] for end in (plus, minus)]
        mobility.mobility_difference(*ends, (v / self.scale) / RFD_DELTA, out)
        return out

    def forces(self, x, q, Q) -> np.ndarray:
        """The external force and the walls' repulsion (body components) at the pose whose disks
        self.system computed last."""
        out = np.zeros(6)
        if self.external is not None:
            out += self.external.wrench(Q)
        if self.boundaries is not None and self.eps > 0:
            out += self._walls(x, Q)
        return out

    def _walls(self, x, Q) -> np.ndarray:
        """Each disk's repulsion from each wall, at its rim point nearest the wall (body wrench)."""
        out = np.zeros(6)
        _wall_wrench(
            x, Q, self.pose.centres, self.pose.frames, self.swimmer.a, self.boundaries.walls, self.eps, self.sigma, out
        )
        return out

    def wall_energy(self, x, q, shape) -> float:
        """U_w at a pose and shape: the repulsion's share of the equilibrium exp(-U / kT)."""
        if self.boundaries is None or self.eps == 0:
            return 0.0
        self.pose.disks(np.asarray(x, float), np.asarray(q, float), shape)
        return _wall_wrench(
            self.pose.centres[0],
            self.pose.Q,
            self.pose.centres,
            self.pose.frames,
            self.swimmer.a,
            self.boundaries.walls,
            self.eps,
            self.sigma,
            np.zeros(6),
        )

    def crossed(self) -> bool:
        """Whether a disk of the pose self.pose.disks computed last is across a wall."""
        if self.boundaries is None:
            return False
        return bool(self.boundaries.clearance(self.pose.centres, self.pose.frames, self.pose.radii).min() < 0)

    def increment(self, x, q, shape, rates, h, noise, shared=None) -> np.ndarray:
        """h xi of one Euler-Maruyama step from (x, q): shape and rates at the step's midpoint, noise (12,)
        standard normal numbers. shared: (A, f) when the caller has them (a shape-only fluid's)."""
        A, f = shared if shared is not None else self.system(x, q, shape, rates)
        Q = self.pose.Q if shared is None else lie.quat_to_matrix(q)
        if shared is not None and self.boundaries is not None:
            self.pose.disks(x, q, shape)
        xi = np.empty(6)
        mobility.em_increment(A, f + self.forces(x, q, Q), noise[:6], h, math.sqrt(2.0 * self.kT * h), xi)
        if self.kT > 0 and self.drift and not self.shape_only:
            xi += h * self.kT * self.divergence(x, q, shape, noise[6:])
        return xi


class Ensemble:
    """Replicas of the swimmer's Brownian motion, each from its pose (positions (N, 3), quaternions (N, 4))
    with the noise of its own seed: the same seed gives the same replica, bit for bit, whatever the others
    and however the run is cut into pieces (``advance`` continues where the last piece ended). The other
    arguments are Dynamics'."""

    def __init__(
        self,
        swimmer: Swimmer,
        program: Program | None,
        *,
        positions,
        quaternions,
        seeds: Sequence[int],
        steps_per_period: int,
        **dynamics,
    ):
        self.dyn = Dynamics(swimmer, **dynamics)
        #: the program the next advance runs (a session sets it piece by piece)
        self.program, self.steps_per_period = program, steps_per_period
        self.x = np.array(positions, dtype=float).reshape(-1, 3)
        q = np.array(quaternions, dtype=float).reshape(-1, 4)
        self.q = q / np.linalg.norm(q, axis=1, keepdims=True)
        if len(seeds) != self.x.shape[0]:
            raise ValueError(f"got {len(seeds)} seeds for {self.x.shape[0]} replicas")
        self.rngs = [np.random.default_rng(int(s)) for s in seeds]
        #: steps each replica had rejected at a wall
        self.rejected = np.zeros(self.x.shape[0], dtype=np.int64)

    def advance(self, t: np.ndarray, progress: Callable[[float], None] | None = None) -> list[Trajectory]:
        """The replicas over sample times t (increasing; t[0] the current time, where they are now)."""
        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size < 1 or np.any(np.diff(t) <= 0):
            raise ValueError("sample times must be a non-empty, strictly increasing 1-D array")
        n, dyn, program = self.x.shape[0], self.dyn, self.program
        knots = np.union1d(t, program.breakpoints(t[0], t[-1]))
        starts, h, record = analytic.step_grid(knots, program.period / self.steps_per_period)
        row_of = np.full(knots.size, -1)
        row_of[np.isin(knots, t)] = np.arange(t.size)
        pos, quat = np.empty((n, t.size, 3)), np.empty((n, t.size, 4))
        pos[:, 0], quat[:, 0] = self.x, self.q
        mid_shapes, mid_rates = program.shape(starts + 0.5 * h)
        systems = dyn.systems(mid_shapes, mid_rates) if dyn.shape_only else None
        rows = np.where(record >= 0, row_of[np.maximum(record, 0)], -1)
        if systems is not None and dyn.boundaries is None:  # one compiled run over the steps
            self._shared_run(systems, h, rows, pos, quat, progress)
        else:
            end_shapes, _ = program.shape(starts + h)  # where a step's disks are checked against the walls
            self._stepped_run(systems, mid_shapes, mid_rates, end_shapes, h, rows, pos, quat, progress)
        shape, _ = program.shape(t)
        return [Trajectory(t=t, position=pos[r], quaternion=quat[r], shape=shape) for r in range(n)]

    def _stepped_run(self, systems, mid_shapes, mid_rates, end_shapes, h, rows, pos, quat, progress) -> None:
        """Every step from Python, replica by replica (a pose-dependent fluid, or walls to reject steps at);
        systems: the shape-only fluid's body systems of every step, or None."""
        dyn, n = self.dyn, self.x.shape[0]
        report = max(1, h.size // 100)
        for k in range(h.size):
            shape, rates = mid_shapes[k], mid_rates[k]
            shared = (systems[0][k], systems[1][k]) if systems is not None else None
            for r in range(n):
                noise = self.rngs[r].standard_normal(DRAWS)
                xi = dyn.increment(self.x[r], self.q[r], shape, rates, h[k], noise, shared)
                xr, qr = self.x[r].copy(), self.q[r].copy()
                _compose(xr, qr, xi)
                if dyn.boundaries is not None:
                    dyn.pose.disks(xr, qr, end_shapes[k])
                    if dyn.crossed():
                        self.rejected[r] += 1
                        continue
                self.x[r], self.q[r] = xr, qr
            if rows[k] >= 0:
                pos[:, rows[k]], quat[:, rows[k]] = self.x, self.q
            if progress is not None and (k + 1) % report == 0:
                progress((k + 1) / h.size)

    def _shared_run(self, systems, h, rows, pos, quat, progress) -> None:
        """Every step of every replica in a shape-only fluid without walls (they share the mobility at each
        step), compiled, in chunks of steps; each replica's noise drawn from its own stream in step order."""
        A, f = systems
        M, S = np.linalg.inv(A), np.linalg.inv(np.swapaxes(np.linalg.cholesky(A), -1, -2))
        ext = self.dyn.external or External((0.0, 0.0, 0.0))
        force, offset = np.array(ext.force, dtype=float), np.array(ext.offset, dtype=float)
        c = np.sqrt(2.0 * self.dyn.kT * h)
        for lo in range(0, h.size, CHUNK):
            hi = min(h.size, lo + CHUNK)
            noise = np.stack([rng.standard_normal((hi - lo, DRAWS)) for rng in self.rngs], axis=1)
            _shared_run(self.x, self.q, M[lo:hi], S[lo:hi], f[lo:hi], force, offset, h[lo:hi], c[lo:hi],
                        noise, rows[lo:hi], pos, quat)  # fmt: skip
            if progress is not None:
                progress(hi / h.size)


def equilibrium_pool(dyn: Dynamics, shape, m: int, rng: np.random.Generator):
    """m weighted poses of the Gibbs-Boltzmann distribution exp(-U / kT) dx dQ of a held swimmer above one
    wall (U: the external force's potential and the walls' repulsion; no disk across the wall), an
    independent construction: Q uniform, the lowest rim's height above the wall exponential in the force's
    scale kT / F, and weights for the rest of U. Returns (positions (m, 3), quaternions (m, 4), weights
    (m,) summing to 1); the force must push the swimmer towards the wall."""
    walls = dyn.boundaries.walls if dyn.boundaries is not None else np.empty((0, 4))
    if len(walls) != 1 or dyn.external is None or dyn.kT <= 0:
        raise ValueError("equilibrium: one wall, an external force and kT > 0")
    normal = walls[0, :3]
    push = -float(np.asarray(dyn.external.force) @ normal)  # the force's component into the wall
    if push <= 0:
        raise ValueError("equilibrium: the external force must push the swimmer towards the wall")
    q = rng.standard_normal((m, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    heights, log_w, x = rng.exponential(dyn.kT / push, m), np.empty(m), np.empty((m, 3))
    for k in range(m):
        dyn.pose.disks(np.zeros(3), q[k], shape)
        lowest = dyn.boundaries.clearance(dyn.pose.centres, dyn.pose.frames, dyn.pose.radii).min()
        x[k] = normal * (heights[k] - lowest)  # the lowest rim heights[k] above the wall
        u = dyn.external.energy(x[k], dyn.pose.Q) - push * heights[k] + dyn.wall_energy(x[k], q[k], shape)
        log_w[k] = -u / dyn.kT
    w = np.exp(log_w - log_w.max())
    return x, q, w / w.sum()


def equilibrium(dyn: Dynamics, shape, n: int, rng: np.random.Generator, pool: int = 50):
    """n poses drawn from equilibrium_pool's distribution (resampled from pool x n weighted candidates)."""
    x, q, w = equilibrium_pool(dyn, shape, pool * n, rng)
    pick = rng.choice(w.size, size=n, p=w)
    return x[pick], q[pick]


#: Boltzmann's constant (J / K, exact since 2019).
BOLTZMANN = 1.380649e-23


def scales(a: float, mu: float, temperature: float, frequency: float, ratio: float = 5.0, stroke: float = 0.5) -> dict:
    """A Quadroar of disk radius a (m) with b = l = ratio a, in a fluid of viscosity mu (Pa s) at a
    temperature (K), stroked at frequency f (Hz) with s0 = stroke l: its numbers in SI and in the scenario's
    units (length a, viscosity mu, time 1 / f), from the paper's model (the shape s = 0, theta = 0).

    kT: in the scenario's units, kT / (mu a^3 f). D_r: the swimmer's rotational diffusion rates kT m_i (the
    eigenvalues m_i of its rotational mobility), their decorrelation times 1 / (kT (tr - m_i)); D_t: its
    long-time translational diffusion kT tr(M_tt) / 3 at the centre of mobility. Peclet numbers: Pe_t = U a
    / D_t with U the direct maneuver's speed (2 s0 / 5 a period) and Pe_r = Omega / D_r with Omega the yaw
    maneuver's mean turn rate and D_r the largest rate; t_turn: the yaw maneuver's time for a quarter turn."""
    for name, value in (("a", a), ("mu", mu), ("temperature", temperature), ("frequency", frequency)):
        checks.number(name, value, positive=True)
    from . import paper

    sw = Swimmer(a=1.0, b=ratio, l=ratio, mu=1.0)
    kT_si = BOLTZMANN * temperature
    kT = kT_si / (mu * a**3 * frequency)
    M = Dynamics(sw).mobility(np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(5))
    rot = np.linalg.eigvalsh(M[3:, 3:])
    centre = moved(M, centre_of_mobility(M))
    d_r = kT * rot * frequency  # 1/s
    d_t = kT * np.trace(centre[:3, :3]) / 3.0 * a**2 * frequency  # m^2/s
    s0 = stroke * ratio
    speed = 2.0 * s0 / 5.0 * a * frequency  # m/s
    turn = 2.0 * paper.yaw_angle(sw, s0) * frequency  # rad/s
    return {
        "kT_J": kT_si,
        "kT": kT,
        "disk_rotational_diffusion": 3.0 * kT_si / (32.0 * mu * a**3),
        "rotational_diffusion": d_r,
        "decorrelation_times": 1.0 / (kT * (rot.sum() - rot) * frequency),
        "translational_diffusion": d_t,
        "speed": speed,
        "turn_rate": turn,
        "quarter_turn_time": 0.5 * math.pi / turn,
        "peclet_translation": speed * a / d_t,
        "peclet_rotation": turn / d_r.max(),
    }
