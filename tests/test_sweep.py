"""Parameter surveys (quadroar sweep, qm.sweep): the grid, Dask, the Zarr store, resume, failures."""

import os
import threading

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import cli, orbits, plots, sweeps

pytest.importorskip("dask.distributed")
pytest.importorskip("xarray")

SMALLEST = """\
base: fig4_k2                     # a gallery name or a path
backend: analytic
set: {duration.periods: 10}       # overrides for every point
axes:
  geometry.b: [4.0, 5.0, 6.0]
  program.s0: {linspace: [1.0, 2.5, 4]}
"""


@pytest.fixture(scope="module")
def client():
    """One local cluster of two worker processes for the module (a cluster takes seconds to start)."""
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    with Client(cluster) as c:
        yield c
    cluster.close()


def test_the_smallest_sweep_file_works_as_written(tmp_path, capsys):
    path = tmp_path / "k2.yaml"
    path.write_text(SMALLEST)
    out = tmp_path / "k2.zarr"
    code = cli.main(["sweep", str(path), "-o", str(out), "--workers", "2"])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "12 points" in err
    ds = qm.open_sweep(out)
    assert dict(ds.sizes) == {"geometry.b": 3, "program.s0": 4, "xyz": 3, "wxyz": 4}
    np.testing.assert_array_equal(ds["program.s0"].values, [1.0, 1.5, 2.0, 2.5])
    assert ds["done"].values.all() and (ds["error"].values == "").all()
    assert ds.attrs["sweep"] == SMALLEST and ds.attrs["backend"] == "analytic"
    # every point is the run of its scenario, bit for bit
    for b in (4.0, 5.0, 6.0):
        for s0 in (1.0, 1.5, 2.0, 2.5):
            traj = qm.run(qm.load("fig4_k2", {"duration.periods": 10, "geometry.b": b, "program.s0": s0}))
            point = ds.sel({"geometry.b": b, "program.s0": s0})
            np.testing.assert_array_equal(point["final_position"].values, traj.position[-1])
            np.testing.assert_array_equal(point["final_quaternion"].values, traj.quaternion[-1])
            np.testing.assert_allclose(point["mean_velocity"].values, traj.position[-1] / traj.t[-1], rtol=1e-12)
            for key in ("mean_power", "energy_per_period", "lighthill_efficiency"):  # what the stroke costs
                assert float(point[key]) == pytest.approx(traj.metadata["energetics"][key], rel=1e-12)
    # the k = 2 mode drifts along X3 by (5 - 2 sqrt 6) pi s0 per period
    drift = ds["mean_velocity"].sel(xyz="z").values * 2 * np.pi
    np.testing.assert_allclose(drift, np.broadcast_to(qm_paper_step(ds["program.s0"].values), (3, 4)), rtol=1e-9)
    assert np.isinf(ds["min_wall_gap"].values).all() and (ds["wall_time"].values > 0).all()


def qm_paper_step(s0):
    from quadroar_mj import paper

    return np.array([paper.k2_step(v) for v in s0])


def test_axes_kinds():
    plan = sweeps.from_text(
        "base: fig4_k2\n"
        "axes:\n"
        "  program.s0: {logspace: [-1, 0, 3]}\n"
        "  spacing: {zip: {geometry.b: [4, 6], geometry.l: [4, 6]}}\n"
        "  draw: {random: {seed: 7, count: 5, keys: {program.omega: {loguniform: [0.5, 2]}, "
        "'program.theta0[0]': {uniform: [0, 1]}}}}\n"
        "  program.nu: [[0.5, 0.5, -0.5, -0.5], [0.4, 0.4, -0.4, -0.4]]\n"
    )
    assert plan.shape == (3, 2, 5, 2) and plan.size == 60
    np.testing.assert_allclose([v[0] for v in plan.axes[0].values], [0.1, 10**-0.5, 1.0])
    over = plan.overrides_at(np.ravel_multi_index((2, 1, 3, 1), plan.shape))
    assert over["program.s0"] == 1.0 and over["geometry.b"] == 6 and over["geometry.l"] == 6
    assert over["program.nu"] == [0.4, 0.4, -0.4, -0.4]
    draws = [v for v in plan.axes[2].values]
    again = sweeps.from_text(plan.text).axes[2].values
    assert draws == list(again)  # seeded: the same draws every time
    assert all(0.5 <= w <= 2 and 0 <= r <= 1 for w, r in draws)
    coords = plan.axes[1].coords()
    assert coords["spacing"] == [0, 1] and coords["geometry.b"] == [4, 6]


@pytest.mark.parametrize(
    "text, key",
    [
        ("axes: {geometry.b: [4]}\n", "base"),
        ("base: fig4_k9\naxes: {geometry.b: [4]}\n", "the gallery has"),
        ("base: fig4_k2\naxes: {}\n", "axes"),
        ("base: fig4_k2\naxes: {geometry.b: {linspace: [1, 2]}}\n", "axes.geometry.b.linspace"),
        ("base: fig4_k2\naxes: {geometry.b: 4}\n", "axes.geometry.b"),
        ("base: fig4_k2\naxes: {eps: [1, 2]}\n", "axes.eps"),
        ("base: fig4_k2\naxes: {s: {zip: {geometry.b: [4, 5], geometry.l: [4]}}}\n", "axes.s.zip"),
        ("base: fig4_k2\naxes: {geometry.b: [0.5]}\n", "the first point (geometry.b=0.5) does not load"),
        ("base: fig4_k2\nbackend: comsol\naxes: {geometry.b: [4]}\n", "backend"),
        ("base: fig4_k2\naxes: {geometry.b: [4]}\nrecord: {everything: true}\n", "record.everything"),
    ],
)
def test_bad_sweep_files_name_the_key(tmp_path, capsys, text, key):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    code = cli.main(["sweep", str(path), "-o", str(tmp_path / "o.zarr")])
    err = capsys.readouterr().err
    assert code == 2 and key in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o.zarr").exists()


def test_a_failed_point_records_its_error_and_the_sweep_goes_on(tmp_path, client):
    ds = qm.sweep(
        "fig4_k2",
        tmp_path / "s.zarr",
        axes={"geometry.b": [5.0, 0.5, 6.0]},  # a < b fails at the second point only
        overrides={"duration.periods": 2},
        client=client,
    )
    errors = ds["error"].values
    assert errors[0] == "" and errors[2] == "" and "geometry.a" in errors[1] and "b = 0.5" in errors[1]
    assert ds["done"].values.all()
    assert np.isnan(ds["final_position"].values[1]).all() and np.isfinite(ds["final_position"].values[[0, 2]]).all()


def test_resume_runs_only_the_points_not_done(tmp_path, client):
    out = tmp_path / "r.zarr"
    plan = sweeps.from_text(SMALLEST.replace("10}", "2}"))
    first = sweeps.run(plan, out, client=client)
    assert (first.ran, first.skipped, first.failed) == (12, 0, 0)
    reference = qm.open_sweep(out)["final_position"].values.copy()
    import zarr

    group = zarr.open_group(str(out), mode="r+")
    group["done"][1, 2] = False
    group["final_position"][1, 2] = np.nan
    group["done"][2, 0] = False
    again = sweeps.run(plan, out, client=client, resume=True)
    assert (again.ran, again.skipped) == (2, 10)
    np.testing.assert_array_equal(qm.open_sweep(out)["final_position"].values, reference)
    with pytest.raises(qm.ScenarioError, match="exists"):
        sweeps.run(plan, out, client=client)  # not over a finished store without --resume
    other = sweeps.from_text(SMALLEST.replace("10}", "3}"))
    with pytest.raises(qm.ScenarioError, match="another sweep"):
        sweeps.run(other, out, client=client, resume=True)


def test_a_derived_key_from_a_free_axis(tmp_path, client):
    """The detuning eps of Figs. 5-8 enters nu non-linearly: nu = (w/2, w/2, -w/(2+eps), -w/(2+eps))."""

    def nu(point):
        return [0.5, 0.5, -1 / (2 + point["eps"]), -1 / (2 + point["eps"])]

    ds = qm.sweep(
        "fig5a",
        tmp_path / "eps.zarr",
        axes={"eps": np.array([0.0, 0.007, 0.02])},
        overrides={"duration.periods": 20},
        derived={"program.nu": nu},
        trajectories=True,
        client=client,
    )
    np.testing.assert_array_equal(ds["eps"].values, [0.0, 0.007, 0.02])
    for i, eps in enumerate((0.0, 0.007, 0.02)):
        traj = qm.run(qm.load("fig5a", {"duration.periods": 20, "program.nu": nu({"eps": eps})}))
        np.testing.assert_array_equal(ds["final_position"].values[i], traj.position[-1])
        np.testing.assert_array_equal(ds["trajectory_position"].values[i], traj.position)
    rotation = np.linalg.norm(ds["mean_rotation_rate"].values, axis=1)
    assert rotation[0] < 1e-12 < rotation[1] < rotation[2]  # detuned: the orbit turns, faster with eps


def test_a_worker_that_dies_mid_sweep_loses_no_point(tmp_path, client):
    """MuJoCo points one per task near a wall: a worker killed after the first point has its tasks rerun;
    every point is written once, with the value a clean run gives."""
    plan = sweeps.from_dict(
        {
            "base": "wall_45",
            "backend": "mujoco",
            # the sphere factors, whatever the gallery's file names: with disk_walls the last three reach
            # the wall and rest at the same gap, so the gaps would not fall with the start
            "set": {"duration.periods": 3, "fluid.model": "walls"},
            "axes": {"initial.position[0]": [4.0, 6.0, 8.0, 9.0, 9.5, 10.0]},
        }
    )
    killed = []

    def die_soon():  # runs on the worker: it answers, then its process ends mid-task
        import threading as th

        th.Timer(0.05, os._exit, args=(1,)).start()

    def kill_one(done, total):
        if not killed:
            worker = next(iter(client.scheduler_info()["workers"]))
            client.run(die_soon, workers=[worker])
            killed.append(worker)

    report = sweeps.run(plan, tmp_path / "w.zarr", client=client, progress=kill_one)
    assert killed and report.ran == 6 and report.failed == 0
    ds = qm.open_sweep(tmp_path / "w.zarr")
    assert ds["done"].values.all() and (ds["error"].values == "").all()
    for i in (0, 5):
        values, _, error = sweeps.run_point(plan, i)
        assert error == ""
        np.testing.assert_array_equal(ds["final_position"].values[i], values["final_position"])
        assert ds["min_wall_gap"].values[i] == values["min_wall_gap"]
    gaps = ds["min_wall_gap"].values
    assert np.isfinite(gaps).all() and (np.diff(gaps) < 0).all()  # started nearer the wall, came nearer to it
    client.wait_for_workers(2, timeout=60)  # the nanny restarted it, for the next test


def test_dry_run_and_progress(tmp_path, capsys):
    path = tmp_path / "k2.yaml"
    path.write_text(SMALLEST)
    assert cli.main(["sweep", str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "12 points (geometry.b 3 x program.s0 4)" in out and "about" in out
    assert not list(tmp_path.glob("*.zarr"))


def test_the_gallery_sweep_and_its_atlas(tmp_path, capsys, client):
    assert "spacing_stokes" in sweeps.gallery()
    plan = sweeps.load(sweeps.resolve("spacing_stokes"))
    small = sweeps.from_dict(
        {
            "base": plan.base,
            "backend": "analytic",
            "set": dict(plan.overrides),
            "axes": {"geometry.b": [4.0, 6.0], "geometry.l": [4.0, 6.0], "fluid.model": ["free_space", "stokes"]},
        }
    )
    sweeps.run(small, tmp_path / "a.zarr", client=client)
    ds = qm.open_sweep(tmp_path / "a.zarr")
    speed = ds["mean_velocity"].sel(xyz="x")
    ratio = (speed.sel({"fluid.model": "stokes"}) / speed.sel({"fluid.model": "free_space"})).values
    assert (ratio > 1.03).all() and ratio[1, 1] < ratio[0, 0]  # interactions speed it up, less when apart
    png = tmp_path / "atlas.png"
    code = cli.main(
        ["plot", str(tmp_path / "a.zarr"), "-o", str(png), "--component", "x", "--over", "fluid.model=free_space"]
    )
    assert code == 0 and png.stat().st_size > 10_000, capsys.readouterr().err
    fig = plots.atlas(ds, component="x")
    assert (fig.axes[0].get_xlabel(), fig.axes[0].get_ylabel()) == ("b / a", "l / a")
    twice = ds.assign_attrs(base_scenario=qm.load(plan.base, overrides={"geometry.a": 2.0}).to_yaml())
    assert np.allclose(plots.atlas(twice, component="x").axes[0].get_xlim(), (1.5, 3.5))  # b / a = 2, 3 at a = 2
    code = cli.main(["plot", str(tmp_path / "a.zarr"), "-o", str(png), "--var", "nothing"])
    assert code == 2 and "nothing" in capsys.readouterr().err


def test_sweeps_run_in_a_thread_do_not_need_the_main_thread(tmp_path, client):
    """The API works from a notebook's worker thread too (no signal handlers needed)."""
    result = {}

    def work():
        result["ds"] = qm.sweep("fig4_k2", tmp_path / "t.zarr", axes={"program.s0": [1.0, 2.0]}, client=client)

    thread = threading.Thread(target=work)
    thread.start()
    thread.join(120)
    assert result["ds"]["done"].values.all()


@pytest.mark.slow  # the suite's time: test_docs runs the same page's blocks as written
def test_the_docs_python_example_runs(tmp_path, monkeypatch):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "sweeps.md").read_text()
    block = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "qm.sweep(" in b)
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(block, namespace)
    ds = namespace["ds"]
    assert dict(ds.sizes)["eps"] == 11 and ds["done"].values.all()
    turn = np.abs(ds["mean_rotation_rate"].sel(xyz="y").values)
    assert turn[0].max() < 1e-12 and (turn[1:] > 0).all()  # eps = 0 does not turn; a detuned orbit does


def test_resume_after_an_interrupted_sweep_gives_the_uninterrupted_dataset(tmp_path, capsys, monkeypatch, client):
    """Ctrl-C after the first task: exit 130, the store keeps what was done; --resume completes it, and
    the Dataset equals that of a sweep never interrupted (but for the wall times). The interrupted sweep
    runs on its own local cluster (closed with it, so that no task of it writes later); the resumed and
    the whole one on the module's (a cluster's start costs seconds)."""
    path = tmp_path / "s.yaml"
    path.write_text(
        "base: fig4_k2\nbackend: mujoco\nset: {duration.periods: 2}\naxes: {program.s0: {linspace: [0.5, 2.5, 6]}}\n"
    )
    calls = []
    real = cli.Interrupt.check

    def interrupt_on_the_second_update():
        calls.append(None)
        if len(calls) == 2:
            raise KeyboardInterrupt
        real()

    monkeypatch.setattr(cli.Interrupt, "check", staticmethod(interrupt_on_the_second_update))
    out = tmp_path / "s.zarr"
    code = cli.main(["sweep", str(path), "-o", str(out), "--workers", "2", "-q"])
    err = capsys.readouterr().err
    assert code == 130 and "--resume continues" in err, err
    partial = qm.open_sweep(out)["done"].values
    assert 1 <= partial.sum() < 6  # the tasks running when it stopped finish and write their points
    monkeypatch.setattr(cli.Interrupt, "check", staticmethod(real))
    shared = ["--scheduler", client.scheduler.address, "-q"]
    assert cli.main(["sweep", str(path), "-o", str(out), "--resume", *shared]) == 0
    whole = tmp_path / "whole.zarr"
    assert cli.main(["sweep", str(path), "-o", str(whole), *shared]) == 0
    a, b = qm.open_sweep(out).load(), qm.open_sweep(whole).load()
    assert a.drop_vars("wall_time").equals(b.drop_vars("wall_time"))


def test_an_existing_scheduler_by_address(tmp_path, capsys, client):
    """--scheduler ADDRESS runs on a cluster that is already there (as dask-jobqueue or Kubernetes give)."""
    path = tmp_path / "k2.yaml"
    path.write_text(SMALLEST.replace("10}", "2}"))
    address = client.scheduler.address
    code = cli.main(["sweep", str(path), "-o", str(tmp_path / "s.zarr"), "--scheduler", address])
    err = capsys.readouterr().err
    assert code == 0 and f"the scheduler at {address}" in err, err
    assert qm.open_sweep(tmp_path / "s.zarr")["done"].values.all()
    assert len(client.scheduler_info()["workers"]) == 2  # the cluster is left as it was


def test_the_lyapunov_exponent_and_the_orbit_type_as_sweep_variables(tmp_path, client):
    """record: {orbit: true} adds each point's exponent per period and its orbit's type, the same as
    orbits.lyapunov and orbits.classify give for that point's scenario; without it they are not there."""
    nus = [[0.5, 0.5, -0.49825, -0.49825], [0.5, 0.5, -0.5, -0.5]]  # Fig. 5(a)'s rosette, the k = 2 drift
    common = {"duration.periods": 400, "output.samples_per_period": 1}
    ds = qm.sweep("fig5a", tmp_path / "o.zarr", axes={"program.nu": nus}, overrides=common, orbit=True, client=client)
    assert (ds["error"].values == "").all()
    assert list(ds["orbit"].values) == ["quasi-periodic", "drifting"]
    for i, nu in enumerate(nus):
        scn = qm.load("fig5a", {**common, "program.nu": nu})
        exponent = orbits.lyapunov(scn, 400)
        assert float(ds["lyapunov"].values[i]) == exponent.value * scn.program.period
        assert orbits.classify(scn, qm.run(scn), exponent).kind == ds["orbit"].values[i]
    assert 0 < ds["lyapunov"].values.max() < 1e-2  # zero in free space, falling like ln(t) / t
    plain = qm.sweep("fig5a", tmp_path / "p.zarr", axes={"program.nu": nus[:1]}, overrides=common, client=client)
    assert "lyapunov" not in plain and "orbit" not in plain


def test_a_map_of_the_orbit_types():
    """The orbit's type is a category per point: the map draws its index with the categories on the colour
    bar (empty strings, failed points, blank), and refuses a ratio of categories."""
    import json

    import xarray as xr

    kinds = np.array([["drifting", "quasi-periodic"], ["", "drifting"]])
    ds = xr.Dataset(
        {"orbit": (("program.s0", "program.omega"), kinds)},
        coords={"program.s0": [1.0, 2.0], "program.omega": [1.0, 2.0]},
        attrs={
            "axes": json.dumps(
                [{"name": "program.s0", "keys": ["program.s0"]}, {"name": "program.omega", "keys": ["program.omega"]}]
            )
        },
    )
    fig = plots.atlas(ds, var="orbit")
    bar = fig.axes[-1]
    assert [t.get_text() for t in bar.get_yticklabels()] == ["drifting", "quasi-periodic"]
    mesh = fig.axes[0].collections[0].get_array()
    assert np.ma.getmaskarray(mesh).sum() + np.isnan(np.ma.filled(mesh, np.nan)).sum() >= 1  # the failed point
    with pytest.raises(ValueError, match="category"):
        plots.atlas(ds, var="orbit", over="program.s0=1.0")
