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

from . import analytic, lie, resistance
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
        solve(swimmer.b, swimmer.l, swimmer.frame, shape, np.ascontiguousarray(np.eye(5)[k]), R, out[:, k])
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
    if not model.coupled:
        blocks = np.zeros((24, 24))
        for n in range(4):
            blocks[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] = R[n]
        R = blocks
    # the frame's quadratic form by polarisation: P(e_i + e_j) = G_ii + 2 G_ij + G_jj
    pairs = np.eye(5)[:, None] + np.eye(5)[None]
    P = resistance.frame_power(swimmer, shape, pairs, np.einsum("ik,mnk->mni", A, pairs))
    own = np.diag(P) / 4.0
    return xi @ R @ xi.T + 0.5 * (P - own[:, None] - own[None, :])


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


#: The components of the net move a stroke aims at: body translations, then rotations about body axes.
COMPONENTS = ("x1", "x2", "x3", "roll", "pitch", "yaw")


def curvature_form(swimmer: Swimmer, shape, component: int, fluid: FluidModel | None = None) -> np.ndarray:
    """F^c (5, 5), antisymmetric: component c of the curvature F_ij over every pair of shape variables."""
    out = np.zeros((5, 5))
    for i in range(5):
        for j in range(i + 1, 5):
            out[i, j] = curvature(swimmer, shape, i, j, fluid)[component]
            out[j, i] = -out[i, j]
    return out


def shapere_wilczek(swimmer: Swimmer, shape, component: int, fluid: FluidModel | None = None, omega: float = 1.0):
    """The most efficient small stroke about ``shape`` (Shapere and Wilczek 1989): over loops
    r = shape + eps (a cos(omega t) + b sin(omega t)), the net move along ``component`` per period is
    pi eps^2 a^T F^c b and the energy per period pi eps^2 omega (a^T G a + b^T G b), so their ratio is at
    most lambda / (2 omega), lambda the largest of the eigenvalues +-i lambda of G^-1 F^c (a generalised
    eigenvalue problem). Returns (that ratio, a, b), the loop that reaches it (scaled to a^T G a +
    b^T G b = 1)."""
    F = curvature_form(swimmer, shape, component, fluid)
    G = dissipation_metric(swimmer, shape, fluid)
    L = np.linalg.cholesky(G)
    M = np.linalg.solve(L, np.linalg.solve(L, F.T).T)  # L^-1 F L^-T, antisymmetric
    values, vectors = np.linalg.eig(M)
    k = int(np.argmax(values.imag))
    lam = float(values[k].imag)
    v = vectors[:, k]
    a, b = np.linalg.solve(L.T, v.real), np.linalg.solve(L.T, v.imag)  # M v = i lam v: x^T M y = lam |x|^2
    scale = np.sqrt(a @ G @ a + b @ G @ b)
    return lam / (2.0 * omega), a / scale, b / scale


def loop(shape0, a, b, size: float, omega: float = 1.0) -> Fourier:
    """The stroke r = shape0 + size (a cos(omega t) + b sin(omega t)) as a Fourier program."""
    r0, a, b = (np.asarray(v, dtype=float) for v in (shape0, a, b))
    return Fourier(
        omega=omega,
        s_mean=float(r0[0]),
        s_cos=(float(size * a[0]),),
        s_sin=(float(size * b[0]),),
        theta0=tuple(r0[1:].tolist()),
        th_cos=tuple((float(size * v),) for v in a[1:]),
        th_sin=tuple((float(size * v),) for v in b[1:]),
    )


def move_and_energy(swimmer: Swimmer, program, component: int, fluid: FluidModel | None = None, samples=33):
    """(net move along ``component`` over one period, energy dissipated in it) of a periodic program,
    from an analytic run: the move in body components at the start, the energy the trapezoidal integral
    of the power (spectrally accurate for a periodic stroke)."""
    from . import forces

    t = np.linspace(0.0, program.period, samples)
    traj = analytic.integrate(swimmer, program, t, fluid=fluid)
    power = forces.analytic_loads(swimmer, fluid, traj, program)["power"]
    moved = lie.net_move(traj.position, traj.quaternion)
    energy = forces.mean_power(t, power) * float(t[-1] - t[0])
    return float(moved[component]), energy


def best_small_loop(swimmer: Swimmer, shape0, component: int, size: float, *, fluid=None, restarts=3, seed=0):
    """The small loop of radius ``size`` (in the Euclidean norm of (a, b)) about shape0 with the largest
    move along ``component`` per unit energy, found by scipy's L-BFGS from seeded random starts, each
    candidate measured by an analytic run (move_and_energy). Returns (move / energy, a, b)."""
    from scipy.optimize import minimize

    def ratio(x):
        norm = np.linalg.norm(x)
        moved, energy = move_and_energy(swimmer, loop(shape0, x[:5] / norm, x[5:] / norm, size), component, fluid)
        return -moved / energy

    rng = np.random.default_rng(seed)
    best = None
    for _ in range(restarts):
        found = minimize(ratio, rng.normal(size=10), method="L-BFGS-B", options={"maxiter": 200})
        if best is None or found.fun < best.fun:
            best = found
    x = best.x / np.linalg.norm(best.x)
    return -float(best.fun), x[:5], x[5:]
