"""Actuation programs: the shape s(t), th_1..th_4(t) and its rates, as vectorised functions of time."""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import numpy as np

from . import checks


class Program(Protocol):
    """What a backend needs from a program: shape and rates at any times, and where they jump."""

    @property
    def period(self) -> float:
        """The body link's actuation period T_s, the unit of `duration: {periods: ...}`."""

    def shape(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(shape, rates), each (..., 5) = (s, th_1..th_4) and their time derivatives, at times t."""

    def breakpoints(self, t0: float, t1: float) -> np.ndarray:
        """Times in (t0, t1) where the rates are discontinuous (phase boundaries); steps end there."""

    def stroke_range(self, t0: float, t1: float) -> tuple[float, float]:
        """The smallest and largest s the program reaches on [t0, t1]."""


@dataclasses.dataclass(frozen=True)
class Continuous:
    """Continuous actuation, paper section IV: s = s0/2 (1 - cos(omega t)), th_n = theta0_n + nu_n t."""

    omega: float
    s0: float
    nu: tuple[float, float, float, float]
    theta0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)

    def __post_init__(self):
        """Each value checked here (ParameterError naming the scenario key); stored as floats."""
        object.__setattr__(self, "omega", checks.number("program.omega", self.omega, positive=True))
        object.__setattr__(self, "s0", checks.number("program.s0", self.s0))
        for key in ("nu", "theta0"):
            object.__setattr__(self, key, tuple(checks.vector(f"program.{key}", getattr(self, key), 4).tolist()))

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    def shape(self, t):
        t = np.asarray(t, dtype=float)
        nu = np.asarray(self.nu, dtype=float)
        shape = np.empty(t.shape + (5,))
        rates = np.empty(t.shape + (5,))
        wt = self.omega * t
        shape[..., 0] = 0.5 * self.s0 * (1.0 - np.cos(wt))
        rates[..., 0] = 0.5 * self.s0 * self.omega * np.sin(wt)
        shape[..., 1:] = np.asarray(self.theta0, dtype=float) + nu * t[..., None]
        rates[..., 1:] = nu
        return shape, rates

    @classmethod
    def from_k(cls, omega, s0, k, dnu=(0.0, 0.0, 0.0, 0.0), theta0=(0.0, 0.0, 0.0, 0.0)) -> Continuous:
        """The paper's disk rates by k (section IV): nu = omega / k (1, 1, -1, -1) + dnu."""
        omega = checks.number("program.omega", omega, positive=True)
        k = checks.number("program.k", k, positive=True)
        nu = omega / k * np.array([1.0, 1.0, -1.0, -1.0]) + checks.vector("program.dnu", dnu, 4)
        return cls(omega=omega, s0=s0, nu=tuple(nu.tolist()), theta0=theta0)

    def breakpoints(self, t0, t1):
        return np.empty(0)

    def stroke_range(self, t0, t1):
        return (min(0.0, self.s0), max(0.0, self.s0))


@dataclasses.dataclass(frozen=True)
class PiecewiseLinear:
    """Shape moving at constant rates between knots: the building block of pulsed signals (section III).

    times (K,) increasing, shapes (K, 5) = (s, th_1..th_4) at those times; held before the first and
    after the last knot. period: the time unit of `duration: {periods: ...}` and of the MuJoCo step
    (default: the whole span).
    """

    times: tuple[float, ...]
    shapes: tuple[tuple[float, ...], ...]
    unit: float | None = None

    def __post_init__(self):
        t = np.asarray(self.times, dtype=float)
        q = np.asarray(self.shapes, dtype=float)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("knot times must be at least two, strictly increasing")
        if q.shape != (t.size, 5):
            raise ValueError(f"shapes must be ({t.size}, 5), got {q.shape}")

    @property
    def period(self) -> float:
        return self.unit if self.unit is not None else self.times[-1] - self.times[0]

    def shape(self, t):
        t = np.asarray(t, dtype=float)
        knots = np.asarray(self.times)
        q = np.asarray(self.shapes)
        slopes = np.diff(q, axis=0) / np.diff(knots)[:, None]
        idx = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, knots.size - 2)
        inside = (t >= knots[0]) & (t < knots[-1])
        tc = np.clip(t, knots[0], knots[-1])
        shape = q[idx] + slopes[idx] * (tc - knots[idx])[..., None]
        rates = np.where(inside[..., None], slopes[idx], 0.0)
        return shape, rates

    def breakpoints(self, t0, t1):
        knots = np.asarray(self.times)
        return knots[(knots > t0) & (knots < t1)]

    def stroke_range(self, t0, t1):
        s = np.asarray(self.shapes)[:, 0]
        return (float(s.min()), float(s.max()))
