"""Overrides: dotted keys set in a scenario's data before it is checked (``--set KEY=VALUE``)."""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from .errors import ScenarioError

#: Keys of which a scenario gives one: setting one by an override drops the others.
EXCLUSIVE = (
    ("duration.periods", "duration.time"),
    ("initial.quaternion", "initial.rpy"),
    ("program.nu", "program.k"),
)
_INDEX = re.compile(r"^([^\[\]]*)((?:\[\d+\])*)$")


def apply_overrides(data: Any, overrides: Mapping[str, Any], source: str | None = None) -> dict:
    """A copy of a scenario's data with dotted keys set: {"duration.periods": 50, "program.steps[0].cycles":
    3}. Missing mappings on the way are made; a value of None removes the key (its default applies); for
    the keys of which a scenario gives one (EXCLUSIVE), setting one removes the others."""
    out = copy.deepcopy(dict(data)) if isinstance(data, Mapping) else {}
    for key, value in overrides.items():
        parts = _split_key(str(key), source)
        for group in EXCLUSIVE:
            if key in group:
                for other in group:
                    if other != key:
                        _remove(out, _split_key(other, source))
        if value is None:
            _remove(out, parts)
            continue
        node = out
        for i, part in enumerate(parts[:-1]):
            nxt = node[part] if _has(node, part) else None
            if nxt is None:
                if isinstance(part, int):
                    raise ScenarioError(_join(parts[: i + 1]), "no such list item to set", source)
                nxt = node[part] = {}
            if not isinstance(nxt, (Mapping, list)):
                raise ScenarioError(_join(parts[: i + 1]), f"is {nxt!r}, not a mapping: cannot set {key}", source)
            node = nxt
        last = parts[-1]
        if isinstance(node, list) and not (isinstance(last, int) and last < len(node)):
            raise ScenarioError(key, "no such list item to set", source)
        if isinstance(node, Mapping) and isinstance(last, int):
            raise ScenarioError(key, "is not a list", source)
        node[last] = plain(value)
    return out


def _split_key(key: str, source) -> list:
    parts: list = []
    for piece in key.split("."):
        match = _INDEX.match(piece)
        if not piece or not match or not match.group(1):
            raise ScenarioError(
                key, "expected a dotted key such as duration.periods or program.steps[0].cycles", source
            )
        parts.append(match.group(1))
        parts.extend(int(i) for i in re.findall(r"\d+", match.group(2)))
    return parts


def _join(parts) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


def _has(node, part) -> bool:
    if isinstance(node, list):
        return isinstance(part, int) and part < len(node)
    return isinstance(node, Mapping) and part in node


def _remove(out: dict, parts: list) -> None:
    node = out
    for part in parts[:-1]:
        if not _has(node, part):
            return
        node = node[part]
    if isinstance(node, dict) and parts[-1] in node:
        del node[parts[-1]]


def plain(value):
    """Plain YAML values (dict, list, str, int, float, bool, None) from numpy scalars and arrays, tuples."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value
