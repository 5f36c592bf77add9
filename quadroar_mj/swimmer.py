"""The Quadroar's physical parameters: geometry, fluid viscosity and stroke limits, validated once."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .checks import ParameterError

# Disk n sits at (l_n, b_n, 0) in the body frame: front disks n=1,2 at +(l+s), left disks n=1,3 at +b.
FRONT_SIGN = np.array([1.0, 1.0, -1.0, -1.0])
SIDE_SIGN = np.array([1.0, -1.0, 1.0, -1.0])
DISK_NAMES = ("D1", "D2", "D3", "D4")


#: The range of lengths and viscosities a Swimmer takes: the solvers form up to the sixth power of a
#: length (a disk's film resistance) and its inverse, which must stay within double precision.
SCALE_RANGE = (1e-30, 1e30)
#: The largest b/a and l/a: the disks' interactions and the MuJoCo model stay well conditioned below it.
MAX_ASPECT = 1e6
#: The I-frame's links are slender rods: each link's length over its diameter is at least this (the rod
#: resistance's end corrections are fitted for aspect ratios from 2 to 30 and tend to slender-body theory).
MIN_FRAME_ASPECT = 5.0


def _positive(key: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(key, f"expected a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise ParameterError(key, f"expected a positive finite number, got {value!r}")
    lo, hi = SCALE_RANGE
    if not lo <= value <= hi:
        raise ParameterError(key, f"expected a value from {lo:g} to {hi:g} (choose the units so), got {value!r}")
    return value


@dataclasses.dataclass(frozen=True)
class Swimmer:
    """Geometry and fluid of one Quadroar (paper section II).

    a: disk radius; b: distance from the body-link axis to each disk centre along x2;
    l: half length of the body link at s = 0 (disk centres at x1 = +-(l + s));
    mu: dynamic viscosity; stroke_min/stroke_max: the range the linear actuator may reach;
    frame_radius: the radius of the I-frame's rods (the body link, and the two flanges from rim to rim),
    whose drag the solvers add to the disks' (resistance.accumulate_frame); 0, the default, is the
    paper's frame of negligible cross section.
    The defaults are the paper's model b/a = l/a = 5 in a fluid of unit viscosity.
    """

    a: float = 1.0
    b: float = 5.0
    l: float = 5.0
    mu: float = 1.0
    stroke_min: float | None = None
    stroke_max: float | None = None
    frame_radius: float = 0.0

    def __post_init__(self):
        for key in ("a", "b", "l", "mu"):
            object.__setattr__(
                self, key, _positive(f"geometry.{key}" if key != "mu" else "fluid.mu", getattr(self, key))
            )
        for key in ("b", "l"):
            if getattr(self, key) > MAX_ASPECT * self.a:
                raise ParameterError(
                    f"geometry.{key}", f"{key} / a = {getattr(self, key) / self.a:.3g}; at most {MAX_ASPECT:g}"
                )
        if self.a >= self.b:
            raise ParameterError(
                "geometry.a",
                f"disk radius a = {self.a:g} must be smaller than b = {self.b:g}, "
                "or the two disks of a flange overlap each other and the body link",
            )
        if self.a >= self.l:
            raise ParameterError(
                "geometry.a",
                f"disk radius a = {self.a:g} must be smaller than l = {self.l:g}, "
                "or the front and rear disks touch at s = 0",
            )
        smin = -0.5 * (self.l - self.a) if self.stroke_min is None else self.stroke_min
        smax = self.l if self.stroke_max is None else self.stroke_max
        for key, value in (("geometry.stroke_min", smin), ("geometry.stroke_max", smax)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ParameterError(key, f"expected a finite number, got {value!r}")
        smin, smax = float(smin), float(smax)
        if not smin <= 0.0 <= smax:
            raise ParameterError(
                "geometry.stroke_min",
                f"the stroke range [{smin:g}, {smax:g}] must contain s = 0, the parked body link",
            )
        if self.l + smin <= self.a:
            raise ParameterError(
                "geometry.stroke_min",
                f"a contraction to s = {smin:g} makes l + s = {self.l + smin:g} <= a = {self.a:g}: "
                f"the front and rear disks would touch; use stroke_min > {self.a - self.l:g}",
            )
        object.__setattr__(self, "stroke_min", smin)
        object.__setattr__(self, "stroke_max", smax)
        self._check_frame()

    def _check_frame(self) -> None:
        key, value = "geometry.frame_radius", self.frame_radius
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise ParameterError(key, f"expected a finite number >= 0, got {value!r}")
        value = float(value)
        if value >= self.a:
            raise ParameterError(key, f"{value:g} must be smaller than the disk radius a = {self.a:g}")
        shortest = min(self.b - self.a, self.l + self.stroke_min)  # half the shortest link (a flange, the body link)
        if value > 0.0 and shortest / value < MIN_FRAME_ASPECT:
            raise ParameterError(
                key,
                f"{value:g} makes a link only {shortest / value:.3g} diameters long; the frame's rods are "
                f"slender: at most {shortest / MIN_FRAME_ASPECT:g} (min(b - a, l + stroke_min) / {MIN_FRAME_ASPECT:g})",
            )
        object.__setattr__(self, "frame_radius", value)

    @property
    def frame(self) -> np.ndarray | None:
        """(mu, frame_radius, a): the I-frame's drag parameters as the compiled kernels take them; None for
        frame_radius 0 (the paper's frame), for which the kernels compile without the frame's code
        (resistance.add_frame)."""
        return np.array([self.mu, self.frame_radius, self.a]) if self.frame_radius > 0.0 else None

    def check_stroke(self, key: str, s_low: float, s_high: float) -> None:
        """Raise ParameterError if a program drives s outside [stroke_min, stroke_max]."""
        tol = 1e-12 * max(1.0, self.l)
        if s_low < self.stroke_min - tol or s_high > self.stroke_max + tol:
            raise ParameterError(
                key,
                f"the program drives s over [{s_low:g}, {s_high:g}], outside the stroke limits "
                f"[{self.stroke_min:g}, {self.stroke_max:g}] (set geometry.stroke_min/stroke_max)",
            )

    def disk_positions(self, s: float | np.ndarray) -> np.ndarray:
        """Disk centres r_n = (l_n, b_n, 0) in body components, shape (..., 4, 3)."""
        s = np.asarray(s, dtype=float)
        r = np.zeros(s.shape + (4, 3))
        r[..., 0] = FRONT_SIGN * (self.l + s[..., None])
        r[..., 1] = SIDE_SIGN * self.b
        return r

    @property
    def length_scale(self) -> float:
        """The swimmer's size, l + b, used to make position errors relative."""
        return self.l + self.b


def disk_frames(theta) -> np.ndarray:
    """The disks' axes (i1, i2, i3 as columns, body components) at hinge angles theta (...), numpy:
    (..., 3, 3), the rotation by theta about +x2 (resistance.disk_frame's, which the kernels use)."""
    c, s = np.cos(theta), np.sin(theta)
    zero, one = np.zeros_like(c), np.ones_like(c)
    return np.stack([np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)], -2)
