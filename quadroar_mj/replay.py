"""Saved results as inputs: a trajectory written by ``quadroar run`` (or Trajectory.save) remembers its
scenario (the resolved YAML text in its metadata), so that plotting, rendering or comparing it needs the
file alone: nothing is run again.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

from . import runner
from .scenario import Scenario, ScenarioError, loads
from .scenario import load as load_scenario
from .trajectory import Trajectory

#: The file suffixes of saved trajectories (trajectory.WRITERS).
SUFFIXES = (".npz", ".csv")


class ReplayError(ValueError):
    """A file that is not a saved trajectory, or one whose scenario cannot be read back."""


def is_saved(path) -> bool:
    """Whether ``path`` names a saved trajectory (by its suffix) rather than a scenario."""
    return isinstance(path, (str, os.PathLike)) and Path(path).suffix.lower() in SUFFIXES


def scenario_of(traj: Trajectory, scenario: Scenario | None = None) -> Scenario:
    """The scenario a trajectory was run from: ``scenario`` if given, else its metadata's."""
    if scenario is not None:
        return scenario
    text = traj.metadata.get("scenario")
    if not isinstance(text, str):
        raise ReplayError(
            "its metadata has no scenario (a file written by quadroar run or quadroar_mj.run has one); "
            "pass the scenario it came from"
        )
    try:
        return loads(text, source=traj.metadata.get("scenario_source"))
    except ScenarioError as err:
        raise ReplayError(f"its scenario cannot be read back with this version: {err}") from None


def load(path: str | os.PathLike) -> tuple[Scenario, Trajectory]:
    """(scenario, trajectory) of a saved .npz or .csv; ReplayError, one line, if it is not one."""
    path = Path(path)
    if not path.is_file():
        raise ReplayError(f"{path}: no such file")
    try:
        traj = Trajectory.load(path)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ReplayError(f"{path}: not a saved trajectory ({reason})") from None
    try:
        scn = scenario_of(traj)
    except ReplayError as err:
        raise ReplayError(f"{path}: {err}") from None
    try:
        runner.check_trajectory(traj, scn, traj.metadata.get("backend", "saved"))
    except runner.RunError as err:
        raise ReplayError(f"{path}: {err}") from None
    return scn, traj


def resolve(what, *, backend: str | None = None, scenario: Scenario | None = None) -> tuple[Scenario, Trajectory, str]:
    """(scenario, trajectory, backend name) of what a figure or a video shows: a Trajectory (its scenario
    from its metadata, or ``scenario``), a Scenario (run now in ``backend``, default the one its scene
    needs), or a path: a saved trajectory (.npz, .csv), or a scenario file or gallery name (run now)."""
    if isinstance(what, Trajectory):
        return scenario_of(what, scenario), what, what.metadata.get("backend", "saved")
    if is_saved(what):
        scn, traj = load(what)
        return scn, traj, traj.metadata.get("backend", "saved")
    if isinstance(what, (str, os.PathLike)):
        what = load_scenario(what)
    if not isinstance(what, Scenario):
        raise TypeError(f"expected a Trajectory, a Scenario or a path, got {type(what).__name__}")
    name = backend or runner.default_backend(what)
    return what, runner.run(what, name), name
