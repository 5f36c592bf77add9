"""What the commands share: their errors, the options they have in common (declared once, as parent
parsers), the reporter of progress and log lines, and the way from a command line to a checked run."""

from __future__ import annotations

import argparse
import contextlib
import sys
import threading
import time
from pathlib import Path

import numpy as np

from .. import runner, scenario
from ..trajectory import Trajectory, check_writable
from .signals import Interrupt

EXIT_USAGE = 2


class UsageError(Exception):
    """A command-line or scenario error: printed as one line on stderr, exit status 2."""


class CommandError(Exception):
    """A run that failed for a reason outside the user's input (a video encoder, a GL driver): exit 1."""


class Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _parent() -> Parser:
    return Parser(add_help=False)


#: The options several commands share, each declared once; a command lists the ones it takes.
SCENARIO = _parent()
SCENARIO.add_argument("scenario", help="scenario YAML file, or a gallery name (quadroar gallery)")
SCENARIO.add_argument(
    "--set",
    action="append",
    metavar="KEY=VALUE",
    help="override a scenario key: dotted key, YAML value (repeatable), e.g. --set duration.periods=50",
)
#: plot, render and compare also take a saved trajectory (.npz or .csv written by run) in its place.
SAVED = _parent()
SAVED.add_argument(
    "scenario",
    help="scenario YAML file, a gallery name (quadroar gallery), or a trajectory saved by quadroar run (.npz, "
    ".csv: replayed, not run again)",
)
SAVED._add_action(next(a for a in SCENARIO._actions if a.dest == "set"))  # the one --set (as parents share it)

QUIET = _parent()
QUIET.add_argument("--quiet", "-q", action="store_true", help="no progress bar or log lines")
#: sweep and ensemble: the local cluster's size.
WORKERS = _parent()
WORKERS.add_argument("--workers", type=int, default=None, help="local worker processes (default: the machine's cores)")
BACKEND = _parent()
BACKEND.add_argument(
    "--backend",
    choices=tuple(runner.BACKENDS),
    default=None,
    help="the backend to run (default: render, mujoco; the others, analytic in free space and mujoco, which "
    "has contact, in scenes with walls)",
)


class Reporter:
    """Progress bars and log lines on stderr, in one place (in the style of OpenMM's reporters): log lines
    go above an open bar, not through it; nothing is shown when quiet. Every progress update is also a
    point where a pending Ctrl-C or SIGTERM stops the command (Interrupt.check)."""

    def __init__(self, quiet: bool = False):
        self.quiet = quiet
        self.bars: list = []

    def log(self, message: str) -> None:
        if self.quiet:
            return
        if self.bars:
            from tqdm import tqdm

            tqdm.write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr)

    @contextlib.contextmanager
    def progress(self, desc: str):
        """A bar over [0, 1] fed with fractions done: ``with reporter.progress(desc) as update: ...``."""
        if self.quiet:
            yield lambda fraction: Interrupt.check()
            return
        from tqdm import tqdm

        bar = tqdm(
            total=1000,
            desc=desc,
            unit="‰",
            leave=False,
            file=sys.stderr,
            mininterval=0.5,
            disable=None,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}",
        )
        self.bars.append(bar)

        def update(fraction):
            Interrupt.check()
            bar.update(int(round(1000 * fraction)) - bar.n)

        try:
            yield update
        finally:
            bar.close()
            self.bars.remove(bar)


def simulate(scn: scenario.Scenario, backend: str, reporter: Reporter, *, t: np.ndarray | None = None) -> Trajectory:
    """runner.run with the reporter's progress bar and log lines; a failed run is a CommandError. It runs
    on a worker thread (Interrupt.waiting), so that a signal stops it at once, while it compiles too."""
    with reporter.progress(f"{backend} {Path(scn.source).name if scn.source else ''}".strip()) as update:
        try:
            log = None if reporter.quiet else reporter.log
            return Interrupt.waiting(runner.run, scn, backend, t=t, progress=update, log=log)
        except runner.RunError as err:
            raise CommandError(str(err)) from None


#: Seconds of compiling after which the warm-up says what it is doing (before it is done).
ANNOUNCE_AFTER = 1.0


def warm_up(scn: scenario.Scenario, backend: str, reporter: Reporter) -> None:
    """Run the first samples of a scenario once, untimed, so that the compiled kernels (numba, the native
    library) are built before the solver is timed. When kernels are compiled (numba's compile events:
    the first run only, they are cached on disk), say so once they have taken ANNOUNCE_AFTER seconds,
    while the user waits, and how long they took at the end; a run whose kernels are cached says
    nothing, however long its first samples take."""
    from numba.core import event

    start = time.perf_counter()
    compiles = [0]
    announced = threading.Event()

    def announce():
        if compiles[0] and not announced.is_set():
            announced.set()
            reporter.log(f"{backend}: compiling the kernels this run needs (first run only: they are cached on disk)")

    class Compiles(event.Listener):
        def on_start(self, ev):
            compiles[0] += 1
            if time.perf_counter() - start > ANNOUNCE_AFTER:
                announce()

        def on_end(self, ev):
            pass

    timer = threading.Timer(ANNOUNCE_AFTER, announce)
    timer.daemon = True
    timer.start()
    try:
        with event.install_listener("numba:compile", Compiles()), contextlib.suppress(CommandError):
            simulate(scn, backend, Reporter(quiet=True), t=scn.sample_times()[:3])  # the timed run reports failures
    finally:
        timer.cancel()
    if announced.is_set():
        reporter.log(f"{backend}: compiled the kernels in {time.perf_counter() - start:.1f} s (first run only)")


def backend(args, scn: scenario.Scenario, reporter: Reporter) -> str:
    """--backend, or the one the scene needs: analytic in free space, MuJoCo (contact) with walls."""
    if args.backend is not None:
        return args.backend
    name = runner.default_backend(scn)
    if scn.brownian and scn.has_walls:
        title = runner.get_backend(name).title
        reporter.log(f"scene {scn.scene}: the {title} backend (Brownian dynamics; the walls repel the disks)")
    elif scn.has_walls:
        without = " or ".join(f"--backend {n}" for n, b in runner.BACKENDS.items() if not b.contact)
        title = runner.get_backend(name).title
        reporter.log(f"scene {scn.scene}: the {title} backend (contact); {without} stops at the first contact")
    return name


def load(args) -> scenario.Scenario:
    """The scenario of a command: a path or a gallery name, with the --set overrides. Reading it plans a
    pulsed program (the waypoint planner, seconds for a long path) with no progress to report: a signal
    stops it at once."""
    import mujoco  # noqa: F401 (reading a scene imports it: a signal must not land in its C initialisation)

    with Interrupt.immediate():
        return scenario.load(args.scenario, overrides(args.set or ()))


def load_saved(args):
    """(scenario, trajectory) of a saved trajectory named on the command line, or None if it names a
    scenario: a file that is not a saved trajectory is one line, exit status 2."""
    from .. import replay

    if not replay.is_saved(args.scenario):
        return None
    if args.set:
        raise UsageError(f"--set: {args.scenario} is a finished run; set keys on its scenario and run it again")
    if getattr(args, "backend", None) is not None:  # the commands that take --backend
        raise UsageError(f"--backend: {args.scenario} is a saved run; it is not run again")
    import mujoco  # noqa: F401 (reading a scene imports it: a signal must not land in its C initialisation)

    try:
        with Interrupt.immediate():
            return replay.load(args.scenario)
    except replay.ReplayError as err:
        raise UsageError(one_line(err)) from None


def overrides(items) -> dict:
    """--set KEY=VALUE (dotted keys, YAML values), in order."""
    out = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise UsageError(f"--set {item}: expected KEY=VALUE, e.g. --set duration.periods=50")
        try:
            out[key.strip()] = scenario.parse_text(text, "--set")
        except scenario.ScenarioError as err:
            raise UsageError(f"--set {item}: the value is {err.message}") from None
    return out


def check_file(option: str, path: str, suffixes: tuple[str, ...]) -> Path:
    """An output file the command can write: its suffix one of suffixes, its folder there."""
    out = Path(path)
    if out.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {path}: expected a file name ending in {' or '.join(suffixes)}")
    try:
        if not out.parent.is_dir():
            raise UsageError(f"{option} {path}: the folder {str(out.parent)!r} does not exist; create it first")
        if out.is_dir():
            raise UsageError(f"{option} {path}: is a folder; expected a file name ending in {' or '.join(suffixes)}")
        check_writable(out)
    except OSError as err:
        raise UsageError(f"{option} {path}: cannot be written: {err.strerror or err}") from None
    return out


@contextlib.contextmanager
def writing(option: str, path):
    """Around the writing of an output: a signal stops it at once (the atomic write leaves nothing), and a
    write that fails (a full disk, a file-size limit) is one line naming the option, exit status 2."""
    try:
        with Interrupt.immediate():
            yield
    except OSError as err:
        raise UsageError(f"{option} {path}: cannot be written: {err.strerror or err}") from None


def check_folder(option: str, path: str, *, make: bool = True) -> Path:
    """An output folder, made if missing (its parent must exist); make=False: checked only, for a command
    that makes it when it writes (so that a refused input leaves no empty folder behind)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{option} {path}: exists and is not a folder")
    if not out.parent.is_dir():
        raise UsageError(f"{option} {path}: the folder {str(out.parent)!r} does not exist; create it first")
    if make:
        out.mkdir(exist_ok=True)
    return out


def sweep_libraries() -> None:
    """Sweeps need the sweep extra: a UsageError that says how to install it."""
    try:
        import dask.distributed  # noqa: F401
        import xarray  # noqa: F401
        import zarr  # noqa: F401
    except ImportError as err:
        raise UsageError(
            f"sweeps need Dask, xarray and Zarr ({err.name} is missing): pip install 'quadroar-mj[sweep]'"
        ) from None


def one_line(err: BaseException) -> str:
    """An error message on one line: newlines from a key, a file name or a library shown as \\n."""
    return str(err).replace("\r", "\\r").replace("\n", "\\n")


def scenario_dir() -> Path:
    from ..paths import SCENARIOS

    return SCENARIOS


def store(args) -> Path:
    """-o of sweep and ensemble: a folder ending in .zarr whose parent exists (a name of its own for a dry
    run)."""
    if args.out is None and not args.dry_run:
        raise UsageError("-o/--out is required (a folder ending in .zarr), unless --dry-run")
    out = Path(args.out or "dry-run.zarr")
    if out.suffix != ".zarr":
        raise UsageError(f"-o {args.out}: expected a folder name ending in .zarr")
    if not out.parent.is_dir():
        raise UsageError(f"-o {args.out}: the folder {str(out.parent)!r} does not exist; create it first")
    return out
