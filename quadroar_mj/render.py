"""Offscreen rendering of maneuver videos: a trajectory from either backend, replayed at the video's frame
rate in the MuJoCo scene, with a fading trail, an overlay, and a tracking or a fixed camera.

The GL backend is chosen before mujoco is imported: MUJOCO_GL if the user set it, else EGL, else
OSMesa, each probed in a subprocess so that a broken driver cannot take this process down.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from .swimmer import DISK_NAMES

GL_BACKENDS = ("egl", "osmesa")
_PROBE = "import mujoco; c = mujoco.GLContext(64, 64); c.make_current(); c.free()"


class RenderError(RuntimeError):
    """No offscreen GL backend works, or the video cannot be written."""


def choose_gl(log: Callable[[str], None] | None = None) -> str:
    """Set MUJOCO_GL to a working offscreen backend (the user's choice wins) and return it."""
    if os.environ.get("MUJOCO_GL"):
        return os.environ["MUJOCO_GL"]
    if "mujoco" in sys.modules:
        raise RenderError("choose_gl() must run before mujoco is imported (or set MUJOCO_GL yourself)")
    tried = []
    for backend in GL_BACKENDS:
        env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
        proc = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=120)
        if proc.returncode == 0:
            os.environ["MUJOCO_GL"] = backend
            if backend != "egl" and log is not None:
                log(f"render: EGL did not work ({tried[-1][1]}); using {backend}")
            return backend
        tried.append((backend, (proc.stderr.strip().splitlines() or ["failed"])[-1]))
    detail = "; ".join(f"{b}: {why}" for b, why in tried)
    raise RenderError(
        f"no offscreen OpenGL backend works ({detail}); install Mesa's EGL (apt-get install "
        "libegl1) or OSMesa (apt-get install libosmesa6), or set MUJOCO_GL"
    )


@dataclasses.dataclass(frozen=True)
class Preset:
    """Rendering quality: size, shadows, reflections, multisampling."""

    width: int
    height: int
    shadows: bool
    reflections: bool
    samples: int
    skybox: bool
    trail_width: float  # pixels


PRESETS = {
    # Mesa's software renderer is fast only with shadows, reflections and multisampling off.
    "fast": Preset(640, 480, False, False, 0, False, 3.0),
    "pretty": Preset(1280, 720, True, True, 4, True, 3.0),
}
CAMERAS = ("track", "fixed")
TRAIL_RGBA = np.array([1.0, 0.85, 0.3, 1.0])
TRAIL_SEGMENTS = 30


def _trail_geoms(scene, points: np.ndarray, width: float) -> None:
    """Append a fading polyline through points (oldest first) to an mjvScene.

    GL lines (width in pixels), at most TRAIL_SEGMENTS of them: on Mesa's software renderer every
    transparent geom has a cost, and capsules a large one, so the trail is subsampled.
    """
    import mujoco

    if len(points) > TRAIL_SEGMENTS + 1:
        points = points[np.unique(np.linspace(0, len(points) - 1, TRAIL_SEGMENTS + 1).round().astype(int))]
    n = len(points) - 1
    line = mujoco.mjtGeom.mjGEOM_LINE
    for k in range(n):
        if scene.ngeom >= scene.maxgeom:
            return
        rgba = TRAIL_RGBA.copy()
        rgba[3] = 0.15 + 0.85 * (k + 1) / n
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, line, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba.astype(np.float32))
        mujoco.mjv_connector(geom, line, width, points[k], points[k + 1])
        scene.ngeom += 1


def _overlay(frame: np.ndarray, lines: list[str], legend=()) -> np.ndarray:
    """Text lines at the top left, and a legend of (name, rgb) in colour at the bottom left."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.fromarray(frame)
    draw = ImageDraw.Draw(image)
    size = max(12, frame.shape[0] // 28)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    outline = {"stroke_width": 2, "stroke_fill": (0, 0, 0), "font": font}
    y = 8
    for line in lines:
        draw.text((10, y), line, fill=(255, 255, 255), **outline)
        y += int(size * 1.3)
    x = 10
    for name, colour in legend:
        draw.text((x, frame.shape[0] - size - 10), name, fill=colour, **outline)
        x += int(draw.textlength(name + "  ", font=font))
    return np.asarray(image)


class Replay:
    """Renders frames of a trajectory (t, position, quaternion, shape) in the scene around the swimmer."""

    def __init__(
        self,
        swimmer,
        traj,
        *,
        preset: Preset = PRESETS["fast"],
        camera: str = "track",
        trail_frames: int = 120,
        labels: Callable[[float], str] | None = None,
        period: float = 1.0,
        scene: str = "free",
    ):
        import mujoco

        from . import model

        self.mujoco = mujoco
        built = model.build(swimmer, None, timestep=0.01, drag="none", scene=scene)
        m = built.model
        m.vis.quality.offsamples = preset.samples
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, preset.width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, preset.height)
        self.model, self.data = m, mujoco.MjData(m)
        self.traj, self.swimmer, self.preset = traj, swimmer, preset
        self.renderer = mujoco.Renderer(m, preset.height, preset.width, max_geom=2000 + trail_frames)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = preset.shadows
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = preset.reflections
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = preset.skybox
        self.trail_frames, self.labels, self.period = trail_frames, labels, period
        self.camera = self._camera(camera)
        self.legend = [(name, tuple(int(255 * c) for c in m.geom(name).rgba[:3])) for name in DISK_NAMES]

    def _camera(self, name: str):
        if name == "track":
            return "track"
        if name != "fixed":
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {name!r}")
        cam = self.mujoco.MjvCamera()
        cam.type = self.mujoco.mjtCamera.mjCAMERA_FREE
        lo, hi = self.traj.position.min(axis=0), self.traj.position.max(axis=0)
        cam.lookat[:] = 0.5 * (lo + hi)
        cam.distance = 1.6 * max(np.linalg.norm(hi - lo), 3 * (self.swimmer.l + self.swimmer.b))
        cam.azimuth, cam.elevation = -60.0, -25.0
        return cam

    def frame(self, i: int) -> np.ndarray:
        from . import model

        traj, mujoco = self.traj, self.mujoco
        model.set_pose(self.model, self.data, traj.position[i], traj.quaternion[i], traj.shape[i])
        mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera)
        lo = max(0, i - self.trail_frames)
        if i - lo >= 1:
            _trail_geoms(self.renderer.scene, traj.position[lo : i + 1], self.preset.trail_width)
        image = self.renderer.render()
        lines = [f"t = {traj.t[i] / self.period:8.2f} T"]
        if self.labels is not None:
            lines.append(self.labels(traj.t[i]))
        return _overlay(image, lines, self.legend)

    def frames(self) -> Iterator[np.ndarray]:
        for i in range(len(self.traj.t)):
            yield self.frame(i)

    def close(self):
        self.renderer.close()


def write_video(
    path: Path,
    frames: Iterator[np.ndarray],
    *,
    shape: tuple[int, int],
    fps: float,
    progress: Callable[[int], None] | None = None,
) -> int:
    """Encode frames to .mp4 (H.264) or .gif with the ffmpeg binary of imageio-ffmpeg; returns the count."""
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    codec = "gif" if path.suffix.lower() == ".gif" else "h264"
    count = 0
    try:
        with mediapy.VideoWriter(path, shape=shape, fps=fps, codec=codec) as writer:
            for frame in frames:
                writer.add_image(frame)
                count += 1
                if progress is not None:
                    progress(count)
    except (RuntimeError, BrokenPipeError) as err:
        raise RenderError(f"ffmpeg could not write {path.name}: {str(err).splitlines()[-1]}") from None
    return count


def count_frames(path: Path) -> tuple[int, tuple[int, int]]:
    """Decode a video with imageio-ffmpeg's ffmpeg: (frame count, (width, height))."""
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    n = sum(1 for _ in reader)
    return n, tuple(meta["size"])
