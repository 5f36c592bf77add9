"""Hostile scenario files: the gallery's files with keys dropped, added, retyped and set to extreme values
(issue 12). Every outcome is a clean success (a finite trajectory, unit quaternions, increasing time) or a
clean error (one line, exit status 1 or 2, nothing written)."""

import math

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadroar_mj import cli, paths

GALLERY = sorted(paths.SCENARIOS.glob("*.yaml"))
VALUES = [None, 0, -1, 1e308, -1e308, 1e-300, "x", [], {}, [1, 2], True, 3.5, 10**9, math.nan, "1e-3", [[0, 0, 0]]]


def mutate(data, rng):
    """One random edit somewhere in the document: drop a key, add one, or replace a value."""
    if isinstance(data, dict) and data:
        key = rng.choice(sorted(data, key=str))
        r = rng.random()
        if r < 0.2:
            del data[key]
        elif r < 0.3:
            data[rng.choice(["zz", "extra", "mu", "kind"])] = rng.choice(VALUES)
        elif r < 0.6 and isinstance(data[key], (dict, list)) and data[key]:
            mutate(data[key], rng)
        else:
            data[key] = rng.choice(VALUES)
    elif isinstance(data, list) and data:
        i = rng.randrange(len(data))
        if isinstance(data[i], (dict, list)) and data[i] and rng.random() < 0.5:
            mutate(data[i], rng)
        else:
            data[i] = rng.choice(VALUES)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    source=st.sampled_from(GALLERY),
    rng=st.randoms(use_true_random=False),
    edits=st.integers(1, 3),
    backend=st.sampled_from(["analytic", "mujoco"]),
)
def test_every_mutated_gallery_file_succeeds_or_fails_cleanly(tmp_path, capsys, source, rng, edits, backend):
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
    out = tmp_path / "fuzz.npz"
    out.unlink(missing_ok=True)
    code = cli.main(["run", str(path), "--backend", backend, "--out", str(out), "-q"])
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if code == 0:
        with np.load(out) as z:
            assert np.isfinite(z["position"]).all() and np.isfinite(z["quaternion"]).all()
            assert np.allclose(np.linalg.norm(z["quaternion"], axis=1), 1.0)
            assert np.all(np.diff(z["t"]) > 0)
    else:
        assert code in (1, 2) and len(err.strip().splitlines()) == 1, err
        assert not out.exists()


@pytest.mark.parametrize("source", GALLERY, ids=lambda p: p.stem)
def test_every_gallery_file_is_valid_strict_yaml(source):
    """The strict reader (no aliases, no duplicate keys, YAML 1.2 numbers) takes every gallery file."""
    from quadroar_mj import scenario

    scenario.load(source)
