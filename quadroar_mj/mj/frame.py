"""The I-frame's own drag in MuJoCo: the body link and the two flanges as rods, the analytic backend's
model (resistance.accumulate_frame, docs/frame.md) applied to the bodies that carry them.

Each rod is a straight slender cylinder of radius geometry.frame_radius at a site of the model, its axis
along one of the site's axes, with the principal resistances of resistance.rod_coefficients (along,
across, turning about a perpendicular axis, spinning) at its current length:

- the body link, at the site ``frame_centre`` of the frame body, along x, of length 2 l + q_front + q_rear
  (the two slides' positions, both reading +s: 2 (l + s));
- each flange, at the site ``front_flange`` / ``rear_flange`` of its body, along y, of length 2 (b - a)
  from rim to rim.

Each rod moves rigidly with its body and feels minus its resistance times the site's twist, every step,
on every drag path: the native registry applies the same rule in C (native/drag.c, qm_register_rods,
with rod_cfunc compiled from the same rod_coefficients), the Python reference callback through
``wrenches``. Summed over the swimmer this is the analytic backend's frame: the flanges' motion at -+s'
and the link's stretch drive no net wrench (the servos take them), so the swimmer moves as there. The
link's stretch, which no rigid body carries, still dissipates along L'^2 / 12 (a velocity linear along
the link): ``powers`` adds it, so that a MuJoCo run's power is the analytic backend's.
"""

from __future__ import annotations

import ctypes
import dataclasses

import mujoco
import numba
import numpy as np

from .. import jit, resistance
from ..swimmer import Swimmer
from .names import SLIDES

#: The rods of the Quadroar's frame: (site, the rod's axis in the site frame).
ROD_SITES = (("frame_centre", 0), ("front_flange", 1), ("rear_flange", 1))


@dataclasses.dataclass(frozen=True)
class Rods:
    """The frame's rods in a compiled model: sites, their bodies, axes, and lengths as a base plus up to
    two joints' positions (qpos and dof addresses, -1 for none)."""

    names: tuple[str, ...]
    site_ids: np.ndarray
    body_ids: np.ndarray
    axes: np.ndarray
    base: np.ndarray
    qpos: np.ndarray  # (K, 2)
    dofs: np.ndarray  # (K, 2)
    radius: float
    mu: float

    def lengths(self, qpos) -> np.ndarray:
        """Each rod's length (..., K) at configurations qpos (..., nq)."""
        return self.base + _padded(qpos)[..., self.qpos].sum(axis=-1)

    def rates(self, qvel) -> np.ndarray:
        """Each rod's rate of stretch L' (..., K) at joint velocities qvel (..., nv)."""
        return _padded(qvel)[..., self.dofs].sum(axis=-1)

    def coefficients(self, qpos) -> np.ndarray:
        """(..., K, 4): each rod's (along, across, turn, spin) at qpos (resistance.rod_coefficients)."""
        return np.stack(resistance.rod_coefficients.py_func(self.mu, self.radius, self.lengths(qpos)), axis=-1)

    def principal(self, qpos) -> np.ndarray:
        """(..., K, 6): each rod's resistances along and about its site's axes x, y, z (force, then torque)."""
        c = self.coefficients(qpos)
        on_axis = np.arange(3) == self.axes[:, None]  # (K, 3)
        return np.concatenate(
            [np.where(on_axis, c[..., :1], c[..., 1:2]), np.where(on_axis, c[..., 3:4], c[..., 2:3])], axis=-1
        )


def _padded(x) -> np.ndarray:
    """x (..., n) with a zero appended along its last axis: the address -1 reads it."""
    x = np.asarray(x, dtype=float)
    return np.concatenate([x, np.zeros(x.shape[:-1] + (1,))], axis=-1)


def find_rods(model: mujoco.MjModel, swimmer: Swimmer) -> Rods | None:
    """The frame's rods of a Quadroar model for ``swimmer`` (None for frame_radius 0, the paper's frame).
    Each rod's site sits at its body's origin, along the body's axes (as in models/quadroar.xml), where
    match_rods puts the body's inertia."""
    if swimmer.frame_radius == 0.0:
        return None
    ids = np.array([model.site(name).id for name, _ in ROD_SITES], dtype=np.int32)
    if np.any(model.site_pos[ids] != 0.0) or np.any(model.site_quat[ids] != [1.0, 0.0, 0.0, 0.0]):
        raise ValueError(f"the frame's rod sites {[n for n, _ in ROD_SITES]} must sit at their bodies' origins")
    slides = [int(model.joint(name).id) for name in SLIDES]
    qpos = np.full((len(ids), 2), -1, dtype=np.int32)
    dofs = np.full((len(ids), 2), -1, dtype=np.int32)
    qpos[0] = model.jnt_qposadr[slides]
    dofs[0] = model.jnt_dofadr[slides]
    base = np.array([2.0 * swimmer.l, 2.0 * (swimmer.b - swimmer.a), 2.0 * (swimmer.b - swimmer.a)])
    return Rods(
        tuple(name for name, _ in ROD_SITES),
        ids,
        model.site_bodyid[ids].copy(),
        np.array([axis for _, axis in ROD_SITES], dtype=np.int32),
        base,
        qpos,
        dofs,
        float(swimmer.frame_radius),
        float(swimmer.mu),
    )


def site_state(model: mujoco.MjModel, data: mujoco.MjData, site_ids):
    """(centres (K, 3), frames (K, 3, 3), twists (K, 6)) of sites in world components; twists are (v, w)
    at the sites."""
    centres = data.site_xpos[site_ids].copy()
    frames = data.site_xmat[site_ids].reshape(-1, 3, 3).copy()
    twists = np.empty((len(site_ids), 6))
    res = np.empty(6)
    for n, sid in enumerate(site_ids):
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, int(sid), res, 0)
        twists[n, :3] = res[3:]  # MuJoCo orders (rotation, translation)
        twists[n, 3:] = res[:3]
    return centres, frames, twists


def resistances(frames, principal) -> np.ndarray:
    """(K, 6, 6) world resistances of rods with site frames (K, 3, 3) and principal resistances (K, 6)."""
    out = np.zeros((frames.shape[0], 6, 6))
    out[:, :3, :3] = np.einsum("kij,kj,klj->kil", frames, principal[:, :3], frames)
    out[:, 3:, 3:] = np.einsum("kij,kj,klj->kil", frames, principal[:, 3:], frames)
    return out


def wrenches(model: mujoco.MjModel, data: mujoco.MjData, rods: Rods):
    """(centres (K, 3), wrenches (K, 6), twists (K, 6)), world components: the drag on each rod about its
    centre, minus its resistance times its twist (the rule native/drag.c applies)."""
    centres, frames, twists = site_state(model, data, rods.site_ids)
    R = resistances(frames, rods.principal(data.qpos))
    return centres, -np.einsum("kij,kj->ki", R, twists), twists


def apply(model: mujoco.MjModel, data: mujoco.MjData, rods: Rods, target: np.ndarray) -> None:
    """Add the rods' drag to the generalised force ``target`` (the Python reference callback's)."""
    centres, w, _ = wrenches(model, data, rods)
    for k in range(len(rods.names)):
        mujoco.mj_applyFT(model, data, w[k, :3], w[k, 3:], centres[k], int(rods.body_ids[k]), target)


def powers(rods: Rods, frames, twists, qpos, qvel) -> np.ndarray:
    """(N,): the power the rods dissipate at N samples, from their sites' frames (N, K, 3, 3) and twists
    (N, K, 6) (world, site_state's) and the joints' qpos (N, nq) and qvel (N, nv): each rod's twist in its
    site's axes through its principal resistances, plus the stretch's along L'^2 / 12."""
    local = np.concatenate(
        [np.einsum("nkji,nkj->nki", frames, twists[..., :3]), np.einsum("nkji,nkj->nki", frames, twists[..., 3:])],
        axis=-1,
    )
    rigid = (rods.principal(qpos) * local**2).sum(axis=(1, 2))
    stretch = (rods.coefficients(qpos)[..., 0] * rods.rates(qvel) ** 2).sum(axis=-1) / 12.0
    return rigid + stretch


def match_rods(model: mujoco.MjModel, rods: Rods, qpos, timestep: float, floor: tuple[float, float]) -> None:
    """Give each rod's body inertia matched to its drag at qpos (mj/regime.py, "matched" inertia): mass the
    step times the mean of its translational resistances along and across, inertia about each axis the
    step times the rotational resistance about it (spin about the rod, turn across it); floor: (mass,
    inertia), the least either gets (regime.FRAME_SHARE's, so that contact stays stable)."""
    principal = rods.principal(qpos)
    for k, body in enumerate(rods.body_ids):
        along, across = principal[k, rods.axes[k]], principal[k, (rods.axes[k] + 1) % 3]
        model.body_mass[body] = max(floor[0], timestep * 0.5 * (along + across))
        model.body_inertia[body] = np.maximum(floor[1], timestep * principal[k, 3:])


def register(model: mujoco.MjModel, rods: Rods, lib) -> None:
    """Give the native registry's entry of ``model`` (registered already) the rods."""
    keep = [np.ascontiguousarray(x) for x in (rods.site_ids, rods.axes, rods.base, rods.qpos.reshape(-1))]
    sites, axes, base, qpos = keep
    ints, doubles = ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double)
    code = lib.qm_register_rods(
        model._address,
        len(rods.names),
        sites.ctypes.data_as(ints),
        axes.ctypes.data_as(ints),
        base.ctypes.data_as(doubles),
        qpos.ctypes.data_as(ints),
        rods.radius,
        rods.mu,
        rod_cfunc().address,
    )
    if code != 0:
        raise RuntimeError(f"the native drag registry takes at most {lib.qm_max_rods()} rods per model")


@jit.native_entry(jit.ROD_SIG)
def rod_cfunc(mu, radius, length, out):
    """out (4) = resistance.rod_coefficients(mu, radius, length): what native/drag.c calls every step."""
    along, across, turn, spin = resistance.rod_coefficients(mu, radius, length)
    o = numba.carray(out, (4,))
    o[0] = along
    o[1] = across
    o[2] = turn
    o[3] = spin
