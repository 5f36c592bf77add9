"""Figures: trajectory projections like the paper's, the paper's Figs. 4-8, and backend comparisons.

Also the paper's closed-form rates (section III), as printed there, for the comparison table: they are
the paper's results to check against, not a second model (the backends use resistance.py).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from . import trajectory_plots
from .swimmer import Swimmer
from .trajectory import atomic_output
from .trajectory_plots import pyplot


def save_figure(fig, stem: Path, formats=("png", "svg")) -> list[Path]:
    paths = []
    for fmt in formats:
        path = stem.with_suffix(f".{fmt}")
        with atomic_output(path) as tmp:
            fig.savefig(tmp, format=fmt, dpi=120)
        paths.append(path)
    pyplot().close(fig)
    return paths


# --- maps of a sweep -----------------------------------------------------------------------------
COMPONENTS = ("norm", "x", "y", "z", "w")


def ensemble(ds):
    """An ensemble's statistics (sweeps.ensemble): its mean-square displacement with the band of one
    standard error, and the orientation correlation of the three body axes."""
    plt = pyplot()
    t = np.asarray(ds["t"].values)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    msd, se = np.asarray(ds["msd"].values), np.asarray(ds["msd_se"].values)
    left.plot(t, msd, color="C0")
    left.fill_between(t, msd - se, msd + se, color="C0", alpha=0.3, lw=0)
    left.set(xlabel="t", ylabel="mean-square displacement <|X(t) - X(0)|^2>")
    corr, corr_se = (
        np.asarray(ds["orientation_correlation"].values),
        np.asarray(ds["orientation_correlation_se"].values),
    )
    for k, name in enumerate(("x1", "x2", "x3")):
        right.plot(t, corr[:, k], color=f"C{k}", label=name)
        right.fill_between(t, corr[:, k] - corr_se[:, k], corr[:, k] + corr_se[:, k], color=f"C{k}", alpha=0.25, lw=0)
    right.set(xlabel="t", ylabel="orientation correlation <u(t) . u(0)>", ylim=(-1.05, 1.05))
    right.legend(title="body axis")
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"ensemble of {ds.sizes['thermal.seed']} replicas (one standard error shaded)")
    return fig


def atlas(
    ds,
    var: str = "mean_velocity",
    component: str = "norm",
    x: str | None = None,
    y: str | None = None,
    over: str | None = None,
):
    """Maps of a sweep's recorded quantity over two of its axes (default: its first two numeric ones),
    one panel per value of a third (e.g. fluid.model), the remaining axes at their first value.
    component: of a vector quantity, x, y, z (or w of a quaternion), or its norm. over: "AXIS=VALUE",
    every panel divided by the one at that value (e.g. fluid.model=free_space: Stokes flow over the
    paper's model)."""
    import json

    plt = pyplot()
    if var not in ds.data_vars:
        raise ValueError(f"no quantity {var!r} in this sweep; it has {', '.join(sorted(ds.data_vars))}")
    dims = [a["name"] for a in json.loads(ds.attrs["axes"])]
    numeric = [d for d in dims if np.issubdtype(ds[d].dtype, np.number) and ds.sizes[d] > 1]
    x = x or (numeric[0] if numeric else None)
    y = y or next((d for d in numeric if d != x), None)
    for name, value in (("x", x), ("y", y)):
        if value is None or value not in dims:
            raise ValueError(f"--{name}: expected one of the sweep's axes {', '.join(dims)}, got {value!r}")
    data = ds[var]
    trailing = [d for d in data.dims if d not in dims]
    if trailing:
        if component == "norm":
            data = np.sqrt((data**2).sum(trailing[0], skipna=False))
        elif component in data[trailing[0]].values:
            data = data.sel({trailing[0]: component})
        else:
            raise ValueError(f"--component: expected norm or one of {', '.join(map(str, data[trailing[0]].values))}")
    categories = None
    if data.dtype.kind == "U":  # a category per point (the orbit's type): drawn as its index, labelled
        categories = sorted({str(v) for v in np.ravel(data.values)} - {""})
        if over is not None:
            raise ValueError(f"--over: {var} is a category per point; it has no ratio")
        codes = {c: float(i) for i, c in enumerate(categories)}
        data = data.copy(data=np.vectorize(lambda c: codes.get(str(c), np.nan), otypes=[float])(data.values))
    if over is not None:
        axis, _, value = over.partition("=")
        if axis not in dims or axis in (x, y):
            raise ValueError(f"--over {over}: expected AXIS=VALUE, AXIS one of the panels' axes")
        labels = [str(v) for v in ds[axis].values]
        if value not in labels:
            raise ValueError(f"--over {over}: {axis} has the values {', '.join(labels)}")
        data = data / data.isel({axis: labels.index(value)})
    rest = [d for d in dims if d not in (x, y)]
    panels = rest[0] if rest else None
    for d in rest[1:]:
        data = data.isel({d: 0})
    values = list(data[panels].values) if panels else [None]
    fig, axes = plt.subplots(1, len(values), figsize=(4.6 * len(values) + 0.8, 4.0), squeeze=False)
    grids = [data.sel({panels: v}) if panels else data for v in values]
    lo = min(float(np.nanmin(g.values)) for g in grids)
    hi = max(float(np.nanmax(g.values)) for g in grids)
    for ax, v, grid in zip(axes[0], values, grids, strict=True):
        grid = grid.transpose(y, x)
        (xs, xlabel), (ys, ylabel) = _sweep_axis(ds, x, dims), _sweep_axis(ds, y, dims)
        cmap = None if categories is None else plt.get_cmap("viridis", max(1, len(categories)))
        mesh = ax.pcolormesh(xs, ys, grid.values, shading="auto", vmin=lo, vmax=hi, cmap=cmap)
        ax.set_xlabel(xlabel), ax.set_ylabel(ylabel)
        ax.set_title(f"{panels} = {v}" if panels else var)
    label = var if not trailing else f"{var} ({component})"
    if over is not None:
        label += f" / its value at {over}"
    bar = fig.colorbar(mesh, ax=list(axes[0]), label=label)
    if categories is not None:
        bar.set_ticks(range(len(categories)), labels=categories)
    return fig


#: Sweep axes drawn as ratios to the disk radius: key -> its label.
RELATIVE_TO_A = {"geometry.b": "b / a", "geometry.l": "l / a"}


def _sweep_axis(ds, name: str, dims) -> tuple[np.ndarray, str]:
    """A sweep axis's values and label: the spacings b and l as b/a and l/a (the base scenario's a, when a
    is not swept itself), other axes by their key."""
    values = np.asarray(ds[name].values)
    if name in RELATIVE_TO_A and "geometry.a" not in dims and "base_scenario" in ds.attrs:
        from .scenario import loads

        a = loads(ds.attrs["base_scenario"]).swimmer.a
        return values / a, RELATIVE_TO_A[name]
    return values, name


# --- the paper's figures -------------------------------------------------------------------------
PAPER_FIGURES = {
    "fig4": ("fig4_k1", "fig4_k2", "fig4_k3", "fig4_k4"),
    "fig5": ("fig5a", "fig5b", "fig5c"),
    "fig6": ("fig6a", "fig6b", "fig6c"),
    "fig7": ("fig7",),
    "fig8": ("fig8",),
}


def paper_figures(scenario_dir: Path, outdir: Path, *, run: Callable, progress: Callable[[int], None] | None = None):
    """Regenerate Figs. 4-8 from the gallery's scenario files (the paper's parameters and times).

    run(path) -> (Scenario, Trajectory). Returns the files written.
    """
    plt = pyplot()
    written = []
    done = 0
    for fig_name, stems in PAPER_FIGURES.items():
        results = []
        for stem in stems:
            results.append(run(scenario_dir / f"{stem}.yaml"))
            done += 1
            if progress is not None:
                progress(done)
        if fig_name == "fig4":
            fig, ax = plt.subplots(figsize=(6, 4))
            for (scn, traj), style, k in zip(results, ("--", "-", ":", "-."), range(1, 5), strict=True):
                ax.plot(traj.t / scn.program.period, traj.position[:, 2] / scn.program.s0, style, label=f"k = {k}")
            ax.set_xlabel("$t / T_s$"), ax.set_ylabel("$X_3 / s_0$"), ax.legend()
            ax.set_title("Fig. 4: transverse travel, $s_0 = l/5$")
        elif fig_name == "fig8":
            scn, traj = results[0]
            fig = trajectory_plots.projections(traj, "Fig. 8: 3D quasi-periodic orbit, eps = 0.002, 15000 $T_s$")
        else:
            fig, axes = plt.subplots(1, len(results), figsize=(4.2 * len(results), 4.2), squeeze=False)
            for ax, (scn, traj), stem in zip(axes[0], results, stems, strict=True):
                ax.plot(traj.position[:, 0], traj.position[:, 2], lw=0.4)
                ax.set_aspect("equal", adjustable="datalim")
                ax.set_xlabel("$X_1$"), ax.set_ylabel("$X_3$")
                periods = traj.t[-1] / scn.program.period
                ax.set_title(f"{stem}: {periods:.0f} $T_s$")
            fig.suptitle(
                {
                    "fig5": "Fig. 5: retrograde propulsion, $s_0 = 2l/3$",
                    "fig6": "Fig. 6: eps = 0.005, $s_0/l$ = 1/2, 1/4, 1/10",
                    "fig7": "Fig. 7: a single cardioid turn",
                }[fig_name]
            )
            fig.tight_layout()
        written += save_figure(fig, outdir / fig_name)
    return written


# --- fluid models against Stokes flow ---------------------------------------------------------------
FLUID_SPACINGS = (3.0, 4.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 50.0)
FLUID_MODELS = ("free_space", "oseen", "stokes")
_SCALED = {  # quantity -> (divide by, axis label)
    "direct": ("stroke", "distance / stroke"),
    "transverse": ("stroke", "distance / stroke"),
    "yaw": (None, "angle per cycle (rad)"),
    "roll": (None, "angle per cycle (rad)"),
    "pitch": (None, "angle per quarter turn (rad)"),
    "k = 2 step": ("stroke", "$X_3$ per period / $s_0$"),
}


def fluid_figure(outdir: Path, *, spacings=FLUID_SPACINGS, progress: Callable[[int], None] | None = None):
    """Each maneuver's net motion per cycle (stroke 0 -> l/2) and the k = 2 step (s0 = l/2) against
    b/a = l/a, in the paper's model, with leading-order interactions and in Stokes flow (top), and the two
    simpler models' percent off Stokes flow (bottom). Returns the files written."""
    from .fluids import fidelity

    plt = pyplot()
    table = fidelity.model_table(spacings, FLUID_MODELS, progress=progress)
    x = np.asarray(spacings)
    fig, axes = plt.subplots(2, len(table), figsize=(3.2 * len(table), 6.2), sharex=True)
    styles = {"free_space": ("C0", "--"), "oseen": ("C1", ":"), "stokes": ("C2", "-")}
    for col, (name, values) in enumerate(table.items()):
        scale, label = _SCALED[name]
        v = values / (x[:, None] / 2) if scale == "stroke" else values
        for j, model in enumerate(FLUID_MODELS):
            color, ls = styles[model]
            axes[0, col].plot(x, v[:, j], ls, color=color, label=model)
            if model != "stokes":
                axes[1, col].plot(x, 100 * (values[:, j] / values[:, 2] - 1), ls, color=color, label=model)
        axes[0, col].set_title(name)
        axes[0, col].set_ylabel(label)
        axes[1, col].axhline(0.0, color="C2", lw=0.8)
        axes[1, col].set_ylabel("% off Stokes flow")
        axes[1, col].set_xlabel("b/a = l/a")
        axes[1, col].set_xscale("log")
        axes[1, col].set_xticks([3, 5, 10, 20, 50], ["3", "5", "10", "20", "50"])
        axes[1, col].minorticks_off()
    axes[0, 0].legend()
    fig.suptitle("The paper's isolated disks (free_space) and leading-order interactions (oseen) against Stokes flow")
    fig.tight_layout()
    return save_figure(fig, outdir / "fluids")


WALL_HEIGHTS = tuple(np.geomspace(1.5, 30.0, 12))


def wall_figure(outdir: Path, *, heights=WALL_HEIGHTS, progress: Callable[[int], None] | None = None):
    """The swimmer lying parallel to a wall (direct stroke, s = 0, b = l = 5 a): its forward speed and its
    drift toward the wall against the height, in each near-wall model. Returns the files written."""
    from .fluids import fidelity

    plt = pyplot()
    v = fidelity.parallel_to_a_wall(heights, fidelity.WALL_MODELS, progress=progress)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    styles = {"free_space": ("C0", "--"), "walls": ("C3", "-."), "disk_walls": ("C1", ":"), "stokes": ("C2", "-")}
    for j, name in enumerate(fidelity.WALL_MODELS):
        color, ls = styles[name]
        axes[0].plot(heights, v[:, j, 0], ls, color=color, label=name)
        axes[1].plot(heights, -v[:, j, 1], ls, color=color, label=name)
    axes[0].set_ylabel("forward speed $V_1$ / stroke rate")
    axes[1].set_ylabel("drift toward the wall $-V_3$ / stroke rate")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("height of the I-frame above the wall / a")
        ax.set_xticks([2, 5, 10, 20], ["2", "5", "10", "20"])
        ax.minorticks_off()
    axes[0].legend()
    fig.suptitle("The swimmer parallel to a wall, direct stroke at s = 0, b = l = 5 a")
    fig.tight_layout()
    return save_figure(fig, outdir / "wall")


# --- closed forms and comparison --------------------------------------------------------------------
def measured_rates(sw: Swimmer, stroke: float, integrate: Callable) -> dict[str, float]:
    """The same rates measured in a backend: integrate(program, t) -> Trajectory over one S+ stroke (or a
    pitch half-turn) of each maneuver, divided by the travel."""
    from . import catalog, maneuvers

    out = {}
    for name in catalog.STROKED:
        maneuver = catalog.MANEUVERS[name]
        config, _ = maneuver.configurations(maneuver.theta0(sw))
        prog = maneuvers.PiecewiseLinear((0.0, stroke), ((0.0, *config), (stroke, *config)), unit=2 * stroke)
        traj = integrate(prog, np.linspace(0.0, stroke, 9))
        axis = maneuver.axis
        if axis < 3:
            value = traj.position[-1, axis] - traj.position[0, axis]
        else:
            q = traj.quaternion[-1]
            value = 2 * math.atan2(q[axis - 2], q[0])
        out[maneuver.rate] = value / stroke
    prog = maneuvers.PiecewiseLinear((0.0, math.pi), ((0.0,) * 5, (0.0,) + (math.pi,) * 4), unit=math.pi)
    q = integrate(prog, np.linspace(0.0, math.pi, 9)).quaternion[-1]
    out[catalog.MANEUVERS["pitch"].rate] = 2 * math.atan2(q[2], q[0]) / math.pi
    return out


@dataclasses.dataclass(frozen=True)
class Comparison:
    """Both backends on one scenario: errors over time, MuJoCo's own estimate of its error (None without
    one) and the closed-form rate table."""

    t_periods: np.ndarray
    position_error: np.ndarray  # |X_mujoco - X_analytic| / orbit size
    attitude_error: np.ndarray  # rotation angle between the attitudes, rad
    rates: dict[str, tuple[float, float, float]]  # name -> (closed form, analytic, mujoco)
    position_estimate: np.ndarray | None = None  # MuJoCo's estimate of its position error / orbit size
    attitude_estimate: np.ndarray | None = None  # and of its attitude error, rad
    estimate_label: str = "MuJoCo's own error estimate"
    contact_t: float | None = None  # MuJoCo's first wall contact, t / period (its contact skin acts there on)


def compare_plot(cmp: Comparison, title: str):
    """The difference over time with MuJoCo's own error estimate beside it (position and attitude), and
    the table of the paper's closed-form rates against what each backend measures."""
    plt = pyplot()
    fig = plt.figure(figsize=(12, 5.5))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.25, 1.0))
    ax1 = fig.add_subplot(grid[0, 0])
    ax2 = fig.add_subplot(grid[1, 0], sharex=ax1)
    for ax, error, estimate, label in (
        (ax1, cmp.position_error, cmp.position_estimate, "|X_mj - X_an| / orbit size"),
        (ax2, cmp.attitude_error, cmp.attitude_estimate, "attitude difference (rad)"),
    ):
        ax.plot(cmp.t_periods, error, label="MuJoCo - analytic")
        if estimate is not None:
            ax.plot(cmp.t_periods, estimate, "--", color="C3", label=cmp.estimate_label)
        if cmp.contact_t is not None:
            ax.axvline(cmp.contact_t, color="0.4", lw=1.0, ls=":", label="MuJoCo's first wall contact")
        ax.set_ylabel(label)
        if np.nanmax(error) > 0:
            ax.set_yscale("log")
        ax.legend(fontsize=8)
    ax2.set_xlabel("$t / T_s$")
    table = fig.add_subplot(grid[:, 1])
    table.axis("off")
    rows = [
        [f"{c:.6g}", f"{a:.6g}", f"{m:.6g}", f"{abs(m / c - 1):.2e}" if c else "-"] for c, a, m in cmp.rates.values()
    ]
    cells = table.table(
        cellText=rows,
        rowLabels=list(cmp.rates),
        colLabels=["closed form", "analytic", "mujoco", "mujoco err"],
        loc="center",
    )
    cells.auto_set_font_size(False)
    cells.set_fontsize(8)
    cells.scale(1.0, 1.4)
    table.set_title("the paper's rates (free space, isolated disks)", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
