"""The `quadroar` command line: one module per command, the options they share declared once
(``common``: parent parsers and the reporter), signals handled at safe points (``signals``).

A new command is a module here with ``add(subparsers)`` and ``main(args) -> exit status``, and one entry
in COMMANDS.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import warnings

from .. import __version__, scenario
from . import (
    common,
    compare,
    demo,
    ensemble,
    figures,
    flow,
    follow,
    gallery,
    optimize,
    orbit,
    plot,
    render,
    run,
    scale,
    signals,
    sweep,
    view,
)
from .common import EXIT_USAGE, CommandError, UsageError
from .signals import Interrupt, Terminated

#: The commands, in the order of the help text.
COMMANDS = (
    run,
    render,
    view,
    plot,
    flow,
    orbit,
    figures,
    compare,
    optimize,
    sweep,
    ensemble,
    follow,
    scale,
    gallery,
    demo,
)

__all__ = ["main", "build_parser", "COMMANDS", "EXIT_USAGE", "UsageError", "CommandError"]


def build_parser() -> common.Parser:
    parser = common.Parser(
        prog="quadroar",
        description="The Quadroar low-Reynolds-number swimmer: analytic resistive model and MuJoCo simulation.",
    )
    parser.add_argument("--version", action="version", version=f"quadroar-mj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=common.Parser)
    for command in COMMANDS:
        command.add(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings (the regime's, mostly) as one line for the user, not as a source location."""
    print(f"quadroar: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None, *, exiting: bool = False, pending: list[int] | None = None) -> int:
    """Run the command line; returns the exit status. exiting: the process ends right after (the console
    script), so signals are ignored from the end of the command on instead of restored: a second Ctrl-C
    or SIGTERM arriving then cannot turn the clean exit status into death by signal. pending: signals
    that arrived before (while the modules imported; __main__ notes them), handled first."""
    parser = build_parser()
    Interrupt.reset()
    main_thread = threading.current_thread() is threading.main_thread()
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    if main_thread:
        for sig in previous:
            signal.signal(sig, Interrupt.handler)
    try:
        if pending:
            Interrupt.requested, Interrupt.signum = True, pending[0]
            Interrupt.check()
        args = parser.parse_args(argv)
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return args.func(args)
    except (UsageError, scenario.ScenarioError) as err:
        print(f"quadroar: error: {common.one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    except CommandError as err:
        print(f"quadroar: error: {common.one_line(err)}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, Terminated, SystemError) as err:
        status = signals.exit_status(err)
        if status is None:  # a SystemError that no signal caused
            raise
        print(f"quadroar: {status[0]}; no output written", file=sys.stderr)
        return status[1]
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    finally:
        if main_thread:
            for sig, handler in previous.items():
                signal.signal(sig, signal.SIG_IGN if exiting else handler)
