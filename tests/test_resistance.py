"""The resistive model against the paper: printed K_n, Appendix A, and every closed form of section III."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quadroar_mj import resistance
from quadroar_mj.swimmer import FRONT_SIGN, ParameterError, Swimmer

GEOMETRIES = [
    Swimmer(),
    Swimmer(a=0.5, b=3.0, l=7.0),
    Swimmer(a=2.0, b=4.5, l=3.0, mu=2.5),
    Swimmer(a=0.1, b=10.0, l=1.0, mu=0.01),
]
ANGLES = np.linspace(-1.4, 1.4, 7)


def rel(x, y):
    return abs(x - y) / max(abs(y), 1e-300)


def twist(sw, shape, rates):
    return resistance.body_twist(sw, np.array(shape, float), np.array(rates, float))


@pytest.mark.parametrize("theta", [-2.0, -0.3, 0.0, 0.7, math.pi / 2, 2.9])
def test_disk_tensor_is_the_printed_K_n(theta):
    sw = Swimmer(a=1.7, mu=0.6)
    c, s = math.cos(2 * theta), math.sin(2 * theta)
    printed = sw.mu * 8 * sw.a / 3 * np.array([[5 - c, 0, s], [0, 4, 0], [s, 0, 5 + c]])
    block = resistance.disk_tensors(sw, theta)
    np.testing.assert_allclose(block[:3, :3], printed, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(block[3:, 3:], sw.mu * 32 / 3 * sw.a**3 * np.eye(3), rtol=1e-14)
    assert not block[:3, 3:].any() and not block[3:, :3].any()


def test_grand_system_matches_appendix_A():
    """Rebuild C_ab and f_a from the paper's index formulas (body components, R = I) and compare."""
    sw = Swimmer(a=0.8, b=4.0, l=6.0, mu=1.3)
    shape = np.array([0.7, 0.3, -1.1, 2.0, 0.4])
    rates = np.array([0.9, -0.2, 0.5, 1.3, -0.8])
    eps = np.zeros((3, 3, 3))
    eps[0, 1, 2] = eps[1, 2, 0] = eps[2, 0, 1] = 1
    eps[0, 2, 1] = eps[2, 1, 0] = eps[1, 0, 2] = -1
    r = sw.disk_positions(shape[0])
    K = np.array([resistance.disk_tensors(sw, th)[:3, :3] for th in shape[1:]]) / sw.mu
    G = 32 * sw.a**3 / 3
    ldot = FRONT_SIGN * rates[0]
    C11 = K.sum(0)
    C12 = np.einsum("nik,nm,mkj->ij", K, r, eps)
    C21 = np.einsum("imk,nm,nkl->il", eps, r, K)
    C22 = 4 * G * np.eye(3) + np.einsum("imk,ljp,nm,np,nkl->ij", eps, eps, r, r, K)
    f1 = -np.einsum("ni,n->i", K[:, :, 0], ldot)
    f2 = -(G * rates[1:].sum() * np.eye(3)[1] + np.einsum("n,nj,nk,ijk->i", ldot, r, K[:, :, 0], eps))
    A, f = resistance.grand_resistance(sw, shape, rates)
    paper = sw.mu * np.block([[C11, C12], [C21, C22]])
    np.testing.assert_allclose(A, paper, rtol=1e-13, atol=1e-12 * np.abs(paper).max())
    np.testing.assert_allclose(f, sw.mu * np.concatenate([f1, f2]), rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("sw", GEOMETRIES)
def test_direct_stroke(sw):
    for s in (0.0, 0.3 * sw.l):
        xi = twist(sw, [s, 0, 0, math.pi / 2, -math.pi / 2], [1.0, 0, 0, 0, 0])
        assert rel(xi[0], 1 / 5) < 1e-12
        assert np.abs(xi[1:]).max() < 1e-12


@pytest.mark.parametrize("sw", GEOMETRIES)
@pytest.mark.parametrize("th0", ANGLES)
def test_transverse_stroke(sw, th0):
    xi = twist(sw, [0.2 * sw.l, -th0, -th0, th0, th0], [1.3, 0, 0, 0, 0])
    expected = math.sin(2 * th0) / (5 + math.cos(2 * th0)) * 1.3
    assert abs(xi[2] - expected) < 1e-12 * max(abs(expected), 1)
    assert np.abs(xi[[0, 1, 3, 4, 5]]).max() < 1e-12


def test_transverse_maximum():
    sw = Swimmer()
    th_star = 0.5 * math.acos(-1 / 5)
    peak = twist(sw, [0, -th_star, -th_star, th_star, th_star], [1, 0, 0, 0, 0])[2]
    assert rel(peak, math.sqrt(6) / 12) < 1e-12
    for th in np.linspace(0.01, math.pi / 2 - 0.01, 200):
        assert twist(sw, [0, -th, -th, th, th], [1, 0, 0, 0, 0])[2] <= peak * (1 + 1e-13)


@pytest.mark.parametrize("sw", GEOMETRIES)
def test_yaw(sw):
    a, b, l = sw.a, sw.b, sw.l
    for s in (0.0, -0.2 * (l - a), 0.5 * l):
        xi = twist(sw, [s, -math.pi / 2, 0, 0, math.pi / 2], [0.8, 0, 0, 0, 0])
        expected = b / (5 * b**2 + 4 * a**2 + 4 * (l + s) ** 2) * 0.8
        assert rel(xi[5], expected) < 1e-12
        assert np.abs(xi[:5]).max() < 1e-12 * abs(expected) * 100


@pytest.mark.parametrize("sw", GEOMETRIES)
@pytest.mark.parametrize("th0", ANGLES[ANGLES != 0])
def test_roll(sw, th0):
    a, b = sw.a, sw.b
    xi = twist(sw, [0.1 * sw.l, -th0, th0, th0, -th0], [1.0, 0, 0, 0, 0])
    expected = b * math.sin(2 * th0) / (4 * a**2 + b**2 * (5 + math.cos(2 * th0)))
    assert rel(xi[3], expected) < 1e-12
    assert np.abs(xi[[0, 1, 2, 4, 5]]).max() < 1e-12 * abs(expected)


def test_roll_maximum():
    sw = Swimmer(a=1.0, b=3.0)
    a, b = sw.a, sw.b
    th_star = 0.5 * math.acos(-2 * b**2 / (8 * a**2 + 10 * b**2))
    peak = twist(sw, [0, -th_star, th_star, th_star, -th_star], [1, 0, 0, 0, 0])[3]
    # The paper prints b sqrt(X) / (8a^4 + 10a^2b^2 + 12b^4), X = 4a^4 + 10a^2b^2 + 6b^4; maximising its
    # own Omega_1 over th0 gives b / (2 sqrt X) = b sqrt(X) / (8a^4 + 20a^2b^2 + 12b^4): the printed 10 is a
    # typo for 20 (both agree to O(a^2/b^2), the paper's sqrt(6)/12 nu_s/b).
    X = 4 * a**4 + 10 * a**2 * b**2 + 6 * b**4
    closed = b * math.sqrt(X) / (8 * a**4 + 20 * a**2 * b**2 + 12 * b**4)
    assert rel(peak, closed) < 1e-12
    assert rel(peak * b, math.sqrt(6) / 12) < 2 * (a / b) ** 2


@pytest.mark.parametrize("sw", GEOMETRIES)
@pytest.mark.parametrize("th1", ANGLES)
def test_pitch(sw, th1):
    a, l, s, nu = sw.a, sw.l, 0.25 * sw.l, 0.7
    xi = twist(sw, [s, th1, th1, th1, th1], [0, nu, nu, nu, nu])
    expected = -4 * a**2 * nu / (4 * a**2 + (l + s) ** 2 * (5 + math.cos(2 * th1)))
    assert rel(xi[4], expected) < 1e-12
    assert np.abs(xi[[0, 1, 2, 3, 5]]).max() < 1e-12 * abs(expected)


def test_no_side_slip():
    """The x2 force of K_n l_n' e1 vanishes for every disk: no stroke moves the swimmer along x2."""
    sw = Swimmer()
    rng = np.random.default_rng(0)
    for _ in range(50):
        shape = np.concatenate([[rng.uniform(-1, 3)], rng.uniform(-np.pi, np.pi, 4)])
        assert abs(twist(sw, shape, [1, 0, 0, 0, 0])[1]) < 1e-13


swimmers = st.builds(
    lambda a, bf, lf, mu: Swimmer(a=a, b=a * bf, l=a * lf, mu=mu),
    st.floats(0.05, 5.0),
    st.floats(1.05, 20.0),
    st.floats(1.05, 20.0),
    st.floats(1e-3, 1e3),
)
angles = st.lists(st.floats(-math.pi, math.pi), min_size=4, max_size=4)


@settings(max_examples=200, deadline=None)
@given(sw=swimmers, frac=st.floats(0.0, 1.0), th=angles)
def test_grand_resistance_symmetric_positive_definite(sw, frac, th):
    s = sw.stroke_min + frac * (sw.stroke_max - sw.stroke_min)
    A, _ = resistance.grand_resistance(sw, np.array([s, *th]))
    scale = np.abs(A).max()
    np.testing.assert_allclose(A, A.T, atol=1e-13 * scale)
    assert np.linalg.eigvalsh(A).min() > 0


@settings(max_examples=200, deadline=None)
@given(sw=swimmers, frac=st.floats(0.0, 1.0), th=angles, rates=st.lists(st.floats(-10, 10), min_size=5, max_size=5))
def test_dissipation_nonnegative_and_balance(sw, frac, th, rates):
    s = sw.stroke_min + frac * (sw.stroke_max - sw.stroke_min)
    shape, rates = np.array([s, *th]), np.array(rates)
    xi = resistance.body_twist(sw, shape, rates)
    power = resistance.dissipation(sw, shape, rates, xi)
    assert power >= 0
    # The solved twist balances force and torque: the total wrench on the swimmer vanishes.
    r = sw.disk_positions(s)
    total = np.zeros(6)
    for n, d in enumerate(resistance.disk_twists(sw, shape, rates, xi)):
        w = -resistance.disk_tensors(sw, th[n]) @ d
        total[:3] += w[:3]
        total[3:] += w[3:] + np.cross(r[n], w[:3])
    scale = max(power, 1e-300) ** 0.5 * (sw.mu * sw.a * (sw.l + sw.b + sw.stroke_max)) ** 0.5 + 1e-300
    assert np.abs(total).max() <= 1e-10 * max(scale, np.abs(rates).max() * sw.mu * sw.a * sw.l**2)


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"a": 0}, "geometry.a"),
        ({"a": -1}, "geometry.a"),
        ({"mu": 0}, "fluid.mu"),
        ({"b": float("nan")}, "geometry.b"),
        ({"a": 5.0, "b": 5.0}, "geometry.a"),
        ({"a": 2.0, "l": 1.5}, "geometry.a"),
        ({"stroke_min": -4.5}, "geometry.stroke_min"),
        ({"stroke_min": 0.5}, "geometry.stroke_min"),
        ({"l": "5"}, "geometry.l"),
    ],
)
def test_impossible_geometry_rejected(kwargs, key):
    with pytest.raises(ParameterError) as err:
        Swimmer(**kwargs)
    assert err.value.key == key


def test_swimmer_is_immutable():
    sw = Swimmer()
    with pytest.raises(AttributeError):
        sw.a = 2.0
