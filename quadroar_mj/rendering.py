"""Offscreen rendering of maneuver videos: a trajectory from either backend, replayed at the video's frame
rate in the MuJoCo scene, with a fading trail, an overlay, and a tracking or a fixed camera.

The GL backend is chosen before mujoco is imported: MUJOCO_GL if the user set it, else EGL, else
OSMesa, each probed in a subprocess so that a broken driver cannot take this process down.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from . import overlays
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
        why = _probe(backend)
        if why is None:
            os.environ["MUJOCO_GL"] = backend
            if backend != "egl" and log is not None:
                log(f"render: EGL did not work ({tried[-1][1]}); using {backend}")
            return backend
        tried.append((backend, why))
    detail = "; ".join(f"{b}: {why}" for b, why in tried)
    raise RenderError(
        f"no offscreen OpenGL backend works ({detail}); install Mesa's EGL (apt-get install "
        "libegl1) or OSMesa (apt-get install libosmesa6), or set MUJOCO_GL"
    )


def _probe(backend: str) -> str | None:
    """None if an offscreen context of this GL backend works (tried in a subprocess), else why not."""
    env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
    proc = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=120)
    return None if proc.returncode == 0 else (proc.stderr.strip().splitlines() or ["failed"])[-1]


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
TRAILS = overlays.TRAILS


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
    """Renders frames of a trajectory (t, position, quaternion, shape) in the scene around the swimmer: the
    walls solid, each with its normal, a red mark where a disk touches one and the gap in the overlay; a
    trail (TRAILS: off, the recent path fading, or the full path); a tracking camera that keeps every disk
    in the frame, or a fixed one that frames the whole path."""

    def __init__(
        self,
        swimmer,
        traj,
        *,
        preset: Preset = PRESETS["fast"],
        camera: str = "track",
        trail: str = "recent",
        labels: Callable[[float], str] | None = None,
        period: float = 1.0,
        scene="free",
        tracers: np.ndarray | None = None,
    ):
        import mujoco

        from .mj import build
        from .scene import Scene

        if trail not in TRAILS:
            raise ValueError(f"trail must be one of {', '.join(TRAILS)}, got {trail!r}")
        self.mujoco = mujoco
        built = build.build(swimmer, None, timestep=0.01, drag="none", scene=scene)
        m = built.model
        m.vis.quality.offsamples = preset.samples
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, preset.width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, preset.height)
        self.model, self.data = m, mujoco.MjData(m)
        self.traj, self.swimmer, self.preset, self.trail = traj, swimmer, preset, trail
        self.tracers = None if tracers is None else overlays.Tracers(np.asarray(tracers, float), swimmer.a)
        extra = 0 if self.tracers is None else self.tracers.count
        self.renderer = mujoco.Renderer(
            m, preset.height, preset.width, max_geom=2000 + overlays.TRAIL_SEGMENTS + 16 + extra
        )
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = preset.shadows
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = preset.reflections
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = preset.skybox
        self.labels, self.period = labels, period
        walls = (scene if isinstance(scene, Scene) else Scene(scene)).walls
        self.walls = np.asarray(walls, float) if len(walls) else None
        self.marks = None if self.walls is None else overlays.WallMarks.of(swimmer, traj, self.walls)
        self.skin = float(np.max(m.geom_margin)) if m.ngeom else 0.0
        self.camera = self._camera(camera)
        self.legend = [(name, tuple(int(255 * c) for c in m.geom(name).rgba[:3])) for name in DISK_NAMES]

    def _camera(self, name: str):
        if name not in CAMERAS:
            raise ValueError(f"camera must be one of {', '.join(CAMERAS)}, got {name!r}")
        from . import analytic

        cam = self.mujoco.MjvCamera()
        cam.type = self.mujoco.mjtCamera.mjCAMERA_FREE
        fovy, aspect = float(self.model.vis.global_.fovy), self.preset.width / self.preset.height
        if name == "track":  # every disk within a sphere about X_c, at the largest spread along the run
            centres, _ = analytic.disk_poses(self.swimmer, self.traj)
            reach = float(np.linalg.norm(centres - self.traj.position[:, None], axis=-1).max()) + self.swimmer.a
            cam.distance = overlays.fit_distance(reach, fovy, aspect)
            cam.azimuth, cam.elevation = overlays.choose_view(self.traj.position, cam.distance, self.walls)
            cam.lookat[:] = self.traj.position[0]
            self.tracking = True
            return cam
        lo, hi = self.traj.position.min(axis=0), self.traj.position.max(axis=0)
        cam.lookat[:] = 0.5 * (lo + hi)
        cam.distance = 1.6 * max(np.linalg.norm(hi - lo), 3 * (self.swimmer.l + self.swimmer.b))
        cam.azimuth, cam.elevation = -60.0, -25.0
        self.tracking = False
        return cam

    def _place(self, i: int) -> None:
        """The model at sample i's pose and shape, the tracking camera on it, the renderer's scene made."""
        from .mj import names

        traj = self.traj
        names.set_pose(self.model, self.data, traj.position[i], traj.quaternion[i], traj.shape[i])
        self.mujoco.mj_forward(self.model, self.data)
        if self.tracking:
            self.camera.lookat[:] = traj.position[i]
        self.renderer.update_scene(self.data, camera=self.camera)

    def frame(self, i: int) -> np.ndarray:
        traj = self.traj
        self._place(i)
        points = overlays.trail_points(traj.position, i, self.trail)
        if len(points) >= 2:
            overlays.trail(self.renderer.scene, points, self.preset.trail_width)
        if self.marks is not None:
            self.marks.draw(self.renderer.scene, i, traj.position[i], self.swimmer.a, self.skin)
        if self.tracers is not None:
            self.tracers.draw(self.renderer.scene, i)
        image = self.renderer.render()
        lines = [f"t = {traj.t[i] / self.period:8.2f} T"]
        if self.labels is not None:
            lines.append(self.labels(traj.t[i]))
        if self.marks is not None:
            lines.append(self.marks.label(i, self.swimmer.a))
        return _overlay(image, lines, self.legend)

    def geom_ids(self, i: int) -> np.ndarray:
        """(H, W) the id of the model geom seen at each pixel of frame i (-1: none, or a decoration): for
        checking what a frame shows (MuJoCo's segmentation rendering, the frame's own camera)."""
        self.renderer.enable_segmentation_rendering()
        try:
            self._place(i)
            seg = self.renderer.render()
        finally:
            self.renderer.disable_segmentation_rendering()
        return np.where(seg[..., 1] == int(self.mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)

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
    comment: str | None = None,
) -> int:
    """Encode frames to .mp4 (H.264) or .gif with the ffmpeg binary of imageio-ffmpeg; returns the count.
    comment: the container's comment tag (.mp4 only: GIF has no metadata)."""
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    codec = "gif" if path.suffix.lower() == ".gif" else "h264"
    args = ["-metadata", f"comment={comment}"] if comment and codec != "gif" else []
    # mediapy's own default quality, which it applies only when no ffmpeg_args are given
    qp = None if codec == "gif" else (20 if shape[0] * shape[1] <= 640 * 480 else 28)
    count = 0
    try:
        with mediapy.VideoWriter(path, shape=shape, fps=fps, codec=codec, ffmpeg_args=args, qp=qp) as writer:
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


#: The most frames a video gets without max_frames saying so (an hour of video at 30 fps is 108,000).
MAX_FRAMES = 100_000
MAX_FPS = 240.0


def frame_times(scn, *, fps: float, speed: float, max_frames: int = 0, names: dict | None = None) -> np.ndarray:
    """The times of a video's frames: speed body-link periods per second of video at fps frames per second,
    over the scenario's duration (at most max_frames, 0: all, and then at most MAX_FRAMES). Raises
    ValueError naming the setting that makes it impossible (as ``names`` spells them: the command line's
    options)."""
    n = {"fps": "fps", "speed": "speed", "max_frames": "max_frames", **(names or {})}
    if not (0 < fps <= MAX_FPS and math.isfinite(fps)):
        raise ValueError(f"{n['fps']}: expected a positive finite number up to {MAX_FPS:g}, got {fps!r}")
    if not (0 < speed and math.isfinite(speed)):
        raise ValueError(f"{n['speed']}: expected a positive finite number, got {speed!r}")
    if max_frames < 0 or max_frames == 1:
        raise ValueError(f"{n['max_frames']} {max_frames}: expected at least 2 frames (or 0 for all)")
    period = scn.program.period
    end = scn.sample_times()[-1]
    frame_dt = speed * period / fps
    frames = np.floor(end / frame_dt + 1e-9) + 1.0  # a float: a tiny speed may make it huge
    if max_frames:
        frames = min(frames, max_frames)
    elif not frames <= MAX_FRAMES:
        raise ValueError(
            f"{n['speed']} {speed:g}: {frames:.3g} frames at {n['fps']} {fps:g}; at most {MAX_FRAMES:,} unless "
            f"{n['max_frames']} says so: raise {n['speed']} or set {n['max_frames']}"
        )
    t = np.arange(int(frames)) * frame_dt
    if t.size < 2:
        raise ValueError(f"{n['speed']} {speed:g}: the run lasts {end / period:.3g} periods, less than one frame")
    return t


def labels_for(program) -> Callable[[float], str]:
    """The overlay's second line at time t: the maneuver phase running, or the program's kind and numbers
    (continuous, fourier, hold)."""
    from . import maneuvers, programs

    if isinstance(program, maneuvers.ManeuverProgram):

        def labels(time):
            phase = program.phase_at(time)
            return f"{phase.label} ({phase.kind})" if phase else "parked"

        return labels
    if isinstance(program, programs.Hold):
        return lambda time: f"held: s = {program.s:.3g} (passive)"
    if isinstance(program, programs.Fourier):
        return lambda time: f"fourier: omega = {program.omega:.3g}, {program.harmonics} harmonics"
    nu = np.array2string(np.asarray(program.nu), precision=4, separator=", ")
    return lambda time: f"continuous: s0 = {program.s0:.3g}, nu = {nu}"


def resample(traj, t: np.ndarray):
    """A trajectory at the times t (within its own): linear in position and shape, normalised linear
    (nlerp, in one hemisphere) in the quaternion, and its per-sample extra arrays (contact_force, the
    disks' loads, ...) linear where finite, else from the sample before: for frames, not for analysis. At
    a sample's own time every value is that sample's."""
    from .trajectory import Trajectory

    t = np.clip(t, traj.t[0], traj.t[-1])
    q = _hemisphere(traj.quaternion)

    def cols(a):
        flat = np.asarray(a).reshape(len(traj.t), -1)
        if np.issubdtype(flat.dtype, np.floating) and np.isfinite(flat).all():
            out = np.column_stack([np.interp(t, traj.t, flat[:, k]) for k in range(flat.shape[1])])
        else:
            out = flat[np.clip(np.searchsorted(traj.t, t, side="right") - 1, 0, len(traj.t) - 1)]
        return out.reshape((len(t),) + np.shape(a)[1:])

    quat = cols(q)
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    extra = {k: cols(v) for k, v in traj.extra.items() if np.ndim(v) >= 1 and len(v) == len(traj.t)}
    return Trajectory(t, cols(traj.position), quat, cols(traj.shape), extra, traj.metadata)


def _hemisphere(q: np.ndarray) -> np.ndarray:
    """Quaternions flipped so that each is in the hemisphere of the one before (q and -q: one rotation)."""
    out = q.copy()
    for i in range(1, len(out)):
        if out[i] @ out[i - 1] < 0:
            out[i] = -out[i]
    return out


def encode(
    scn,
    traj,
    path: Path,
    *,
    preset: str = "fast",
    camera: str = "track",
    trail: str = "recent",
    fps: float = 30.0,
    progress=None,
    tracers: np.ndarray | None = None,
):
    """Render the frames of traj (one per sample) in scn's scene and encode them to path (.mp4 or .gif),
    atomically, with the trajectory's provenance as the video's comment; returns the frame count.
    tracers: their positions (frames, P, 3) at the frames (tracers.advect), drawn as small spheres."""
    import json

    from .trajectory import atomic_output

    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    look = PRESETS[preset]
    replay = Replay(
        scn.swimmer,
        traj,
        preset=look,
        camera=camera,
        trail=trail,
        labels=labels_for(scn.program),
        period=scn.program.period,
        scene=scn.scene,
        tracers=tracers,
    )
    keys = ("quadroar_mj", "backend", "backend_settings", "scenario", "scenario_source", "provenance")
    comment = json.dumps({k: traj.metadata.get(k) for k in keys})
    try:
        with atomic_output(path) as tmp:
            return write_video(
                tmp,
                replay.frames(),
                shape=(look.height, look.width),
                fps=fps,
                progress=progress,
                comment=comment,
            )
    finally:
        replay.close()


def video(
    what,
    path: str | os.PathLike,
    *,
    scenario=None,
    backend: str = "mujoco",
    camera: str = "track",
    preset: str = "fast",
    trail: str = "recent",
    fps: float = 30.0,
    speed: float = 1.0,
    max_frames: int = 0,
    progress: Callable[[float], None] | None = None,
    log: Callable[[str], None] | None = None,
    tracers: int = 0,
) -> int:
    """Render a scenario (run in ``backend`` at the frame times) or a trajectory (resampled at them; its
    scenario from its metadata, or ``scenario``) to an .mp4 or .gif video, offscreen; returns the frame
    count. tracers: that many passive tracers about the swimmer, advected by the scenario's flow
    (tracers.py: the analytic solver's swimmer, whichever backend renders). Works from a process that has
    already imported mujoco (ensure_gl)."""
    from . import runner
    from .scenario import Scenario, loads
    from .trajectory import Trajectory

    path = Path(path)
    if path.suffix.lower() not in (".mp4", ".gif"):
        raise ValueError(f"{path}: expected a video file name ending in .mp4 or .gif")
    ensure_gl(log)
    if isinstance(what, Scenario):
        scn = what
        t = frame_times(scn, fps=fps, speed=speed, max_frames=max_frames)
        traj = runner.run(scn, backend, t=t, log=log)
    elif isinstance(what, Trajectory):
        scn = scenario
        if scn is None:
            if "scenario" not in what.metadata:
                raise ValueError("this trajectory has no scenario in its metadata: pass scenario=")
            scn = loads(what.metadata["scenario"], source=what.metadata.get("scenario_source"))
        t = frame_times(scn, fps=fps, speed=speed, max_frames=max_frames)
        traj = resample(what, t[t <= what.t[-1] * (1 + 1e-12)])
    else:
        raise TypeError(f"expected a Scenario or a Trajectory, got {type(what).__name__}")
    n = traj.t.size
    return encode(
        scn,
        traj,
        path,
        preset=preset,
        camera=camera,
        trail=trail,
        fps=fps,
        progress=None if progress is None else (lambda k: progress(k / n)),
        tracers=_tracer_paths(scn, traj.t, tracers) if tracers else None,
    )


def _tracer_paths(scn, t, count):
    from . import tracers

    return tracers.paths(scn, t, count)


def ensure_gl(log: Callable[[str], None] | None = None) -> str:
    """An offscreen GL backend for mujoco.Renderer, before or after mujoco was imported.

    Before: choose_gl (MUJOCO_GL, the user's choice first). After, with MUJOCO_GL unset, mujoco has taken
    GLFW, which needs a display: if PyOpenGL is not loaded yet, the working one of EGL and OSMesa is set
    up now and handed to mujoco's renderer (what MUJOCO_GL would have done at import); otherwise a
    RenderError says, in one line, what to set before importing mujoco."""
    if os.environ.get("MUJOCO_GL") or "mujoco" not in sys.modules:
        return choose_gl(log)
    if "OpenGL" in sys.modules and not os.environ.get("PYOPENGL_PLATFORM"):
        raise RenderError(
            "mujoco and PyOpenGL were imported before an offscreen GL backend was chosen: set MUJOCO_GL=egl "
            "(or osmesa) in the environment before importing mujoco"
        )
    import importlib

    import mujoco

    for backend in GL_BACKENDS:
        if _probe(backend) is None:
            if not os.environ.get("PYOPENGL_PLATFORM"):
                os.environ["PYOPENGL_PLATFORM"] = backend
            context = importlib.import_module(f"mujoco.{backend}").GLContext
            renderer_module = importlib.import_module(mujoco.Renderer.__module__)
            renderer_module.gl_context.GLContext = context
            os.environ["MUJOCO_GL"] = backend
            return backend
    raise RenderError(
        "no offscreen OpenGL backend works (EGL, OSMesa); install Mesa's EGL (apt-get install libegl1) or "
        "OSMesa (apt-get install libosmesa6), and set MUJOCO_GL before importing mujoco"
    )
