"""Test setup: offscreen rendering through EGL unless the environment says otherwise.

MUJOCO_GL is read when mujoco first creates a GL context, so it is set before any test imports mujoco.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
