"""The scenario's error: a key that is missing, unknown, of the wrong type or out of range."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario key that is missing, unknown, of the wrong type or out of range."""

    def __init__(self, key: str, message: str, source: str | None = None):
        self.key, self.message, self.source = key, message, source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {message}" if key else f"{where}{message}")


class ScenarioWarning(UserWarning):
    """A scenario value that is valid but probably not what was meant (an angle in degrees)."""


#: An angle beyond this (radians) is more likely degrees than turns: 2 pi plus round-off.
ANGLE_LIMIT = 6.2832


def check_radians(key: str, values) -> None:
    """Warn (ScenarioWarning) about angles larger than a turn: scenario angles are radians, and 90 or 180
    there is most often a value in degrees."""
    import math
    import warnings

    items = values if isinstance(values, (list, tuple)) else [values]
    for k, value in enumerate(items):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            continue
        if abs(value) > ANGLE_LIMIT:
            name = f"{key}[{k}]" if isinstance(values, (list, tuple)) else key
            warnings.warn(
                f"{name}: {value:g} rad is {abs(value) / (2 * math.pi):.3g} turns; scenario angles are in radians "
                f"({value:g} degrees would be {math.radians(value):.4g})",
                ScenarioWarning,
                stacklevel=3,
            )
