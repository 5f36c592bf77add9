"""Where scenarios come from: the gallery's names, files and text, with overrides applied on the way in."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .. import paths
from .errors import ScenarioError
from .model import Scenario
from .overrides import apply_overrides
from .reader import from_dict, parse_text

GALLERY_SUFFIX = ".yaml"


def gallery() -> tuple[str, ...]:
    """The names of the gallery's scenarios (scenarios/*.yaml), which load() takes as well as paths."""
    return tuple(sorted(p.stem for p in paths.SCENARIOS.glob(f"*{GALLERY_SUFFIX}")))


def resolve_path(path_or_name: str | os.PathLike) -> Path:
    """A scenario file: the path if it names a file (or looks like one), else the gallery's file of that
    name; raises ScenarioError listing the gallery's names when neither exists."""
    path = Path(path_or_name)
    if path.is_file() or path.suffix.lower() in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    candidate = paths.SCENARIOS / f"{path}{GALLERY_SUFFIX}"
    if candidate.is_file():
        return candidate
    raise ScenarioError(
        "", f"no scenario file or gallery scenario of that name; the gallery has: {', '.join(gallery())}", str(path)
    )


def load(path_or_name: str | os.PathLike, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Read and validate a scenario file, or a gallery scenario by name (gallery()); overrides: dotted
    keys set before validation (apply_overrides)."""
    path = resolve_path(path_or_name)
    return loads(read_text(path), overrides, source=str(path))


def read_text(path: Path) -> str:
    """A scenario file's text; raises ScenarioError if it cannot be read or is not UTF-8."""
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ScenarioError("", f"cannot read the scenario file: {err.strerror or err}", str(path)) from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError("", f"not UTF-8 text (byte {err.start}): a scenario file is YAML", str(path)) from None


def loads(text: str, overrides: Mapping[str, Any] | None = None, *, source: str | None = None) -> Scenario:
    """Validate a scenario given as YAML text (source: where it came from, for messages)."""
    data = parse_text(text, source)
    if overrides:
        data = apply_overrides(data, overrides, source)
    return from_dict(data, source)
