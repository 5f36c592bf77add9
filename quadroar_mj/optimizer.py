"""The best periodic stroke for a maneuver: a search over Fourier strokes (programs.Fourier) on the
analytic solver, for the most motion per period (``speed``) or the most efficient one (``efficiency``,
Lighthill's), along a body axis or about one, within the stroke limits and, for speed, a bound on the
mean power.

The stroke's variables are the Fourier coefficients of s and of the four disk angles (a mean, and the
cosine and sine of each harmonic); the disks' mean rates stay those of the starting stroke, so that the
shape is periodic with the period. Each candidate is one analytic run of one period from the start pose
(gaits.move_and_energy's measure, any fluid model and scene); the search is scipy's SLSQP (the stroke
limits and the power bound as inequality constraints) from the starting stroke and from seeded random
perturbations of it (restarts), the best kept.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np

from . import analytic, forces, gaits, lie
from .checks import ParameterError
from .programs import Fourier

OBJECTIVES = ("speed", "efficiency")
#: Targets: a body axis to move along or turn about (gaits.COMPONENTS), "-" in front for the other way.
TARGETS = tuple(gaits.COMPONENTS) + tuple(f"-{c}" for c in gaits.COMPONENTS)
#: Samples of a candidate's period: its move is exact at the end, its energy a spectrally accurate sum.
SAMPLES = 33


def fit(program, period: float, harmonics: int, t0: float = 0.0) -> Fourier:
    """The Fourier stroke nearest a program over one period [t0, t0 + period] (least squares on 512
    samples, each disk's mean rate its net turn over the period): the starting point of a search."""
    t = t0 + np.linspace(0.0, period, 512, endpoint=False)
    shape, _ = program.shape(t)
    end, _ = program.shape(np.array([t0 + period]))
    omega = 2 * math.pi / period
    rate = (end[0, 1:] - shape[0, 1:]) / period
    wt = omega * (t - t0)
    basis = np.column_stack([np.ones_like(wt)] + [f(k * wt) for k in range(1, harmonics + 1) for f in (np.cos, np.sin)])
    coef = []
    for n in range(5):
        periodic = shape[:, n] - (0.0 if n == 0 else rate[n - 1] * (t - t0))
        coef.append(np.linalg.lstsq(basis, periodic, rcond=None)[0])
    coef = np.array(coef)  # (5, 1 + 2H): mean, then cos and sin of each harmonic
    return Fourier(
        omega=omega,
        s_mean=float(coef[0, 0]),
        s_cos=tuple(coef[0, 1::2].tolist()),
        s_sin=tuple(coef[0, 2::2].tolist()),
        theta0=tuple(coef[1:, 0].tolist()),
        rate=tuple(rate.tolist()),
        th_cos=tuple(tuple(c[1::2].tolist()) for c in coef[1:]),
        th_sin=tuple(tuple(c[2::2].tolist()) for c in coef[1:]),
    )


def _pack(program: Fourier, harmonics: int) -> np.ndarray:
    def padded(c):
        return list(c) + [0.0] * (harmonics - len(c))

    rows = [[program.s_mean, *padded(program.s_cos), *padded(program.s_sin)]]
    for n in range(4):
        rows.append([program.theta0[n], *padded(program.th_cos[n]), *padded(program.th_sin[n])])
    return np.array(rows, dtype=float).ravel()


def _unpack(x: np.ndarray, like: Fourier, harmonics: int) -> Fourier:
    rows = x.reshape(5, 1 + 2 * harmonics)
    h = harmonics
    return Fourier(
        omega=like.omega,
        s_mean=float(rows[0, 0]),
        s_cos=tuple(rows[0, 1 : 1 + h].tolist()),
        s_sin=tuple(rows[0, 1 + h :].tolist()),
        theta0=tuple(rows[1:, 0].tolist()),
        rate=like.rate,
        th_cos=tuple(tuple(r[1 : 1 + h].tolist()) for r in rows[1:]),
        th_sin=tuple(tuple(r[1 + h :].tolist()) for r in rows[1:]),
    )


@dataclasses.dataclass
class Problem:
    """One search: the swimmer, its fluid and start pose, the target and objective, the bounds."""

    swimmer: object
    fluid: object
    objective: str
    target: str
    harmonics: int
    stroke: tuple[float, float]
    max_power: float | None = None
    position: tuple = (0.0, 0.0, 0.0)
    quaternion: tuple = (1.0, 0.0, 0.0, 0.0)
    boundaries: object = None

    def __post_init__(self):
        if self.objective not in OBJECTIVES:
            raise ParameterError("objective", f"expected one of {', '.join(OBJECTIVES)}, got {self.objective!r}")
        if self.target not in TARGETS:
            raise ParameterError(
                "target", f"expected one of {', '.join(gaits.COMPONENTS)} (or -x1 ...), got {self.target!r}"
            )
        if not isinstance(self.harmonics, int) or isinstance(self.harmonics, bool) or not 1 <= self.harmonics <= 16:
            raise ParameterError("harmonics", f"expected an integer from 1 to 16, got {self.harmonics!r}")
        if self.max_power is not None and not (
            isinstance(self.max_power, (int, float)) and self.max_power > 0 and math.isfinite(self.max_power)
        ):
            raise ParameterError("max_power", f"expected a positive finite number, got {self.max_power!r}")
        self.component = gaits.COMPONENTS.index(self.target.lstrip("-"))
        self.sign = -1.0 if self.target.startswith("-") else 1.0

    def run(self, program, t0: float = 0.0, period: float | None = None):
        """One period [t0, t0 + period] of a stroke (default: a Fourier stroke's own period from 0) from
        the start pose (analytic); None if a disk reaches a wall."""
        period = program.period if period is None else period
        t = t0 + np.linspace(0.0, period, SAMPLES if not getattr(program, "phases", None) else 8 * SAMPLES + 1)
        try:
            return analytic.integrate(
                self.swimmer,
                program,
                t,
                position=self.position,
                quaternion=self.quaternion,
                fluid=self.fluid,
                boundaries=self.boundaries,
            )
        except (analytic.ContactError, ValueError, np.linalg.LinAlgError):
            return None  # a disk reaches a wall (or a stage of the step would put it through one)

    def moved(self, program: Fourier) -> np.ndarray:
        """(6,) the net move over one period: translation and rotation vector, body components at the
        start (a stroke that reaches a wall: nan)."""
        traj = self.run(program)
        if traj is None:
            return np.full(6, np.nan)
        return lie.net_move(traj.position, traj.quaternion)

    def measure(self, program, t0: float = 0.0, period: float | None = None) -> dict[str, float]:
        """One period of a stroke (run's): its move along the target (signed), mean power, efficiency. A
        stroke that takes a disk to a wall counts as going nowhere at no gain (the search keeps away)."""
        period = program.period if period is None else period
        traj = self.run(program, t0, period)
        if traj is None:
            return {
                "move_per_period": -math.inf,
                "mean_power": math.inf,
                "efficiency": 0.0,
                "energy_per_period": math.inf,
            }
        power = forces.analytic_loads(self.swimmer, self.fluid, traj, program)["power"]
        return self.numbers(traj, traj.t, power, period)

    def numbers(self, traj, t: np.ndarray, power: np.ndarray, period: float) -> dict[str, float]:
        """A stroke's numbers from a run of whole periods and its power at the times t: the move along
        the target per period (signed), the mean power, the energy per period, and the efficiency along
        the target, drag (move / period)^2 / power with the drag of the swimmer frozen along its stroke."""
        periods = (traj.t[-1] - traj.t[0]) / period
        move = self.sign * float(lie.net_move(traj.position, traj.quaternion)[self.component]) / periods
        mean_power = forces.mean_power(t, power)
        A = forces.frozen_resistance(self.swimmer, self.fluid, traj.shape, traj.position[0], traj.quaternion[0])
        drag = A[self.component, self.component]  # along (about) the target axis, body components
        efficiency = drag * (move / period) ** 2 / mean_power if mean_power > 0 else 0.0
        return {
            "move_per_period": move,
            "mean_power": mean_power,
            "efficiency": float(efficiency),
            "energy_per_period": mean_power * period,
        }

    def value(self, measured: dict[str, float]) -> float:
        """What the search maximises: the move per period (speed) or the efficiency, of the right sign."""
        if not math.isfinite(measured["move_per_period"]):
            return -1e3  # far below any stroke's (a disk would reach a wall)
        if self.objective == "speed":
            return measured["move_per_period"]
        return measured["efficiency"] if measured["move_per_period"] > 0 else -measured["efficiency"]


@dataclasses.dataclass(frozen=True)
class Result:
    program: Fourier
    start: Fourier
    best: dict[str, float]
    initial: dict[str, float]
    evaluations: int
    restarts: int


def _truncate(program: Fourier, harmonics: int) -> Fourier:
    """The stroke with its first ``harmonics`` harmonics only."""
    h = harmonics
    return dataclasses.replace(
        program,
        s_cos=program.s_cos[:h],
        s_sin=program.s_sin[:h],
        th_cos=tuple(c[:h] for c in program.th_cos),
        th_sin=tuple(c[:h] for c in program.th_sin),
    )


def _level(problem: Problem, guesses: list[np.ndarray], like: Fourier, h: int, maxiter: int, cache: dict):
    """SLSQP from each guess at h harmonics (the stroke limits as linear constraints on s at fine samples
    of the period, which SLSQP holds exactly; the power bound as a constraint); (best x, its value),
    x None if no guess or result is within the bounds."""
    from scipy.optimize import minimize

    def measured(x):
        key = (h, x.tobytes())
        if key not in cache:
            cache[key] = problem.measure(_unpack(x, like, h))
        return cache[key]

    wt = np.linspace(0.0, 2 * math.pi, 64 * h + 1)
    basis = np.column_stack(
        [np.ones_like(wt)] + [np.cos(k * wt) for k in range(1, h + 1)] + [np.sin(k * wt) for k in range(1, h + 1)]
    )
    width = max(1.0, problem.stroke[1] - problem.stroke[0])
    jac = np.zeros((2 * wt.size, 5 * (1 + 2 * h)))
    jac[: wt.size, : 1 + 2 * h], jac[wt.size :, : 1 + 2 * h] = basis / width, -basis / width

    def stroke_margins(x):
        values = basis @ x[: 1 + 2 * h]
        return np.concatenate([values - problem.stroke[0], problem.stroke[1] - values]) / width

    constraints = [{"type": "ineq", "fun": stroke_margins, "jac": lambda x: jac}]
    if problem.max_power is not None:
        constraints.append({"type": "ineq", "fun": lambda x: 1.0 - measured(x)["mean_power"] / problem.max_power})

    def feasible(x):
        power_ok = problem.max_power is None or measured(x)["mean_power"] <= problem.max_power * (1 + 1e-6)
        return stroke_margins(x).min() >= -1e-9 and power_ok

    best_x, best_value = None, -math.inf
    for guess in guesses:
        scale = abs(problem.value(measured(guess))) or 1.0
        found = minimize(
            lambda x, scale=scale: -problem.value(measured(x)) / scale,
            guess,
            method="SLSQP",
            constraints=constraints,
            options={"maxiter": maxiter, "ftol": 1e-10},
        )
        for x in (found.x, guess):  # a guess that the search could not better still counts
            if feasible(x) and problem.value(measured(x)) > best_value:
                best_x, best_value = x, problem.value(measured(x))
    return best_x, best_value


def search(
    problem: Problem,
    start: Fourier,
    *,
    restarts: int = 3,
    seed: int = 0,
    maxiter: int = 100,
    progress: Callable[[float], None] | None = None,
) -> Result:
    """The best stroke, by continuation in the harmonics: at one harmonic from ``start`` (truncated) and
    restarts - 1 seeded perturbations of it, then at each further harmonic from the best so far (its new
    harmonics zero, and start's own), so that each level is at least as good as the one below; SLSQP at
    each. A level that finds no stroke within the limits keeps the one below."""
    if not isinstance(restarts, int) or isinstance(restarts, bool) or restarts < 1:
        raise ParameterError("restarts", f"expected a positive integer, got {restarts!r}")
    H = problem.harmonics
    cache: dict = {}
    rng = np.random.default_rng(seed)
    best, best_value, best_h = None, -math.inf, 0
    initial = problem.measure(start)
    for h in range(1, H + 1):
        level = dataclasses.replace(problem, harmonics=h)
        own = _pack(_truncate(start, h), h)
        guesses = [own]
        if best is not None:  # the level below, its new harmonics zero
            guesses.insert(0, _pack(_unpack(best, start, best_h), h))
        elif restarts > 1:
            spread = 0.2 * max(1e-3, np.abs(own).max())
            guesses += [own + rng.normal(scale=spread, size=own.size) for _ in range(restarts - 1)]
        x, value = _level(level, guesses, start, h, maxiter, cache)
        if x is not None and value > best_value:
            best, best_value, best_h = x, value, h
        if progress is not None:
            progress(h / H)
    if best is None:
        raise ParameterError("program", "no stroke within the stroke limits and the power bound was found")
    program = _unpack(best, start, best_h)
    return Result(program, start, problem.measure(program), initial, len(cache), restarts)


def cycle(program) -> tuple[float, float]:
    """(start, period) of one cycle of a scenario's program: a Fourier or continuous program's period
    from 0; a pulsed program's first full cycle (its first stroke S+ to the end of the D- that follows)."""
    phases = getattr(program, "phases", None)
    if not phases:
        return 0.0, program.period
    first = next((p for p in phases if p.kind == "S+"), None)
    if first is None:
        pitch = next((p for p in phases if p.kind == "pitch"), None)
        if pitch is None:
            raise ParameterError("program", "a pulsed program with no stroke or pitch phase to optimise")
        return pitch.t0, pitch.t1 - pitch.t0
    end = next(p for p in phases if p.t0 >= first.t0 and p.kind == "D-")
    return first.t0, end.t1 - first.t0


def within(program: Fourier, stroke: tuple[float, float]) -> Fourier:
    """The stroke with its oscillation of s scaled about the range's middle until it is within the stroke
    limits (a Fourier fit of a square stroke overshoots them, Gibbs's phenomenon)."""
    lo, hi = program.stroke_range(0.0, math.inf)
    if lo >= stroke[0] and hi <= stroke[1]:
        return program
    factor = min(1.0, (stroke[1] - stroke[0]) / (hi - lo)) * (1 - 1e-9) if hi > lo else 1.0
    middle = 0.5 * (stroke[0] + stroke[1])
    scaled = dataclasses.replace(
        program, s_cos=tuple(factor * c for c in program.s_cos), s_sin=tuple(factor * c for c in program.s_sin)
    )
    lo, hi = scaled.stroke_range(0.0, math.inf)
    return dataclasses.replace(scaled, s_mean=scaled.s_mean + middle - 0.5 * (lo + hi))


def problem_for(scn, *, objective: str, target: str | None, harmonics: int, max_power=None, start=None):
    """(Problem, start stroke, the scenario's own stroke measured over one cycle) for a scenario: its
    swimmer, fluid, scene and start pose; the start the scenario's stroke over one cycle (fit to
    ``harmonics``, scaled within its stroke range); the target by
    default the axis along which that stroke moves most, the way it moves; for speed the power bound by
    default the starting stroke's mean power."""
    t0, period = cycle(scn.program)
    lo, hi = scn.program.stroke_range(t0, t0 + period)
    start = start or within(fit(scn.program, period, harmonics, t0), (lo, hi))
    fluid = None if scn.fluid_model == "free_space" else scn.fluid()
    common = dict(
        swimmer=scn.swimmer,
        fluid=fluid,
        harmonics=harmonics,
        stroke=(lo, hi),
        position=tuple(scn.position),
        quaternion=tuple(scn.quaternion),
        boundaries=scn.scene.boundaries,
    )
    if target is None:  # the starting stroke's main motion, in units of the swimmer's size and radians
        moved = Problem(objective="speed", target="x1", **common).moved(start)
        scaled = np.abs(moved) / np.array([scn.swimmer.length_scale] * 3 + [1.0] * 3)
        k = int(np.argmax(scaled))
        target = ("-" if moved[k] < 0 else "") + gaits.COMPONENTS[k]
    problem = Problem(objective=objective, target=target, max_power=max_power, **common)
    own = problem.measure(scn.program, t0, period)
    if objective == "speed" and max_power is None:  # speed at the scenario's own stroke's power
        problem = dataclasses.replace(problem, max_power=own["mean_power"])
    return problem, start, own


def evaluate(problem: Problem, traj, period: float) -> dict[str, float]:
    """The objective's numbers from a run of several periods of a stroke (a trajectory of either
    backend, with its power array): the move along the target per period, the mean power, the
    efficiency along the target, as Problem.measure defines them."""
    power = np.asarray(traj.extra["power"], float)
    t = traj.t
    if traj.extra.get("timestep") is not None and power[0] == 0.0:  # MuJoCo starts from rest: from sample 1
        t, power = t[1:], power[1:]
    return problem.numbers(traj, t, power, period)


@dataclasses.dataclass(frozen=True)
class Optimized:
    """A search's outcome: the best stroke as a scenario (its program a Fourier stroke, its duration
    ``periods`` periods), what it and the scenario's own stroke achieve (analytic, per period), and, if
    confirmed, the best stroke's numbers in MuJoCo."""

    scenario: object
    problem: Problem
    best: dict[str, float]
    own: dict[str, float]
    start: dict[str, float]
    evaluations: int
    mujoco: dict[str, float] | None = None

    def summary(self) -> str:
        key = "move_per_period" if self.problem.objective == "speed" else "efficiency"
        text = (
            f"{self.problem.objective} along {self.problem.target}: {self.best[key]:.6g} (the scenario's own stroke "
            f"{self.own[key]:.6g}); move per period {self.best['move_per_period']:.6g}, mean power "
            f"{self.best['mean_power']:.6g}, efficiency {self.best['efficiency']:.4g}"
        )
        if self.mujoco is not None:
            text += f"; MuJoCo {self.mujoco[key]:.6g} ({100 * (self.mujoco[key] / self.best[key] - 1):+.2f} %)"
        return text

    def to_data(self, **search) -> dict:
        """What the search found, as JSON-able data: the objective and target, the best stroke's numbers
        (analytic, and MuJoCo's if confirmed), the scenario's own stroke's, the search's settings, the
        best scenario's YAML text and the provenance."""
        from . import provenance

        return {
            "objective": self.problem.objective,
            "target": self.problem.target,
            "max_power": self.problem.max_power,
            "stroke_range": list(self.problem.stroke),
            "best": self.best,
            "mujoco": self.mujoco,
            "scenario_own_stroke": self.own,
            "search_start": self.start,
            "evaluations": self.evaluations,
            "search": search,
            "scenario": self.scenario.to_yaml(),
            "provenance": provenance.record(),
        }

    def to_yaml(self) -> str:
        """The best stroke's scenario, headed by what it achieves (comment lines)."""
        lines = ["# quadroar optimize: " + part for part in self.summary().split("; ")]
        return "\n".join(lines) + "\n" + self.scenario.to_yaml()


def optimize(
    scn,
    *,
    objective: str = "efficiency",
    target: str | None = None,
    harmonics: int = 3,
    restarts: int = 3,
    seed: int = 0,
    max_power: float | None = None,
    periods: int = 4,
    confirm: bool = True,
    progress: Callable[[float], None] | None = None,
) -> Optimized:
    """The best Fourier stroke for a scenario (qm.optimize): ``objective`` speed (the most move along
    ``target`` per period, at most ``max_power``: by default the scenario's own stroke's) or efficiency
    (Lighthill's, along the target), within the stroke range of the scenario's own stroke and at its
    period (one cycle of a pulsed program); searched on the analytic solver in the scenario's fluid and
    scene from its start pose (search), and confirmed in MuJoCo over ``periods`` periods."""
    from . import runner
    from .scenario import Scenario, load

    if not isinstance(scn, Scenario):
        scn = load(scn)
    if not isinstance(periods, int) or isinstance(periods, bool) or periods < 1:
        raise ParameterError("periods", f"expected a positive integer, got {periods!r}")
    problem, start, own = problem_for(scn, objective=objective, target=target, harmonics=harmonics, max_power=max_power)
    result = search(problem, start, restarts=restarts, seed=seed, progress=progress)
    best = scn.with_overrides(
        {
            "program": result.program.to_data(),
            "duration": {"periods": periods},
            "output.samples_per_period": max(8, SAMPLES - 1),
        }
    )
    mujoco = None
    if confirm:
        mujoco = evaluate(problem, runner.run(best, "mujoco"), result.program.period)
    return Optimized(best, problem, result.best, own, result.initial, result.evaluations, mujoco)
