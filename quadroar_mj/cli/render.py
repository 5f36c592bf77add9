"""quadroar render: a scenario simulated at a video's frame times and rendered offscreen (.mp4, .gif)."""

from __future__ import annotations

import time

from .. import rendering, runner
from . import common
from .signals import Interrupt

#: The video's options by the keyword rendering.frame_times takes, for its messages.
OPTIONS = {"fps": "--fps", "speed": "--speed", "max_frames": "--max-frames"}
#: A video shows the walls a swimmer meets: by default the first backend with contact.
DEFAULT_BACKEND = next(name for name, backend in runner.BACKENDS.items() if backend.contact)


#: The most tracers a video draws (tracers.MAX_TRACERS, which a test holds equal: importing the flow's
#: modules here would slow every command's start).
MAX_TRACERS = 5000


def add(sub) -> None:
    cmd = sub.add_parser(
        "render",
        help="render a scenario, or a saved run (.npz, .csv), to a video (.mp4 or .gif), offscreen",
        parents=[common.SAVED, common.BACKEND, common.QUIET],
    )
    cmd.add_argument("-o", "--out", required=True, help="output video, .mp4 or .gif")
    cmd.add_argument(
        "--camera",
        choices=rendering.CAMERAS,
        default="track",
        help="track: follows the swimmer; fixed: frames the whole path (default: track)",
    )
    cmd.add_argument(
        "--trail",
        choices=rendering.TRAILS,
        default="recent",
        help="the path drawn behind the swimmer: off, recent (the last frames, fading) or full (default: recent)",
    )
    cmd.add_argument(
        "--preset",
        choices=tuple(rendering.PRESETS),
        default="fast",
        help="fast: 640x480, no shadows/reflections/multisampling; pretty: 1280x720 (default: fast)",
    )
    cmd.add_argument("--fps", type=float, default=30.0, help="video frame rate (default 30)")
    cmd.add_argument("--speed", type=float, default=1.0, help="body-link periods per video second (default 1)")
    cmd.add_argument("--max-frames", type=int, default=0, help="stop after this many frames (default: all)")
    cmd.add_argument(
        "--tracers",
        type=int,
        default=0,
        help=f"passive tracers about the swimmer, advected by the scenario's flow (the analytic solver's swimmer; "
        f"at most {MAX_TRACERS}; default 0)",
    )
    cmd.set_defaults(func=main)  # not backend=: the option's action is shared with the other commands


def main(args) -> int:
    reporter = common.Reporter(args.quiet)
    out = common.check_file("-o", args.out, (".mp4", ".gif"))
    saved = common.load_saved(args)
    scn = saved[0] if saved is not None else common.load(args)
    # Brownian dynamics near walls: the backend that runs it there (runner.default_backend's)
    near = scn.thermal is not None and scn.has_walls
    backend = args.backend or (runner.default_backend(scn) if near else DEFAULT_BACKEND)
    try:
        t = rendering.frame_times(scn, fps=args.fps, speed=args.speed, max_frames=args.max_frames, names=OPTIONS)
    except ValueError as err:
        raise common.UsageError(str(err)) from None
    if not 0 <= args.tracers <= MAX_TRACERS:
        raise common.UsageError(f"--tracers {args.tracers}: expected from 0 to {MAX_TRACERS}")
    if args.tracers and scn.external is not None:
        raise common.UsageError("--tracers: the flow of a swimmer under an external force is not modelled yet")
    try:
        rendering.ensure_gl(log=None if args.quiet else reporter.log)
    except rendering.RenderError as err:
        raise common.UsageError(str(err)) from None
    if saved is not None:  # replayed at the frames' times: nothing is run again
        traj = rendering.resample(saved[1], t[t <= saved[1].t[-1] * (1 + 1e-12)])
        reporter.log(f"render: {traj.t.size} frames of the saved {saved[1].metadata.get('backend', '')} run")
    else:
        reporter.log(
            f"render: {t.size} frames ({t.size / args.fps:.1f} s of video); about {t.size / 50:.0f} s on a CPU"
            f"{_run_estimate(scn, backend, t)}"
        )
        traj = common.simulate(scn, backend, reporter, t=t)
    paths = None
    if args.tracers:
        from .. import tracers

        with reporter.progress(f"tracers ({args.tracers}, {scn.fluid_model})") as update:
            try:
                paths = Interrupt.waiting(tracers.paths, scn, traj.t, args.tracers, progress=update)
            except ValueError as err:
                raise common.CommandError(f"--tracers: {common.one_line(err)}") from None
    preset = rendering.PRESETS[args.preset]
    start = time.perf_counter()
    with reporter.progress(f"render {out.name}") as update:
        try:
            count = rendering.encode(
                scn,
                traj,
                out,
                preset=args.preset,
                camera=args.camera,
                trail=args.trail,
                fps=args.fps,
                progress=lambda n: update(n / traj.t.size),
                tracers=paths,
            )
        except rendering.RenderError as err:
            if Interrupt.requested:  # Ctrl-C from a terminal reaches ffmpeg too, which then fails the write
                Interrupt.reraise()
            raise common.CommandError(str(err)) from None
    elapsed = time.perf_counter() - start
    reporter.log(
        f"render: {count} frames ({preset.width}x{preset.height}, {args.preset}) in {elapsed:.1f} s "
        f"({count / elapsed:.0f} frames/s) -> {out}"
    )
    return 0


def _run_estimate(scn, name: str, t) -> str:
    """What the run at the frames' times will take first, where its backend can say."""
    backend, periods = runner.get_backend(name), t[-1] / scn.program.period
    seconds = backend.seconds(scn, periods)
    if seconds is None:
        return ""
    _, steps = backend.steps(scn, periods)
    return (
        f", after the {name} run (at least {steps:.3g} steps, about {seconds:.0f} s with the paper's drag; "
        "interacting and near-wall fluids cost more a step)"
    )
