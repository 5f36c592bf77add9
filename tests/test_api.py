"""The public Python API (quadroar_mj as qm), the runner, provenance and the layering of the package."""

import ast
import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import cli, maneuvers, planner, scenario
from quadroar_mj.checks import ParameterError
from quadroar_mj.programs import Continuous
from quadroar_mj.scene import Scene, Wall, box_walls

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "quadroar_mj"


def run_cli(args, capsys):
    code = cli.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_import_is_cheap_and_exports_the_api():
    """import quadroar_mj loads no mujoco and no numba; the API's names resolve on first use."""
    code = (
        "import sys, quadroar_mj as qm; assert 'mujoco' not in sys.modules and 'numba' not in sys.modules; "
        "print(sorted(n for n in qm.__all__ if not n.startswith('_')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    names = eval(out)  # noqa: S307 (our own output)
    assert {"gallery", "load", "loads", "run", "render", "Scenario", "Trajectory"} <= set(names)
    for name in names:
        assert getattr(qm, name) is not None
    with pytest.raises(AttributeError, match="no attribute"):
        qm.nonexistent  # noqa: B018


def test_gallery_names_load_as_paths_do():
    names = qm.gallery()
    assert set(names) == {p.stem for p in (ROOT / "scenarios").glob("*.yaml")}
    assert qm.load("fig4_k2") == qm.load(ROOT / "scenarios" / "fig4_k2.yaml")
    with pytest.raises(qm.ScenarioError, match="the gallery has: .*fig4_k2"):
        qm.load("fig4_k9")


@pytest.mark.parametrize("name", scenario.gallery())
def test_to_yaml_loads_back_to_an_equal_scenario(name):
    scn = qm.load(name)
    again = qm.loads(scn.to_yaml())
    assert again == scn and again.to_yaml() == scn.to_yaml()
    changed = scn.with_overrides({"output.samples_per_period": scn.samples_per_period + 1})
    assert changed != scn and qm.loads(changed.to_yaml()) == changed


def test_overrides():
    base = qm.load("fig4_k2")
    scn = qm.load(
        "fig4_k2", overrides={"duration.periods": 5, "geometry.b": 4.0, "program.nu": np.array([1, 1, -1, -1])}
    )
    assert scn.duration_periods == 5 and scn.swimmer.b == 4.0 and scn.program.nu == (1, 1, -1, -1)
    assert base.duration_periods == 20  # the file is untouched
    # keys of which a scenario gives one: setting one drops the other
    timed = qm.load("fig4_k2", overrides={"duration.time": 10.0})
    assert timed.duration_time == 10.0 and timed.duration_periods is None
    rates = qm.load("fig4_k2", overrides={"program.k": 3})
    assert rates.program.nu == pytest.approx((1 / 3, 1 / 3, -1 / 3, -1 / 3))
    # None removes a key (its default applies); list items by index
    assert qm.load("fig4_k2", overrides={"program.theta0": None}).program.theta0 == (0, 0, 0, 0)
    tour = qm.load("tour", overrides={"program.steps[0].cycles": 2})
    assert tour.data["program"]["steps"][0]["cycles"] == 2
    for bad, key in (
        ({"program.steps[99].cycles": 1}, "program.steps[99]"),
        ({"duration..periods": 1}, "duration..periods"),
        ({"output.samples_per_period.x": 1}, "output.samples_per_period"),
        ({"geometry.q": 1}, "geometry.q"),
    ):
        with pytest.raises(qm.ScenarioError, match=key.replace("[", r"\[").replace("]", r"\]")):
            qm.load("tour" if "steps" in next(iter(bad)) else "fig4_k2", overrides=bad)


def test_cli_takes_names_set_and_o(tmp_path, capsys):
    out = tmp_path / "k2.npz"
    code, _, err = run_cli(
        ["run", "fig4_k2", "-o", out, "--set", "duration.periods=2", "--set", "geometry.b=4"], capsys
    )
    assert code == 0, err
    traj = qm.Trajectory.load(out)
    assert traj.t[-1] == pytest.approx(2 * 2 * np.pi) and "b: 4" in traj.metadata["scenario"]
    for bad in ("duration.periods", "=3", "duration.periods=[1"):
        code, _, err = run_cli(["run", "fig4_k2", "-o", out, "--set", bad], capsys)
        assert code == 2 and "--set" in err and len(err.strip().splitlines()) == 1, err
    code, _, err = run_cli(["run", "fig4_k2", "-o", out, "--set", "duration.periods=-1"], capsys)
    assert code == 2 and "duration.periods" in err
    code, out_text, _ = run_cli(["gallery"], capsys)
    scenarios = out_text.split("\n\nSweeps")[0].splitlines()[1:]  # under its heading, before the sweeps'
    assert code == 0 and {line.split()[0] for line in scenarios if line[:1].strip()} == set(qm.gallery())


@pytest.mark.parametrize(
    "section, value, key",
    [
        ("geometry", {"a": -1}, "geometry.a"),
        ("fluid", {"model": "honey"}, "fluid.model"),
        ("initial", {"position": [0, 0]}, "initial.position"),
        ("program", {"kind": "continuous", "omega": 0, "s0": 1, "k": 2}, "program.omega"),
        ("duration", {"periods": "long"}, "duration.periods"),
        ("output", {"samples_per_period": 0}, "output.samples_per_period"),
        ("scene", "pool", "scene"),
        ("scene", {"walls": [{"point": [15, 0, 0], "normal": [0, 0, 0]}]}, "scene.walls[0].normal"),
        ("scene", {"box": {"half_size": [18, -1, 18]}}, "scene.box.half_size"),
        ("thermal", {"kT": -1.0}, "thermal.kT"),
        ("external", {"force": [1.0, 2.0]}, "external.force"),
        ("analytic", {"steps_per_period": 0}, "analytic.steps_per_period"),
        ("mujoco", {"steps_per_period": 2}, "mujoco.steps_per_period"),
        ("mujoco", {"drag": "magic"}, "mujoco.drag"),
        ("mujoco", {"disk_mass": -1.0}, "mujoco.disk_mass"),
        ("mujoco", {"extrapolate": "yes"}, "mujoco.extrapolate"),
        ("mujoco", {"wobble": 1}, "mujoco.wobble"),
    ],
)
def test_every_section_is_checked_at_load_whatever_the_backend(tmp_path, capsys, section, value, key):
    """A bad mujoco: value is an error with --backend analytic too (it was not: the section was read by
    the MuJoCo backend only)."""
    data = qm.load("fig4_k2").data | {section: value}
    path = tmp_path / "s.yaml"
    path.write_text(json.dumps(data))
    code, _, err = run_cli(["run", path, "--backend", "analytic", "-o", tmp_path / "o.npz"], capsys)
    assert code == 2 and f"{key}:" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o.npz").exists()


@pytest.mark.parametrize(
    "make, key",
    [
        (lambda scn: dataclasses.replace(scn, position=np.array([1e300, 0, 0])), "initial.position"),
        (lambda scn: dataclasses.replace(scn, quaternion=np.array([1.0, 1.0, 0, 0])), "initial.quaternion"),
        (lambda scn: dataclasses.replace(scn, duration_periods=None), "duration"),
        (lambda scn: dataclasses.replace(scn, duration_periods=-1.0), "duration.periods"),
        (lambda scn: dataclasses.replace(scn, samples_per_period=2.5), "output.samples_per_period"),
        (lambda scn: dataclasses.replace(scn, duration_periods=1e9), "duration"),
        (lambda scn: dataclasses.replace(scn, fluid_model="walls"), "fluid.model"),
        (lambda scn: dataclasses.replace(scn, fluid_resolution=3), "fluid.resolution"),
        (
            lambda scn: dataclasses.replace(scn, scene="tank", fluid_model="walls", position=np.array([99.0, 0, 0])),
            "initial.position",
        ),
        (lambda scn: Wall((0, 0, 0), (0, 0, 0)), "normal"),
        (lambda scn: box_walls((0, 0, 0), (1, 0, 1)), "half_size"),
        (lambda scn: Scene("pool"), "scene"),
        (lambda scn: maneuvers.Stroked("direct", stroke=-1.0), "stroke"),
        (lambda scn: maneuvers.Stroked("yaw", stroke=1.0, theta0=0.2), "theta0"),
        (lambda scn: maneuvers.Pitch(0.3), "revolutions"),
        (lambda scn: maneuvers.Waypoints([[1, 2, 3]], heading=[0, 0, 0]), "heading"),
        (
            lambda scn: planner.build(scn.swimmer, [{"maneuver": "direct", "stroke": 50.0}], nu_s=1, nu_disk=1),
            "steps[0].stroke",
        ),
        (lambda scn: planner.build(scn.swimmer, [{"maneuver": "direct", "stroke": 1.0}], nu_s=0, nu_disk=1), "nu_s"),
        (lambda scn: Continuous.from_k(omega=1.0, s0=1.0, k=-2), "program.k"),
    ],
)
def test_each_rule_is_checked_in_its_constructor(make, key):
    """Without the reader: the objects a scenario is made of refuse a bad value themselves, naming the key
    (the reader only adds the file and the key path; the test above goes through it)."""
    scn = qm.load("fig4_k2")
    with pytest.raises(ParameterError) as err:
        make(scn)
    assert err.value.key == key, err.value


def test_a_fluid_the_drag_path_cannot_apply_is_refused_at_load():
    with pytest.raises(qm.ScenarioError, match="mujoco.drag"):
        qm.load("fig5a_oseen", overrides={"mujoco.drag": "actuators"})
    with pytest.raises(qm.ScenarioError, match="mujoco.drag"):
        qm.load("wall_45", overrides={"mujoco.drag": "actuators"})


def test_size_guards_refuse_before_work_and_allow_large_lifts_them(monkeypatch):
    """The solver steps and the memory a run needs are checked against MAX_STEPS and the machine's
    memory by the backend that would run it (a MuJoCo setting does not stop an analytic run), in one line
    naming the key and the estimate; output.allow_large: true lifts both."""
    from quadroar_mj import provenance, runner

    def refused(scn, backend, key):
        with pytest.raises(qm.ScenarioError, match=key) as err:
            qm.run(scn, backend=backend)
        assert "\n" not in str(err.value) and "output.allow_large: true" in str(err.value)

    fine = qm.load("fig4_k2", overrides={"analytic.steps_per_period": 10**8})
    refused(fine, "analytic", r"analytic.steps_per_period: 2e\+09 solver steps")
    runner.check_size(fine, "mujoco")  # the MuJoCo run of the same scenario is small
    big = qm.load("fig4_k2", overrides={"mujoco.steps_per_period": 10**7})
    refused(big, "mujoco", r"mujoco.steps_per_period: 1.4e\+09 solver steps")
    runner.check_size(big, "analytic")
    for scn in (fine, big):
        runner.check_size(scn.with_overrides({"output.allow_large": True}), "analytic")
        runner.check_size(scn.with_overrides({"output.allow_large": True}), "mujoco")
    # memory: the estimate against what the machine has (here, pretend 1 MiB)
    monkeypatch.setattr(provenance, "available_memory", lambda: 2**20)
    small = qm.load("fig4_k2", overrides={"duration.periods": 200, "output.samples_per_period": 100})
    assert runner.memory(small, "mujoco") == 200 * 100 * qm.BACKENDS["mujoco"].bytes_per_sample
    gib = 200 * 100 * qm.BACKENDS["mujoco"].bytes_per_sample / 2**30
    refused(small, "mujoco", rf"duration: the mujoco run needs about {gib:.3g} GiB for its 2e\+04 samples")
    allowed = small.with_overrides({"output.allow_large": True})
    assert allowed.allow_large and qm.loads(allowed.to_yaml()) == allowed
    assert runner.run(allowed.with_overrides({"duration.periods": 2}), "analytic").t.size == 201
    # an unknown amount of memory (no /proc, no psutil) checks the steps only
    monkeypatch.setattr(provenance, "available_memory", lambda: None)
    runner.check_size(small, "mujoco")
    with pytest.raises(qm.ScenarioError, match="output.allow_large: expected true or false"):
        qm.load("fig4_k2", overrides={"output.allow_large": "yes"})


def test_the_sample_guard_at_load_and_allow_large():
    with pytest.raises(qm.ScenarioError, match=r"duration: 4e\+07 samples .*output.allow_large: true"):
        qm.load("fig4_k2", overrides={"duration.periods": 10**6})
    scn = qm.load("fig4_k2", overrides={"duration.periods": 10**6, "output.allow_large": True})
    assert scn.periods == 10**6
    with pytest.raises(qm.ScenarioError, match="duration") as err:  # no amount can be allowed
        qm.load("fig4_k2", overrides={"duration.periods": 1e308, "output.allow_large": True})
    assert "allow_large" not in str(err.value)


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
def test_run_save_reload_and_rerun_from_the_metadata_bit_for_bit(tmp_path, backend):
    scn = qm.load("tour", overrides={"output.samples_per_period": 4})
    traj = qm.run(scn, backend=backend)
    meta = traj.metadata
    assert meta["backend"] == backend and meta["scenario_source"].endswith("tour.yaml")
    versions = meta["provenance"]["versions"]
    assert {"quadroar_mj", "mujoco", "numpy", "numba", "python"} <= set(versions) and all(versions.values())
    assert meta["provenance"]["platform"] and meta["provenance"]["date"].startswith("20")
    if (ROOT / ".git").exists():
        assert len(meta["provenance"]["git"]["commit"]) == 40
    assert meta["backend_settings"] == qm.BACKENDS[backend].settings(scn)
    assert [p["label"] for p in meta["phases"]] == [p.label for p in scn.program.phases]
    if backend == "mujoco":
        assert set(meta["mujoco_warnings"]) >= {"mjWARN_BADQACC", "mjWARN_CONTACTFULL"}
    for suffix in (".npz", ".csv"):
        traj.save(tmp_path / f"t{suffix}")
        back = qm.Trajectory.load(tmp_path / f"t{suffix}")
        np.testing.assert_array_equal(back.position, traj.position)
        np.testing.assert_array_equal(back.quaternion, traj.quaternion)
        assert back.metadata == json.loads(json.dumps(meta))
    again = qm.run(qm.loads(back.metadata["scenario"]), backend=back.metadata["backend"])
    for name in ("t", "position", "quaternion", "shape"):
        np.testing.assert_array_equal(getattr(again, name), getattr(traj, name))  # bit for bit
    np.testing.assert_array_equal(again.extra["phase"], traj.extra["phase"])


def test_an_unknown_backend_names_the_choices():
    with pytest.raises(ValueError, match="analytic, mujoco"):
        qm.run(qm.load("fig4_k2"), backend="comsol")


WALL = {"walls": [{"point": [15, 0, 0], "normal": [-1, 0, 0]}]}


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
def test_a_wall_given_in_yaml_runs_as_the_named_scene(backend):
    named = qm.load("wall_45", overrides={"duration.periods": 3})
    custom = named.with_overrides({"scene": WALL})
    assert str(custom.scene).startswith("custom") and custom.mujoco == named.mujoco
    np.testing.assert_allclose(custom.scene.walls, named.scene.walls, atol=1e-15)
    a, b = qm.run(named, backend=backend), qm.run(custom, backend=backend)
    np.testing.assert_allclose(b.position, a.position, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.quaternion, a.quaternion, rtol=0, atol=1e-9)
    if backend == "mujoco":
        np.testing.assert_allclose(b.extra["wall_gap"], a.extra["wall_gap"], atol=1e-9)


def test_a_box_given_in_yaml_is_the_tank():
    tank = qm.load("tank", overrides={"duration.periods": 2})
    box = tank.with_overrides({"scene": {"box": {"center": [0, 0, 0], "half_size": [18, 18, 18]}}})
    assert len(box.scene.walls) == 6
    np.testing.assert_allclose(box.scene.walls, tank.scene.walls, atol=1e-14)
    a, b = qm.run(tank, backend="mujoco"), qm.run(box, backend="mujoco")
    np.testing.assert_allclose(b.position, a.position, rtol=0, atol=1e-9)


def test_a_start_across_a_wall_is_refused():
    with pytest.raises(qm.ScenarioError, match="initial.position: disk D. starts .* inside a wall"):
        qm.load("wall_45", overrides={"initial.position": [11.0, 0, 0]})
    with pytest.raises(qm.ScenarioError, match="initial.position"):
        qm.load("fig4_k2", overrides={"scene": {"box": {"half_size": [3, 30, 30]}}})  # the disks at +-5


def test_yaml_scenes_take_any_number_of_planes():
    scn = qm.load(
        "wall_45",
        overrides={
            "scene": {
                "walls": [{"point": [15, 0, 0], "normal": [-2, 0, 0]}, {"point": [0, 0, -12], "normal": [0, 0, 1]}],
                "box": {"center": [0, 0, 0], "half_size": [30, 30, 30]},
            }
        },
    )
    assert scn.scene.walls.shape == (8, 4)
    np.testing.assert_allclose(scn.scene.walls[0], [-1, 0, 0, -15])  # the normal made a unit vector
    assert 'name="wall7"' in scn.scene.mjcf()


RENDER_AFTER_MUJOCO = """
import os, sys
os.environ.pop("MUJOCO_GL", None)
os.environ.pop("PYOPENGL_PLATFORM", None)
import mujoco  # first, as a notebook would
import quadroar_mj as qm
scn = qm.load("fig4_k2", overrides={"duration.periods": 1})
print(qm.render(scn, sys.argv[1], max_frames=5, backend="analytic"))
traj = qm.run(scn)
print(qm.render(traj, sys.argv[2], fps=10))
"""


def test_render_from_a_process_that_imported_mujoco_first(tmp_path):
    from quadroar_mj import rendering

    first, second = tmp_path / "a.mp4", tmp_path / "b.gif"
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    proc = subprocess.run(
        [sys.executable, "-c", RENDER_AFTER_MUJOCO, str(first), str(second)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["5", "11"]  # 1 period at 30 fps, 5 frames; at 10 fps: 10 intervals
    assert rendering.count_frames(first)[0] == 5 and rendering.count_frames(second)[0] == 11
    # the video carries the provenance as its comment
    import imageio_ffmpeg

    probe = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(first), "-f", "ffmetadata", "-"],
        capture_output=True,
        text=True,
    )
    comment = next(line for line in probe.stdout.splitlines() if line.startswith("comment="))
    assert "fig4_k2.yaml" in comment and '"backend": "analytic"' in comment and "provenance" in comment


#: Layers, lowest first: a module imports only from its own layer or lower ones.
LAYERS = [
    {
        "checks",
        "compat",
        "paths",
        "jit",
        "lie",
        "swimmer",
        "programs",
        "regime",
        "provenance",
        "trajectory",
        "__init__",
    },
    {"paper", "catalog", "resistance", "mobility", "walls"},
    {"fluids.base", "fluids.free_space", "fluids.plane_walls", "fluids.oseen"},
    {
        f"fluids.stokes.{name}"
        for name in (
            "discretization",
            "linalg",
            "rod_images",
            "rods",
            "solver",
            "images",
            "wall_rules",
            "own_table",
            "near_wall",
            "wall_entries",
        )
    },
    {"fluids.stokes.__init__", "fluids.wall_table", "fluids.disk_walls"},
    {"fluids.__init__", "fluid", "stokes", "stokes_walls", "wall_table"},
    {"analytic", "forces", "gaits", "maneuvers", "planner", "extrapolation", "brownian", "warm"},
    {"scene"},
    {
        "mj.native",
        "mj.plugin",
        "mj.units",
        "mj.names",
        "mj.frame",
        "mj.drag",
        "mj.regime",
        "mj.build",
        "mj.stepper",
        "mj.thermal",
        "mj.overdamped",
        "mj.accuracy",
        "mj.session",
    },
    {"mj.run", "mj.__init__"},
    {"scenario.errors", "scenario.overrides"},
    {"scenario.model", "scenario.reader"},  # Scenario.with_overrides reads its data again
    {"scenario.gallery", "scenario.__init__"},
    {"backends.base", "backends.analytic", "backends.mujoco", "backends.__init__"},
    {"runner", "replay", "optimizer"},
    {
        "viewing",
        "trajectory_plots",
        "overlays",
        "rendering",
        "fidelity",
        "fluids.fidelity",
        "plots",
        "flowfield",
        "frame_flow",
        "flowfield_plots",
        "tracers",
        "orbits",
        "sweeps.spec",
        "sweeps.store",
    },
    {
        "sweeps.execute",
        "sweeps.ensemble",
        "sweeps.__init__",
        "envs.task",
        "envs.core",
        "envs.vector",
        "envs.policy",
        "envs.__init__",
    },
    {"cli.common", "cli.signals"},
    {
        f"cli.{name}"
        for name in (
            "run",
            "render",
            "view",
            "plot",
            "flow",
            "orbit",
            "figures",
            "compare",
            "optimize",
            "sweep",
            "ensemble",
            "follow",
            "scale",
            "gallery",
            "demo",
        )
    },
    {"cli.__init__", "__main__"},
]


def _imports(path: Path, package: str) -> set[str]:
    """The dotted names a module imports from the package (package: "" at the top, "mj." or
    "fluids.stokes." in a subpackage), resolved from their relative level."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.ImportFrom) or node.level == 0:
            continue
        parts = package.rstrip(".").split(".") if package else []
        base = ".".join(parts[: len(parts) - (node.level - 1)])
        names = [node.module] if node.module else [alias.name for alias in node.names]
        out.update(f"{base}.{name}" if base else name for name in names)
    return {name for name in out if not name.endswith("__version__")}


def _modules() -> dict[str, Path]:
    out = {p.stem: p for p in PACKAGE.glob("*.py")}
    out.update({f"mj.{p.stem}": p for p in (PACKAGE / "mj").glob("*.py")})
    out["mj.native"] = PACKAGE / "mj" / "native" / "__init__.py"
    out.update({f"envs.{p.stem}": p for p in (PACKAGE / "envs").glob("*.py")})
    for sub in ("backends", "cli", "scenario", "fluids", "fluids/stokes", "sweeps"):
        out.update({f"{sub.replace('/', '.')}.{p.stem}": p for p in (PACKAGE / sub).glob("*.py")})
    return out


def test_no_module_imports_from_a_higher_layer():
    """scenario -> runner -> backend -> trajectory: no backend imports the scenario reader or the runner."""
    layer = {name: k for k, names in enumerate(LAYERS) for name in names}
    modules = _modules()
    assert set(modules) == set(layer), f"put new modules in a layer: {set(modules) ^ set(layer)}"
    packages = {name.rsplit(".", 1)[0] for name in modules if name.endswith(".__init__")}
    for name, path in modules.items():
        package = name.rsplit(".", 1)[0] + "." if "." in name else ""
        for dotted in _imports(path, package):
            parts = dotted.split(".")
            # the longest prefix that is a module, or a subpackage (whose __init__ it imports)
            for k in range(len(parts), 0, -1):
                prefix = ".".join(parts[:k])
                if prefix in packages:
                    imported = f"{prefix}.__init__"
                    break
                if prefix in modules:
                    imported = prefix
                    break
            else:
                raise AssertionError(f"{name} imports {dotted}, which is not a module of the package")
            assert layer[imported] <= layer[name], f"{name} (layer {layer[name]}) imports {imported}"


def test_stream_gives_the_run_in_pieces():
    """Analytic: to round-off (the pose carried from piece to piece); MuJoCo, one run: exactly."""
    from quadroar_mj import runner

    scn = qm.load("fig5a", overrides={"duration.periods": 40})
    whole = qm.run(scn)
    pieces = list(runner.stream(scn, every=150))
    assert len(pieces) == math.ceil((whole.t.size - 1) / 150)
    assert all(a.t[-1] == b.t[0] for a, b in zip(pieces[:-1], pieces[1:], strict=True))
    joined = np.concatenate([pieces[0].position] + [p.position[1:] for p in pieces[1:]])
    np.testing.assert_allclose(joined, whole.position, rtol=0, atol=1e-9 * np.ptp(whole.position))
    walled = qm.load("wall_45", overrides={"duration.periods": 4})  # walls: no extrapolation by default
    whole = qm.run(walled, backend="mujoco")
    pieces = list(runner.stream(walled, backend="mujoco", every=5))
    assert len(pieces) > 2
    joined = np.concatenate([pieces[0].position] + [p.position[1:] for p in pieces[1:]])
    np.testing.assert_array_equal(joined, whole.position)
    for key in ("disk_force", "disk_torque"):  # each piece carries the disks' loads, the run's own, to
        # round-off (disk_walls' kernels reassociate their sums, which may round differently per array)
        loads = np.concatenate([pieces[0].extra[key]] + [p.extra[key][1:] for p in pieces[1:]])
        scale = np.abs(whole.extra[key]).max()
        assert scale > 0
        np.testing.assert_allclose(loads, whole.extra[key], rtol=0, atol=1e-12 * scale)
    with pytest.raises(qm.ScenarioError, match="mujoco.extrapolate"):
        next(runner.stream(scn, backend="mujoco"))


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
def test_a_session_advanced_piece_by_piece_is_the_run(backend):
    """runner.session (what the environments step): pieces advanced from the session's own state give the
    runner's one run of the same program to round-off (analytic: the pose carried from piece to piece;
    MuJoCo: the same steps from the same states, the controls of each piece computed on their own)."""
    from quadroar_mj import runner

    scn = qm.load(
        "fig4_k2",
        overrides={
            "duration.periods": 2,
            "output.samples_per_period": 8,
            "mujoco.extrapolate": False,
            "mujoco.tolerance": 0,
            "mujoco.steps_per_period": 32,
        },
    )
    t = scn.sample_times()
    whole = runner.run(scn, backend)
    session = runner.session(backend, scn.swimmer, "free_space", None, piece=t[1] - t[0], steps=4)
    try:
        shape0, _ = scn.program.shape(t[:1])
        session.reset(scn.position, scn.quaternion, shape0[0])
        for k, (t0, t1) in enumerate(zip(t[:-1], t[1:], strict=True)):
            x, q, shape, contact = session.advance(scn.program, t0, t1)
            assert not contact
            np.testing.assert_allclose(x, whole.position[k + 1], rtol=0, atol=1e-12)
            np.testing.assert_allclose(q, whole.quaternion[k + 1], rtol=0, atol=1e-12)
            np.testing.assert_allclose(shape, whole.shape[k + 1], rtol=0, atol=1e-9)
    finally:
        session.close()


@pytest.mark.parametrize(
    "old, name, new",
    [
        ("quadroar_mj.resistance", "interacting_resistance", "quadroar_mj.mobility"),
        ("quadroar_mj.resistance", "COUPLED_SIG", "quadroar_mj.jit"),
        ("quadroar_mj.walls", "wall_factors", "quadroar_mj.fluids.plane_walls"),
        ("quadroar_mj.maneuvers", "build", "quadroar_mj.planner"),
        ("quadroar_mj.mj.run", "simulate", "quadroar_mj.backends.mujoco"),
    ],
)
def test_names_that_moved_still_resolve_for_one_release(old, name, new):
    """The old homes keep the names that moved for one release, with a warning that says where they are."""
    import importlib

    with pytest.warns(DeprecationWarning, match=f"moved to {new}"):
        value = getattr(importlib.import_module(old), name)
    assert value is getattr(importlib.import_module(new), name)
    assert not hasattr(importlib.import_module(old), "no_such_name")  # anything else: AttributeError


def test_old_module_paths_are_the_new_modules():
    import quadroar_mj.fidelity
    import quadroar_mj.fluid
    from quadroar_mj import fluids, stokes, stokes_walls
    from quadroar_mj.fluids import fidelity
    from quadroar_mj.fluids.stokes import near_wall, solver

    assert quadroar_mj.fluid is fluids and quadroar_mj.fidelity is fidelity
    assert stokes.Solver is solver.Solver and stokes_walls.WallSolver is near_wall.WallSolver


def test_a_direction_of_any_finite_size_is_a_direction():
    """Issue 30, defect 4: a huge heading overflowed the norm (a numpy warning line, then 'expected a
    non-zero direction'); every finite non-zero vector is a direction, made unit without overflow."""
    from quadroar_mj import checks

    for v, unit in (([1e308, 1e308, 1e308], [3**-0.5] * 3), ([1e-200, 0, 0], [1, 0, 0]), ([3, 4, 0], [0.6, 0.8, 0])):
        np.testing.assert_allclose(checks.direction("heading", v), unit, rtol=1e-15)
    with pytest.raises(ParameterError, match="heading: expected a non-zero direction"):
        checks.direction("heading", [0.0, 0.0, 0.0])


def test_the_step_guard_counts_what_a_step_costs():
    """Issue 30, defect 11: analytic.steps_per_period 10^6 beside a wall with stokes passed the guard (the
    step count alone) and ran for hours; the guard counts each step at its fluid model's cost (the
    Runge-Kutta path near walls, a Stokes solve: FluidModel.analytic_cost), in paper-model steps."""
    from quadroar_mj import fluids, runner

    free = qm.load("fig4_k2", overrides={"analytic.steps_per_period": 10**6, "duration.periods": 50})
    runner.check_size(free, "analytic")  # 5e7 paper steps: allowed
    near = qm.load("wall_stokes", overrides={"analytic.steps_per_period": 10**6})
    cost = fluids.MODELS["stokes"].analytic_cost[1]
    assert runner.get_backend("analytic").steps(near)[1] == near.periods * 10**6 * cost
    with pytest.raises(qm.ScenarioError, match=r"analytic.steps_per_period: .* solver steps .*paper model's cost"):
        runner.check_size(near, "analytic")
    for name, cls in fluids.MODELS.items():  # every model says what its steps cost, free and near walls
        assert all(c >= 1.0 for c in cls.analytic_cost), name
