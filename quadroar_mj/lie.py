"""Attitude and pose on SE(3): unit quaternions (scalar first, body to world), exponentials, Magnus steps.

A pose is (X, q): the reference point X in world components and the unit quaternion q that turns body
components into world components. A body twist xi = (V, W) moves it by dX/dt = Q V, dQ/dt = Q [W]x.
Roll-pitch-yaw angles (paper Appendix B) appear only in the conversions for input and display.
"""

from __future__ import annotations

import math

import numpy as np

from . import jit


@jit.helper
def quat_mul(p, q, out):
    """out = p * q (Hamilton product, scalar first)."""
    w = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3]
    x = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2]
    y = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1]
    z = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]
    out[0] = w
    out[1] = x
    out[2] = y
    out[3] = z


@jit.helper
def quat_rotate(q, v, out):
    """out = Q(q) v: body components v to world components."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    # v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx = y * v[2] - z * v[1]
    cy = z * v[0] - x * v[2]
    cz = x * v[1] - y * v[0]
    out[0] = v[0] + 2.0 * (w * cx + y * cz - z * cy)
    out[1] = v[1] + 2.0 * (w * cy + z * cx - x * cz)
    out[2] = v[2] + 2.0 * (w * cz + x * cy - y * cx)


@jit.helper
def se3_exp(xi, dq, dx):
    """exp of the body twist increment xi = (v, w): rotation dq (unit quaternion) and translation dx.

    dx = V(w) v with V = I + (1 - cos t)/t^2 [w]x + (t - sin t)/t^3 [w]x^2, t = |w| (series for small t).
    """
    wx, wy, wz = xi[3], xi[4], xi[5]
    t2 = wx * wx + wy * wy + wz * wz
    t = math.sqrt(t2)
    if t < 1e-4:
        # Taylor series: error below t^6 / 5040 ~ 2e-28 relative.
        c1 = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        c2 = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
        half_sin = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0  # sin(t/2)/t
        dq[0] = 1.0 - t2 / 8.0 + t2 * t2 / 384.0
    else:
        c1 = (1.0 - math.cos(t)) / t2
        c2 = (t - math.sin(t)) / (t2 * t)
        half_sin = math.sin(0.5 * t) / t
        dq[0] = math.cos(0.5 * t)
    dq[1] = half_sin * wx
    dq[2] = half_sin * wy
    dq[3] = half_sin * wz
    vx, vy, vz = xi[0], xi[1], xi[2]
    ax = wy * vz - wz * vy
    ay = wz * vx - wx * vz
    az = wx * vy - wy * vx
    bx = wy * az - wz * ay
    by = wz * ax - wx * az
    bz = wx * ay - wy * ax
    dx[0] = vx + c1 * ax + c2 * bx
    dx[1] = vy + c1 * ay + c2 * by
    dx[2] = vz + c1 * az + c2 * bz


@jit.kernel
def _bracket(x, y, out):
    """se(3) Lie bracket [x, y] of twists (v, w): (w_x X v_y - w_y X v_x, w_x X w_y)."""
    out[0] = x[4] * y[2] - x[5] * y[1] - (y[4] * x[2] - y[5] * x[1])
    out[1] = x[5] * y[0] - x[3] * y[2] - (y[5] * x[0] - y[3] * x[2])
    out[2] = x[3] * y[1] - x[4] * y[0] - (y[3] * x[1] - y[4] * x[0])
    out[3] = x[4] * y[5] - x[5] * y[4]
    out[4] = x[5] * y[3] - x[3] * y[5]
    out[5] = x[3] * y[4] - x[4] * y[3]


# Gauss-Legendre nodes of the sixth-order Magnus integrator, as fractions of a step.
MAGNUS_NODES = np.array([0.5 - math.sqrt(15.0) / 10.0, 0.5, 0.5 + math.sqrt(15.0) / 10.0])


@jit.kernel
def magnus6(h, x1, x2, x3, out, work):
    """Sixth-order Magnus increment for dg/dt = g xi(t) from xi at the three Gauss nodes of a step h.

    work: scratch (10, 6). Blanes, Casas & Ros (2000), in the right-multiplied form (odd numbers of
    brackets change sign):
    a1 = h x2, a2 = sqrt(15) h (x3 - x1) / 3, a3 = 10 h (x3 - 2 x2 + x1) / 3,
    Omega = a1 + a3/12 + [a1,a2]/12 - [a2,a3]/240 + [a1,[a1,a3]]/360 - [a2,[a1,a2]]/240
            - [a1,[a1,[a1,a2]]]/720.
    """
    a1, a2, a3 = work[0], work[1], work[2]
    c = math.sqrt(15.0) / 3.0
    for i in range(6):
        a1[i] = h * x2[i]
        a2[i] = c * h * (x3[i] - x1[i])
        a3[i] = (10.0 / 3.0) * h * (x3[i] - 2.0 * x2[i] + x1[i])
    b12, b23, b13, b113, b212, b112, b1112 = work[3], work[4], work[5], work[6], work[7], work[8], work[9]
    _bracket(a1, a2, b12)
    _bracket(a2, a3, b23)
    _bracket(a1, a3, b13)
    _bracket(a1, b13, b113)
    _bracket(a2, b12, b212)
    _bracket(a1, b12, b112)
    _bracket(a1, b112, b1112)
    for i in range(6):
        out[i] = (
            a1[i] + a3[i] / 12.0 + b12[i] / 12.0 - b23[i] / 240.0 + b113[i] / 360.0 - b212[i] / 240.0 - b1112[i] / 720.0
        )


@jit.helper
def compose_magnus(x0, q0, h, node_twists, record, pos_out, quat_out):
    """Compose the pose over steps of lengths h (K,) from twists at their Gauss nodes (K, 3, 6).

    Starts from (x0, q0); after step k, if record[k] >= 0, stores the pose in row record[k] of
    pos_out/quat_out. Returns the final (x, q). The quaternion is renormalised every step.
    """
    x = x0.copy()
    q = q0.copy()
    omega = np.empty(6)
    dq = np.empty(4)
    dx = np.empty(3)
    wdx = np.empty(3)
    qn = np.empty(4)
    work = np.empty((10, 6))
    for k in range(h.shape[0]):
        magnus6(h[k], node_twists[k, 0], node_twists[k, 1], node_twists[k, 2], omega, work)
        se3_exp(omega, dq, dx)
        quat_rotate(q, dx, wdx)
        x[0] += wdx[0]
        x[1] += wdx[1]
        x[2] += wdx[2]
        quat_mul(q, dq, qn)
        norm = math.sqrt(qn[0] * qn[0] + qn[1] * qn[1] + qn[2] * qn[2] + qn[3] * qn[3])
        for i in range(4):
            q[i] = qn[i] / norm
        j = record[k]
        if j >= 0:
            for i in range(3):
                pos_out[j, i] = x[i]
            for i in range(4):
                quat_out[j, i] = q[i]
    return x, q


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix Q (..., 3, 3), body to world, of unit quaternions q (..., 4)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def rpy_to_quat(rpy) -> np.ndarray:
    """Unit quaternion of roll-pitch-yaw (phi, theta, psi), paper Appendix B (R = R_x1 R_x2 R_x3)."""
    phi, theta, psi = (0.5 * np.asarray(v, dtype=float) for v in np.moveaxis(np.asarray(rpy, float), -1, 0))
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.stack(
        [
            cf * ct * cp + sf * st * sp,
            -cf * st * sp + sf * ct * cp,
            cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp,
        ],
        -1,
    )


def quat_to_rpy(q) -> np.ndarray:
    """Roll-pitch-yaw (phi, theta, psi) of unit quaternions (paper Appendix B); for display only."""
    q0, q1, q2, q3 = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    phi = np.arctan2(2 * q2 * q3 + 2 * q0 * q1, q3 * q3 - q2 * q2 - q1 * q1 + q0 * q0)
    theta = -np.arcsin(np.clip(2 * q1 * q3 - 2 * q0 * q2, -1.0, 1.0))
    psi = np.arctan2(2 * q1 * q2 + 2 * q0 * q3, q1 * q1 + q0 * q0 - q3 * q3 - q2 * q2)
    return np.stack([phi, theta, psi], -1)


def quat_conj(q) -> np.ndarray:
    q = np.array(q, dtype=float)
    q[..., 1:] *= -1.0
    return q


def quat_multiply(p, q) -> np.ndarray:
    """Hamilton product for arrays (..., 4)."""
    p, q = np.broadcast_arrays(np.asarray(p, float), np.asarray(q, float))
    w1, x1, y1, z1 = np.moveaxis(p, -1, 0)
    w2, x2, y2, z2 = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ],
        -1,
    )


def rotation_angle(p, q) -> np.ndarray:
    """Angle of the rotation between unit quaternions p and q (sign-independent), radians."""
    d = quat_multiply(quat_conj(p), q)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def rotation_vector(q) -> np.ndarray:
    """The rotation vector (axis times angle in [0, pi]) of unit quaternions (..., 4): the logarithm."""
    q = np.asarray(q, dtype=float)
    q = np.where(q[..., :1] < 0, -q, q)  # the short way round
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 1e-12, angle / s, 2.0 / np.maximum(q[..., :1], 1e-300))
    return v * scale


def rotation_quaternion(r) -> np.ndarray:
    """The unit quaternions (..., 4) of rotation vectors r (..., 3): the exponential, rotation_vector's
    inverse."""
    r = np.asarray(r, dtype=float)
    angle = np.linalg.norm(r, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(angle/2)/angle, its series below 1e-4 (error below angle^4 / 3840 ~ 3e-20)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(angle > 1e-4, np.sin(half) / angle, 0.5 - angle * angle / 48.0)
    return np.concatenate([np.cos(half), scale * r], axis=-1)


def increments(position, quaternion) -> np.ndarray:
    """The moves between consecutive poses (N, 3) + (N, 4) as (N - 1, 6): the translation in the body
    frame of the pose it starts from, then the rotation vector of the relative rotation. In free space a
    swimmer's moves depend on its shape history only, not on where it is (compose_increments inverts)."""
    q0 = quat_conj(quaternion[:-1])
    step = np.diff(position, axis=0)
    # Q(q)^T v with v as a pure quaternion: q* v q
    pure = np.concatenate([np.zeros((step.shape[0], 1)), step], axis=1)
    body = quat_multiply(quat_multiply(q0, pure), quaternion[:-1])[:, 1:]
    turn = rotation_vector(quat_multiply(q0, quaternion[1:]))
    return np.concatenate([body, turn], axis=1)


def net_move(position, quaternion) -> np.ndarray:
    """(6,) the move from the first pose of a path to its last: the translation in the body frame of the
    first, then the rotation vector of the relative rotation (increments between the two)."""
    ends = [0, len(position) - 1]
    return increments(np.asarray(position)[ends], np.asarray(quaternion)[ends])[0]


def compose_increments(x0, q0, moves) -> tuple[np.ndarray, np.ndarray]:
    """The poses (N + 1, 3), (N + 1, 4) from (x0, q0) and the moves (N, 6) of ``increments``."""
    moves = np.ascontiguousarray(moves, dtype=float)
    turns = rotation_quaternion(moves[:, 3:])
    x = np.empty((moves.shape[0] + 1, 3))
    q = np.empty((moves.shape[0] + 1, 4))
    _compose_moves(np.asarray(x0, float), np.asarray(q0, float), moves, turns, x, q)
    return x, q


@jit.helper
def _compose_moves(x0, q0, moves, turns, x, q):
    for i in range(3):
        x[0, i] = x0[i]
    for i in range(4):
        q[0, i] = q0[i]
    v = np.empty(3)
    w = np.empty(3)
    qn = np.empty(4)
    for k in range(moves.shape[0]):
        v[0], v[1], v[2] = moves[k, 0], moves[k, 1], moves[k, 2]
        quat_rotate(q[k], v, w)
        x[k + 1, 0] = x[k, 0] + w[0]
        x[k + 1, 1] = x[k, 1] + w[1]
        x[k + 1, 2] = x[k, 2] + w[2]
        quat_mul(q[k], turns[k], qn)
        norm = math.sqrt(qn[0] * qn[0] + qn[1] * qn[1] + qn[2] * qn[2] + qn[3] * qn[3])
        for i in range(4):
            q[k + 1, i] = qn[i] / norm
