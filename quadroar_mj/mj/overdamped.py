"""Thermal noise in MuJoCo near walls: an overdamped step, implicit in the drag, with the thermal drift.

Near a wall the resistance depends on the pose, and thermal.Langevin's explicit drag on matched masses
fails there (docs/thermal.md): a disk's stiff normal mode in a wall's film rings, and a mass re-matched
every step has no equilibrium of its own. This step does not use matched masses. The model is built with
no drag of its own (light inertia, Euler's integrator), and every step the forces applied make MuJoCo's
explicit step the implicit one of the fluid's drag:

    v' = v + dt A^-1 (f - R v + F) + u,    A = M + dt (D + R),

M the model's (light) mass matrix, D the servos' damping, R = J^T R_fluid J the fluid's resistance in
the joints' velocities (J the disks' site Jacobians), f MuJoCo's own forces (servos, external force),
F Langevin forces of covariance 2 kT R / dt and u the thermal drift. MuJoCo then adds its contact forces
on top, so the walls stay MuJoCo's: hard, through their contact skin. With M << dt R this is the
overdamped Euler-Maruyama step of the analytic backend (brownian.py), in MuJoCo's coordinates: the free
joint's world velocity and body angular velocity, the shape held by its stiff servos.

The drift u = kT div M_pose, M_pose = R_pose^-1 the mobility of the pose with the shape held (the pose
block of R), is a random finite difference along MuJoCo's own generators (world translations and body
rotations, both divergence free for dx dQ, as brownian.py's), so that exp(-U / kT) is stationary:

    u ~ kT (M_pose(q + d S w / 2) - M_pose(q - d S w / 2)) S^-1 w / d,    w ~ N(0, I_6),

S = diag(a, a, a, 1, 1, 1), d = brownian.RFD_DELTA; the displaced poses by mj_integratePos.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .. import brownian, mobility
from ..fluids import FluidModel
from ..swimmer import Swimmer
from . import build, frame
from .regime import servo_damping_matrix
from .thermal import Langevin


class Overdamped(Langevin):
    """The per-step forces of a thermal MuJoCo run near walls (module docstring): qfrc_applied, set by
    ``apply`` before each mj_step (the external force, if any, in it). The model must have no drag of
    its own (build.build(..., drag="none")); the step's integrator is set to Euler here."""

    #: it applies the fluid's drag itself: a run's loads are the fluid's at its states (stepper)
    drags = True

    def __init__(self, built: build.Built, fluid: FluidModel, swimmer: Swimmer, thermal, external=None, *, drift=True):
        if built.drag != "none":
            raise ValueError(f"an overdamped run drags the disks itself: build it with drag 'none', not {built.drag!r}")
        super().__init__(built, fluid, swimmer, thermal, external, near_walls=True)
        m = built.model
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
        self.drift = drift
        free = int(m.jnt_dofadr[m.body_jntadr[self.root]])
        self.pose = slice(free, free + 6)
        self.scale = np.array([swimmer.a] * 3 + [1.0] * 3)  # S: a length for the translations
        self.damping = servo_damping_matrix(m) + np.diag(m.dof_damping)  # D: the servos' kv, the joints' own
        self.scratch = mujoco.MjData(m)
        self.rods = frame.find_rods(m, swimmer)  # the frame's rods, None at radius 0
        sites = [self.disks.site_ids] + ([] if self.rods is None else [self.rods.site_ids])
        self.sites = np.concatenate(sites)
        self.jac = np.empty((6 * self.sites.size, m.nv))
        self.full = np.zeros((6 * self.sites.size, 6 * self.sites.size))  # the grand resistance's buffer

    def apply(self, m: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Set qfrc_applied for the step: the implicit drag, the external force, the noise and the drift."""
        data.qfrc_applied[:] = 0.0
        data.xfrc_applied[:] = 0.0
        mujoco.mj_forward(m, data)
        R, disk = self._resistance(m, data)  # disk and self.jac are buffers: used before _drift refills them
        J = self.jac
        force = np.array(data.qfrc_smooth) - R @ data.qvel
        if self.external is not None:
            self.push(m, data, force)
        if self.kT > 0:
            w = self.rng.standard_normal(disk.shape[0])
            force += math.sqrt(2.0 * self.kT / m.opt.timestep) * (J.T @ (np.linalg.cholesky(disk) @ w))
        dt = m.opt.timestep
        mass = np.empty((m.nv, m.nv))
        mujoco.mj_fullM(m, data, mass)
        dv = dt * np.linalg.solve(mass + dt * (self.damping + R), force)
        if self.drift and self.kT > 0:
            dv[self.pose] += self._drift(m, data)  # v' carries it: the drag removes v's
        data.qfrc_applied[:] = mass @ dv / dt - data.qfrc_smooth

    def _resistance(self, m, data, columns=slice(None)):
        """(R the fluid's resistance in the joints' velocities (their columns: all, or the pose's), the grand
        resistance (6S, 6S) of the disks and the frame's rods, world components) at data's kinematics; the
        sites' Jacobians (6S, nv) left in self.jac. The grand resistance is self.full, a buffer that the next
        call refills. The rods keep their own free-space resistance (frame.py), as in every MuJoCo run."""
        J = self.jac
        for k, site in enumerate(self.sites):
            mujoco.mj_jacSite(m, data, J[6 * k : 6 * k + 3], J[6 * k + 3 : 6 * k + 6], int(site))
        ids = self.disks.site_ids
        disk = self.fluid.resistance(data.site_xpos[ids], data.site_xmat[ids].reshape(-1, 3, 3), self.disks.radii)
        full = self.full
        n = 6 * len(ids)
        if self.fluid.coupled:
            full[:n, :n] = disk
        else:  # (N, 6, 6) blocks on the diagonal, zeros between them
            full[:n, :n] = 0.0
            for k in range(len(ids)):
                full[6 * k : 6 * k + 6, 6 * k : 6 * k + 6] = disk[k]
        rods = self.rods
        if rods is not None:  # their blocks after the disks' (nothing couples them)
            frames = data.site_xmat[rods.site_ids].reshape(-1, 3, 3)
            for k, block in enumerate(frame.resistances(frames, rods.principal(data.qpos))):
                full[n + 6 * k : n + 6 * k + 6, n + 6 * k : n + 6 * k + 6] = block
        Jc = J[:, columns]
        return Jc.T @ full @ Jc, full

    def _pose_resistance(self, m, qpos) -> np.ndarray:
        """R_pose (6, 6) at joint positions qpos: the fluid's resistance's pose block (M_pose's inverse)."""
        d = self.scratch
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        return np.ascontiguousarray(self._resistance(m, d, self.pose)[0])

    def _drift(self, m, data) -> np.ndarray:
        """kT div M_pose by a random finite difference (module docstring), in the pose's velocities."""
        w = self.rng.standard_normal(6)
        delta = brownian.RFD_DELTA
        ends = []
        for sign in (1.0, -1.0):
            qpos = np.array(data.qpos)
            dq = np.zeros(m.nv)
            dq[self.pose] = sign * 0.5 * delta * self.scale * w
            mujoco.mj_integratePos(m, qpos, dq, 1.0)
            ends.append(self._pose_resistance(m, qpos))
        out = np.empty(6)
        mobility.mobility_difference(*ends, w / self.scale / delta, out)  # (M+ - M-) S^-1 w / d
        return self.kT * out


def needs(fluid: FluidModel, swimmer: Swimmer, thermal) -> bool:
    """Whether a MuJoCo run with this thermal setting (brownian.Thermal or None) needs the overdamped step
    rather than thermal.Langevin: thermal noise where the fluid's mobility depends on the pose (near
    walls)."""
    return thermal is not None and thermal.kT > 0 and not brownian.Dynamics(swimmer, fluid).shape_only
