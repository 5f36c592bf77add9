"""Disks that feel each other's flow: the Oseen model (fluid.Oseen) and the coupled paths it runs on, in
the analytic solver (the full 24x24 resistance in the one 6x6 system) and in MuJoCo (the Python callback)."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from quadroar_mj import analytic, lie, resistance, scenario
from quadroar_mj.fluid import FluidModel, FreeSpace, Oseen
from quadroar_mj.mj import run as mb
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer

ROOT = Path(__file__).resolve().parent.parent


class BlockDiagonal(FluidModel):
    """Free space, handed over as one coupled (6N, 6N) matrix with zero coupling."""

    name = "block_diagonal"
    coupled = True

    def __init__(self, mu):
        self.free = FreeSpace(mu)

    def resistance(self, centres, frames, radii):
        blocks = self.free.resistance(centres, frames, radii)
        n = blocks.shape[0]
        R = np.zeros((6 * n, 6 * n))
        for i in range(n):
            R[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = blocks[i]
        return R


def disks_of(sw, shape, rpy=(0.3, -0.2, 0.9), x=(1.0, 2.0, -3.0)):
    q = lie.rpy_to_quat(np.asarray(rpy))
    Q = lie.quat_to_matrix(q)
    body = np.array([np.eye(3)] * 4)
    for n in range(4):
        resistance.disk_frame(shape[1 + n], body[n])
    return np.asarray(x) + sw.disk_positions(shape[0]) @ Q.T, Q @ body, np.full(4, sw.a)


def test_far_apart_it_is_free_space():
    sw = Swimmer(a=1.0, b=1e6, l=1e6)
    centres, frames, radii = disks_of(sw, np.array([0.5, 0.3, -0.2, 1.0, 2.0]))
    R = Oseen(1.3).resistance(centres, frames, radii)
    free = FreeSpace(1.3).resistance(centres, frames, radii)
    for n in range(4):
        block = R[6 * n : 6 * n + 6, 6 * n : 6 * n + 6]
        assert np.abs(block - free[n]).max() < 1e-6 * np.abs(free[n]).max()
    off = R.copy()
    for n in range(4):
        off[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] = 0
    assert np.abs(off).max() < 1e-5 * np.abs(R).max()


@settings(max_examples=40, deadline=None)
@given(
    s=st.floats(-2.0, 5.0),
    thetas=st.lists(st.floats(-np.pi, np.pi), min_size=4, max_size=4),
    rpy=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
)
def test_it_is_symmetric_positive_definite_and_frame_indifferent(s, thetas, rpy):
    """At the paper's geometry (b/a = l/a = 5) for any shape; turning the whole swimmer turns R with it,
    so the twist depends on the shape only."""
    sw = Swimmer()
    shape = np.array([s, *thetas])
    centres, frames, radii = disks_of(sw, shape, rpy=rpy)
    R = Oseen(1.0).resistance(centres, frames, radii)
    np.testing.assert_allclose(R, R.T, atol=1e-13 * np.abs(R).max())
    assert np.linalg.eigvalsh(R).min() > 0
    c0, f0, _ = disks_of(sw, shape, rpy=(0, 0, 0), x=(0, 0, 0))
    R0 = Oseen(1.0).resistance(c0, f0, radii)
    Q = lie.quat_to_matrix(lie.rpy_to_quat(np.asarray(rpy)))
    T = np.kron(np.eye(8), Q)  # diag(Q, Q, ...) over the 8 three-vectors
    np.testing.assert_allclose(T.T @ R @ T, R0, atol=1e-12 * np.abs(R0).max())


@pytest.mark.parametrize("name", ["direct", "yaw", "fig5a"])
def test_the_coupled_path_without_coupling_is_the_block_path(name):
    scn = scenario.load(ROOT / "scenarios" / f"{name}.yaml")
    t = analytic.sample_times(scn.program, periods=6, samples_per_period=8)
    kw = {"position": scn.position, "quaternion": scn.quaternion}
    blocks = analytic.integrate(scn.swimmer, scn.program, t, fluid=FreeSpace(scn.swimmer.mu), **kw)
    coupled = analytic.integrate(scn.swimmer, scn.program, t, fluid=BlockDiagonal(scn.swimmer.mu), **kw)
    np.testing.assert_allclose(coupled.position, blocks.position, atol=1e-12)
    mj_blocks = mb.integrate(scn.swimmer, scn.program, t, fluid=FreeSpace(scn.swimmer.mu), drag="callback", **kw)
    mj_coupled = mb.integrate(scn.swimmer, scn.program, t, fluid=BlockDiagonal(scn.swimmer.mu), drag="callback", **kw)
    np.testing.assert_allclose(mj_coupled.position, mj_blocks.position, atol=1e-9)


@pytest.mark.parametrize("name", ["direct", "fig5a"])
def test_mujoco_agrees_with_the_analytic_solver_with_interactions(name):
    """Both backends with the same coupled model: within 1 % of the path's size over 10 periods
    (measured 0.35 % and 0.24 %, the free-space level)."""
    scn = scenario.load(ROOT / "scenarios" / f"{name}.yaml")
    t = analytic.sample_times(scn.program, periods=10, samples_per_period=8)
    kw = {"position": scn.position, "quaternion": scn.quaternion}
    fluid = Oseen(scn.swimmer.mu)
    an = analytic.integrate(scn.swimmer, scn.program, t, fluid=fluid, **kw)
    mj = mb.integrate(scn.swimmer, scn.program, t, fluid=fluid, drag="callback", **kw)
    size = max(np.ptp(an.position, axis=0).max(), scn.swimmer.a)
    assert np.abs(mj.position - an.position).max() < 0.01 * size
    assert lie.rotation_angle(mj.quaternion, an.quaternion).max() < 0.01


def stroke_gain(sw, maneuver):
    """Displacement per cycle with interactions over that without, for a direct or transverse stroke."""
    data = {
        "geometry": {"a": sw.a, "b": sw.b, "l": sw.l},
        "program": {
            "kind": "maneuvers",
            "nu_s": 1.0,
            "nu_disk": 1.0,
            "steps": [{"maneuver": maneuver, "cycles": 1, "stroke": 2.0}],
        },
    }
    scn = scenario.from_dict(data)
    t = scn.sample_times()
    free = analytic.integrate(sw, scn.program, t)
    oseen = analytic.integrate(sw, scn.program, t, fluid=Oseen(sw.mu))
    return np.linalg.norm(oseen.position[-1]) / np.linalg.norm(free.position[-1])


@pytest.mark.parametrize("maneuver", ["direct", "transverse"])
def test_interactions_are_worth_about_ten_percent_at_the_papers_spacing_and_vanish_far_apart(maneuver):
    near = stroke_gain(Swimmer(), maneuver)  # b/a = l/a = 5
    far = stroke_gain(Swimmer(a=1.0, b=50.0, l=50.0), maneuver)
    assert 1.05 < near < 1.15
    assert abs(far - 1.0) < 0.15 * (near - 1.0)  # the interactions fall off like a / distance


def test_interactions_change_the_continuous_orbit():
    sw = Swimmer()
    prog = Continuous(omega=1.0, s0=2 * sw.l / 3, nu=(0.5, 0.5, -0.49825, -0.49825))
    t = analytic.sample_times(prog, periods=4, samples_per_period=8)
    free = analytic.integrate(sw, prog, t)
    oseen = analytic.integrate(sw, prog, t, fluid=Oseen(sw.mu))
    gain = np.linalg.norm(oseen.position[-1]) / np.linalg.norm(free.position[-1])
    assert 1.03 < gain < 1.15


def test_scenarios_with_interactions(tmp_path):
    data = yaml.safe_load((ROOT / "scenarios" / "fig5a_oseen.yaml").read_text())
    scn = scenario.from_dict(data)
    assert scn.fluid_model == "oseen" and mb.settings_from(scn)[1] == "native"
    assert mb.settings_from(scenario.from_dict({**data, "mujoco": {"drag": "callback"}}))[1] == "callback"
    with pytest.raises(scenario.ScenarioError, match="mujoco.drag"):
        mb.settings_from(scenario.from_dict({**data, "mujoco": {"drag": "actuators"}}))
    with pytest.raises(scenario.ScenarioError, match="fluid.model"):
        scenario.from_dict({**data, "scene": "wall"})
