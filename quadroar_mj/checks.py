"""The value checks every frozen settings object makes in its constructor, written once.

Each function takes the scenario key the value stands for (``geometry.a``, or a key relative to its
section, ``stroke``, that the section's reader prefixes with its path) and raises ParameterError naming
it. A constructor calls these; the scenario reader only adds the file and the key path.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np


class ParameterError(ValueError):
    """A parameter the model cannot mean; ``key`` names it as a scenario would (``geometry.a``)."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key
        self.message = message

    def under(self, prefix: str) -> ParameterError:
        """The same error with its key inside a section: under("program.steps[2]") of "stroke"."""
        return ParameterError(f"{prefix}.{self.key}" if self.key else prefix, self.message)


def is_number(value) -> bool:
    """A finite real number (bool is not one)."""
    return (
        isinstance(value, (int, float, np.floating, np.integer))
        and not isinstance(value, bool)
        and math.isfinite(value)
    )


def number(key: str, value, *, positive: bool = False, nonnegative: bool = False) -> float:
    """A finite float; positive: > 0; nonnegative: >= 0."""
    if not is_number(value):
        raise ParameterError(key, f"expected a finite number, got {value!r}")
    value = float(value)
    if positive and not value > 0:
        raise ParameterError(key, f"expected a positive number, got {value!r}")
    if nonnegative and not value >= 0:
        raise ParameterError(key, f"expected a number >= 0, got {value!r}")
    return value


def integer(key: str, value, *, minimum: int = 1) -> int:
    """An int (not a bool, not a float) of at least minimum."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ParameterError(key, f"expected an integer >= {minimum}, got {value!r}")
    return int(value)


def boolean(key: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(key, f"expected true or false, got {value!r}")
    return bool(value)


def vector(key: str, value, length: int) -> np.ndarray:
    """A list of `length` finite numbers, as a new float array."""
    ok = isinstance(value, (list, tuple, np.ndarray)) and len(value) == length and all(map(is_number, value))
    if not ok:
        raise ParameterError(key, f"expected a list of {length} finite numbers, got {_shown(value)}")
    return np.array(value, dtype=float)


def direction(key: str, value) -> np.ndarray:
    """A non-zero 3-vector, made unit."""
    v = vector(key, value, 3)
    with np.errstate(over="ignore", under="ignore"):
        norm = float(np.linalg.norm(v))
    if math.isinf(norm) or (norm < 1e-150 and np.abs(v).max() > 0):  # squares that overflow or underflow
        v = v / np.abs(v).max()
        norm = float(np.linalg.norm(v))
    if not norm > 0:
        raise ParameterError(key, f"expected a non-zero direction [x, y, z], got {np.asarray(value).tolist()!r}")
    return v / norm


def choice(key: str, value, options: Iterable[str]) -> str:
    options = tuple(options)
    if not isinstance(value, str) or value not in options:
        raise ParameterError(key, f"expected one of {', '.join(options)}, got {value!r}")
    return value


def _shown(value) -> str:
    return repr(value.tolist() if isinstance(value, np.ndarray) else value)
