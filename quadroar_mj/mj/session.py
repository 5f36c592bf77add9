"""A MuJoCo run advanced piece by piece by its caller, the program chosen as it goes (the environments)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
from mujoco import rollout

from .. import fluids
from .. import regime as settings
from ..programs import PiecewiseLinear, Program
from ..regime import DRAGS, MAX_STEPS, WALL_STEPS_PER_PERIOD  # noqa: F401 (part of this module's API)
from ..scene import Scene
from ..swimmer import Swimmer
from . import build, drag, overdamped
from .stepper import ContactLog, controls, initial_state, pose_and_shape, prepare, qpos_of, step_python, substeps
from .thermal import Langevin


class Session:
    """One MuJoCo run advanced piece by piece from its own state (velocities, servos and contacts carried
    from piece to piece), for callers that decide the program as it goes (the environments): built once,
    for pieces of `piece` time units of `steps` MuJoCo steps each (one run, no accuracy control)."""

    def __init__(
        self,
        sw: Swimmer,
        fluid: fluids.FluidModel,
        *,
        piece: float,
        steps: int,
        scene: Scene | None = None,
        thermal=None,
        external=None,
    ):
        probe = PiecewiseLinear((0.0, piece), ((0.0,) * 5, (0.0,) * 5), unit=2 * math.pi)
        regime = settings.Regime(steps_per_period=round(steps * probe.period / piece), extrapolate=False, tolerance=0.0)
        bounded = scene is not None and scene.has_walls
        # thermal noise near walls: the overdamped step, which drags the disks itself (mj.overdamped)
        near = overdamped.needs(fluid, sw, thermal)
        path = "none" if near else "plugin" if type(fluid).runs_natively(bounded) else "callback"
        self.prepared = prepare(
            sw, probe, np.array([0.0, piece]), regime=regime, fluid=fluid, drag=path, scene=scene if bounded else None
        )
        self.callback = drag.drag_callback(self.prepared.built, fluid)
        # thermal noise: Langevin forces every step (mj.thermal), stepped from Python
        forces = overdamped.Overdamped if near else Langevin
        brownian = thermal is not None or external is not None
        self.forces = forces(self.prepared.built, fluid, sw, thermal, external) if brownian else None
        self.python = self.prepared.built.drag == "callback" or self.forces is not None
        if self.callback is not None and not self.python:
            self.callback.__enter__()
        m = self.prepared.built.model
        # a pose-dependent fluid re-matches the disks' inertia in the model every step: each reset
        # starts from the inertia it was built with, and from a fresh MjData (no solver warm start)
        self.inertia = (m.body_mass.copy(), m.body_inertia.copy())

    def reset(self, position, quaternion, shape, seed: int | None = None) -> None:
        """Start again at rest at a pose and a shape (the noise, if any, from seed)."""
        if self.forces is not None and seed is not None:
            self.forces.rng = np.random.default_rng(seed)
        m = self.prepared.built.model
        m.body_mass[:], m.body_inertia[:] = self.inertia
        self.data = mujoco.MjData(m)
        hold = PiecewiseLinear((0.0, 1.0), (tuple(shape), tuple(shape)), unit=2 * math.pi)
        self.state = initial_state(self.prepared.built, hold, 0.0, position, quaternion)

    def advance(self, program: Program, t0: float, t1: float):
        """Run the program over [t0, t1] from the state; returns (position, quaternion, shape, contact:
        whether the swimmer was within a wall's contact skin, where the wall pushes back)."""
        m = self.prepared.built.model
        t = np.array([t0, t1])
        subs = substeps(self.prepared, t)
        ctrl = controls(self.prepared, program, t, subs)
        n = int(subs.sum())
        build.set_timestep(self.prepared.built, (t1 - t0) / n)
        if self.python:
            states, sensors = step_python(
                m, self.data, self.state, ctrl, self.callback, rematch=self.prepared, forces=self.forces
            )
        else:
            states = np.empty((1, n, self.state.size))
            sensors = np.empty((1, n, m.nsensordata))
            rollout.rollout([m], [self.data], self.state[None], ctrl[None], nstep=n, state=states, sensordata=sensors)
            states, sensors = states[0], sensors[0]
        self.state = states[-1].copy()
        position, quat, shape = (v[0] for v in pose_and_shape(self.prepared.built, qpos_of(m, self.state)[None]))
        contacts = ContactLog(m, 2)
        contact = False
        if contacts.adr is not None:
            contacts.record(0, sensors, np.array([n]))
            contact = bool(np.isfinite(contacts.gap[1]))
        return position, quat, shape, contact

    def close(self) -> None:
        if self.callback is not None and not self.python:
            self.callback.__exit__(None, None, None)
            self.callback = None
