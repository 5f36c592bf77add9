"""Pulsed control signals (paper section III): S and D signals, the maneuvers built from them, and a
path planner that turns the swimmer and strokes it through 3D waypoints.

Signals. A body-link pulse S = (s_i, nu_s, s_f) moves s from s_i to s_f at rate nu_s; a disk table
D = (th_i; nu; th_f) moves each disk from th_i to th_f at rate nu_n; S- and D- swap the end states and
flip the rates. A maneuver cycle is the 4-tuple S+ -> D+ -> S- -> D-: the body link strokes at disk
configuration A, the disks turn to configuration B, the body link returns at B, the disks turn back.

Re-orientations. The disk angles are tracked continuously, never modulo pi. A D signal goes to the
target configuration modulo pi (K_n depends on 2 th only: the paper's signal tables list angles modulo pi), choosing
for each disk the turning direction so that the disk rates sum to zero: with s' = 0 the only forcing is
then G sum(th_n') e2 = 0, and the re-orientation makes no rigid-body motion at all.

The planner uses the analytic solver's own twist (resistance.body_twist) to know what each stroke does,
so it has no closed forms of its own and works for any geometry.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from . import catalog, checks, compat
from .checks import ParameterError
from .programs import PiecewiseLinear

HALF_PI = 0.5 * math.pi


class PlanError(ValueError):
    """A program of maneuvers that cannot be planned as asked (a signal that does not fit the shape it
    starts from, a configuration off the paper's invariant, no phases): the scenario's program.steps."""


#: The maneuvers' names (catalog.MANEUVERS has what each one is and does).
MANEUVERS = tuple(catalog.MANEUVERS)


#: How far a waypoint may lie from the start, in units of max(l, b): a guard before planning, so that a
#: typo cannot plan a path that never ends.
MAX_REACH = 1e4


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


#: The planner's names, which lived here, kept for one release (with a DeprecationWarning).
__getattr__ = compat.moved(
    __name__, dict.fromkeys(("Planner", "build", "phase_index", "waypoint_errors"), "quadroar_mj.planner")
)
