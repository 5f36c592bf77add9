"""Pulsed maneuvers (paper section III): the signals, each maneuver per cycle against its closed form in
both backends, motion-free re-orientations, path following, and the scenario gallery."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from quadroar_mj import analytic, cli, lie, paper, planner, scenario
from quadroar_mj import maneuvers as M
from quadroar_mj.mj import run as mb
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer

ROOT = Path(__file__).resolve().parent.parent
PAPER = Swimmer()
GEOMETRIES = [PAPER, Swimmer(a=0.7, b=4.0, l=6.0)]


def test_signals_flip_as_the_paper_defines():
    S = M.BodySignal(0.0, 1.5, 3.0)
    assert S.duration == pytest.approx(2.0)
    assert S.flipped() == M.BodySignal(3.0, -1.5, 0.0)
    with pytest.raises(ValueError):
        M.BodySignal(0.0, -1.0, 2.0)
    D = M.DiskSignal((0.0, 0.0, math.pi / 2, math.pi / 2), (1.0, 1.0, -1.0, -1.0), (math.pi / 2, math.pi / 2, 0, 0))
    assert D.duration == pytest.approx(math.pi / 2)
    flipped = D.flipped()
    assert flipped.theta_i == D.theta_f and flipped.theta_f == D.theta_i
    assert flipped.nu == (-1.0, -1.0, 1.0, 1.0)


def test_reorientation_turns_the_way_that_keeps_the_rates_summing_to_zero():
    # D1+ of the paper lists disk 4 going from pi/2 to 0; parked at -pi/2 (D0), it must go to -pi.
    sig = M.reorientation(np.array([0, 0, math.pi / 2, -math.pi / 2]), np.array([math.pi / 2, math.pi / 2, 0, 0]), 1.0)
    np.testing.assert_allclose(sig.theta_f, [math.pi / 2, math.pi / 2, 0, -math.pi])
    assert sum(sig.nu) == pytest.approx(0, abs=1e-15)
    with pytest.raises(ValueError, match="sum"):
        M.reorientation(np.zeros(4), np.array([0.3, 0, 0, 0]), 1.0)


def test_reorientation_picks_what_a_plain_search_over_every_choice_picks():
    """reorientation looks at all 625 choices of end angles at once; a plain loop over them, keeping the
    first of the smallest (largest change, total change, minus the front disks' change), must pick the same
    end angles, on angles that are multiples of pi/4 (the planner's) and on random ones."""
    import itertools

    def plain(theta, target):
        raw = target - theta
        for base in (raw, raw - math.pi * np.round(raw / math.pi)):
            best = None
            for ks in itertools.product(range(-2, 3), repeat=4):
                delta = base + math.pi * np.asarray(ks)
                if abs(delta.sum()) > 1e-9:
                    continue
                key = (round(np.abs(delta).max(), 12), round(np.abs(delta).sum(), 12), -(delta[0] + delta[1]))
                if best is None or key < best[0]:
                    best = (key, delta)
            if best is not None:
                return theta + best[1]
        return None

    rng = np.random.default_rng(7)
    for trial in range(300):
        if trial % 2:
            theta, target = (math.pi / 4 * rng.integers(-8, 9, 4).astype(float) for _ in range(2))
            theta[3], target[3] = -theta[:3].sum(), math.pi * rng.integers(-2, 3) - target[:3].sum()
        else:
            theta, target = rng.normal(size=4), rng.normal(size=4)
            theta[3], target[3] = -theta[:3].sum(), -target[:3].sum()
        assert M.reorientation(theta, target, 1.0).theta_f == tuple(plain(theta, target))


def per_cycle(sw, name, stroke, theta0=None, reverse=False, backend="analytic"):
    plan = planner.Planner(sw, nu_s=1.0, nu_disk=1.0)
    plan.cycle(name, stroke, theta0=theta0, reverse=reverse)
    plan.cycle(name, stroke, theta0=theta0, reverse=reverse)
    prog = plan.program()
    t = analytic.sample_times(prog, time=prog.times[-1], samples_per_period=8)
    if backend == "analytic":
        traj = analytic.integrate(sw, prog, t)
    else:
        traj = mb.integrate(sw, prog, t)
    # the second cycle starts where the first one ends (the first one also parks the disks)
    first_end = [p for p in prog.phases if p.kind == "D-"][0].t1
    i = int(np.argmin(np.abs(t - first_end)))
    return prog, t, traj, i


closed_form = paper.cycle_displacement


CASES = [
    ("direct", None),
    ("transverse", 0.9553166181245093),
    ("transverse", 0.4),
    ("yaw", None),
    ("roll", 0.6),
    ("roll", 1.1),
]


@pytest.mark.parametrize("sw", GEOMETRIES, ids=["paper", "other"])
@pytest.mark.parametrize("name, theta0", CASES)
def test_each_maneuver_per_cycle_in_the_analytic_backend(sw, name, theta0):
    stroke = 2.0
    prog, t, traj, i = per_cycle(sw, name, stroke, theta0)
    expected = closed_form(sw, name, stroke, theta0)
    if name in ("direct", "transverse"):
        axis = 0 if name == "direct" else 2
        step = traj.position[-1] - traj.position[i]
        assert step[axis] == pytest.approx(expected, rel=1e-9)
        assert np.abs(np.delete(step, axis)).max() < 1e-9 * expected
        assert lie.rotation_angle(traj.quaternion, [1, 0, 0, 0]).max() < 1e-12  # no rotation in translations
    else:
        axis = 0 if name == "roll" else 2
        turn = lie.quat_multiply(lie.quat_conj(traj.quaternion[i]), traj.quaternion[-1])
        angle = 2 * math.atan2(turn[1 + axis], turn[0])
        assert angle == pytest.approx(expected, rel=1e-9)
        assert np.abs(np.delete(turn[1:], axis)).max() < 1e-12
        assert np.abs(traj.position).max() < 1e-12  # no translation in rotations


@pytest.mark.parametrize("name, theta0", CASES[::2] + [("yaw", None), ("roll", 0.6)])
def test_reverse_goes_the_other_way(name, theta0):
    _, _, fwd, _ = per_cycle(PAPER, name, 1.5, theta0)
    _, _, back, _ = per_cycle(PAPER, name, 1.5, theta0, reverse=True)
    np.testing.assert_allclose(back.position[-1], -fwd.position[-1], atol=1e-10)
    assert lie.rotation_angle(back.quaternion[-1], lie.quat_conj(fwd.quaternion[-1])) < 1e-10


@pytest.mark.parametrize("name, theta0", CASES[::2] + [("roll", 0.6)])
def test_each_maneuver_per_cycle_in_mujoco(name, theta0):
    stroke = 2.0
    prog, t, traj, i = per_cycle(PAPER, name, stroke, theta0, backend="mujoco")
    expected = closed_form(PAPER, name, stroke, theta0)
    if name in ("direct", "transverse"):
        axis = 0 if name == "direct" else 2
        step = traj.position[-1] - traj.position[i]
        assert step[axis] == pytest.approx(expected, rel=0.01)
        assert lie.rotation_angle(traj.quaternion, [1, 0, 0, 0]).max() < 0.01 * expected / PAPER.length_scale
    else:
        axis = 0 if name == "roll" else 2
        turn = lie.quat_multiply(lie.quat_conj(traj.quaternion[i]), traj.quaternion[-1])
        assert 2 * math.atan2(turn[1 + axis], turn[0]) == pytest.approx(expected, rel=0.01)
        assert np.abs(traj.position).max() < 0.01 * expected * PAPER.length_scale


def pitch_per_half_turn(sw):
    """-integral over a half turn of 4a^2 / (4a^2 + l^2 (5 + cos 2 th)) = -4a^2 pi / sqrt(A^2 - B^2)."""
    A, B = 4 * sw.a**2 + 5 * sw.l**2, sw.l**2
    return -4 * sw.a**2 * math.pi / math.sqrt(A**2 - B**2)


@pytest.mark.parametrize("sw", GEOMETRIES, ids=["paper", "other"])
@pytest.mark.parametrize("revolutions", [0.5, 1.0, -0.5])
def test_pitch_per_revolution(sw, revolutions):
    prog = planner.build(sw, [{"maneuver": "pitch", "revolutions": revolutions}], nu_s=1.0, nu_disk=0.8)
    t = analytic.sample_times(prog, time=prog.times[-1], samples_per_period=8)
    for backend, rel in (("analytic", 1e-9), ("mujoco", 0.01)):
        traj = analytic.integrate(sw, prog, t) if backend == "analytic" else mb.integrate(sw, prog, t)
        q = traj.quaternion[-1]
        angle = 2 * math.atan2(q[2], q[0])
        assert angle == pytest.approx(2 * revolutions * pitch_per_half_turn(sw), rel=rel), backend
        assert abs(q[1]) + abs(q[3]) < rel * abs(angle)
        assert np.abs(traj.position).max() < rel * abs(angle) * sw.length_scale


def test_reorientations_make_no_rigid_body_motion():
    steps = yaml.safe_load((ROOT / "scenarios" / "tour.yaml").read_text())["program"]["steps"]
    prog = planner.build(PAPER, steps, nu_s=1.0, nu_disk=1.0)
    disk_phases = [p for p in prog.phases if p.kind in ("park", "D+", "D-")]
    assert len(disk_phases) > 20
    t = analytic.sample_times(prog, time=prog.times[-1], samples_per_period=8)
    traj = analytic.integrate(PAPER, prog, t)
    for p in disk_phases:
        assert sum(np.subtract(p.shape1, p.shape0)[1:]) == pytest.approx(0, abs=1e-12)
        inside = (t >= p.t0) & (t <= p.t1)
        assert inside.sum() >= 2
        x, q = traj.position[inside], traj.quaternion[inside]
        assert np.abs(x - x[0]).max() < 1e-12 * PAPER.length_scale
        assert lie.rotation_angle(q, q[0]).max() < 1e-12


def test_samples_fall_on_every_phase_boundary():
    steps = [{"maneuver": "yaw", "cycles": 1, "stroke": 1.3}, {"maneuver": "pitch", "revolutions": 0.25}]
    prog = planner.build(PAPER, steps, nu_s=0.7, nu_disk=1.3)
    t = analytic.sample_times(prog, time=prog.times[-1], samples_per_period=3)
    for p in prog.phases:
        assert np.min(np.abs(t - p.t1)) < 1e-9 * prog.period
    assert np.all(np.diff(t) > 0)


def random_waypoints(seed, n=5):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-8, 8, size=(n, 3))).tolist()


@pytest.mark.parametrize("seed", [0, 1])
def test_path_following_reaches_random_waypoints_in_both_backends(seed):
    points = random_waypoints(seed)
    prog = planner.build(PAPER, [{"waypoints": points, "tolerance": 0.5, "heading": [0, 0, 1]}], nu_s=1.0, nu_disk=1.0)
    assert len(prog.waypoints) == 5
    t = analytic.sample_times(prog, time=prog.times[-1], samples_per_period=4)
    for backend in ("analytic", "mujoco"):
        traj = analytic.integrate(PAPER, prog, t) if backend == "analytic" else mb.integrate(PAPER, prog, t)
        report = planner.waypoint_errors(prog, t, traj.position)
        assert np.all(report["waypoint_error"] <= 0.5), (backend, report["waypoint_error"])
        if backend == "analytic":
            assert report["waypoint_error"].max() < 1e-5
            heading = lie.quat_to_matrix(traj.quaternion[-1])[:, 0]
            np.testing.assert_allclose(heading, [0, 0, 1], atol=1e-6)


def test_planner_never_side_slips():
    """Every stroke is a direct one along x1 or a pure turn: V2 never appears."""
    prog = planner.build(PAPER, [{"waypoints": [[0, 6, 0]], "tolerance": 0.5}], nu_s=1.0, nu_disk=1.0)
    kinds = {p.label.split(": ")[-1] for p in prog.phases}
    assert kinds <= {"roll", "yaw", "direct"} and "yaw" in kinds and "direct" in kinds


MANEUVER_BASE = {
    "program": {
        "kind": "maneuvers",
        "nu_s": 1.0,
        "nu_disk": 1.0,
        "steps": [{"maneuver": "direct", "cycles": 1, "stroke": 1.0}],
    },
}


@pytest.mark.parametrize(
    "steps, key",
    [
        ([{"maneuver": "wiggle", "cycles": 1, "stroke": 1.0}], "program.steps[0].maneuver"),
        ([{"maneuver": "direct", "cycles": 0, "stroke": 1.0}], "program.steps[0].cycles"),
        ([{"maneuver": "direct", "cycles": 1}], "program.steps[0].stroke"),
        (
            [{"maneuver": "direct", "cycles": 1, "stroke": 1.0}, {"maneuver": "yaw", "cycles": 1, "stroke": 50.0}],
            "program.steps[1].stroke",
        ),
        ([{"maneuver": "pitch", "revolutions": 0.3}], "program.steps[0].revolutions"),
        ([{"maneuver": "direct", "cycles": 1, "stroke": 1.0, "theta0": 0.3}], "program.steps[0].theta0"),
        ([{"waypoints": [[1, 2]], "tolerance": 0.5}], "program.steps[0].waypoints[0]"),
        ([{"waypoints": [[1, 2, 3]], "tolerance": -1}], "program.steps[0].tolerance"),
        ([{"waypoints": [[1, 2, 3]], "heading": [0, 0, 0]}], "program.steps[0].heading"),
        ([{"cycles": 1}], "program.steps[0]"),
        ([], "program.steps"),
    ],
)
def test_bad_maneuver_steps_name_the_key(tmp_path, capsys, steps, key):
    data = yaml.safe_load(yaml.safe_dump(MANEUVER_BASE))
    data["program"]["steps"] = steps
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(data))
    code = cli.main(["run", str(path), "--out", str(tmp_path / "o.npz")])
    err = capsys.readouterr().err
    assert code == 2 and f"{key}:" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "o.npz").exists()


def test_maneuver_duration_is_optional_and_cuts_or_pads(tmp_path):
    data = yaml.safe_load(yaml.safe_dump(MANEUVER_BASE))
    natural = scenario.from_dict(data)
    end = natural.program.times[-1]
    assert natural.sample_times()[-1] == pytest.approx(end)
    data["duration"] = {"time": 2 * end}
    padded = scenario.from_dict(data)
    traj = analytic.integrate(PAPER, padded.program, padded.sample_times())
    assert traj.t[-1] == pytest.approx(2 * end)
    held = traj.t >= end
    assert np.abs(traj.position[held] - traj.position[held][0]).max() < 1e-12


def test_continuous_k_form():
    data = {
        "program": {"kind": "continuous", "omega": 2.0, "s0": 1.0, "k": 2, "dnu": [0, 0.01, 0, -0.02]},
        "duration": {"periods": 1},
    }
    prog = scenario.from_dict(data).program
    assert isinstance(prog, Continuous)
    np.testing.assert_allclose(prog.nu, [1.0, 1.01, -1.0, -1.02])
    with pytest.raises(scenario.ScenarioError, match="program.nu"):
        scenario.from_dict({**data, "program": {**data["program"], "nu": [1, 1, -1, -1]}})


GALLERY = sorted((ROOT / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("path", GALLERY, ids=lambda p: p.stem)
def test_every_gallery_file_runs_in_both_backends(path, tmp_path, capsys):
    data = yaml.safe_load(path.read_text())
    scn = scenario.from_dict(data, str(path))
    # short runs, before any wall is reached (the analytic solver has no contact): two body-link periods
    # of a continuous program, the first few phases of a pulsed one
    if data["program"]["kind"] in ("continuous", "hold"):
        data["duration"] = {"periods": 2}
    else:
        data["duration"] = {
            "time": float(min(scn.program.times[-1], scn.program.phases[min(6, len(scn.program.phases) - 1)].t1))
        }
    if scn.has_walls:  # no contact in so short a run: smooth motion, extrapolated as in free space
        data["mujoco"] = {**data.get("mujoco", {}), "extrapolate": True}
    short = tmp_path / path.name
    short.write_text(yaml.safe_dump(data))
    results = {}
    for backend in ("analytic", "mujoco"):
        out = tmp_path / f"{backend}.npz"
        code = cli.main(["run", str(short), "--backend", backend, "--out", str(out), "-q"])
        err = capsys.readouterr().err
        assert code == 0, err
        with np.load(out) as z:
            assert np.isfinite(z["position"]).all() and np.isfinite(z["quaternion"]).all()
            results[backend] = z["position"].copy()
    if "analytic" in results and "thermal" not in data:  # thermal noise: each backend's own realisation
        size = max(np.ptp(results["analytic"], axis=0).max(), PAPER.a)
        assert np.abs(results["mujoco"] - results["analytic"]).max() < 0.02 * size


def test_the_catalog_is_the_one_description_of_a_maneuver():
    """Every reader of a maneuver takes it from catalog.MANEUVERS: the paper's rate table, the step keys,
    the environments' primitives, the fidelity study's quantities."""
    from quadroar_mj import catalog, fidelity
    from quadroar_mj.envs import core

    sw = Swimmer()
    assert list(paper.rates(sw, 1.0)) == [m.rate for m in catalog.MANEUVERS.values()]
    assert set(M.STEP_KEYS) == {*catalog.MANEUVERS, "waypoints"}
    assert core.PRIMITIVES == tuple(catalog.MANEUVERS) == M.MANEUVERS
    assert fidelity.QUANTITIES[:-1] == tuple(catalog.MANEUVERS)
    assert [name for name, m in catalog.MANEUVERS.items() if m.tunable] == ["transverse", "roll"]
    assert catalog.MANEUVERS["roll"].theta0(sw) == paper.roll_optimum(sw)
    assert catalog.MANEUVERS["transverse"].theta0(sw, 0.3) == 0.3 and catalog.MANEUVERS["yaw"].theta0(sw) is None


@pytest.mark.parametrize("name", ["direct", "transverse", "yaw", "roll"])
def test_a_stroke_at_a_maneuvers_configuration_drives_its_axis(name):
    """The catalog's axis is what the twist kernel says a stroke at configuration A drives: the largest
    component of the twist, the others zero (the configurations' symmetry)."""
    from quadroar_mj import catalog, resistance

    sw = Swimmer()
    maneuver = catalog.MANEUVERS[name]
    A, B = maneuver.configurations(maneuver.theta0(sw))
    for config, sign in ((A, 1.0), (B, -1.0)):
        shape = np.concatenate([[1.0], config])[None]
        rates = np.array([[sign, 0, 0, 0, 0]])
        twist = resistance.body_twist(sw, shape, rates)[0]
        assert abs(twist[maneuver.axis]) > 1e-3
        others = np.delete(twist, maneuver.axis)
        assert np.abs(others).max() <= 1e-12 * abs(twist[maneuver.axis]), (name, twist)
    with pytest.raises(ValueError, match="not a stroked maneuver"):
        catalog.MANEUVERS["pitch"].configurations()
    with pytest.raises(ValueError, match="theta0"):
        catalog.MANEUVERS["roll"].configurations()


def test_a_stroke_too_short_to_plan_keeps_the_shape_continuous():
    """Found in this release: sixteen waypoints on a grid 40 apart made the planner cut a remaining stroke
    of 7e-12, whose S+ phase it skipped (too short to plan) while the S- phase after it started from the
    stroke, a PlanError ("the body link is at s = 0.0, the signal starts at 6.7e-12"). A skipped phase now
    leaves the shape where it ends, and the plan reaches every waypoint."""
    points = [[40 * (i % 3 - 1), 40 * ((i // 3) % 3 - 1), 40 * ((i // 9) % 3 - 1)] for i in range(16)]
    sw = Swimmer()
    prog = planner.build(sw, [{"waypoints": points, "tolerance": 0.5}], nu_s=1.0, nu_disk=1.0)
    t = analytic.sample_times(prog, time=prog.times[-1], samples_per_period=1)
    traj = analytic.integrate(sw, prog, t)
    report = planner.waypoint_errors(prog, t, traj.position)
    assert report["waypoint_error"].max() <= 0.5, report["waypoint_error"]
