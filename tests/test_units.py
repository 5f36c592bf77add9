"""MuJoCo at any scale (mj/units.py): a free scenario in SI units at the micro scale is run in natural
units and gives the same path as the same scenario at a = 1, rescaled (issue 30, defect 9)."""

import math

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import cli, programs
from quadroar_mj.mj import units as mjunits

OMEGA = 2 * math.pi * 10  # a stroke at 10 Hz
MICRO = (
    "geometry: {a: 1.0e-6, b: 5.0e-6, l: 5.0e-6}\nfluid: {mu: 1.0e-3}\n"
    f"program: {{kind: continuous, omega: {OMEGA!r}, s0: 1.0e-6, k: 2}}\nduration: {{periods: 2}}\n"
)
UNIT = (
    "geometry: {a: 1.0, b: 5.0, l: 5.0}\nfluid: {mu: 1.0}\n"
    "program: {kind: continuous, omega: 1.0, s0: 1.0, k: 2}\nduration: {periods: 2}\n"
)


def test_a_micro_scale_run_in_si_units_is_the_unit_run_rescaled(tmp_path, capsys):
    (tmp_path / "micro.yaml").write_text(MICRO)
    code = cli.main(["run", str(tmp_path / "micro.yaml"), "--backend", "mujoco", "-o", str(tmp_path / "m.npz")])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "natural units (length a = 1e-06" in err
    micro = qm.Trajectory.load(tmp_path / "m.npz")
    unit = qm.run(qm.loads(UNIT), backend="mujoco")
    length, time, force = 1e-6, 1 / OMEGA, 1e-3 * 1e-12 * OMEGA
    np.testing.assert_allclose(micro.t, unit.t * time, rtol=1e-13)
    scale = np.abs(unit.position).max()
    assert np.abs(micro.position / length - unit.position).max() < 1e-12 * scale
    np.testing.assert_allclose(micro.quaternion, unit.quaternion, atol=1e-12)
    np.testing.assert_allclose(
        micro.extra["disk_force"], unit.extra["disk_force"] * force, rtol=1e-9, atol=1e-12 * force * 100
    )
    # and it swims as the analytic backend says, to MuJoCo's tolerance
    exact = qm.run(qm.loads(MICRO), backend="analytic")
    moved = np.linalg.norm(exact.position[-1] - exact.position[0])
    assert moved > 1e-7 and np.linalg.norm(micro.position[-1] - exact.position[-1]) < 0.01 * moved


def test_the_units_of_every_mujoco_array_are_known():
    """Every extra array a MuJoCo run records, free and with walls, is classified (restore raises
    otherwise), and the dimensions are those of the quantities."""
    u = mjunits.Units(length=2.0, time=3.0, viscosity=5.0)
    for name, overrides in (("fig5a", {"duration.periods": 1}), ("wall_slide", {"program.steps[0].cycles": 1})):
        traj = qm.run(qm.load(name, overrides=overrides), backend="mujoco")
        back = u.restore(traj)
        assert set(back.extra) == set(traj.extra)
    assert u.factor(mjunits.DIMENSIONS["disk_force"]) == pytest.approx(5.0 * 4.0 / 3.0)  # mu L^2 / T
    assert u.factor(mjunits.DIMENSIONS["power"]) == pytest.approx(5.0 * 8.0 / 9.0)  # force x velocity
    with pytest.raises(KeyError, match="does not say how 'nonesuch' scales"):
        u.restore(qm.Trajectory(traj.t, traj.position, traj.quaternion, traj.shape, {"nonesuch": traj.t}))


def test_a_rescaled_program_is_the_program_in_other_units():
    prog = programs.Continuous(omega=3.0, s0=2.0, nu=(0.5, 0.5, -0.4, -0.4), theta0=(0, 0, 0, 0))
    u = mjunits.Units(length=0.5, time=0.25, viscosity=1.0)
    r = u.program(prog)
    assert r.period == pytest.approx(prog.period / 0.25)
    tau = np.linspace(0, 2 * r.period, 41)
    shape, rates = r.shape(tau)
    inner, inner_rates = prog.shape(tau * 0.25)
    np.testing.assert_allclose(shape[:, 0], inner[:, 0] / 0.5)
    np.testing.assert_allclose(shape[:, 1:], inner[:, 1:])
    # the rates are the derivatives in the new time of the new shape
    h = 1e-6
    numeric = (r.shape(tau + h)[0] - r.shape(tau - h)[0]) / (2 * h)
    np.testing.assert_allclose(rates, numeric, rtol=1e-6, atol=1e-6)
    assert r.stroke_range(0, r.period) == pytest.approx(tuple(x / 0.5 for x in prog.stroke_range(0, prog.period)))
