"""Scenario files: YAML in, a validated Scenario out, or a ScenarioError naming the key path.

The schema (docs/scenarios.md) is the contract shared by every backend: geometry, fluid, initial pose,
program, duration, output, and one optional section per backend for its numerical settings.

- ``model``: the checked ``Scenario`` and the rules across its sections;
- ``reader``: the strict YAML reader and the key checks (``Section``, ``from_dict``, ``parse_text``);
- ``overrides``: dotted keys set on the way in (``apply_overrides``, ``plain``);
- ``gallery``: where scenarios come from (``gallery``, ``load``, ``loads``, ``resolve_path``);
- ``errors``: ``ScenarioError``, and ``ScenarioWarning`` for a value that is valid but likely a slip.
"""

from __future__ import annotations

from .errors import ScenarioError, ScenarioWarning
from .gallery import GALLERY_SUFFIX, gallery, load, loads, read_text, resolve_path
from .model import ALLOW, MAX_POSITION, MAX_REACH, MAX_SAMPLES, Scenario
from .overrides import EXCLUSIVE, apply_overrides, plain
from .reader import (
    BACKEND_KEYS,
    FLUID_MODELS,
    NULLABLE,
    PROGRAM_KINDS,
    SCENE_KEYS,
    SCENE_NAMES,
    TOP_KEYS,
    Section,
    from_dict,
    parse_text,
)

__all__ = [
    "ALLOW",
    "BACKEND_KEYS",
    "EXCLUSIVE",
    "FLUID_MODELS",
    "GALLERY_SUFFIX",
    "MAX_POSITION",
    "MAX_REACH",
    "MAX_SAMPLES",
    "NULLABLE",
    "PROGRAM_KINDS",
    "SCENE_KEYS",
    "SCENE_NAMES",
    "TOP_KEYS",
    "Scenario",
    "ScenarioError",
    "ScenarioWarning",
    "Section",
    "apply_overrides",
    "from_dict",
    "gallery",
    "load",
    "loads",
    "parse_text",
    "plain",
    "read_text",
    "resolve_path",
]
