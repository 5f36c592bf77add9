"""`python -m quadroar_mj` and the `quadroar` console script."""

import signal
import sys


def _terminated(signum, frame):
    raise SystemExit(143)


def main() -> int:
    # A signal while numpy, numba and mujoco are still importing must not print a traceback either.
    signal.signal(signal.SIGTERM, _terminated)
    try:
        from .cli import main as cli_main
    except KeyboardInterrupt:
        print("quadroar: interrupted; no output written", file=sys.stderr)
        return 130
    except SystemExit as err:
        if err.code == 143:
            print("quadroar: terminated; no output written", file=sys.stderr)
        raise
    return cli_main(exiting=True)


if __name__ == "__main__":
    sys.exit(main())
