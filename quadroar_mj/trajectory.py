"""Trajectories and their files: the npz/CSV contract of shared/DESIGN.md section 3, written atomically."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import signal
import tempfile
from pathlib import Path

import numpy as np

from . import lie

CSV_COLUMNS = ("t", "X1", "X2", "X3", "q0", "q1", "q2", "q3", "s", "th1", "th2", "th3", "th4")


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """Sampled motion: t (N,), position (N, 3) world X_c, quaternion (N, 4) scalar first, body to world,
    shape (N, 5) = s, th_1..th_4. ``extra`` holds backend-specific arrays (tracking error, ...);
    ``metadata`` (a dict, JSON-able) where the trajectory came from: the runner fills it in (the scenario's
    YAML text, the backend and its settings, versions, commit, machine, date)."""

    t: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    shape: np.ndarray
    extra: dict = dataclasses.field(default_factory=dict)
    metadata: dict = dataclasses.field(default_factory=dict)

    def save(self, path: str | os.PathLike) -> None:
        """Write to .npz (every array, and the metadata as JSON) or .csv (CSV_COLUMNS, under a comment
        header with the metadata), atomically."""
        save(self, path, metadata=self.metadata)

    @property
    def rpy(self) -> np.ndarray:
        """Roll-pitch-yaw angles (N, 3), for display."""
        return lie.quat_to_rpy(self.quaternion)

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            "t": self.t,
            "position": self.position,
            "quaternion": self.quaternion,
            "shape": self.shape,
            "rpy": self.rpy,
            **self.extra,
        }

    @classmethod
    def load(cls, path: str | os.PathLike) -> Trajectory:
        """Read a trajectory written by save (.npz: everything; .csv: the columns and the metadata)."""
        path = Path(path)
        if path.suffix.lower() == ".csv":
            return _load_csv(path)
        with np.load(path) as z:
            skip = ("t", "position", "quaternion", "shape", "rpy", "metadata")
            extra = {k: z[k] for k in z.files if k not in skip}
            metadata = json.loads(str(z["metadata"])) if "metadata" in z.files else {}
            return cls(z["t"], z["position"], z["quaternion"], z["shape"], extra, metadata)


#: CSV files start with comment lines: this one, then the metadata as JSON on one line after METADATA_TAG.
CSV_TITLE = "# quadroar-mj trajectory: t, X_c (world), quaternion (w, x, y, z, body to world), s, th_1..th_4"
METADATA_TAG = "# metadata: "


def _load_csv(path: Path) -> Trajectory:
    metadata, comments = {}, 0
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if not line.startswith("#"):
                break
            comments += 1
            if line.startswith(METADATA_TAG):
                metadata = json.loads(line[len(METADATA_TAG) :])
    table = np.loadtxt(path, delimiter=",", skiprows=comments + 1, ndmin=2)  # + the column names
    return Trajectory(table[:, 0], table[:, 1:4], table[:, 4:8], table[:, 8:13], {}, metadata)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; move it into place only if the block completes.

    An exception or Ctrl-C inside the block removes the temporary file, so no half-written output
    is ever left under the final name.
    """
    path = Path(path)
    tmp = None
    # Ctrl-C and SIGTERM are held while the temporary file is made and named, so that one cannot land
    # between its making and the cleanup below (the suite's SIGTERM test once left a .part file): held, it is
    # delivered on release, inside the try, where the file is removed
    held = signal.pthread_sigmask(signal.SIG_BLOCK, _HELD)
    try:
        # the temporary name keeps the suffix (encoders, ffmpeg and matplotlib, pick the format from it) and
        # is short, so that any name the file system takes has a temporary one it takes too
        fd, tmp = tempfile.mkstemp(prefix=".part-", suffix=path.suffix, dir=path.parent)
        os.close(fd)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; the output gets the usual permissions
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
        raise


#: The signals atomic_output holds while it makes its temporary file.
_HELD = {signal.SIGINT, signal.SIGTERM}


def check_writable(path: str | os.PathLike) -> None:
    """Raise OSError (with its reason) unless ``path`` can be written the way atomic_output writes it: a
    temporary file beside it, then a rename. Checked before the work, not after it."""
    path = Path(path)
    os.close(os.open(path.parent / f".part-check-{os.getpid()}{path.suffix}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    os.unlink(path.parent / f".part-check-{os.getpid()}{path.suffix}")
    if len(os.fsencode(path.name)) > os.pathconf(path.parent, "PC_NAME_MAX"):
        raise OSError(36, "file name too long")


def _write_npz(traj: Trajectory, tmp: Path, metadata: dict | None) -> None:
    arrays = traj.arrays()
    if metadata is not None:
        arrays["metadata"] = np.array(json.dumps(metadata))
    with open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays)


def _write_csv(traj: Trajectory, tmp: Path, metadata: dict | None) -> None:
    table = np.column_stack([traj.t, traj.position, traj.quaternion, traj.shape])
    header = [CSV_TITLE]
    if metadata:
        header.append(METADATA_TAG + json.dumps(metadata))
    header.append(",".join(CSV_COLUMNS))
    np.savetxt(tmp, table, delimiter=",", header="\n".join(header), comments="", fmt="%.17g")


#: Output writers by file suffix (the command line's --out choices): writer(traj, tmp_path, metadata).
WRITERS = {".npz": _write_npz, ".csv": _write_csv}


def save(traj: Trajectory, path: str | os.PathLike, *, metadata: dict | None = None) -> None:
    """Write ``traj`` in the format its suffix names (WRITERS: .npz, every array plus the metadata as JSON;
    .csv, the CSV_COLUMNS under a comment header), atomically."""
    path = Path(path)
    writer = WRITERS.get(path.suffix.lower())
    if writer is None:
        raise ValueError(f"unknown output format {path.suffix!r}: use {' or '.join(WRITERS)}")
    with atomic_output(path) as tmp:
        writer(traj, tmp, metadata)
