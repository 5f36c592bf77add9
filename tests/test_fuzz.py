"""Hostile scenario files: the gallery's files with keys dropped, added, retyped and set to extreme values
(issues 12 and 30). Every outcome is a clean success (a finite trajectory, unit quaternions, increasing
time) or a clean error (one line, exit status 1 or 2, nothing written), in bounded time.

The classes of the hostile-input campaigns, each drawn here: types where a name belongs (a list holding
a maneuver's name, a mapping), values that are not finite or too large for their type, counts far beyond
any plan (a run must be refused by its guards, not killed: each example has a time limit), messages that
must name the key (an exit-2 error is `file: key: message` or names the option), and outputs that cannot
be written (a folder, a missing folder, no suffix). Signals in every phase have their own tests
(test_cli.py: imports, reading, planning, running, writing)."""

import copy
import math
import re
import signal

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadroar_mj import cli, paths
from quadroar_mj.trajectory import Trajectory

GALLERY = sorted(paths.SCENARIOS.glob("*.yaml"))
VALUES = [
    None,
    0,
    -1,
    1e308,
    -1e308,
    1e-300,
    "x",
    [],
    {},
    [1, 2],
    True,
    3.5,
    10**9,
    10**7,
    math.nan,
    math.inf,
    "1e-3",
    [[0, 0, 0]],
    ["direct"],  # a list where a name belongs (issue 30, defect 1)
    {"maneuver": "direct"},
    "direct",
]
#: Outputs a run must refuse before it starts, naming --out: (a file name in tmp_path, or a folder).
OUTPUTS = ["fuzz.npz", "fuzz.csv", "missing/fuzz.npz", ".", "fuzz", "fuzz.txt"]
#: Seconds an example may take: a run without a guard on a huge count would go on (issue 30, defects 3, 11).
LIMIT = 120
ERROR = re.compile(r"quadroar: error: (\S+: [a-z_]+[\w.\[\]]*: \S.*|--out \S*: \S.*)")


def mutate(data, rng):
    """One random edit somewhere in the document: drop a key, add one, or replace a value."""
    if isinstance(data, dict) and data:
        key = rng.choice(sorted(data, key=str))
        r = rng.random()
        if r < 0.2:
            del data[key]
        elif r < 0.3:
            data[rng.choice(["zz", "extra", "mu", "kind"])] = copy.deepcopy(rng.choice(VALUES))
        elif r < 0.6 and isinstance(data[key], (dict, list)) and data[key]:
            mutate(data[key], rng)
        else:
            data[key] = copy.deepcopy(rng.choice(VALUES))
    elif isinstance(data, list) and data:
        i = rng.randrange(len(data))
        if isinstance(data[i], (dict, list)) and data[i] and rng.random() < 0.5:
            mutate(data[i], rng)
        else:
            data[i] = copy.deepcopy(rng.choice(VALUES))


@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    source=st.sampled_from(GALLERY),
    rng=st.randoms(use_true_random=False),
    edits=st.integers(1, 3),
    backend=st.sampled_from(["analytic", "mujoco"]),
    output=st.sampled_from(OUTPUTS),
)
def test_every_mutated_gallery_file_succeeds_or_fails_cleanly(tmp_path, capsys, source, rng, edits, backend, output):
    data = yaml.safe_load(source.read_text())
    for _ in range(edits):
        mutate(data, rng)
    if isinstance(data, dict):  # keep the runs short: the guards for long ones are tested in test_cli
        data["duration"] = {"periods": 2} if not isinstance(data.get("duration"), dict) else data["duration"]
        periods = data["duration"].get("periods")
        if isinstance(periods, (int, float)) and not isinstance(periods, bool) and periods > 3:
            data["duration"]["periods"] = 3
        if "time" in data["duration"]:
            data["duration"] = {"periods": 2}
    path = tmp_path / "fuzz.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / output
    if out.is_file():
        out.unlink()
    before = set(tmp_path.rglob("*"))

    def too_long(signum, frame):
        raise AssertionError(f"the run took more than {LIMIT} s: an unguarded count?")

    previous = signal.signal(signal.SIGALRM, too_long)
    signal.alarm(LIMIT)
    try:
        code = cli.main(["run", str(path), "--backend", backend, "--out", str(out), "-q"])
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if output not in ("fuzz.npz", "fuzz.csv"):
        assert code == 2, err
    if code == 2:
        assert ERROR.fullmatch(err.strip()), f"an error that names no key: {err!r}"
    if code != 0:
        assert set(tmp_path.rglob("*")) <= before, "a failed run left a file"
    if code == 0:
        traj = Trajectory.load(out)
        assert np.isfinite(traj.position).all() and np.isfinite(traj.quaternion).all()
        assert np.allclose(np.linalg.norm(traj.quaternion, axis=1), 1.0)
        assert np.all(np.diff(traj.t) > 0)
    else:
        assert code in (1, 2) and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("source", GALLERY, ids=lambda p: p.stem)
def test_every_gallery_file_is_valid_strict_yaml(source):
    """The strict reader (no aliases, no duplicate keys, YAML 1.2 numbers) takes every gallery file."""
    from quadroar_mj import scenario

    scenario.load(source)
