"""The package's numba options, in one place: how every compiled kernel is built, and the fastmath policy.

Every kernel is compiled with ``cache=True`` (on disk, so that a second process starts fast), ``nogil=True``
(the analytic solver's batches and MuJoCo's runs at halved steps go side by side on threads) and numpy's
error model (a division by zero gives inf or nan, which the runner's finiteness check then reports, instead
of raising inside a kernel, which numba cannot unwind cheaply). Importing this module drops the cached
kernels beside the sources when any kernel module changed since they were compiled (refresh_cache): numba
itself checks only each kernel's own file.

Floating-point freedoms (``fastmath``), three levels, each kernel at the lowest that it needs:

1. ``EXACT`` (the default): IEEE arithmetic. The paper's model and its 6x6 solve, the walls' sphere
   factors, the Magnus composition, the near-wall solver's rules and its checks, and every kernel that tests
   its inputs for NaN or inf (a test that fast-math may fold away).
2. ``REASSOC``: fused multiply-adds, reassociated (vectorised) sums, reciprocals, no signed zeros; NaN and
   inf keep their meaning. The coupled models' hot kernels (the resistance table's lookups, the Schur
   complement, the wall images' kernels): they test for non-finite values and must keep those tests.
3. ``FINITE``: all of LLVM's freedoms, no-NaN and no-inf included. Only the Stokes model's Galerkin
   kernels (``stokes`` and ``stokes_walls``: the quadrature sums, the blocks, the Cholesky factors). Their
   inputs are quadrature nodes and weights and the disks' poses, finite by construction; their only tests
   are comparisons of finite numbers (a Cholesky pivot that is not positive), which keep their meaning. A
   non-finite pose would come out as a non-finite resistance, and the runner stops a trajectory that is
   not finite.

A kernel's results depend on its level (reassociated sums round differently), so a level is part of the
kernel's definition, as its arithmetic is: changing one changes the paths to round-off.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
from collections.abc import Callable
from pathlib import Path

import numba

#: The package's sources, and the file beside numba's in-tree cache (each module's __pycache__) that records
#: which sources the cached kernels were compiled from (refresh_cache).
PACKAGE = Path(__file__).resolve().parent
CACHE_MARK = "numba-sources.sha256"
_KERNEL_SOURCE = re.compile(r"@jit\.|jit\.(kernel|helper|entry)|native_entry|import numba")


def sources_digest(root: Path = PACKAGE) -> str:
    """A digest of the modules under root that define or call compiled kernels (their text)."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        text = path.read_bytes()
        if _KERNEL_SOURCE.search(text.decode("utf-8", "replace")):
            h.update(str(path.relative_to(root)).encode() + b"\0" + text)
    return h.hexdigest()


def refresh_cache(root: Path = PACKAGE) -> bool:
    """Drop numba's cached kernels beside the sources if any kernel module changed since they were compiled;
    returns whether it did. numba checks a cached kernel against its own module's file only, so a kernel
    that inlines a helper from another module (resistance.py's into the solvers') would keep the old helper
    after that module alone changed (numba issue 1833, a documented limitation): a silent wrong result in a
    checkout that is pulled or edited. A fresh install has new files everywhere and loses nothing. Read-only
    trees are left alone."""
    mark = root / "__pycache__" / CACHE_MARK
    digest = sources_digest(root)
    try:
        if mark.is_file() and mark.read_text().strip() == digest:
            return False
        for cached in [*root.rglob("__pycache__/*.nbi"), *root.rglob("__pycache__/*.nbc")]:
            cached.unlink(missing_ok=True)
        mark.parent.mkdir(parents=True, exist_ok=True)
        tmp = mark.with_name(f"{CACHE_MARK}.{os.getpid()}.tmp")
        tmp.write_text(digest + "\n")
        tmp.replace(mark)
    except OSError:
        return False
    return True


refresh_cache()


EXACT: frozenset[str] = frozenset()
REASSOC: frozenset[str] = frozenset({"contract", "reassoc", "nsz", "arcp"})
FINITE: frozenset[str] = frozenset({"fast"})

_LEVELS = {EXACT: False, REASSOC: set(REASSOC), FINITE: True}


def kernel(fn: Callable | None = None, *, fastmath: frozenset[str] = EXACT, inline: bool = False):
    """The package's numba.njit: ``@kernel``, or ``@kernel(fastmath=REASSOC, inline=True)``.

    inline: a small helper inlined into its callers by numba (its own compiled form is not called)."""
    if fastmath not in _LEVELS:
        raise ValueError(f"fastmath: expected jit.EXACT, jit.REASSOC or jit.FINITE, got {fastmath!r}")
    options = {"cache": True, "nogil": True, "error_model": "numpy"}
    if fastmath != EXACT:
        options["fastmath"] = _LEVELS[fastmath]
    if inline:
        options["inline"] = "always"
    decorate = numba.njit(**options)
    return decorate if fn is None else decorate(fn)


def helper(fn: Callable) -> Callable:
    """A small IEEE helper inlined into the kernels that call it (``kernel(fn, inline=True)``)."""
    return kernel(fn, inline=True)


def entry(signature) -> Callable:
    """A C entry point with the given numba signature (MuJoCo's native callback calls it by address)."""
    return numba.cfunc(signature, nopython=True, cache=True)


def native_entry(signature):
    """Decorator: the function as a C entry point for MuJoCo's native callback (a numba cfunc), compiled
    on first use rather than at import (cached on disk like the kernels): ``f()`` is the compiled CFunc,
    ``f().address`` its address. Importing the package stays cheap in a fresh environment."""

    def wrap(py):
        @functools.cache
        def compiled():
            return entry(signature)(py)

        compiled.__doc__, compiled.__name__, compiled.__wrapped__ = py.__doc__, py.__name__, py
        return compiled

    return wrap


# --- the native entry points' signatures (mj/native/drag.c calls them; no GIL, no Python) ------------
F64P = numba.types.CPointer(numba.types.float64)


#: A per-disk model's entry point (qm_resistance_fn): radius, mu, the site matrix (9, row major, columns
#: the disk axes), the centre (3), the model's params and their count, and out: the disk's 6x6 world
#: resistance, row major.
RESISTANCE_SIG = numba.types.void(numba.types.float64, numba.types.float64, F64P, F64P, F64P, numba.types.int32, F64P)


#: A coupled model's entry point (qm_coupled_fn): n disks, radii (n,), mu, site matrices (n x 9),
#: centres (n x 3), twists (n x 6: each disk's world velocity and angular velocity), the model's params and
#: their count; out: the wrench R twist (n x 6, force then torque) and R's diagonal blocks (n x 36, row
#: major; the matched inertia's), R the full (6n x 6n) world resistance (interacting_wrench,
#: wrench_from_resistance). The entry point of a model that is not pose dependent, whose inertia is never
#: re-matched, may leave the blocks NaN (stokes in free space: one solve for R twist, no R).
COUPLED_SIG = numba.types.void(
    numba.types.int32,
    F64P,
    numba.types.float64,
    F64P,
    F64P,
    F64P,
    F64P,
    numba.types.int32,
    F64P,
    F64P,
)


#: A coupled model's R itself (fluids.base.FluidModel.native_resistance_entry), where it is compiled rather
#: than in the native library: n disks, radii (n,), mu, site matrices (n x 9), centres (n x 3), the
#: model's params and their count; out: R (6n x 6n, row major). Returns 0 where it did.
FULL_RESISTANCE_SIG = numba.types.int32(
    numba.types.int32, F64P, numba.types.float64, F64P, F64P, F64P, numba.types.int32, F64P
)


#: A rod's principal resistances (qm_rod_fn): mu, radius, length; out (4): along, across, turn, spin.
ROD_SIG = numba.types.void(numba.types.float64, numba.types.float64, numba.types.float64, F64P)
