"""Thermal noise in MuJoCo: Langevin forces on the disks, consistent with the drag the plugin applies.

Every step, before it, each disk gets a random wrench with covariance 2 kT R / dt: R is the fluid model's
grand resistance at the disks (world components, the same model and numbers as the drag), dt the step;
each of the frame's rods (frame_radius > 0, frame.py) gets one with its own resistance. Where the fluid
couples the rods with the disks (stokes), the rods' resistance but for their spin is part of
the disks' (fluids/stokes/rods.py) and their noise is drawn there too (noise_resistance, rod_roots).
With matched inertia a step relaxes the disks' velocities to the drag's in about one step, so the swimmer
moves as the overdamped Euler-Maruyama step does: its pose increments have covariance 2 kT M dt with
M = (J^T R J)^-1 (brownian.py), the servos absorbing the noise on the shape. Over many steps the displacement
is that whatever the masses (the velocity's relaxation sums to one), so the long-time diffusion is exact.
A constant external force acts at its body offset (a generalised force on the frame), with or without
noise, near walls too.

Not near walls with noise (NEAR_WALLS): there the matched inertia, a scalar per disk matched to the mean of
its extreme resistances and re-matched every step, leaves the stiff normal mode of a disk in a wall's film
nearly undamped, and a mass that follows the pose has no equilibrium of its own: the swimmer is hot at the
wall (docs/thermal.md). Thermal runs near walls take overdamped.Overdamped, this class's subclass, which
drags the disks itself, implicitly, with the thermal drift.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .. import brownian, jit
from ..fluids import FluidModel
from ..swimmer import Swimmer
from . import build, drag, frame

#: Why Langevin refuses thermal noise near walls (module docstring).
NEAR_WALLS = (
    "Langevin's explicit drag is not right near walls (its matched inertia leaves a disk's normal mode in a "
    "wall's film undamped, docs/thermal.md): near walls a thermal run takes mj.overdamped.Overdamped"
)


class Langevin:
    """The per-step forces of a thermal MuJoCo run (xfrc_applied: the noise; qfrc_applied: the external force;
    set by ``apply`` before each mj_step)."""

    def __init__(
        self,
        built: build.Built,
        fluid: FluidModel,
        swimmer: Swimmer,
        thermal: brownian.Thermal | None,
        external: brownian.External | None = None,
        *,
        near_walls: bool = False,
    ):
        """near_walls: the caller (overdamped.Overdamped) takes the pose-dependent drag on itself."""
        m = built.model
        self.built, self.fluid = built, fluid
        self.disks = drag.find_disks(m)
        self.bodies = m.site_bodyid[self.disks.site_ids]
        free = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        self.root = int(m.jnt_bodyid[free[0]])
        self.kT = thermal.kT if thermal is not None else 0.0
        self.rng = np.random.default_rng(thermal.seed if thermal is not None else 0)
        self.external = external
        if self.kT > 0 and not near_walls and not brownian.Dynamics(swimmer, fluid).shape_only:
            raise ValueError(NEAR_WALLS)
        principal = [fluid.principal_resistance(r) for r in self.disks.radii]
        #: sqrt of each disk's principal resistances (N, 6), if the model is that simple: R = T diag(p) T^T
        #: in the disk's axes T, so T sqrt(p) w has covariance R (the noise in one compiled loop)
        self.sqrt_principal = None if any(x is None for x in principal) else np.sqrt(np.array(principal, float))
        self.rods = built.rods  # the frame's rods: their own noise, 2 kT R_rod / dt each (frame.py)

    def apply(self, m: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Set the step's forces at the current state (its kinematics computed here)."""
        mujoco.mj_kinematics(m, data)
        data.xfrc_applied[:] = 0.0
        data.qfrc_applied[:] = 0.0
        if self.kT > 0:
            self._noise(m, data, self.rng.standard_normal(6 * len(self.disks.names)))
            if self.rods is not None:
                self._rod_noise(m, data, self.rng.standard_normal((len(self.rods.names), 6)))
        if self.external is not None:
            mujoco.mj_comPos(m, data)  # the Jacobian mj_applyFT takes
            self.push(m, data, data.qfrc_applied)

    def push(self, m: mujoco.MjModel, data: mujoco.MjData, target: np.ndarray) -> None:
        """Add the constant external force, at its body offset from the reference point (the root body's
        origin), to the generalised force ``target`` (data's kinematics and com positions computed)."""
        Q = np.asarray(data.xmat[self.root]).reshape(3, 3)  # the frame's attitude
        point = data.xpos[self.root] + Q @ np.asarray(self.external.offset, dtype=float)
        force = np.asarray(self.external.force, dtype=float)
        mujoco.mj_applyFT(m, data, force, np.zeros(3), point, self.root, target)

    def _noise(self, m, data, w) -> None:
        """Random wrenches with covariance 2 kT R / dt on the disks."""
        if self.sqrt_principal is not None:
            self._principal_noise(m, data, self.disks.site_ids, self.bodies, self.sqrt_principal, w.reshape(-1, 6))
            return
        centres = data.site_xpos[self.disks.site_ids]
        frames = data.site_xmat[self.disks.site_ids].reshape(-1, 3, 3)
        scale = math.sqrt(2.0 * self.kT / m.opt.timestep)
        R = noise_resistance(self.fluid, centres, frames, self.disks.radii)
        if self.fluid.coupled:
            wrench = scale * (np.linalg.cholesky(R) @ w).reshape(-1, 6)
        else:
            wrench = scale * np.einsum("nij,nj->ni", np.linalg.cholesky(R), w.reshape(-1, 6))
        self._add(data, self.bodies, centres, wrench[:, :3], wrench[:, 3:])

    def _rod_noise(self, m, data, w) -> None:
        """Random wrenches with covariance 2 kT R_rod / dt on the frame's rods (each rod's drag is its own,
        diagonal in its site's axes, like a free-space disk's)."""
        rods = self.rods
        self._principal_noise(
            m, data, rods.site_ids, rods.body_ids, rod_roots(rods, data.qpos, self.fluid.couples_frame), w
        )

    def _principal_noise(self, m, data, sites, bodies, root, w) -> None:
        """Random wrenches with covariance 2 kT R / dt on bodies whose resistance is diagonal in their sites'
        axes, R = T diag(root^2) T^T (disks of the isolated model, the frame's rods): one compiled loop."""
        scale = math.sqrt(2.0 * self.kT / m.opt.timestep)
        out = np.empty((len(bodies), 6))
        frames = data.site_xmat[sites].reshape(-1, 3, 3)
        _isolated_noise(data.site_xpos[sites], frames, data.xipos[bodies], root, scale, w, out)
        data.xfrc_applied[bodies] += out

    @staticmethod
    def _add(data, bodies, points, forces, torques) -> None:
        """World forces and torques about points (k, 3), added to the bodies' xfrc_applied (about their
        centres of mass); the bodies distinct."""
        r, f = points - data.xipos[bodies], forces
        lever = np.stack(
            [
                r[:, 1] * f[:, 2] - r[:, 2] * f[:, 1],
                r[:, 2] * f[:, 0] - r[:, 0] * f[:, 2],
                r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0],
            ],
            axis=1,
        )
        data.xfrc_applied[bodies, :3] += forces
        data.xfrc_applied[bodies, 3:] += torques + lever


def noise_resistance(fluid: FluidModel, centres, frames, radii) -> np.ndarray:
    """The resistance whose noise the disks get (world components): the fluid's; where it couples the
    frame with the disks (stokes), with the rods' resistive part added back (their
    resistance through the disks' translations, rods.uncouple's): the disks' part alone is not positive
    definite for thick frames, and with it added the disks carry the rods' noise but for their spin."""
    R = fluid.resistance(centres, frames, radii)
    if fluid.couples_frame:
        from ..fluids.stokes import rods

        part = np.zeros_like(R)
        rods.uncouple(np.ascontiguousarray(centres), np.ascontiguousarray(radii), fluid.mu, fluid.frame_radius, part)
        R = R - part
    return R


def rod_roots(rods: frame.Rods, qpos, couples_frame: bool) -> np.ndarray:
    """The square roots (K, 6) of the rods' principal resistances that their own noise takes: all of them,
    or where the fluid couples the frame with the disks only the spin about each rod's axis (the rest is
    in the disks' noise: noise_resistance)."""
    roots = np.sqrt(rods.principal(qpos))
    if couples_frame:
        spin = np.zeros_like(roots, dtype=bool)
        spin[np.arange(len(rods.axes)), 3 + rods.axes] = True
        roots = np.where(spin, roots, 0.0)
    return roots


@jit.kernel
def _isolated_noise(points, frames, com, root, scale, w, out):
    """out (N, 6): world force and torque about each body's centre of mass com (N, 3) of the random wrench
    scale T_n (root_n * w_n) on disk n at points[n], T_n = diag(frames[n], frames[n]) (its axes as columns):
    covariance scale^2 T diag(root^2) T^T, the disk's resistance times 2 kT / dt."""
    for n in range(points.shape[0]):
        for i in range(3):
            f = 0.0
            t = 0.0
            for j in range(3):
                f += frames[n, i, j] * root[n, j] * w[n, j]
                t += frames[n, i, j] * root[n, 3 + j] * w[n, 3 + j]
            out[n, i] = scale * f
            out[n, 3 + i] = scale * t
        r0, r1, r2 = points[n, 0] - com[n, 0], points[n, 1] - com[n, 1], points[n, 2] - com[n, 2]
        out[n, 3] += r1 * out[n, 2] - r2 * out[n, 1]
        out[n, 4] += r2 * out[n, 0] - r0 * out[n, 2]
        out[n, 5] += r0 * out[n, 1] - r1 * out[n, 0]
