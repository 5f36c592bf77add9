"""The Stokes model near walls: each disk's degree and quadrature rule from its rim gap and tilt to the
nearest wall (refined, or graded towards the rim point nearest the wall)."""

from __future__ import annotations

import math

import numpy as np

from ... import jit
from ...walls import rim_gap
from . import discretization

#: Rim gaps (in radii) that set a disk's degree near walls (disk_degree): the full degree in the film, one less
#: to NEAR, two less to MIDDLE, four less beyond.
FILM, NEAR, MIDDLE = 0.15, 0.4, 2.0


#: From this rim gap (radii) to MIDDLE a tilted disk (nearest_wall) takes one degree less (disk_degree).
TILTED_FROM = 0.3


#: The free-space degree (discretization.DEFAULT_DEGREE), a constant of the compiled code.
_FAR_DEGREE = discretization.DEFAULT_DEGREE


#: discretization.LEGENDRE_FROM, a constant of the compiled code (disk_points).
_LEGENDRE_FROM = discretization.LEGENDRE_FROM


@jit.kernel
def disk_degree(top, gap, tilted=False):
    """The density's degree on a disk `gap` radii from the nearest wall, at resolution `top`: top within
    FILM, one less within NEAR and two less within MIDDLE (at least 4), four less beyond (at least the
    free-space degree), never above top. At the default top 6 that is 6, 5, 4 and 2; each step of the
    resolution past 6 raises every disk's degree, so that the whole solution, interactions far from the
    walls included, converges. tilted (a disk tilted by GRADED_TILT or more from the one wall near it,
    nearest_wall): one less from TILTED_FROM to MIDDLE (at least the far degree), where its error stays
    below a flat disk's at the same gap (docs/stokes.md)."""
    if gap < FILM:
        return top
    far = min(top, max(_FAR_DEGREE, top - 4))
    if gap >= MIDDLE:
        return far
    d = min(top, max(4, top - 1)) if gap < NEAR else min(top, max(4, top - 2))
    if tilted and gap >= TILTED_FROM:
        return max(far, d - 1)
    return d


@jit.kernel
def nearest_wall(centre, E, a, walls):
    """(rim gap, in radii, to the nearest wall; tilted: the disk is tilted by GRADED_TILT or more from that
    wall and every other wall is MIDDLE radii or more off; the sine of the tilt; phi0, the angle in the
    disk's axes of its rim point nearest that wall)."""
    nearest, best, second = 0, math.inf, math.inf
    for w in range(walls.shape[0]):
        g = rim_gap(a, E, centre, walls[w]) / a
        if g < best:
            second, best, nearest = best, g, w
        elif g < second:
            second = g
    n0, n1, n2 = walls[nearest, 0], walls[nearest, 1], walls[nearest, 2]
    c = n0 * E[0, 2] + n1 * E[1, 2] + n2 * E[2, 2]
    sin_tilt = math.sqrt(max(0.0, 1.0 - c * c))
    d0 = n0 * E[0, 0] + n1 * E[1, 0] + n2 * E[2, 0]  # the normal in the disk's axes: the rim point
    d1 = n0 * E[0, 1] + n1 * E[1, 1] + n2 * E[2, 1]  # nearest the wall lies along its opposite
    tilted = sin_tilt >= math.sin(GRADED_TILT) and second >= MIDDLE
    return best, tilted, sin_tilt, math.atan2(-d1, -d0)


@jit.kernel
def refined_rule(radial, angular, gap, refine):
    """The own image block's rule at a rim gap (radii): refined below a radius, more so in the film."""
    g = min(max(gap, 1e-3), 1.0)
    # below a tenth of a radius the film between disk and wall needs half as many points again by 0.02 a
    # (the squeeze film 1.13 times its thin-film limit at 0.02 a on the plain rule, 1.05 on the finer)
    film = 1.0 + 0.5 * min(1.0, max(0.0, math.log(0.1 / g) / math.log(5.0)))
    scale = refine * film / g
    return max(radial, math.ceil(1.5 * scale)), max(angular, 2 * math.ceil(3.0 * scale))


@jit.kernel
def gauss_legendre(n):
    """The n-point Gauss-Legendre rule on [-1, 1] (nodes ascending, weights), by Newton's method on the
    three-term recurrence: numpy.polynomial.legendre.leggauss to round-off, inside compiled code."""
    x = np.empty(n)
    w = np.empty(n)
    for i in range((n + 1) // 2):
        z = math.cos(math.pi * (i + 0.75) / (n + 0.5))
        dp = 1.0
        for _ in range(100):
            p1, p0 = 1.0, 0.0
            for j in range(1, n + 1):
                p1, p0 = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j, p1
            dp = n * (z * p1 - p0) / (z * z - 1.0)
            step = p1 / dp
            z -= step
            if abs(step) < 1e-16:
                break
        x[i], x[n - 1 - i] = -z, z
        w[i] = w[n - 1 - i] = 2.0 / ((1.0 - z * z) * dp * dp)
    return x, w


@jit.kernel
def product_rule(radial, angular):
    """discretization.disk_rule(radial, angular) compiled: points (xi, eta) and weights w, radial x angular."""
    v, wv = gauss_legendre(2 * radial)
    Q = radial * angular
    xi, eta, w = np.empty(Q), np.empty(Q), np.empty(Q)
    q = 0
    for i in range(radial, 2 * radial):  # the positive nodes
        rho = math.sqrt(1.0 - v[i] * v[i])
        for j in range(angular):
            phi = (j + 0.5) * (2.0 * math.pi / angular)
            xi[q], eta[q], w[q] = rho * math.cos(phi), rho * math.sin(phi), wv[i] * (2.0 * math.pi / angular)
            q += 1
    return xi, eta, w


#: A disk's own image block takes the graded rule (graded_rule) when its normal is tilted by at least
#: GRADED_TILT (radians) from the nearest wall's, every other wall is at least MIDDLE radii off, and the
#: graded rule has fewer points than the uniform one (refined_rule): below about 0.4 a.
GRADED_TILT = 0.8


@jit.kernel
def graded_points(gap, refine):
    """(radial, angular) of the graded rule at a rim gap (radii): 3 x 16 from 0.3 a, 4 x 20 from 0.2 a, then
    the radial points growing like 3 log2(0.2 a / gap) and the angular ones four times as many (10 x 40 at
    0.05 a); times refine."""
    if gap >= 0.3:
        return math.ceil(refine * 3.0), math.ceil(refine * 16.0)
    radial = 4.0 if gap >= 0.2 else 4.0 + 3.0 * math.log2(0.2 / max(gap, 1e-3))
    radial = math.ceil(refine * radial)
    return radial, max(math.ceil(refine * 20.0), 4 * radial)


@jit.kernel
def graded_rule(radial, angular, gap, sin_tilt, phi0):
    """A product rule on the unit disk (xi, eta, w) crowding towards the rim point nearest the wall (at
    angle phi0 in the disk's axes) of a disk tilted by asin(sin_tilt) from the wall: there the disk's height
    above the wall is gap + sin_tilt (v^2 + dphi^2) / 2 to leading order (v^2 = 1 - rho^2), so the image
    kernel is nearly singular at a distance b = sqrt(2 gap / sin_tilt) in both v and phi. Radially
    v = b sinh(mu u), mu = asinh(1 / b), Gauss-Legendre in u; angularly phi = phi0 + 2 atan(lam tan(t / 2)),
    lam = min(b, 1), the trapezoidal rule in t: the standard maps that keep a nearly singular integral's
    rule converging at a rate independent of b. One disk edge-on to 45 degrees, at gaps 0.05-0.4 a, within
    2.3e-5 of the uniform rule refined 1.5 times (docs/stokes.md), on 48-400 points instead of 56-5400."""
    b = math.sqrt(2.0 * max(gap, 1e-3) / sin_tilt)
    lam = min(b, 1.0)
    mu = math.asinh(1.0 / b)
    u, wu = gauss_legendre(2 * radial)
    Q = radial * angular
    xi, eta, w = np.empty(Q), np.empty(Q), np.empty(Q)
    dt = 2.0 * math.pi / angular
    q = 0
    for i in range(radial, 2 * radial):  # the positive nodes (the integrand is even in v)
        v = b * math.sinh(mu * u[i])
        wv = wu[i] * b * mu * math.cosh(mu * u[i])
        rho = math.sqrt(max(0.0, 1.0 - v * v))
        for j in range(angular):
            t = (j + 0.5) * dt - math.pi
            c, sn = math.cos(0.5 * t), math.sin(0.5 * t)
            phi = phi0 + 2.0 * math.atan2(lam * sn, c)
            xi[q], eta[q] = rho * math.cos(phi), rho * math.sin(phi)
            w[q] = wv * dt * lam / (c * c + lam * lam * sn * sn)
            q += 1
    return xi, eta, w


@jit.kernel
def own_rule(gap, radial, angular, refine, tilted, sin_tilt, phi0):
    """The rule of a disk's own image block at its rim gap (radii) to the nearest wall: the uniform product
    rule refined near the walls (refined_rule), or, for a tilted disk (nearest_wall: tilted, sin_tilt, phi0), the
    graded one (graded_rule) where it has fewer points."""
    rad, ang = refined_rule(radial, angular, gap, refine)
    if tilted:
        gr, ga = graded_points(gap, refine)
        if gr * ga < rad * ang:
            return graded_rule(gr, ga, gap, sin_tilt, phi0)
    return product_rule(rad, ang)


@jit.kernel
def disk_points(centre, E, a, degree, rxi, reta, rw, C):
    """A disk's rule (points rxi, reta, weights rw on the unit disk) in world points X (Q, 3) and the
    weighted basis a^2 w P (Q, K) of a degree (C: monomials, or Legendre products, to the orthonormal basis,
    discretization.basis)."""
    K = C.shape[1]
    Q = rw.shape[0]
    X = np.empty((Q, 3))
    Wp = np.zeros((Q, K))
    mono = np.empty(K)
    px = np.empty(degree + 1)
    py = np.empty(degree + 1)
    for q in range(Q):
        xi, eta = rxi[q], reta[q]
        px[0] = py[0] = 1.0
        if degree >= _LEGENDRE_FROM:  # Legendre polynomials (discretization._monomial_values)
            px[1], py[1] = xi, eta
            for d in range(1, degree):
                px[d + 1] = ((2 * d + 1) * xi * px[d] - d * px[d - 1]) / (d + 1)
                py[d + 1] = ((2 * d + 1) * eta * py[d] - d * py[d - 1]) / (d + 1)
        else:
            for d in range(1, degree + 1):
                px[d] = px[d - 1] * xi
                py[d] = py[d - 1] * eta
        m = 0
        for d in range(degree + 1):
            for p in range(d, -1, -1):
                mono[m] = px[p] * py[d - p]
                m += 1
        wq = a * a * rw[q]
        for m in range(K):  # Wp[q] = wq mono @ C, along C's rows
            f = wq * mono[m]
            for k in range(K):
                Wp[q, k] += f * C[m, k]
        for c in range(3):
            X[q, c] = centre[c] + a * (xi * E[c, 0] + eta * E[c, 1])
    return X, Wp
