"""Saved results replayed (plot, render, compare from a file alone) and pictures that show the physics:
walls solid in videos and drawn in plots, the disks kept in frame, contacts marked."""

import shutil

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import cli, replay, runner, scenario
from quadroar_mj import rendering as render
from quadroar_mj.swimmer import DISK_NAMES


def _scenario_file(tmp_path, name, **overrides):
    """A gallery scenario as a file of its own, with overrides (dotted keys) applied."""
    scn = scenario.load(name, overrides)
    path = tmp_path / f"{name}.yaml"
    path.write_text(scn.to_yaml())
    return path


def test_a_saved_run_renders_with_nothing_but_the_file(tmp_path, capsys):
    """run -> .npz; the scenario file deleted and the result moved elsewhere; render and plot the file:
    the frames equal those of rendering the scenario directly (its samples include the video's frames)."""
    path = _scenario_file(tmp_path, "wall_slide", **{"duration.periods": 2, "output.samples_per_period": 30})
    scn = scenario.load(path)
    assert cli.main(["run", str(path), "--backend", "analytic", "-o", str(tmp_path / "run.npz"), "-q"]) == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.move(tmp_path / "run.npz", elsewhere / "run.npz")
    path.unlink()
    saved_scn, saved = replay.load(elsewhere / "run.npz")
    assert saved_scn == scn.with_overrides({}) or saved_scn.to_yaml() == scn.to_yaml()
    t = render.frame_times(saved_scn, fps=30, speed=1.0)
    assert np.abs(saved.t[:, None] - t[None]).min(axis=0).max() < 1e-12  # every frame is a saved sample
    direct = runner.run(scn, "analytic", t=t)
    frames = []
    for traj in (direct, render.resample(saved, t)):
        rp = render.Replay(scn.swimmer, traj, scene=scn.scene, period=scn.program.period)
        try:
            frames.append([rp.frame(i) for i in (0, 20, 59)])
        finally:
            rp.close()
    for a, b in zip(*frames, strict=True):
        np.testing.assert_array_equal(a, b)  # the same poses to the bit, so the same pixels
    out = elsewhere / "run.gif"
    assert cli.main(["render", str(elsewhere / "run.npz"), "-o", str(out), "--max-frames", "4", "-q"]) == 0
    assert render.count_frames(out)[0] == 4
    assert cli.main(["plot", str(elsewhere / "run.npz"), "-o", str(elsewhere / "run.png"), "-q"]) == 0
    assert (elsewhere / "run.png").stat().st_size > 10_000


def test_a_csv_trajectory_replays_too(tmp_path):
    path = tmp_path / "run.csv"
    assert cli.main(["run", "fig4_k2", "--set", "duration.periods=1", "-o", str(path), "-q"]) == 0
    fig = qm.plot(path)
    assert len(fig.axes) == 4
    assert cli.main(["plot", str(path), "-o", str(tmp_path / "p.png"), "-q"]) == 0


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: p.write_bytes(b"not a zip"), "not a saved trajectory"),
        (lambda p: np.savez(p, t=np.arange(3.0)), "not a saved trajectory"),
        (
            lambda p: qm.Trajectory(
                np.arange(2.0), np.zeros((2, 3)), np.tile([1.0, 0, 0, 0], (2, 1)), np.zeros((2, 5))
            ).save(p),
            "has no scenario",
        ),
    ],
)
def test_a_file_that_is_not_a_saved_run_is_one_line(tmp_path, capsys, make, message):
    path = tmp_path / "bad.npz"
    make(path)
    assert cli.main(["plot", str(path), "-o", str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and str(path) in err


def test_set_and_backend_are_refused_on_a_saved_run(tmp_path, capsys):
    path = tmp_path / "run.npz"
    assert cli.main(["run", "fig4_k2", "--set", "duration.periods=1", "-o", str(path), "-q"]) == 0
    for extra in (["--set", "duration.periods=3"], ["--backend", "mujoco"]):
        assert cli.main(["render", str(path), "-o", str(tmp_path / "v.gif"), *extra]) == 2
        err = capsys.readouterr().err
        assert extra[0] in err and ("saved run" in err or "finished run" in err)


def test_qm_plot_takes_a_trajectory_a_scenario_or_a_path(tmp_path):
    scn = qm.load("fig4_k2", overrides={"duration.periods": 1})
    traj = qm.run(scn, backend="analytic")
    traj.save(tmp_path / "run.npz")
    for what in (traj, scn, tmp_path / "run.npz", str(tmp_path / "run.npz")):
        fig = qm.plot(what)
        assert len(fig.axes) == 4
    fig = qm.plot(traj, kind="forces")
    assert fig.axes[0].get_ylabel() == "|force| on the disk"
    with pytest.raises(ValueError, match="kind"):
        qm.plot(traj, kind="flow")


def test_a_plot_with_walls_draws_them_and_the_gap(tmp_path):
    """corner: its two walls drawn in the projections that cut them (hatched on the solid side), and the
    gap and contact force series below; the third axis of a planar path is not round-off."""
    scn = qm.load("corner", overrides={"duration.periods": 6})
    traj = qm.run(scn, backend="mujoco")
    fig = qm.plot(traj)
    assert len(fig.axes) == 6
    xz = fig.axes[1]  # the (X1, X3) projection: wall_x (X1 = 14) and wall_z (X3 = -10)
    lines = [line for line in xz.get_lines() if line.get_linewidth() == 2.0]
    assert len(lines) == 2
    traces = sorted(tuple(np.round(np.r_[line.get_xdata(), line.get_ydata()], 6)) for line in lines)
    assert any(np.allclose(tr[:2], 14.0) for tr in traces) and any(np.allclose(tr[2:], -10.0) for tr in traces)
    gap_axes, force_axes = fig.axes[4], fig.axes[5]
    gap = gap_axes.get_lines()[0].get_ydata()
    assert gap.min() > 0 and gap[0] > 1  # starts clear of the walls, never through one
    assert force_axes.get_lines()[0].get_ydata().max() > 0  # it reaches the corner
    planar = qm.plot(qm.run(qm.load("fig4_k2", overrides={"duration.periods": 1}), backend="analytic"))
    lo, hi = planar.axes[3].get_ylim()  # X2 of a path in the X1-X3 plane: a visible span, not 1e-14
    assert hi - lo > 0.5


def _replay(name, overrides, **kwargs):
    scn = qm.load(name, overrides=overrides)
    t = render.frame_times(scn, fps=30, speed=kwargs.pop("speed", 1.0), max_frames=kwargs.pop("max_frames", 0))
    traj = runner.run(scn, kwargs.pop("backend", "mujoco"), t=t)
    return scn, traj, render.Replay(scn.swimmer, traj, scene=scn.scene, period=scn.program.period, **kwargs)


@pytest.mark.parametrize("name", ["corner", "wall_slide"])
def test_walls_are_seen_solid(name):
    """Wall pixels in the frame (MuJoCo's segmentation), and opaque: the same colour whatever is behind
    them (the tank's bottom repainted)."""
    scn, traj, rp = _replay(name, {"duration.periods": 1}, max_frames=4)
    try:
        walls = [g for g in range(rp.model.ngeom) if rp.model.geom(g).name.startswith("wall")]
        ids = rp.geom_ids(2)
        seen = np.isin(ids, walls)
        assert seen.mean() > 0.05, seen.mean()
        before = rp.frame(2)
        bottom = rp.model.geom("tank_bottom")
        rp.model.mat_rgba[bottom.matid] = [1.0, 0.0, 0.0, 1.0]
        rp.model.geom_rgba[bottom.id] = [1.0, 0.0, 0.0, 1.0]
        after = rp.frame(2)
        diff = np.abs(after.astype(int) - before.astype(int)).sum(-1)
        assert diff[seen].max() == 0  # nothing shows through a wall
        assert diff[~seen].max() > 100  # though the repainted bottom is in view (the check can fail)
        # the control: walls as they were drawn before (translucent) let the repainted bottom through
        wall_material = rp.model.geom(walls[0]).matid
        rp.model.mat_rgba[wall_material, 3] = 0.25
        translucent = rp.frame(2)
        rp.model.mat_rgba[bottom.matid] = [0.0, 1.0, 0.0, 1.0]
        rp.model.geom_rgba[bottom.id] = [0.0, 1.0, 0.0, 1.0]
        through = np.abs(rp.frame(2).astype(int) - translucent.astype(int)).sum(-1)
        assert through[seen].max() > 30
    finally:
        rp.close()


def test_a_contact_is_marked_in_the_video():
    """In corner, once a disk touches a wall: the magenta ring and arrow are drawn, and the overlay names
    the gap and the force."""
    from quadroar_mj import overlays

    scn, traj, rp = _replay("corner", {"duration.periods": 40}, speed=4.0)
    try:
        k = int(np.argmax(traj.extra["contact_force"]))
        assert traj.extra["contact_force"][k] > 0
        frame = rp.frame(k)
        magenta = np.abs(frame.astype(int) - (255 * overlays.CONTACT_RGBA[:3]).astype(int)).sum(-1) < 60
        assert magenta.sum() > 50
        assert "contact force" in rp.marks.label(k, scn.swimmer.a)
        free = rp.frame(0)
        assert (np.abs(free.astype(int) - (255 * overlays.CONTACT_RGBA[:3]).astype(int)).sum(-1) < 60).sum() < 5
    finally:
        rp.close()


def test_the_tracking_camera_keeps_every_disk_in_every_frame_of_the_tour():
    scn, traj, rp = _replay("tour", {}, speed=6.0, backend="analytic")
    try:
        disks = [rp.model.geom(name).id for name in DISK_NAMES]
        assert traj.t.size > 30
        for i in range(traj.t.size):
            ids = rp.geom_ids(i)
            for d in disks:
                assert (ids == d).any(), f"disk {d} out of frame {i}"
            edge = np.concatenate([ids[0], ids[-1], ids[:, 0], ids[:, -1]])
            assert not np.isin(edge, disks).any(), f"a disk cut at the frame's edge in frame {i}"
    finally:
        rp.close()


def test_trail_modes():
    scn, traj, rp = _replay("fig4_k2", {"duration.periods": 2}, backend="analytic", trail="off")
    try:
        rp.frame(40)
        off = rp.renderer.scene.ngeom
        rp.trail = "full"
        rp.frame(40)
        assert rp.renderer.scene.ngeom > off
    finally:
        rp.close()
    with pytest.raises(ValueError, match="trail"):
        render.Replay(scn.swimmer, traj, trail="long")


def test_compare_in_a_wall_scene_has_an_error_bar(tmp_path, capsys):
    """corner: no accuracy control there (contacts), so compare states an estimate from a run at half the
    step (twice the change, first order); before MuJoCo's first contact it bounds the difference from the
    analytic run within a factor of two either way (measured 0.97), and the figure shows it and the table."""
    assert cli.main(["compare", "corner", "--set", "duration.periods=20", "-o", str(tmp_path), "-q"]) == 0
    printed = capsys.readouterr().out
    table = __import__("json").loads((tmp_path / "corner_compare.json").read_text())
    assert "2 x the change at a halved step" in table["mujoco_error_estimate_kind"]
    before, estimate = table["max_position_error_before_contact_over_size"], table["mujoco_error_estimate_over_size"]
    assert table["mujoco_first_contact_time"] > 0 and "first wall contact" in printed
    assert 0.5 < before / estimate < 2.0, (before, estimate)
    # the rate table is measured in free space with the accuracy control the walls turned off here
    for row in table["rates"].values():
        assert row["mujoco"] == pytest.approx(row["closed_form"], rel=2e-3)


def test_compare_takes_a_saved_run(tmp_path, capsys):
    path = tmp_path / "k2.npz"
    assert (
        cli.main(["run", "fig4_k2", "--set", "duration.periods=3", "--backend", "mujoco", "-o", str(path), "-q"]) == 0
    )
    assert cli.main(["compare", str(path), "-o", str(tmp_path / "cmp"), "-q"]) == 0
    table = __import__("json").loads((tmp_path / "cmp" / "k2_compare.json").read_text())
    saved = qm.Trajectory.load(path)
    direct = qm.run(qm.load("fig4_k2", overrides={"duration.periods": 3}), backend="analytic")
    size = max(np.ptp(direct.position, axis=0).max(), 1.0)
    expected = np.linalg.norm(saved.position - direct.position, axis=1).max() / size
    assert table["max_position_error_over_size"] == pytest.approx(expected, rel=1e-9)
