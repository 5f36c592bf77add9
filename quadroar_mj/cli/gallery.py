"""quadroar gallery: the gallery's scenarios and sweeps (names that every command takes), each with the
description that opens its file."""

from __future__ import annotations

import shutil
import textwrap
from pathlib import Path

from .. import scenario


def add(sub) -> None:
    cmd = sub.add_parser(
        "gallery", help="list the gallery's scenarios and sweeps (names that every command takes), described"
    )
    cmd.set_defaults(func=main)


def description(path: Path) -> str:
    """The comment paragraph that opens a file (its first run of '#' lines), as one line of text."""
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            lines.append(line.lstrip("#").strip())
        elif lines or line.strip():
            break
    return " ".join(part for part in lines if part)


def _table(names, paths, width: int) -> list[str]:
    key = max(map(len, names))
    wrap = textwrap.TextWrapper(width=max(40, width), initial_indent="", subsequent_indent=" " * (key + 2))
    return [wrap.fill(f"{name:<{key}}  {description(path)}") for name, path in zip(names, paths, strict=True)]


def main(args) -> int:
    from .. import sweeps

    width = shutil.get_terminal_size((110, 24)).columns
    names = scenario.gallery()
    print("Scenarios (quadroar run|render|plot|compare NAME):")
    print("\n".join(_table(names, [scenario.resolve_path(n) for n in names], width)))
    found = sweeps.gallery()
    if found:
        print("\nSweeps (quadroar sweep NAME -o STORE.zarr):")
        print("\n".join(_table(found, [sweeps.resolve(n) for n in found], width)))
    return 0
