"""Figures of one run: its path (3D view and projections, the walls drawn, the gap to them and the contact
force) and each disk's fluid force and torque over time and per maneuver phase; ``plot``, the public
entry (``quadroar_mj.plot``), takes a trajectory, a saved file or a scenario."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .swimmer import Swimmer
from .trajectory import Trajectory


def pyplot():
    """matplotlib.pyplot on the Agg backend (files, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


#: Colours of the four disks D1..D4 in the per-disk plots (matplotlib's first four).
DISK_COLOURS = ("C0", "C1", "C2", "C3")
WALL_STYLE = {"color": "0.35", "lw": 2.0}


def _limits(values: np.ndarray, floor: float) -> tuple[float, float]:
    """An axis range over values at least ``floor`` wide: a planar path's third axis shows no round-off."""
    lo, hi = float(np.min(values)), float(np.max(values))
    if hi - lo < floor:
        mid = 0.5 * (lo + hi)
        return mid - floor / 2, mid + floor / 2
    pad = 0.05 * (hi - lo)
    return lo - pad, hi + pad


def _wall_traces(ax, walls: np.ndarray, i: int, j: int, k: float, box) -> None:
    """Each wall's trace in the (X_i, X_j) plane through X_k = k (its third coordinate), hatched on the
    solid side; walls parallel to that plane are skipped. box: ((xlo, xhi), (ylo, yhi)) to draw over."""
    third = 3 - i - j
    (x0, x1), (y0, y1) = box
    for n1, n2, n3, offset in walls:
        n = np.array([n1, n2, n3])
        ni, nj = n[i], n[j]
        c = offset - n[third] * k
        if math.hypot(ni, nj) < 1e-9:
            continue
        if abs(nj) > abs(ni):
            xs = np.array([x0, x1])
            ys = (c - ni * xs) / nj
        else:
            ys = np.array([y0, y1])
            xs = (c - nj * ys) / ni
        ax.plot(xs, ys, **WALL_STYLE)
        # the solid side: a band a tenth of the box wide beyond the trace, against the normal
        width = 0.1 * max(x1 - x0, y1 - y0)
        shift = -width * np.array([ni, nj]) / math.hypot(ni, nj)
        ax.fill(
            [xs[0], xs[1], xs[1] + shift[0], xs[0] + shift[0]],
            [ys[0], ys[1], ys[1] + shift[1], ys[0] + shift[1]],
            facecolor="0.85",
            edgecolor="0.5",
            hatch="///",
            lw=0,
        )


def _wall_planes(ax, walls: np.ndarray, box) -> None:
    """Each wall in a 3D axes, clipped to box ((lo, hi) per axis): a grey square of its plane."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    lo, hi = np.array([b[0] for b in box]), np.array([b[1] for b in box])
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo).max()
    for n1, n2, n3, offset in walls:
        n = np.array([n1, n2, n3])
        point = centre + (offset - n @ centre) * n
        u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(n, u)
        corners = [point + half * (a * u + b * v) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        ax.add_collection3d(Poly3DCollection([corners], facecolor="0.6", edgecolor="0.3", alpha=0.35))
        ax.quiver(*point, *(0.3 * half * n), color="0.2", lw=1.0)


def wall_series(traj: Trajectory, swimmer: Swimmer, walls) -> dict[str, np.ndarray | None]:
    """The gap from the disks' rims to the nearest wall (N,: the smallest over the disks, from the geometry,
    the same in both backends) and the largest contact force (N,: MuJoCo's contact_force; None for a
    backend without contact)."""
    from . import analytic
    from .walls import Boundaries

    gap = analytic.clearances(swimmer, traj, Boundaries(np.asarray(walls, float))).min(axis=1)
    force = traj.extra.get("contact_force")
    return {"gap": gap, "force": None if force is None else np.asarray(force, float)}


def projections(traj: Trajectory, title: str = "", *, walls=None, swimmer: Swimmer | None = None, period: float = 1.0):
    """3D view and the (X1, X3), (X2, X3), (X1, X2) projections of a trajectory; with walls (rows n1, n2, n3,
    offset), each wall drawn (a plane in 3D, its trace hatched on the solid side in the projections) and
    a second row: the gap to the nearest wall and the contact force over time (t / period)."""
    plt = pyplot()
    x = traj.position
    walls = None if walls is None or len(walls) == 0 else np.asarray(walls, float)
    rows = 1 if walls is None else 2
    fig = plt.figure(figsize=(13, 3.6 * rows))
    floor = max(1e-6, 0.05 * np.ptp(x, axis=0).max(), swimmer.a if swimmer is not None else 0.0)
    box = [_limits(x[:, k], floor) for k in range(3)]
    if walls is not None and swimmer is not None:  # the disks reach the walls: show that far around the path
        reach = swimmer.length_scale + swimmer.a
        box = [(lo - reach, hi + reach) for lo, hi in box]
    ax = fig.add_subplot(rows, 4, 1, projection="3d")
    ax.plot(x[:, 0], x[:, 1], x[:, 2], lw=0.4)
    ax.set_xlim(*box[0]), ax.set_ylim(*box[1]), ax.set_zlim(*box[2])
    ax.set_xlabel("$X_1$"), ax.set_ylabel("$X_2$"), ax.set_zlabel("$X_3$")
    if walls is not None:
        _wall_planes(ax, walls, box)
    for k, (i, j) in enumerate(((0, 2), (1, 2), (0, 1)), start=2):
        a = fig.add_subplot(rows, 4, k)
        a.plot(x[:, i], x[:, j], lw=0.5)
        a.plot(x[:1, i], x[:1, j], "ko", ms=3)
        a.set_xlabel(f"$X_{i + 1}$"), a.set_ylabel(f"$X_{j + 1}$")
        if walls is not None:
            _wall_traces(a, walls, i, j, float(np.mean(x[:, 3 - i - j])), (box[i], box[j]))
        span = max(box[i][1] - box[i][0], box[j][1] - box[j][0]) / 2  # equal spans: an equal aspect
        for setter, (lo, hi) in ((a.set_xlim, box[i]), (a.set_ylim, box[j])):
            setter(0.5 * (lo + hi) - span, 0.5 * (lo + hi) + span)
        a.set_aspect("equal", adjustable="box")
    if walls is not None:
        series = wall_series(traj, swimmer, walls)
        scale = swimmer.a if swimmer is not None else 1.0
        tp = traj.t / period
        a = fig.add_subplot(rows, 2, 3)
        a.plot(tp, series["gap"] / scale, color="C0")
        a.axhline(0.0, **WALL_STYLE)
        a.set_xlabel("$t / T_s$"), a.set_ylabel("disk rim to the nearest wall / a")
        a = fig.add_subplot(rows, 2, 4)
        if series["force"] is not None:
            a.plot(tp, series["force"], color="C3")
            a.set_ylabel("largest contact force")
        else:
            a.text(0.5, 0.5, "no contact in this backend\n(the run stops at a wall)", ha="center", va="center")
            a.set_yticks([])
        a.set_xlabel("$t / T_s$")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def _blocks(phases, t0: float, t1: float) -> list[tuple[str, float, float]]:
    """Consecutive phases of one maneuver (label) merged, within [t0, t1]: (label, start, end)."""
    out: list[list] = []
    for p in phases:
        if p["t1"] <= t0 or p["t0"] >= t1:
            continue
        if out and out[-1][0] == p["label"] and abs(out[-1][2] - p["t0"]) < 1e-9 * max(1.0, abs(p["t0"])):
            out[-1][2] = p["t1"]
        else:
            out.append([p["label"], p["t0"], p["t1"]])
    return [(label, max(a, t0), min(b, t1)) for label, a, b in out]


def disk_loads(traj: Trajectory, title: str = "", *, period: float = 1.0, phases=None):
    """Each disk's fluid force and torque magnitude over time (t / period), each maneuver shaded and named;
    with phases (metadata "phases": label, kind, t0, t1, indexed by the "phase" array), the mean of each
    per disk in each phase of each maneuver (label and kind: "direct S+", "yaw D-", ...)."""
    plt = pyplot()
    force = np.linalg.norm(traj.extra["disk_force"], axis=-1)
    torque = np.linalg.norm(traj.extra["disk_torque"], axis=-1)
    tp = traj.t / period
    index = np.asarray(traj.extra.get("phase", ()))
    groups: dict[str, list[int]] = {}
    if phases and index.size == traj.t.size:
        for k in np.unique(index[index >= 0]):
            groups.setdefault(f"{phases[k]['label']} {phases[k]['kind']}", []).append(int(k))
    cols = 2 if groups else 1
    fig, axes = plt.subplots(2, cols, figsize=(7 * cols, 6), squeeze=False)
    blocks = _blocks(phases or (), float(traj.t[0]), float(traj.t[-1]))
    for row, (values, label) in enumerate(((force, "|force| on the disk"), (torque, "|torque| on the disk"))):
        ax = axes[row, 0]
        for n in range(values.shape[1]):
            ax.plot(tp, values[:, n], color=DISK_COLOURS[n % 4], lw=0.8, label=f"D{n + 1}")
        for k, (name, a, b) in enumerate(blocks):
            if k % 2 == 0:
                ax.axvspan(a / period, b / period, color="0.92", zorder=0)
            if row == 0 and len(blocks) <= 12:
                ax.text(
                    0.5 * (a + b) / period,
                    1.01,
                    name,
                    ha="center",
                    va="bottom",
                    fontsize=8,
                    transform=ax.get_xaxis_transform(),
                )
        ax.set_ylabel(label)
        ax.set_xlabel("$t / T_s$")
    axes[0, 0].legend(ncol=4, fontsize=8, loc="lower right")
    if groups:
        names = list(groups)
        width = 0.8 / force.shape[1]
        for row, values in enumerate((force, torque)):
            ax = axes[row, 1]
            for n in range(values.shape[1]):
                means = [values[np.isin(index, groups[g]), n].mean() for g in names]
                ax.bar(
                    np.arange(len(names)) + (n - (values.shape[1] - 1) / 2) * width,
                    means,
                    width,
                    color=DISK_COLOURS[n % 4],
                )
            ax.set_xticks(range(len(names)), names, rotation=45, ha="right", fontsize=8)
            ax.set_ylabel("mean over the phase")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


#: What plot draws: the path (projections, walls, gap and contact force) or the disks' loads.
KINDS = ("path", "forces")


def figure(scn, traj: Trajectory, kind: str = "path", title: str = ""):
    """The figure of one run of a scenario: ``kind`` one of KINDS."""
    if kind == "path":
        walls = scn.scene.walls if scn.has_walls else None
        return projections(traj, title, walls=walls, swimmer=scn.swimmer, period=scn.program.period)
    if kind == "forces":
        if "disk_force" not in traj.extra:
            raise ValueError("this trajectory has no disk_force and disk_torque arrays (saved by an older version)")
        return disk_loads(traj, title, period=scn.program.period, phases=traj.metadata.get("phases"))
    raise ValueError(f"kind: expected one of {', '.join(KINDS)}, got {kind!r}")


def plot(what, kind: str = "path", *, backend: str | None = None, scenario=None, title: str | None = None):
    """A matplotlib figure of a run: ``what`` a Trajectory (its scenario from its metadata, or
    ``scenario``), a saved trajectory's path (.npz, .csv: nothing is run), a Scenario, or a scenario's path
    or gallery name (run in ``backend``, default the one its scene needs). kind: "path" (3D view and
    projections; with walls, the walls, the gap to them and the contact force) or "forces" (each disk's
    fluid force and torque over time, per maneuver phase). Save it with fig.savefig(...)."""
    from . import replay

    if kind not in KINDS:
        raise ValueError(f"kind: expected one of {', '.join(KINDS)}, got {kind!r}")
    scn, traj, name = replay.resolve(what, backend=backend, scenario=scenario)
    if title is None:
        stem = Path(scn.source).stem if scn.source else "scenario"
        title = f"{stem} ({name}, {traj.t[-1] / scn.program.period:.4g} periods)"
    return figure(scn, traj, kind, title)
