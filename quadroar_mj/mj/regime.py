"""The regime checks of a MuJoCo run: how MuJoCo's inertial dynamics stand in for the paper's inertia-free
Stokes balance (the inertia matched to the drag, the Stokes number, the step), and the warnings and errors
when a run leaves that regime.

The regime is what makes MuJoCo's inertial dynamics stand in for the paper's inertia-free Stokes balance.
Two inertia models, one per kind of drag path:

- "light" (implicit actuator drag): tiny masses, so that the Stokes number St = slowest inertial
  relaxation time / actuation period is << 1; drag and servo damping are integrated implicitly
  (implicitfast), stable at any step.
- "matched" (explicit callbacks, native or Python): each disk's mass and inertia are its drag
  coefficients times the step dt (mass eps (k_edge + k_broad) / 2, inertia eps k_rot, eps = dt), the
  frame almost massless. Every velocity mode then relaxes by a factor |1 - lambda dt| <= 0.2 per step:
  the explicit step is stable and is, to that factor, the quasi-static (inertia-free) Euler step. St is
  about dt / T here: the inertial lag *is* the first-order step error, not a separate physical effect.

In both, the servo stiffness is kp = kv / (2 dt) so that the one explicit servo force stays stable
(dt < 2 kv / kp) at any step.

With matched inertia the step is explicit Euler and each servo joint carries an armature kv dt
(set_timestep). That is the very matrix M + dt kv that implicitfast would factor for the servo damping,
so free motion is unchanged, but MuJoCo's constraint solver sees it too. With implicitfast it does not:
it takes the joint's own tiny mass, so for a disk pressed against a wall it computes a contact force of
order kv dv (the servo's demand at a phase change) where the step then needs one ~1e3 times smaller, and
the swimmer is launched. With the armature the contact force is the one the step applies.
"""

from __future__ import annotations

import contextlib
import warnings

import mujoco
import numpy as np

from ..fluids import FluidModel
from . import drag, frame, native
from .names import set_pose

ST_WARN = 1e-3


ST_ERROR = 0.1


class RegimeError(ValueError):
    """The run's settings leave the regime the backend models: key, the scenario key to change (the
    mujoco section unless said otherwise)."""

    def __init__(self, message: str, key: str = "mujoco"):
        super().__init__(message)
        self.key = key


@contextlib.contextmanager
def engine_warnings():
    """MuJoCo's own warnings while a model is built and checked, collected into the list this yields:
    the engine's (mju_warning, printed on stdout by default) and the compiler's (Python warnings from
    MjSpec.compile). The engine's handler that was installed before is put back (it is process-global,
    like MuJoCo's callbacks); the Python warnings filter too (warnings.catch_warnings: main thread)."""
    previous = mujoco.get_mju_user_warning()
    seen: list[str] = []
    mujoco.set_mju_user_warning(seen.append)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield seen
        seen.extend(str(w.message) for w in caught)
    finally:
        mujoco.set_mju_user_warning(previous)


#: The smallest disk mass or rotational inertia a run may have: MuJoCo takes anything below mjMINVAL
#: (1e-15) for zero, and the swimmer then does not move (mjWARN_INERTIA); with a margin.
MIN_INERTIA = 1e-12


class RegimeWarning(UserWarning):
    """The MuJoCo run leaves the inertia-negligible regime, or its step is too coarse to be accurate."""


#: Matched inertia: eps = MATCH * dt (see the module docstring).
MATCH = 1.0


#: Matched inertia: mass of each frame body, as a share of the lightest disk's. The frame feels no drag;
#: a nearly massless body in contact with a wall makes the contact solver blow up, so it gets some.
FRAME_SHARE = 0.05


def matched_mass(R, dt: float) -> tuple[float, float]:
    """(mass, inertia) matching a disk's 6x6 resistance R: dt x the mean of the extreme eigenvalues of its
    translational and of its rotational block. One implementation, the native library's qm_matched_mass
    (closed-form eigenvalues, Smith 1961), which the native callback and the plugin also call every step
    when they re-match, so that every drag path matches the same inertia to the last bit. Without a C
    compiler (the native library cannot be built), numpy's eigenvalues: the same to 1e-8 (the closed
    form keeps about half its digits at the double eigenvalue of an axisymmetric block)."""
    R = np.ascontiguousarray(R, dtype=float).reshape(6, 6)
    try:
        lib = native.library()
    except native.NativeBuildError:
        ends = [np.linalg.eigvalsh(R[k : k + 3, k : k + 3])[[0, -1]].mean() for k in (0, 3)]
        return dt * float(ends[0]), dt * float(ends[1])
    out = np.empty(2)
    lib.qm_matched_mass(R.ctypes.data, float(dt), out.ctypes.data)
    return float(out[0]), float(out[1])


def matched_inertia(model, data, fluid: FluidModel, timestep: float, disks) -> tuple[np.ndarray, np.ndarray]:
    """Per disk, (mass, inertia) matched to the fluid's resistance at data's pose (see match_inertia)."""
    centres, frames, _ = drag.disk_state(model, data, disks)
    R = fluid.resistance(centres, frames, disks.radii)
    masses, inertias = np.empty(len(disks.names)), np.empty(len(disks.names))
    for n in range(len(disks.names)):
        block = R[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] if fluid.coupled else R[n]
        masses[n], inertias[n] = matched_mass(block, MATCH * timestep)
    return masses, inertias


def rematch_inertia(model, data, fluid: FluidModel, timestep: float, disks) -> None:
    """Re-match the disk bodies' mass and inertia to the resistance at the current pose (for fluids that
    depend on the pose, such as walls: the explicit step then stays stable as the resistance grows)."""
    masses, inertias = matched_inertia(model, data, fluid, timestep, disks)
    bodies = model.site_bodyid[disks.site_ids]
    model.body_mass[bodies] = masses
    model.body_inertia[bodies] = inertias[:, None]


def match_inertia(
    model: mujoco.MjModel, fluid: FluidModel, timestep: float, initial=None, rods: frame.Rods | None = None
) -> None:
    """Give each disk body mass and inertia proportional to its drag; everything else almost none.

    The drag is the fluid's resistance at the initial pose (position, quaternion, shape (5,); default
    home), in each disk's own axes: mass = eps x the mean of the extreme translational resistances,
    inertia = eps x that of the rotational ones, so that lambda dt stays within [1/1.2, 1.2] for the
    free-space disk (edgewise/broadside = 2/3). A pose-dependent fluid stays stable while its resistance
    stays below about 1.6 times the one it was matched to, or if rematch_inertia follows it.
    rods: the frame's rods, whose bodies get inertia matched to their own drag (frame.match_rods; the
    body link's at its length there: from 2 (l + stroke_min) to 2 (l + stroke_max) its across resistance
    changes by less than its length does, and the disks, matched exactly, carry most of every mode).
    Set on the compiled model (then mj_setConst), so that building costs one compile.
    """
    data = mujoco.MjData(model)
    if initial is not None:
        set_pose(model, data, *initial)
    mujoco.mj_kinematics(model, data)
    disks = drag.find_disks(model)
    masses, inertias = matched_inertia(model, data, fluid, timestep, disks)
    lightest = float(masses.min())
    a2 = float(np.min(disks.radii)) ** 2
    model.body_mass[1:] = FRAME_SHARE * lightest
    model.body_inertia[1:] = FRAME_SHARE * lightest * a2
    bodies = model.site_bodyid[disks.site_ids]
    model.body_mass[bodies] = masses
    model.body_inertia[bodies] = inertias[:, None]
    if rods is not None:
        floor = FRAME_SHARE * lightest
        frame.match_rods(model, rods, data.qpos, MATCH * timestep, (floor, floor * a2))
    mujoco.mj_setConst(model, data)


def drag_matrix(
    model: mujoco.MjModel, data: mujoco.MjData, fluid: FluidModel, rods: frame.Rods | None = None
) -> np.ndarray:
    """The fluid's damping in joint space, C = sum_n J_n^T R_n J_n (nv, nv), at data's configuration, the
    frame's rods' included if given."""
    disks = drag.find_disks(model)
    centres, frames, _ = drag.disk_state(model, data, disks)
    R = fluid.resistance(centres, frames, disks.radii)
    J = np.zeros((6 * disks.site_ids.size, model.nv))
    for n, sid in enumerate(disks.site_ids):
        mujoco.mj_jacSite(model, data, J[6 * n : 6 * n + 3], J[6 * n + 3 : 6 * n + 6], int(sid))
    if not fluid.coupled:
        R = _block_diag(R)
    C = J.T @ R @ J
    if rods is not None:
        _, rod_frames, _ = frame.site_state(model, data, rods.site_ids)
        J = np.zeros((6, model.nv))
        for sid, Rk in zip(rods.site_ids, frame.resistances(rod_frames, rods.principal(data.qpos)), strict=True):
            mujoco.mj_jacSite(model, data, J[:3], J[3:], int(sid))
            C += J.T @ Rk @ J
    return C


def _block_diag(blocks: np.ndarray) -> np.ndarray:
    n = blocks.shape[0]
    out = np.zeros((6 * n, 6 * n))
    for i in range(n):
        out[6 * i : 6 * i + 6, 6 * i : 6 * i + 6] = blocks[i]
    return out


def servo_damping_matrix(model: mujoco.MjModel) -> np.ndarray:
    """Velocity damping (nv, nv) of the joint-transmission actuators (the shape servos' kv)."""
    D = np.zeros((model.nv, model.nv))
    for i in range(model.nu):
        if model.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT:
            dof = model.jnt_dofadr[model.actuator_trnid[i, 0]]
            D[dof, dof] -= model.actuator_biasprm[i, 2] * model.actuator_gear[i, 0] ** 2
    return D


def stokes_number(
    model: mujoco.MjModel, fluid: FluidModel, period: float, qpos=None, rods: frame.Rods | None = None
) -> float:
    """Slowest inertial relaxation time over the period: max eig(C^-1 M) / T at qpos (default home).

    C is the fluid's damping (the frame's rods' too, if given) plus the servos' (the frame's motion
    relative to the flanges is damped by the slide servos).
    """
    data = mujoco.MjData(model)
    if qpos is not None:
        data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    C = drag_matrix(model, data, fluid, rods) + servo_damping_matrix(model)
    relax = np.linalg.eigvals(np.linalg.solve(C, M)).real.max()
    return float(relax / period)


def regime_notes(
    st: float,
    *,
    steps_per_period: int,
    max_disk_turn: float,
    inertia: str = "light",
    contact: tuple[float, float] | None = None,
) -> list[str]:
    """What a user should be warned of in a run's regime, as text (the caller warns); raises RegimeError
    where the assumption breaks outright.

    With matched inertia St ~ dt / T by construction (its lag is the step error), so only the step is
    checked. contact: in a scene with walls, (farthest a rim point moves per step, contact margin).
    """
    notes = []
    light = inertia != "matched"
    if light and st > ST_ERROR:
        raise RegimeError(
            f"Stokes number {st:.3g} > {ST_ERROR:g}: inertia is not negligible; "
            "lower mujoco.disk_mass / mujoco.frame_mass"
        )
    if light and st > ST_WARN:
        notes.append(
            f"Stokes number {st:.3g} > {ST_WARN:g}: inertial lag will show at the "
            f"{100 * st:.2g} % level; lower mujoco.disk_mass / mujoco.frame_mass"
        )
    if steps_per_period < 16:
        notes.append(
            f"{steps_per_period} steps per period: expect errors of several % against the "
            "analytic solver (first order in the step); use mujoco.steps_per_period >= 32"
        )
    if max_disk_turn > 0.5:
        notes.append(
            f"the disks turn by up to {max_disk_turn:.2f} rad per step; raise "
            "mujoco.steps_per_period so that they turn by less than 0.5 rad"
        )
    if contact is not None and contact[0] > contact[1]:
        notes.append(
            f"a disk rim moves up to {contact[0]:.3g} per step, more than the contact margin "
            f"{contact[1]:.3g}: it can pass through the contact skin in one step and penetrate a wall; "
            "raise mujoco.steps_per_period or mujoco.contact_margin"
        )
    return notes
