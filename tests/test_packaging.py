"""A wheel carries what the package needs outside its Python files: the native C source, disk_walls'
table, the MJCF models and the scenario gallery (they live at the top of the checkout), and the code finds
them either way."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from quadroar_mj import paths
from quadroar_mj.mj import native

ROOT = Path(__file__).resolve().parent.parent


def test_the_wheel_carries_the_native_source_the_models_and_the_scenarios(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(ROOT)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("quadroar_mj-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "quadroar_mj/mj/native/drag.c" in names and "quadroar_mj/mj/native/__init__.py" in names
    assert "quadroar_mj/mj/native/plugin.c" in names  # the engine plugin, built on first use
    for source in (*native.SOURCES, native.HEADER):  # every file the library is built from
        assert f"quadroar_mj/mj/native/{source.name}" in names
    entry = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
    points = zipfile.ZipFile(wheel).read(entry).decode()
    assert "[mujoco.plugins]" in points and "quadroar_mj.mj.plugin:entry_point" in points
    assert "quadroar_mj/data/wall_table.npz" in names  # disk_walls' table
    for folder, pattern in (("models", "*.xml"), ("scenarios", "*.yaml"), ("scenarios", "sweeps/*.yaml")):
        files = sorted((ROOT / folder).glob(pattern))
        assert files
        assert {f"quadroar_mj/{folder}/{f.relative_to(ROOT / folder)}" for f in files} <= names


def test_the_data_folders_are_found_in_a_checkout_and_in_an_installed_package(tmp_path):
    assert paths.MODELS == ROOT / "models" and paths.SCENARIOS == ROOT / "scenarios"
    installed = tmp_path / "site-packages" / "quadroar_mj"
    (installed / "models").mkdir(parents=True)
    assert paths.data_dir("models", installed) == installed / "models"
    with pytest.raises(FileNotFoundError, match="scenarios"):
        paths.data_dir("scenarios", installed)
