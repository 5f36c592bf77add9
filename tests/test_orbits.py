"""The orbits' topology (orbits.py): the Lyapunov exponent, why it is zero in free space, and the return map."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj import lie, orbits
from quadroar_mj.backends import analytic as analytic_backend


@pytest.mark.parametrize("model", ["free_space", "stokes"])
def test_a_moved_start_moves_the_whole_orbit_so_no_exponent_is_positive(model):
    """Free space: g' = g xi(t) is invariant under g -> h g, so the twin of h g(0) is h g(t), to round-off
    (measured 8.5e-14 in position over 50 periods of Fig. 5(a)): the separation grows at most linearly."""
    scn = qm.load("fig5a", overrides={"fluid.model": model})
    t = np.linspace(0.0, 50.0, 51) * scn.program.period
    fluid = analytic_backend.fluid(scn)
    base = analytic_backend.from_pose(scn, t, scn.position, scn.quaternion, fluid)
    hq, hp = lie.rotation_quaternion(np.array([0.3, -0.2, 0.5])), np.array([1.0, -2.0, 0.5])
    R = lie.quat_to_matrix(hq)
    twin = analytic_backend.from_pose(scn, t, R @ scn.position + hp, lie.quat_multiply(hq, scn.quaternion), fluid)
    assert np.abs(twin.position - (base.position @ R.T + hp)).max() < 1e-11
    moved = lie.quat_multiply(np.broadcast_to(hq, base.quaternion.shape), base.quaternion)
    assert lie.rotation_angle(twin.quaternion, moved).max() < 1e-12


def test_exponent_of_a_periodic_orbit_falls_like_one_over_t(reciprocal):
    """A reciprocal stroke comes back every period (the scallop theorem): periodic, returns after 1. The
    twin's separation is periodic too: delta again at whole periods (lambda = 0 there, to round-off) and the
    same at every half period, so lambda(t) there falls like 1 / t."""
    scn = reciprocal({"duration.periods": 400, "output.samples_per_period": 1})
    T = scn.program.period
    exp = orbits.lyapunov(scn, 201, every=0.5)
    at = {n: exp.lam[np.argmin(np.abs(exp.t - n * T))] for n in (50, 50.5, 100.5, 200.5)}
    assert abs(at[50] * T) < 1e-10 and at[50.5] * T > 1e-6, at  # 3.6e-11 and 4.1e-6 measured
    # within 2.6e-6: the round-off of 400 logs of d / delta = 1 + 2e-4 each
    assert abs(at[200.5] / at[100.5] - 100.5 / 200.5) < 1e-4 and abs(at[100.5] / at[50.5] - 50.5 / 100.5) < 1e-4, at
    orbit = orbits.classify(scn, qm.run(scn), exp)
    assert orbit.kind == "periodic" and orbit.returns == 1 and orbit.drift < 1e-12


def test_gallery_orbits_are_not_chaotic_and_the_rule_can_say_chaos():
    """Fig. 5(a)'s rosette: its exponent keeps falling with the run (8.3e-3, 4.4e-4, 1.7e-5 a period at
    100, 1000, 2000 periods), quasi-periodic; fig4_k2 drifts. A converged positive exponent is chaos: the
    same rule on a constant exponent says so (the control)."""
    for name, kind in (("fig5a", "quasi-periodic"), ("fig4_k2", "drifting")):
        scn = qm.load(name)
        T = scn.program.period
        exp = orbits.lyapunov(scn, 2000, every=5)
        half = exp.lam[np.searchsorted(exp.t, 1000 * T - 1e-9)]
        assert exp.value < 0.8 * half and exp.value * T < 2e-3
        traj = qm.run(scn.with_overrides({"duration.periods": 400, "output.samples_per_period": 1}))
        assert orbits.classify(scn, traj, exp).kind == kind
        steady = dataclasses.replace(exp, lam=np.full_like(exp.lam, 0.01 / T))  # e^10 over the second half
        assert orbits.classify(scn, traj, steady).kind == "chaotic"
        slow = dataclasses.replace(exp, lam=np.full_like(exp.lam, 0.004 / T))  # e^4: not yet converged
        assert orbits.classify(scn, traj, slow).kind != "chaotic"


def test_both_backends_give_the_same_exponent():
    """MuJoCo's twin unrenormalised against the analytic Benettin run: 8.3365e-3 against 8.3371e-3 a period
    over 100 periods of Fig. 5(a)."""
    scn = qm.load("fig5a")
    mj = orbits.lyapunov(scn, 100, backend="mujoco")
    an = orbits.lyapunov(scn, 100, every=5)
    assert abs(mj.value / an.value - 1) < 1e-3


def test_bad_input():
    scn = qm.load("fig5a")
    for kwargs in ({"periods": 0}, {"periods": 10, "delta": 0.5}, {"periods": 10, "backend": "x"}):
        with pytest.raises(ValueError):
            orbits.lyapunov(scn, **kwargs)
    with pytest.raises(ValueError, match="noisy"):
        orbits.lyapunov(qm.load("thermal_1um"), 10)


def test_orbit_command(capsys):
    from quadroar_mj import cli

    assert cli.main(["orbit", "fig5a", "--periods", "200", "-q"]) == 0
    out = capsys.readouterr().out
    assert "largest Lyapunov exponent" in out and "quasi-periodic" in out
    bad_input = ((["--periods", "2"], "--periods"), (["--every", "-1"], "--every"), (["--delta", "nan"], "--delta"))
    for bad, key in bad_input:
        code = cli.main(["orbit", "fig5a", *bad, "-q"])
        err = capsys.readouterr().err
        assert code == 2 and key in err and len(err.strip().splitlines()) == 1, err
