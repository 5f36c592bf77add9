"""Trajectories and their files: the npz/CSV contract of shared/DESIGN.md section 3, written atomically."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from . import lie

CSV_COLUMNS = ("t", "X1", "X2", "X3", "q0", "q1", "q2", "q3", "s", "th1", "th2", "th3", "th4")


@dataclasses.dataclass(frozen=True)
class Trajectory:
    """Sampled motion: t (N,), position (N, 3) world X_c, quaternion (N, 4) scalar first, body to world,
    shape (N, 5) = s, th_1..th_4. ``extra`` holds backend-specific arrays (tracking error, ...)."""

    t: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    shape: np.ndarray
    extra: dict = dataclasses.field(default_factory=dict)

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
        with np.load(path) as z:
            extra = {k: z[k] for k in z.files if k not in ("t", "position", "quaternion", "shape", "rpy")}
            return cls(z["t"], z["position"], z["quaternion"], z["shape"], extra)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; move it into place only if the block completes.

    An exception or Ctrl-C inside the block removes the temporary file, so no half-written output
    is ever left under the final name.
    """
    path = Path(path)
    # the temporary name keeps the suffix (encoders, ffmpeg and matplotlib, pick the format from it) and
    # is short, so that any name the file system takes has a temporary one it takes too
    fd, tmp = tempfile.mkstemp(prefix=".part-", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; the output gets the usual permissions
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def check_writable(path: str | os.PathLike) -> None:
    """Raise OSError (with its reason) unless ``path`` can be written the way atomic_output writes it: a
    temporary file beside it, then a rename. Checked before the work, not after it."""
    path = Path(path)
    os.close(os.open(path.parent / f".part-check-{os.getpid()}{path.suffix}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    os.unlink(path.parent / f".part-check-{os.getpid()}{path.suffix}")
    if len(os.fsencode(path.name)) > os.pathconf(path.parent, "PC_NAME_MAX"):
        raise OSError(36, "file name too long")


def save(traj: Trajectory, path: str | os.PathLike, *, metadata: dict | None = None) -> None:
    """Write ``traj`` to .npz (all arrays, plus metadata as JSON) or .csv (the CSV_COLUMNS)."""
    path = Path(path)
    suffix = path.suffix.lower()
    with atomic_output(path) as tmp:
        if suffix == ".npz":
            arrays = traj.arrays()
            if metadata is not None:
                arrays["metadata"] = np.array(json.dumps(metadata))
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, **arrays)
        elif suffix == ".csv":
            table = np.column_stack([traj.t, traj.position, traj.quaternion, traj.shape])
            np.savetxt(tmp, table, delimiter=",", header=",".join(CSV_COLUMNS), comments="", fmt="%.17g")
        else:
            raise ValueError(f"unknown output format {suffix!r}: use .npz or .csv")
