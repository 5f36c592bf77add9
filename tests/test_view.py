"""quadroar view: the scenario live in MuJoCo's passive viewer, driven by its program (tested through a
stand-in for the viewer's window: this machine has no display)."""

import contextlib

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import cli, viewing
from quadroar_mj.mj import stepper


class FakeViewer:
    """launch_passive's handle for `frames` frames; keys pressed at given frames through key_callback."""

    def __init__(self, frames, keys=None):
        self.frames, self.keys, self.synced, self.times = frames, dict(keys or {}), 0, []

    def __call__(self, model, data, *, key_callback=None):
        self.data, self.key_callback = data, key_callback
        return self

    def is_running(self):
        return self.synced < self.frames

    def lock(self):
        return contextlib.nullcontext()

    def sync(self):
        self.times.append(float(self.data.time))
        self.synced += 1
        if self.synced in self.keys:
            self.key_callback(self.keys[self.synced])

    def close(self):
        pass


def test_the_live_model_steps_as_the_mujoco_backend_runs():
    """The viewer's model, stepped under the program's servo controls with the run's drag, reaches the
    samples of half a period where the MuJoCo backend's run (one run, the same step) does, to round-off."""
    from quadroar_mj.mj import drag

    scn = qm.load("fig4_k2", overrides={"duration.periods": 1, "mujoco.extrapolate": False, "mujoco.tolerance": 0})
    live = viewing.Live(scn)
    t = live.t[:11]
    n = round((t[-1] - t[0]) / live.dt)
    with drag.drag_callback(live.run.built, live.run.fluid):
        for _ in range(n):
            live.step()
    reference = stepper.run_trajectory(live.run, scn.program, t, position=scn.position, quaternion=scn.quaternion)
    position, quaternion, _ = stepper.pose_and_shape(live.run.built, live.data.qpos[None].copy())
    assert np.abs(reference.position[-1]).max() > 1e-3
    np.testing.assert_allclose(position[0], reference.position[-1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(quaternion[0], reference.quaternion[-1], rtol=0, atol=1e-12)


def test_view_moves_the_swimmer_and_space_pauses_it():
    scn = qm.load("fig4_k2", overrides={"duration.periods": 5})
    fake = FakeViewer(frames=40, keys={10: viewing.KEY_SPACE, 20: viewing.KEY_RIGHT, 30: viewing.KEY_SPACE})
    live = viewing.view(scn, speed=20.0, launch=fake, frame_rate=1000.0)
    times = np.array(fake.times)
    assert times[9] > 0  # it ran
    paused = times[10:20]
    assert np.ptp(paused) == 0  # paused: no step
    assert times[20] - times[19] == pytest.approx(live.dt)  # the right arrow: one step
    assert times[-1] > times[30] or times[-1] >= live.end - live.dt  # resumed
    assert np.linalg.norm(live.data.qpos[:3]) > 0


def test_view_without_a_display_is_one_line(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(viewing.sys, "platform", "linux")
    assert cli.main(["view", "fig4_k2"]) == 2
    err = capsys.readouterr().err.strip()
    assert "needs a display" in err and "\n" not in err


def test_the_live_model_carries_thermal_noise_near_walls():
    """A thermal scenario near a wall (sediment) in the viewer: each step gets the run's own forces (here
    MuJoCo's overdamped step, which drags the disks itself), so the live swimmer follows the MuJoCo
    backend's run of the same seed."""
    scn = qm.load("sediment", overrides={"duration.periods": 1})
    live = viewing.Live(scn)
    t = live.t[:3]
    for _ in range(round((t[-1] - t[0]) / live.dt)):
        live.step()
    position, _, _ = stepper.pose_and_shape(live.run.built, live.data.qpos[None].copy())
    reference = qm.run(scn, backend="mujoco")
    moved = np.abs(reference.position[2] - reference.position[0]).max()
    assert moved > 1e-2
    np.testing.assert_allclose(position[0], reference.position[2], rtol=0, atol=1e-9 * moved)
