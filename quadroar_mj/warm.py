"""Kernels compiled side by side on a first run: a helper process compiles the kernels a run needs next
while this one compiles the ones it needs first, on the machine's other core.

A first run (an empty kernel cache) compiled its kernels one after another, though most are independent:
the paper's Magnus composition (lie.compose_magnus, 3.5 s) waited for the twists (resistance.body_twist,
3.5-5 s) or for a coupled fluid's resistance (oseen's: 10 s), the Stokes model's Cholesky solve (5 s)
for its quadratures and disk_walls's Schur complement (11 s) for its table (14 s), only because one
process compiled them in turn. ``start`` launches ``python -m quadroar_mj.warm NAME...``, which
compiles the named kernels (KERNELS: each with the argument types the package calls it with) into numba's
on-disk cache and prints each name once it is cached; ``wait`` blocks until the helper has printed a
name, so that the run then loads that kernel from the cache instead of compiling it a second time. A
kernel that the run reaches inside another kernel (the Stokes twists call the Cholesky solve and the 6x6
system) is found in the cache if the helper is done by then.

analytic.integrate starts the helper on its Magnus path (analytic.warm_kernels picks the kernels: the
fluid's own, FluidModel.warm_kernels; a coupled fluid's 6x6 twist; then the composition), the planner at its
start, and the analytic backend for a pose-dependent coupled fluid (its Runge-Kutta and Brownian paths).
Nothing happens when the kernels are cached (every run but the first), in a helper itself, or with
QUADROAR_NO_WARM=1 in the environment. A helper that fails or is slow costs nothing but its core: the run
compiles what it has not found (``wait`` gives up after WAIT_LIMIT seconds). A helper still compiling when
this process exits is stopped then.
"""

from __future__ import annotations

import atexit
import importlib
import os
import select
import subprocess
import sys
import threading
import time
from collections.abc import Callable

import numpy as np

#: The environment variable that turns the helper off (set in the helper itself).
DISABLE = "QUADROAR_NO_WARM"

#: The longest ``wait`` blocks for one kernel, in seconds.
WAIT_LIMIT = 60.0


def magnus_args() -> tuple:
    """lie.compose_magnus's arguments with the types analytic.integrate passes: the start (3,) and
    (4,), the steps (K,), the twists at the nodes (K, 3, 6), the record rows (K,) int64 and the outputs."""
    record = np.array([0, 1], dtype=np.int64)
    return (np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), np.full(2, 0.1), np.zeros((2, 3, 6)), record,
            np.empty((2, 3)), np.empty((2, 4)))  # fmt: skip


def coupled_twists_args() -> tuple:
    """analytic.twists_from_coupled's arguments as analytic._ShapeTwist passes them for a fluid's batch of
    resistances (FluidModel.swimmer_resistances): b, l, no frame, shapes and rates (M, 5), Rs (M, 24, 24),
    the twists (M, 6)."""
    return 5.0, 5.0, None, np.zeros((1, 5)), np.zeros((1, 5)), np.eye(24)[None], np.zeros((1, 6))


def coupled_twist_args() -> tuple:
    """resistance.twist_from_coupled's arguments with the types a coupled shape-only fluid's twists pass
    (analytic._ShapeTwist, a frameless swimmer): b, l, no frame, the shape and rates (5,), the coupled
    resistance (24, 24) (here the identity, whose 6x6 system is positive definite) and the twist (6,)."""
    return 5.0, 5.0, None, np.zeros(5), np.zeros(5), np.eye(24), np.zeros(6)


def cholesky_gram_args() -> tuple:
    """fluids.stokes.linalg.cholesky_solve_gram's arguments with the Stokes solver's types: A (n, n)
    (here the identity), B (n, m) and R (m, m), all C-contiguous."""
    return np.eye(6), np.ones((6, 2)), np.empty((2, 2))


def interacting_resistance_args() -> tuple:
    """mobility.interacting_resistance's arguments with the coupled models' types: each disk's own
    resistance (N, 6, 6) (here the identity), the couplings (3N, 3N) (none) and the result (6N, 6N)."""
    return np.stack([np.eye(6)] * 4), np.zeros((12, 12)), np.empty((24, 24))


#: name -> (the kernel's module in the package, its name there, its arguments); the helper calls it with
#: them. The modules are imported only when a kernel is asked for.
KERNELS: dict[str, tuple[str, str, Callable[[], tuple]]] = {
    "magnus": ("lie", "compose_magnus", magnus_args),
    "coupled_twist": ("resistance", "twist_from_coupled", coupled_twist_args),
    "coupled_twists": ("analytic", "twists_from_coupled", coupled_twists_args),
    "cholesky_gram": ("fluids.stokes.linalg", "cholesky_solve_gram", cholesky_gram_args),
    "interacting_resistance": ("mobility", "interacting_resistance", interacting_resistance_args),
}


def kernel(name: str):
    """The named kernel (KERNELS), a numba dispatcher."""
    module, attribute, _ = KERNELS[name]
    return getattr(importlib.import_module(f"{__package__}.{module}"), attribute)


_helper: subprocess.Popen | None = None
_asked: set[str] = set()  # what the helper was started for
_ready: set[str] = set()  # what it has cached
#: The process that started the helper (a forked child neither waits for it nor stops it), and the lock
#: that keeps threads (the analytic solver's batches) to one helper and one reader of its output.
_owner = 0
_lock = threading.Lock()


def cached(kernel) -> bool:
    """Whether the kernel (a numba dispatcher) is compiled in this process or has an entry in numba's
    cache; True where numba's cache cannot be read (then no helper is started)."""
    if kernel.signatures:
        return True
    try:
        return bool(kernel._cache._cache_file._load_index())
    except Exception:  # numba's cache internals differ: do not warm
        return True


def start(names, beside=None) -> bool:
    """Launch the helper for those of the named kernels (KERNELS) that are not cached; whether it did.
    beside: the kernel the caller compiles next, if known: only while it is not cached does the helper
    have anything to go beside (else the run would wait for the helper to compile what it would compile
    sooner itself)."""
    global _helper, _owner
    with _lock:
        if not names or os.environ.get(DISABLE) or (beside is not None and cached(beside)):
            return False
        if _helper is not None and (_owner != os.getpid() or _helper.poll() is None):
            return False  # one helper at a time (another once the last has ended: the planner's, say)
        todo = [name for name in names if not cached(kernel(name))]
        if not todo:
            return False
        if _helper is not None and _helper.stdout is not None:
            _helper.stdout.close()
        _helper = subprocess.Popen(
            [sys.executable, "-m", __name__, *todo],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=dict(os.environ, **{DISABLE: "1"}),
        )
        _owner = os.getpid()
        _asked.update(todo)
        return True


def wait(name: str) -> None:
    """Block until the helper has cached the named kernel, has ended, or WAIT_LIMIT seconds have passed;
    at once if no helper was started for that kernel."""
    if _helper is None or name in _ready or name not in _asked:
        return
    with _lock:
        helper = _helper
        if helper is None or _owner != os.getpid() or helper.stdout is None:
            return
        deadline = time.monotonic() + WAIT_LIMIT
        while name not in _ready:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([helper.stdout], [], [], left)[0]:
                return
            line = helper.stdout.readline()
            if not line:  # the helper ended
                return
            _ready.add(line.decode().strip())


def stop() -> None:
    """Stop the helper if it still runs (at exit)."""
    global _helper
    with _lock:
        helper, _helper = _helper, None
        if helper is not None and _owner == os.getpid():
            if helper.poll() is None:
                helper.kill()
                helper.wait()
            if helper.stdout is not None:
                helper.stdout.close()


def main(argv: list[str]) -> int:
    unknown = [name for name in argv if name not in KERNELS]
    if unknown or not argv:
        print(f"usage: python -m {__name__} NAME... (names: {', '.join(KERNELS)}); unknown: {unknown}", file=sys.stderr)
        return 2
    for name in argv:
        kernel(name)(*KERNELS[name][2]())
        print(name, flush=True)
    return 0


atexit.register(stop)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
