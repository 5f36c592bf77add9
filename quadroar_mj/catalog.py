"""The paper's maneuvers, one frozen record each: what the planner, the scenario reader, the environments,
the fidelity study and the plots read (MANEUVERS), so that a maneuver is described once.

A stroked maneuver (direct, transverse, yaw, roll) strokes the body link between two disk configurations
A and B (paper section III, Appendix A); pitch turns all disks together with the body link still.
"""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Callable

import numpy as np

from . import paper
from .swimmer import Swimmer

HALF_PI = 0.5 * math.pi
#: The twist components a maneuver can drive, (V1, V2, V3, W1, W2, W3) in body components.
COMPONENTS = ("V1", "V2", "V3", "W1", "W2", "W3")


def _fixed(a, b) -> Callable[[float | None], tuple[np.ndarray, np.ndarray]]:
    return lambda theta0: (np.array(a, dtype=float), np.array(b, dtype=float))


def _signed(signs) -> Callable[[float | None], tuple[np.ndarray, np.ndarray]]:
    """A configuration theta0 * signs at A and its mirror at B (transverse, roll)."""
    signs = np.array(signs, dtype=float)
    return lambda theta0: (signs * theta0, -signs * theta0)


@dataclasses.dataclass(frozen=True)
class Maneuver:
    """One of the paper's maneuvers.

    axis: the twist component it drives (an index of COMPONENTS); stroked: a body-link stroke between two
    disk configurations (False: pitch); optimum: the configuration angle theta0 it takes by default
    (transverse, roll: the fastest; None where it takes none)."""

    name: str
    axis: int
    stroked: bool
    configure: Callable[[float | None], tuple[np.ndarray, np.ndarray]] | None = dataclasses.field(
        default=None, repr=False
    )
    optimum: Callable[[Swimmer], float] | None = dataclasses.field(default=None, repr=False)

    @property
    def rate(self) -> str:
        """Its key in ``paper.rates``: the closed form per unit body-link travel (pitch: per unit disk angle)."""
        return f"{self.name} {COMPONENTS[self.axis]} / {'nu_s' if self.stroked else 'nu_1'}"

    @property
    def tunable(self) -> bool:
        """Whether it takes a configuration angle theta0."""
        return self.optimum is not None

    def theta0(self, sw: Swimmer, theta0: float | None = None) -> float | None:
        """The configuration angle it runs at: theta0 if given, else its optimum (None if it takes none)."""
        if theta0 is not None or self.optimum is None:
            return theta0
        return self.optimum(sw)

    def configurations(self, theta0: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Disk configurations (A, B): the body link expands at A and contracts at B."""
        if self.configure is None:
            raise ValueError(f"{self.name} has no disk configurations: it is not a stroked maneuver")
        if self.tunable and theta0 is None:
            raise ValueError(f"{self.name}: configurations need theta0 (its default: Maneuver.theta0(swimmer))")
        return self.configure(theta0)

    def closed_form(self, sw: Swimmer, stroke: float) -> float:
        """The paper's rate of this maneuver (paper.rates at that stroke)."""
        return paper.rates(sw, stroke)[self.rate]


#: The maneuvers by name, in the paper's order of section III (the environments' discrete actions and
#: the command line's choices follow it).
MANEUVERS: types.MappingProxyType[str, Maneuver] = types.MappingProxyType(
    {
        m.name: m
        for m in (
            # D0 and D1 of the paper
            Maneuver("direct", 0, True, _fixed([0, 0, HALF_PI, -HALF_PI], [HALF_PI, HALF_PI, 0, 0])),
            # D0 and D3, at +-theta0
            Maneuver("transverse", 2, True, _signed([-1, -1, 1, 1]), lambda sw: paper.transverse_optimum()),
            # Appendix A's D_yaw
            Maneuver("yaw", 5, True, _fixed([-HALF_PI, 0, 0, HALF_PI], [0, HALF_PI, -HALF_PI, 0])),
            # Appendix A's D_roll
            Maneuver("roll", 3, True, _signed([-1, 1, 1, -1]), paper.roll_optimum),
            Maneuver("pitch", 4, False),
        )
    }
)
#: The stroked ones (direct, transverse, yaw, roll).
STROKED: tuple[str, ...] = tuple(name for name, m in MANEUVERS.items() if m.stroked)
