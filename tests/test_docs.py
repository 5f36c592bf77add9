"""The documentation runs: every code block of the README and of docs/ as written, the example scripts,
and the site with its API reference built with warnings as errors.

Blocks are run page by page in an empty folder, in order, as a reader would: ``python`` blocks in one
namespace per page; ``bash`` blocks line by line (``quadroar ...`` through the command-line entry point,
``pip install`` checked against the package's extras, ``python -m pytest`` and the benchmark scripts
recognised and not run here: the suite is this, and the scripts have tests of their own); ``yaml`` blocks
loaded as a scenario, a sweep file, or (a fragment with no program) checked key by key; ``text`` blocks
are output, not code.
"""

import re
import shlex
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
import yaml

from quadroar_mj import cli, scenario, sweeps

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```", re.S | re.M)
KINDS = {"python", "bash", "yaml", "text", "xml"}
#: Commands a bash block may hold that this file does not run, and why.
NOT_RUN = {
    ("python", "-m", "pytest"): "the test suite itself",
    ("python", "-m", "mujoco.viewer"): "an interactive window",
    ("mkdocs", "serve"): "a server",
    ("mkdocs", "build"): "built by test_the_site_builds_strictly",
}
EXTRAS = set(metadata.metadata("quadroar-mj").get_all("Provides-Extra") or ())


def blocks(page: Path) -> list[tuple[str, str]]:
    return [(kind, body) for kind, body in FENCE.findall(page.read_text())]


def test_every_block_has_a_known_kind():
    for page in PAGES:
        for kind, body in blocks(page):
            assert kind in KINDS, f"{page.name}: a block of kind {kind!r} ({body[:40]!r}...)"


def _bash(line: str) -> None:
    words = shlex.split(line, comments=True)
    if not words:
        return
    for i in range(len(words) - 1):  # `a && b`: each in turn
        if words[i] == "&&":
            _bash(shlex.join(words[:i]))
            _bash(shlex.join(words[i + 1 :]))
            return
    if words[:2] == ["pip", "install"]:
        for spec in words[2:]:
            extras = re.findall(r"\[([\w,-]+)\]", spec)
            for name in extras[0].split(",") if extras else []:
                assert name in EXTRAS, f"pip install names an extra the package has not: {name}"
        return
    if any(tuple(words[: len(prefix)]) == prefix for prefix in NOT_RUN):
        return
    if words[0] == "python" and len(words) > 1 and words[1].startswith("scripts/"):
        assert (ROOT / words[1]).is_file(), f"no script {words[1]}"
        return
    if words[0] == "python3" and words[1:3] == ["-m", "venv"]:
        return
    assert words[0] == "quadroar", f"a command the docs test cannot run: {line}"
    code = cli.main(words[1:])
    assert code == 0, f"{line}: exit status {code}"
    for flag, value in zip(words, words[1:], strict=False):
        if flag in ("-o", "--out"):
            assert Path(value).exists(), f"{line}: wrote no {value}"


def _yaml(body: str, page: str) -> None:
    data = yaml.safe_load(body)
    assert isinstance(data, dict), f"{page}: a YAML block that is not a mapping"
    if "axes" in data:  # a sweep file: its base relative to the gallery's sweeps folder
        sweeps.from_text(body, str(scenario.resolve_path("direct").parent / "sweeps" / "doc.yaml"))
    elif "program" in data:
        scenario.loads(body, source=page)
    else:  # a fragment: top-level keys of the format, checked against a gallery scenario that has walls
        unknown = set(data) - set(scenario.TOP_KEYS)
        assert not unknown, f"{page}: unknown keys {unknown}"
        base = "wall_slide" if data.get("scene", "free") != "free" or "fluid" in data else "fig4_k2"
        scenario.load(base, {k: v for k, v in data.items() if k != "program"})


#: Pages whose blocks run in the slow run only (the suite's time; their features have tests of their own).
SLOW_PAGES = {"strokes.md"}


@pytest.mark.parametrize(
    "page",
    [pytest.param(p, marks=pytest.mark.slow) if p.name in SLOW_PAGES else p for p in PAGES],
    ids=lambda p: p.name,
)
def test_the_code_blocks_run(page, tmp_path, monkeypatch, capsys):
    found = blocks(page)
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__docs__"}
    for kind, body in found:
        if kind == "python":
            exec(compile(body, f"{page.name} (python block)", "exec"), namespace)
        elif kind == "bash":
            for line in body.splitlines():
                _bash(line)
        elif kind == "yaml":
            _yaml(body, page.name)
        elif kind == "xml":
            _xml(body, page.name)
    capsys.readouterr()


def _xml(body: str, page: str) -> None:
    """An MJCF block: a whole model that compiles and steps (its plugin registered by `import mujoco`)."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(body)
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, 10)
    assert np.all(np.isfinite(data.qpos)), f"{page}: an MJCF block that does not step"


def test_a_failing_command_fails_the_docs_test(tmp_path, monkeypatch):
    """The control: a block whose command fails, or that writes nothing, is caught."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(AssertionError, match="exit status 2"):
        _bash("quadroar run no_such_scenario -o x.npz")
    with pytest.raises(AssertionError, match="a command the docs test cannot run"):
        _bash("rm -rf somewhere")
    with pytest.raises(AssertionError, match="extra"):
        _bash("pip install -e '.[nonesuch]'")


EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_the_examples_run(script, tmp_path):
    """Each example as a user runs it, in a new process, writing into a folder of its own."""
    proc = subprocess.run(
        [sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    written = sorted(p.name for p in tmp_path.iterdir())
    assert any(name.endswith(".png") for name in written), written
    assert proc.stdout.strip(), "an example says what it found"


def _build(docs_root: Path, site: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(docs_root / "mkdocs.yml"), "-d", str(site)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=docs_root,
    )


def test_the_site_builds_strictly(tmp_path):
    """mkdocs build --strict: no warning (a broken link, a page left out of the navigation, an object the
    API reference cannot find); and the reference has the public API in it."""
    proc = _build(ROOT, tmp_path / "site")
    assert proc.returncode == 0, proc.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "index.html").read_text()
    for name in ("quadroar_mj.runner.run", "quadroar_mj.trajectory.Trajectory", "quadroar_mj.fluids.base.FluidModel"):
        assert f'id="{name}"' in api, name


def test_a_broken_link_fails_the_build(tmp_path):
    """The control: the same build fails on a page with a link to nowhere."""
    import shutil

    copy = tmp_path / "repo"
    shutil.copytree(ROOT / "docs", copy / "docs")
    shutil.copy(ROOT / "mkdocs.yml", copy / "mkdocs.yml")
    (copy / "quadroar_mj").symlink_to(ROOT / "quadroar_mj")
    with open(copy / "docs" / "units.md", "a") as fh:
        fh.write("\nSee [nowhere](nowhere.md).\n")
    proc = _build(copy, tmp_path / "site")
    assert proc.returncode != 0 and "nowhere.md" in proc.stderr
