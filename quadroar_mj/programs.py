"""Actuation programs: the shape s(t), th_1..th_4(t) and its rates, as vectorised functions of time."""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import numpy as np

from . import checks
from .checks import ParameterError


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

    #: The scenario key that names the stroke in messages (the Scenario checks the stroke limits).
    stroke_key = "program.s0"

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


#: The most harmonics a Fourier program takes per shape variable.
MAX_HARMONICS = 32


def _harmonics(key: str, value) -> tuple[float, ...]:
    """A list of at most MAX_HARMONICS finite numbers (ParameterError naming the key)."""
    if not isinstance(value, (list, tuple, np.ndarray)) or not all(checks.is_number(v) for v in value):
        raise ParameterError(key, f"expected a list of numbers (the harmonics 1, 2, ...), got {value!r}")
    if len(value) > MAX_HARMONICS:
        raise ParameterError(key, f"expected at most {MAX_HARMONICS} harmonics, got {len(value)}")
    return tuple(float(v) for v in value)


def _series(coef_cos, coef_sin, wt):
    """sum_k a_k cos(k wt) + b_k sin(k wt) and its derivative in wt, for wt (...,) and harmonics k = 1.."""
    value, slope = np.zeros(wt.shape), np.zeros(wt.shape)
    for k, a in enumerate(coef_cos, start=1):
        value += a * np.cos(k * wt)
        slope -= k * a * np.sin(k * wt)
    for k, b in enumerate(coef_sin, start=1):
        value += b * np.sin(k * wt)
        slope += k * b * np.cos(k * wt)
    return value, slope


@dataclasses.dataclass(frozen=True)
class Fourier:
    """A periodic stroke as truncated Fourier series over the period T = 2 pi / omega:

        s(t)    = s_mean + sum_k s_cos[k] cos(k omega t) + s_sin[k] sin(k omega t)
        th_n(t) = theta0_n + rate_n t + sum_k th_cos[n][k] cos(k omega t) + th_sin[n][k] sin(k omega t)

    (k = 1, 2, ...). A disk's mean rate makes it turn on as the stroke repeats; its harmonics make it rock.
    The paper's continuous mode is s_mean = s0 / 2, s_cos = (-s0 / 2,), rate = nu."""

    omega: float
    s_mean: float = 0.0
    s_cos: tuple[float, ...] = ()
    s_sin: tuple[float, ...] = ()
    theta0: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    rate: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    th_cos: tuple[tuple[float, ...], ...] = ((), (), (), ())
    th_sin: tuple[tuple[float, ...], ...] = ((), (), (), ())

    #: The scenario key that names the stroke in messages (the Scenario checks the stroke limits).
    stroke_key = "program.s"

    def __post_init__(self):
        """Each value checked here (ParameterError naming the scenario key); stored as floats."""
        object.__setattr__(self, "omega", checks.number("program.omega", self.omega, positive=True))
        object.__setattr__(self, "s_mean", checks.number("program.s.mean", self.s_mean))
        for name, key in (("s_cos", "program.s.cos"), ("s_sin", "program.s.sin")):
            object.__setattr__(self, name, _harmonics(key, getattr(self, name)))
        for name, key in (("theta0", "program.theta.mean"), ("rate", "program.theta.rate")):
            object.__setattr__(self, name, tuple(checks.vector(key, getattr(self, name), 4).tolist()))
        for name, key in (("th_cos", "program.theta.cos"), ("th_sin", "program.theta.sin")):
            rows = getattr(self, name)
            if not isinstance(rows, (list, tuple)) or len(rows) != 4:
                raise ParameterError(key, f"expected four lists of harmonics (one a disk), got {rows!r}")
            object.__setattr__(self, name, tuple(_harmonics(f"{key}[{n}]", row) for n, row in enumerate(rows)))

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def harmonics(self) -> int:
        """The highest harmonic of any shape variable."""
        return max(len(c) for c in (self.s_cos, self.s_sin, *self.th_cos, *self.th_sin))

    def shape(self, t):
        t = np.asarray(t, dtype=float)
        wt = self.omega * t
        shape = np.empty(t.shape + (5,))
        rates = np.empty(t.shape + (5,))
        value, slope = _series(self.s_cos, self.s_sin, wt)
        shape[..., 0], rates[..., 0] = self.s_mean + value, self.omega * slope
        for n in range(4):
            value, slope = _series(self.th_cos[n], self.th_sin[n], wt)
            shape[..., 1 + n] = self.theta0[n] + self.rate[n] * t + value
            rates[..., 1 + n] = self.rate[n] + self.omega * slope
        return shape, rates

    def breakpoints(self, t0, t1):
        return np.empty(0)

    def to_data(self) -> dict:
        """The program as a scenario's ``program`` section (kind: fourier)."""
        return {
            "kind": "fourier",
            "omega": self.omega,
            "s": {"mean": self.s_mean, "cos": list(self.s_cos), "sin": list(self.s_sin)},
            "theta": {
                "mean": list(self.theta0),
                "rate": list(self.rate),
                "cos": [list(c) for c in self.th_cos],
                "sin": [list(c) for c in self.th_sin],
            },
        }

    def stroke_range(self, t0, t1):
        """s over one period, sampled finely enough for every harmonic (the series is periodic)."""
        samples = 64 * max(1, self.harmonics) + 1
        s, _ = self.shape(np.linspace(0.0, self.period, samples))
        return (float(s[:, 0].min()), float(s[:, 0].max()))


@dataclasses.dataclass(frozen=True)
class Hold:
    """A swimmer that keeps its shape (s, th_1..th_4) throughout: passive, it moves only under external and
    thermal forces. unit: the time unit of `duration: {periods: ...}` and of the solver's steps."""

    s: float = 0.0
    theta: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    unit: float = 1.0

    stroke_key = "program.s"

    def __post_init__(self):
        object.__setattr__(self, "s", checks.number("program.s", self.s))
        object.__setattr__(self, "theta", tuple(checks.vector("program.theta", self.theta, 4).tolist()))
        object.__setattr__(self, "unit", checks.number("program.period", self.unit, positive=True))

    @property
    def period(self) -> float:
        return self.unit

    def shape(self, t):
        t = np.asarray(t, dtype=float)
        shape = np.empty(t.shape + (5,))
        shape[..., 0] = self.s
        shape[..., 1:] = self.theta
        return shape, np.zeros(t.shape + (5,))

    def breakpoints(self, t0, t1):
        return np.empty(0)

    def stroke_range(self, t0, t1):
        return (self.s, self.s)
