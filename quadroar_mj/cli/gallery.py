"""quadroar gallery: the gallery's scenario names, each with the first line of its file's comment."""

from __future__ import annotations

from .. import scenario


def add(sub) -> None:
    cmd = sub.add_parser("gallery", help="list the gallery's scenarios (names that every command takes)")
    cmd.set_defaults(func=main)


def main(args) -> int:
    names = scenario.gallery()
    width = max(map(len, names))
    for name in names:
        path = scenario.resolve_path(name)
        first = next((line for line in path.read_text().splitlines() if line.startswith("#")), "#")
        print(f"{name:<{width}}  {first.lstrip('#').strip()}")
    return 0
