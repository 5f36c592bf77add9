"""The walls' images of the I-frame's rods (rods.py) near no-slip walls (near_wall.WallSolver): their
Galerkin blocks through Blake's image system (images.py) and the rules they take.

The rods' own kernel is the Stokeslet regularized at their radius e (rods.line_block); its images here are
Blake's singular ones at the mirror points, at least twice a rod's height h from it. They differ from the
images of the regularized Stokeslet (Ainley, Durkin, Embid, Boindala & Cortez 2008) by O((e / h)^2), and
that is how far the rods' flow misses no-slip on a wall (docs/frame.md); the disks' images are exact.
A rod's images vary along all of it on the scale of 2 h, so they take a rule of equal panels no longer
than h (image_points); a disk's, on the rule graded towards the rod's mirror image where that comes near
(image_block).
"""

from __future__ import annotations

import math

import numpy as np

from ... import jit
from . import images, wall_rules


@jit.kernel
def nearest(centre, E, a, Y):
    """(distance, angle): the rod node Y nearest to a disk (centre, axes E, radius a), its distance to the
    disk and the angle in the disk's axes of its direction from the centre (where the rim faces it)."""
    best, phi = math.inf, 0.0
    for i in range(Y.shape[0]):
        p0, p1, p2 = Y[i, 0] - centre[0], Y[i, 1] - centre[1], Y[i, 2] - centre[2]
        x = p0 * E[0, 0] + p1 * E[1, 0] + p2 * E[2, 0]
        y = p0 * E[0, 1] + p1 * E[1, 1] + p2 * E[2, 1]
        z = p0 * E[0, 2] + p1 * E[1, 2] + p2 * E[2, 2]
        rho = math.sqrt(x * x + y * y)
        d = abs(z) if rho <= a else math.sqrt((rho - a) ** 2 + z * z)
        if d < best:
            best, phi = d, math.atan2(y, x)
    return best, phi


@jit.kernel
def image_block(centre, E, a, degree, C, disk_refine, X, Wp, Y, Wr, frames, offsets, inv8pimu, within, rim, out):
    """line_image_block between a disk (default rule X, Wp) and a rod (nodes Y, Wr), on the rule graded
    towards the rod's mirror image nearest the disk (for a gap of at least rim radii) where that comes
    within `within` radii, as rods._graded_block for the rod itself, else on the default rule."""
    best, phi = math.inf, 0.0
    Ym = np.empty_like(Y)
    for k in range(frames.shape[0]):
        for i in range(Y.shape[0]):
            h = frames[k, 0, 2] * Y[i, 0] + frames[k, 1, 2] * Y[i, 1] + frames[k, 2, 2] * Y[i, 2] - offsets[k]
            for c in range(3):
                Ym[i, c] = Y[i, c] - 2.0 * h * frames[k, c, 2]
        gap, angle = nearest(centre, E, a, Ym)
        if gap < best:
            best, phi = gap, angle
    if best >= within * a:
        line_image_block(X, Wp, E, Y, Wr, frames, offsets, inv8pimu, out)
        return
    Xn, Wn = graded_disk(centre, E, a, degree, C, disk_refine, max(best / a, rim), phi)
    line_image_block(Xn, Wn, E, Y, Wr, frames, offsets, inv8pimu, out)


@jit.kernel
def graded_disk(centre, E, a, degree, C, disk_refine, g, phi):
    """A disk's points and weighted basis (wall_rules.disk_points) on the rule graded towards its rim point
    at angle phi for a gap of g radii (wall_rules.graded_rule): where a rod, or its mirror image, comes
    near the disk."""
    radial, angular = wall_rules.graded_points(g, disk_refine)
    xi, eta, w = wall_rules.graded_rule(radial, angular, g, 1.0, phi)
    return wall_rules.disk_points(centre, E, a, degree, xi, eta, w, C)


@jit.kernel(fastmath=jit.FINITE)
def line_image_block(X, Wm, Em, Y, Wr, frames, offsets, inv8pimu, out):
    """line_block's image part: out (3K, 6) += the block between a body's density and a rod's through the
    walls' images (images.image_kernel_local: Blake's image system, singular, at the mirror points, which
    are at least twice the rod's height from it); no walls, nothing."""
    W, Q, S = frames.shape[0], Wm.shape[0], Y.shape[0]
    if W == 0:
        return
    Yw = np.empty((S, W, 3))
    for i in range(S):
        images.wall_coordinates(Y[i], frames, offsets, Yw[i])
    Xw = np.empty((W, 3))
    G = np.empty((3, 3))
    T = np.empty((3, 3, 2))
    for q in range(Q):
        images.wall_coordinates(X[q], frames, offsets, Xw)
        T[:] = 0.0
        for i in range(S):
            images.image_kernel_local(Xw, Yw[i], frames, G)
            for c in range(3):
                for b in range(3):
                    T[c, b, 0] += G[c, b] * Wr[i, 0]
                    T[c, b, 1] += G[c, b] * Wr[i, 1]
        spread(T, Em, Wm, q, inv8pimu, out)


@jit.kernel(fastmath=jit.FINITE, inline=True)
def spread(T, Em, Wm, q, inv8pimu, out):
    """out (3K, 6) += a body point q's share of a block with a rod: T (3, 3, 2), the kernel's world
    components summed over the rod's nodes with its two weighted modes, turned into the body's axes Em
    (columns) and spread over its weighted basis Wm[q] (rods.line_block, line_image_block)."""
    K = Wm.shape[1]
    for al in range(3):
        for b in range(3):
            for k in range(2):
                val = (Em[0, al] * T[0, b, k] + Em[1, al] * T[1, b, k] + Em[2, al] * T[2, b, k]) * inv8pimu
                for j in range(K):
                    out[al * K + j, 2 * b + k] += Wm[q, j] * val


@jit.kernel
def image_points(centre, axis, length, nodes, frames, offsets):
    """The rod's nodes and weighted modes (as _rod_points) for the walls' images: composite Gauss-Legendre
    on equal panels no longer than the least height h of its axis above the walls (frames, offsets:
    images.py), since the images vary along the whole rod on the scale of 2 h (the kernel's singularity
    at the mirror point); `nodes` Gauss nodes a panel. Without walls, two panels."""
    h = math.inf
    for k in range(frames.shape[0]):
        h = min(h, axis_height(centre, axis, length, frames[k, :, 2], offsets[k]))
    panels = max(2, math.ceil(length / h)) if h < math.inf else 2
    g = nodes
    u, wu = wall_rules.gauss_legendre(g)
    Y = np.empty((panels * g, 3))
    Wr = np.empty((panels * g, 2))
    width = length / panels
    for p in range(panels):
        for j in range(g):
            i = p * g + j
            s = -0.5 * length + width * (p + 0.5 + 0.5 * u[j])
            w = 0.5 * width * wu[j]
            for c in range(3):
                Y[i, c] = centre[c] + s * axis[c]
            Wr[i, 0] = w / length
            Wr[i, 1] = 12.0 * s * w / length**3
    return Y, Wr


@jit.kernel(inline=True)
def axis_height(centre, axis, length, n, offset):
    """The least height of a straight rod's axis (centre, unit axis, length) above the plane n.x = offset:
    at one of its ends."""
    up = n[0] * centre[0] + n[1] * centre[1] + n[2] * centre[2] - offset
    return up - 0.5 * length * abs(n[0] * axis[0] + n[1] * axis[1] + n[2] * axis[2])


#: A rod's axis must stay this many radii above every wall: nearer, the line of force and its images no
#: longer model a cylinder (the images' own error grows like (e / 2 h)^2, and by 1.5 radii the rod's own
#: block, its free mobility plus its images', is no longer positive: tests/test_frame_walls.py).
CLEARANCE = 2.0


@jit.kernel
def clear(rc, rt, rl, eps, walls):
    """Whether every rod (centres rc, unit axes rt, lengths rl: rods.quadroar_rods) of radius eps clears the
    walls (rows (n, offset), the fluid on n.x > offset): its axis's ends, where a straight rod comes
    nearest a plane, at least CLEARANCE eps above each."""
    for w in range(walls.shape[0]):
        for r in range(rc.shape[0]):
            if not axis_height(rc[r], rt[r], rl[r], walls[w, :3], walls[w, 3]) >= CLEARANCE * eps:
                return False
    return True
