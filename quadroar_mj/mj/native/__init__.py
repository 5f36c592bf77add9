"""The native library: the drag callback (drag.c), the engine plugin quadroar.lowre (plugin.c) and the
disk_walls fluid model's entry point (disk_walls.c), one shared library built with the system C compiler
against the mujoco wheel's headers on first use, cached per source and MuJoCo version, and loaded with
ctypes (which registers the plugin with MuJoCo)."""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import mujoco

SOURCES = tuple(Path(__file__).with_name(name) for name in ("drag.c", "plugin.c", "disk_walls.c"))


class NativeBuildError(RuntimeError):
    """The native callback could not be built (no C compiler, or no MuJoCo headers)."""


def _mujoco_paths() -> tuple[Path, Path]:
    root = Path(mujoco.__file__).resolve().parent
    include = root / "include"
    libs = sorted(root.glob("libmujoco.so*")) + sorted(root.glob("libmujoco*.dylib"))
    if not (include / "mujoco" / "mujoco.h").is_file() or not libs:
        raise NativeBuildError(
            f"the mujoco package at {root} has no C headers or library; "
            "use the actuator drag path (mujoco.drag: actuators)"
        )
    return include, libs[0]


def cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "quadroar_mj"


@functools.lru_cache(maxsize=1)
def library() -> ctypes.CDLL:
    """The compiled drag library, built on first use."""
    include, libmujoco = _mujoco_paths()
    key = hashlib.sha256(
        b"".join(s.read_bytes() for s in SOURCES) + mujoco.__version__.encode() + str(libmujoco).encode()
    )
    target = cache_dir() / f"qm_drag_{key.hexdigest()[:16]}.so"
    if not target.is_file():
        cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
        if cc is None:
            raise NativeBuildError(
                "no C compiler (cc/gcc) found to build the native drag callback; "
                "install gcc, or use mujoco.drag: actuators"
            )
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(suffix=".so", dir=target.parent)
        os.close(fd)
        cmd = [
            cc,
            "-O2",
            "-shared",
            "-fPIC",
            *map(str, SOURCES),
            f"-I{include}",
            str(libmujoco),
            f"-Wl,-rpath,{libmujoco.parent}",
            "-o",
            tmp,
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            os.unlink(tmp)
            raise NativeBuildError(f"building the native drag callback failed:\n{' '.join(cmd)}\n{proc.stderr}")
        os.replace(tmp, target)
    lib = ctypes.CDLL(str(target))
    _declare(lib)
    return lib


def _declare(lib: ctypes.CDLL) -> None:
    """The C functions' signatures."""
    lib.qm_register.argtypes = [
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.POINTER(ctypes.c_int),
        ctypes.POINTER(ctypes.c_double),
    ]
    lib.qm_register.restype = ctypes.c_int
    lib.qm_unregister.argtypes = [ctypes.c_void_p]
    lib.qm_unregister.restype = ctypes.c_int
    lib.qm_set_previous.argtypes = [ctypes.c_void_p]
    lib.qm_set_previous.restype = None
    lib.qm_passive.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    lib.qm_passive.restype = None
    lib.qm_max_disks.restype = ctypes.c_int
    # (model, n, sites, radii, mu, function, params, nparams, matched, dt), the general and the coupled path
    registration = [
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.POINTER(ctypes.c_int),
        ctypes.POINTER(ctypes.c_double),
        ctypes.c_double,
        ctypes.c_void_p,
        ctypes.POINTER(ctypes.c_double),
        ctypes.c_int,
        ctypes.c_void_p,
        ctypes.c_double,
    ]
    for name in ("qm_register_general", "qm_register_coupled"):
        getattr(lib, name).argtypes = registration
        getattr(lib, name).restype = ctypes.c_int
    lib.qm_max_coupled.restype = ctypes.c_int
    lib.qm_max_rods.restype = ctypes.c_int
    # (model, n, sites, axes, base lengths, qpos addresses (2 n), radius, mu, coefficient function)
    lib.qm_register_rods.argtypes = [
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.POINTER(ctypes.c_int),
        ctypes.POINTER(ctypes.c_int),
        ctypes.POINTER(ctypes.c_double),
        ctypes.POINTER(ctypes.c_int),
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_void_p,
    ]
    lib.qm_register_rods.restype = ctypes.c_int
    lib.qm_mark_plugin.argtypes = [ctypes.c_void_p, ctypes.c_int]
    lib.qm_mark_plugin.restype = ctypes.c_int
    lib.qm_plugin_bodies.argtypes = [
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.c_int,
        ctypes.POINTER(ctypes.c_int),
        ctypes.POINTER(ctypes.c_double),
    ]
    lib.qm_plugin_bodies.restype = ctypes.c_int
    for name in ("qm_carlson_rf", "qm_carlson_rd"):
        getattr(lib, name).argtypes = [ctypes.c_double] * 3
        getattr(lib, name).restype = ctypes.c_double
    lib.qm_ellipsoid_resistance.argtypes = [
        ctypes.POINTER(ctypes.c_double),
        ctypes.c_double,
        ctypes.POINTER(ctypes.c_double),
    ]
    lib.qm_ellipsoid_resistance.restype = None
    # disk_walls.c: (n, radii, mu, xmat, xpos, twist, params, nparams, wrench, diag) -> coupled (1), not (0)
    lib.qm_disk_walls_wrench.argtypes = [
        ctypes.c_int,
        ctypes.c_void_p,
        ctypes.c_double,
        *[ctypes.c_void_p] * 4,
        ctypes.c_int,
        ctypes.c_void_p,
        ctypes.c_void_p,
    ]
    lib.qm_disk_walls_wrench.restype = ctypes.c_int
    # (a, mu, xmat, xpos, params, out)
    lib.qm_disk_walls_table.argtypes = [ctypes.c_double, ctypes.c_double, *[ctypes.c_void_p] * 4]
    lib.qm_disk_walls_table.restype = None


def address(entry) -> int:
    """The address of a native entry point: a compiled function's (an int, as numba's cfuncs give), or
    the function of that name in this library (a str, as fluids.disk_walls.NATIVE_ENTRY)."""
    if isinstance(entry, str):
        return ctypes.cast(getattr(library(), entry), ctypes.c_void_p).value
    return int(entry)


if __name__ == "__main__":
    print(library()._name, file=sys.stderr)
