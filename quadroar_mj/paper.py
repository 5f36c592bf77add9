"""The paper's closed forms, in one place: tests, `quadroar compare` and the demo check the solvers
against these (and only these) expressions.

Jalali, Alam & Mousavi, "Versatile low-Reynolds-number swimmer with three-dimensional maneuverability":
section II (the k-modes of continuous strokes), section III (the maneuvers' rates) and Appendix A (yaw,
roll, pitch). Rates are per unit body-link travel (pitch: per unit disk angle); displacements are signed
as the solvers give them (the paper's Fig. 4 plots |X3|).
"""

from __future__ import annotations

import math

import numpy as np

from .swimmer import Swimmer


def k2_step(s0: float) -> float:
    """X3 gained per body-link period by the k = 2 mode (s0 the stroke amplitude): -(5 - 2 sqrt 6) pi s0,
    retrograde (X3 decreases)."""
    return -(5.0 - 2.0 * math.sqrt(6.0)) * math.pi * s0


def k2_x3(t: np.ndarray, s0: float, omega: float) -> np.ndarray:
    """X3(t) of the k = 2 mode from rest (s = s0 (1 - cos wt) / 2), b = l = 5 a: the paper's integral,
    continued across the poles of tan(wt / 2)."""
    wt = omega * np.asarray(t, dtype=float)
    tan = np.tan(wt / 2)
    unwrap = np.pi * np.floor((wt / 2 + np.pi / 2) / np.pi)  # arctan branch: continuous in t
    root6 = math.sqrt(6.0)
    return -(5 * s0 * wt / 2 - s0 * tan / (1 + tan**2) - 2 * s0 * root6 * (np.arctan(root6 / 3 * tan) + unwrap))


def transverse_optimum() -> float:
    """th0 of the fastest transverse stroke: cos 2 th0 = -1/5 (eq. e:vc3)."""
    return 0.5 * math.acos(-0.2)


def roll_optimum(sw: Swimmer) -> float:
    """th0 of the fastest roll: cos 2 th0 = -2 b^2 / (8 a^2 + 10 b^2)."""
    return 0.5 * math.acos(-2 * sw.b**2 / (8 * sw.a**2 + 10 * sw.b**2))


def cycle_displacement(sw: Swimmer, name: str, stroke: float, theta0: float | None = None) -> float:
    """What one cycle (an S+ and an S- stroke of length ``stroke``) of a maneuver gains: direct X1,
    transverse X3, yaw psi, roll phi, at disk angle theta0 (transverse, roll)."""
    a, b = sw.a, sw.b
    if name == "direct":
        return 2 * stroke / 5
    if name == "transverse":
        return 2 * stroke * math.sin(2 * theta0) / (5 + math.cos(2 * theta0))
    if name == "roll":
        return 2 * stroke * b * math.sin(2 * theta0) / (4 * a**2 + b**2 * (5 + math.cos(2 * theta0)))
    if name == "yaw":  # 2 x the integral over s of b / (5 b^2 + 4 a^2 + 4 (l + s)^2)
        return 2 * yaw_angle(sw, stroke)
    raise ValueError(f"no closed form for a {name!r} cycle; expected direct, transverse, roll or yaw")


def yaw_angle(sw: Swimmer, stroke: float) -> float:
    """psi turned by one yaw stroke 0 -> stroke: the integral of W3 = b / (5 b^2 + 4 a^2 + 4 (l + s)^2)."""
    c = math.sqrt(5 * sw.b**2 + 4 * sw.a**2)
    return sw.b / (2 * c) * (math.atan(2 * (sw.l + stroke) / c) - math.atan(2 * sw.l / c))


def pitch_rate(sw: Swimmer, theta: float | np.ndarray = 0.0) -> float | np.ndarray:
    """W2 / nu_1 of the pitch maneuver with all disks at angle theta (b = l): -4 a^2 / (4 a^2 + b^2 (5 +
    cos 2 theta))."""
    return -4 * sw.a**2 / (4 * sw.a**2 + sw.b**2 * (5 + np.cos(2 * np.asarray(theta))))


def mean_pitch_rate(sw: Swimmer) -> float:
    """W2 / nu_1 averaged over a disk half-turn: -4 a^2 / sqrt(A^2 - B^2), A = 4 a^2 + 5 l^2, B = l^2."""
    A, B = 4 * sw.a**2 + 5 * sw.l**2, sw.l**2
    return -4 * sw.a**2 / math.sqrt(A**2 - B**2)


def rates(sw: Swimmer, stroke: float) -> dict[str, float]:
    """Section III's rates per unit body-link travel (pitch: per unit disk angle), averaged over a stroke
    0 -> stroke (yaw) or a disk half-turn (pitch), at the fastest th0 (transverse, roll): the table of
    `quadroar compare`."""
    return {
        "direct V1 / nu_s": 1 / 5,
        "transverse V3 / nu_s": cycle_displacement(sw, "transverse", 0.5, transverse_optimum()),
        "yaw W3 / nu_s": yaw_angle(sw, stroke) / stroke,
        "roll W1 / nu_s": cycle_displacement(sw, "roll", 0.5, roll_optimum(sw)),
        "pitch W2 / nu_1": mean_pitch_rate(sw),
    }
