"""Actuation programs: the shape s(t), th_1..th_4(t) and its rates, as vectorised functions of time."""

from __future__ import annotations

import dataclasses
import math
from typing import Protocol

import numpy as np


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

    def breakpoints(self, t0, t1):
        return np.empty(0)

    def stroke_range(self, t0, t1):
        return (min(0.0, self.s0), max(0.0, self.s0))
