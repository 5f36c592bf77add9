"""`python -m quadroar_mj` and the `quadroar` console script."""

import signal
import sys

#: Signals that arrived while the modules were still importing, in order.
_PENDING: list[int] = []


def _defer(signum, frame):
    """While numpy, numba and mujoco import, a signal is only noted: raised there, KeyboardInterrupt can
    land inside a ctypes callback (where Python swallows it, and the run goes on) or in a C module's
    initialisation. The command line handles the noted signal as soon as it starts."""
    _PENDING.append(signum)


def main() -> int:
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _defer)
    from .cli import main as cli_main

    # cli.main puts its own handlers in place; a signal before then is noted here too, and handled there
    return cli_main(exiting=True, pending=_PENDING)


if __name__ == "__main__":
    sys.exit(main())
