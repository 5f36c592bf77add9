"""The Stokes model where disks nearly touch: the distances from which each degree is within 1e-4
(discretization.NEAR_REACH), the refusal nearer than that, and an independent method's word on it."""

from __future__ import annotations

import numpy as np
import pytest

import quadroar_mj as qm
from quadroar_mj.fluids.stokes.discretization import MAX_DEGREE, NEAR_REACH, Resolution
from quadroar_mj.fluids.stokes.solver import Solver
from quadroar_mj.scenario import ScenarioError


def _pair(d: float, res: Resolution, twist: float = 0.0, tilt: float = 0.0) -> np.ndarray:
    """R of two unit disks d apart along x1, rims facing in one plane; the second turned by `twist` about
    the line of their centres (how a flange's two disks turn on their hinges), both tilted by `tilt`
    across it, in opposite senses (the front and rear disks on their hinges)."""
    c, s = np.cos(twist), np.sin(twist)
    A = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    c, s = np.cos(tilt), np.sin(tilt)
    B = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    frames = np.stack([B.T, A @ B])
    return Solver(1.0, res).resistance(np.array([[0.0, 0, 0], [d, 0, 0]]), frames, np.ones(2))


#: degree 8 on a rule of 12 x 48 points a disk, from 2.5 a (2.5e-11 of R from 24 x 96 there), and on 16 x 64
#: nearer (4.8e-8 at 2.2 a; 24 x 96 is 1e-12 from 40 x 160)
REFERENCE = Resolution(MAX_DEGREE, radial=12, angular=48)
NEAR_REFERENCE = Resolution(MAX_DEGREE, radial=16, angular=64)


@pytest.mark.parametrize(("twist", "tilt"), [(0.0, 0.0), (1.0, 0.0), (1.57, 0.0), (0.5, 0.4), (0.0, 0.8)])
def test_each_degree_is_within_1e_4_from_its_reach(twist, tilt):
    """The interaction part (R less the isolated disks') at each degree's reach, against the reference; the
    worst measured over these orientations: 7.5e-5 (degree 1 at 8 a), 4.2e-5 (2 at 4 a), 2.1e-5 (3 at
    3.5 a), 3e-5 and 6.3e-6 (4, 5 at 3 a), 1.1e-5 (6 at 2.75 a), 4.6e-5 and 1.6e-5 (7, 8 at 2.5 a). A disk
    turned about the line of centres is the hardest: degree 5 at 2.5 a is 3.3e-4 off there, 8.2e-5 with
    the rims in one plane."""
    isolated = _pair(1e6, Resolution(2))
    for d in sorted(set(NEAR_REACH.values())):
        ref = _pair(d, REFERENCE, twist, tilt)
        scale = np.abs(ref - isolated).max()
        for p, reach in NEAR_REACH.items():
            if reach == d:
                err = np.abs(_pair(d, Resolution(p), twist, tilt) - ref).max() / scale
                assert err < 1e-4, (p, d, err)


def test_nearer_the_rule_between_the_disks_limits_every_degree():
    """At 2.2 a every degree on its default rule is 1.3e-3 or more off; the same degree on a finer rule
    between the disks is not (degree 6 on 20 x 80 points: 8.6e-5), so the default rule is what fails. An
    independent method, regularized Stokeslets extrapolated to zero spacing (tests/test_stokes.py), agrees
    with the reference on the disks' mutual mobility to 2.8e-3 and puts the default 2.9e-2 off."""
    from test_stokes import regularized_stokeslet_resistance

    d = 2.2
    isolated = _pair(1e6, Resolution(2))
    ref = _pair(d, NEAR_REFERENCE)
    scale = np.abs(ref - isolated).max()
    errors = [np.abs(_pair(d, Resolution(p)) - ref).max() / scale for p in range(1, MAX_DEGREE + 1)]
    assert min(errors) > 1e-3, errors
    assert np.abs(_pair(d, Resolution(6, radial=20, angular=80)) - ref).max() / scale < 1e-4
    centres, frames = np.array([[0.0, 0, 0], [d, 0, 0]]), np.stack([np.eye(3)] * 2)
    hs = np.array([1 / 6, 1 / 9, 1 / 12])
    runs = [np.linalg.inv(regularized_stokeslet_resistance(centres, frames, round(1 / h))) for h in hs]
    fit = np.stack([np.ones(3), hs, hs**2], axis=1)
    rs = np.linalg.solve(fit, np.stack(runs).reshape(3, -1))[0].reshape(12, 12)[:6, 6:]
    mobility = np.linalg.inv(ref)[:6, 6:]
    default = np.linalg.inv(_pair(d, Resolution(2)))[:6, 6:]
    top = np.abs(mobility).max()
    assert np.abs(rs - mobility).max() < 5e-3 * top and np.abs(default - mobility).max() > 2e-2 * top


def test_a_scenario_with_disks_too_close_is_refused_naming_what_reaches_it():
    base = {"fluid.model": "stokes"}
    with pytest.raises(ScenarioError) as err:  # 3.6 a: degree 2 reaches 4 a, degree 3 reaches 3.5 a
        qm.load("fig4_k2", overrides={**base, "geometry.b": 1.8})
    assert err.value.key == "fluid.resolution" and "fluid.resolution 3" in str(err.value)
    qm.load("fig4_k2", overrides={**base, "geometry.b": 1.8, "fluid.resolution": 3})
    with pytest.raises(ScenarioError) as err:  # 2.2 a: no resolution
        qm.load("fig4_k2", overrides={**base, "geometry.b": 1.1})
    assert err.value.key == "geometry.b" and "move the disks apart" in str(err.value)
    with pytest.raises(ScenarioError) as err:  # the front and rear disks at the stroke's shortest
        qm.load("fig4_k2", overrides={**base, "geometry.l": 1.8, "program.s0": 0.3})
    assert err.value.key == "fluid.resolution" and "3.6 a" in str(err.value)
    qm.load("fig4_k2", overrides={"geometry.b": 1.1})  # the paper's model has no interactions to get wrong
