"""The maneuver planner: a program of maneuver steps (and waypoints, turned into maneuvers) built into a
ManeuverProgram, the swimmer turned and stroked through 3D waypoints.

The planner uses the analytic solver's own twist (resistance.body_twist) to know what each stroke does,
so it has no closed forms of its own and works for any geometry."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from . import analytic, catalog, checks, lie, resistance, warm
from .checks import ParameterError
from .maneuvers import (
    HALF_PI,
    MANEUVERS,
    MAX_REACH,
    BodySignal,
    DiskSignal,
    ManeuverProgram,
    Phase,
    Pitch,
    PlanError,
    Waypoint,
    Waypoints,
    make_step,
    reorientation,
)
from .programs import PiecewiseLinear
from .swimmer import Swimmer

#: The most cycles a program's maneuver steps may plan in all: a guard before planning (about 2 ms a
#: cycle, each phase followed with the analytic solver), so that a typo cannot plan for hours.
MAX_CYCLES = 20_000

#: Gauss-Legendre rule for the integral of a twist over a stroke (the integrands are smooth).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


def _configurations(sw: Swimmer, name: str, theta0: float | None) -> tuple[np.ndarray, np.ndarray]:
    """A stroked maneuver's configurations (A, B) at theta0, or at its default (catalog.Maneuver.theta0)."""
    maneuver = catalog.MANEUVERS[name]
    return maneuver.configurations(maneuver.theta0(sw, theta0))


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
        if duration <= 1e-12 * max(1.0, self.t):  # nothing to do: the shape is there to rounding, and the
            self.shape = np.asarray(shape1, dtype=float).copy()  # next signal starts where this one ends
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
    # a first run: the Magnus composition compiles in a helper while the first twists compile here
    warm.start(["magnus"], beside=resistance.quadroar_twists)
    made, cycles = [], 0
    for i, item in enumerate(steps):
        try:
            step = make_step(item)
            cycles += getattr(step, "cycles", 0)
            if cycles > MAX_CYCLES:
                raise ParameterError(
                    "cycles",
                    f"the program's steps plan {cycles} cycles up to here; at most {MAX_CYCLES} in all (planning "
                    "them takes about 2 ms each): plan fewer, or use a continuous program for long runs",
                )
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
