"""Benchmark offscreen rendering: frames per second at 640x480 with the fast preset, with and without
encoding, for the tracking and the fixed camera.

Run: python scripts/bench_render.py [--frames 240] [--scenario scenarios/tour.yaml]
(MUJOCO_GL is chosen as `quadroar render` does: the user's, else EGL, else OSMesa.)
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from quadroar_mj import rendering as render

ROOT = Path(__file__).resolve().parent.parent


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=240)
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "tour.yaml"))
    args = ap.parse_args()
    backend = render.choose_gl()

    import numpy as np

    from quadroar_mj import analytic, scenario

    scn = scenario.load(args.scenario)
    end = scn.sample_times()[-1]
    t = np.linspace(0.0, end, args.frames)
    traj = analytic.integrate(scn.swimmer, scn.program, t)
    print(f"GL backend {backend}; {args.frames} frames of {Path(args.scenario).name}")
    for preset_name in ("fast", "pretty"):
        preset = render.PRESETS[preset_name]
        for camera in render.CAMERAS:
            replay = render.Replay(scn.swimmer, traj, preset=preset, camera=camera, period=scn.program.period)
            replay.frame(0)
            start = time.perf_counter()
            for i in range(len(t)):
                replay.frame(i)
            frames_only = len(t) / (time.perf_counter() - start)
            with tempfile.TemporaryDirectory() as tmp:
                start = time.perf_counter()
                render.write_video(Path(tmp) / "v.mp4", replay.frames(), shape=(preset.height, preset.width), fps=30)
                encoded = len(t) / (time.perf_counter() - start)
            replay.close()
            print(
                f"  {preset_name:<6} {preset.width}x{preset.height} camera {camera:<5}: "
                f"{frames_only:6.1f} frames/s rendered, {encoded:6.1f} frames/s rendered and encoded (mp4)"
            )


if __name__ == "__main__":
    main()
