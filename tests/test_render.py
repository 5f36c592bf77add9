"""Videos, plots, the paper's figures and the backend comparison: what users look at."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from quadroar_mj import analytic, cli, lie, paper, plots, scenario
from quadroar_mj import rendering as render
from quadroar_mj.mj import run as mb

ROOT = Path(__file__).resolve().parent.parent


def short_scenario(tmp_path, name="tour.yaml", **changes):
    data = yaml.safe_load((ROOT / "scenarios" / name).read_text())
    data.update(changes)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def tour_traj():
    scn = scenario.load(ROOT / "scenarios" / "tour.yaml")
    t = np.linspace(0.0, 60.0, 13)
    return scn, analytic.integrate(scn.swimmer, scn.program, t)


def disk_pixels(frame, rgb, tol=60):
    return np.argwhere(np.abs(frame.astype(int) - np.array(rgb)).sum(axis=2) < tol)


def test_frames_are_not_blank_and_the_swimmer_moves(tour_traj):
    scn, traj = tour_traj
    replay = render.Replay(scn.swimmer, traj, camera="fixed", period=scn.program.period)
    try:
        first, later = replay.frame(0), replay.frame(12)
    finally:
        replay.close()
    assert first.shape == (480, 640, 3) and first.dtype == np.uint8
    assert first.std() > 10  # not a blank image
    red = replay.legend[0][1]  # disk D1's colour
    a, b = disk_pixels(first, red), disk_pixels(later, red)
    assert len(a) > 5 and len(b) > 5
    assert np.linalg.norm(a.mean(axis=0) - b.mean(axis=0)) > 3  # D1 moved on screen
    assert np.abs(first.astype(int) - later.astype(int)).mean() > 0.5


def test_trail_is_drawn_and_bounded(tour_traj):
    scn, traj = tour_traj
    replay = render.Replay(scn.swimmer, traj, camera="track", period=scn.program.period)
    try:
        replay.frame(12)
        n_with = replay.renderer.scene.ngeom
        replay.frame(0)
        n_without = replay.renderer.scene.ngeom
    finally:
        replay.close()
    assert 0 < n_with - n_without <= render.overlays.TRAIL_SEGMENTS


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_render_command_writes_a_video_that_decodes(tmp_path, capsys, suffix):
    scn = short_scenario(tmp_path)
    out = tmp_path / f"tour{suffix}"
    code = cli.main(
        [
            "render",
            str(scn),
            "-o",
            str(out),
            "--backend",
            "analytic",
            "--fps",
            "10",
            "--speed",
            "4",
            "--max-frames",
            "24",
            "-q",
        ]
    )
    assert code == 0, capsys.readouterr().err
    n, size = render.count_frames(out)
    assert n == 24 and size == (640, 480)
    assert [p.name for p in tmp_path.iterdir() if ".part" in p.name] == []


def test_render_frames_come_from_the_physics_at_the_frame_rate(tmp_path, capsys):
    """The frame count is duration / (speed x period / fps) + 1, whatever the physics step."""
    path = short_scenario(tmp_path, "fig4_k2.yaml", duration={"periods": 2})
    out = tmp_path / "k2.mp4"
    assert cli.main(["render", str(path), "-o", str(out), "--fps", "12", "--speed", "0.5", "-q"]) == 0
    assert render.count_frames(out)[0] == 2 * 12 * 2 + 1


def test_render_rejects_bad_arguments(tmp_path, capsys):
    scn = short_scenario(tmp_path)
    for args, what in (
        (["-o", str(tmp_path / "v.avi")], ".mp4 or .gif"),
        (["-o", str(tmp_path / "no" / "v.mp4")], "does not exist"),
        (["-o", str(tmp_path / "v.mp4"), "--fps", "0"], "--fps"),
        (["-o", str(tmp_path / "v.mp4"), "--camera", "drone"], "--camera"),
        # issue 12, defect 17 and the frame guard
        (["-o", str(tmp_path / "v.mp4"), "--fps", "inf"], "--fps"),
        (["-o", str(tmp_path / "v.mp4"), "--fps", "1e6"], "--fps"),
        (["-o", str(tmp_path / "v.mp4"), "--speed", "1e-300"], "at most 100,000 unless --max-frames"),
        (["-o", str(tmp_path / "v.mp4"), "--speed", "nan"], "--speed"),
        (["-o", str(tmp_path / "v.mp4"), "--max-frames", "-3"], "--max-frames -3"),
        (["-o", str(tmp_path / "v.mp4"), "--max-frames", "1"], "--max-frames 1"),
    ):
        code = cli.main(["render", str(scn), *args])
        err = capsys.readouterr().err
        assert code == 2 and what in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "v.mp4").exists()


def test_gl_backend_probe(tmp_path):
    """choose_gl picks a working backend, and says what to install when none works."""
    code = (
        "import os; os.environ.pop('MUJOCO_GL', None); from quadroar_mj import rendering as render; "
        "print(render.choose_gl());"
        "render.GL_BACKENDS = ('nonexistent',); os.environ.pop('MUJOCO_GL');\n"
        "try:\n    render.choose_gl()\nexcept render.RenderError as e:\n    print('ERR', e)"
    )
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    first, second = proc.stdout.strip().splitlines()[:2]
    assert first in render.GL_BACKENDS
    assert second.startswith("ERR no offscreen OpenGL backend works") and "libosmesa6" in second


def test_plot_command(tmp_path, capsys):
    scn = short_scenario(tmp_path, "fig4_k2.yaml")
    out = tmp_path / "k2.png"
    assert cli.main(["plot", str(scn), "-o", str(out), "-q"]) == 0
    assert out.stat().st_size > 10_000


@pytest.mark.slow  # the suite's time (9 s): the figures' functions have tests of their own
def test_figures_command_writes_every_figure(tmp_path, capsys):
    outdir = tmp_path / "figs"
    assert cli.main(["figures", str(outdir), "-q"]) == 0
    for name in (*plots.PAPER_FIGURES, "fluids", "wall"):
        for fmt in ("png", "svg"):
            path = outdir / f"{name}.{fmt}"
            assert path.is_file() and path.stat().st_size > 5_000, path


def test_compare_table_holds_both_backends_numbers(tmp_path, capsys):
    path = short_scenario(tmp_path, "fig8.yaml", duration={"periods": 5})
    out = tmp_path / "cmp"
    assert cli.main(["compare", str(path), "-o", str(out), "-q"]) == 0
    printed = capsys.readouterr().out
    table = json.loads((out / "fig8_compare.json").read_text())
    assert (out / "fig8_compare.png").is_file() and (out / "fig8_compare.svg").is_file()
    scn = scenario.load(path)
    stroke = table["stroke_for_rates"]
    closed = paper.rates(scn.swimmer, stroke)
    ana = plots.measured_rates(scn.swimmer, stroke, lambda p, t: analytic.integrate(scn.swimmer, p, t))
    mj = plots.measured_rates(scn.swimmer, stroke, lambda p, t: mb.integrate(scn.swimmer, p, t))
    for key, row in table["rates"].items():
        assert row["closed_form"] == pytest.approx(closed[key], rel=1e-12)
        assert row["analytic"] == pytest.approx(ana[key], rel=1e-12)
        assert row["mujoco"] == pytest.approx(mj[key], rel=1e-12)
        assert row["analytic"] == pytest.approx(row["closed_form"], rel=1e-8)
        assert row["mujoco"] == pytest.approx(row["closed_form"], rel=5e-3)
        assert key in printed
    # MuJoCo's own error estimates (Romberg's), printed next to the measured differences: here from the three
    # runs alone (the column below), above the errors and within 10x of them (measured 5.0x and 2.0x)
    estimate = table["mujoco_error_estimate_over_size"]
    attitude = table["mujoco_attitude_error_estimate_rad"]
    assert estimate is not None and "MuJoCo's estimate, Romberg" in printed
    assert 0.1 <= table["max_position_error_over_size"] / estimate <= 1.0
    assert 0.1 <= table["max_attitude_error_rad"] / attitude <= 1.0
    assert table["mujoco_tolerance"] == 0.01 and table["mujoco_steps_per_period"] == [16, 32, 64]
    t = scn.sample_times()
    a = analytic.integrate(scn.swimmer, scn.program, t)
    m = mb.integrate(scn.swimmer, scn.program, t)
    size = np.ptp(a.position, axis=0).max()
    assert table["max_position_error_over_size"] == pytest.approx(
        np.linalg.norm(m.position - a.position, axis=1).max() / size, rel=1e-9
    )
    assert table["max_attitude_error_rad"] == pytest.approx(
        lie.rotation_angle(m.quaternion, a.quaternion).max(), rel=1e-9
    )


@pytest.mark.parametrize(
    "signum, status, group, backend",
    [(signal.SIGINT, 130, True, "mujoco"), (signal.SIGTERM, 143, False, "analytic")],
)
def test_signals_during_render_leave_no_file_and_no_ffmpeg(tmp_path, backend, signum, status, group):
    """Issue 12, defects 15-16: Ctrl-C from a terminal (the whole process group, ffmpeg included) or SIGTERM
    to quadroar alone while it renders: the documented status, no .part- file, no ffmpeg left running. Each
    signal once and each backend once (the backend only makes the trajectory before the frames)."""
    import psutil

    out = tmp_path / "v.mp4"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "quadroar_mj",
            "render",
            "fig5a",
            "-o",
            str(out),
            "--backend",
            backend,
            "--max-frames",
            "20000",
            "--set",
            "duration.periods=800",
            "--set",
            "mujoco.tolerance=0.1",  # fewer MuJoCo runs before the frames: what is tested is the render
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.time() + 90
    children = []
    while time.time() < deadline and not children:  # until ffmpeg runs: the frames are being encoded
        time.sleep(0.5)
        children = [c for c in psutil.Process(proc.pid).children(recursive=True) if "ffmpeg" in c.name()]
    assert children, "ffmpeg never started"
    time.sleep(1.0)
    if group:
        os.killpg(proc.pid, signum)
    else:
        proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    assert "Traceback" not in err and ("interrupted" if status == 130 else "terminated") in err
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    psutil.wait_procs(children, timeout=10)
    assert not any(c.is_running() and c.status() != psutil.STATUS_ZOMBIE for c in children)


def test_every_program_kind_has_an_overlay_label():
    """The overlay's program line for each kind (a Fourier or held program used to raise AttributeError)."""
    from quadroar_mj import rendering
    from quadroar_mj.programs import Continuous, Fourier, Hold

    assert "continuous" in rendering.labels_for(Continuous.from_k(omega=1.0, s0=1.0, k=2))(0.0)
    assert "fourier" in rendering.labels_for(Fourier(omega=1.0, s_mean=1.0, s_cos=(0.5,)))(0.0)
    assert "held: s = 0.5" in rendering.labels_for(Hold(s=0.5))(0.0)
