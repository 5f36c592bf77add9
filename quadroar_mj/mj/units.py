"""MuJoCo at any scale: a run made in units of the disk radius, the viscosity and the stroke period / 2 pi,
and its results brought back to the scenario's units.

MuJoCo resolves masses, inertias and steps only near 1 (below about 1e-12 it takes an inertia for zero),
and the inertia matched to the drag goes as mu a^3 dt: in SI units at the micro scale (a = 1e-6 m,
water's 1e-3 Pa s, a stroke at 10 Hz) it is 1e-25, and the swimmer would not move. The motion of an
inertia-negligible swimmer scales exactly (lengths with a, times with the period, forces with
mu a^2 / time), and every setting of the MuJoCo run is either dimensionless or scaled with it (the matched
inertia, the servo gains, the contact margin in units of a, the step in units of the period), so the run
in natural units is the same run: results equal to round-off at any scale. The backend rescales free
scenes (scenes with walls keep the units of their model files: lengths near a).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..regime import Regime
from ..swimmer import Swimmer
from ..trajectory import Trajectory

#: How each extra array of a MuJoCo trajectory scales: a power of (length, time, viscosity); "tracking" is
#: the servo errors (two slides in length, four hinges in radians).
DIMENSIONS = {
    "timestep": (0, 1, 0),
    "wall_gap": (1, 0, 0),
    "step_error": (1, 0, 0),
    "disk_force": (2, -1, 1),
    "contact_force": (2, -1, 1),
    "disk_torque": (3, -1, 1),
    "power": (3, -2, 1),
    "stokes_number": (0, 0, 0),
    "mujoco_warnings": (0, 0, 0),
    "steps_per_period": (0, 0, 0),
    "attitude_step_error": (0, 0, 0),
    "error_estimate": (0, 0, 0),
    "phase": (0, 0, 0),
}
SLIDE_SERVOS = 2  # tracking_error's first columns: the body-link slides (lengths); then the hinges (rad)


@dataclasses.dataclass(frozen=True)
class Units:
    """The scenario's units in natural ones: a run's length, time and viscosity units."""

    length: float = 1.0
    time: float = 1.0
    viscosity: float = 1.0

    @classmethod
    def natural(cls, sw: Swimmer, period: float) -> Units:
        """The disk radius, the stroke period / 2 pi and the viscosity."""
        return cls(sw.a, period / (2 * math.pi), sw.mu)

    @property
    def identity(self) -> bool:
        return self.length == 1.0 and self.time == 1.0 and self.viscosity == 1.0

    def factor(self, dims: tuple[int, int, int]) -> float:
        """A quantity's unit: length^L time^T viscosity^M."""
        return self.length ** dims[0] * self.time ** dims[1] * self.viscosity ** dims[2]

    @property
    def mass(self) -> float:
        return self.viscosity * self.length * self.time

    def swimmer(self, sw: Swimmer) -> Swimmer:
        """The swimmer in natural units."""
        L = self.length

        def scaled(x):
            return None if x is None else x / L

        return dataclasses.replace(
            sw,
            a=sw.a / L,
            b=sw.b / L,
            l=sw.l / L,
            mu=sw.mu / self.viscosity,
            frame_radius=sw.frame_radius / L,
            stroke_min=scaled(sw.stroke_min),
            stroke_max=scaled(sw.stroke_max),
        )

    def regime(self, regime: Regime) -> Regime:
        """The MuJoCo settings in natural units (the light-inertia masses are masses)."""
        return dataclasses.replace(
            regime, disk_mass=regime.disk_mass / self.mass, frame_mass=regime.frame_mass / self.mass
        )

    def program(self, program) -> Rescaled:
        return Rescaled(program, self)

    def restore(self, traj: Trajectory) -> Trajectory:
        """A trajectory of the run in natural units, in the scenario's units."""
        shape = traj.shape.copy()
        shape[..., 0] *= self.length
        extra = {}
        for key, value in traj.extra.items():
            if key == "tracking_error":
                value = np.array(value, dtype=float, copy=True)
                value[..., :SLIDE_SERVOS] *= self.length
            elif key in DIMENSIONS:
                value = np.asarray(value) * self.factor(DIMENSIONS[key]) if any(DIMENSIONS[key]) else value
            else:
                raise KeyError(f"mj.units.DIMENSIONS does not say how {key!r} scales")
            extra[key] = value
        return dataclasses.replace(
            traj, t=traj.t * self.time, position=traj.position * self.length, shape=shape, extra=extra
        )


@dataclasses.dataclass(frozen=True)
class Rescaled:
    """A program in natural units: its shape (the stroke s in units of length) at times in units of
    time. Any program (programs.Program) is wrapped the same way."""

    inner: object
    units: Units

    @property
    def period(self) -> float:
        return self.inner.period / self.units.time

    def shape(self, t):
        u = self.units
        shape, rates = self.inner.shape(np.asarray(t, dtype=float) * u.time)
        shape, rates = np.array(shape, dtype=float, copy=True), np.array(rates, dtype=float, copy=True)
        shape[..., 0] /= u.length
        rates[..., 0] *= u.time / u.length
        rates[..., 1:] *= u.time
        return shape, rates

    def breakpoints(self, t0: float, t1: float):
        return np.asarray(self.inner.breakpoints(t0 * self.units.time, t1 * self.units.time)) / self.units.time

    def stroke_range(self, t0: float, t1: float):
        lo, hi = self.inner.stroke_range(t0 * self.units.time, t1 * self.units.time)
        return lo / self.units.length, hi / self.units.length
