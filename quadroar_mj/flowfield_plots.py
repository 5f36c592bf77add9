"""Pictures of the flow (quadroar flow): streamlines and speed in a plane through the swimmer, with the
disks' sections and the walls."""

from __future__ import annotations

import dataclasses

import numpy as np

from . import lie
from .flowfield import Snapshot
from .trajectory_plots import pyplot

#: The planes offered, by the body (or world) axes they hold: (first, second) axis index.
PLANES = {"x1x2": (0, 1), "x1x3": (0, 2), "x2x3": (1, 2)}


@dataclasses.dataclass(frozen=True)
class Plane:
    """A square of half-width `extent` centred at `origin`, spanned by unit vectors e1, e2 (world)."""

    origin: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    extent: float

    @property
    def normal(self) -> np.ndarray:
        return np.cross(self.e1, self.e2)

    def grid(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(coordinates (n,) along each axis, world points (n * n, 3), rows along e1 fastest)."""
        s = np.linspace(-self.extent, self.extent, n)
        A, B = np.meshgrid(s, s)
        return s, self.origin + A.reshape(-1, 1) * self.e1 + B.reshape(-1, 1) * self.e2


def plane(position, quaternion, name: str = "x1x3", offset: float = 0.0, extent: float = 15.0, world=False) -> Plane:
    """The plane `name` (PLANES) of the swimmer's body axes (world axes if world) through its reference
    point, moved `offset` along the plane's normal."""
    if name not in PLANES:
        raise ValueError(f"plane {name!r}: expected one of {', '.join(PLANES)}")
    axes = np.eye(3) if world else lie.quat_to_matrix(np.asarray(quaternion, dtype=float))
    i, j = PLANES[name]
    e1, e2 = axes[:, i], axes[:, j]
    return Plane(np.asarray(position, dtype=float) + offset * np.cross(e1, e2), e1, e2, float(extent))


def _disk_section(disk, pl: Plane):
    """The disk's trace in the plane, in plane coordinates: a segment (2, 2), or a circle (centre, radius)
    if the disk lies in the plane; None if it misses it."""
    n, c, a = disk.axes[:, 2], disk.centre - pl.origin, disk.radius
    m = pl.normal
    line = np.cross(n, m)
    if np.linalg.norm(line) < 1e-9:
        return ("circle", np.array([c @ pl.e1, c @ pl.e2]), a) if abs(c @ m) < 1e-9 * a else None
    line /= np.linalg.norm(line)
    # the point of the disk's plane on the cutting plane nearest its centre, then the chord
    d = np.cross(line, n)  # in the disk's plane, normal to the line
    t = -(c @ m) / (d @ m)
    half2 = a * a - t * t
    if half2 < 0:
        return None
    p0 = c + t * d
    ends = np.array([p0 - np.sqrt(half2) * line, p0 + np.sqrt(half2) * line])
    return ("segment", ends @ np.stack([pl.e1, pl.e2], axis=1))


def figure(snap: Snapshot, pl: Plane, n: int = 200, title: str = ""):
    """Streamlines of the in-plane velocity over the speed |u| (log colour), the disks' sections in black,
    the walls' traces and the space behind them grey."""
    plt = pyplot()
    from matplotlib.colors import LogNorm

    s, points = pl.grid(n)
    u = snap.velocity(points)
    u1 = (u @ pl.e1).reshape(n, n)
    u2 = (u @ pl.e2).reshape(n, n)
    speed = np.linalg.norm(u, axis=1).reshape(n, n)
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    finite = speed[np.isfinite(speed) & (speed > 0)]
    lo, hi = (np.quantile(finite, 0.01), finite.max()) if finite.size else (1e-6, 1.0)
    mesh = ax.pcolormesh(s, s, np.ma.masked_invalid(speed), norm=LogNorm(lo, hi), cmap="viridis", shading="auto")
    fig.colorbar(mesh, ax=ax, label="|u| (length / time)")
    ax.streamplot(s, s, np.nan_to_num(u1), np.nan_to_num(u2), color="white", linewidth=0.6, density=1.6, arrowsize=0.7)
    behind = ~np.isfinite(speed)
    if behind.any():
        ax.contourf(s, s, behind.astype(float), levels=[0.5, 1.5], colors=["0.6"])
    for disk in snap.disks:
        sec = _disk_section(disk, pl)
        if sec is None:
            continue
        if sec[0] == "circle":
            ax.add_patch(plt.Circle(sec[1], sec[2], fill=False, color="black", linewidth=2))
        else:
            ax.plot(sec[1][:, 0], sec[1][:, 1], color="black", linewidth=3, solid_capstyle="butt")
    ax.set_xlim(s[0], s[-1])
    ax.set_ylim(s[0], s[-1])
    ax.set_aspect("equal")
    ax.set_xlabel("along e1 (disk radii)")
    ax.set_ylabel("along e2 (disk radii)")
    ax.set_title(title or f"{snap.model}, t = {snap.time:.4g}")
    fig.tight_layout()
    return fig
