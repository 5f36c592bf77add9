"""`python -m quadroar_mj` and the `quadroar` console script."""

import sys


def main() -> int:
    # Ctrl-C while numpy, numba and mujoco are still importing must not print a traceback either.
    try:
        from .cli import main as cli_main
    except KeyboardInterrupt:
        print("quadroar: interrupted; no output written", file=sys.stderr)
        return 130
    return cli_main()


if __name__ == "__main__":
    sys.exit(main())
