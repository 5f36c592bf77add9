"""The MuJoCo engine's old entry module, kept for one release: its names now live in ``stepper`` (one
run at one step), ``accuracy`` (runs at halved steps to a tolerance) and ``session`` (a run advanced
piece by piece); ``simulate`` (a Scenario in MuJoCo) is the MuJoCo backend's
(``quadroar_mj.backends.mujoco.simulate``)."""

from __future__ import annotations

from .. import compat
from ..regime import DRAGS, MAX_STEPS, WALL_STEPS_PER_PERIOD
from .accuracy import integrate, report
from .session import Session
from .stepper import SERVO_SHAPE, Run, prepare, run_trajectory, stepping, substeps

__all__ = [
    "DRAGS",
    "MAX_STEPS",
    "SERVO_SHAPE",
    "WALL_STEPS_PER_PERIOD",
    "Run",
    "Session",
    "integrate",
    "prepare",
    "report",
    "run_trajectory",
    "stepping",
    "substeps",
]


__getattr__ = compat.moved(__name__, {"simulate": "quadroar_mj.backends.mujoco"})
