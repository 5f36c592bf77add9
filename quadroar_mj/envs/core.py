"""Gymnasium environments of the Quadroar: navigation to a goal, path following, navigation near a wall.

One environment step is one eighth of a body-link period (``STEP``) with the continuous action space, or
one cycle of a maneuver primitive with the discrete one. The physics is a backend's, through the runner
(``runner.session``): the analytic solver (default; any fluid model; no contact: a step that would cross a
wall is undone and penalised) or MuJoCo (contact, the scene's walls), both from the pose and shape the step
starts at.

Actions
  continuous ``Box(-1, 1, (5,))``: the shape's rates, ds/dt = a_0 RATE_S and dth_n/dt = a_n RATE_DISK (per
  unit omega), held over the step; the stroke stays within the geometry's limits (the rate is cut there).
  discrete ``Discrete(10)``: one cycle of direct, transverse, yaw, roll (stroke ``stroke``, default 2) or a half pitch
  revolution, each in either sense (action 2k: maneuver k forwards, 2k + 1: reversed); the swimmer is
  parked between primitives.

Observation ``Box(19,)``, in the body frame: the goal relative to X_c (3), the attitude quaternion (4, w
first, body to world), s (1), sin and cos of the four disk angles (8), the goal heading (3; zeros if the
task has none).

Rewards (per step; L = max(l, b))
  PointToPoint: (d_before - d_after) / L - 0.01, + 10 on reaching the goal (distance <= tolerance and, if a
  heading is asked, body x1 within 30 degrees of it), which ends the episode.
  PathFollowing: (arc length gained along the curve) / L - 0.1 (distance to the curve) / L; the episode
  ends at the curve's end.
  NearWall: as PointToPoint, goal along the wall X1 = 15, - 1 for each step in contact with it (MuJoCo:
  the swimmer within the contact skin at some substep, where the wall pushes back; analytic: a step that
  would cross the wall, undone).
Episodes are cut (truncated) after ``max_episode_steps`` (MAX_EPISODE_STEPS by default) by Gymnasium's
TimeLimit, which ``gymnasium.make`` puts around the environment; an environment made directly runs on.
"""

from __future__ import annotations

import abc
import copy
import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .. import brownian, catalog, fluids, lie, maneuvers, planner, runner, scene
from ..programs import PiecewiseLinear
from ..swimmer import Swimmer
from . import task

#: One continuous step: an eighth of the body-link period 2 pi (omega = 1).
STEP = 2 * math.pi / 8
#: The largest body-link speed and disk rate of the continuous actions.
RATE_S, RATE_DISK = 1.0, 1.0
#: The stroke of the discrete primitives, the speeds of their strokes and turns.
STROKE, NU_S, NU_DISK = 2.0, 1.0, 1.0
PRIMITIVES = tuple(catalog.MANEUVERS)
#: MuJoCo steps in one continuous step (32 a period).
STEPS_PER_STEP = 4
#: Steps an episode lasts at most (Gymnasium's max_episode_steps: its TimeLimit truncates it).
MAX_EPISODE_STEPS = 400


def _walls(rows) -> tuple:
    """Scene walls from rows (n, offset): a point on each plane and its normal."""
    out = []
    for row in np.atleast_2d(rows):
        n = np.asarray(row[:3], float) / np.linalg.norm(row[:3])
        out.append(scene.Wall(tuple(n * row[3]), tuple(n)))
    return tuple(out)


class QuadroarEnv(gym.Env, abc.ABC):
    """What the three tasks share: the stepper, the action and observation spaces, rendering."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 8}

    def __init__(
        self,
        *,
        backend: str = "analytic",
        fluid: str = "free_space",
        action: str = "continuous",
        render_mode: str | None = None,
        geometry: dict | None = None,
        walls=None,
        stroke: float = STROKE,
        thermal: dict | None = None,
    ):
        if backend not in runner.BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(runner.BACKENDS)}, got {backend!r}")
        if action not in ("continuous", "discrete"):
            raise ValueError(f"action must be continuous or discrete, got {action!r}")
        if fluid not in fluids.MODELS:
            raise ValueError(f"fluid must be one of {', '.join(fluids.MODELS)}, got {fluid!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.swimmer = Swimmer(**(geometry or {}))
        self.length = max(self.swimmer.l, self.swimmer.b)
        self.walls = None if walls is None else np.atleast_2d(np.asarray(walls, float))
        self.scene = None if self.walls is None else scene.Scene("custom", _walls(self.walls))
        if fluid in fluids.BOUNDED and self.walls is None:
            raise ValueError(f"fluid {fluid} needs walls")
        # thermal noise ({"kT": ..., "seed": ...}, kT in the environment's units: a, mu, time 1 / omega): each
        # episode's noise from the reset's generator
        self.thermal = None if thermal is None else brownian.Thermal(**thermal)
        self.stepper = runner.session(
            backend, self.swimmer, fluid, self.scene, piece=STEP, steps=STEPS_PER_STEP, thermal=self.thermal
        )
        self.backend, self.fluid_model, self.action_kind = backend, fluid, action
        if not 0 < stroke <= self.swimmer.stroke_max:
            raise ValueError(
                f"stroke must be in (0, {self.swimmer.stroke_max:g}] (geometry.stroke_max), got {stroke!r}"
            )
        self.stroke = float(stroke)
        self.render_mode = render_mode
        if action == "continuous":
            self.action_space = spaces.Box(-1.0, 1.0, (5,), dtype=np.float32)
        else:
            self.action_space = spaces.Discrete(2 * len(PRIMITIVES))
        far = maneuvers.MAX_REACH * self.length  # farther goals are not planned
        low = np.concatenate([[-far] * 3, [-1.0] * 4, [self.swimmer.stroke_min], [-1.0] * 11])
        high = np.concatenate([[far] * 3, [1.0] * 4, [self.swimmer.stroke_max], [1.0] * 11])
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self._replay = None

    # -- the task (subclasses) -------------------------------------------------------------------
    @abc.abstractmethod
    def _new_task(self, rng: np.random.Generator) -> None:
        """Set the episode's goal (and heading, curve) from the reset's generator."""

    @abc.abstractmethod
    def _reward(self, before: np.ndarray, after: np.ndarray) -> tuple[float, bool]:
        """(reward, terminated) of a step that took X_c from before to after."""

    def _start(self, rng) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])

    # -- the Gymnasium API -----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """options: {"position": [x, y, z], "quaternion": [w, x, y, z]} to start from a pose of one's own
        (the task's start otherwise; the goal is drawn from it as usual)."""
        super().reset(seed=seed)
        position, quaternion = self._start(self.np_random)
        options = options or {}
        unknown = set(options) - {"position", "quaternion"}
        if unknown:
            raise ValueError(f"reset options: unknown {sorted(unknown)}; expected position, quaternion")
        if "position" in options:
            position = np.array(options["position"], dtype=float).reshape(3)
        if "quaternion" in options:  # a unit quaternion, scalar first, body to world (as given)
            quaternion = np.array(options["quaternion"], dtype=float).reshape(4)
        self.shape = np.zeros(5)
        self.position, self.quaternion = position, quaternion
        self.time, self.steps = 0.0, 0
        self.heading = None
        self.planner = planner.Planner(self.swimmer, nu_s=NU_S, nu_disk=NU_DISK, track=False)
        self._new_task(self.np_random)
        noise = int(self.np_random.integers(2**63)) if self.thermal is not None else None
        self.stepper.reset(self.position, self.quaternion, self.shape, seed=noise)
        self.path = [self.position.copy()]
        return self._observation(), self._info(contact=False)

    def step(self, action):
        if self.action_kind == "continuous":
            program, duration = self._rates_program(np.asarray(action, dtype=float))
        else:
            program, duration = self.primitive_program(int(action))
        before = self.position.copy()
        x, q, shape, contact = self.stepper.advance(program, self.time, self.time + duration)
        self.position, self.quaternion, self.shape = np.asarray(x), np.asarray(q), np.asarray(shape)
        self.time += duration
        self.steps += 1
        self.path.append(self.position.copy())
        reward, terminated = self._reward(before, self.position)
        if contact:
            reward -= self.contact_penalty
        return self._observation(), float(reward), bool(terminated), False, self._info(contact=contact)

    contact_penalty = 0.0

    def _rates_program(self, action: np.ndarray):
        end = task.end_shape(self.shape, action, self.swimmer, RATE_S, RATE_DISK, STEP)
        program = PiecewiseLinear((self.time, self.time + STEP), (tuple(self.shape), tuple(end)), unit=2 * math.pi)
        return program, STEP

    def primitive_program(self, action: int, *, commit: bool = True):
        """One primitive's shape path from the current shape, planned by the maneuver planner (which parks
        the disks in the maneuver's configuration first, from wherever they are): (program, duration).
        commit=False plans it on a copy of the planner, leaving the episode's plan as it was (what a
        policy that looks ahead wants)."""
        if not self.action_space.contains(action):
            raise ValueError(f"action must be in 0..{self.action_space.n - 1}, got {action!r}")
        name, reverse = PRIMITIVES[action // 2], bool(action % 2)
        plan = self.planner if commit else copy.deepcopy(self.planner)
        first = len(plan.phases)
        if name == "pitch":
            plan.pitch(-0.5 if reverse else 0.5)
        else:
            plan.cycle(name, self.stroke, reverse=reverse)  # transverse and roll at their optimum
        phases = plan.phases[first:]
        times = (*(p.t0 for p in phases), phases[-1].t1)
        shapes = (*(p.shape0 for p in phases), phases[-1].shape1)
        return PiecewiseLinear(times, shapes, unit=2 * math.pi), phases[-1].t1 - self.time

    def _observation(self) -> np.ndarray:
        return task.observation(self.goal, self.position, self.quaternion, self.shape, self.heading)

    def _info(self, contact: bool) -> dict:
        return {
            "position": self.position.copy(),
            "quaternion": self.quaternion.copy(),
            "distance": float(task.norm(self.goal - self.position)),
            "time": self.time,
            "contact": contact,
        }

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .. import rendering
        from ..trajectory import Trajectory

        rendering.ensure_gl()
        path = np.array(self.path)
        traj = Trajectory(
            np.arange(len(path), dtype=float),
            path,
            np.tile(self.quaternion, (len(path), 1)),
            np.tile(self.shape, (len(path), 1)),
        )
        if self._replay is None:
            walls = scene.Scene("custom", _walls(self.walls)) if self.walls is not None else scene.FREE
            self._replay = rendering.Replay(self.swimmer, traj, camera="track", scene=walls)
        self._replay.traj = traj
        return self._replay.frame(len(path) - 1)

    def close(self):
        if self._replay is not None:
            self._replay.close()
            self._replay = None
        self.stepper.close()


class PointToPointEnv(QuadroarEnv):
    """Reach a goal in 3D (optionally with a heading of body x1)."""

    def __init__(self, *, goal_distance=(5.0, 15.0), tolerance: float = 1.0, heading: bool = False, **kw):
        super().__init__(**kw)
        self.goal_distance, self.tolerance, self.with_heading = goal_distance, tolerance, heading

    def _new_task(self, rng):
        self.goal = task.draw_goal(rng, self.position, self.goal_distance)
        if self.with_heading:
            h = rng.normal(size=3)
            self.heading = h / np.linalg.norm(h)

    def _reached(self) -> bool:
        if task.norm(self.goal - self.position) > self.tolerance:
            return False
        if self.heading is None:
            return True
        x1 = lie.quat_to_matrix(self.quaternion)[:, 0]
        return float(x1 @ self.heading) >= math.cos(task.HEADING_TOLERANCE)

    def set_goal(self, goal, tolerance: float | None = None) -> None:
        """A new goal (world), and tolerance, mid-episode: the closed-loop waypoint follower's next point."""
        self.goal = np.array(goal, dtype=float).reshape(3)
        if tolerance is not None:
            self.tolerance = float(tolerance)

    def _reward(self, before, after):
        reached = self._reached()
        return task.goal_reward(self.goal, before, after, self.length, reached), reached


class PathFollowingEnv(QuadroarEnv):
    """Stay on a 3D curve and make progress along it: a helix along X1 from the start, turned about X1 by
    a random angle each episode."""

    def __init__(self, *, radius: float = 10.0, pitch: float = 20.0, turns: float = 1.0, **kw):
        super().__init__(**kw)
        s = np.linspace(0.0, 2 * math.pi * turns, 400)
        self.helix = np.column_stack([pitch * s / (2 * math.pi), radius * (np.cos(s) - 1.0), radius * np.sin(s)])
        seg = np.linalg.norm(np.diff(self.helix, axis=0), axis=1)
        self.arc = np.concatenate([[0.0], np.cumsum(seg)])

    def _new_task(self, rng):
        # the helix from the start, turned about X1 by a random angle (its axis stays the start heading)
        angle = rng.uniform(0.0, 2 * math.pi)
        turn = lie.quat_to_matrix([math.cos(angle / 2), math.sin(angle / 2), 0.0, 0.0])
        self.curve = self.position + self.helix @ turn.T
        self.goal = self.curve[-1].copy()
        self.progress = self.closest()[0]

    def closest(self) -> tuple[float, float]:
        d = np.linalg.norm(self.curve - self.position, axis=1)
        k = int(np.argmin(d))
        return float(self.arc[k]), float(d[k])

    def _reward(self, before, after):
        arc, distance = self.closest()
        gained = arc - self.progress
        self.progress = max(self.progress, arc)
        done = self.arc[-1] - arc < 1.0 and distance < 2.0
        return (gained - task.CURVE_WEIGHT * distance) / self.length, done


class NearWallEnv(PointToPointEnv):
    """Reach a goal along the no-slip wall X1 = 15 (fluid on X1 < 15), starting near it; contact allowed
    (MuJoCo) and penalised."""

    contact_penalty = 1.0

    def __init__(self, *, wall_gap=(2.0, 4.0), **kw):
        kw.setdefault("walls", [[-1.0, 0.0, 0.0, -15.0]])
        kw.setdefault("fluid", "disk_walls")
        super().__init__(**kw)
        self.wall_gap = wall_gap

    def _start(self, rng):
        # body x3 (the flat disks' normal) along the wall normal: the I-frame parallel to the wall
        reach = self.swimmer.a
        x = 15.0 - reach - rng.uniform(*self.wall_gap)
        return np.array([x, 0.0, 0.0]), lie.rpy_to_quat([0.0, math.pi / 2, 0.0])

    def _new_task(self, rng):
        angle = rng.uniform(0, 2 * math.pi)
        along = rng.uniform(*self.goal_distance)
        self.goal = self.position + along * np.array([0.0, math.cos(angle), math.sin(angle)])
