"""Ctrl-C and SIGTERM for the command line: noted when they arrive, raised at the next safe point."""

from __future__ import annotations

import contextlib
import signal
import threading


class Terminated(BaseException):
    """SIGTERM, as KeyboardInterrupt is SIGINT: unwinds (removing temporary outputs) to exit status 143."""


class Interrupt:
    """Ctrl-C and SIGTERM, deferred to a safe point: an exception raised while a compiled kernel returns
    (numba, mujoco) would surface as a SystemError. The first signal sets a flag that the next progress
    update (every chunk of work) turns into KeyboardInterrupt (SIGINT) or Terminated (SIGTERM); a second
    one interrupts at once. Once one is raised the command is unwinding to its exit: later signals are
    let go, so that none can land in the handlers that clean up and report."""

    requested = False
    raised = False
    signum = signal.SIGINT
    immediate_mode = False

    @classmethod
    def reset(cls) -> None:
        cls.requested = cls.raised = cls.immediate_mode = False

    @classmethod
    def handler(cls, signum, frame):
        if cls.raised:
            return
        if cls.requested or cls.immediate_mode:
            cls.raise_now(signum)
        cls.requested, cls.signum = True, signum

    @classmethod
    @contextlib.contextmanager
    def immediate(cls):
        """A block of plain Python work (writing an output) that a signal interrupts at once, not at the
        next progress update: there is none inside it, and no compiled kernel to return through."""
        cls.check()
        cls.immediate_mode = True
        try:
            yield
        finally:
            cls.immediate_mode = False

    @classmethod
    def check(cls):
        if cls.requested and not cls.raised:
            cls.raise_now(cls.signum)

    @classmethod
    def reraise(cls):
        """The interrupt that was asked for, raised (again: it may be unwinding already)."""
        cls.raise_now(cls.signum)

    @classmethod
    def waiting(cls, fn, *args, poll: float = 0.05, **kwargs):
        """fn(*args, **kwargs) on a worker thread while this one waits for it, turning a signal into
        KeyboardInterrupt or Terminated within `poll` seconds. A run's first work is compiling kernels
        (numba's passes, then seconds of LLVM in C with no progress update: 9 s to honour a Ctrl-C on a
        fresh install); while it compiles there is no safe point in the thread that compiles, but the
        waiting thread is one. The worker is a daemon: an interrupted command returns its exit status while
        the worker's compile is abandoned with the process. fn's own exceptions are raised here."""
        out: dict = {}

        def work():
            try:
                out["value"] = fn(*args, **kwargs)
            except BaseException as err:  # noqa: BLE001 (raised again on the waiting thread)
                out["error"] = err

        worker = threading.Thread(target=work, name="quadroar-run", daemon=True)
        worker.start()
        while worker.is_alive():
            worker.join(poll)
            cls.check()
        if "error" in out:
            raise out["error"]
        return out["value"]

    @classmethod
    def raise_now(cls, signum):
        cls.raised = True
        raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt


def exit_status(err: BaseException) -> tuple[str, int] | None:
    """(the word, the exit status) of an interrupt, also one nested in SystemErrors (a second signal inside
    a compiled kernel: numba may nest them); None for anything else."""
    cause = err
    while isinstance(cause, SystemError):
        cause = cause.__cause__ or cause.__context__
    if isinstance(cause, Terminated):
        return "terminated", 143
    if isinstance(cause, KeyboardInterrupt):
        return "interrupted", 130
    return None
