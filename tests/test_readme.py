"""The README says what the code does: its commands, its CI line and its fluid-extension example."""

import re
from pathlib import Path

import numpy as np

from quadroar_mj import analytic, lie
from quadroar_mj.mj import run as mb
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def test_ci_runs_the_readme_test_command_word_for_word():
    quickstart = README.split("## Quickstart", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    commands = [line.strip() for line in quickstart.strip().splitlines()]
    assert len(commands) == 2
    assert commands[1] in (ROOT / ".ci" / "run").read_text()


def test_fluid_extension_example_runs():
    block = next(b for b in re.findall(r"```python\n(.*?)```", README, re.S) if "class Stratified" in b)
    namespace = {}
    exec(block, namespace)
    sw = Swimmer()
    prog = Continuous(omega=1.0, s0=1.0, nu=(0.5, 0.5, -0.5, -0.5))
    t = np.arange(3) * prog.period
    ref = analytic.integrate(sw, prog, t)
    # A uniform viscosity does not change the motion (Stokes flow is rate-independent) ...
    uniform = mb.integrate(sw, prog, t, fluid=namespace["Stratified"](1.0, 1e9), drag="callback")
    np.testing.assert_allclose(uniform.position, ref.position, atol=0.005)
    # ... but a gradient across it (front and rear disks at different depths after a quarter pitch) does.
    fluid = namespace["Stratified"](1.0, 3.0)
    assert fluid.pose_dependent
    rolled = (np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0)
    graded = mb.integrate(sw, prog, t, fluid=fluid, drag="callback", quaternion=rolled)
    plain = analytic.integrate(sw, prog, t, quaternion=rolled)
    assert np.isfinite(graded.position).all()
    assert np.abs(graded.position - plain.position).max() > 0.01
    assert lie.rotation_angle(graded.quaternion, plain.quaternion).max() > 1e-3


def test_python_example_runs(tmp_path, monkeypatch):
    """The README's "From Python" example, as written (in a scratch folder: it writes files)."""
    block = next(b for b in re.findall(r"```python\n(.*?)```", README, re.S) if "import quadroar_mj as qm" in b)
    monkeypatch.chdir(tmp_path)
    exec(block, {})
    assert (tmp_path / "k2.npz").is_file() and (tmp_path / "near.mp4").is_file()


def test_links_point_into_the_repository():
    """The README and the docs send readers only to files of the repository."""
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = doc.read_text()
        assert "../shared" not in text and "DESIGN.md" not in text, doc.name
        for target in re.findall(r"\]\(([^)#]+)\)", text):
            if not target.startswith("http"):
                assert (doc.parent / target).exists(), f"{doc.name} links to {target}"
