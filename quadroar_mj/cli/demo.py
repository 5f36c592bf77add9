"""quadroar demo: the README's quickstart, the k = 2 stroke in every backend and the Fig. 5(a) rosette."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .. import paper, runner, scenario
from ..trajectory import Trajectory, atomic_output
from . import common
from .signals import Interrupt

#: The demo's scenarios, and the backends each runs in (the k = 2 stroke in every one, against the paper).
DEMO = {"fig4_k2.yaml": tuple(runner.BACKENDS), "fig5a.yaml": ("analytic",)}


def add(sub) -> None:
    cmd = sub.add_parser(
        "demo", help="run the gallery's demo scenarios and write their outputs", parents=[common.QUIET]
    )
    cmd.add_argument("--out", default="quadroar-demo", help="output folder (default: quadroar-demo)")
    cmd.set_defaults(func=main)


def main(args) -> int:
    reporter = common.Reporter(args.quiet)
    outdir = common.check_folder("--out", args.out)
    summary = {}
    for name, backends in DEMO.items():
        path = common.scenario_dir() / name
        if not path.is_file():
            raise common.UsageError(f"demo scenario {path} is missing: run the demo from a checkout of the repository")
        scn = scenario.load(path)
        for backend in backends:
            summary[f"{name}:{backend}"] = _one(scn, backend, outdir, reporter)
    with common.writing("--out", outdir / "summary.json"), atomic_output(outdir / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2))
    print(f"wrote {outdir / 'summary.json'}")
    return 0


def _one(scn: scenario.Scenario, backend: str, outdir: Path, reporter: common.Reporter) -> dict:
    """One demo run: written as .npz and .csv, summarised, and checked against the paper where it can be."""
    common.warm_up(scn, backend, reporter)
    traj = common.simulate(scn, backend, reporter)
    name = Path(scn.source).name
    stem = outdir / f"{Path(name).stem}_{backend}"
    Interrupt.check()
    with common.writing("--out", stem.with_suffix(".npz")):
        traj.save(stem.with_suffix(".npz"))
        traj.save(stem.with_suffix(".csv"))
    periods = float(traj.t[-1] / scn.program.period)
    elapsed = traj.metadata["wall_time_s"]
    out = {"periods": periods, "wall_time_s": elapsed, "final_position": traj.position[-1].tolist()}
    print(
        f"{name} [{backend}]: {periods:g} periods in {elapsed:.2f} s, final X_c = "
        f"{np.array2string(traj.position[-1], precision=5)} -> {stem}.npz, .csv"
    )
    if name == "fig4_k2.yaml":
        T = scn.program.period
        step = np.interp([T, 2 * T], traj.t, traj.position[:, 2])
        exact = paper.k2_step(scn.program.s0)
        out["step_per_period"] = step[1] - step[0]
        print(f"  k = 2 step per period: {step[1] - step[0]:.12f} (paper: -(5 - 2 sqrt 6) pi s0 = {exact:.12f})")
    if name == "fig5a.yaml":
        _plot_projection(traj, outdir / "fig5a.png", "Fig. 5(a): eps = 0.007, 2010 periods")
        print(f"  wrote {outdir / 'fig5a.png'}")
    return out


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
