"""The README says what the code does: its commands, its CI line and its fluid-extension example."""

import re
from pathlib import Path

import numpy as np

from quadroar_mj import analytic, lie
from quadroar_mj import mujoco_backend as mb
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def test_ci_runs_the_readme_test_command_word_for_word():
    quickstart = README.split("## Quickstart", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    commands = [line.strip() for line in quickstart.strip().splitlines()]
    assert len(commands) == 2
    assert commands[1] in (ROOT / ".ci" / "run").read_text()


def test_fluid_extension_example_runs():
    block = next(b for b in re.findall(r"```python\n(.*?)```", README, re.S) if "class WallDamped" in b)
    namespace = {}
    exec(block, namespace)
    fluid = namespace["WallDamped"](1.0)
    assert fluid.pose_dependent
    sw = Swimmer()
    prog = Continuous(omega=1.0, s0=1.0, nu=(0.5, 0.5, -0.5, -0.5))
    t = np.arange(3) * prog.period
    far = mb.integrate(sw, prog, t, fluid=fluid, drag="callback", position=(0, 0, 200.0))
    ref = analytic.integrate(sw, prog, t, position=(0, 0, 200.0))
    # 200 radii from the wall the correction is 0.5 %: close to free space, but not equal to it.
    assert np.abs(far.position - ref.position).max() < 0.02
    assert np.abs(far.position - ref.position).max() > 1e-6
    assert lie.rotation_angle(far.quaternion, ref.quaternion).max() < 1e-3
