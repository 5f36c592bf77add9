"""The best periodic stroke (optimizer.py, quadroar optimize): better than the paper's gait, within the
bounds, reproduced by quadroar run, confirmed by MuJoCo; bad options are one line."""

import json
import re

import numpy as np
import pytest
import yaml

import quadroar_mj as qm
from quadroar_mj import cli, optimizer, replay


def test_the_optimal_stroke_beats_the_paper_and_quadroar_run_reproduces_it(tmp_path, capsys):
    """quadroar optimize direct: the efficiency along x1 above the paper's direct gait's (same stroke
    range, same period); the scenario it writes, run by quadroar run, gives the reported objective to 0.1 %
    (analytic) and to 2 % (MuJoCo)."""
    out = tmp_path / "best.yaml"
    assert cli.main(["optimize", "direct", "-o", str(out), "--harmonics", "2", "--restarts", "1", "-q"]) == 0
    printed = capsys.readouterr().out
    text = out.read_text()
    assert text.startswith("# quadroar optimize: efficiency along x1")
    reported, own = map(float, re.search(r"along x1: (\S+) \(the scenario's own stroke (\S+)\)", text).groups())
    assert reported > own > 0 and "MuJoCo" in printed
    best = qm.load(out)
    assert yaml.safe_load(text)["program"]["kind"] == "fourier"
    record = json.loads(out.with_suffix(".json").read_text())  # the objective and the search, in full
    assert record["objective"] == "efficiency" and record["target"] == "x1"
    assert record["best"]["efficiency"] == pytest.approx(reported, rel=1e-5) and record["mujoco"]["efficiency"] > 0
    assert qm.loads(record["scenario"]) == best
    # the search used every shape variable (an optimiser that ignored some would pass the rest): each
    # one's stroke differs from the search's start, the paper's gait fitted and scaled into its range
    paper = qm.load("direct").program
    fitted = optimizer.within(optimizer.fit(paper, best.program.period, 2, optimizer.cycle(paper)[0]), (0.0, 2.0))
    t = np.linspace(0.0, best.program.period, 64)
    moved = np.abs(best.program.shape(t)[0] - fitted.shape(t)[0]).max(axis=0)
    assert min(moved) > 1e-3, moved
    lo, hi = best.program.stroke_range(0.0, np.inf)
    assert 0.0 - 1e-9 <= lo and hi <= 2.0 + 1e-9  # the paper's direct stroke range, 0 to 2
    problem, _, _ = optimizer.problem_for(qm.load("direct"), objective="efficiency", target="x1", harmonics=2)
    for backend, tolerance in (("analytic", 1e-3), ("mujoco", 0.02)):
        path = tmp_path / f"{backend}.npz"
        assert cli.main(["run", str(out), "--backend", backend, "-o", str(path), "-q"]) == 0
        scn, traj = replay.load(path)
        again = optimizer.evaluate(problem, traj, scn.program.period)
        assert again["efficiency"] == pytest.approx(reported, rel=tolerance), backend


def test_speed_at_the_papers_power_within_its_stroke_range():
    """Speed: the most move per period at the paper's gait's mean power, within its stroke range, and at
    least the move of the search's start (the paper's gait fitted by the harmonics and scaled into the
    range). With two harmonics the paper's square stroke itself stays ahead on speed (0.808 against
    0.754 here): a square wave is what a few harmonics approximate least."""
    result = qm.optimize("transverse", objective="speed", harmonics=2, restarts=1, confirm=False)
    best, own, start = result.best, result.own, result.start
    assert result.problem.target == "x3" and result.problem.max_power == pytest.approx(own["mean_power"])
    assert best["mean_power"] <= own["mean_power"] * (1 + 1e-6)
    assert best["move_per_period"] > start["move_per_period"] > 0
    lo, hi = result.scenario.program.stroke_range(0.0, np.inf)
    assert -1e-9 <= lo and hi <= 2.0 + 1e-9


@pytest.mark.slow  # the suite's time: test_the_optimal_stroke_beats_the_paper... keeps the optimiser's cover
def test_more_harmonics_never_do_worse():
    """The search continues from one harmonic to the next, so each level keeps the best below it."""
    values = [qm.optimize("yaw", harmonics=h, restarts=1, confirm=False).best["efficiency"] for h in (1, 2)]
    assert values[1] >= values[0] * (1 - 1e-9)


def test_a_fit_reproduces_a_fourier_stroke_and_the_papers_continuous_mode():
    program = qm.load("fig4_k2").program
    fitted = optimizer.fit(program, program.period, 2)
    t = np.linspace(0.0, program.period, 50)
    np.testing.assert_allclose(fitted.shape(t)[0], program.shape(t)[0], atol=1e-12)


@pytest.mark.parametrize(
    "options, option",
    [
        (["--objective", "fast"], "--objective"),
        (["--target", "z9"], "--target"),
        (["--objective", "speed", "--max-power", "-1"], "--max-power"),
        (["--harmonics", "0"], "--harmonics"),
        (["--restarts", "0"], "--restarts"),
        (["--periods", "0"], "--periods"),
    ],
)
def test_bad_options_are_one_line_naming_them(tmp_path, capsys, options, option):
    out = tmp_path / "best.yaml"
    assert cli.main(["optimize", "direct", "-o", str(out), *options]) == 2
    err = capsys.readouterr().err.strip()
    assert option in err and "\n" not in err and not out.exists()
