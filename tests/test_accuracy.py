"""MuJoCo's accuracy control (mujoco.tolerance): runs at halved steps until the backend's own error
estimate meets the tolerance, measured against the analytic solver (exact to 1e-9 here)."""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import lie
from quadroar_mj import regime as settings
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.mj import regime as mjregime
from quadroar_mj.mj import run as mb


def errors(scn, mj):
    an = qm.run(scn, backend="analytic")
    scale = max(np.ptp(an.position, axis=0).max(), scn.swimmer.l, scn.swimmer.b)
    position = np.linalg.norm(mj.position - an.position, axis=1).max() / scale
    return position, lie.rotation_angle(mj.quaternion, an.quaternion).max()


@pytest.mark.slow  # 20-30 s (2010 periods, four runs); the tolerance control is tested on fig8 below by default
def test_fig5a_at_its_defaults_meets_the_tolerance_by_its_own_estimate():
    """The README's Fig. 5(a), 2010 periods, at the defaults: within 1 % of the orbit's size in position
    and 0.01 rad in attitude, and the estimate neither misses the error nor cries wolf (measured: error
    3.0e-4, estimate 1.3e-3, after runs at 20 to 320 steps a period)."""
    scn = qm.load("fig5a")
    assert scn.mujoco.regime.tolerance == 0.01
    lines = []
    mj = qm.run(scn, backend="mujoco", log=lines.append)
    position, attitude = errors(scn, mj)
    estimate = float(mj.extra["error_estimate"])
    assert max(position, attitude) <= estimate <= 0.01
    assert estimate <= 20 * max(position, attitude)
    runs = mj.extra["steps_per_period"]
    assert runs.size >= 4 and (np.diff(runs) == runs[:-1]).all()  # each run halves the last one's step
    assert any("tolerance 0.01: met" in line for line in lines)
    assert mj.metadata["backend_settings"]["tolerance"] == 0.01


def test_a_tighter_tolerance_adds_runs_and_the_error_follows():
    """Fig. 8's first 100 periods at 1e-2, 1e-4 and 1e-6: every result meets its tolerance, measured."""
    base = qm.load("fig8", overrides={"duration.periods": 100})
    counts = []
    for tolerance in (1e-2, 1e-4, 1e-6):
        scn = base.with_overrides({"mujoco.tolerance": tolerance})
        mj = qm.run(scn, backend="mujoco")
        position, attitude = errors(scn, mj)
        assert float(mj.extra["error_estimate"]) <= tolerance
        assert max(position, attitude) <= 1.25 * tolerance, (tolerance, position, attitude)
        counts.append(mj.extra["steps_per_period"].size)
    assert counts == sorted(counts) and counts[-1] > counts[0]


def test_a_tolerance_out_of_reach_is_one_warning_naming_the_settings():
    scn = qm.load(
        "fig8", overrides={"duration.periods": 20, "mujoco.tolerance": 1e-12, "mujoco.max_steps_per_period": 256}
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        mj = qm.run(scn, backend="mujoco")
    messages = [str(w.message) for w in caught if issubclass(w.category, mjregime.RegimeWarning)]
    assert len(messages) == 1 and "\n" not in messages[0]
    assert "mujoco.max_steps_per_period 256" in messages[0] and "mujoco.tolerance" in messages[0]
    assert list(mj.extra["steps_per_period"]) == [16, 32, 64, 128, 256]
    assert float(mj.extra["error_estimate"]) > 1e-12


def test_without_a_tolerance_the_fewest_runs():
    """tolerance 0: three runs extrapolated, with the estimate they give (the column below) as at any
    tolerance; or one run, without an estimate: then bit for bit the prepared run alone."""
    scn = qm.load("fig4_k2", overrides={"mujoco.tolerance": 0})
    mj = qm.run(scn, backend="mujoco")
    assert list(mj.extra["steps_per_period"]) == [40, 80, 160]
    asked = qm.run(scn.with_overrides({"mujoco.tolerance": 0.01}), backend="mujoco")  # met by the three
    assert list(asked.extra["steps_per_period"]) == [40, 80, 160]
    assert float(mj.extra["error_estimate"]) == float(asked.extra["error_estimate"]) <= 0.01
    np.testing.assert_array_equal(mj.position, asked.position)
    one = scn.with_overrides({"mujoco.extrapolate": False})
    mj = qm.run(one, backend="mujoco")
    assert "error_estimate" not in mj.extra
    t = one.sample_times()
    run = mb.prepare(one.swimmer, one.program, t, regime=one.mujoco.regime, drag=one.mujoco.drag)
    alone = mb.run_trajectory(run, one.program, t)
    np.testing.assert_array_equal(mj.position, alone.position)
    np.testing.assert_array_equal(mj.quaternion, alone.quaternion)


def test_first_order_control_without_extrapolation():
    """extrapolate: false with a tolerance: the finest run, its error estimated by the difference from
    the run at twice its step (first order), halving until that meets the tolerance."""
    scn = qm.load("fig4_k2", overrides={"mujoco.extrapolate": False, "mujoco.tolerance": 1e-3})
    mj = qm.run(scn, backend="mujoco")
    position, attitude = errors(scn, mj)
    estimate = float(mj.extra["error_estimate"])
    assert estimate <= 1e-3 and max(position, attitude) <= 1.25 * estimate
    assert mj.extra["steps_per_period"].size >= 2


def test_progress_is_monotonic_and_ends_at_one():
    scn = qm.load("fig8", overrides={"duration.periods": 50, "mujoco.tolerance": 1e-6})
    seen = []
    traj = mjb.simulate(scn, scn.sample_times(), progress=seen.append, workers=1)
    assert traj.extra["steps_per_period"].size > scn.mujoco.regime.min_runs  # more runs than planned
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0) and 0 < seen[0] <= 1 / 7 + 1e-12
    # Side by side (two threads) each run reports once, when its one rollout call ends (50 periods are
    # under a chunk), in an order the threads' scheduling decides: every report is then the share of the
    # runs done, a sum of their shares 1/7, 2/7, 4/7, whichever ended first. One at a time, the coarsest
    # reports first (1/7). Neither depends on the machine's speed or load.
    shares = {sum(c) / 7 for k in range(1, 4) for c in itertools.combinations((1, 2, 4), k)}
    for workers in (2, 1):
        seen = []
        mb.integrate(
            scn.swimmer,
            scn.program,
            scn.sample_times(),
            regime=scn.mujoco.regime,
            workers=workers,
            progress=seen.append,
        )
        assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0), seen
        first_runs = [v for v in seen if v <= 1.0 + 1e-12][: 3 if workers == 2 else 1]
        assert all(any(abs(v - share) < 1e-12 for share in shares) for v in first_runs), seen
        if workers == 1:
            assert seen[0] == pytest.approx(1 / 7), seen


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        ({"mujoco.tolerance": -0.1}, "mujoco.tolerance: expected a number >= 0"),
        ({"mujoco.tolerance": "1%"}, "mujoco.tolerance: expected a finite number"),
        ({"mujoco.max_steps_per_period": 32}, "mujoco.max_steps_per_period: 32 is below the finest"),
        ({"mujoco.max_steps_per_period": 100.5}, "mujoco.max_steps_per_period: expected an integer"),
    ],
)
def test_bad_accuracy_settings_name_their_key_for_every_backend(overrides, key):
    with pytest.raises(qm.ScenarioError, match=key):
        qm.load("fig4_k2", overrides=overrides)


def test_walls_default_to_no_control_and_may_ask_for_it():
    walled = qm.load("wall_45", overrides={"duration.periods": 4})
    regime = walled.mujoco.regime
    assert (regime.extrapolate, regime.tolerance, regime.steps_per_period) == (False, 0.0, 64)
    asked = walled.with_overrides({"mujoco.tolerance": 0.05})
    mj = qm.run(asked, backend="mujoco")
    assert mj.extra["steps_per_period"][0] >= settings.WALL_STEPS_PER_PERIOD
    assert float(mj.extra["error_estimate"]) <= 0.05


@pytest.mark.slow
def test_the_readme_fig8_in_mujoco_is_within_one_percent_of_the_orbit(tmp_path, capsys):
    """`quadroar run scenarios/fig8.yaml --backend mujoco` at its defaults (15000 periods, 20-50 s): within
    1 % of the orbit's size of the analytic solver over the whole run, and it says so. In the slow run: it
    is the default run's longest test by far; fig5a's at its defaults holds the same accuracy control."""
    from quadroar_mj import cli, scenario

    out = tmp_path / "fig8.npz"
    path = str(scenario.resolve_path("fig8"))
    assert cli.main(["run", path, "--backend", "mujoco", "-o", str(out), "-q"]) == 0
    mj = qm.Trajectory.load(out)
    scn = qm.load("fig8")
    position, attitude = errors(scn, mj)
    assert position <= 0.01 and attitude <= 0.01
    assert float(mj.extra["error_estimate"]) <= 0.01


@pytest.mark.parametrize(
    ("fluid_model", "drag"), [("free_space", "native"), ("stokes", "native"), ("oseen", "callback")]
)
def test_the_first_runs_side_by_side_give_the_same_bits(fluid_model, drag):
    """The fewest runs go two at a time on the compiled drag paths (threads; the native registry is set
    before any starts); the result is the one-at-a-time result to the last bit, and the Python callback
    path, which cannot run side by side, gives it too."""
    scn = qm.load("fig5a", overrides={"duration.periods": 3, "fluid.model": fluid_model, "mujoco.drag": drag})
    regime, path = scn.mujoco.regime, scn.mujoco.drag
    t = scn.sample_times()
    kw = {"regime": regime, "fluid": scn.fluid(), "drag": path, "position": scn.position, "quaternion": scn.quaternion}
    lines = []
    one = mb.integrate(scn.swimmer, scn.program, t, workers=1, **kw)
    two = mb.integrate(scn.swimmer, scn.program, t, workers=2, log=lines.append, **kw)
    assert np.array_equal(one.position, two.position) and np.array_equal(one.quaternion, two.quaternion)
    assert np.array_equal(one.extra["steps_per_period"], two.extra["steps_per_period"])
    assert ("2 at a time" in lines[0]) == (path != "callback"), lines


def test_the_wall_clock_steps_count_the_side_by_side_runs():
    """Regime.min_wall_steps (the render command's time estimate): the fewest runs, finest first, each to
    the least loaded thread, as the thread pool hands them out; one thread gives min_steps."""
    from quadroar_mj.regime import Regime

    three = Regime()  # 16, 32, 64 steps a period (the estimate from the three runs)
    assert three.min_wall_steps(10, 1) == three.min_steps(10) == 1120
    assert three.min_wall_steps(10, 2) == 640  # 64 alone; 32 + 16 on the other thread
    assert three.min_wall_steps(10, 16) == 640
    assert Regime(tolerance=0.0, steps_per_period=20).min_wall_steps(1, 2) == 80
    assert Regime(extrapolate=False, tolerance=0.0).min_wall_steps(3, 2) == 48
    two = Regime(extrapolate=False, tolerance=0.1)  # the finest run and the one at twice its step
    assert two.min_runs == 2 and two.min_wall_steps(1, 2) == 32 and two.min_wall_steps(1, 1) == 48


def test_an_interrupt_during_the_side_by_side_runs_stops_them_all_and_cleans_up():
    """An exception from progress (the CLI raises Ctrl-C there) ends integrate with that exception; the
    other runs stop at their next chunk, no worker thread is left and no drag callback stays registered."""
    import threading

    from quadroar_mj.mj import drag

    class Stop(Exception):
        pass

    calls = []

    def progress(fraction):
        calls.append(fraction)
        raise Stop

    scn = qm.load("fig8", overrides={"duration.periods": 400})
    before = threading.active_count()
    with pytest.raises(Stop):
        mb.integrate(scn.swimmer, scn.program, scn.sample_times(), workers=2, progress=progress)
    assert len(calls) == 1 and threading.active_count() == before
    assert not drag._native and not drag._python


def test_an_interrupt_is_the_last_report_even_when_another_run_waits_to_report():
    """The race behind a test that failed under load: while one run's progress report raised (slowly,
    here), another run's report waited for the lock and then reported again; and a run stopped by the
    other's error could end first and be the error raised. Now no report follows the one that raised, and
    that error is the one integrate raises, however the threads interleave."""
    import time

    class Stop(Exception):
        pass

    calls = []

    def progress(fraction):
        calls.append(fraction)
        time.sleep(0.3)  # the other run reaches its next report and waits for the lock meanwhile
        raise Stop

    scn = qm.load("fig8", overrides={"duration.periods": 400})
    for _ in range(3):
        calls.clear()
        with pytest.raises(Stop):
            mb.integrate(scn.swimmer, scn.program, scn.sample_times(), workers=2, progress=progress)
        assert len(calls) == 1
