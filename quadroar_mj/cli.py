"""The `quadroar` command line: run scenarios, and the demo of the README's quickstart."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import signal
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np

from . import __version__, paper, rendering, runner, scenario
from .trajectory import WRITERS, Trajectory, atomic_output, check_writable

EXIT_USAGE = 2
BACKENDS = tuple(runner.BACKENDS)


class UsageError(Exception):
    """A command-line or scenario error: printed as one line on stderr, exit status 2."""


class CommandError(Exception):
    """A run that failed for a reason outside the user's input (a video encoder, a GL driver): exit 1."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(f"{message} (see '{self.prog} --help')")


class Terminated(BaseException):
    """SIGTERM, as KeyboardInterrupt is SIGINT: unwinds (removing temporary outputs) to exit status 143."""


class _Interrupt:
    """Ctrl-C and SIGTERM, deferred to a safe point: an exception raised while a compiled kernel returns
    (numba, mujoco) would surface as a SystemError. The first signal sets a flag that the next progress
    update (every chunk of work) turns into KeyboardInterrupt (SIGINT) or Terminated (SIGTERM); a second
    one interrupts at once. Once one is raised the command is unwinding to its exit: later signals are
    let go, so that none can land in the handlers that clean up and report."""

    requested = False
    raised = False
    signum = signal.SIGINT

    @classmethod
    def handler(cls, signum, frame):
        if cls.raised:
            return
        if cls.requested:
            cls._raise(signum)
        cls.requested, cls.signum = True, signum

    @classmethod
    def check(cls):
        if cls.requested and not cls.raised:
            cls._raise(cls.signum)

    @classmethod
    def reraise(cls):
        """The interrupt that was asked for, raised (again: it may be unwinding already)."""
        cls._raise(cls.signum)

    @classmethod
    def _raise(cls, signum):
        cls.raised = True
        raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt


_BARS: list = []  # the progress bars open now: log lines go above them (tqdm.write), not through them


def _progress(quiet: bool, desc: str):
    """(update, close): a tqdm bar over [0, 1] fed with fractions done (no bar when quiet); either way each
    update is a point where a pending Ctrl-C stops the run."""
    if quiet:
        return (lambda fraction: _Interrupt.check()), lambda: None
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
    _BARS.append(bar)

    def update(fraction):
        _Interrupt.check()
        bar.update(int(round(1000 * fraction)) - bar.n)

    def close():
        bar.close()
        _BARS.remove(bar)

    return update, close


def simulate(scn: scenario.Scenario, backend: str, *, quiet: bool = True, t: np.ndarray | None = None) -> Trajectory:
    """runner.run with a progress bar and log lines (unless quiet); a failed run is a CommandError."""
    update, close = _progress(quiet, f"{backend} {Path(scn.source).name if scn.source else ''}".strip())
    try:
        return runner.run(scn, backend, t=t, progress=update, log=None if quiet else _log)
    except runner.RunError as err:
        raise CommandError(str(err)) from None
    finally:
        close()


def _log(message: str) -> None:
    if _BARS:
        from tqdm import tqdm

        tqdm.write(message, file=sys.stderr)
    else:
        print(message, file=sys.stderr)


def _warm_up(scn: scenario.Scenario, backend: str, quiet: bool) -> None:
    """Run the first samples of a scenario once, untimed, so that the compiled kernels (numba, the native
    callback) are built before the solver is timed; say so when that took a while (the first run only:
    both are cached)."""
    start = time.perf_counter()
    with contextlib.suppress(CommandError):  # the timed run reports any failure itself
        simulate(scn, backend, quiet=True, t=scn.sample_times()[:3])
    if not quiet and time.perf_counter() - start > 1.0:
        _log(f"{backend}: compiled the kernels in {time.perf_counter() - start:.1f} s (first run only)")


def _backend(args, scn: scenario.Scenario) -> str:
    """--backend, or the one the scene needs: analytic in free space, MuJoCo (contact) with walls."""
    if args.backend is not None:
        return args.backend
    name = runner.default_backend(scn)
    if name == "mujoco" and not args.quiet:
        _log(f"scene {scn.scene}: the MuJoCo backend (contact); --backend analytic stops at the first contact")
    return name


def _load(args) -> scenario.Scenario:
    """The scenario of a command: a path or a gallery name, with the --set overrides."""
    return scenario.load(args.scenario, _overrides(args.set or ()))


def _overrides(items) -> dict:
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


def cmd_run(args) -> int:
    scn = _load(args)
    out = _check_file("--out", args.out, tuple(WRITERS))
    backend = _backend(args, scn)
    _warm_up(scn, backend, args.quiet)
    traj = simulate(scn, backend, quiet=args.quiet)
    elapsed = traj.metadata["wall_time_s"]
    _Interrupt.check()  # a Ctrl-C during the last chunk: write nothing
    traj.save(out)
    if not args.quiet:
        x = traj.position[-1]
        _log(
            f"{backend}: {traj.t.size} samples over t = {traj.t[-1]:.6g} "
            f"({traj.t[-1] / scn.program.period:.6g} periods) in {elapsed:.2f} s; "
            f"final X_c = ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}); wrote {out}"
        )
    return 0


DEMO_SCENARIOS = ("fig4_k2.yaml", "fig5a.yaml")


def _scenario_dir() -> Path:
    from .paths import SCENARIOS

    return SCENARIOS


def _plot_projection(traj: Trajectory, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(traj.position[:, 0], traj.position[:, 2], lw=0.6)
    ax.set_xlabel("$X_1$")
    ax.set_ylabel("$X_3$")
    ax.set_aspect("equal")
    ax.set_title(title)
    fig.tight_layout()
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def cmd_demo(args) -> int:
    outdir = _check_folder("--out", args.out)
    folder = _scenario_dir()
    summary = {}
    for name in DEMO_SCENARIOS:
        path = folder / name
        if not path.is_file():
            raise UsageError(f"demo scenario {path} is missing: run the demo from a checkout of the repository")
        scn = scenario.load(path)
        backends = ("analytic", "mujoco") if name == "fig4_k2.yaml" else ("analytic",)
        for backend in backends:
            _warm_up(scn, backend, args.quiet)
            traj = simulate(scn, backend, quiet=args.quiet)
            elapsed = traj.metadata["wall_time_s"]
            stem = outdir / f"{path.stem}_{backend}"
            _Interrupt.check()
            traj.save(stem.with_suffix(".npz"))
            traj.save(stem.with_suffix(".csv"))
            periods = float(traj.t[-1] / scn.program.period)
            summary[f"{name}:{backend}"] = {
                "periods": periods,
                "wall_time_s": elapsed,
                "final_position": traj.position[-1].tolist(),
            }
            print(
                f"{name} [{backend}]: {periods:g} periods in {elapsed:.2f} s, final X_c = "
                f"{np.array2string(traj.position[-1], precision=5)} -> {stem}.npz, .csv"
            )
            if name == "fig4_k2.yaml":
                T = scn.program.period
                step = np.interp([T, 2 * T], traj.t, traj.position[:, 2])
                exact = paper.k2_step(scn.program.s0)
                summary[f"{name}:{backend}"]["step_per_period"] = step[1] - step[0]
                print(
                    f"  k = 2 step per period: {step[1] - step[0]:.12f} (paper: -(5 - 2 sqrt 6) pi s0 = {exact:.12f})"
                )
            if name == "fig5a.yaml":
                _plot_projection(traj, outdir / "fig5a.png", "Fig. 5(a): eps = 0.007, 2010 periods")
                print(f"  wrote {outdir / 'fig5a.png'}")
    with atomic_output(outdir / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2))
    print(f"wrote {outdir / 'summary.json'}")
    return 0


def _check_file(option: str, path: str, suffixes: tuple[str, ...]) -> Path:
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


def _check_folder(option: str, path: str) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"{option} {path}: exists and is not a folder")
    if not out.parent.is_dir():
        raise UsageError(f"{option} {path}: the folder {str(out.parent)!r} does not exist; create it first")
    out.mkdir(exist_ok=True)
    return out


_OPTIONS = {"fps": "--fps", "speed": "--speed", "max_frames": "--max-frames"}


def cmd_render(args) -> int:
    out = _check_file("-o", args.out, (".mp4", ".gif"))
    scn = _load(args)
    try:
        t = rendering.frame_times(scn, fps=args.fps, speed=args.speed, max_frames=args.max_frames, names=_OPTIONS)
    except ValueError as err:
        raise UsageError(str(err)) from None
    try:
        rendering.ensure_gl(log=None if args.quiet else _log)
    except rendering.RenderError as err:
        raise UsageError(str(err)) from None
    if not args.quiet:
        first = ""
        backend, periods = runner.get_backend(args.backend), t[-1] / scn.program.period
        seconds = backend.seconds(scn, periods)
        if seconds is not None:  # the run at the frames' times comes first
            _, steps = backend.steps(scn, periods)
            first = (
                f", after the {backend.name} run (at least {steps:.3g} steps, about {seconds:.0f} s with the "
                "paper's drag; interacting and near-wall fluids cost more a step)"
            )
        _log(f"render: {t.size} frames ({t.size / args.fps:.1f} s of video); about {t.size / 50:.0f} s on a CPU{first}")
    traj = simulate(scn, args.backend, quiet=args.quiet, t=t)
    preset = rendering.PRESETS[args.preset]
    update, close = _progress(args.quiet, f"render {out.name}")
    start = time.perf_counter()
    try:
        count = rendering.encode(
            scn, traj, out, preset=args.preset, camera=args.camera, fps=args.fps, progress=lambda n: update(n / t.size)
        )
    except rendering.RenderError as err:
        if _Interrupt.requested:  # Ctrl-C from a terminal reaches ffmpeg too, which then fails the write
            _Interrupt.reraise()
        raise CommandError(str(err)) from None
    finally:
        close()
    elapsed = time.perf_counter() - start
    if not args.quiet:
        _log(
            f"render: {count} frames ({preset.width}x{preset.height}, {args.preset}) in {elapsed:.1f} s "
            f"({count / elapsed:.0f} frames/s) -> {out}"
        )
    return 0


def cmd_plot(args) -> int:
    from . import plots

    out = _check_file("-o", args.out, (".png", ".svg", ".pdf"))
    if Path(args.scenario).suffix == ".zarr":
        return _plot_sweep(args, out)
    for option in ("var", "component", "x", "y", "over"):
        if getattr(args, option) is not None:
            raise UsageError(f"--{option}: a setting of a sweep's maps (plot SWEEP.zarr), not of a scenario's plot")
    scn = _load(args)
    backend = _backend(args, scn)
    traj = simulate(scn, backend, quiet=args.quiet)
    title = f"{Path(args.scenario).stem} ({backend}, {traj.t[-1] / scn.program.period:.4g} periods)"
    plots.save_figure(plots.projections(traj, title), out.with_suffix(""), formats=(out.suffix[1:],))
    if not args.quiet:
        _log(f"plot: wrote {out}")
    return 0


def _plot_sweep(args, out: Path) -> int:
    """plot SWEEP.zarr: maps of a recorded quantity over two of the sweep's axes."""
    from . import plots, sweeps

    if args.set:
        raise UsageError("--set: a sweep's maps read a finished sweep; set keys in the sweep file")
    _sweep_libraries()
    try:
        ds = sweeps.open_dataset(args.scenario)
    except (OSError, ValueError, KeyError) as err:
        raise UsageError(f"{args.scenario}: not a sweep's store ({_one_line(err)})") from None
    try:
        fig = plots.atlas(
            ds, var=args.var or "mean_velocity", component=args.component or "norm", x=args.x, y=args.y, over=args.over
        )
    except ValueError as err:
        raise UsageError(str(err)) from None
    plots.save_figure(fig, out.with_suffix(""), formats=(out.suffix[1:],))
    if not args.quiet:
        _log(f"plot: wrote {out}")
    return 0


def _sweep_libraries() -> None:
    try:
        import dask.distributed  # noqa: F401
        import xarray  # noqa: F401
        import zarr  # noqa: F401
    except ImportError as err:
        raise UsageError(
            f"sweeps need Dask, xarray and Zarr ({err.name} is missing): pip install 'quadroar-mj[sweep]'"
        ) from None


def cmd_sweep(args) -> int:
    from . import sweeps

    _sweep_libraries()
    plan = sweeps.load(sweeps.resolve(args.sweep))
    if args.out is None and not args.dry_run:
        raise UsageError("-o/--out is required (a folder ending in .zarr), unless --dry-run")
    out = Path(args.out or "dry-run.zarr")
    if out.suffix != ".zarr":
        raise UsageError(f"-o {args.out}: expected a folder name ending in .zarr")
    if not out.parent.is_dir():
        raise UsageError(f"-o {args.out}: the folder {str(out.parent)!r} does not exist; create it first")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers {args.workers}: expected at least 1")
    workers = args.workers or os.cpu_count() or 1
    where = f"the scheduler at {args.scheduler}" if args.scheduler else f"{workers} local worker processes"
    if args.dry_run:
        per_point, total = sweeps.estimate(plan, workers)
        print(
            f"{plan.size} points ({' x '.join(f'{a.name} {len(a)}' for a in plan.axes)}), "
            f"{len(sweeps.tasks(plan, workers=workers))} tasks; about {per_point:.3g} s a point here, "
            f"so about {total:.3g} s on {workers} workers (plus the cluster's start-up)"
        )
        return 0
    if not args.quiet:
        _log(f"sweep: {plan.size} points on {where} -> {out}")
    update, close = _progress(args.quiet, f"sweep {out.name}")
    try:
        report = sweeps.run(
            plan,
            out,
            workers=workers,
            scheduler=args.scheduler,
            resume=args.resume,
            progress=lambda done, total: update(done / total),
        )
    except (KeyboardInterrupt, Terminated) as err:
        close()
        done = int(sweeps.open_dataset(out)["done"].values.sum()) if out.exists() else 0
        word, status = ("terminated", 143) if isinstance(err, Terminated) else ("interrupted", 130)
        print(f"quadroar: {word}; {done} of {plan.size} points are in {out}: --resume continues", file=sys.stderr)
        return status
    finally:
        close()
    if not args.quiet:
        _log(
            f"sweep: {report.ran} points run ({report.failed} failed, their errors recorded), {report.skipped} "
            f"already done, in {report.seconds:.1f} s -> {out}"
        )
    return 0


def cmd_follow(args) -> int:
    """Closed-loop waypoint following: the scenario's waypoints, replanned after every cycle from the
    measured pose (quadroar_mj.envs.policy)."""
    scn = _load(args)
    out = _check_file("-o", args.out, tuple(WRITERS))
    steps = scn.data.get("program", {}).get("steps") if scn.data.get("program", {}).get("kind") == "maneuvers" else None
    if not steps:
        raise UsageError(f"{scn.source}: follow takes a maneuvers program of waypoint steps (program.steps)")
    for k, step in enumerate(steps):
        if "waypoints" not in step:
            raise UsageError(f"{scn.source}: program.steps[{k}]: follow takes waypoint steps only, not a maneuver")
        if "heading" in step and not args.quiet:
            _log(f"follow: program.steps[{k}].heading is not followed closed loop (the position only)")
    # the waypoints as the reader checked them, tolerances (and their default) resolved
    targets = [list(w.target) for w in scn.program.waypoints]
    tolerances = [w.tolerance for w in scn.program.waypoints]
    if not 0 < args.stroke <= scn.swimmer.stroke_max:
        raise UsageError(f"--stroke {args.stroke}: expected a stroke in (0, {scn.swimmer.stroke_max:g}]")
    try:
        from .envs import policy
    except ImportError as err:
        raise UsageError(f"{err}") from None
    backend = _backend(args, scn)
    sw = scn.swimmer
    start = time.perf_counter()
    result = policy.follow(
        targets,
        tolerance=tolerances,
        backend=backend,
        fluid=scn.fluid_model,
        stroke=args.stroke,
        position=scn.position,
        quaternion=scn.quaternion,
        geometry={k: getattr(sw, k) for k in ("a", "b", "l", "mu", "stroke_min", "stroke_max")},
        walls=scn.scene.walls if scn.has_walls else None,
        predict=args.predict,
    )
    elapsed = time.perf_counter() - start
    traj = result["trajectory"]
    meta = runner.metadata(scn, backend, elapsed)
    meta["closed_loop"] = {
        "predict": args.predict,
        "stroke": args.stroke,
        "waypoints": [list(map(float, w)) for w in targets],
        "tolerance": [float(v) for v in tolerances],
        "error": result["errors"].tolist(),
        "cycles": result["cycles"].tolist(),
        "steps_in_contact": int(result["contacts"]),
    }
    _Interrupt.check()
    dataclasses.replace(traj, metadata=meta).save(out)
    if not args.quiet:
        for k, (target, err, tol) in enumerate(zip(targets, result["errors"], tolerances, strict=True)):
            verdict = "reached" if err <= tol else "MISSED"
            where = np.round(target, 4).tolist()
            _log(f"{backend}: waypoint {k + 1} {where}: error {err:.3g} (tolerance {tol:g}) {verdict}")
        _log(f"{backend}: closed loop, {len(traj.t) - 1} cycles in {elapsed:.2f} s; wrote {out}")
    return 0 if (result["errors"] <= np.asarray(tolerances)).all() else 1


def cmd_figures(args) -> int:
    from . import plots

    outdir = _check_folder("OUTDIR", args.outdir)
    folder = _scenario_dir()

    def run(path):
        if not path.is_file():
            raise UsageError(f"figure scenario {path} is missing: run from a checkout of the repository")
        scn = scenario.load(path)
        return scn, simulate(scn, "analytic", quiet=True)

    paper = sum(len(v) for v in plots.PAPER_FIGURES.values())
    fluids = len(plots.FLUID_SPACINGS) * len(plots.FLUID_MODELS)
    total = paper + fluids + len(plots.WALL_HEIGHTS)
    update, close = _progress(args.quiet, "figures")
    try:
        written = plots.paper_figures(folder, outdir, run=run, progress=lambda n: update(n / total))
        written += plots.fluid_figure(outdir, progress=lambda n: update((paper + n) / total))
        written += plots.wall_figure(outdir, progress=lambda n: update((paper + fluids + n) / total))
    finally:
        close()
    for path in written:
        print(path)
    return 0


def cmd_compare(args) -> int:
    from . import analytic, lie, plots
    from .mj import run as mujoco_backend

    outdir = _check_folder("-o", args.out)
    scn = _load(args)
    an = simulate(scn, "analytic", quiet=args.quiet)
    mj = simulate(scn, "mujoco", quiet=args.quiet)
    size = max(np.ptp(an.position, axis=0).max(), scn.swimmer.a)
    stroke = min(scn.swimmer.l, scn.swimmer.stroke_max) / 2
    regime, drag = scn.mujoco.regime, scn.mujoco.drag
    closed = paper.rates(scn.swimmer, stroke)
    analytic_rates = plots.measured_rates(
        scn.swimmer, stroke, lambda prog, t: analytic.integrate(scn.swimmer, prog, t, settings=scn.analytic)
    )
    mujoco_rates = plots.measured_rates(
        scn.swimmer, stroke, lambda prog, t: mujoco_backend.integrate(scn.swimmer, prog, t, regime=regime, drag=drag)
    )
    cmp = plots.Comparison(
        t_periods=an.t / scn.program.period,
        position_error=np.linalg.norm(mj.position - an.position, axis=1) / size,
        attitude_error=lie.rotation_angle(mj.quaternion, an.quaternion),
        rates={k: (closed[k], analytic_rates[k], mujoco_rates[k]) for k in closed},
    )
    name = Path(args.scenario).stem
    plots.save_figure(plots.compare_plot(cmp, f"{name}: MuJoCo ({drag}) vs analytic"), outdir / f"{name}_compare")
    table = {
        "scenario": str(args.scenario),
        "orbit_size": float(size),
        "max_position_error_over_size": float(cmp.position_error.max()),
        "max_attitude_error_rad": float(cmp.attitude_error.max()),
        # MuJoCo's own estimates of its errors (extrapolation.Romberg.estimate: from the three runs alone the
        # column below, |T[2][2] - T[2][1]|; with more, the row above, |T[k][2] - T[k-1][2]| / 7)
        "mujoco_error_estimate_over_size": (
            float(mj.extra["step_error"].max() / size) if "step_error" in mj.extra else None
        ),
        "mujoco_attitude_error_estimate_rad": (
            float(mj.extra["attitude_step_error"].max()) if "attitude_step_error" in mj.extra else None
        ),
        "mujoco_tolerance": regime.tolerance,
        "mujoco_steps_per_period": [int(n) for n in mj.extra["steps_per_period"]],
        "rates": {k: {"closed_form": v[0], "analytic": v[1], "mujoco": v[2]} for k, v in cmp.rates.items()},
        "stroke_for_rates": stroke,
    }
    with atomic_output(outdir / f"{name}_compare.json") as tmp:
        tmp.write_text(json.dumps(table, indent=2))
    width = max(map(len, cmp.rates))
    print(
        f"the paper's closed-form rates (isolated disks in free space, stroke {stroke:g}) against both "
        f"backends in free space, MuJoCo with this scenario's settings ({drag}, from {regime.steps_per_period} "
        f"steps/period, {'extrapolated' if regime.extrapolate else 'not extrapolated'}, mujoco.tolerance "
        f"{regime.tolerance:g}):"
    )
    print(f"{'rate':<{width}}  {'closed form':>14} {'analytic':>14} {'mujoco':>14} {'mujoco err':>11}")
    for key, (c, a, m) in cmp.rates.items():
        print(f"{key:<{width}}  {c:14.9f} {a:14.9f} {m:14.9f} {abs(m / c - 1):10.2e}")
    estimate = table["mujoco_error_estimate_over_size"]
    attitude = table["mujoco_attitude_error_estimate_rad"]
    print(
        f"max |X_mj - X_an| / orbit size {table['max_position_error_over_size']:.3e} (MuJoCo's own estimate "
        f"{'none: a single run' if estimate is None else f'{estimate:.3e}'}), "
        f"max attitude error {table['max_attitude_error_rad']:.3e} rad (estimate "
        f"{'none' if attitude is None else f'{attitude:.3e}'}); MuJoCo runs at "
        f"{', '.join(map(str, table['mujoco_steps_per_period']))} steps/period, mujoco.tolerance {regime.tolerance:g}; "
        f"wrote {outdir / (name + '_compare')}.png/.svg/.json"
    )
    return 0


def _scenario_arguments(parser) -> None:
    parser.add_argument("scenario", help="scenario YAML file, or a gallery name (quadroar gallery)")
    parser.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a scenario key: dotted key, YAML value (repeatable), e.g. --set duration.periods=50",
    )


def cmd_gallery(args) -> int:
    """The gallery's names, each with the first line of its file's comment."""
    names = scenario.gallery()
    width = max(map(len, names))
    for name in names:
        path = scenario.resolve_path(name)
        first = next((line for line in path.read_text().splitlines() if line.startswith("#")), "#")
        print(f"{name:<{width}}  {first.lstrip('#').strip()}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="quadroar",
        description="The Quadroar low-Reynolds-number swimmer: analytic resistive model and MuJoCo simulation.",
    )
    parser.add_argument("--version", action="version", version=f"quadroar-mj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="simulate a scenario and write its trajectory")
    _scenario_arguments(run)
    run.add_argument(
        "--backend", choices=BACKENDS, default=None, help="default: analytic in free space, mujoco in scenes with walls"
    )
    run.add_argument("-o", "--out", required=True, help="output file, .npz (all arrays) or .csv")
    run.add_argument("--quiet", "-q", action="store_true", help="no progress bar or summary")
    run.set_defaults(func=cmd_run)

    ren = sub.add_parser("render", help="render a scenario to a video (.mp4 or .gif), offscreen")
    _scenario_arguments(ren)
    ren.add_argument("-o", "--out", required=True, help="output video, .mp4 or .gif")
    ren.add_argument("--backend", choices=BACKENDS, default="mujoco", help="default: mujoco")
    ren.add_argument(
        "--camera",
        choices=rendering.CAMERAS,
        default="track",
        help="track: follows the swimmer; fixed: frames the whole path (default: track)",
    )
    ren.add_argument(
        "--preset",
        choices=tuple(rendering.PRESETS),
        default="fast",
        help="fast: 640x480, no shadows/reflections/multisampling; pretty: 1280x720 (default: fast)",
    )
    ren.add_argument("--fps", type=float, default=30.0, help="video frame rate (default 30)")
    ren.add_argument("--speed", type=float, default=1.0, help="body-link periods per video second (default 1)")
    ren.add_argument("--max-frames", type=int, default=0, help="stop after this many frames (default: all)")
    ren.add_argument("--quiet", "-q", action="store_true")
    ren.set_defaults(func=cmd_render)

    plot = sub.add_parser(
        "plot", help="plot a scenario's trajectory (3D view and projections), or maps of a sweep (SWEEP.zarr)"
    )
    _scenario_arguments(plot)
    plot.add_argument("--var", help="(sweep) the recorded quantity to map (default mean_velocity)")
    plot.add_argument("--component", help="(sweep) of a vector: x, y, z (w) or norm (default)")
    plot.add_argument("--x", help="(sweep) the axis across (default: the first numeric one)")
    plot.add_argument("--y", help="(sweep) the axis up (default: the second numeric one)")
    plot.add_argument("--over", metavar="AXIS=VALUE", help="(sweep) divide by the panel at that value")
    plot.add_argument("-o", "--out", default="trajectory.png", help=".png, .svg or .pdf (default trajectory.png)")
    plot.add_argument(
        "--backend", choices=BACKENDS, default=None, help="default: analytic in free space, mujoco in scenes with walls"
    )
    plot.add_argument("--quiet", "-q", action="store_true")
    plot.set_defaults(func=cmd_plot)

    figs = sub.add_parser(
        "figures",
        help="regenerate the paper's Figs. 4-8 and the fluid models against Stokes flow, free and near a wall "
        "(PNG and SVG)",
    )
    figs.add_argument("outdir")
    figs.add_argument("--quiet", "-q", action="store_true")
    figs.set_defaults(func=cmd_figures)

    comp = sub.add_parser("compare", help="run both backends; plot their difference; table of closed-form rates")
    _scenario_arguments(comp)
    comp.add_argument("-o", "--out", default="compare", help="output folder (default: compare)")
    comp.add_argument("--quiet", "-q", action="store_true")
    comp.set_defaults(func=cmd_compare)

    swp = sub.add_parser("sweep", help="run a parameter survey on Dask and write it to Zarr")
    swp.add_argument("sweep", help="sweep YAML file, or a gallery sweep's name (scenarios/sweeps/)")
    swp.add_argument("-o", "--out", help="output store, a folder ending in .zarr (required unless --dry-run)")
    swp.add_argument("--workers", type=int, default=None, help="local worker processes (default: the machine's cores)")
    swp.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786"
    )
    swp.add_argument("--resume", action="store_true", help="skip the points the store already holds")
    swp.add_argument("--dry-run", action="store_true", help="print the number of points and an estimated time")
    swp.add_argument("--quiet", "-q", action="store_true")
    swp.set_defaults(func=cmd_sweep)

    fol = sub.add_parser(
        "follow", help="follow a scenario's waypoints closed loop: replan after every cycle from the measured pose"
    )
    _scenario_arguments(fol)
    fol.add_argument("-o", "--out", required=True, help="output file, .npz or .csv (a sample after every cycle)")
    fol.add_argument(
        "--backend", choices=BACKENDS, default=None, help="default: analytic in free space, mujoco in scenes with walls"
    )
    fol.add_argument(
        "--predict",
        choices=("paper", "fluid"),
        default="paper",
        help="paper: the primitives' effects in the paper's model; fluid: simulated from each measured pose in "
        "the scenario's fluid (slower; near walls)",
    )
    fol.add_argument("--stroke", type=float, default=1.0, help="the primitives' stroke (default 1)")
    fol.add_argument("--quiet", "-q", action="store_true")
    fol.set_defaults(func=cmd_follow)

    gal = sub.add_parser("gallery", help="list the gallery's scenarios (names that every command takes)")
    gal.set_defaults(func=cmd_gallery)

    demo = sub.add_parser("demo", help="run the gallery's demo scenarios and write their outputs")
    demo.add_argument("--out", default="quadroar-demo", help="output folder (default: quadroar-demo)")
    demo.add_argument("--quiet", "-q", action="store_true")
    demo.set_defaults(func=cmd_demo)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings (the regime's, mostly) as one line for the user, not as a source location."""
    print(f"quadroar: warning: {message}", file=sys.stderr)


def _one_line(err: BaseException) -> str:
    """An error message on one line: newlines from a key, a file name or a library shown as \\n."""
    return str(err).replace("\r", "\\r").replace("\n", "\\n")


def main(argv: list[str] | None = None, *, exiting: bool = False, pending: list[int] | None = None) -> int:
    """Run the command line; returns the exit status. exiting: the process ends right after (the console
    script), so signals are ignored from the end of the command on instead of restored: a second Ctrl-C
    or SIGTERM arriving then cannot turn the clean exit status into death by signal. pending: signals
    that arrived before (while the modules imported; __main__ notes them), handled first."""
    parser = build_parser()
    _Interrupt.requested = _Interrupt.raised = False
    main_thread = threading.current_thread() is threading.main_thread()
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    if main_thread:
        for sig in previous:
            signal.signal(sig, _Interrupt.handler)
    try:
        if pending:
            _Interrupt.requested, _Interrupt.signum = True, pending[0]
            _Interrupt.check()
        args = parser.parse_args(argv)
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            return args.func(args)
    except (UsageError, scenario.ScenarioError) as err:
        print(f"quadroar: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    except CommandError as err:
        print(f"quadroar: error: {_one_line(err)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("quadroar: interrupted; no output written", file=sys.stderr)
        return 130
    except Terminated:
        print("quadroar: terminated; no output written", file=sys.stderr)
        return 143
    except SystemError as err:  # a second signal inside a compiled kernel (numba may nest SystemErrors)
        cause = err
        while isinstance(cause, SystemError):
            cause = cause.__cause__ or cause.__context__
        if isinstance(cause, (KeyboardInterrupt, Terminated)):
            print(
                f"quadroar: {'terminated' if isinstance(cause, Terminated) else 'interrupted'}; no output written",
                file=sys.stderr,
            )
            return 143 if isinstance(cause, Terminated) else 130
        raise
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    finally:
        if main_thread:
            for sig, handler in previous.items():
                signal.signal(sig, signal.SIG_IGN if exiting else handler)


if __name__ == "__main__":
    sys.exit(main(exiting=True))
