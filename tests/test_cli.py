"""The command line and scenario files: the npz/CSV contract, and one-line errors with exit status 2."""

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from quadroar_mj import cli, paper, scenario
from quadroar_mj.trajectory import CSV_COLUMNS, Trajectory

ROOT = Path(__file__).resolve().parent.parent
BASE = {
    "geometry": {"a": 1.0, "b": 5.0, "l": 5.0},
    "fluid": {"mu": 1.0},
    "initial": {"position": [0, 0, 0], "quaternion": [1, 0, 0, 0]},
    "program": {"kind": "continuous", "omega": 1.0, "s0": 1.0, "nu": [0.5, 0.5, -0.5, -0.5], "theta0": [0, 0, 0, 0]},
    "duration": {"periods": 3},
    "output": {"samples_per_period": 10},
}


def write(tmp_path, data, name="s.yaml"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def variant(path, value):
    data = yaml.safe_load(yaml.safe_dump(BASE))
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    if value is DELETE:
        del node[keys[-1]]
    else:
        node[keys[-1]] = value
    return data


DELETE = object()


def run_cli(args, capsys):
    code = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_run_writes_the_npz_contract(tmp_path, capsys):
    path = write(tmp_path, BASE)
    out = tmp_path / "traj.npz"
    code, _, err = run_cli(["run", path, "--backend", "analytic", "--out", out], capsys)
    assert code == 0, err
    with np.load(out) as z:
        assert z["t"].shape == (31,)
        assert z["position"].shape == (31, 3)
        assert z["quaternion"].shape == (31, 4)
        assert z["shape"].shape == (31, 5)
        np.testing.assert_allclose(np.linalg.norm(z["quaternion"], axis=1), 1, atol=1e-14)
        np.testing.assert_allclose(z["shape"][:, 0], 0.5 * (1 - np.cos(z["t"])), atol=1e-14)
        assert "metadata" in z.files
    traj = Trajectory.load(out)
    assert traj.position[-1, 2] == pytest.approx(-3 * 0.3173653060065984, rel=1e-9)


def test_run_writes_csv(tmp_path, capsys):
    path = write(tmp_path, BASE)
    out = tmp_path / "traj.csv"
    assert run_cli(["run", path, "--out", out, "-q"], capsys)[0] == 0
    lines = out.read_text().splitlines()
    comments = [line for line in lines if line.startswith("#")]
    assert lines[: len(comments)] == comments and lines[len(comments)] == ",".join(CSV_COLUMNS)
    meta = json.loads(next(c for c in comments if c.startswith("# metadata: "))[len("# metadata: ") :])
    assert meta["backend"] == "analytic" and scenario.loads(meta["scenario"]) == scenario.load(path)
    table = np.loadtxt(out, delimiter=",", skiprows=len(comments) + 1)
    npz = tmp_path / "traj.npz"
    run_cli(["run", path, "--out", npz, "-q"], capsys)
    traj = Trajectory.load(npz)
    np.testing.assert_array_equal(table[:, 1:4], traj.position)
    np.testing.assert_array_equal(table[:, 4:8], traj.quaternion)
    back = Trajectory.load(out)  # the CSV reads back: its columns, and the metadata from its header
    np.testing.assert_array_equal(back.position, traj.position)
    np.testing.assert_array_equal(back.shape, traj.shape)
    assert back.metadata["scenario"] == traj.metadata["scenario"]


def test_rpy_initial_pose(tmp_path):
    scn = scenario.from_dict(variant("initial", {"rpy": [0.1, -0.4, 2.0]}))
    np.testing.assert_allclose(np.linalg.norm(scn.quaternion), 1)
    from quadroar_mj import lie

    np.testing.assert_allclose(lie.quat_to_rpy(scn.quaternion), [0.1, -0.4, 2.0], atol=1e-14)


BAD = [
    ("program.omega", -1, "program.omega"),
    ("program.omega", "fast", "program.omega"),
    ("program.nu", [0.5, 0.5, 0.5], "program.nu"),
    ("program.kind", "wiggle", "program.kind"),
    ("program.colour", 3, "program.colour"),
    ("geometry.a", 0, "geometry.a"),
    ("geometry.a", 6.0, "geometry.a"),
    ("geometry.l", True, "geometry.l"),
    ("geometry.stroke_min", -4.5, "geometry.stroke_min"),
    ("program.s0", 50.0, "program.s0"),
    ("fluid.mu", -2, "fluid.mu"),
    ("fluid.model", "honey", "fluid.model"),
    ("duration", DELETE, "duration"),
    ("duration.time", 3.0, "duration"),
    ("duration.periods", 0, "duration.periods"),
    ("output.samples_per_period", 2.5, "output.samples_per_period"),
    ("initial.quaternion", [1, 1, 0, 0], "initial.quaternion"),
    ("initial.rpy", [0, 0, 0], "initial.rpy"),
    ("initial.position", [0, 0], "initial.position"),
    ("extras", 1, "extras"),
    ("analytic.steps_per_period", 0, "analytic.steps_per_period"),
]


@pytest.mark.parametrize("path, value, key", BAD)
def test_bad_scenarios_exit_2_naming_the_key(tmp_path, capsys, path, value, key):
    scn = write(tmp_path, variant(path, value))
    out = tmp_path / "traj.npz"
    code, stdout, err = run_cli(["run", scn, "--out", out], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert f"{key}:" in lines[0] and str(scn) in lines[0]
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == [scn]


@pytest.mark.parametrize(
    "text, what",
    [
        ("geometry: [1, 2\n", "not valid YAML"),
        ("- 1\n- 2\n", "expected a mapping"),
        ("", "program"),
    ],
)
def test_malformed_files(tmp_path, capsys, text, what):
    scn = write(tmp_path, text)
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "o.npz"], capsys)
    assert code == 2 and what in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.npz").exists()


PROGRAM = "program: {kind: continuous, omega: 1, s0: 1, nu: [0.5, 0.5, -0.5, -0.5]}\n"
BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{n}: &{n} [{', '.join([f'*{p}'] * 9)}]\n" for p, n in zip("abcdefgh", "bcdefghi", strict=True)
)


@pytest.mark.parametrize(
    "data, what",
    [
        (b"\xff\xfe\x00not text", "not UTF-8"),  # issue 12, defect 1
        ("\xe9t\xe9: 1\n".encode("latin-1"), "not UTF-8"),
        (("a: " + "[" * 5000 + "]" * 5000 + "\n").encode(), "nested too deeply"),  # defect 2
        (BOMB.encode(), "aliases"),  # defect 3: refused before it expands
        ((PROGRAM + "duration: {periods: null}\n").encode(), "duration.periods: got null"),
        ((PROGRAM + "duration: {time: null}\n").encode(), "duration.time: got null"),  # defect 4
        ((PROGRAM + "duration: {periods: 2}\nduration: {periods: 3}\n").encode(), "duplicate key 'duration'"),
        # defects 5-7: guards before work, naming the key
        ((PROGRAM + "duration: {periods: 1.0e+9}\n").encode(), "duration: 2e+10 samples"),
        ((PROGRAM + "duration: {periods: 10}\noutput: {samples_per_period: 1000000000}\n").encode(), "duration:"),
        (PROGRAM.replace("omega: 1", "omega: 1.0e+12").encode() + b"duration: {time: 100}\n", "duration:"),
        (
            b"program: {kind: maneuvers, nu_s: 1, nu_disk: 1, steps: [{waypoints: [[1.0e+300, 0, 0]]}]}\n",
            "program.steps[0].waypoints[0]: 1e+300 from the start",
        ),
        (b"program: {kind: maneuvers, nu_s: 1, nu_disk: 1, steps: [{waypoints: [[1.0e+7, 0, 0]]}]}\n", "waypoints"),
        # defect 10: a start that double precision cannot resolve
        (
            b"initial: {position: [1.0e+300, 0, 0]}\n" + PROGRAM.encode() + b"duration: {periods: 1}\n",
            "initial.position: at most 1e+12",
        ),
        # defect 9: extreme geometry
        (b"geometry: {a: 1.0e-300, b: 5.0e-300, l: 5.0e-300}\n" + PROGRAM.encode(), "geometry.a: expected a value"),
        (b"geometry: {a: 1.0, b: 1.0e+9, l: 5}\n" + PROGRAM.encode(), "geometry.b: b / a = 1e+09"),
    ],
)
def test_hostile_files_are_one_line_errors(tmp_path, capsys, data, what):
    """Defects 1-7 and 18 of issue 12: each a one-line error naming the problem, exit 2, nothing written."""
    scn = tmp_path / "s.yaml"
    scn.write_bytes(data)
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "o.npz"], capsys)
    assert code == 2 and what in err and len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err and not (tmp_path / "o.npz").exists()


def test_outputs_that_cannot_be_written_are_refused_before_the_work(tmp_path, capsys):
    """Defect 12 of issue 12: a name too long, a place that takes no files: one line, exit 2, at once."""
    scn = write(tmp_path, PROGRAM + "duration: {periods: 1}\n")
    for out, what in ((tmp_path / ("a" * 300 + ".npz"), "too long"), (Path("/proc/x.npz"), "cannot be written")):
        code, stdout, err = run_cli(["run", scn, "--out", out], capsys)
        assert code == 2 and what in err and len(err.strip().splitlines()) == 1, err
        assert "samples over" not in err  # refused before the run
    longest = tmp_path / ("a" * 251 + ".npz")  # the longest legal name: its temporary name must fit too
    code, _, err = run_cli(["run", scn, "--out", longest, "-q"], capsys)
    assert code == 0 and longest.is_file(), err
    assert [p.name for p in tmp_path.iterdir() if ".part" in p.name] == []


def test_messages_stay_on_one_line(tmp_path, capsys):
    """Defect 11 of issue 12: a newline in a key or in the file name is shown as \\n."""
    scn = tmp_path / "two\nlines.yaml"
    scn.write_text('"bad\\nkey": 1\n' + PROGRAM + "duration: {periods: 1}\n")
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "o.npz"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "two\\nlines.yaml" in err and "bad\\nkey" in err, err


def test_compilation_is_not_counted_as_solver_time(tmp_path, capsys, monkeypatch):
    """The first samples run once, untimed, before the timed run (the kernels compile there, on a first
    run); a warm-up that is slow without compiling anything is not announced as a compilation (the
    announcement itself: test_the_first_run_says_it_is_compiling_while_it_compiles)."""
    calls = []
    real = cli.common.simulate

    def slow_first(scn, backend, reporter, *, t=None):
        calls.append(None if t is None else t.size)
        if len(calls) == 1:
            time.sleep(1.1)  # as a first run's compilation would
        return real(scn, backend, reporter, t=t)

    monkeypatch.setattr(cli.common, "simulate", slow_first)
    scn = write(tmp_path, PROGRAM + "duration: {periods: 1}\n")
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "o.npz"], capsys)
    assert code == 0 and calls[0] == 3 and calls[1] is None
    assert "compiling the kernels" not in err and "compiled the kernels" not in err
    with np.load(tmp_path / "o.npz") as z:
        assert json.loads(str(z["metadata"]))["wall_time_s"] < 1.0


def test_a_trajectory_that_is_not_finite_is_an_error(tmp_path, capsys, monkeypatch):
    """Defect 8 of issue 12: a geometry of 1e308 wrote NaN and exited 0. Such a geometry is now refused
    (geometry.l, exit 2); and should a solver still return NaN, the run exits 1 and writes nothing."""
    scn = write(tmp_path, "geometry: {l: 1.0e+308}\n" + PROGRAM + "duration: {periods: 1}\n")
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "o.npz"], capsys)
    assert code == 2 and "geometry.l" in err and len(err.strip().splitlines()) == 1, err
    from quadroar_mj import analytic

    real = analytic.integrate

    def overflowing(*args, **kwargs):
        traj = real(*args, **kwargs)
        traj.position[len(traj.t) // 2 :] = np.nan
        return traj

    monkeypatch.setattr(analytic, "integrate", overflowing)
    scn = write(tmp_path, PROGRAM + "duration: {periods: 1}\n")
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "o.npz"], capsys)
    assert code == 1 and "not finite" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o.npz").exists()


def test_a_mujoco_state_that_went_bad_is_an_error(tmp_path, capsys, monkeypatch):
    """Defect 10 of issue 12: MuJoCo resets a state that went non-finite, and the path jumps while staying
    finite; its warning counters make that an error (exit 1), not a result."""
    import mujoco

    from quadroar_mj.backends import mujoco as mujoco_backend

    real = mujoco_backend.simulate

    def reset_once(*args, **kwargs):
        traj = real(*args, **kwargs)
        traj.extra["mujoco_warnings"][int(mujoco.mjtWarning.mjWARN_BADQACC)] = 1
        return traj

    monkeypatch.setattr(mujoco_backend, "simulate", reset_once)
    scn = write(tmp_path, PROGRAM + "duration: {periods: 1}\n")
    code, _, err = run_cli(["run", scn, "--backend", "mujoco", "--out", tmp_path / "o.npz", "-q"], capsys)
    assert code == 1 and "mjWARN_BADQACC" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o.npz").exists()


def test_yaml_1_2_numbers_are_numbers(tmp_path, capsys):
    """1e-3 is a float in YAML 1.2 (PyYAML's YAML 1.1 read it as a string); integers stay integers."""
    data = scenario.parse_text("a: 1e-3\nb: 20\nc: -2E5\nd: 1.5e+2\ne: 1e\n")
    assert data == {"a": 0.001, "b": 20, "c": -200000.0, "d": 150.0, "e": "1e"} and isinstance(data["b"], int)
    scn = write(tmp_path, "fluid: {mu: 1e-3}\n" + PROGRAM + "duration: {periods: 1}\noutput: {samples_per_period: 4}\n")
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "o.npz"], capsys)
    assert code == 0, err


def test_unreadable_file_and_bad_output(tmp_path, capsys):
    code, _, err = run_cli(["run", tmp_path / "missing.yaml", "--out", tmp_path / "o.npz"], capsys)
    assert code == 2 and "missing.yaml" in err and "cannot read" in err
    scn = write(tmp_path, BASE)
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "nowhere" / "o.npz"], capsys)
    assert code == 2 and "does not exist" in err and len(err.strip().splitlines()) == 1
    code, _, err = run_cli(["run", scn, "--out", tmp_path / "o.txt"], capsys)
    assert code == 2 and ".npz or .csv" in err
    code, _, err = run_cli(["run", scn, "--backend", "magic", "--out", tmp_path / "o.npz"], capsys)
    assert code == 2 and "--backend" in err and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_subprocess_error_has_no_traceback(tmp_path):
    scn = write(tmp_path, variant("geometry.b", -5))
    proc = subprocess.run(
        [sys.executable, "-m", "quadroar_mj", "run", str(scn), "--out", str(tmp_path / "o.npz")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "geometry.b" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("imports", [100, 10_000], ids=["while importing", "while computing"])
def test_ctrl_c_leaves_no_output(tmp_path, imports):
    """Ctrl-C 100 imports into the command line's import phase, or once the imports have stalled (the run
    computing): exit 130 and nothing left. (A fixed delay of 0.5 s could land in Python's own start-up on
    a busy machine, before any project code.)"""
    long = variant("duration.periods", 1_000_000)
    long["output"]["samples_per_period"] = 1
    scn = write(tmp_path, long)
    cmd = ["-m", "quadroar_mj", "run", str(scn), "--out", str(tmp_path / "o.npz")]
    status, _, err = _signal_after_imports(cmd, signal.SIGINT, imports)
    assert status == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def _signal_after_imports(cmd, signum, count, stall=3.0):
    """Run cmd under ``python -X importtime``, which reports each import on stderr as it completes, and send
    signum once `count` imports have completed after the command line's own first one (the handlers of
    __main__ are in place by then), or after `stall` seconds without an import. The signal lands at a given
    point of the import phase, however fast the machine is; a fixed delay landed in Python's own start-up
    (before any project code: a KeyboardInterrupt in site.py) when the machine was busy."""
    proc = subprocess.Popen(
        [sys.executable, "-X", "importtime", *cmd], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True)
    reader.start()
    seen, last, armed, after = 0, time.monotonic(), None, 0
    while proc.poll() is None:
        if len(lines) > seen:
            seen, last = len(lines), time.monotonic()
            if armed is None:
                # the line of `import signal` in __main__: the next import is the command line's first
                armed = next((i for i, line in enumerate(lines) if line.rstrip().endswith("| signal")), None)
            after = seen - armed - 1 if armed is not None else 0
        if after >= count or (armed is not None and time.monotonic() - last > stall):
            break
        time.sleep(0.002)
    proc.send_signal(signum)
    proc.wait(timeout=60)
    reader.join(timeout=10)
    err = "".join(line for line in lines if not line.startswith("import time:"))
    return proc.returncode, after, err.strip()


def test_a_signal_anywhere_in_the_import_phase_is_honoured(tmp_path):
    """A Ctrl-C or SIGTERM while numpy, numba and mujoco import used to land, now and then, inside a ctypes
    callback (swallowed: the run went on to exit 0) or a C module's start (death by SIGINT, -2). __main__
    now notes it and the command line handles it first: at every point of the import phase (the ~800
    imports after __main__'s handlers, counted as they complete, and the run once they stall) the signal
    gives the documented status."""
    long = variant("duration.periods", 1_000_000)
    long["output"]["samples_per_period"] = 1
    scn = write(tmp_path, long)
    cmd = ["-m", "quadroar_mj", "run", str(scn), "--out", str(tmp_path / "o.npz")]
    outcomes = []
    points = [1, 60, 200, 350, 500, 650]
    for k, count in enumerate([*points, 10_000]):
        signum = signal.SIGINT if k % 2 == 0 else signal.SIGTERM
        outcomes.append(_signal_after_imports(cmd, signum, count))
    expected = [130 if k % 2 == 0 else 143 for k in range(len(points) + 1)]
    assert [o[0] for o in outcomes] == expected, outcomes
    assert all("no output written" in o[2] and "Traceback" not in o[2] for o in outcomes), outcomes
    # each signal came at (or, lines arriving in batches, just after) its point; the last after every import
    assert all(c <= o[1] < c + 100 for c, o in zip(points, outcomes[:-1], strict=True)), outcomes
    assert outcomes[-2][1] < outcomes[-1][1] < 10_000, outcomes
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_a_signal_stops_the_wait_for_a_worker_that_cannot_be_interrupted():
    """Interrupt.waiting: the run's worker stuck where no signal handler can run (as a compile is, seconds
    in LLVM), the waiting thread raises at the signal, the worker still busy; the worker's own errors come
    through as they are."""
    from quadroar_mj.cli.signals import Interrupt

    release, started = threading.Event(), threading.Event()

    def stuck():
        started.set()
        release.wait(60)
        return "done"

    previous = signal.signal(signal.SIGINT, Interrupt.handler)
    Interrupt.reset()
    try:
        timer = threading.Timer(0.2, lambda: started.wait(10) and os.kill(os.getpid(), signal.SIGINT))
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            Interrupt.waiting(stuck)
        assert not release.is_set() and started.is_set()  # the worker had not finished: the wait was stopped
        release.set()
        Interrupt.reset()
        assert Interrupt.waiting(stuck) == "done"
        with pytest.raises(ZeroDivisionError):
            Interrupt.waiting(lambda: 1 / 0)
    finally:
        release.set()
        signal.signal(signal.SIGINT, previous)
        Interrupt.reset()


@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_the_kernels_compile_is_honoured(tmp_path, signum, status):
    """Issue 30: on a fresh install (an empty kernel cache, here NUMBA_CACHE_DIR) the first run compiles for
    seconds, most of it in LLVM, where no signal handler runs: a Ctrl-C waited for the compile to end (9 s).
    The run is on a worker thread now, so the signal ends the command while the compile goes on (the
    mechanism: the test above): the documented status, one line, no output, no traceback from the compile
    that the process abandons."""
    long = variant("duration.periods", 1_000_000)
    long["output"]["samples_per_period"] = 1
    scn = write(tmp_path, long)
    cache = tmp_path / "kernels"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    cmd = [sys.executable, "-m", "quadroar_mj", "run", str(scn), "--out", str(tmp_path / "o.npz")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    first = proc.stderr.readline()  # the warm-up says it compiles once it has for a second
    assert "compiling the kernels" in first, first
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, first + err
    assert err.strip().endswith("no output written") and "Traceback" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kernels", "s.yaml"]


def test_a_signal_stops_a_command_that_reports_no_progress(tmp_path):
    """quadroar orbit (a Lyapunov exponent: two runs with no progress updates) took a Ctrl-C only at its
    end: 19 s later, with exit status 0 and its result printed. Its work is on a worker thread now
    (Interrupt.waiting), as flow's field, render's tracers and follow's loop are: 130, and no result."""
    cmd = ["-m", "quadroar_mj", "orbit", "fig5a", "--periods", "200000"]
    status, _, err = _signal_after_imports(cmd, signal.SIGINT, 10_000)
    assert status == 130 and err.endswith("interrupted; no output written") and "Traceback" not in err, err


@pytest.mark.parametrize(
    "signum, status, word",
    [
        (signal.SIGTERM, 143, "terminated"),
        # the slow run: SIGINT here as SIGTERM (the default run's Ctrl-C tests cover 130)
        pytest.param(signal.SIGINT, 130, "interrupted", marks=pytest.mark.slow),
    ],
)
def test_signals_during_the_run_and_twice_leave_no_output(tmp_path, signum, status, word):
    """Issue 12, defects 14-15: SIGTERM ends with 143 and, like Ctrl-C, leaves nothing behind; a second
    signal 50 ms after the first still ends cleanly."""
    long = variant("duration.periods", 1_000_000)
    long["output"]["samples_per_period"] = 1
    scn = write(tmp_path, long)
    for twice in (False, True):
        proc = subprocess.Popen(
            [sys.executable, "-m", "quadroar_mj", "run", str(scn), "--out", str(tmp_path / "o.npz")],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        time.sleep(4.0)
        proc.send_signal(signum)
        if twice:
            time.sleep(0.05)
            proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == status, err
        assert word in err and "Traceback" not in err
        assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_gallery_scenarios_validate():
    files = sorted((ROOT / "scenarios").glob("*.yaml"))
    assert files
    for path in files:
        scn = scenario.load(path)
        assert scn.sample_times()[-1] > 0


def test_demo(tmp_path, capsys):
    code, out, err = run_cli(["demo", "--out", tmp_path / "demo", "-q"], capsys)
    assert code == 0, err
    assert "k = 2 step per period: -0.317365306007" in out
    for name in (
        "fig4_k2_analytic.npz",
        "fig4_k2_analytic.csv",
        "fig4_k2_mujoco.npz",
        "fig5a_analytic.npz",
        "fig5a.png",
        "summary.json",
    ):
        assert (tmp_path / "demo" / name).is_file()
    summary = json.loads((tmp_path / "demo" / "summary.json").read_text())
    exact = paper.k2_step(1.0)
    assert summary["fig4_k2.yaml:analytic"]["step_per_period"] == pytest.approx(exact, rel=1e-10)
    assert summary["fig4_k2.yaml:mujoco"]["step_per_period"] == pytest.approx(exact, rel=5e-3)


def test_outputs_get_the_usual_permissions(tmp_path, capsys):
    path = write(tmp_path, BASE)
    out = tmp_path / "traj.npz"
    assert run_cli(["run", path, "--out", out, "-q"], capsys)[0] == 0
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask


def test_each_option_is_declared_once():
    """An option that several commands share (same flags, help, default) is one argparse action, declared
    once in cli.common; commands may give a flag such as -o a meaning of their own."""
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if a.choices and isinstance(a.choices, dict))
    seen = {}
    for name, command in sub.choices.items():
        for action in command._actions:
            if not action.option_strings or action.dest == "help":
                continue
            key = (tuple(action.option_strings), action.help, action.default, action.required, action.choices)
            other = seen.setdefault(key, (name, action))
            assert other[1] is action, f"{'/'.join(action.option_strings)}: declared again in {name} ({other[0]})"
    shared = {k[0] for k, (_, a) in seen.items() if sum(a in c._actions for c in sub.choices.values()) > 1}
    assert {("--quiet", "-q"), ("--backend",), ("--set",)} <= shared


@pytest.mark.parametrize(
    "overrides, key",
    [
        # issue 30, defect 1: a list where a maneuver's name belongs (a TypeError traceback, exit 1)
        (["--backend", "mujoco", "--set", "program.steps[0].maneuver=[direct]"], "program.steps[0].maneuver"),
        # issue 30, defect 3: a million cycles planned without a guard (killed after 30 s)
        (["--set", "program.steps[0].cycles=1000000"], "program.steps[0].cycles"),
    ],
)
def test_hostile_maneuver_steps_are_one_line_naming_the_key(tmp_path, capsys, overrides, key):
    start = time.perf_counter()
    code, _, err = run_cli(["run", "direct", *overrides, "-o", tmp_path / "o.npz", "-q"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and f": {key}: " in err, err
    assert not (tmp_path / "o.npz").exists() and time.perf_counter() - start < 10


def test_the_cycle_guard_counts_every_step():
    from quadroar_mj import planner
    from quadroar_mj.checks import ParameterError
    from quadroar_mj.swimmer import Swimmer

    half = planner.MAX_CYCLES // 2 + 1
    steps = [{"maneuver": "direct", "stroke": 1.0, "cycles": half}, {"maneuver": "yaw", "stroke": 1.0, "cycles": half}]
    with pytest.raises(ParameterError, match=r"steps\[1\]\.cycles: the program's steps plan"):
        planner.build(Swimmer(), steps, nu_s=1.0, nu_disk=1.0)


def test_compare_works_where_the_analytic_run_stops_at_a_wall(tmp_path, capsys):
    """Issue 30, defect 8: compare on a wall scene whose analytic run stops at contact raised a ValueError
    (519 against 75 samples); both runs are now compared up to the analytic one's stop, and it says so."""
    data = yaml.safe_load((ROOT / "scenarios" / "corner.yaml").read_text())
    data["duration"] = {"periods": 8}
    path = write(tmp_path, data, "corner.yaml")
    code, out, _ = run_cli(["compare", path, "-o", tmp_path / "cmp", "-q"], capsys)
    assert code == 0 and "the analytic run stopped at t = " in out, out
    table = json.loads((tmp_path / "cmp" / "corner_compare.json").read_text())
    assert table["analytic_stopped"]["reason"] == "a disk reaches a wall"
    compared, total = map(int, re.search(r"\((\d+) of (\d+) samples\)", out).groups())
    assert 2 <= table["samples_compared"] == compared < total
    # the energetics over the same samples: MuJoCo's own run went on pressed against the wall, where over its
    # whole span wall_headon's mean power was 38 % above the analytic one and its efficiency 12 times below
    assert f"(over the {compared} samples compared)" in out
    energy = table["energetics"]
    power = energy["mujoco"]["mean_power"] / energy["analytic"]["mean_power"]
    assert abs(power - 1) < 0.05, energy


def test_compare_refuses_thermal_noise_and_takes_an_external_force(tmp_path, capsys):
    """compare on a thermal scenario raised a KeyError traceback (MuJoCo's Brownian run is one run, with no
    steps_per_period); each backend's noise is its own realisation, so it is refused in one line naming
    thermal. An external force alone is deterministic: compared, with MuJoCo's one step reported."""
    data = yaml.safe_load((ROOT / "scenarios" / "sediment.yaml").read_text())
    data["duration"] = {"periods": 2}
    path = write(tmp_path, data, "sediment.yaml")
    code, out, err = run_cli(["compare", path, "-o", tmp_path / "noisy", "-q"], capsys)
    assert code == 2 and err.count("\n") == 1 and "thermal:" in err, err
    assert not (tmp_path / "noisy").exists()  # a refused scenario leaves no empty output folder
    data["thermal"]["kT"] = 0.0
    path = write(tmp_path, data, "pushed.yaml")
    code, out, err = run_cli(["compare", path, "-o", tmp_path / "pushed", "-q"], capsys)
    assert code == 0, err
    table = json.loads((tmp_path / "pushed" / "pushed_compare.json").read_text())
    assert table["mujoco_steps_per_period"] == [64] and table["max_position_error_over_size"] < 1e-2


@pytest.mark.parametrize(
    "signum, status", [(signal.SIGTERM, 143), pytest.param(signal.SIGINT, 130, marks=pytest.mark.slow)]
)
def test_a_signal_while_the_output_is_written_stops_it(tmp_path, signum, status):
    """Issue 30, defect 7: a signal while a large output was written waited for the write (12-16 s) and
    then exited 0 with the output in place. The write is interrupted at once: the documented status, and
    nothing left (the atomic write removes its temporary file)."""
    data = variant("duration.periods", 10_000)
    data["output"]["samples_per_period"] = 20  # 200,000 rows of CSV: about 3 s of writing
    scn = write(tmp_path, data)
    proc = subprocess.Popen(
        [sys.executable, "-m", "quadroar_mj", "run", str(scn), "-o", str(tmp_path / "o.csv"), "-q"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not any(p.name.startswith(".part-") and "check" not in p.name for p in tmp_path.iterdir()):
        assert proc.poll() is None and time.monotonic() < deadline, "the run ended before its write began"
        time.sleep(0.005)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status and "no output written" in err and "Traceback" not in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_a_signal_as_the_temporary_output_is_made_leaves_nothing(tmp_path, monkeypatch):
    """The signal that test_a_signal_while_the_output_is_written_stops_it sends as soon as the temporary file
    appears once landed between its making and the cleanup (the handler raises at once while an output is
    written), and left it. atomic_output now holds the signals until the file is named inside its cleanup;
    an interrupt raised there (here at the chmod) removes it. On the old code the .part file stays."""
    from quadroar_mj import trajectory

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(trajectory.os, "chmod", interrupted)
    with pytest.raises(KeyboardInterrupt), trajectory.atomic_output(tmp_path / "o.csv"):
        pass
    assert list(tmp_path.iterdir()) == []
    assert signal.pthread_sigmask(signal.SIG_BLOCK, set()) == set()  # the signals are let go again


def test_an_output_the_file_system_refuses_is_one_line(tmp_path):
    """Issue 30, defect 5: a write beyond the file-size limit (or on a full disk) was an OSError traceback,
    exit 1. It is one line naming the option and the reason, exit 2, and nothing left."""
    import resource

    data = variant("duration.periods", 200)
    scn = write(tmp_path, data)
    limit = 20_000  # bytes: the npz of 2000 samples is larger

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = subprocess.run(
        [sys.executable, "-m", "quadroar_mj", "run", str(scn), "-o", str(tmp_path / "o.npz"), "-q"],
        capture_output=True,
        text=True,
        preexec_fn=small_files,
        timeout=120,
    )
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "--out" in proc.stderr and "cannot be written: File too large" in proc.stderr, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


def test_ctrl_c_while_the_planner_plans_stops_it_at_once(tmp_path, capsys, monkeypatch):
    """Issue 30, defect 6: Ctrl-C while the waypoint planner ran (reading the scenario, no progress to
    report) took 7.5 s to stop: the planner went on to the end of its plan. It now stops at the signal."""
    from quadroar_mj import planner

    points = [[40 * (i % 3 - 1), 40 * ((i // 3) % 3 - 1), 40 * ((i // 9) % 3 - 1)] for i in range(27)]
    program = {"kind": "maneuvers", "nu_s": 1.0, "nu_disk": 1.0, "steps": [{"waypoints": points}]}
    path = write(tmp_path, {"program": program})
    real, calls = planner._integrate_phase, []

    def phase(*args, **kwargs):
        calls.append(None)
        if len(calls) == 3:
            os.kill(os.getpid(), signal.SIGINT)
        return real(*args, **kwargs)

    monkeypatch.setattr(planner, "_integrate_phase", phase)
    code, _, err = run_cli(["run", path, "-o", tmp_path / "o.npz", "-q"], capsys)
    assert code == 130 and "interrupted; no output written" in err, err
    assert len(calls) <= 4, f"the planner went on for {len(calls)} phases after the signal"
    assert not (tmp_path / "o.npz").exists()


@pytest.mark.parametrize(
    "scenario_text, overrides, key",
    [
        # issue 30, defect 9: SI lengths at the micro scale gave a MuJoCo swimmer that never moved, exit 0;
        # free scenes are now run in natural units (test_units.py), scenes with walls are refused
        (
            "geometry: {a: 1.0e-6, b: 5.0e-6, l: 5.0e-6}\nfluid: {mu: 1.0e-3, model: free_space}\n"
            "scene: {walls: [{point: [0, 0, -3.0e-5], normal: [0, 0, 1]}]}\n"
            "program: {kind: continuous, omega: 62.83185307179586, s0: 1.0e-6, k: 2}\nduration: {periods: 2}\n",
            [],
            "geometry.a",
        ),
        # issue 30, defect 4: a huge mass with light inertia: MuJoCo's own warning line came first
        (
            PROGRAM + "duration: {periods: 1}\n",
            ["--set", "mujoco.disk_mass=1e300", "--set", "mujoco.inertia=light", "--set", "mujoco.drag=actuators"],
            "mujoco",
        ),
    ],
)
def test_a_mujoco_model_outside_what_mujoco_resolves_is_one_line(tmp_path, capfd, scenario_text, overrides, key):
    """capfd: MuJoCo's own warnings are printed by its C library, below Python's sys.stdout."""
    scn = write(tmp_path, scenario_text)
    code, out, err = run_cli(["run", scn, "--backend", "mujoco", *overrides, "-o", tmp_path / "o.npz", "-q"], capfd)
    assert code == 2 and len(err.strip().splitlines()) == 1 and f": {key}: " in err, err
    assert "WARNING" not in out + err and not (tmp_path / "o.npz").exists()


@pytest.mark.parametrize(
    "overrides, key",
    [
        ({"program.steps[0].theta0": 90}, "program.steps[0].theta0"),
        ({"initial.rpy": [0, 0, 180]}, "initial.rpy[2]"),
    ],
)
def test_an_angle_in_degrees_by_mistake_is_warned_about(overrides, key):
    """Issue 31: theta0 = 90 (degrees by mistake) passed without a word. Valid (radians, many turns), but
    warned about, naming the key; an angle within a turn is not."""
    import warnings

    import quadroar_mj as qm

    with pytest.warns(qm.ScenarioWarning, match=re.escape(key) + r": \S+ rad is .* turns.*radians"):
        qm.load("transverse", overrides=overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        qm.load("transverse", overrides={"program.steps[0].theta0": 1.2})


def test_the_gallery_lists_whole_descriptions_and_the_sweeps(capsys):
    """Issue 31: gallery cut descriptions at the first line and did not list the sweeps."""
    from quadroar_mj import sweeps
    from quadroar_mj.scenario import gallery as scenario_gallery

    code, out, _ = run_cli(["gallery"], capsys)
    assert code == 0
    flat = " ".join(out.split())
    assert "eps = 0.007, 2010 body-link periods." in flat  # fig5a's description, its second line
    assert "Sweeps (" in out and all(name in out for name in sweeps.gallery())
    for name in scenario_gallery():
        assert name in out


def test_the_first_run_says_it_is_compiling_while_it_compiles(monkeypatch):
    """Issue 30, defect 10: the first-run message came after the wait. It now comes while the kernels
    compile (numba's compile events), before the run is done; a warm-up without compiles says nothing,
    however long it takes. No timing is asserted: the fake run waits for the announcement."""
    import threading

    import numba

    from quadroar_mj.cli import common

    logs: list[str] = []
    said = threading.Event()

    class Recorder(common.Reporter):
        def log(self, message):
            logs.append(message)
            if "compiling" in message:
                said.set()

    def compiling(scn, backend, reporter, t=None):
        @numba.njit  # a new function: compiled here, never cached
        def f(x):
            return x + 1

        f(1)
        assert said.wait(30), "no announcement while compiling"
        logs.append("run done")

    scn = scenario.load("fig4_k2")
    monkeypatch.setattr(common, "ANNOUNCE_AFTER", 0.05)
    monkeypatch.setattr(common, "simulate", compiling)
    common.warm_up(scn, "analytic", Recorder())
    assert logs[0] == "analytic: compiling the kernels this run needs (first run only: they are cached on disk)"
    assert logs[1] == "run done" and re.fullmatch(
        r"analytic: compiled the kernels in [\d.]+ s \(first run only\)", logs[2]
    )
    logs.clear()
    monkeypatch.setattr(common, "simulate", lambda *a, **k: time.sleep(0.3))  # slow, nothing compiled
    common.warm_up(scn, "analytic", Recorder())
    assert logs == []
