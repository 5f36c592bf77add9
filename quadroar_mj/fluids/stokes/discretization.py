"""The Stokes model's discretization: the densities' polynomial basis on a disk (with the edge singularity
built in), the quadrature rules, the moments and the exact self block of an isolated disk."""

from __future__ import annotations

import dataclasses
import functools
import math
import types

import numpy as np

#: Polynomial degree of the density on each disk unless a scenario says otherwise (fluid.resolution):
#: the interaction part within 1e-4 of its converged value at b/a >= 3 (docs/stokes.md).
DEFAULT_DEGREE = 2


#: The same near no-slip walls (stokes_walls.py), where the film between disk and wall needs more: every
#: entry of R within 0.3 % of its converged value at rim gaps >= 0.1 a.
DEFAULT_WALL_DEGREE = 6


#: The smallest centre distance between two disks (in radii of equal disks) from which the default rule
#: between them (Resolution.rule, fixed by the degree) keeps their interaction part of R within 1e-4 of its
#: converged value: the worst over the rims facing in one plane, one disk turned about the line of their
#: centres (to a right angle) and both tilted across it (docs/stokes.md). Nearer, the solver takes a rule
#: that resolves the gap (solver.near_pair_block); near walls the check stops here.
PLAIN_REACH = types.MappingProxyType(
    {1: 8.0, 2: 4.0, 3: 3.5, 4: 3.0, 5: 3.0, 6: 2.75, 7: 2.5, 8: 2.5, 9: 3.0, 10: 3.0, 11: 3.0}
)


#: The same in free space, where the rule between close disks resolves their gap (solver.near_pair_block):
#: from here on the degree itself is within 1e-4, the worst of the same orientations against degree 8 (for
#: degrees up to 8) or 11 on that rule refined twice, plus that degree's own error estimated from its last
#: steps. Nearer, the degree limits, not the rule: with one disk turned about the line of centres the error
#: falls by only about 0.6 a degree; degree 8 is 3.8e-4 off at 2.2 a, degree 11 8.2e-5; at 2.05 a even
#: degree 11 is about 3e-3 off (tests/test_stokes_near.py).
NEAR_REACH = types.MappingProxyType(
    {1: 8.0, 2: 4.0, 3: 3.0, 4: 2.75, 5: 2.6, 6: 2.45, 7: 2.35, 8: 2.3, 9: 2.25, 10: 2.25, 11: 2.2}
)


#: The highest degree offered: past it the self block's fit (interior points, 1e-12 checks) loses its
#: round-off accuracy (an asymmetry of 1.2e-12 at 12 on the Legendre basis).
MAX_DEGREE = 11


@dataclasses.dataclass(frozen=True)
class Resolution:
    """How finely the disks' force densities are resolved.

    degree: total polynomial degree of the density on each disk (0 resolves no interaction, 1 the
    leading one, each step up adds accuracy geometrically); radial, angular: the product rule's points
    per disk for the blocks between disks (defaults grow with the degree; at the default degree 2 with
    neither given, the 12-point symmetric rule of the same exactness, symmetric_rule).
    """

    degree: int = DEFAULT_DEGREE
    radial: int | None = None
    angular: int | None = None

    def __post_init__(self):
        if not isinstance(self.degree, int) or isinstance(self.degree, bool) or not 1 <= self.degree <= MAX_DEGREE:
            raise ValueError(
                f"the Stokes resolution (polynomial degree) must be an integer from 1 to {MAX_DEGREE}, "
                f"got {self.degree!r}"
            )
        for name in ("radial", "angular"):
            value = getattr(self, name)
            if value is not None and (not isinstance(value, int) or value < 2):
                raise ValueError(f"Resolution.{name} must be an integer >= 2, got {value!r}")

    @property
    def points(self) -> tuple[int, int]:
        """(radial, angular) of the product rule (disk_rule) for the blocks between disks, exact for the
        polynomials of degree <= 2 degree + 3."""
        return (self.radial or self.degree // 2 + 1, self.angular or 2 * self.degree + 4)

    def rule(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(xi, eta, w) on the unit disk for the blocks between disks: disk_rule(*points); at degree 2 with
        no points given, symmetric_rule(), as exact on 12 points as the product rule is on 16."""
        if self.degree == 2 and self.radial is None and self.angular is None:
            return symmetric_rule()
        return disk_rule(*self.points)


def _monomials(degree: int) -> list[tuple[int, int]]:
    return [(i, d - i) for d in range(degree + 1) for i in range(d, -1, -1)]


#: From this degree on the basis is built from products of Legendre polynomials L_i(xi) L_j(eta) (the same
#: span as the monomials), orthonormalised twice: the monomials' Gram matrix is too ill-conditioned there
#: for the self block's 1e-12 checks (an asymmetry of 2e-12 at degree 9, 3.5e-10 at 12). Below it the
#: monomials stay, so that every result there is unchanged.
LEGENDRE_FROM = 9


def _legendre(degree: int, x: np.ndarray) -> list[np.ndarray]:
    out = [np.ones_like(x), x]
    for k in range(1, degree):
        out.append(((2 * k + 1) * x * out[k] - k * out[k - 1]) / (k + 1))
    return out[: degree + 1]


def _monomial_values(degree: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The basis' building blocks at (x, y): monomials x^i y^j, or from LEGENDRE_FROM on L_i(x) L_j(y)."""
    if degree >= LEGENDRE_FROM:
        lx, ly = _legendre(degree, x), _legendre(degree, y)
        return np.stack([lx[i] * ly[j] for i, j in _monomials(degree)], axis=-1)
    xs, ys = [np.ones_like(x)], [np.ones_like(y)]
    for _ in range(degree):  # the powers by products: numpy's x**i is a pow() call per element
        xs.append(xs[-1] * x)
        ys.append(ys[-1] * y)
    return np.stack([xs[i] * ys[j] for i, j in _monomials(degree)], axis=-1)


def disk_rule(radial: int, angular: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points (xi, eta) and weights w on the unit disk with sum w g = int g (1 - rho^2)^-1/2 dA.

    With v = sqrt(1 - rho^2), rho d rho / sqrt(1 - rho^2) = -dv: the weight disappears, and the angular
    mean of a smooth function on the disk is even in rho, so a function of v^2. The radial points are the
    positive nodes of the 2 * radial point Gauss-Legendre rule in v (exact for even polynomials in rho of
    degree < 4 radial), the angle trapezoidal (exact for trigonometric polynomials of order < angular).
    """
    v, wv = np.polynomial.legendre.leggauss(2 * radial)
    keep = v > 0
    rho = np.sqrt(1.0 - v[keep] ** 2)
    w_rho = wv[keep]
    phi = (np.arange(angular) + 0.5) * (2.0 * np.pi / angular)
    r, p = np.meshgrid(rho, phi, indexing="ij")
    w = np.outer(w_rho, np.full(angular, 2.0 * np.pi / angular))
    return (r * np.cos(p)).ravel(), (r * np.sin(p)).ravel(), w.ravel()


@functools.cache
def symmetric_rule() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points (xi, eta) and weights w of a 12-point rule with sum w g = int g (1 - rho^2)^-1/2 dA for every
    polynomial g of degree <= 7, as disk_rule(2, 8) is on 16 points.

    The rule has the symmetry of the square: a ring of four points on the diagonals (radius R, weight w_d)
    and two rings of four on the axes. By Sobolev's theorem it is exact to degree 7 if it is exact for the
    square's invariants of degree <= 7: 1, rho^2, rho^4, rho^6, x^2 y^2 and x^2 y^2 rho^2. The last two
    vanish on the axes, so they fix the diagonal ring: w_d R^4 = mu_2 / 8 and w_d R^6 = mu_3 / 8, with
    mu_k = int rho^2k (1 - rho^2)^-1/2 dA = pi B(k + 1, 1/2). What the ring leaves of mu_0..mu_3 is a
    two-point Gauss rule in t = r^2 for the axis rings; its nodes come out inside the disk and all weights
    positive."""
    mu = [math.pi * math.gamma(k + 1) * math.sqrt(math.pi) / math.gamma(k + 1.5) for k in range(4)]
    R2 = mu[3] / mu[2]
    wd = mu[2] / (8.0 * R2 * R2)
    m = [(mu[k] - 4.0 * wd * R2**k) / 4.0 for k in range(4)]  # per point of the two axis rings
    # the monic orthogonal polynomial t^2 + c1 t + c0 of the residual moments, its roots the nodes
    c1, c0 = np.linalg.solve([[m[1], m[0]], [m[2], m[1]]], [-m[2], -m[3]])
    t = np.sort(np.roots([1.0, c1, c0]).real)
    wa = np.linalg.solve([[1.0, 1.0], t], m[:2])
    if not (np.all((t > 0) & (t < 1)) and np.all(wa > 0) and 0 < R2 < 1):
        raise ArithmeticError("the symmetric disk rule came out with points outside the disk or negative weights")
    quarter = np.arange(4) * (np.pi / 2.0)
    radius = np.concatenate([np.full(4, math.sqrt(t[0])), np.full(4, math.sqrt(t[1])), np.full(4, math.sqrt(R2))])
    angle = np.concatenate([quarter, quarter, quarter + np.pi / 4.0])
    w = np.concatenate([np.full(4, wa[0]), np.full(4, wa[1]), np.full(4, wd)])
    return radius * np.cos(angle), radius * np.sin(angle), w


def _fine_rule(degree: int):
    """A rule that integrates every product of two basis polynomials to round-off."""
    return disk_rule(degree + 2, 2 * degree + 4)


@functools.cache
def basis(degree: int) -> np.ndarray:
    """Coefficients C (monomials, K) of the orthonormal basis: P = monomials(xi, eta) @ C (Legendre
    products from LEGENDRE_FROM on), with
    int P_i P_j (1 - rho^2)^-1/2 dA = delta_ij; P_0 = (2 pi)^-1/2 and degree d spans degree <= d."""
    x, y, w = _fine_rule(degree)
    V = _monomial_values(degree, x, y)
    L = np.linalg.cholesky(V.T @ (w[:, None] * V))
    C = np.linalg.inv(L).T
    if degree >= LEGENDRE_FROM:  # once more: orthonormal to round-off (3e-15 at degree 8 this way, not 2.4e-11)
        P = V @ C
        C = C @ np.linalg.inv(np.linalg.cholesky(P.T @ (w[:, None] * P))).T
    return C


@functools.cache
def default_points(degree: int) -> tuple[int, int]:
    """Resolution(degree).points, cached."""
    return Resolution(degree).points


def basis_values(degree: int, xi: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """P_i(xi, eta) for points (...,) -> (..., K)."""
    return _monomial_values(degree, np.asarray(xi, dtype=float), np.asarray(eta, dtype=float)) @ basis(degree)


@functools.cache
def moments(degree: int) -> np.ndarray:
    """(3, K): int P_i (1, xi, eta) (1 - rho^2)^-1/2 dA on the unit disk (the rigid motions' moments).
    By orthogonality (1 is P_0 times a constant, xi and eta lie in the span of P_0, P_1, P_2) the moments
    of 1 vanish for i >= 1 and those of xi and eta for i >= 3: they are set to exact zeros, so that the
    loads of the higher densities are structurally zero (cholesky_solve_gram skips them)."""
    x, y, w = _fine_rule(degree)
    P = basis_values(degree, x, y)
    out = np.stack([w @ P, (w * x) @ P, (w * y) @ P])
    out[0, 1:] = 0.0
    out[1:, 3:] = 0.0
    return out


@functools.cache
def self_block(degree: int) -> np.ndarray:
    """The Galerkin self block (3K, 3K) of the unit disk in unit viscosity, rows (alpha, i), alpha the
    disk axis: A_(alpha i),(beta j) = int int P_i e_alpha . S(x - y) e_beta P_j w(x) w(y) dA_x dA_y, w the
    edge weight. Raises if the velocity of a basis density fails to be a polynomial of its degree on the
    disk (the mapping property this rests on) to 1e-12, or if the block, symmetric in exact arithmetic,
    comes out asymmetric beyond 1e-12."""
    K = basis(degree).shape[1]
    g, wg = np.polynomial.legendre.leggauss(degree + 14)
    n_theta = 256
    theta = (np.arange(n_theta) + 0.5) * (2.0 * np.pi / n_theta)
    e = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    # the direction tensor I + r^ r^T of the Stokeslet for in-plane r^ (the normal component is 1/r alone)
    Mdir = np.zeros((n_theta, 3, 3))
    Mdir[:, 0, 0] = 1.0 + e[:, 0] ** 2
    Mdir[:, 1, 1] = 1.0 + e[:, 1] ** 2
    Mdir[:, 0, 1] = Mdir[:, 1, 0] = e[:, 0] * e[:, 1]
    Mdir[:, 2, 2] = 1.0
    # interior fit points, well away from the rim where the polar integral is hardest
    rr, _ = np.polynomial.legendre.leggauss(degree + 2)
    rr = 0.4 * (rr + 1.0)
    ang = np.arange(2 * degree + 3) * (2.0 * np.pi / (2 * degree + 3))
    X = np.array([(r * math.cos(p), r * math.sin(p)) for r in rr for p in ang])
    # the polar integrals of the building blocks (monomials or Legendre products), a few fit points at a
    # time (the arrays stay near 10 MB); the basis' coefficients are applied once, after the sums
    G = np.empty((X.shape[0], n_theta, K))
    chunk = max(1, 2**20 // (n_theta * g.size * K))
    for start in range(0, X.shape[0], chunk):
        x = X[start : start + chunk, None, :]  # (c, 1, 2)
        # along direction theta from x the disk ends at r = L; (1 - |y|^2) = (L - r)(r + L')
        xr = np.einsum("ctd,td->ct", np.broadcast_to(x, (x.shape[0], n_theta, 2)), e)
        root = np.sqrt(xr**2 + 1.0 - (x[:, :, 0] ** 2 + x[:, :, 1] ** 2))
        L, Lp = root - xr, root + xr
        g0 = np.arcsin(np.sqrt(Lp / (L + Lp)))
        span = (np.pi / 2.0 - g0)[..., None]
        gam = g0[..., None] + 0.5 * (g + 1.0) * span
        r = (L + Lp)[..., None] * np.sin(gam) ** 2 - Lp[..., None]  # (c, t, g)
        V = _monomial_values(degree, x[:, :, :1] + r * e[:, :1], x[:, :, 1:] + r * e[:, 1:])
        # dA / r = dr dtheta, and dr / sqrt((L - r)(r + L')) = 2 dgamma
        G[start : start + chunk] = np.einsum("ctg,ctgk->ctk", wg * span, V)
    G = (G @ basis(degree)) * (2.0 * np.pi / n_theta)
    U = np.einsum("tab,xtk->xabk", Mdir, G) / (8.0 * np.pi)
    P = basis_values(degree, X[:, 0], X[:, 1])
    flat = U.reshape(X.shape[0], -1)
    coef = np.linalg.lstsq(P, flat, rcond=None)[0]
    misfit = np.abs(P @ coef - flat).max() / np.abs(flat).max()
    if misfit > 1e-12:
        raise ArithmeticError(f"the disk's self block did not fit its polynomials (residual {misfit:.2e})")
    A = coef.reshape(K, 3, 3, K).transpose(1, 0, 2, 3).reshape(3 * K, 3 * K)
    asymmetry = np.abs(A - A.T).max() / np.abs(A).max()
    if asymmetry > 1e-12:
        raise ArithmeticError(f"the disk's self block came out asymmetric ({asymmetry:.2e})")
    return 0.5 * (A + A.T)
