"""The native library: the drag callback (drag.c), the engine plugin quadroar.lowre (plugin.c) and the
coupled fluid models' entry points (disk_walls.c: disk_walls and oseen; stokes_walls.c: stokes near
walls and, frameless, in free space), one shared library built with the system C compiler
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

SOURCES = tuple(Path(__file__).with_name(name) for name in ("drag.c", "plugin.c", "disk_walls.c", "stokes_walls.c"))

#: Each source's optimisation flags. The Stokes solvers take the freedom that vectorises their sums
#: (reassociation, as the numba kernels' FINITE level) but not finite-math-only: coincident points give an
#: infinite kernel, and the Cholesky factor's test must still see the NaN it makes and refuse. At compile
#: time only: the library is linked without -ffast-math, so loading it changes no floating-point mode.
FLAGS = {
    "stokes_walls.c": [
        "-O3",
        "-fno-math-errno",
        "-fno-trapping-math",
        "-fno-signed-zeros",
        "-fassociative-math",
    ],
}

#: The header they share (their limits, signatures and calls into each other), part of the cache key.
HEADER = Path(__file__).with_name("qm.h")

#: disk_walls' table (fluids.wall_table.FILE), compiled into the library as C (_wall_table_source): its
#: bytes are part of the library's cache key, so that loading a built library imports no fluid model
#: (`import mujoco` loads it through the plugin's entry point).
WALL_TABLE = Path(__file__).resolve().parents[2] / "data" / "wall_table.npz"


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


def library_path() -> Path:
    """Where the library for these sources, flags and MuJoCo lives in the cache (built or not)."""
    _, libmujoco = _mujoco_paths()
    key = hashlib.sha256(
        b"".join(s.read_bytes() for s in (*SOURCES, HEADER, WALL_TABLE))
        + repr(sorted(FLAGS.items())).encode()  # the flags change the code as the sources do
        + mujoco.__version__.encode()
        + str(libmujoco).encode()
    )
    return cache_dir() / f"qm_drag_{key.hexdigest()[:16]}.so"


@functools.lru_cache(maxsize=1)
def library() -> ctypes.CDLL:
    """The compiled drag library, built on first use."""
    include, libmujoco = _mujoco_paths()
    target = library_path()
    if not target.is_file():
        _build(target, include, libmujoco)
    lib = ctypes.CDLL(str(target))
    _declare(lib)
    return lib


def _build(target: Path, include: Path, libmujoco: Path) -> None:
    """Compile SOURCES and the wall table into the shared library `target`: each source to an object in a
    compiler process of its own, side by side, the table's C written while they run (it imports the fluid
    models), then one link; the library appears whole (os.replace) or not at all. 3.1 s -> 2.0 s of a
    first `import mujoco` on this machine, against one compiler process for all."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise NativeBuildError(
            "no C compiler (cc/gcc) found to build the native drag callback; install gcc, or use mujoco.drag: actuators"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".qm-build-", dir=target.parent) as tmp:
        table_c = Path(tmp) / "wall_table.c"
        sources = [*SOURCES, table_c]
        objects = [Path(tmp) / f"{k}_{source.stem}.o" for k, source in enumerate(sources)]
        steps = [
            [cc, *FLAGS.get(s.name, ["-O2"]), "-fPIC", "-c", str(s), f"-I{include}", "-o", str(o)]
            for s, o in zip(sources, objects, strict=True)
        ]

        def compile_(cmd):
            return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)

        compilers: list[subprocess.Popen] = []
        try:
            compilers.extend(compile_(cmd) for cmd in steps[:-1])  # the sources, while the table is written
            table_c.write_text(_wall_table_source())
            compilers.append(compile_(steps[-1]))
            errors = [proc.communicate()[1] for proc in compilers]
        finally:
            for proc in compilers:
                if proc.poll() is None:
                    proc.kill()
                    proc.wait()
        for cmd, proc, err in zip(steps, compilers, errors, strict=True):
            if proc.returncode != 0:
                raise NativeBuildError(f"building the native drag callback failed:\n{' '.join(cmd)}\n{err}")
        linked = Path(tmp) / target.name
        link = [cc, "-shared", *map(str, objects), str(libmujoco), f"-Wl,-rpath,{libmujoco.parent}", "-o", str(linked)]
        proc = subprocess.run(link, capture_output=True, text=True)
        if proc.returncode != 0:
            raise NativeBuildError(f"linking the native drag callback failed:\n{' '.join(link)}\n{proc.stderr}")
        os.replace(linked, target)


def _wall_table_source() -> str:
    """C source of disk_walls' table (quadroar_mj/data/wall_table.npz, as wall_table.parameters lays it
    out after its walls), compiled into the library so that the plugin's model disk_walls works in any
    host: qm_wall_table_head (table gaps, table tilts, log of the first gap, its step) and qm_wall_table
    (the twelve features at each node)."""
    import numpy as np

    from ...fluids import wall_table

    head = wall_table.parameters(np.zeros((0, 4)))
    numbers = ",\n".join(",".join(f"{v:.17g}" for v in head[5 + k : 5 + k + 12]) for k in range(0, head.size - 5, 12))
    return (
        "/* generated by quadroar_mj.mj.native from quadroar_mj/data/wall_table.npz: do not edit */\n"
        f"const double qm_wall_table_head[4] = {{{', '.join(f'{v:.17g}' for v in head[1:5])}}};\n"
        f"const int qm_wall_table_size = {head.size - 5};\n"
        f"const double qm_wall_table[{head.size - 5}] = {{\n{numbers}}};\n"
    )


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
    _declare_models(lib)


def _declare_models(lib: ctypes.CDLL) -> None:
    """The signatures of the models' own C functions: the plugin's shapes, disk_walls and the matched
    inertia."""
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
    lib.qm_stokes_walls_coupled.argtypes = lib.qm_disk_walls_wrench.argtypes  # the same, void
    lib.qm_stokes_walls_coupled.restype = None
    # the models' R itself: (n, radii, mu, xmat, xpos, params, nparams, R) -> 0 where it did
    single = (
        "qm_disk_walls_resistance",
        "qm_stokes_walls_resistance",
        "qm_stokes_free_resistance",
        "qm_oseen_resistance",
    )
    for name in single:
        getattr(lib, name).argtypes = [
            ctypes.c_int,
            ctypes.c_void_p,
            ctypes.c_double,
            *[ctypes.c_void_p] * 3,
            ctypes.c_int,
            ctypes.c_void_p,
        ]
        getattr(lib, name).restype = ctypes.c_int
    # (count, n, radii, mu, xmat (count x n x 9), xpos (count x n x 3), params, nparams, Rs) -> 0 where it did
    # (entry, count, n, radii, mu, xmat (count x n x 9), xpos (count x n x 3), params, nparams, Rs): drag.c
    lib.qm_resistances.argtypes = [ctypes.c_void_p, ctypes.c_int, *lib.qm_stokes_free_resistance.argtypes]
    lib.qm_resistances.restype = ctypes.c_int
    # (a, mu, xmat, xpos, params, out)
    lib.qm_disk_walls_table.argtypes = [ctypes.c_double, ctypes.c_double, *[ctypes.c_void_p] * 4]
    lib.qm_disk_walls_table.restype = None
    # (R, dt, out): the matched (mass, inertia) of a 6x6 resistance, the plugin's disk_walls re-matching
    lib.qm_matched_mass.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p]
    lib.qm_matched_mass.restype = None


def address(entry) -> int:
    """The address of a native entry point: a compiled function's (an int, as numba's cfuncs give), or
    the function of that name in this library (a str, as fluids.disk_walls.NATIVE_ENTRY)."""
    if isinstance(entry, str):
        return ctypes.cast(getattr(library(), entry), ctypes.c_void_p).value
    return int(entry)


if __name__ == "__main__":
    print(library()._name, file=sys.stderr)
