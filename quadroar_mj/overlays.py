"""What a video adds to the MuJoCo scene: the swimmer's trail, each wall's normal, a mark where a disk
touches a wall, passive tracers in the flow, and the tracking camera that keeps every disk in the frame.

Decorations are geoms appended to the renderer's mjvScene after update_scene (they are drawn, not
simulated). On Mesa's software renderer every transparent geom has a cost, so there are few of them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

TRAIL_RGBA = np.array([1.0, 0.85, 0.3, 1.0])
TRAIL_SEGMENTS = 30
#: A wall's normal arrow, and its colour while a disk touches that wall.
NORMAL_RGBA = np.array([0.25, 0.3, 0.35, 1.0], dtype=np.float32)
CONTACT_RGBA = np.array([1.0, 0.1, 0.9, 1.0], dtype=np.float32)  # magenta: no disk has it
#: Trail choices: none; the last TRAIL_FRAMES frames, fading; the whole path so far.
TRAILS = ("off", "recent", "full")
TRAIL_FRAMES = 120


def _add(scene, kind, size, pos, mat, rgba):
    """Append one decorative geom to an mjvScene (nothing if it is full); returns it or None."""
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return None
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom,
        kind,
        np.asarray(size, float),
        np.asarray(pos, float),
        np.asarray(mat, float).ravel(),
        np.asarray(rgba, np.float32),
    )
    scene.ngeom += 1
    return geom


def trail(scene, points: np.ndarray, width: float) -> None:
    """A fading polyline through points (oldest first): GL lines (width in pixels), at most
    TRAIL_SEGMENTS of them (the path subsampled)."""
    import mujoco

    if len(points) > TRAIL_SEGMENTS + 1:
        points = points[np.unique(np.linspace(0, len(points) - 1, TRAIL_SEGMENTS + 1).round().astype(int))]
    n = len(points) - 1
    line = mujoco.mjtGeom.mjGEOM_LINE
    for k in range(n):
        rgba = TRAIL_RGBA.copy()
        rgba[3] = 0.15 + 0.85 * (k + 1) / n
        geom = _add(scene, line, np.zeros(3), np.zeros(3), np.eye(3), rgba)
        if geom is None:
            return
        mujoco.mjv_connector(geom, line, width, points[k], points[k + 1])


def trail_points(positions: np.ndarray, i: int, mode: str) -> np.ndarray:
    """The samples of the trail at frame i for a trail mode (TRAILS)."""
    if mode not in TRAILS:
        raise ValueError(f"trail: expected one of {', '.join(TRAILS)}, got {mode!r}")
    lo = 0 if mode == "full" else max(0, i - TRAIL_FRAMES)
    return positions[lo : i + 1] if mode != "off" else positions[:0]


@dataclasses.dataclass(frozen=True)
class WallMarks:
    """Per frame, the disk nearest a wall: which wall, the point of the wall below that disk (its foot), the
    gap (its rim's clearance) and the contact force (MuJoCo's, 0 without one)."""

    walls: np.ndarray  # (W, 4) rows n1, n2, n3, offset
    wall: np.ndarray  # (N,) index of the nearest wall
    foot: np.ndarray  # (N, 3)
    gap: np.ndarray  # (N,)
    force: np.ndarray  # (N,)

    @classmethod
    def of(cls, swimmer, traj, walls: np.ndarray) -> WallMarks:
        from . import analytic
        from .walls import Boundaries

        centres, _ = analytic.disk_poses(swimmer, traj)
        per_wall = np.stack(
            [analytic.clearances(swimmer, traj, Boundaries(walls[k : k + 1])) for k in range(len(walls))], -1
        )
        n = traj.t.size
        flat = per_wall.reshape(n, -1)  # (N, 4 * W): disk-major
        best = flat.argmin(axis=1)
        disk, wall = best // len(walls), best % len(walls)
        c = centres[np.arange(n), disk]
        normal, offset = walls[wall, :3], walls[wall, 3]
        foot = c - ((normal * c).sum(1) - offset)[:, None] * normal
        force = np.asarray(traj.extra.get("contact_force", np.zeros(n)), float)
        return cls(walls, wall, foot, flat[np.arange(n), best], np.where(np.isfinite(force), force, 0.0))

    def touching(self, i: int, skin: float) -> bool:
        return bool(self.force[i] > 0 or self.gap[i] <= skin)

    def draw(self, scene, i: int, centre: np.ndarray, size: float, skin: float) -> None:
        """The nearest wall's normal (an arrow from the wall's point nearest the swimmer's centre), magenta
        while a disk touches the wall, and then a magenta ring on the wall under the touching disk."""
        import mujoco

        touching = self.touching(i, skin)
        n1, n2, n3, offset = self.walls[self.wall[i]]
        normal = np.array([n1, n2, n3])
        base = centre - (normal @ centre - offset) * normal
        mat = _frame_along(normal)
        rgba = CONTACT_RGBA if touching else NORMAL_RGBA
        _add(scene, mujoco.mjtGeom.mjGEOM_ARROW, [0.15 * size, 0.15 * size, 3.0 * size], base, mat, rgba)
        if touching:
            ring = [1.35 * size, 0.01 * size, 0.0]  # an mjvGeom cylinder's size: radius, half-height
            _add(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, ring, self.foot[i] + 0.01 * size * normal, mat, CONTACT_RGBA)

    def label(self, i: int, a: float) -> str:
        text = f"gap {self.gap[i] / a:.3g} a"
        if self.force[i] > 0:
            text += f", contact force {self.force[i]:.3g}"
        return text


#: Tracers seeded above and below the cloud's middle (world x3 at the start): two colours.
TRACER_RGBA = (np.array([0.95, 0.35, 0.2, 1.0], np.float32), np.array([0.2, 0.6, 1.0, 1.0], np.float32))


@dataclasses.dataclass
class Tracers:
    """Passive tracers' positions (frames, P, 3), drawn as small spheres coloured by where each started,
    above or below the cloud's middle (world x3): the mixing of the two shows in the video."""

    positions: np.ndarray
    a: float

    def __post_init__(self):
        start = self.positions[0]
        side = start[:, 2] - np.nanmean(start[:, 2])
        self.side = (side > 0).astype(int)

    @property
    def count(self) -> int:
        return self.positions.shape[1]

    def draw(self, scene, i: int) -> None:
        import mujoco

        sphere = mujoco.mjtGeom.mjGEOM_SPHERE
        size = np.full(3, 0.12 * self.a)
        for p, side in zip(self.positions[min(i, len(self.positions) - 1)], self.side, strict=True):
            if np.isfinite(p).all() and _add(scene, sphere, size, p, np.eye(3), TRACER_RGBA[side]) is None:
                return


def _frame_along(z: np.ndarray) -> np.ndarray:
    """A rotation (3, 3) whose third column is the unit vector z."""
    z = z / np.linalg.norm(z)
    x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


#: The tracking camera's candidate views (azimuth, elevation in degrees), in order of preference.
VIEWS = tuple((az, el) for el in (-25.0, -45.0, -12.0, -65.0) for az in (125.0, 35.0, -55.0, -145.0))


def fit_distance(reach: float, fovy_deg: float, aspect: float, margin: float = 1.12) -> float:
    """The distance at which a sphere of radius reach around the look-at point fits the frame (the
    narrower of the vertical field of view and the horizontal one, at a width/height aspect)."""
    half = math.radians(fovy_deg) / 2
    narrow = half if aspect >= 1 else math.atan(math.tan(half) * aspect)
    return margin * reach / math.sin(narrow)


def camera_position(lookat: np.ndarray, distance: float, azimuth: float, elevation: float) -> np.ndarray:
    """Where MuJoCo's free camera is for a look-at point, distance, azimuth and elevation (degrees)."""
    az, el = math.radians(azimuth), math.radians(elevation)
    forward = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    return lookat - distance * forward


def choose_view(lookats: np.ndarray, distance: float, walls: np.ndarray | None) -> tuple[float, float]:
    """The first of VIEWS whose camera stays on the fluid side of every wall at every look-at point
    (MuJoCo draws a plane seen from behind dark and see-through); else the one with the fewest frames
    behind a wall."""
    if walls is None or len(walls) == 0:
        return VIEWS[0]
    best, fewest = VIEWS[0], None
    for az, el in VIEWS:
        pos = np.array([camera_position(p, distance, az, el) for p in lookats[:: max(1, len(lookats) // 200)]])
        behind = int(((pos @ walls[:, :3].T - walls[:, 3]) < 0).any(axis=1).sum())
        if behind == 0:
            return az, el
        if fewest is None or behind < fewest:
            best, fewest = (az, el), behind
    return best
