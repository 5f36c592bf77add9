"""Make the README's and the docs' pictures: a rendered frame of the swimmer, one of it pressed into a
corner, the paper's Fig. 8 orbit, the tour as a GIF, the corner run's plot (walls, gap, contact force),
the tour's disk loads, and the spacing sweep's map.

Run: MUJOCO_GL=egl python scripts/readme_figures.py  (writes docs/swimmer.png, corner.png, fig8_orbit.png,
tour.gif, corner_plot.png, forces.png and atlas.png; about a minute)
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mediapy  # noqa: E402
import mujoco  # noqa: E402

from quadroar_mj import analytic, scenario  # noqa: E402
from quadroar_mj import rendering as render  # noqa: E402
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.mj import build  # noqa: E402
from quadroar_mj.programs import Continuous  # noqa: E402
from quadroar_mj.swimmer import Swimmer  # noqa: E402

DOCS = Path(__file__).resolve().parent.parent / "docs"


def frame():
    sw = Swimmer()
    built = build.build(sw, None, timestep=0.05, drag="none", scene="free")
    m = built.model
    d = mujoco.MjData(m)
    d.qpos[3:7] = [math.cos(0.3), 0, 0, math.sin(0.3)]
    d.qpos[built.shape_qpos] = [1.5, 1.5, -0.6, -0.6, 0.6, 0.6]  # a transverse-stroke configuration
    mujoco.mj_forward(m, d)
    with mujoco.Renderer(m, 480, 800) as renderer:
        renderer.update_scene(d, camera="track")
        mediapy.write_image(DOCS / "swimmer.png", renderer.render())


def corner():
    """The corner scenario in MuJoCo (wall hydrodynamics and contact), at its largest contact force."""
    scn = scenario.load(DOCS.parent / "scenarios" / "corner.yaml")
    traj = mjb.simulate(scn, scn.sample_times())
    i = int(traj.extra["contact_force"].argmax())
    replay = render.Replay(
        scn.swimmer,
        traj,
        camera="fixed",
        scene=scn.scene,
        period=scn.program.period,
        trail="full",
        preset=render.PRESETS["pretty"],
    )
    # from above the fluid, looking into the corner the walls X1 = 14 and X3 = -10 make
    replay.camera.lookat[:] = traj.position[i]
    replay.camera.distance, replay.camera.azimuth, replay.camera.elevation = 24.0, 150.0, -35.0
    try:
        mediapy.write_image(DOCS / "corner.png", replay.frame(i))
    finally:
        replay.close()


def orbit():
    sw = Swimmer()
    eps = 0.002
    prog = Continuous(omega=1.0, s0=sw.l / 2, nu=(0.5, 1 / (2 + eps), -0.5, -1 / (2 - eps)))
    traj = analytic.integrate(sw, prog, analytic.sample_times(prog, periods=15000, samples_per_period=4))
    x = traj.position
    fig = plt.figure(figsize=(11, 3.8))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    ax.plot(x[:, 0], x[:, 1], x[:, 2], lw=0.3)
    ax.set_xlabel("$X_1$"), ax.set_ylabel("$X_2$"), ax.set_zlabel("$X_3$")
    for k, (i, j) in enumerate(((0, 2), (1, 2)), start=2):
        a = fig.add_subplot(1, 3, k)
        a.plot(x[:, i], x[:, j], lw=0.3)
        a.set_xlabel(f"$X_{i + 1}$"), a.set_ylabel(f"$X_{j + 1}$"), a.set_aspect("equal")
    fig.suptitle("Fig. 8: s0 = l/2, eps = 0.002, 15000 periods (analytic solver, 0.4 s)")
    fig.tight_layout()
    fig.savefig(DOCS / "fig8_orbit.png", dpi=110)


def tour():
    """The tour in 96 frames (the whole scenario), MuJoCo, fast preset, the tracking camera."""
    scn = scenario.load(DOCS.parent / "scenarios" / "tour.yaml")
    periods = scn.sample_times()[-1] / scn.program.period
    render.video(scn, DOCS / "tour.gif", speed=periods * 30.0 / 95.0, max_frames=96)


def plots():
    """The corner run's plot (its walls, the gap to them, the contact force) and the tour's disk loads."""
    import quadroar_mj as qm

    corner_run = qm.run(scenario.load(DOCS.parent / "scenarios" / "corner.yaml"), backend="mujoco")
    qm.plot(corner_run, title="corner (MuJoCo): the path, the walls, the gap and the contact force").savefig(
        DOCS / "corner_plot.png", dpi=100
    )
    tour_run = qm.run(
        scenario.load(DOCS.parent / "scenarios" / "tour.yaml", {"duration.periods": 12}), backend="analytic"
    )
    qm.plot(tour_run, kind="forces", title="the tour's first 12 periods: each disk's load").savefig(
        DOCS / "forces.png", dpi=100
    )


def atlas(tmp):
    """The gallery's spacing_stokes sweep, mapped as in docs/sweeps.md."""
    from quadroar_mj import plots as figures
    from quadroar_mj import sweeps

    ds = sweeps.sweep("spacing_stokes", Path(tmp) / "spacing.zarr", workers=2)
    figures.save_figure(
        figures.atlas(ds, component="x", over="fluid.model=free_space"), DOCS / "atlas", formats=("png",)
    )


if __name__ == "__main__":
    import tempfile

    DOCS.mkdir(exist_ok=True)
    frame()
    corner()
    orbit()
    tour()
    plots()
    with tempfile.TemporaryDirectory() as tmp:
        atlas(tmp)
    print(f"wrote swimmer.png, corner.png, fig8_orbit.png, tour.gif, corner_plot.png, forces.png, atlas.png in {DOCS}")
