"""Where the MJCF models and the scenario gallery are: at the top of a checkout (models/, scenarios/), or
inside the package when installed from a wheel (pyproject.toml maps them to quadroar_mj/models and
quadroar_mj/scenarios)."""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def data_dir(name: str, package: Path = _PACKAGE) -> Path:
    """The folder `name` ("models" or "scenarios"): the checkout's if there is one, else the package's."""
    checkout = package.parent / name
    if (package.parent / "pyproject.toml").is_file() and checkout.is_dir():
        return checkout
    installed = package / name
    if installed.is_dir():
        return installed
    raise FileNotFoundError(f"quadroar_mj: no {name}/ folder next to {package} or inside it; reinstall the package")


MODELS = data_dir("models")
SCENARIOS = data_dir("scenarios")
