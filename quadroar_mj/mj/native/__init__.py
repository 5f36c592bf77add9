"""The native drag callback (drag.c): built with the system C compiler against the mujoco wheel's
headers on first use, cached per source and MuJoCo version, and loaded with ctypes."""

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

SOURCE = Path(__file__).with_name("drag.c")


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
    key = hashlib.sha256(SOURCE.read_bytes() + mujoco.__version__.encode() + str(libmujoco).encode())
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
            str(SOURCE),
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
    return lib


if __name__ == "__main__":
    print(library()._name, file=sys.stderr)
