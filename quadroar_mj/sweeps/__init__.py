"""Parameter surveys on Dask into Zarr: ``spec`` (the sweep file and its grid), ``store`` (the Zarr
layout and the Dataset read back), ``execute`` (the points, the tasks, the cluster). The names of the old
module sweeps.py are all here."""

from __future__ import annotations

from .execute import WORKER_TRIM_THRESHOLD, Report, estimate, measure, min_wall_gap, run, run_point, sweep, tasks
from .spec import (
    ERROR_WIDTH,
    MAX_POINTS,
    QUANTITIES,
    RECORD_KEYS,
    SWEEP_KEYS,
    Axis,
    Sweep,
    SweepError,
    from_dict,
    from_text,
    gallery,
    load,
    resolve,
)
from .store import open_dataset

__all__ = [
    "ERROR_WIDTH",
    "MAX_POINTS",
    "QUANTITIES",
    "RECORD_KEYS",
    "SWEEP_KEYS",
    "WORKER_TRIM_THRESHOLD",
    "Axis",
    "Report",
    "Sweep",
    "SweepError",
    "estimate",
    "from_dict",
    "from_text",
    "gallery",
    "load",
    "measure",
    "min_wall_gap",
    "open_dataset",
    "resolve",
    "run",
    "run_point",
    "sweep",
    "tasks",
]
