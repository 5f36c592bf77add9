"""Test setup: offscreen rendering through EGL unless the environment says otherwise, and no first-run
helper processes (quadroar_mj.warm).

MUJOCO_GL is read when mujoco first creates a GL context, so it is set before any test imports mujoco.
The helpers compile kernels beside a first run on a core it leaves idle; the suite's workers (-n 2)
already fill the cores, so helpers can only compete with them (the cold suite took 9:47 with them on,
8:53 when only the composition had one: two runs on a noisy machine). tests/test_warm.py turns them on
where it tests them; the subprocesses the tests start inherit the setting.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("QUADROAR_NO_WARM", "1")


import pytest  # noqa: E402


@pytest.fixture
def native_vs_python():
    """The largest difference between the native and the Python drag callbacks' passive forces over
    random joint velocities at one pose, relative to the forces: f(fluid, position, shape, scene=None,
    swimmer=None (the default Swimmer))."""
    import mujoco
    import numpy as np

    from quadroar_mj.mj import build, names
    from quadroar_mj.mj import drag as mjfluid
    from quadroar_mj.swimmer import Swimmer

    def compare(fluid, position, shape, scene=None, samples=4, swimmer=None):
        m = build.build(swimmer or Swimmer(), fluid, timestep=0.05, drag="native", scene=scene).model
        rng = np.random.default_rng(3)
        worst = 0.0
        for _ in range(samples):
            qvel = rng.normal(size=m.nv)
            forces = []
            for drag in (mjfluid.NativeDrag, mjfluid.PassiveDrag):
                d = mujoco.MjData(m)
                names.set_pose(m, d, position, [1, 0, 0, 0], shape)
                d.qvel[:] = qvel
                with drag(m, fluid):
                    mujoco.mj_forward(m, d)
                forces.append(d.qfrc_passive.copy())
            scale = np.abs(forces[1]).max()
            assert scale > 0
            worst = max(worst, np.abs(forces[0] - forces[1]).max() / scale)
        return worst

    return compare


@pytest.fixture
def reciprocal():
    """A reciprocal stroke (every shape variable a function of cos(wt) alone: it retraces its path, so the
    swimmer and the fluid come back every period), as a scenario with overrides: f(overrides=None)."""
    import quadroar_mj as qm

    text = """
program:
  kind: fourier
  omega: 1.0
  s: {mean: 1.0, cos: [-1.0]}
  theta: {mean: [0.3, -0.2, 0.5, 0.1], cos: [[0.4], [0.4], [-0.4], [-0.4]]}
duration: {periods: 1}
"""
    return lambda overrides=None: qm.loads(text, overrides or {})
