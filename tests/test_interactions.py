"""Disks that feel each other's flow: the Oseen model (fluid.Oseen) and the coupled paths it runs on, in
the analytic solver (the full 24x24 resistance in the one 6x6 system) and in MuJoCo (the Python callback)."""

import ctypes
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from quadroar_mj import analytic, lie, mobility, resistance, scenario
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
    assert scn.fluid_model == "oseen" and scn.mujoco.drag == "plugin"
    assert scenario.from_dict({**data, "mujoco": {"drag": "callback"}}).mujoco.drag == "callback"
    with pytest.raises(scenario.ScenarioError, match="mujoco.drag"):
        scenario.from_dict({**data, "mujoco": {"drag": "actuators"}})
    with pytest.raises(scenario.ScenarioError, match="fluid.model"):
        scenario.from_dict({**data, "scene": "wall"})


# --- the linear algebra the coupled models share (mobility.interacting_resistance) ---------------------
def random_spd(rng, n, floor=1e-2):
    M = rng.normal(size=(n, n))
    return M @ M.T + floor * np.eye(n)


def grand_mobility(own, T):
    """The mobility interacting_resistance inverts, written out: own^-1 on the diagonal, T's off-diagonal
    3x3 blocks between the translations."""
    n = len(own)
    M = np.zeros((6 * n, 6 * n))
    for m in range(n):
        M[6 * m : 6 * m + 6, 6 * m : 6 * m + 6] = np.linalg.inv(own[m])
        for q in range(n):
            if q != m:
                M[6 * m : 6 * m + 3, 6 * q : 6 * q + 3] = T[3 * m : 3 * m + 3, 3 * q : 3 * q + 3]
    return M


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 6), seed=st.integers(0, 2**32 - 1))
def test_the_block_sweep_inverts_positive_definite_matrices_and_rejects_the_others(n, seed):
    """spd_inverse3 against numpy on random positive definite matrices (condition numbers up to about
    1e5), exactly symmetric; a matrix pushed just past indefinite is refused, with out untouched."""
    rng = np.random.default_rng(seed)
    A = random_spd(rng, 3 * n)
    out = np.empty_like(A)
    assert mobility.spd_inverse3(A.copy(), out)
    exact = np.linalg.inv(A)
    assert np.abs(out - exact).max() < 1e-9 * np.abs(exact).max()
    assert np.array_equal(out, out.T)
    bad = A - (np.linalg.eigvalsh(A)[0] * 1.001 + 1e-9) * np.eye(3 * n)
    out[:] = np.nan
    assert not mobility.spd_inverse3(bad, out)
    assert np.isnan(out).all()


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 5), seed=st.integers(0, 2**32 - 1), strength=st.floats(0.0, 0.9))
def test_interacting_resistance_is_the_inverse_of_the_grand_mobility(n, seed, strength):
    """The translations' Schur complement against the whole mobility inverted by numpy: own resistances
    with translation-rotation coupling, translational couplings up to 0.9 of what keeps M positive
    definite (Gershgorin); symmetric to the last bit. Without couplings it returns the own blocks."""
    rng = np.random.default_rng(seed)
    own = np.array([random_spd(rng, 6, floor=0.5) for _ in range(n)])
    T = np.zeros((3 * n, 3 * n))
    for m in range(n):
        for q in range(m):
            T[3 * m : 3 * m + 3, 3 * q : 3 * q + 3] = rng.normal(size=(3, 3))
    T = T + T.T
    soft = min(np.linalg.eigvalsh(np.linalg.inv(R)).min() for R in own)
    if n > 1:
        T *= strength * soft / np.abs(T).sum(axis=1).max()
    R = np.empty((6 * n, 6 * n))
    assert mobility.interacting_resistance(own, T.copy(), R)
    exact = np.linalg.inv(grand_mobility(own, T))
    assert np.abs(R - exact).max() < 1e-10 * np.abs(exact).max()
    assert np.array_equal(R, R.T)
    assert mobility.interacting_resistance(own, np.zeros_like(T), R)
    for m in range(n):
        np.testing.assert_allclose(R[6 * m : 6 * m + 6, 6 * m : 6 * m + 6], own[m], rtol=1e-10, atol=1e-12)
    if n > 1:  # far past positive: refused, out untouched
        big = T * 50.0 / max(strength, 1e-3)
        if np.linalg.eigvalsh(grand_mobility(own, big)).min() < 0:
            R[:] = np.nan
            assert not mobility.interacting_resistance(own, big, R)
            assert np.isnan(R).all()


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 5), seed=st.integers(0, 2**32 - 1), strength=st.floats(0.0, 0.9))
def test_interacting_wrench_is_r_times_the_twist_with_rs_diagonal_blocks(n, seed, strength):
    """What the native callback takes of R without forming it (interacting_wrench) against
    interacting_resistance's R: R twist to round-off, and R's diagonal 6 x 6 blocks to the last bit (both
    fill them with _diagonal_block); refused, its outputs untouched, where interacting_resistance refuses."""
    rng = np.random.default_rng(seed)
    own = np.array([random_spd(rng, 6, floor=0.5) for _ in range(n)])
    T = rng.normal(size=(3 * n, 3 * n))
    T = T + T.T
    soft = min(np.linalg.eigvalsh(np.linalg.inv(R)).min() for R in own)
    T *= strength * soft / np.abs(T).sum(axis=1).max()
    twist = rng.normal(size=6 * n)
    R = np.empty((6 * n, 6 * n))
    assert mobility.interacting_resistance(own, T.copy(), R)
    wrench, diag = np.empty(6 * n), np.empty((n, 6, 6))
    work = (np.empty((3 * n, 3 * n)), np.empty((3 * n + 1, 3, 3)), np.empty(3 * n))
    assert mobility.interacting_wrench(own, T.copy(), twist, wrench, diag, *work)
    assert np.abs(wrench - R @ twist).max() < 1e-12 * np.abs(R).max() * np.abs(twist).max()
    for m in range(n):
        assert np.array_equal(diag[m], R[6 * m : 6 * m + 6, 6 * m : 6 * m + 6])
        assert np.array_equal(diag[m], diag[m].T)
    if n > 1:
        big = T * 50.0 / max(strength, 1e-3)
        if np.linalg.eigvalsh(grand_mobility(own, big)).min() < 0:
            wrench[:], diag[:] = np.nan, np.nan
            assert not mobility.interacting_wrench(own, big, twist, wrench, diag, *work)
            assert np.isnan(wrench).all() and np.isnan(diag).all()


def _native_coupled(fluid, centres, frames, radii, twist):
    """A coupled model's native entry point (fluid.native_coupled_kernel) called as drag.c calls it."""
    from quadroar_mj.mj import native

    entry_point, params = fluid.native_coupled_kernel()
    address = native.address(entry_point)
    params = np.ascontiguousarray(params, dtype=float)
    ptr = ctypes.POINTER(ctypes.c_double)
    entry = ctypes.CFUNCTYPE(None, ctypes.c_int, ptr, ctypes.c_double, ptr, ptr, ptr, ptr, ctypes.c_int, ptr, ptr)(
        address
    )
    n = radii.size
    wrench, diag = np.empty(6 * n), np.empty((n, 6, 6))
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (radii, frames, centres, twist)]
    r, f, c, t = (a.ctypes.data_as(ptr) for a in arrays)
    entry(
        n,
        r,
        fluid.mu,
        f,
        c,
        t,
        params.ctypes.data_as(ptr),
        params.size,
        wrench.ctypes.data_as(ptr),
        diag.ctypes.data_as(ptr),
    )
    return wrench, diag


TANK = [[1, 0, 0, -18], [-1, 0, 0, -18], [0, 1, 0, -18], [0, -1, 0, -18], [0, 0, 1, -18], [0, 0, -1, -18]]


@pytest.mark.parametrize(
    ("model", "walls"),
    [
        ("disk_walls", TANK),
        ("disk_walls", [[0, 0, 1, -12.0]]),
        ("oseen", None),
        ("stokes", None),
        ("stokes", [[0, 0, 1, -12.0]]),
    ],
    ids=["disk_walls-tank", "disk_walls-wall", "oseen", "stokes", "stokes-wall"],
)
def test_native_coupled_entry_points_give_r_times_the_twist_and_rs_diagonal_blocks(model, walls):
    """Every coupled model's native entry point (jit.COUPLED_SIG) against the model's own full
    resistance, at the paper's swimmer in random poses: R twist and R's diagonal blocks, to round-off.
    A model whose inertia is never re-matched (not pose dependent: stokes in free space) computes R twist
    alone, and its diagonal blocks are NaN (nothing reads them)."""
    from quadroar_mj import fluid as fluids

    fl = fluids.make(model, mu=1.3, walls=walls)
    sw = Swimmer()
    rng = np.random.default_rng(7)
    for _ in range(3):
        shape = np.array([rng.uniform(-1, 1), *rng.uniform(-1.5, 1.5, 4)])
        centres, frames, radii = disks_of(sw, shape, rpy=rng.uniform(-3, 3, 3), x=rng.uniform(-2, 2, 3))
        R = fl.resistance(centres, frames, radii)
        twist = rng.normal(size=24)
        wrench, diag = _native_coupled(fl, centres, frames, radii, twist)
        assert np.abs(wrench - R @ twist).max() < 1e-12 * np.abs(R @ twist).max()
        if not fl.pose_dependent and model == "stokes":
            assert np.isnan(diag).all()
            continue
        for m in range(4):
            block = R[6 * m : 6 * m + 6, 6 * m : 6 * m + 6]
            assert np.abs(diag[m] - block).max() < 1e-13 * np.abs(block).max()


def test_the_native_oseen_entry_point_gives_nan_for_disks_too_close():
    sw = Swimmer()
    centres, frames, radii = disks_of(sw, np.zeros(5))
    centres[1] = centres[0] + [0.05, 0.0, 0.0]
    wrench, _ = _native_coupled(Oseen(1.0), centres, frames, radii, np.ones(24))
    assert np.isnan(wrench).all()


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_torque_free_resistance_inverts_the_block_of_the_inverse(seed):
    R = random_spd(np.random.default_rng(seed), 6, floor=0.1)
    out = np.empty((3, 3))
    mobility.torque_free_resistance(R, np.empty((3, 3)), out)
    expected = np.linalg.inv(np.linalg.inv(R)[:3, :3])
    np.testing.assert_allclose(out, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())


def test_oseen_is_the_inverse_of_its_mobility():
    """fluid.Oseen's R (interacting_resistance) against its mobility inverted by numpy, at the paper's
    geometry; disks overlapping are refused."""
    sw = Swimmer()
    centres, frames, radii = disks_of(sw, np.array([0.5, 0.3, -0.2, 1.0, 2.0]))
    free = FreeSpace(1.0).resistance(centres, frames, radii)
    T = np.zeros((12, 12))
    for m in range(4):
        for q in range(4):
            if q != m:
                d = centres[m] - centres[q]
                r = np.linalg.norm(d)
                T[3 * m : 3 * m + 3, 3 * q : 3 * q + 3] = (np.eye(3) + np.outer(d, d) / r**2) / (8 * np.pi * r)
    exact = np.linalg.inv(grand_mobility(free, T))
    R = Oseen(1.0).resistance(centres, frames, radii)
    assert np.abs(R - exact).max() < 1e-12 * np.abs(exact).max()
    with pytest.raises(ValueError, match="too close"):
        Oseen(1.0).resistance(np.zeros((2, 3)) + [[0, 0, 0], [0.05, 0, 0]], frames[:2], radii[:2])
