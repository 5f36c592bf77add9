"""The benchmarks and generators under scripts/ run (slow: -m slow). A benchmark that breaks is found
here, not when someone next wants its numbers."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"
pytestmark = pytest.mark.slow


def run(*args: str, timeout: float = 300) -> str:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    proc = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, timeout=timeout, env=env, cwd=SCRIPTS.parent
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout


#: The scripts that take options (readme_figures.py takes none: it only writes the README's pictures).
OPTIONED = sorted(p.name for p in SCRIPTS.glob("*.py") if "argparse" in p.read_text())


@pytest.mark.parametrize("script", OPTIONED)
def test_every_script_explains_itself(script):
    assert "usage:" in run(str(SCRIPTS / script), "--help")


def test_bench_mujoco_runs_small():
    out = run(str(SCRIPTS / "bench_mujoco.py"), "--steps", "2000", "--periods", "5", "--repeat", "1")
    assert "engine plugin" in out and "native C callback" in out and "default (tolerance 0.01)" in out
    assert "periods/s" in out


def test_bench_optimize_runs_small():
    out = run(str(SCRIPTS / "bench_optimize.py"), "--harmonics", "1", "--restarts", "1", "--fluids", "free_space")
    assert "candidates" in out and "free_space" in out


def test_bench_cold_runs_small():
    out = run(str(SCRIPTS / "bench_cold.py"), "fig4_k2", timeout=600)
    assert "fig4_k2" in out and "slowest cold start" in out


def test_bench_walls_runs_small():
    out = run(str(SCRIPTS / "bench_walls.py"), "--periods", "5", "--repeat", "1")
    assert "wall_headon" in out and "analytic, wall_slide" in out


def test_bench_thermal_runs_small():
    out = run(str(SCRIPTS / "bench_thermal.py"), "--replicas", "4", "--wall-replicas", "2", "--periods", "2")
    assert "1. one run" in out and "2. 4 replicas" in out and "3. 2 replicas" in out and "4. one sediment" in out


def test_frame_drag_runs_small(tmp_path):
    out = run(str(SCRIPTS / "frame_drag.py"), str(tmp_path / "f.png"), "--fluids", "free_space", "--radii", "2")
    assert "transverse" in out and (tmp_path / "f.png").is_file()


def test_thermal_steering_runs_small():
    out = run(str(SCRIPTS / "thermal_steering.py"), "--episodes", "1", timeout=900)
    assert "| 1 um | 10 Hz |" in out and "| 100 um | 100 Hz |" in out
