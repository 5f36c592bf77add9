"""A scenario live in MuJoCo's interactive viewer (its passive mode): the program drives the servos, the
fluid model is the run's own (the engine plugin), and the swimmer moves at a pace you set.
Space pauses and resumes, the right arrow steps once while paused; the viewer's own controls (camera,
visualisation) work as usual. ``quadroar view SCENARIO``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import sys
import time
from collections.abc import Callable

import numpy as np

#: GLFW key codes the viewer passes to key_callback.
KEY_SPACE, KEY_RIGHT = 32, 262


class Live:
    """The scenario's MuJoCo model stepped one step at a time (one run at mujoco.steps_per_period, no
    extrapolation), its servos driven by the program at each step's time."""

    def __init__(self, scn):
        import mujoco

        from .backends import mujoco as mujoco_backend
        from .mj import stepper

        self.mujoco, self.stepper, self.scn = mujoco, stepper, scn
        regime = scn.mujoco.regime
        one_run = dataclasses.replace(regime, extrapolate=False, tolerance=0.0)
        self.t = scn.sample_times()
        self.run = mujoco_backend.prepare_one_run(scn, self.t, one_run)
        self.model = self.run.built.model
        self.data = mujoco.MjData(self.model)
        state = stepper.initial_state(self.run.built, scn.program, float(self.t[0]), scn.position, scn.quaternion)
        mujoco.mj_setState(self.model, self.data, state, stepper.STATE)
        self.dt = float(self.model.opt.timestep)
        self.paused, self.pending, self.credit = False, 0, 0.0

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def step(self) -> None:
        """One MuJoCo step under the program's servo controls for [time, time + dt]."""
        now = float(self.data.time)
        ctrl = self.stepper.controls(self.run, self.scn.program, np.array([now, now + self.dt]), np.array([1]))
        self.data.ctrl[:] = ctrl[0]
        if self.run.thermal is not None:  # thermal noise, an external force (mj.thermal, mj.overdamped)
            self.run.thermal.apply(self.model, self.data)
        self.mujoco.mj_step(self.model, self.data)

    def key(self, keycode: int) -> None:
        """Space: pause or resume; right arrow: one step (while paused)."""
        if keycode == KEY_SPACE:
            self.paused = not self.paused
        elif keycode == KEY_RIGHT and self.paused:
            self.pending += 1

    def due(self, elapsed: float, speed: float) -> int:
        """Steps to take after ``elapsed`` seconds of wall time at ``speed`` periods a second."""
        if self.paused:
            due, self.pending = self.pending, 0
            return due
        self.credit += max(0.0, elapsed) * speed * self.scn.program.period / self.dt  # steps owed, fractions kept
        due = int(self.credit)
        self.credit -= due
        return due


def has_display() -> bool:
    """Whether an interactive window can open: a display on Linux (X or Wayland), always elsewhere."""
    return not sys.platform.startswith("linux") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def view(scn, *, speed: float = 1.0, launch: Callable | None = None, frame_rate: float = 60.0) -> Live:
    """Show the scenario live in MuJoCo's passive viewer until its window is closed; at the scenario's end
    the swimmer holds its last pose. ``launch``: mujoco.viewer.launch_passive (or a stand-in with its
    interface, for tests). Returns the Live run (its data at the last step)."""
    from .mj import drag

    if not (speed > 0 and np.isfinite(speed)):
        raise ValueError(f"speed: expected a positive finite number of periods a second, got {speed!r}")
    live = Live(scn)
    if launch is None:
        import mujoco.viewer

        launch = mujoco.viewer.launch_passive
    callback = drag.drag_callback(live.run.built, live.run.fluid)
    with callback if callback is not None else contextlib.nullcontext():
        handle = launch(live.model, live.data, key_callback=live.key)
        try:
            last = time.perf_counter()
            while handle.is_running():
                now = time.perf_counter()
                with handle.lock():
                    for _ in range(live.due(now - last, speed)):
                        if live.data.time + 0.5 * live.dt >= live.end:
                            break
                        live.step()
                handle.sync()
                last = now
                time.sleep(1.0 / frame_rate)
        finally:
            handle.close()
    return live
