"""The orbits' topology: the largest Lyapunov exponent of a run and the orbit's type from its return map.

**The exponent** (Benettin's method): a twin of the run starts delta away in pose (position and attitude,
the attitude's angle weighted by the swimmer's size l + b) and both are advanced together; every `every`
periods the twin is pulled back to delta along the separation (on SE(3): the position difference and the
attitude's rotation vector, scaled), and lambda(t) = sum_k ln(d_k / delta) / t. MuJoCo's runs cannot be
pulled back mid-run, so there the twin runs unrenormalised and lambda(t) = ln(d(t) / delta) / t, which is
the same while d stays small.

**Why it is zero in free space.** In a fluid whose resistance in body components depends on the shape
alone (every model in free space: the paper's, Oseen's, Stokes flow), the body twist is a function of the
shape and its rates, so the pose obeys g' = g xi(t) on SE(3), invariant under g -> h g. A twin started at
h g(0) is h g(t) for all t: the separation of the positions grows at most linearly (the attitude's
difference is constant), so every exponent is zero and decays like ln(t) / t, or like 1 / t where the
orbit is bounded; the Quadroar has no chaotic orbit there, for any stroke. A test holds the twin to h g(t)
to round-off. Near walls the resistance depends on the pose and the argument fails: there the exponent
is measured.

**The return map**: the poses at multiples of the program's period. A bounded orbit whose return map
comes back within `tol` of its start is periodic (after that many periods); a bounded one that does not,
quasi-periodic; an unbounded one drifts (its mean velocity); a positive exponent, converged in the run's
length (the separation grows exponentially: by e^GROWTH or more over the run's second half, at the
exponent's rate), is chaos.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import lie
from .backends import analytic as analytic_backend
from .scenario import Scenario

#: An exponent (per period) is positive if it is above this and converged in the run's length (classify).
ZERO = 1e-4


#: A positive exponent's separation grows by at least e^GROWTH over the run's second half (classify): a
#: zero one grows like a power of t (by ln 2 there if linearly), so a run detects exponents above about
#: 2 GROWTH / its length.
GROWTH = 5.0


@dataclasses.dataclass(frozen=True)
class Exponent:
    """A finite-time Lyapunov exponent: its values lam (per unit time) at the times t, and the delta."""

    t: np.ndarray
    lam: np.ndarray
    delta: float

    @property
    def value(self) -> float:
        """The exponent at the end of the run (per unit time)."""
        return float(self.lam[-1])


def separation(x1, q1, x2, q2, length: float) -> np.ndarray:
    """The distance between poses: sqrt(|x1 - x2|^2 + (length * angle)^2), angle the rotation between them."""
    dx = np.linalg.norm(np.asarray(x1) - np.asarray(x2), axis=-1)
    return np.hypot(dx, length * lie.rotation_angle(np.asarray(q1), np.asarray(q2)))


def _twin(x, q, delta: float, length: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """A pose delta away from (x, q) in a random direction of position and attitude."""
    direction = rng.normal(size=6)
    direction *= delta / np.linalg.norm(direction)
    turn = lie.rotation_quaternion(direction[3:] / length)
    return x + direction[:3], lie.quat_multiply(q, turn)


def _pull_back(xb, qb, xt, qt, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The twin moved towards the base along the separation, to `scale` of it."""
    rel = lie.rotation_vector(lie.quat_multiply(lie.quat_conj(qb), qt))
    return xb + scale * (xt - xb), lie.quat_multiply(qb, lie.rotation_quaternion(scale * rel))


def lyapunov(
    scn: Scenario,
    periods: float,
    *,
    delta: float = 1e-6,
    every: float = 5.0,
    seed: int = 0,
    backend: str = "analytic",
) -> Exponent:
    """The largest Lyapunov exponent of the scenario's orbit over `periods` periods from its initial pose
    (module docstring): renormalised every `every` periods in the analytic backend; in MuJoCo, the twin
    unrenormalised."""
    if not (np.isfinite(periods) and periods > 0 and np.isfinite(every) and every > 0):
        raise ValueError(f"periods and every: expected positive numbers, got {periods!r}, {every!r}")
    if not 0 < delta < 1e-2:
        raise ValueError(f"delta: expected a small positive separation (below 1e-2), got {delta!r}")
    if scn.brownian:
        raise ValueError("the Lyapunov exponent of a noisy run is not defined here: remove thermal and external")
    T = scn.program.period
    length = scn.swimmer.length_scale
    rng = np.random.default_rng(seed)
    if backend == "mujoco":
        return _unrenormalised(scn, periods, delta, length, rng)
    if backend != "analytic":
        raise ValueError(f"backend: expected analytic or mujoco, got {backend!r}")
    fluid = analytic_backend.fluid(scn)
    edges = np.unique(np.concatenate([np.arange(0.0, periods, every), [periods]])) * T
    xb, qb = np.array(scn.position, float), np.array(scn.quaternion, float)
    xt, qt = _twin(xb, qb, delta, length, rng)
    logs, times = 0.0, []
    lam = []
    for t0, t1 in zip(edges[:-1], edges[1:], strict=True):
        span = np.array([t0, t1])
        base = analytic_backend.from_pose(scn, span, xb, qb, fluid)
        twin = analytic_backend.from_pose(scn, span, xt, qt, fluid)
        if base.t[-1] < t1 or twin.t[-1] < t1:
            raise ValueError(f"the swimmer reached a wall at t = {min(base.t[-1], twin.t[-1]):g}")
        xb, qb, xt, qt = base.position[-1], base.quaternion[-1], twin.position[-1], twin.quaternion[-1]
        d = float(separation(xb, qb, xt, qt, length))
        logs += np.log(d / delta)
        times.append(t1)
        lam.append(logs / t1)
        xt, qt = _pull_back(xb, qb, xt, qt, delta / d)
    return Exponent(np.array(times), np.array(lam), delta)


def _unrenormalised(scn: Scenario, periods, delta, length, rng) -> Exponent:
    from . import runner

    run = dataclasses.replace(scn, duration_periods=float(periods), duration_time=None)
    base = runner.run(run, "mujoco", with_metadata=False)
    x, q = _twin(np.array(scn.position, float), np.array(scn.quaternion, float), delta, length, rng)
    twin = runner.run(dataclasses.replace(run, position=x, quaternion=q), "mujoco", with_metadata=False)
    n = min(base.t.size, twin.t.size)
    d = separation(base.position[:n], base.quaternion[:n], twin.position[:n], twin.quaternion[:n], length)
    keep = base.t[:n] > 0
    return Exponent(base.t[:n][keep], np.log(d[keep] / delta) / base.t[:n][keep], delta)


@dataclasses.dataclass(frozen=True)
class Orbit:
    """An orbit's type (periodic, quasi-periodic, drifting or chaotic), its return after `returns` periods
    (periodic), its mean drift velocity per period, its exponent per period, and its extent."""

    kind: str
    returns: int | None
    drift: float
    exponent: float
    extent: float


def classify(scn: Scenario, traj, exponent: Exponent, *, tol: float = 1e-6) -> Orbit:
    """The orbit's type from its return map (the trajectory's samples at multiples of the program's period)
    and its exponent (module docstring). tol: a return within tol (l + b) of the start is periodic."""
    T = scn.program.period
    k = np.flatnonzero(np.isclose(np.mod(traj.t / T + 0.5, 1.0) - 0.5, 0.0, atol=1e-9))
    if k.size < 4:
        raise ValueError("classify: the trajectory needs samples at four or more whole periods")
    length = scn.swimmer.length_scale
    x, q = traj.position[k], traj.quaternion[k]
    lam = exponent.value * T
    # chaos: the separation's log grows in proportion to time, so in the run's second half it grows by
    # GROWTH or more and at a rate within 20 % of the whole run's; a zero exponent's separation grows like a
    # power of t, by ln 2 (linear) or ln 4 (quadratic) from half the run to its end
    i = np.searchsorted(exponent.t, 0.5 * exponent.t[-1])
    logs = exponent.lam * exponent.t
    second = logs[-1] - logs[i]
    rate = second / (exponent.t[-1] - exponent.t[i]) if exponent.t[-1] > exponent.t[i] else 0.0
    converged = second > GROWTH and abs(rate / exponent.value - 1.0) < 0.2
    gaps = separation(x[1:], q[1:], x[0], q[0], length) / length
    periods = traj.t[k[-1]] / T
    drift = float(np.linalg.norm(x[-1] - x[0]) / periods)
    half = k.size // 2
    spread = np.linalg.norm(x - x[0], axis=1)
    extent = float(spread.max())
    # unbounded: the farthest point of the run's second half 1.6 times the first half's (a drift gives 2)
    grows = spread[half:].max() > 1.6 * spread[:half].max() and spread.max() > length
    if lam > ZERO and converged:
        kind = "chaotic"
    elif grows:
        kind = "drifting"
    elif (gaps < tol).any():
        kind = "periodic"
    else:
        kind = "quasi-periodic"
    returns = int(round(traj.t[k[1 + np.argmax(gaps < tol)]] / T)) if kind == "periodic" else None
    return Orbit(kind, returns, drift, lam, extent)
