"""Thermal noise (brownian.py): fluctuation-dissipation in free space and near a wall, the free rigid body's
long-time diffusion, reproducibility, and the scenario keys.

Statistical tests use fixed seeds (so none is flaky) and bounds of 5 standard errors: the false-alarm rate
of one bound for a fresh seed is 6e-7 (Gaussian), about 2e-5 for a test's 21-36 bounds together. Each has a
negative control (a wrong mobility, temperature or theory) that the same statistic rejects.
"""

from __future__ import annotations

import numpy as np
import pytest

from quadroar_mj import analytic, brownian, fluids, lie, runner, scenario
from quadroar_mj.mj import thermal
from quadroar_mj.programs import Continuous, Hold
from quadroar_mj.swimmer import Swimmer
from quadroar_mj.walls import Boundaries

SWIMMER = Swimmer()
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])
#: An asymmetric shape: its centre of mobility is off the reference point, its rotational mobility anisotropic.
SHAPE = (2.5, 0.3, -0.4, 0.9, 1.2)
SIGMAS = 5.0


def ensemble(n, program, *, start=None, seeds=None, steps=1, **dynamics):
    x0, q0 = start if start is not None else (np.zeros(3), IDENTITY)
    return brownian.Ensemble(
        SWIMMER,
        program,
        positions=np.tile(x0, (n, 1)),
        quaternions=np.tile(q0, (n, 1)),
        seeds=range(n) if seeds is None else seeds,
        steps_per_period=steps,
        **dynamics,
    )


def body_increments(trajs, x0, q0):
    """g0^-1 g1 of each replica's last sample, as (Q0^T dx, rotation vector) (N, 6)."""
    x1 = np.array([tr.position[-1] for tr in trajs])
    q1 = np.array([tr.quaternion[-1] for tr in trajs])
    Q0 = lie.quat_to_matrix(q0)
    turn = lie.quat_multiply(np.broadcast_to(lie.quat_conj(q0), q1.shape), q1)
    return np.hstack([(x1 - x0) @ Q0, lie.rotation_vector(turn)])


def whitened_deviation(increments, cov):
    """The sample covariance of the increments whitened by cov (identity if cov is theirs), in standard
    errors: the largest |C_ij - delta_ij| / se_ij (se: sqrt(2/N) on the diagonal, sqrt(1/N) off it)."""
    L = np.linalg.cholesky(cov)
    z = np.linalg.solve(L, (increments - increments.mean(axis=0)).T).T
    n = z.shape[0]
    C = z.T @ z / (n - 1)
    se = np.where(np.eye(6, dtype=bool), np.sqrt(2.0 / n), np.sqrt(1.0 / n))
    return float(np.max(np.abs(C - np.eye(6)) / se))


def fdt_case(fluid, start, n, tau, kT, *, boundaries=None, substeps=2):
    """Increments over tau of n replicas of a held swimmer from one pose, and 2 kT M tau there."""
    program = Hold(*SHAPE[:1], SHAPE[1:], unit=tau)
    run = ensemble(n, program, start=start, steps=substeps, fluid=fluid, boundaries=boundaries, kT=kT)
    trajs = run.advance(np.array([0.0, tau]))
    dyn = brownian.Dynamics(SWIMMER, fluid, boundaries=boundaries, kT=kT)
    M = dyn.mobility(*start, np.array(SHAPE))
    return body_increments(trajs, *start), 2.0 * kT * M * tau, run


@pytest.mark.parametrize("model", ["free_space", "stokes"])
def test_fluctuation_dissipation_in_free_space(model):
    """The pose increments over a short time have covariance 2 kT M dt (M of the fluid model at the start
    pose, body components); the control: the same increments against the other model's M."""
    start = (np.array([1.0, -2.0, 0.5]), lie.rpy_to_quat([0.3, -0.5, 1.1]))
    fluid = fluids.make(model, mu=1.0, walls=None, resolution=None)
    inc, cov, _ = fdt_case(fluid, start, 20000, 1e-3, kT=2.0)
    assert whitened_deviation(inc, cov) < SIGMAS
    other = fluids.make("stokes" if model == "free_space" else "free_space", mu=1.0, walls=None, resolution=None)
    wrong = 2.0 * 2.0 * brownian.Dynamics(SWIMMER, other).mobility(*start, np.array(SHAPE)) * 1e-3
    assert whitened_deviation(inc, wrong) > SIGMAS  # the Stokes mobility is 17 % above the paper's
    assert whitened_deviation(inc, 0.8 * cov) > SIGMAS  # kT 20 % off


#: Each near-wall model's form far from walls (the control).
FREE = {"disk_walls": "free_space", "stokes": "stokes"}


@pytest.mark.parametrize("model", ["disk_walls", "stokes"])
def test_fluctuation_dissipation_near_a_wall(model):
    """Near a wall (the nearest disk a quarter radius off, tilted) the increments' covariance is 2 kT M dt of
    the near-wall mobility, which differs from the free one (the control)."""
    start = (np.zeros(3), lie.rpy_to_quat([0.2, 0.1, 0.0]))
    centres, frames = brownian.Dynamics(SWIMMER).pose.disks(*start, np.array(SHAPE))
    lowest = Boundaries(np.array([[0.0, 0.0, 1.0, 0.0]])).clearance(centres, frames, np.ones(4)).min()
    walls = np.array([[0.0, 0.0, 1.0, lowest - 0.25]])  # the nearest disk a quarter radius off
    fluid = fluids.make(model, mu=1.0, walls=walls, resolution=None)
    n = 1500 if model == "disk_walls" else 600
    inc, cov, run = fdt_case(fluid, start, n, 1e-4, kT=1.0, boundaries=Boundaries(walls), substeps=1)
    gaps = Boundaries(walls).clearance(
        *brownian.Dynamics(SWIMMER, fluid).pose.disks(*start, np.array(SHAPE)), np.ones(4)
    )
    assert abs(gaps.min() - 0.25) < 1e-12 and run.rejected.sum() == 0
    assert whitened_deviation(inc, cov) < SIGMAS
    free = fluids.make(FREE[model], mu=1.0, walls=None, resolution=None)  # the model without the wall
    assert (
        whitened_deviation(inc, 2.0 * brownian.Dynamics(SWIMMER, free).mobility(*start, np.array(SHAPE)) * 1e-4)
        > SIGMAS
    )


def test_centre_of_mobility_makes_the_coupling_symmetric():
    """About the centre of mobility the translation-rotation coupling is symmetric; about the reference
    point of an asymmetric shape it is not."""
    M = brownian.Dynamics(SWIMMER).mobility(np.zeros(3), IDENTITY, np.array(SHAPE))
    r = brownian.centre_of_mobility(M)
    C0, C = M[:3, 3:], brownian.moved(M, r)[:3, 3:]
    assert np.abs(C0 - C0.T).max() > 0.1 * np.abs(C0).max()
    assert np.abs(C - C.T).max() < 1e-12 * np.abs(C).max()
    assert np.allclose(brownian.moved(brownian.moved(M, r), -r), M, atol=1e-15)


def test_free_body_long_time_diffusion():
    """A passive swimmer in free space: the orientation autocorrelation of three body axes follows the
    rotational mobility's eigenvalues, and the centre of mobility's mean-square displacement grows like
    2 kT tr(M_tt) t about it, up to times where the attitude has decorrelated. Controls: an isotropic
    rotor with the same mean rate, and the Stokes model's translational mobility, are rejected."""
    M = brownian.Dynamics(SWIMMER).mobility(np.zeros(3), IDENTITY, np.array(SHAPE))
    kT = 1.0 / np.trace(M[3:, 3:])  # a rotational time of about one time unit
    n, times = 2000, np.linspace(0.0, 2.0, 9)
    run = ensemble(n, Hold(SHAPE[0], SHAPE[1:], unit=2.0), steps=400, kT=kT)
    trajs = run.advance(times)
    Q = lie.quat_to_matrix(np.array([tr.quaternion for tr in trajs]))  # (n, T, 3, 3)
    isotropic = []
    for axis in np.eye(3):
        seen = np.einsum("ntij,j,i->nt", Q, axis, axis)  # u(t) . u(0), u(0) = axis
        mean, se = seen.mean(axis=0)[1:], seen.std(axis=0, ddof=1)[1:] / np.sqrt(n)
        theory = brownian.orientation_correlation(M[3:, 3:], kT, axis, times[1:])
        assert np.all(np.abs(mean - theory) < SIGMAS * se), (axis, mean, theory)
        rate = kT * 2.0 / 3.0 * np.trace(M[3:, 3:])  # control: isotropic with the same mean rate
        isotropic.append(np.max(np.abs(mean - np.exp(-rate * times[1:])) / se))
    assert max(isotropic) > SIGMAS
    r = brownian.centre_of_mobility(M)
    centre = np.array([tr.position + np.einsum("tij,j->ti", lie.quat_to_matrix(tr.quaternion), r) for tr in trajs])
    msd = ((centre - centre[:, :1]) ** 2).sum(axis=2)
    mean, se = msd.mean(axis=0)[1:], msd.std(axis=0, ddof=1)[1:] / np.sqrt(n)
    slope = 2.0 * kT * np.trace(brownian.moved(M, r)[:3, :3])
    assert np.all(np.abs(mean - slope * times[1:]) < SIGMAS * se)
    stokes = brownian.Dynamics(SWIMMER, fluids.make("stokes", mu=1.0, walls=None, resolution=None))
    wrong = 2.0 * kT * np.trace(brownian.moved(stokes.mobility(np.zeros(3), IDENTITY, np.array(SHAPE)), r)[:3, :3])
    assert abs(mean[-1] - wrong * times[-1]) > SIGMAS * se[-1]  # control: the Stokes model's mobility


def test_the_drift_is_the_divergence_along_the_generators():
    """The random finite difference's mean is div M: against central differences of M along each of the
    six body generators, near a wall where M depends on the pose."""
    walls = np.array([[0.0, 0.0, 1.0, -1.5]])
    fluid = fluids.make("disk_walls", mu=1.0, walls=walls, resolution=None)
    dyn = brownian.Dynamics(SWIMMER, fluid, kT=1.0)
    x, q, shape = np.zeros(3), lie.rpy_to_quat([0.2, 0.1, 0.0]), np.array(SHAPE)
    exact = np.zeros(6)
    for j in range(6):
        step = np.zeros(6)
        step[j] = 1e-5
        plus, minus = (x.copy(), q.copy()), (x.copy(), q.copy())
        brownian._compose(*plus, step)
        brownian._compose(*minus, -step)
        exact += (dyn.mobility(*plus, shape) - dyn.mobility(*minus, shape))[:, j] / 2e-5
    samples = np.array([dyn.divergence(x, q, shape, v) for v in np.random.default_rng(5).standard_normal((4000, 6))])
    mean, se = samples.mean(axis=0), samples.std(axis=0, ddof=1) / np.sqrt(samples.shape[0])
    assert np.all(np.abs(mean - exact) < SIGMAS * se)
    assert np.abs(exact).max() > 4 * SIGMAS * se.max()  # the drift is there, and resolved
    free = brownian.Dynamics(SWIMMER, kT=1.0)
    assert free.shape_only and not dyn.shape_only


def test_no_noise_is_the_deterministic_motion():
    """kT = 0 with no force: the swimmer's own motion, second order in the step (the midpoint Magnus step)
    against the analytic solver; an external force adds M F."""
    program = Continuous.from_k(omega=2 * np.pi, s0=2.5, k=2, dnu=(0.3, 0.0, 0.0, -0.2))
    t = np.linspace(0.0, 1.3, 5)
    exact = analytic.integrate(SWIMMER, program, t, settings=analytic.Settings(256)).position[-1]
    errors = []
    for steps in (32, 64):
        got = ensemble(1, program, steps=steps).advance(t)[0].position[-1]
        errors.append(np.linalg.norm(got - exact))
    assert errors[1] < 1e-3 * np.linalg.norm(exact) and 3.5 < errors[0] / errors[1] < 4.5
    push = brownian.External((0.0, 0.0, -1.0))
    held = ensemble(1, Hold(), steps=4, external=push).advance(np.array([0.0, 1.0]))[0]
    M = brownian.Dynamics(SWIMMER).mobility(np.zeros(3), IDENTITY, np.zeros(5))
    assert np.allclose(held.position[-1], M[:3, :3] @ [0.0, 0.0, -1.0], rtol=1e-12)


def test_a_seed_is_a_run_bit_for_bit():
    """The same seed gives the same replica, whatever the others, whether in one piece or several, and in
    a scenario run; another seed another run."""
    program = Continuous.from_k(omega=2 * np.pi, s0=2.5, k=2)
    t = np.linspace(0.0, 1.0, 9)
    for fluid in (None, fluids.make("disk_walls", mu=1.0, walls=np.array([[0.0, 0.0, 1.0, -3.0]]), resolution=None)):
        one = ensemble(1, program, seeds=[7], steps=8, fluid=fluid, kT=0.05).advance(t)[0]
        many = ensemble(3, program, seeds=[1, 7, 2], steps=8, fluid=fluid, kT=0.05).advance(t)[1]
        cut = ensemble(1, program, seeds=[7], steps=8, fluid=fluid, kT=0.05)
        pieces = [cut.advance(t[:4]), cut.advance(t[3:])]
        for got in (many.position, np.vstack([pieces[0][0].position, pieces[1][0].position[1:]])):
            assert np.array_equal(got, one.position)
    text = (
        "program: {kind: continuous, omega: 6.283185307179586, s0: 2.5, k: 2}\n"
        "thermal: {kT: 0.01, seed: 3}\nduration: {periods: 1}\n"
    )
    scn = scenario.loads(text)
    a, b = runner.run(scn), runner.run(scn)
    assert np.array_equal(a.position, b.position)
    pieces = list(runner.stream(scn, every=5))
    assert len(pieces) > 2
    assert np.array_equal(np.vstack([pieces[0].position] + [p.position[1:] for p in pieces[1:]]), a.position)
    other = runner.run(scn.with_overrides({"thermal.seed": 4}))
    assert not np.allclose(other.position, a.position)


@pytest.mark.parametrize(
    ("extra", "key"),
    [
        ("thermal: {seed: 1}", "thermal.kT"),
        ("thermal: {kT: -1}", "thermal.kT"),
        ("thermal: {kT: .inf}", "thermal.kT"),
        ("thermal: {kT: 1, seed: 1.5}", "thermal.seed"),
        ("thermal: {kT: 1, temperature: 3}", "thermal.temperature"),
        ("thermal: 3", "thermal"),
        ("external: {offset: [0, 0, 1]}", "external.force"),
        ("external: {force: [0, 1]}", "external.force"),
        ("external: {force: [0, 0, 1], offset: [0, .nan, 1]}", "external.offset"),
    ],
)
def test_bad_thermal_and_external_keys_are_named(extra, key):
    text = f"program: {{kind: hold}}\nduration: {{periods: 1}}\n{extra}\n"
    with pytest.raises(scenario.ScenarioError) as err:
        scenario.loads(text)
    assert err.value.key == key


def test_hold_program_and_backend_choice(monkeypatch):
    """program: hold keeps the shape; its stroke is checked; a Brownian scenario near walls runs on the
    analytic backend by default (the first that runs Brownian dynamics), in free space on MuJoCo when
    asked; a backend that does not run it refuses it, naming the key."""
    from quadroar_mj import backends

    scn = scenario.loads(
        "program: {kind: hold, s: 1.0, theta: [0.1, 0.2, 0.3, 0.4], period: 2}\nthermal: {kT: 0.01}\n"
        "duration: {periods: 1}\nscene: {walls: [{point: [0, 0, -3], normal: [0, 0, 1]}]}\n"
    )
    shape, rates = scn.program.shape(np.array([0.0, 5.0]))
    assert np.allclose(shape, [1.0, 0.1, 0.2, 0.3, 0.4]) and not rates.any() and scn.program.period == 2.0
    assert runner.default_backend(scn) == "analytic"
    free = scn.with_overrides({"scene": "free"})
    assert runner.run(free, "mujoco").t[-1] == 2.0
    monkeypatch.setattr(backends.REGISTRY["mujoco"], "brownian", False)
    with pytest.raises(scenario.ScenarioError) as err:
        runner.run(free, "mujoco")
    assert err.value.key == "thermal"
    with pytest.raises(scenario.ScenarioError) as err:
        scenario.loads("program: {kind: hold, s: 99}\nduration: {periods: 1}\n")
    assert err.value.key == "program.s"


def height_tilt_scores(x, q, reference):
    """Each bin's count of the swimmer's height and tilt (|cos| of its x3 axis to the wall's normal) against
    the reference's weighted probabilities, in binomial standard errors (quintiles and terciles)."""
    xr, qr, w = reference
    out = []
    for value in (lambda x, q: x[:, 2], lambda x, q: np.abs(lie.quat_to_matrix(q)[:, 2, 2])):
        ref, got = value(xr, qr), value(x, q)
        order = np.argsort(ref)
        cdf = np.cumsum(w[order])
        k = 5 if len(out) == 0 else 3
        edges = ref[order][np.searchsorted(cdf, np.arange(1, k) / k)]
        p = np.bincount(np.searchsorted(edges, ref), weights=w, minlength=k)
        counts = np.bincount(np.searchsorted(edges, got), minlength=k)
        out.extend((counts - got.size * p) / np.sqrt(got.size * p * (1 - p)))
    return np.abs(np.array(out))


@pytest.mark.parametrize(
    ("replicas", "steps"), [(200, 50), pytest.param(600, 200, marks=pytest.mark.slow)], ids=["default", "fine"]
)
def test_gibbs_boltzmann_near_a_wall(replicas, steps):
    """A held, bottom-heavy swimmer pushed onto a wall (disk_walls, kT / F = a) started from its equilibrium
    exp(-U / kT) (no disk across the wall) stays in it after 100 time units (about one relaxation of its
    height; its mobility there varies tenfold): the histograms of height and tilt within 5 standard
    errors of an independent weighted sample of the distribution. Control: without the thermal drift the
    swimmer piles up at the wall (the lowest height bin beyond 5 standard errors)."""
    walls = np.array([[0.0, 0.0, 1.0, 0.0]])
    fluid = fluids.make("disk_walls", mu=1.0, walls=walls, resolution=None)
    setup = dict(fluid=fluid, boundaries=Boundaries(walls), external=brownian.External((0, 0, -1.0), (0, 0, -1.0)))
    dyn = brownian.Dynamics(SWIMMER, kT=1.0, **setup)
    x0, q0 = brownian.equilibrium(dyn, np.zeros(5), replicas, np.random.default_rng(1), pool=20)
    reference = brownian.equilibrium_pool(dyn, np.zeros(5), 40000, np.random.default_rng(2))
    scores = {}
    for drift in (True, False):
        run = brownian.Ensemble(
            SWIMMER,
            Hold(unit=100.0),
            positions=x0,
            quaternions=q0,
            seeds=range(replicas),
            steps_per_period=steps,
            kT=1.0,
            drift=drift,
            **setup,
        )
        trajs = run.advance(np.array([0.0, 100.0]))
        x, q = np.array([tr.position[-1] for tr in trajs]), np.array([tr.quaternion[-1] for tr in trajs])
        scores[drift] = height_tilt_scores(x, q, reference)
        assert run.rejected.sum() < 0.05 * replicas * steps
    assert scores[True].max() < SIGMAS, scores[True]
    assert scores[False][0] > SIGMAS, scores[False]


def test_scale_numbers_and_command(capsys):
    """quadroar scale: kT in the scenario's units kT / (mu a^3 f), one disk's 3 kT / (32 mu a^3), and the
    swimmer's diffusion scaling as a^-3 (rotation) and a^-1 (translation); bad quantities exit 2."""
    from quadroar_mj import cli

    one = brownian.scales(1e-6, 1e-3, 300.0, 10.0)
    kT = brownian.BOLTZMANN * 300.0
    assert one["kT"] == pytest.approx(kT / (1e-3 * 1e-18 * 10.0), rel=1e-14)
    assert one["disk_rotational_diffusion"] == pytest.approx(3 * kT / (32e-3 * 1e-18), rel=1e-14)
    small = brownian.scales(1e-7, 1e-3, 300.0, 10.0)
    assert np.allclose(small["rotational_diffusion"], 1e3 * one["rotational_diffusion"], rtol=1e-12)
    assert small["translational_diffusion"] == pytest.approx(10 * one["translational_diffusion"], rel=1e-12)
    assert small["peclet_rotation"] == pytest.approx(1e-3 * one["peclet_rotation"], rel=1e-12)
    # the paper model's mobility at s = 0: its rotational mobility's largest eigenvalue, the free
    # swimmer's yaw/roll axes (x1, x2 by symmetry)
    M = brownian.Dynamics(SWIMMER).mobility(np.zeros(3), IDENTITY, np.zeros(5))
    assert one["rotational_diffusion"].max() == pytest.approx(one["kT"] * 10 * np.linalg.eigvalsh(M[3:, 3:]).max())
    assert cli.main(["scale", "--a", "1 um", "--mu", "1cP", "--T", "300K", "--f", "10Hz"]) == 0
    out = capsys.readouterr().out
    assert f"thermal.kT = {one['kT']:.6g}" in out
    for bad in (["--a", "1parsec"], ["--f", "-3Hz"], ["--T", "0K"], ["--ratio", "1"]):
        assert cli.main(["scale", *bad]) == 2
        assert bad[0] in capsys.readouterr().err


def _mean_turn(M_rr, kT, h, points=12):
    """E[exp(xi x)] of one step's rotation, xi ~ N(0, 2 kT M_rr h), by the code's composition at the nodes
    of a Gauss-Hermite product rule (points^3 nodes, exact to round-off for this smooth integrand)."""
    nodes, weights = np.polynomial.hermite_e.hermegauss(points)
    weights = weights / weights.sum()
    L = np.linalg.cholesky(2.0 * kT * h * M_rr)
    P = np.zeros((3, 3))
    for i, wi in enumerate(weights):
        for j, wj in enumerate(weights):
            for k, wk in enumerate(weights):
                xi = np.concatenate([np.zeros(3), L @ [nodes[i], nodes[j], nodes[k]]])
                x, q = np.zeros(3), IDENTITY.copy()
                brownian._compose(x, q, xi)
                P += wi * wj * wk * lie.quat_to_matrix(q)
    return P


def test_weak_order_one():
    """The scheme's weak error is first order in the step: the exact expectation of its orientation
    correlation after n steps (E[Q_n] = P(h)^n, P the one step's mean rotation by quadrature, the steps
    independent in body components) against the free body's theory halves with the step; and the
    simulated replicas follow P(h)^n within their standard error (they are that scheme)."""
    M = brownian.Dynamics(SWIMMER).mobility(np.zeros(3), IDENTITY, np.array(SHAPE))
    kT, t, axis = 0.5 / np.trace(M[3:, 3:]), 1.0, np.array([0.0, 0.0, 1.0])
    theory = brownian.orientation_correlation(M[3:, 3:], kT, axis, [t])[0]
    errors = []
    for steps in (2, 4, 8, 16):
        P = _mean_turn(M[3:, 3:], kT, t / steps)
        errors.append(abs(axis @ np.linalg.matrix_power(P, steps) @ axis - theory))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(np.abs(ratios - 2.0) < 0.15), ratios
    n, kT = 20000, 2.0 * kT  # one step at twice the temperature: a bias of 0.036 the test resolves
    trajs = ensemble(n, Hold(SHAPE[0], SHAPE[1:], unit=t), steps=1, kT=kT).advance(np.array([0.0, t]))
    seen = lie.quat_to_matrix(np.array([tr.quaternion[-1] for tr in trajs]))[:, 2, 2]
    scheme = axis @ _mean_turn(M[3:, 3:], kT, t) @ axis
    se = seen.std(ddof=1) / np.sqrt(n)
    assert abs(seen.mean() - scheme) < SIGMAS * se
    assert abs(seen.mean() - brownian.orientation_correlation(M[3:, 3:], kT, axis, [t])[0]) > SIGMAS * se


def mujoco_windows(model, *, wall=None, quaternion=(1.0, 0.0, 0.0, 0.0), windows, kT, steps=40, frame=0.0):
    """A held swimmer's thermal run in MuJoCo, one window of `steps` steps a sample: the windows' body
    increments (N, 6), the run and its scenario. frame: geometry.frame_radius."""
    scene = "" if wall is None else f"scene: {{walls: [{{point: [0, 0, {wall!r}], normal: [0, 0, 1]}}]}}\n"
    text = (
        f"geometry: {{frame_radius: {float(frame)!r}}}\n"
        f"program: {{kind: hold, s: {SHAPE[0]}, theta: {list(SHAPE[1:])}}}\nfluid: {{model: {model}}}\n"
        f"thermal: {{kT: {float(kT)!r}, seed: 11}}\nduration: {{periods: {windows}}}\n"
        "output: {samples_per_period: 1}\n"
        f"mujoco: {{steps_per_period: {steps}}}\ninitial: {{quaternion: {[float(c) for c in quaternion]}}}\n{scene}"
    )
    scn = scenario.loads(text)
    traj = runner.run(scn, "mujoco")
    Q = lie.quat_to_matrix(traj.quaternion)
    dx = np.einsum("nji,nj->ni", Q[:-1], np.diff(traj.position, axis=0))
    turn = lie.quat_multiply(lie.quat_conj(traj.quaternion[:-1]), traj.quaternion[1:])
    return np.hstack([dx, lie.rotation_vector(turn)]), traj, scn


def whitened_by_pose(increments, traj, fluid, kT, swimmer=SWIMMER):
    """Each window's increment whitened by 2 kT M tau at its own start pose (M of the fluid model)."""
    dyn = brownian.Dynamics(swimmer, fluid, kT=kT)
    z = np.empty_like(increments)
    for k, inc in enumerate(increments):
        M = dyn.mobility(traj.position[k], traj.quaternion[k], traj.shape[k])
        z[k] = np.linalg.solve(np.linalg.cholesky(2.0 * kT * M * traj.t[1]), inc)
    return z


@pytest.mark.parametrize("model", ["free_space", pytest.param("stokes", marks=pytest.mark.slow)])
def test_mujoco_fluctuation_dissipation_in_free_space(model):
    """MuJoCo's Langevin forces (2 kT R / dt on the disks) move the swimmer with covariance 2 kT M tau over
    windows of 40 steps (the matched inertia's velocity relaxes in about 4 steps: 1 % of a window's
    variance); the control: the same increments against a kT 30 % off."""
    M = brownian.Dynamics(SWIMMER).mobility(np.zeros(3), IDENTITY, np.array(SHAPE))
    kT = 0.05 / np.trace(M[3:, 3:])
    inc, traj, scn = mujoco_windows(model, windows=1000, kT=kT)
    z = whitened_by_pose(inc, traj, scn.fluid(), kT)
    assert whitened_deviation(z, np.eye(6)) < SIGMAS
    assert whitened_deviation(z, 0.7 * np.eye(6)) > SIGMAS


def test_mujoco_fluctuation_dissipation_with_the_frame(monkeypatch):
    """With the frame's rods (frame_radius 0.2: they carry 63 % of the held swimmer's translational drag)
    MuJoCo's Langevin forces, on the disks and on each rod (2 kT R_rod / dt), move it with the framed
    swimmer's covariance 2 kT M tau, the frame in M (the analytic backend's mobility): 1.8 standard errors
    over 600 windows. Controls, each 11 standard errors off: the frameless mobility, and the run without
    the rods' own noise (their drag without its fluctuations: too cold)."""
    framed = Swimmer(frame_radius=0.2)
    M = brownian.Dynamics(framed).mobility(np.zeros(3), IDENTITY, np.array(SHAPE))
    kT = 0.05 / np.trace(M[3:, 3:])
    inc, traj, scn = mujoco_windows("free_space", windows=600, kT=kT, frame=0.2)
    assert scn.swimmer.frame_radius == 0.2
    z = whitened_by_pose(inc, traj, scn.fluid(), kT, framed)
    assert whitened_deviation(z, np.eye(6)) < SIGMAS
    assert whitened_deviation(whitened_by_pose(inc, traj, scn.fluid(), kT), np.eye(6)) > SIGMAS
    monkeypatch.setattr(thermal.Langevin, "_rod_noise", lambda self, m, data, w: None)
    cold, traj, _ = mujoco_windows("free_space", windows=600, kT=kT, frame=0.2)
    assert whitened_deviation(whitened_by_pose(cold, traj, scn.fluid(), kT, framed), np.eye(6)) > SIGMAS


@pytest.mark.slow
def test_mujoco_fluctuation_dissipation_with_the_frame_coupled_in_stokes():
    """In stokes the frame's rods are coupled with the disks: the disks' noise carries the rods' resistive
    part and the rods keep only their spin's (mj.thermal.noise_resistance, rod_roots). Over 600 windows the
    held swimmer moves with the coupled framed swimmer's covariance 2 kT M tau (the analytic backend's
    mobility, the same fluid): 1.9 standard errors. Control: the mobility with the rods resistive and
    uncoupled (the frame's drag three times too large) is 13 standard errors off."""
    framed = Swimmer(frame_radius=0.2)
    fluid = fluids.make("stokes", mu=1.0, swimmer=framed)
    M = brownian.Dynamics(framed, fluid).mobility(np.zeros(3), IDENTITY, np.array(SHAPE))
    kT = 0.05 / np.trace(M[3:, 3:])
    inc, traj, scn = mujoco_windows("stokes", windows=600, kT=kT, frame=0.2)
    assert scn.fluid().couples_frame
    assert whitened_deviation(whitened_by_pose(inc, traj, scn.fluid(), kT, framed), np.eye(6)) < SIGMAS
    resistive = fluids.make("stokes", mu=1.0)
    resistive.frame_radius = 0.2  # the rods' resistive drag on the frameless disks', as before the coupling
    assert whitened_deviation(whitened_by_pose(inc, traj, resistive, kT, framed), np.eye(6)) > SIGMAS


@pytest.mark.slow
def test_mujoco_long_time_diffusion_in_free_space():
    """MuJoCo's passive swimmer over 3000 windows of one time unit (a rotational time of about two): the
    centre of mobility's mean-square displacement a window is 2 kT tr(M_tt) tau about it, and each body
    axis's correlation over a window u(t + tau) . u(t) follows the rotational mobility's eigenvalues, within
    5 standard errors of the windows' scatter (fixed seed; a false alarm below 1e-6 per check). The time
    step leaves a bias in the displacement: -5.3 %, -1.8 %, +0.6 % at 40, 80, 160 steps a window (3.7, 1.3,
    0.4 standard errors), so 80. Control: a kT 30 % off is rejected by 20 standard errors."""
    M = brownian.Dynamics(SWIMMER).mobility(np.zeros(3), IDENTITY, np.array(SHAPE))
    kT = 0.5 / np.trace(M[3:, 3:])
    _, traj, _ = mujoco_windows("free_space", windows=3000, kT=kT, steps=80)
    tau, Q = traj.t[1], lie.quat_to_matrix(traj.quaternion)
    r = brownian.centre_of_mobility(M)
    centre = traj.position + np.einsum("tij,j->ti", Q, r)
    square = (np.diff(centre, axis=0) ** 2).sum(axis=1)
    mean, se = square.mean(), square.std(ddof=1) / np.sqrt(square.size)
    theory = 2.0 * kT * np.trace(brownian.moved(M, r)[:3, :3]) * tau
    assert abs(mean - theory) < SIGMAS * se and abs(mean - 0.7 * theory) > SIGMAS * se
    for axis in np.eye(3):
        seen = ((Q[1:] @ axis) * (Q[:-1] @ axis)).sum(axis=1)
        expected = brownian.orientation_correlation(M[3:, 3:], kT, axis, [tau])[0]
        assert abs(seen.mean() - expected) < SIGMAS * seen.std(ddof=1) / np.sqrt(seen.size)


def test_mujoco_seed_is_a_run_bit_for_bit():
    """In MuJoCo too a seed is a run: twice the same, streamed the same, another seed another run; at
    the micro scale in SI units (a = 1 um, water, 10 Hz, kT at 300 K) the run is the unit run rescaled,
    in both backends."""
    kT = brownian.scales(1.0e-6, 1.0e-3, 300.0, 10.0)["kT"]  # 0.414: water at 300 K, a = 1 um, 10 Hz
    text = (
        "program: {kind: continuous, omega: 6.283185307179586, s0: 2.5, k: 2}\n"
        f"thermal: {{kT: {kT!r}, seed: 5}}\nduration: {{periods: 2}}\n"
    )
    scn = scenario.loads(text)
    a, b = runner.run(scn, "mujoco"), runner.run(scn, "mujoco")
    assert np.array_equal(a.position, b.position) and np.array_equal(a.quaternion, b.quaternion)
    pieces = list(runner.stream(scn, "mujoco", every=10))  # MuJoCo cuts at its rollout calls: here one
    assert np.array_equal(np.vstack([pieces[0].position] + [p.position[1:] for p in pieces[1:]]), a.position)
    assert not np.allclose(runner.run(scn.with_overrides({"thermal.seed": 6}), "mujoco").position, a.position)
    si = scn.with_overrides(
        {
            "geometry": {"a": 1.0e-6, "b": 5.0e-6, "l": 5.0e-6},
            "fluid.mu": 1.0e-3,
            "program.omega": 20 * np.pi,
            "program.s0": 2.5e-6,
            "thermal.kT": brownian.BOLTZMANN * 300.0,
        }
    )
    for backend in ("mujoco", "analytic"):
        unit, micro = runner.run(scn, backend), runner.run(si, backend)
        assert np.allclose(micro.position / 1e-6, unit.position, rtol=0, atol=1e-9), backend
        assert np.allclose(micro.t * 10.0, unit.t, rtol=1e-12)


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
def test_environments_take_thermal_noise(backend):
    """PointToPoint with thermal noise: an episode is its reset seed's (the same seed, the same path; another
    seed, another path), the goals are those without noise, and bad thermal settings are refused."""
    from quadroar_mj.envs import core, policy

    def path(env, seed):
        env.reset(seed=seed)
        planner = policy.ClosedLoop(env)
        for _ in range(4):
            env.step(planner(env))
        return env.goal.copy(), env.position.copy()

    hot = core.PointToPointEnv(action="discrete", backend=backend, thermal={"kT": 0.05})
    cold = core.PointToPointEnv(action="discrete", backend=backend)
    goal, first = path(hot, 3)
    again = path(hot, 3)
    assert np.array_equal(goal, again[0]) and np.array_equal(first, again[1])
    assert not np.allclose(path(hot, 4)[1], first)
    cold_goal, still = path(cold, 3)
    assert np.array_equal(cold_goal, goal) and not np.allclose(still, first)
    with pytest.raises(ValueError, match="thermal.kT"):
        core.PointToPointEnv(action="discrete", backend=backend, thermal={"kT": -1.0})


def test_ensemble_command_dataset_statistics_and_plot(tmp_path, capsys):
    """quadroar ensemble: replicas on the sweep engine, one dimension thermal.seed, each replica the run of
    its seed (bit for bit), the statistics those of the replicas' samples, and quadroar plot draws them; a
    scenario without thermal noise is refused naming the key."""
    from quadroar_mj import cli
    from quadroar_mj.sweeps import ensemble

    path = tmp_path / "hot.yaml"
    path.write_text(
        f"program: {{kind: hold, s: {SHAPE[0]}, theta: {list(SHAPE[1:])}}}\nthermal: {{kT: 500.0, seed: 0}}\n"
        "duration: {periods: 1}\noutput: {samples_per_period: 8}\n"
    )
    out = tmp_path / "ens.zarr"
    assert (
        cli.main(["ensemble", str(path), "-n", "4", "--first-seed", "3", "-o", str(out), "--workers", "1", "-q"]) == 0
    )
    assert "mean velocity" in capsys.readouterr().out
    ds = ensemble.open_dataset(out)
    assert list(ds["thermal.seed"].values) == [3, 4, 5, 6]
    scn = scenario.load(str(path))
    runs = [runner.run(scn.with_overrides({"thermal.seed": s})) for s in (3, 4, 5, 6)]
    assert np.array_equal(ds["trajectory_position"].values, np.array([r.position for r in runs]))
    stats = ensemble.statistics(runs[0].t, np.array([r.position for r in runs]), np.array([r.quaternion for r in runs]))
    for name, value in stats.items():
        assert np.allclose(ds[name].values, value, rtol=1e-12, atol=0), name
    assert stats["orientation_correlation"][-1].min() < 0.99  # the noise turned them
    assert cli.main(["plot", str(out), "-o", str(tmp_path / "ens.png")]) == 0 and (tmp_path / "ens.png").stat().st_size
    code = cli.main(["ensemble", "fig4_k2", "-n", "4", "-o", str(tmp_path / "cold.zarr"), "-q"])
    assert code == 2 and "thermal" in capsys.readouterr().err
    code = cli.main(["ensemble", "sediment", "-n", "100000", "-o", str(tmp_path / "huge.zarr"), "-q"])
    err = capsys.readouterr().err
    assert (
        code == 2
        and "replicas:" in err
        and len(err.strip().splitlines()) == 1
        and not (tmp_path / "huge.zarr").exists()
    )


def test_active_and_thermal_mean_is_the_deterministic_motion():
    """A swimming Quadroar (the paper's k = 2 gait, four periods) with thermal noise: the replicas' mean
    displacement equals the noiseless one within its standard error (the noise is a fifth of the motion,
    the attitude decorrelating by 0.5 % over the run); the control: a motion 10 % shorter is rejected."""
    program = Continuous.from_k(omega=2 * np.pi, s0=2.5, k=2)
    t = np.array([0.0, 4.0])
    cold = analytic.integrate(SWIMMER, program, t).position[-1]
    M = brownian.Dynamics(SWIMMER).mobility(np.zeros(3), IDENTITY, np.zeros(5))
    kT = (0.2 * np.linalg.norm(cold)) ** 2 / (2 * np.trace(M[:3, :3]) * t[-1])
    trajs = ensemble(2000, program, steps=64, kT=kT).advance(t)
    moves = np.array([tr.position[-1] for tr in trajs])
    mean, se = moves.mean(axis=0), moves.std(axis=0, ddof=1) / np.sqrt(len(moves))
    assert kT * np.trace(M[3:, 3:]) * t[-1] < 0.01  # the attitude barely decorrelates
    assert np.all(np.abs(mean - cold) < SIGMAS * se), (mean, cold, se)
    assert np.any(np.abs(mean - 0.9 * cold) > SIGMAS * se)
