"""The closed-loop planner as a policy for the discrete environments: the baseline that learned
controllers have to beat.

After every primitive it looks at the measured pose (whatever the backend and the fluid did) and plans
again: of all pairs of primitives it takes the one whose predicted result comes nearest its target
(the distance, plus the target's part along body x2, which only turns can take away), and plays the
first. The predictions are each primitive's effect measured once, from rest, with the paper's
model (a body-frame displacement and rotation): wherever the real fluid or MuJoCo's numerics make a cycle
differ, the next measurement corrects it. Near walls it refuses the pairs whose predicted disks (at either
end of a stroke) come within ``clearance`` of a wall.

Targets: PointToPoint and NearWall, their goal; PathFollowing, a point ``lookahead`` ahead along the curve
of the one nearest the swimmer (a carrot).
"""

from __future__ import annotations

import numpy as np

from .. import lie, runner
from . import core


def primitive_effects(swimmer, stroke: float = core.STROKE) -> tuple[np.ndarray, np.ndarray]:
    """Per discrete action, the displacement (body frame) and the rotation matrix (body) of one
    primitive from rest, in the paper's model."""
    env = core.PointToPointEnv(action="discrete", geometry=_geometry(swimmer), stroke=stroke)
    moves, turns = [], []
    for action in range(env.action_space.n):
        env.reset(seed=0)
        env.step(action)
        moves.append(env.position.copy())
        turns.append(lie.quat_to_matrix(env.quaternion))
    env.close()
    return np.array(moves), np.array(turns)


def _geometry(sw) -> dict:
    return {"a": sw.a, "b": sw.b, "l": sw.l, "mu": sw.mu, "stroke_min": sw.stroke_min, "stroke_max": sw.stroke_max}


class ClosedLoop:
    """policy(env) -> a discrete action, from the environment's measured pose (env.unwrapped's)."""

    def __init__(self, env, *, lookahead: float = 4.0, clearance: float = 1.0, predict: str = "paper"):
        """predict: "paper", the primitives' effects from rest in the paper's model; or "fluid", each first
        primitive simulated from the measured pose in the environment's own fluid and walls (the analytic
        solver: near a wall, with the wall's hydrodynamics and its contact), ten runs a decision."""
        if predict not in ("paper", "fluid"):
            raise ValueError(f"predict must be paper or fluid, got {predict!r}")
        base = env.unwrapped
        self.moves, self.turns = primitive_effects(base.swimmer, base.stroke)
        self.lookahead, self.clearance, self.predict = lookahead, clearance, predict
        self.stepper = (
            runner.session("analytic", base.swimmer, base.fluid_model, base.scene, piece=core.STEP)
            if predict == "fluid"
            else None
        )
        n = len(self.moves)
        self.pairs = np.array([(a, b) for a in range(n) for b in range(n)])

    def target(self, base) -> np.ndarray:
        if isinstance(base, core.PathFollowingEnv):
            arc, _ = base.closest()
            k = int(np.searchsorted(base.arc, min(arc + self.lookahead, base.arc[-1])))
            return base.curve[min(k, len(base.curve) - 1)]
        return base.goal

    def _simulated(self, base) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each primitive run from the measured pose and shape in the environment's fluid: (positions
        (n, 3), attitudes (n, 3, 3), whether it would reach a wall)."""
        n = len(self.moves)
        positions, turns, blocked = np.empty((n, 3)), np.empty((n, 3, 3)), np.zeros(n, dtype=bool)
        for action in range(n):
            program, duration = base.primitive_program(action, commit=False)
            self.stepper.reset(base.position, base.quaternion, base.shape)
            x, q, _, contact = self.stepper.advance(program, base.time, base.time + duration)
            positions[action], turns[action], blocked[action] = x, lie.quat_to_matrix(q), contact
        return positions, turns, blocked

    @staticmethod
    def _cost(goal: np.ndarray, x: np.ndarray, R: np.ndarray) -> np.ndarray:
        """The distance to the goal plus its part along body x2, which no stroke can take away (the
        swimmer translates along x1 and x3 only): turns that bring the goal into reach score too."""
        offset = goal - x
        sideways = np.abs(np.einsum("mi,mi->m", R[:, :, 1], offset))
        return np.linalg.norm(offset, axis=1) + sideways

    @staticmethod
    def _gap(base, x: np.ndarray, R: np.ndarray) -> np.ndarray:
        """(M,) the least distance, less the disk radius, from the disks (at either end of a stroke) to
        the walls, for poses (x (M, 3), R (M, 3, 3))."""
        points = x[:, None, :] + np.einsum("mij,kj->mki", R, _corners(base.swimmer, base.stroke))  # (M, 8, 3)
        walls = np.atleast_2d(base.walls)
        distance = points @ walls[:, :3].T - walls[:, 3]  # (M, 8, walls)
        return distance.min(axis=(1, 2)) - base.swimmer.a

    def __call__(self, env) -> int:
        base = env.unwrapped
        R = lie.quat_to_matrix(base.quaternion)
        x, goal = base.position, self.target(base)
        a, b = self.pairs[:, 0], self.pairs[:, 1]
        # predicted poses after the first and the second primitive (world frame)
        if self.predict == "fluid":
            first, turned, blocked = self._simulated(base)
            x1, R1 = first[a], turned[a]
        else:
            x1 = x + self.moves[a] @ R.T
            R1 = R @ self.turns[a]
            blocked = np.zeros(len(self.moves), dtype=bool)
        x2 = x1 + np.einsum("nij,nj->ni", R1, self.moves[b])
        R2 = R1 @ self.turns[b]
        cost = np.minimum(self._cost(goal, x1, R1), self._cost(goal, x2, R2))
        cost = np.where(blocked[a], np.inf, cost)
        if base.walls is not None:
            gaps = np.minimum(self._gap(base, x1, R1), self._gap(base, x2, R2))
            cost = np.where(gaps < self.clearance, np.inf, cost)
        if not np.isfinite(cost).any():
            return int(self.pairs[np.argmax(gaps)][0])  # every pair comes too near: the farthest from the walls
        return int(self.pairs[np.argmin(cost)][0])


def _corners(sw, stroke: float = core.STROKE) -> np.ndarray:
    """The disk centres at the ends of a stroke, body frame (8, 3): the extent a cycle reaches."""
    far = sw.l + stroke
    return np.array([(x, y, 0.0) for x in (sw.l, -sw.l, far, -far) for y in (sw.b, -sw.b)])


def episode(env, policy, seed: int) -> dict:
    """One episode of ``policy`` from env.reset(seed): success, return, steps, contacts."""
    env.reset(seed=seed)
    total, steps, contacts = 0.0, 0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(policy(env))
        total += reward
        steps += 1
        contacts += bool(info["contact"])
        if terminated or truncated:
            return {"success": bool(terminated), "return": total, "steps": steps, "contacts": contacts}


def follow(
    waypoints,
    *,
    tolerance=0.5,
    backend: str = "analytic",
    fluid: str = "free_space",
    stroke: float = 1.0,
    max_steps: int = 400,
    position=(0.0, 0.0, 0.0),
    quaternion=(1.0, 0.0, 0.0, 0.0),
    geometry: dict | None = None,
    walls=None,
    predict: str = "paper",
    clearance: float = 1.0,
) -> dict:
    """Closed-loop waypoint following: each waypoint in turn is the goal of the closed-loop planner,
    replanning after every cycle from the measured pose, until the swimmer is within ``tolerance`` (one
    for all, or one per waypoint) of it; ``stroke``: the primitives' stroke, small enough that their moves
    resolve the tolerance. Returns the errors at each waypoint, the cycles each took, and the trajectory
    (a sample after every cycle)."""
    from ..trajectory import Trajectory

    targets = np.atleast_2d(np.asarray(waypoints, float))
    tolerances = np.broadcast_to(np.asarray(tolerance, float), (len(targets),))
    env = core.PointToPointEnv(
        action="discrete", backend=backend, fluid=fluid, stroke=stroke, geometry=geometry, walls=walls
    )
    env.reset(seed=0, options={"position": position, "quaternion": quaternion})
    planner = ClosedLoop(env, predict=predict, clearance=clearance)
    errors, cycles = [], []
    samples = [(env.time, env.position.copy(), env.quaternion.copy(), env.shape.copy())]
    contacts = 0
    try:
        for target, tol in zip(targets, tolerances, strict=True):
            env.set_goal(target, float(tol))
            count = 0
            while count < max_steps and np.linalg.norm(target - env.position) > tol:
                *_, info = env.step(planner(env))
                samples.append((env.time, env.position.copy(), env.quaternion.copy(), env.shape.copy()))
                contacts += bool(info["contact"])
                count += 1
            errors.append(float(np.linalg.norm(target - env.position)))
            cycles.append(count)
    finally:
        env.close()
    t, x, q, shape = (np.array(column) for column in zip(*samples, strict=True))
    traj = Trajectory(t, x, q, shape)
    return {
        "errors": np.array(errors),
        "cycles": np.array(cycles),
        "path": x,
        "trajectory": traj,
        "contacts": contacts,
    }
