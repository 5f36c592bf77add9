"""The scenario's error: a key that is missing, unknown, of the wrong type or out of range."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario key that is missing, unknown, of the wrong type or out of range."""

    def __init__(self, key: str, message: str, source: str | None = None):
        self.key, self.message, self.source = key, message, source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {message}" if key else f"{where}{message}")
