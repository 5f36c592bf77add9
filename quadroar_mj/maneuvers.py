"""Pulsed control signals (paper section III): S and D signals, the maneuvers built from them, and a
path planner that turns the swimmer and strokes it through 3D waypoints.

Signals. A body-link pulse S = (s_i, nu_s, s_f) moves s from s_i to s_f at rate nu_s; a disk table
D = (th_i; nu; th_f) moves each disk from th_i to th_f at rate nu_n; S- and D- swap the end states and
flip the rates. A maneuver cycle is the 4-tuple S+ -> D+ -> S- -> D-: the body link strokes at disk
configuration A, the disks turn to configuration B, the body link returns at B, the disks turn back.

Re-orientations. The disk angles are tracked continuously, never modulo pi. A D signal goes to the
target configuration modulo pi (K_n depends on 2 th only, shared/DESIGN.md inconsistency 5), choosing
for each disk the turning direction so that the disk rates sum to zero: with s' = 0 the only forcing is
then G sum(th_n') e2 = 0, and the re-orientation makes no rigid-body motion at all.

The planner uses the analytic solver's own twist (resistance.body_twist) to know what each stroke does,
so it has no closed forms of its own and works for any geometry.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence

import numpy as np

from . import analytic, catalog, checks, lie, resistance
from .checks import ParameterError
from .programs import PiecewiseLinear
from .swimmer import Swimmer

HALF_PI = 0.5 * math.pi
#: Gauss-Legendre rule for the integral of a twist over a stroke (the integrands are smooth).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


class PlanError(ValueError):
    """A program of maneuvers that cannot be planned as asked (a signal that does not fit the shape it
    starts from, a configuration off the paper's invariant, no phases): the scenario's program.steps."""


#: The maneuvers' names (catalog.MANEUVERS has what each one is and does).
MANEUVERS = tuple(catalog.MANEUVERS)
#: How far a waypoint may lie from the start, in units of max(l, b): a guard before planning, so that a
#: typo cannot plan a path that never ends.
MAX_REACH = 1e4


def _configurations(sw: Swimmer, name: str, theta0: float | None) -> tuple[np.ndarray, np.ndarray]:
    """A stroked maneuver's configurations (A, B) at theta0, or at its default (catalog.Maneuver.theta0)."""
    maneuver = catalog.MANEUVERS[name]
    return maneuver.configurations(maneuver.theta0(sw, theta0))


# --- the steps of a program (scenario program.steps) ------------------------------------------------
# Each checks its own values; errors name the key relative to the step (``stroke``), and build() puts
# them under ``steps[i]``.
@dataclasses.dataclass(frozen=True)
class Stroked:
    """``cycles`` 4-tuples of a stroked maneuver (direct, transverse, yaw, roll) with stroke amplitude
    ``stroke``; theta0 (transverse and roll): the configuration angle, the optimum if None; reverse: swap
    the configurations A and B (the motion runs backwards)."""

    maneuver: str
    stroke: float
    cycles: int = 1
    theta0: float | None = None
    reverse: bool = False

    def __post_init__(self):
        checks.choice("maneuver", self.maneuver, catalog.STROKED)
        object.__setattr__(self, "stroke", checks.number("stroke", self.stroke, positive=True))
        object.__setattr__(self, "cycles", checks.integer("cycles", self.cycles))
        object.__setattr__(self, "reverse", checks.boolean("reverse", self.reverse))
        if self.theta0 is not None:
            if not catalog.MANEUVERS[self.maneuver].tunable:
                tunable = " and ".join(name for name, m in catalog.MANEUVERS.items() if m.tunable)
                raise ParameterError("theta0", f"is a setting of {tunable}, not of {self.maneuver}")
            object.__setattr__(self, "theta0", checks.number("theta0", self.theta0))


@dataclasses.dataclass(frozen=True)
class Pitch:
    """All disks turned together by ``revolutions`` turns: a pure rotation about x2. A non-zero multiple
    of 1/8, so that the disks (turning by 8 pi revolutions in all) end on the paper's configurations."""

    revolutions: float
    maneuver: str = "pitch"

    def __post_init__(self):
        rev = checks.number("revolutions", self.revolutions)
        if rev == 0 or abs(8 * rev - round(8 * rev)) > 1e-9:
            raise ParameterError(
                "revolutions",
                "expected a non-zero multiple of 1/8 (the disks must end on the paper's configurations), "
                f"got {self.revolutions!r}",
            )
        checks.choice("maneuver", self.maneuver, ("pitch",))
        object.__setattr__(self, "revolutions", rev)


@dataclasses.dataclass(frozen=True)
class Waypoints:
    """Go through each point (world) in turn, to within ``tolerance``; heading: the direction body x1
    points at the last one; stroke: the largest stroke the planner uses (the swimmer's limit if None)."""

    waypoints: tuple
    tolerance: float = 0.5
    heading: tuple | None = None
    stroke: float | None = None

    def __post_init__(self):
        points = self.waypoints
        if not isinstance(points, (list, tuple, np.ndarray)) or len(points) == 0:
            raise ParameterError("waypoints", f"expected a non-empty list of [x, y, z], got {points!r}")
        points = tuple(tuple(checks.vector(f"waypoints[{k}]", p, 3).tolist()) for k, p in enumerate(points))
        object.__setattr__(self, "waypoints", points)
        object.__setattr__(self, "tolerance", checks.number("tolerance", self.tolerance, positive=True))
        if self.heading is not None:
            object.__setattr__(self, "heading", tuple(checks.direction("heading", self.heading).tolist()))
        if self.stroke is not None:
            object.__setattr__(self, "stroke", checks.number("stroke", self.stroke, positive=True))


Step = Stroked | Pitch | Waypoints


def make_step(item) -> Step:
    """A step from a scenario's mapping ({maneuver: ..., ...} or {waypoints: [...], ...}) or a step."""
    if isinstance(item, (Stroked, Pitch, Waypoints)):
        return item
    if "waypoints" in item:
        cls = Waypoints
    else:
        cls = Pitch if checks.choice("maneuver", item.get("maneuver"), MANEUVERS) == "pitch" else Stroked
    for field in dataclasses.fields(cls):
        if field.default is dataclasses.MISSING and field.name not in item:
            raise ParameterError(field.name, f"missing; a {item.get('maneuver', 'waypoints')} step needs it")
    return cls(**item)


#: The keys each kind of step takes (its fields): the scenario reader's allowed keys.
STEP_KEYS = {
    **{name: tuple(f.name for f in dataclasses.fields(Stroked)) for name in catalog.STROKED},
    "pitch": ("maneuver", "revolutions"),
    "waypoints": tuple(f.name for f in dataclasses.fields(Waypoints)),
}


@dataclasses.dataclass(frozen=True)
class BodySignal:
    """S = (s_i, nu_s, s_f): the body link from s_i to s_f at speed |nu_s| (paper section III)."""

    s_i: float
    nu_s: float
    s_f: float

    def __post_init__(self):
        if self.nu_s == 0 or (self.s_f - self.s_i) * self.nu_s < 0:
            raise PlanError(f"nu_s = {self.nu_s} does not move s from {self.s_i} to {self.s_f}")

    @property
    def duration(self) -> float:
        return abs(self.s_f - self.s_i) / abs(self.nu_s)

    def flipped(self) -> BodySignal:
        """S-: end states swapped, rate flipped."""
        return BodySignal(self.s_f, -self.nu_s, self.s_i)


@dataclasses.dataclass(frozen=True)
class DiskSignal:
    """D = (th_i; nu; th_f): each disk from th_i to th_f at rate nu_n, all finishing together."""

    theta_i: tuple[float, float, float, float]
    nu: tuple[float, float, float, float]
    theta_f: tuple[float, float, float, float]

    @property
    def duration(self) -> float:
        delta = np.subtract(self.theta_f, self.theta_i)
        moving = np.abs(delta) > 0
        return float(np.max(np.abs(delta[moving]) / np.abs(np.asarray(self.nu)[moving]), initial=0.0))

    def flipped(self) -> DiskSignal:
        """D-: first and third rows swapped, rates flipped."""
        return DiskSignal(self.theta_f, tuple(-np.asarray(self.nu)), self.theta_i)


#: Every choice of the four disks' end angles target_n + k_n modulo, k_n in -2..2, in itertools.product's
#: order (reorientation keeps the first of equal choices).
_TURNS = np.array(list(itertools.product(range(-2, 3), repeat=4)), dtype=float)


def reorientation(theta: np.ndarray, target: np.ndarray, nu_disk: float, *, modulo: float = math.pi) -> DiskSignal:
    """The D signal from disk angles theta to target (modulo pi) with rates summing to zero.

    Among the end angles target_n + k_n pi (k_n in -2..2) whose changes sum to zero, the one with the
    smallest largest change (ties: the front disks turning positive, as in the paper's tables). Raises
    ValueError if none sums to zero (a configuration off the paper's invariant sum th_n = 0 modulo pi).
    The rates are the changes over the common duration.
    """
    theta = np.asarray(theta, dtype=float)
    raw = np.asarray(target, dtype=float) - theta
    delta = None
    # the changes to the target as given; failing that (disks that have turned many times, as a run of
    # pitches leaves them), to the target's nearest copies modulo pi
    for base in (raw, raw - modulo * np.round(raw / modulo)):
        deltas = base + modulo * _TURNS  # every choice at once
        deltas = deltas[np.abs(deltas.sum(axis=1)) <= 1e-9]
        if deltas.shape[0]:
            # shortest turn first; on a tie, the paper's tables' direction (front disks turning positive);
            # the first of equal choices (lexsort is stable)
            size = np.abs(deltas)
            first = np.lexsort(
                (-(deltas[:, 0] + deltas[:, 1]), np.round(size.sum(axis=1), 12), np.round(size.max(axis=1), 12))
            )[0]
            delta = deltas[first]
            break
    if delta is None:
        raise PlanError(
            f"the disks cannot turn from {np.round(theta, 6)} to {np.round(target, 6)} (mod pi) "
            "with rates summing to zero: the sum of the disk angles must stay a multiple of pi"
        )
    duration = np.abs(delta).max() / nu_disk
    rates = delta / duration if duration > 0 else np.zeros(4)
    return DiskSignal(tuple(theta), tuple(rates), tuple(theta + delta))


@dataclasses.dataclass(frozen=True)
class Phase:
    """One signal of a program: [t0, t1], the shape at both ends, and what it is."""

    t0: float
    t1: float
    shape0: tuple[float, ...]
    shape1: tuple[float, ...]
    kind: str  # "S+", "S-", "D+", "D-", "park", "pitch"
    label: str  # the maneuver, e.g. "yaw" or "waypoint 2: roll"
    step: int  # index of the scenario step it belongs to


@dataclasses.dataclass(frozen=True)
class Waypoint:
    """A target of the path planner, the time it is planned to be reached, and the planned pose there."""

    target: tuple[float, float, float]
    time: float
    planned: tuple[float, float, float]
    tolerance: float


@dataclasses.dataclass(frozen=True)
class ManeuverProgram(PiecewiseLinear):
    """A pulsed program: the piecewise-linear shape of its phases, with their labels and waypoints."""

    phases: tuple[Phase, ...] = ()
    waypoints: tuple[Waypoint, ...] = ()

    def phase_at(self, t: float) -> Phase | None:
        """The phase running at time t (None before the first and after the last)."""
        for phase in self.phases:
            if phase.t0 <= t < phase.t1:
                return phase
        return None


class Planner:
    """Builds a ManeuverProgram phase by phase, tracking the planned pose with the analytic solver.

    nu_s: body-link speed during strokes; nu_disk: disk angular speed during re-orientations and pitch.
    The swimmer starts parked: s = 0, all disk angles 0 (sum 0, the paper's invariant).
    """

    def __init__(
        self,
        swimmer: Swimmer,
        *,
        nu_s: float,
        nu_disk: float,
        position=(0, 0, 0),
        quaternion=(1, 0, 0, 0),
        stroke_max: float | None = None,
        track: bool = True,
    ):
        """track: follow the planned pose with the analytic solver phase by phase (waypoints need it;
        a program of maneuvers alone, as the environments' primitives, does not)."""
        checks.number("nu_s", nu_s, positive=True)
        checks.number("nu_disk", nu_disk, positive=True)
        self.sw, self.nu_s, self.nu_disk = swimmer, float(nu_s), float(nu_disk)
        self.t = 0.0
        self.shape = np.zeros(5)
        self.position = np.asarray(position, dtype=float).copy()
        self.quaternion = np.asarray(quaternion, dtype=float) / np.linalg.norm(quaternion)
        self.phases: list[Phase] = []
        self.waypoints: list[Waypoint] = []
        self.step = 0
        self.stroke_max = stroke_max if stroke_max is not None else min(swimmer.stroke_max, swimmer.l)
        self._strokes: list[float] = []
        self.track = track

    # --- signals -----------------------------------------------------------------------------------
    def _append(self, duration: float, shape1: np.ndarray, kind: str, label: str) -> None:
        if duration <= 1e-12 * max(1.0, self.t):  # nothing to do (the shape is there to rounding)
            return
        phase = Phase(self.t, self.t + duration, tuple(self.shape), tuple(shape1), kind, label, self.step)
        if self.track:
            self.position, self.quaternion = _integrate_phase(self.sw, phase, self.position, self.quaternion)
        self.phases.append(phase)
        self.t += duration
        self.shape = np.asarray(shape1, dtype=float).copy()

    def body(self, signal: BodySignal, kind: str, label: str) -> None:
        if abs(self.shape[0] - signal.s_i) > 1e-12:
            raise PlanError(f"the body link is at s = {self.shape[0]}, the signal starts at {signal.s_i}")
        shape1 = self.shape.copy()
        shape1[0] = signal.s_f
        self._strokes.append(abs(signal.s_f - signal.s_i))
        self._append(signal.duration, shape1, kind, label)

    def disks(self, signal: DiskSignal, kind: str, label: str) -> None:
        shape1 = self.shape.copy()
        shape1[1:] = signal.theta_f
        self._append(signal.duration, shape1, kind, label)

    def reorient(self, target, kind: str, label: str) -> None:
        self.disks(reorientation(self.shape[1:], target, self.nu_disk), kind, label)

    # --- maneuvers ---------------------------------------------------------------------------------
    def cycle(
        self, name: str, stroke: float, *, theta0: float | None = None, reverse: bool = False, label: str | None = None
    ) -> None:
        """One 4-tuple S+ -> D+ -> S- -> D- of a stroked maneuver, parking the disks at A first (theta0:
        the configuration angle of transverse and roll, their optimum if None)."""
        label = label or name
        A, B = _configurations(self.sw, name, theta0)
        if reverse:
            A, B = B, A
        self.reorient(A, "park", label)
        up = BodySignal(0.0, self.nu_s, stroke)
        self.body(up, "S+", label)
        self.reorient(B, "D+", label)
        self.body(up.flipped(), "S-", label)
        self.reorient(A, "D-", label)

    def pitch(self, revolutions: float, *, label: str = "pitch") -> None:
        """Turn all disks together by `revolutions` turns (s' = 0): a pure rotation about x2."""
        revolutions = Pitch(revolutions).revolutions  # the rule is Pitch's
        theta = self.shape[1:]
        # Equal angles reachable with rates summing to zero: (sum th + m pi) / 4; take the nearest.
        candidates = [
            reorientation(theta, np.full(4, (theta.sum() + m * math.pi) / 4), self.nu_disk) for m in range(-4, 5)
        ]
        self.disks(min(candidates, key=lambda sig: sig.duration), "park", label)
        delta = 2 * math.pi * revolutions
        shape1 = self.shape.copy()
        shape1[1:] += delta
        self._append(abs(delta) / self.nu_disk, shape1, "pitch", label)

    # --- planning ----------------------------------------------------------------------------------
    def stroke_effect(self, name: str, stroke: float, *, theta0=None, reverse=False) -> float:
        """What one cycle of a stroked maneuver does along its axis (catalog.Maneuver.axis), from the twist
        kernel."""
        A, B = _configurations(self.sw, name, theta0)
        if reverse:
            A, B = B, A
        # While s runs over [0, stroke] at rate +-nu_s the twist is nu_s xi(config, s, +-1), so the change
        # is the integral over s of xi(config, s, +-1): the same for any nu_s.
        axis = catalog.MANEUVERS[name].axis
        s = 0.5 * stroke * (_GL_X + 1.0)
        total = 0.0
        for config, rate in ((A, 1.0), (B, -1.0)):
            shapes = np.column_stack([s, np.tile(config, (s.size, 1))])
            rates = np.zeros((s.size, 5))
            rates[:, 0] = rate
            twist = resistance.body_twist(self.sw, shapes, rates)
            total += 0.5 * stroke * float(_GL_W @ twist[:, axis])
        return total

    def _strokes_for(self, name: str, amount: float, *, theta0=None) -> list[tuple[float, bool]]:
        """Cycles (stroke, reverse) that move `amount` along the maneuver's axis: full strokes, then one
        shorter one found by bisection on the (monotone) effect of a stroke."""
        reverse = amount < 0
        amount = abs(amount)
        full = abs(self.stroke_effect(name, self.stroke_max, theta0=theta0, reverse=reverse))
        n_full = int(amount // full)
        rest = amount - n_full * full
        cycles = [(self.stroke_max, reverse)] * n_full
        if rest > 1e-12 * max(1.0, full):
            lo, hi = 0.0, self.stroke_max
            for _ in range(60):
                mid = 0.5 * (lo + hi)
                if abs(self.stroke_effect(name, mid, theta0=theta0, reverse=reverse)) < rest:
                    lo = mid
                else:
                    hi = mid
            cycles.append((0.5 * (lo + hi), reverse))
        return cycles

    def rotate(self, name: str, angle: float, label: str) -> None:
        """Turn by `angle` about the maneuver's body axis (roll: x1, yaw: x3)."""
        for stroke, reverse in self._strokes_for(name, angle):
            self.cycle(name, stroke, reverse=reverse, label=label)

    def advance(self, distance: float, label: str) -> None:
        """Swim `distance` along body x1 by direct strokes."""
        for stroke, reverse in self._strokes_for("direct", distance):
            self.cycle("direct", stroke, reverse=reverse, label=label)

    def point(self, direction: np.ndarray, label: str) -> None:
        """Turn so that body x1 points along `direction` (world): roll it into the x1-x2 plane, then yaw."""
        d = lie.quat_to_matrix(self.quaternion).T @ direction  # body components
        if math.hypot(d[1], d[2]) > 1e-12 * np.linalg.norm(d):
            phi = math.atan2(d[2], d[1])  # rolling by phi brings d into the x1-x2 plane
            if abs(phi) > HALF_PI:
                phi -= math.copysign(math.pi, phi)
            self.rotate("roll", phi, f"{label}: roll")
            d = lie.quat_to_matrix(self.quaternion).T @ direction
        psi = math.atan2(d[1], d[0])
        if abs(psi) > 1e-12:
            self.rotate("yaw", psi, f"{label}: yaw")

    def go_to(self, target, *, tolerance: float, heading=None, label: str) -> None:
        """Turn towards target, stroke to it, optionally turn to a final heading; records a Waypoint."""
        target = np.asarray(target, dtype=float)
        offset = target - self.position
        distance = float(np.linalg.norm(offset))
        if distance > tolerance * 1e-6:
            self.point(offset / distance, label)
            forward = lie.quat_to_matrix(self.quaternion)[:, 0]
            self.advance(float(forward @ (target - self.position)), f"{label}: direct")
        if heading is not None:
            self.point(np.asarray(heading, dtype=float) / np.linalg.norm(heading), f"{label}: heading")
        self.waypoints.append(Waypoint(tuple(target), self.t, tuple(self.position), tolerance))

    def program(self) -> ManeuverProgram:
        if not self.phases:
            raise PlanError("the program has no phases")
        times = [self.phases[0].t0] + [p.t1 for p in self.phases]
        shapes = [self.phases[0].shape0] + [p.shape1 for p in self.phases]
        stroke = max(self._strokes, default=1.0)
        return ManeuverProgram(
            tuple(times),
            tuple(map(tuple, shapes)),
            unit=2 * stroke / self.nu_s,
            phases=tuple(self.phases),
            waypoints=tuple(self.waypoints),
        )


def waypoint_errors(program: ManeuverProgram, t: np.ndarray, position: np.ndarray) -> dict[str, np.ndarray]:
    """Where a trajectory (t, position) was at each waypoint's planned time, and how far off it was
    (waypoints planned after the trajectory's end are left out)."""
    within = [w for w in program.waypoints if w.time <= t[-1] * (1 + 1e-12)]
    if not within:
        return {}
    times = np.array([w.time for w in within])
    targets = np.array([w.target for w in within])
    reached = np.column_stack([np.interp(times, t, position[:, k]) for k in range(3)])
    return {
        "waypoints": targets,
        "waypoint_times": times,
        "waypoint_reached": reached,
        "waypoint_error": np.linalg.norm(reached - targets, axis=1),
        "waypoint_tolerance": np.array([w.tolerance for w in within]),
    }


def phase_index(program: ManeuverProgram, t: np.ndarray) -> np.ndarray:
    """Index into program.phases of the phase running at each time (-1 outside all phases)."""
    starts = np.array([p.t0 for p in program.phases])
    ends = np.array([p.t1 for p in program.phases])
    idx = np.searchsorted(starts, t, side="right") - 1
    inside = (idx >= 0) & (t < ends[np.clip(idx, 0, None)] + 1e-12)
    return np.where(inside, idx, -1)


def _integrate_phase(sw: Swimmer, phase: Phase, position, quaternion):
    prog = PiecewiseLinear((phase.t0, phase.t1), (phase.shape0, phase.shape1))
    traj = analytic.integrate(
        sw,
        prog,
        np.array([phase.t0, phase.t1]),
        position=position,
        quaternion=quaternion,
        settings=analytic.Settings(steps_per_period=64),
    )
    return traj.position[-1], traj.quaternion[-1]


def build(
    sw: Swimmer, steps: Sequence, *, nu_s: float, nu_disk: float, position=(0, 0, 0), quaternion=(1, 0, 0, 0)
) -> ManeuverProgram:
    """A ManeuverProgram from a program's steps: Stroked, Pitch or Waypoints, or the scenario's mappings
    of them ({maneuver: direct|transverse|yaw|roll, stroke[, cycles, theta0, reverse]}, {maneuver: pitch,
    revolutions}, {waypoints: [[x, y, z], ...][, tolerance, heading, stroke]}).

    Raises ParameterError naming the key within the program (``nu_s``, ``steps[2].stroke``) for a value
    out of range, and PlanError for a plan that cannot be made."""
    if not isinstance(steps, (list, tuple)) or not steps:
        raise ParameterError(
            "steps",
            f"expected a non-empty list of steps, each a mapping with maneuver: {', '.join(MANEUVERS)}, "
            "or waypoints: [[x, y, z], ...]",
        )
    made = []
    for i, item in enumerate(steps):
        try:
            step = make_step(item)
            if getattr(step, "stroke", None) is not None:
                sw.check_stroke("stroke", 0.0, step.stroke)
            if isinstance(step, Waypoints):
                reach = MAX_REACH * max(sw.l, sw.b)
                for k, point in enumerate(step.waypoints):
                    far = np.abs(np.array(point) - np.asarray(position, dtype=float)).max()  # no overflow
                    if not far <= reach:
                        raise ParameterError(
                            f"waypoints[{k}]",
                            f"{far:.3g} from the start; at most {reach:.3g} ({MAX_REACH:g} x max(l, b)): "
                            "plan a shorter path",
                        )
        except ParameterError as err:
            raise err.under(f"steps[{i}]") from None
        made.append(step)
    planner = Planner(sw, nu_s=nu_s, nu_disk=nu_disk, position=position, quaternion=quaternion)
    for i, step in enumerate(made):
        planner.step = i
        if isinstance(step, Waypoints):
            if step.stroke is not None:
                planner.stroke_max = step.stroke
            for k, target in enumerate(step.waypoints):
                last = k == len(step.waypoints) - 1
                planner.go_to(
                    target, tolerance=step.tolerance, heading=step.heading if last else None, label=f"waypoint {k + 1}"
                )
        elif isinstance(step, Pitch):
            planner.pitch(step.revolutions)
        else:
            for _ in range(step.cycles):
                planner.cycle(step.maneuver, step.stroke, theta0=step.theta0, reverse=step.reverse)
    return planner.program()


__all__ = [
    "BodySignal",
    "DiskSignal",
    "ManeuverProgram",
    "Phase",
    "Pitch",
    "Planner",
    "Step",
    "Stroked",
    "Waypoint",
    "Waypoints",
    "build",
    "make_step",
    "phase_index",
    "reorientation",
    "waypoint_errors",
]
