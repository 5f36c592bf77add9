"""The MJCF model for any Swimmer, made from models/quadroar.xml by MjSpec edits by name: geometry, contact
settings, shape servos, matched inertia (regime.py), drag actuators; and the viewer's file.

`python -m quadroar_mj.mj.build` regenerates models/quadroar_free_space.xml.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from .. import paths
from ..fluids import FluidModel
from ..regime import Regime
from ..scene import Scene, compile_spec, read_spec, walls_of  # noqa: F401 (walls_of: part of this module's API)
from ..swimmer import DISK_NAMES, Swimmer
from . import frame, plugin
from .drag import attach_actuators
from .names import FRAME_GEOMS, SERVOS, SLIDES, shape_qpos
from .regime import match_inertia

MODEL_DIR = paths.MODELS


SWIMMER_XML = MODEL_DIR / "quadroar.xml"


def _drop_textures(spec: mujoco.MjSpec) -> None:
    """Remove the spec's textures and the materials' references to them (the materials keep their
    colours): nothing a simulation computes depends on them."""
    for material in spec.materials:
        material.textures = [""] * len(material.textures)
    for texture in list(spec.textures):
        spec.delete(texture)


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


def _set_contacts(spec: mujoco.MjSpec, sw: Swimmer, regime: Regime) -> None:
    """Contacts for an overdamped swimmer against the walls (plane geoms wall*, class "wall" of
    models/walls.xml, frictionless: a lubricated contact carries normal load only).

    - margin: the swimmer's collision geoms get regime.contact_margin x a. MuJoCo's contact acts as
      soon as a geom is within it, so a rim moving less than the margin per step is stopped before it
      touches (no interpenetration), and the swimmer rests about one margin from the wall.
    - solimp: the impedance ramps from 0.3 at the edge of the skin to 0.999 (nearly hard) over 0.8 of
      it. A contact that starts soft does not switch on and off from one step to the next (no jitter).
    - solref: critically damped (no bounce), the time constant set at every step (set_timestep) from
      contact_timeconst, or the scene's own if longer.
    """
    margin = regime.contact_margin * sw.a
    for geom in spec.geoms:
        if geom.name.endswith("_collision"):
            geom.margin = margin
        elif geom.name.startswith("wall"):
            geom.solimp[:3] = [0.3, 0.999, 0.8 * margin]


def _meet(g1: mujoco.MjsGeom, g2: mujoco.MjsGeom) -> bool:
    """MuJoCo's collision filter: can geoms g1 and g2 (in different bodies) touch?"""
    return bool(g1.contype & g2.conaffinity or g2.contype & g1.conaffinity)


def _wall_pairs(spec: mujoco.MjSpec) -> bool:
    """Replace MuJoCo's search for contacts (broad phase, mid phase, filters, every step) by the pairs it
    would find: each wall (geom wall*) with each swimmer collision geom (*_collision) that the filter lets
    meet it, with the contact parameters MuJoCo mixes for them (the wall's condim, friction, solref and
    solimp, as it takes precedence (priority); the larger margin and gap). The same contacts, about 1 us
    a step less in the closed tank (scripts/bench_walls.py). Done only where those are all the contacts the
    search could find: no other geom that collides, no contact pairs or exclusions of the scene's own, no
    two swimmer geoms or two walls that would touch, every wall above its swimmer geoms in priority;
    otherwise the spec is left to MuJoCo's search. Returns whether it was done."""
    walls = [g for g in spec.geoms if g.name.startswith("wall")]
    mine = [g for g in spec.geoms if g.name.endswith("_collision")]
    colliding = [g for g in spec.geoms if g.contype or g.conaffinity]
    if not walls or spec.pairs or spec.excludes or len(colliding) != len(walls) + len(mine):
        return False
    if any(_meet(g, h) for group in (walls, mine) for k, g in enumerate(group) for h in group[k + 1 :]):
        return False
    pairs = [(w, g) for w in walls for g in mine if _meet(w, g)]
    if not pairs or any(w.priority <= g.priority for w, g in pairs):
        return False
    for w, g in pairs:
        slide, spin, roll = w.friction
        spec.add_pair(
            geomname1=w.name,
            geomname2=g.name,
            condim=w.condim,
            friction=[slide, slide, spin, roll, roll],
            solref=list(w.solref),
            solimp=list(w.solimp),
            margin=max(w.margin, g.margin),
            gap=max(w.gap, g.gap),
        )
    for g in colliding:
        g.contype = g.conaffinity = 0
    return True


def contact_timeconst(dt: float, contact_step: float) -> float:
    """The walls' contact time constant at a step dt: 2 sqrt(dt contact_step), 2 dt at contact_step.

    MuJoCo's soft contact is stiff as (matched mass) / timeconst^2, and the matched inertia goes as dt, so
    with a time constant proportional to dt (2 dt, as MuJoCo's own clamp) the contact would stiffen as
    1 / dt and a swimmer pushed against a wall would rest deeper in the skin the coarser the step (0.131 a
    from the wall at 32 steps a period, 0.163 a at 256): the path would not converge with the step. With
    timeconst^2 proportional to dt the contact force is the same function of the penetration at every
    step finer than contact_step. A coarser step keeps 2 dt, the least MuJoCo takes: a shorter time constant
    would make the contact stiffer than the matched inertia can follow, and throw the swimmer off the wall."""
    return 2.0 * max(dt, math.sqrt(dt * contact_step))


def _set_servos(spec: mujoco.MjSpec, sw: Swimmer, regime: Regime, timestep: float) -> dict:
    """kv = servo_damping x the drag each joint works against, kp = kv / (2 dt)."""
    from ..resistance import disk_principal_resistance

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


#: The engine plugin's state numbers a disk where a coupled fluid's steps keep their loads (the fluid's
#: force and torque on it, native/drag.c qm_coupled_step), and one more for the power: mj.stepper.load_slot.
LOADS = 6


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
    drag: str  # "plugin", "native", "callback", "actuators" or "none"
    inertia: str  # "light" or "matched"
    wall_geoms: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=int))
    contact_step: float = 0.0  # contact_timeconst's
    wall_pairs: bool = False  # the wall contacts are the model's contact pairs (_wall_pairs), not its search's
    rods: frame.Rods | None = None  # the frame's rods (frame_radius > 0), dragged on every explicit path
    # what set_timestep writes, found once (it runs around every rollout call): the model's option struct,
    # the solref rows of its wall contacts (the pairs' or the wall geoms') and their time constants as given
    # in the scene, its servo armature array (a view), the servo dofs (in address order) and their armature
    # per unit step
    stepping: tuple = dataclasses.field(init=False, repr=False, compare=False)

    def __post_init__(self):
        m = self.model
        ids = self.servo_ids
        dofs = m.jnt_dofadr[m.actuator_trnid[ids, 0]]
        per_dt = -m.actuator_biasprm[ids, 2] * m.actuator_gear[ids, 0] ** 2
        solref, rows = (m.pair_solref, slice(None)) if self.wall_pairs else (m.geom_solref, self.wall_geoms)
        timeconst = solref[rows, 0].copy()
        # every pair's time constant one number (the wall class's): one column written in place
        column = solref[:, 0] if self.wall_pairs and np.all(timeconst == timeconst[:1]) else None
        # the servo dofs in address order, as a slice where they are a run of addresses (as in quadroar.xml)
        order = np.argsort(dofs)
        dofs, per_dt = dofs[order], per_dt[order]
        if dofs.size and np.array_equal(dofs, np.arange(dofs[0], dofs[0] + dofs.size)):
            dofs = slice(int(dofs[0]), int(dofs[0]) + dofs.size)
        object.__setattr__(self, "stepping", (m.opt, solref, rows, timeconst, column, m.dof_armature, dofs, per_dt))


DRAG_PATHS = ("plugin", "native", "callback", "actuators", "none")


#: Why the actuator drag path refuses a frame of finite radius (the body link's resistance changes with
#: its length, which a fixed actuator bias cannot follow).
NO_FRAME_ACTUATORS = (
    "the frame's drag (frame_radius > 0) needs an explicit drag path: set mujoco.drag to plugin, native or "
    "callback, or geometry.frame_radius: 0"
)


_compile = compile_spec


def _explicit_inertia(spec: mujoco.MjSpec) -> None:
    """Before a matched-inertia compile: massless geoms, and every body an explicit inertial (centred on
    its disk site, if it has one) that match_inertia fills in on the compiled model."""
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


def _declare_host(spec, fluid: FluidModel | None) -> None:
    """The plugin's host instance; a coupled fluid's steps keep their loads in its state (LOADS numbers a
    disk, then the power)."""
    disks = sum(1 for site in spec.sites if site.name in DISK_NAMES)
    plugin.declare_host(spec, LOADS * disks + 1 if fluid is not None and fluid.coupled else 0)


def build(
    sw: Swimmer,
    fluid: FluidModel | None,
    *,
    timestep: float,
    regime: Regime = Regime(),
    drag: str = "plugin",
    scene: Scene | str | None = None,
    initial=None,
    contact_step: float | None = None,
    textures: bool = True,
    pairs: bool = True,
) -> Built:
    """Compile the swimmer for ``sw`` with the fluid attached.

    drag: "plugin" (fast path: the model's own engine plugin, quadroar.lowre, applying the fluid that
    drag.PluginDrag registers; matched inertia), "native" (the same C code as a process-wide mjcb_passive
    callback, drag.NativeDrag), "callback" (the
    Python reference drag.PassiveDrag, matched inertia), "actuators" (the fluid's principal
    resistances as implicit actuators inside the model, light inertia) or "none".
    scene: a Scene (or a scene's name; lights, cameras, tank and walls) to compile around the swimmer;
    None: the swimmer alone.
    initial: (position, quaternion, shape) where matched inertia is matched (default: home).
    contact_step: the step at which the walls' contact time constant is two steps (contact_timeconst);
    default: timestep.
    textures: keep the scene's textures (skybox, the tank's grid). They are only seen in pictures, and
    MuJoCo computes them at every compile (about 20 ms, most of a compile): the simulation's models go
    without (_drop_textures), the renderer's (rendering.Replay) and the viewer's file keep them.
    pairs: the wall contacts as contact pairs, in place of MuJoCo's search, where that finds the same
    contacts (_wall_pairs); False: MuJoCo's search (the same results, slower: for comparisons).
    """
    if drag not in DRAG_PATHS:
        raise ValueError(f"drag must be one of {', '.join(DRAG_PATHS)}, got {drag!r}")
    inertia = regime.inertia or ("light" if drag in ("actuators", "none") else "matched")
    if sw.frame_radius > 0.0 and drag == "actuators":
        raise ValueError(NO_FRAME_ACTUATORS)
    if isinstance(scene, str):
        scene = Scene(scene)
    spec = scene.spec() if scene is not None else read_spec(SWIMMER_XML)
    if drag == "plugin":  # the run's fluid, which drag.PluginDrag registers (the file's own is read without)
        _declare_host(spec, fluid)
    if not textures:
        _drop_textures(spec)
    _set_geometry(spec, sw, regime)
    spec.option.timestep = timestep
    _set_contacts(spec, sw, regime)
    wall_pairs = pairs and _wall_pairs(spec)
    gains = _set_servos(spec, sw, regime, timestep)
    if inertia == "matched":
        _explicit_inertia(spec)
    names: list[str] = []
    if drag == "actuators" and fluid is not None:
        names = attach_actuators(spec, fluid)
    if inertia == "matched":
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    model = _compile(spec)
    rods = frame.find_rods(model, sw) if drag != "none" else None
    if inertia == "matched":
        match_inertia(model, fluid, timestep, initial, rods)
    servo_ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in SERVOS])
    tau = np.array([gains[n][1] / gains[n][0] for n in SERVOS])
    walls = np.array([g for g in range(model.ngeom) if model.geom(g).name.startswith("wall")], dtype=int)
    built = Built(
        model,
        spec,
        servo_ids,
        shape_qpos(model),
        tau,
        tuple(names),
        timestep,
        drag,
        inertia,
        walls,
        contact_step or timestep,
        wall_pairs,
        rods,
    )
    set_timestep(built, timestep)
    return built


def set_timestep(built: Built, dt: float) -> None:
    """Step the model with dt; with matched inertia, the servo joints' armature follows (kv dt, see the
    module docstring)."""
    opt, solref, rows, timeconst, column, armature, dofs, per_dt = built.stepping
    opt.timestep = dt
    if column is not None:  # the contact force the same function of the penetration at every step
        column.fill(max(timeconst[0], contact_timeconst(dt, built.contact_step)))
    elif timeconst.size:
        solref[rows, 0] = np.maximum(timeconst, contact_timeconst(dt, built.contact_step))
    if built.inertia == "matched":
        armature[dofs] = per_dt * dt


VIEWER_XML = MODEL_DIR / "quadroar_free_space.xml"


def viewer_xml(sw: Swimmer = Swimmer(), *, period: float = 2 * math.pi, regime: Regime = Regime()) -> str:
    """The scene with the free-space drag attached as actuators, as one MJCF file for any MuJoCo tool."""
    from ..fluids import FreeSpace

    built = build(
        sw, FreeSpace(sw.mu), timestep=period / regime.steps_per_period, regime=regime, scene="free", drag="actuators"
    )
    header = (
        "<!-- Generated by `python -m quadroar_mj.mj.build` from scene.xml and quadroar.xml, with the "
        "free-space drag as velocity-bias actuators. Do not edit: edit the sources and regenerate. "
        "Open it with: python -m mujoco.viewer --mjcf models/quadroar_free_space.xml -->\n"
    )
    return header + built.spec.to_xml()


if __name__ == "__main__":
    VIEWER_XML.write_text(viewer_xml())
    print(f"wrote {VIEWER_XML}")
