"""The `quadroar` command line: run scenarios, and the demo of the README's quickstart."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__, analytic, scenario
from .trajectory import Trajectory, atomic_output, save

EXIT_USAGE = 2
BACKENDS = ("analytic", "mujoco")


class UsageError(Exception):
    """A command-line or scenario error: printed as one line on stderr, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _progress(quiet: bool, desc: str):
    """A tqdm bar over [0, 1] fed with fractions done, or a no-op when quiet."""
    if quiet:
        return None, lambda: None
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

    def update(fraction):
        bar.update(int(round(1000 * fraction)) - bar.n)

    return update, bar.close


def simulate(scn: scenario.Scenario, backend: str, *, quiet: bool = True) -> Trajectory:
    """Run a validated scenario in one backend."""
    t = scn.sample_times()
    if backend == "mujoco":
        from . import mujoco_backend

        settings = mujoco_backend.settings_from(scn)  # validate before any progress is shown
    update, close = _progress(quiet, f"{backend} {Path(scn.source).name if scn.source else ''}".strip())
    try:
        if backend == "analytic":
            traj = analytic.integrate(
                scn.swimmer,
                scn.program,
                t,
                position=scn.position,
                quaternion=scn.quaternion,
                settings=scn.analytic,
                progress=update,
            )
        else:
            traj = mujoco_backend.simulate(scn, t, settings=settings, progress=update, log=None if quiet else _log)
    finally:
        close()
    return _with_phases(traj, scn, backend, quiet)


def _with_phases(traj: Trajectory, scn: scenario.Scenario, backend: str, quiet: bool) -> Trajectory:
    """Add a pulsed program's phase index per sample and its waypoint errors (reported on stderr)."""
    from . import maneuvers

    if not isinstance(scn.program, maneuvers.ManeuverProgram):
        return traj
    extra = dict(traj.extra, phase=maneuvers.phase_index(scn.program, traj.t))
    report = maneuvers.waypoint_errors(scn.program, traj.t, traj.position)
    extra.update(report)
    if report and not quiet:
        for k, (target, err, tol) in enumerate(
            zip(report["waypoints"], report["waypoint_error"], report["waypoint_tolerance"], strict=True)
        ):
            verdict = "reached" if err <= tol else "MISSED"
            _log(
                f"{backend}: waypoint {k + 1} {np.array2string(target, precision=4)}: error {err:.3g} "
                f"(tolerance {tol:g}) {verdict}"
            )
    return dataclasses.replace(traj, extra=extra)


def _log(message: str) -> None:
    print(message, file=sys.stderr)


def _check_output(path: str) -> Path:
    out = Path(path)
    if out.suffix.lower() not in (".npz", ".csv"):
        raise UsageError(f"--out {path}: expected a file name ending in .npz or .csv")
    if not out.parent.is_dir():
        raise UsageError(f"--out {path}: the folder {str(out.parent)!r} does not exist; create it first")
    if out.is_dir():
        raise UsageError(f"--out {path}: is a folder; expected a file name ending in .npz or .csv")
    return out


def _metadata(scn: scenario.Scenario, backend: str, elapsed: float) -> dict:
    return {
        "quadroar_mj": __version__,
        "backend": backend,
        "scenario": scn.source,
        "wall_time_s": elapsed,
        "swimmer": {k: getattr(scn.swimmer, k) for k in ("a", "b", "l", "mu", "stroke_min", "stroke_max")},
    }


def cmd_run(args) -> int:
    scn = scenario.load(args.scenario)
    out = _check_output(args.out)
    start = time.perf_counter()
    traj = simulate(scn, args.backend, quiet=args.quiet)
    elapsed = time.perf_counter() - start
    save(traj, out, metadata=_metadata(scn, args.backend, elapsed))
    if not args.quiet:
        x = traj.position[-1]
        _log(
            f"{args.backend}: {traj.t.size} samples over t = {traj.t[-1]:.6g} "
            f"({traj.t[-1] / scn.program.period:.6g} periods) in {elapsed:.2f} s; "
            f"final X_c = ({x[0]:.6g}, {x[1]:.6g}, {x[2]:.6g}); wrote {out}"
        )
    return 0


DEMO_SCENARIOS = ("fig4_k2.yaml", "fig5a.yaml")


def _scenario_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "scenarios"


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
    outdir = Path(args.out)
    if not outdir.parent.is_dir():
        raise UsageError(f"--out {args.out}: the folder {str(outdir.parent)!r} does not exist")
    outdir.mkdir(exist_ok=True)
    folder = _scenario_dir()
    summary = {}
    for name in DEMO_SCENARIOS:
        path = folder / name
        if not path.is_file():
            raise UsageError(f"demo scenario {path} is missing: run the demo from a checkout of the repository")
        scn = scenario.load(path)
        backends = ("analytic", "mujoco") if name == "fig4_k2.yaml" else ("analytic",)
        for backend in backends:
            start = time.perf_counter()
            traj = simulate(scn, backend, quiet=args.quiet)
            elapsed = time.perf_counter() - start
            stem = outdir / f"{path.stem}_{backend}"
            save(traj, stem.with_suffix(".npz"), metadata=_metadata(scn, backend, elapsed))
            save(traj, stem.with_suffix(".csv"))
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
                exact = (5.0 - 2.0 * math.sqrt(6.0)) * math.pi * scn.program.s0
                summary[f"{name}:{backend}"]["step_per_period"] = step[1] - step[0]
                print(
                    f"  k = 2 step per period: {step[1] - step[0]:.12f} (paper: -(5 - 2 sqrt 6) pi s0 = {-exact:.12f})"
                )
            if name == "fig5a.yaml":
                _plot_projection(traj, outdir / "fig5a.png", "Fig. 5(a): eps = 0.007, 2010 periods")
                print(f"  wrote {outdir / 'fig5a.png'}")
    with atomic_output(outdir / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2))
    print(f"wrote {outdir / 'summary.json'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="quadroar",
        description="The Quadroar low-Reynolds-number swimmer: analytic resistive model and MuJoCo simulation.",
    )
    parser.add_argument("--version", action="version", version=f"quadroar-mj {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="simulate a scenario file and write its trajectory")
    run.add_argument("scenario", help="scenario YAML file")
    run.add_argument("--backend", choices=BACKENDS, default="analytic", help="default: analytic")
    run.add_argument("--out", required=True, help="output file, .npz (all arrays) or .csv")
    run.add_argument("--quiet", "-q", action="store_true", help="no progress bar or summary")
    run.set_defaults(func=cmd_run)

    demo = sub.add_parser("demo", help="run the gallery's demo scenarios and write their outputs")
    demo.add_argument("--out", default="quadroar-demo", help="output folder (default: quadroar-demo)")
    demo.add_argument("--quiet", "-q", action="store_true")
    demo.set_defaults(func=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except (UsageError, scenario.ScenarioError) as err:
        print(f"quadroar: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("quadroar: interrupted; no output written", file=sys.stderr)
        return 130
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
