"""Where a result came from: the versions, the commit, the machine and the date, for every output's
metadata (with the scenario's YAML text and the backend's settings, which the runner adds)."""

from __future__ import annotations

import datetime
import functools
import importlib.metadata
import platform
import subprocess
import sys
from pathlib import Path

from . import __version__

#: The libraries whose versions decide a result.
LIBRARIES = ("mujoco", "numpy", "numba", "scipy", "pyyaml")


@functools.cache
def versions() -> dict[str, str]:
    out = {"quadroar_mj": __version__, "python": platform.python_version()}
    for name in LIBRARIES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = None
    return out


@functools.cache
def git() -> dict | None:
    """{"commit", "dirty"} when the package runs from a git checkout, else None."""
    root = Path(__file__).resolve().parent.parent
    if not (root / ".git").exists():
        return None
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "dirty": bool(status.strip())}


def record() -> dict:
    """The provenance of a result made now, by this process."""
    return {
        "versions": versions(),
        "git": git(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "python_executable": sys.executable,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def available_memory() -> int | None:
    """Bytes of memory this machine can give a new allocation without swapping (Linux's MemAvailable;
    psutil elsewhere, if installed), or None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import psutil
    except ImportError:
        return None
    return int(psutil.virtual_memory().available)
