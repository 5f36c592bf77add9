"""The MJCF model for any Swimmer, made from models/quadroar.xml by MjSpec edits by name, and its regime.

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

import dataclasses
import math
import warnings

import mujoco
import numpy as np

from . import mjfluid, paths
from .fluid import FluidModel
from .regime import Regime
from .scene import Scene, compile_spec, walls_of  # noqa: F401 (walls_of: part of this module's API)
from .swimmer import DISK_NAMES, Swimmer

MODEL_DIR = paths.MODELS
SWIMMER_XML = MODEL_DIR / "quadroar.xml"

SLIDES = ("body_slide_front", "body_slide_rear")
HINGES = tuple(f"{d}_hinge" for d in DISK_NAMES)
#: Servo actuators in the order of the shape (s, s, th_1..th_4): both slides read +s.
SERVOS = SLIDES + DISK_NAMES
FRAME_GEOMS = ("body_link", "front_flange", "rear_flange")

ST_WARN = 1e-3
ST_ERROR = 0.1


class RegimeError(ValueError):
    """The run's settings leave the regime the backend models (a setting of the scenario's mujoco section)."""


class RegimeWarning(UserWarning):
    """The MuJoCo run leaves the inertia-negligible regime, or its step is too coarse to be accurate."""


def _set_geometry(spec: mujoco.MjSpec, sw: Swimmer, regime: Regime) -> None:
    a, b, l = sw.a, sw.b, sw.l
    half = 0.5 * regime.thickness * a
    spec.body("front_flange").pos = [l, 0, 0]
    spec.body("rear_flange").pos = [-l, 0, 0]
    spec.geom("body_link").fromto = [-0.25 * l, 0, 0, 0.25 * l, 0, 0]
    for name in ("front_flange", "rear_flange"):
        spec.geom(name).fromto = [0, -(b - a), 0, 0, b - a, 0]
    width = 0.012 * (l + b)
    spec.tendon("body_link").width = width
    for name in FRAME_GEOMS:
        geom = spec.geom(name)
        geom.size[0] = width * (2.0 if name == "body_link" else 1.2)
        geom.mass = regime.frame_mass / len(FRAME_GEOMS)
        collision = spec.geom(f"{name}_collision")
        collision.fromto, collision.size[0] = geom.fromto, geom.size[0]
    for n, name in enumerate(DISK_NAMES):
        spec.body(name).pos = [0, b if n in (0, 2) else -b, 0]
        disk = spec.geom(name)
        disk.size[:2] = [a, half]
        disk.mass = regime.disk_mass
        collision = spec.geom(f"{name}_collision")
        collision.size[:2] = [a, half]
        marker = spec.geom(f"{name}_marker")
        marker.size[:] = [0.45 * a, 0.06 * a, half * 1.04]
        marker.pos = [0.5 * a, 0, 0]
        spec.site(name).size[0] = a
    for name in SLIDES:
        spec.joint(name).range = [sw.stroke_min, sw.stroke_max]


def _set_contacts(spec: mujoco.MjSpec, sw: Swimmer, regime: Regime, timestep: float) -> None:
    """Contacts for an overdamped swimmer against the walls (plane geoms wall*, class "wall" of
    models/walls.xml, frictionless: a lubricated contact carries normal load only).

    - margin: the swimmer's collision geoms get regime.contact_margin x a. MuJoCo's contact acts as
      soon as a geom is within it, so a rim moving less than the margin per step is stopped before it
      touches (no interpenetration), and the swimmer rests about one margin from the wall.
    - solimp: the impedance ramps from 0.3 at the edge of the skin to 0.999 (nearly hard) over 0.8 of
      it. A contact that starts soft does not switch on and off from one step to the next (no jitter).
    - solref: time constant at least 2 nominal steps, critically damped (no bounce). MuJoCo clamps it to
      2 steps of the step in use; a short step at a phase boundary would otherwise make it stiffer
      than the matched inertia can follow, and throw the swimmer off the wall.
    """
    margin = regime.contact_margin * sw.a
    for geom in spec.geoms:
        if geom.name.endswith("_collision"):
            geom.margin = margin
        elif geom.name.startswith("wall"):
            geom.solimp[:3] = [0.3, 0.999, 0.8 * margin]
            geom.solref[0] = max(geom.solref[0], 2.0 * timestep)


def _set_servos(spec: mujoco.MjSpec, sw: Swimmer, regime: Regime, timestep: float) -> dict:
    """kv = servo_damping x the drag each joint works against, kp = kv / (2 dt)."""
    from .resistance import disk_principal_resistance

    k = disk_principal_resistance(sw.a, sw.mu)
    slide_drag = 2.0 * k[2]  # two disks pushed broadside: the largest translational drag
    hinge_drag = k[3]
    gains = {}
    for name in SERVOS:
        kv = regime.servo_damping * (slide_drag if name in SLIDES else hinge_drag)
        kp = kv / (2.0 * timestep)
        act = spec.actuator(name)
        act.gainprm[0] = kp
        act.biasprm[:3] = [0.0, -kp, -kv]
        gains[name] = (kp, kv)
    return gains


@dataclasses.dataclass(frozen=True)
class Built:
    """A compiled swimmer: the model, what drives it, and the regime numbers."""

    model: mujoco.MjModel
    spec: mujoco.MjSpec  # what it was compiled from (matched masses are set on the model only)
    servo_ids: np.ndarray  # actuator ids in servo order (front slide, rear slide, th_1..th_4)
    shape_qpos: np.ndarray  # qpos addresses of those joints
    servo_tau: np.ndarray  # kv / kp per servo: ctrl = q_ref + tau q_ref'
    drag_actuators: tuple[str, ...]
    timestep: float
    drag: str  # "native", "callback", "actuators" or "none"
    inertia: str  # "light" or "matched"


DRAG_PATHS = ("native", "callback", "actuators", "none")
#: Matched inertia: eps = MATCH * dt (see the module docstring).
MATCH = 1.0
#: Matched inertia: mass of each frame body, as a share of the lightest disk's. The frame feels no drag;
#: a nearly massless body in contact with a wall makes the contact solver blow up, so it gets some.
FRAME_SHARE = 0.05


_compile = compile_spec


def matched_inertia(model, data, fluid: FluidModel, timestep: float, disks) -> tuple[np.ndarray, np.ndarray]:
    """Per disk, (mass, inertia) matched to the fluid's resistance at data's pose (see _match_inertia)."""
    from .walls import matched_mass

    centres, frames, _ = mjfluid.disk_state(model, data, disks)
    R = fluid.resistance(centres, frames, disks.radii)
    masses, inertias = np.empty(len(disks.names)), np.empty(len(disks.names))
    for n in range(len(disks.names)):
        block = R[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] if fluid.coupled else R[n]
        masses[n], inertias[n] = matched_mass(np.ascontiguousarray(block), MATCH * timestep)
    return masses, inertias


def rematch_inertia(model, data, fluid: FluidModel, timestep: float, disks) -> None:
    """Re-match the disk bodies' mass and inertia to the resistance at the current pose (for fluids that
    depend on the pose, such as walls: the explicit step then stays stable as the resistance grows)."""
    masses, inertias = matched_inertia(model, data, fluid, timestep, disks)
    bodies = model.site_bodyid[disks.site_ids]
    model.body_mass[bodies] = masses
    model.body_inertia[bodies] = inertias[:, None]


def _explicit_inertia(spec: mujoco.MjSpec) -> None:
    """Before a matched-inertia compile: massless geoms, and every body an explicit inertial (centred on
    its disk site, if it has one) that _match_inertia fills in on the compiled model."""
    disk_sites = {site.parent.name: site.pos for site in spec.sites if site.name in DISK_NAMES}
    for geom in spec.geoms:
        geom.mass = 0.0
    for body in spec.bodies:
        if body is spec.worldbody:
            continue
        body.explicitinertial = True
        body.iquat = [1, 0, 0, 0]
        body.mass, body.inertia = 1.0, [1.0] * 3
        body.ipos = disk_sites.get(body.name, [0, 0, 0])


def _match_inertia(model: mujoco.MjModel, fluid: FluidModel, timestep: float, initial=None) -> None:
    """Give each disk body mass and inertia proportional to its drag; everything else almost none.

    The drag is the fluid's resistance at the initial pose (position, quaternion, shape (5,); default
    home), in each disk's own axes: mass = eps x the mean of the extreme translational resistances,
    inertia = eps x that of the rotational ones, so that lambda dt stays within [1/1.2, 1.2] for the
    free-space disk (edgewise/broadside = 2/3). A pose-dependent fluid stays stable while its resistance
    stays below about 1.6 times the one it was matched to, or if rematch_inertia follows it.
    Set on the compiled model (then mj_setConst), so that building costs one compile.
    """
    data = mujoco.MjData(model)
    if initial is not None:
        set_pose(model, data, *initial)
    mujoco.mj_kinematics(model, data)
    disks = mjfluid.find_disks(model)
    masses, inertias = matched_inertia(model, data, fluid, timestep, disks)
    lightest = float(masses.min())
    a2 = float(np.min(disks.radii)) ** 2
    model.body_mass[1:] = FRAME_SHARE * lightest
    model.body_inertia[1:] = FRAME_SHARE * lightest * a2
    bodies = model.site_bodyid[disks.site_ids]
    model.body_mass[bodies] = masses
    model.body_inertia[bodies] = inertias[:, None]
    mujoco.mj_setConst(model, data)


def shape_qpos(model: mujoco.MjModel) -> np.ndarray:
    """qpos addresses of the shape joints: front slide, rear slide, D1..D4 hinges."""
    return np.array([model.jnt_qposadr[model.joint(n).id] for n in SLIDES + HINGES])


#: Shape component each servo follows: both slides read +s, then th_1..th_4.
SERVO_SHAPE = [0, 0, 1, 2, 3, 4]


def set_pose(model: mujoco.MjModel, data: mujoco.MjData, position, quaternion, shape) -> None:
    """Put the swimmer at a pose (X_c, body-to-world quaternion) and shape (s, th_1..th_4)."""
    data.qpos[:3] = position
    data.qpos[3:7] = quaternion
    data.qpos[shape_qpos(model)] = np.asarray(shape, dtype=float)[SERVO_SHAPE]


def build(
    sw: Swimmer,
    fluid: FluidModel | None,
    *,
    timestep: float,
    regime: Regime = Regime(),
    drag: str = "native",
    scene: Scene | str | None = None,
    initial=None,
) -> Built:
    """Compile the swimmer for ``sw`` with the fluid attached.

    drag: "native" (fast path: the C callback of mjfluid.NativeDrag, matched inertia), "callback" (the
    Python reference mjfluid.PassiveDrag, matched inertia), "actuators" (the fluid's principal
    resistances as implicit actuators inside the model, light inertia) or "none".
    scene: a Scene (or a scene's name; lights, cameras, tank and walls) to compile around the swimmer;
    None: the swimmer alone.
    initial: (position, quaternion, shape) where matched inertia is matched (default: home).
    """
    if drag not in DRAG_PATHS:
        raise ValueError(f"drag must be one of {', '.join(DRAG_PATHS)}, got {drag!r}")
    inertia = regime.inertia or ("light" if drag in ("actuators", "none") else "matched")
    if isinstance(scene, str):
        scene = Scene(scene)
    spec = scene.spec() if scene is not None else mujoco.MjSpec.from_file(str(SWIMMER_XML))
    _set_geometry(spec, sw, regime)
    spec.option.timestep = timestep
    _set_contacts(spec, sw, regime, timestep)
    gains = _set_servos(spec, sw, regime, timestep)
    if inertia == "matched":
        _explicit_inertia(spec)
    names: list[str] = []
    if drag == "actuators" and fluid is not None:
        names = mjfluid.attach_actuators(spec, fluid)
    if inertia == "matched":
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    model = _compile(spec)
    if inertia == "matched":
        _match_inertia(model, fluid, timestep, initial)
    servo_ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in SERVOS])
    tau = np.array([gains[n][1] / gains[n][0] for n in SERVOS])
    built = Built(model, spec, servo_ids, shape_qpos(model), tau, tuple(names), timestep, drag, inertia)
    set_timestep(built, timestep)
    return built


def set_timestep(built: Built, dt: float) -> None:
    """Step the model with dt; with matched inertia, the servo joints' armature follows (kv dt, see the
    module docstring)."""
    m = built.model
    m.opt.timestep = dt
    if built.inertia == "matched":
        ids = built.servo_ids
        dofs = m.jnt_dofadr[m.actuator_trnid[ids, 0]]
        m.dof_armature[dofs] = -m.actuator_biasprm[ids, 2] * m.actuator_gear[ids, 0] ** 2 * dt


def drag_callback(built: Built, fluid: FluidModel):
    """The context manager that applies the fluid for ``built``'s drag path (None if in the model).

    With matched inertia and a pose-dependent fluid, the native callback re-matches the inertia every
    step (the Python path does it in mujoco_backend._step_python).
    """
    if built.drag == "native":
        follow = fluid.pose_dependent and built.inertia == "matched"
        return mjfluid.NativeDrag(built.model, fluid, rematch_dt=built.timestep if follow else None)
    if built.drag == "callback":
        return mjfluid.PassiveDrag(built.model, fluid)
    return None


def drag_matrix(model: mujoco.MjModel, data: mujoco.MjData, fluid: FluidModel) -> np.ndarray:
    """The fluid's damping in joint space, C = sum_n J_n^T R_n J_n (nv, nv), at data's configuration."""
    disks = mjfluid.find_disks(model)
    centres, frames, _ = mjfluid.disk_state(model, data, disks)
    R = fluid.resistance(centres, frames, disks.radii)
    J = np.zeros((6 * disks.site_ids.size, model.nv))
    for n, sid in enumerate(disks.site_ids):
        mujoco.mj_jacSite(model, data, J[6 * n : 6 * n + 3], J[6 * n + 3 : 6 * n + 6], int(sid))
    if not fluid.coupled:
        R = _block_diag(R)
    return J.T @ R @ J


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


def stokes_number(model: mujoco.MjModel, fluid: FluidModel, period: float, qpos=None) -> float:
    """Slowest inertial relaxation time over the period: max eig(C^-1 M) / T at qpos (default home).

    C is the fluid's damping plus the servos' (the frame's own links feel no drag: its motion relative
    to the flanges is damped by the slide servos).
    """
    data = mujoco.MjData(model)
    if qpos is not None:
        data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    C = drag_matrix(model, data, fluid) + servo_damping_matrix(model)
    relax = np.linalg.eigvals(np.linalg.solve(C, M)).real.max()
    return float(relax / period)


def check_regime(
    st: float,
    *,
    steps_per_period: int,
    max_disk_turn: float,
    inertia: str = "light",
    contact: tuple[float, float] | None = None,
) -> list[str]:
    """Warnings (as text) for a run's regime; raises ValueError where the assumption breaks outright.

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
    for note in notes:
        warnings.warn(note, RegimeWarning, stacklevel=3)
    return notes


VIEWER_XML = MODEL_DIR / "quadroar_free_space.xml"


def viewer_xml(sw: Swimmer = Swimmer(), *, period: float = 2 * math.pi, regime: Regime = Regime()) -> str:
    """The scene with the free-space drag attached as actuators, as one MJCF file for any MuJoCo tool."""
    from .fluid import FreeSpace

    built = build(
        sw, FreeSpace(sw.mu), timestep=period / regime.steps_per_period, regime=regime, scene="free", drag="actuators"
    )
    header = (
        "<!-- Generated by `python -m quadroar_mj.model` from scene.xml and quadroar.xml, with the "
        "free-space drag as velocity-bias actuators. Do not edit: edit the sources and regenerate. "
        "Open it with: python -m mujoco.viewer --mjcf models/quadroar_free_space.xml -->\n"
    )
    return header + built.spec.to_xml()


if __name__ == "__main__":
    VIEWER_XML.write_text(viewer_xml())
    print(f"wrote {VIEWER_XML}")
