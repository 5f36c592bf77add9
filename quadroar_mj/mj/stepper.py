"""MuJoCo runs at one step: the model compiled for a program's sample times, shape servos following the
program, rollout in chunks, and the records of a run (contact sensors, MuJoCo's warning counters).

Drag paths (build.build, the drag argument): "plugin" (default, the fast path: the model's own engine
plugin, quadroar.lowre, with matched inertia, stepped by mujoco.rollout in chunks), "native" (the same C
code as a process-wide mjcb_passive callback), "actuators" (implicit velocity-bias actuators,
light inertia, also rollout), and "callback" (the Python reference drag.PassiveDrag, stepped by mj_step
from Python; it takes any fluid model, coupled ones included).
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import warnings
from collections.abc import Callable

import mujoco
import numpy as np
from mujoco import rollout

from .. import fluids
from .. import regime as settings
from ..programs import Program
from ..regime import DRAGS, MAX_STEPS, WALL_STEPS_PER_PERIOD  # noqa: F401 (part of this module's API)
from ..scene import Scene
from ..swimmer import DISK_NAMES, Swimmer
from ..trajectory import Trajectory
from . import build, drag, names
from . import regime as mjregime
from .drag import compiled as compiled_fluid

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
SERVO_SHAPE = names.SERVO_SHAPE
#: Steps per rollout call: bounds the state buffer (~ 5 MB) however long the run, and how long a run
#: goes on before it sees an interrupt or a cancellation (progress is reported after each call).
_CHUNK_STEPS = 1 << 14


@dataclasses.dataclass(frozen=True)
class Run:
    """A prepared MuJoCo run: the compiled swimmer, its fluid and its regime numbers."""

    built: build.Built
    fluid: fluids.FluidModel
    regime: settings.Regime
    period: float
    coarse_dt: float  # the step of the unrefined run
    refine: int  # 2 for the fine run of a Richardson pair
    stokes: float
    notes: tuple[str, ...]
    #: per-step forces (mj.thermal.Langevin: thermal noise, an external force), stepped from Python
    thermal: object | None = None

    @property
    def period_steps(self) -> float:
        return round(self.period / self.built.model.opt.timestep, 3)

    def summary(self) -> str:
        m = self.built.model
        if self.built.inertia == "matched":
            regime = (
                f"inertia matched to the drag: Stokes number {self.stokes:.2g} ~ dt/T, the explicit "
                "step is the quasi-static Euler step"
            )
        else:
            regime = f"Stokes number {self.stokes:.2g} (inertia-negligible below {mjregime.ST_WARN:g})"
        return (
            f"mujoco: {self.built.drag} drag on {len(drag.find_disks(m).names)} disks, "
            f"dt = {m.opt.timestep:.4g} ({self.period_steps} steps/period), {regime}"
        )


def prepare(
    sw: Swimmer,
    program: Program,
    t: np.ndarray,
    *,
    regime: settings.Regime = settings.Regime(),
    fluid: fluids.FluidModel | None = None,
    drag: str = "plugin",
    refine: int = 1,
    position=(0, 0, 0),
    quaternion=(1, 0, 0, 0),
    scene: Scene | str | None = None,
) -> Run:
    """Compile the swimmer with a timestep that divides the typical sample interval, and check the regime.

    The coarse step is the largest that divides the median sample interval and is at most
    period / steps_per_period; the model's step is that divided by ``refine`` (2 for the fine run of a
    Richardson pair: exactly half the step). Shorter intervals (phase boundaries) get smaller steps.
    """
    fluid = compiled_fluid(fluid or fluids.FreeSpace(sw.mu), drag)
    gap = float(np.median(np.diff(t))) if t.size > 1 else program.period
    coarse = gap / max(1, math.ceil(gap / (program.period / regime.steps_per_period) - 1e-9))
    dt = coarse / refine
    shape0, _ = program.shape(t[:1])
    # MuJoCo's own warnings while the model is built and checked are collected: where the regime is
    # refused they are not printed (its error says it in one line), else each is reported once, as a line
    with mjregime.engine_warnings() as engine:
        built = build.build(
            sw,
            fluid,
            timestep=dt,
            regime=regime,
            drag=drag,
            initial=(position, quaternion, shape0[0]),
            scene=scene,
            contact_step=program.period / settings.CONTACT_STEPS_PER_PERIOD,
            textures=False,  # a simulation's model is never rendered (rendering.Replay builds its own)
        )
        check_scale(built, sw)
        stokes = mjregime.stokes_number(built.model, fluid, program.period, rods=built.rods)
        _, rates = program.shape(0.5 * (t[1:] + t[:-1]) if t.size > 1 else t)
        turn = float(np.abs(rates[..., 1:]).max()) * dt
        # the farthest a rim point moves in one step relative to the frame centre: flange plus rim speed
        travel = float(np.max(np.abs(rates[..., 0]) + sw.a * np.abs(rates[..., 1:]).max(axis=-1))) * dt
        notes = mjregime.regime_notes(
            stokes,
            steps_per_period=round(program.period / dt),
            max_disk_turn=turn,
            inertia=built.inertia,
            contact=(travel, regime.contact_margin * sw.a) if walled(scene) else None,
        )
    for note in [*(f"building the MuJoCo model: {m}" for m in dict.fromkeys(engine)), *notes]:
        warnings.warn(note, mjregime.RegimeWarning, stacklevel=2)
    return Run(built, fluid, regime, program.period, coarse, refine, stokes, tuple(notes))


def check_scale(built: build.Built, sw: Swimmer) -> None:
    """Refuse a run whose disks' mass or rotational inertia falls below what MuJoCo resolves
    (mjregime.MIN_INERTIA): at the micro scale in SI units the inertia matched to the drag goes as
    mu a^3 dt, and MuJoCo takes it for zero, so the swimmer would not move (a silent wrong result)."""
    m = built.model
    bodies = m.site_bodyid[drag.find_disks(m).site_ids]
    smallest = float(min(m.body_mass[bodies].min(), m.body_inertia[bodies].min()))
    if not smallest >= mjregime.MIN_INERTIA:
        raise mjregime.RegimeError(
            f"{sw.a:g} with viscosity {sw.mu:g}: the disks' {built.inertia} inertia is {smallest:.3g}, below "
            f"what MuJoCo resolves ({mjregime.MIN_INERTIA:g}), and the swimmer would not move. MuJoCo needs "
            "lengths, viscosity and time near 1: give the scenario in units of the disk radius, the viscosity "
            "and the stroke period (the motion scales exactly; the analytic backend takes any scale)",
            key="geometry.a",
        )


def walled(scene) -> bool:
    if scene is None:
        return False
    return (Scene(scene) if isinstance(scene, str) else scene).has_walls


def substeps(run: Run, t: np.ndarray) -> np.ndarray:
    """MuJoCo steps in each sample interval: refine x those of the coarse step, so that the two runs of a
    Richardson pair always have exactly halved steps."""
    return run.refine * np.maximum(1, np.ceil(np.diff(t) / run.coarse_dt - 1e-9).astype(np.int64))


def controls(run: Run, program: Program, t: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Servo controls for every step of the sample intervals t[0]..t[-1], the n-th cut into steps[n]
    equal steps: q_ref(t_k) + tau (q_ref(t_k+1) - q_ref(t_k)) / dt_k.

    With kp = kv / (2 dt), this puts each joint on q_ref(t_k+1) at the end of its step (quasi-statically),
    and halves any tracking error per step.
    """
    dt = np.repeat(np.diff(t) / steps, steps)
    first = np.repeat(t[:-1], steps)
    index = np.arange(dt.size) - np.repeat(np.cumsum(steps) - steps, steps)
    tk = np.append(first + index * dt, t[-1])
    shape, _ = program.shape(tk)
    q = shape[:, SERVO_SHAPE]
    ctrl = np.zeros((dt.size, run.built.model.nu))
    ctrl[:, run.built.servo_ids] = q[:-1] + run.built.servo_tau * np.diff(q, axis=0) / dt[:, None]
    return ctrl


def initial_state(built: build.Built, program: Program, t0: float, position, quaternion) -> np.ndarray:
    m = built.model
    d = mujoco.MjData(m)
    shape, _ = program.shape(np.array([t0]))
    names.set_pose(m, d, position, quaternion, shape[0])
    d.time = t0
    state = np.empty(mujoco.mj_stateSize(m, STATE))
    mujoco.mj_getState(m, d, state, STATE)
    return state


def load_slot(built: build.Built) -> slice | None:
    """Where a run's states (STATE) hold the loads the engine plugin's coupled path keeps of each step
    (build.LOADS numbers a disk, then the power: native/drag.c qm_coupled_step), or None: a model with its
    one host instance declared for them (build.build, a coupled fluid on mujoco.drag: plugin)."""
    m = built.model
    disks = int(np.sum([m.site(i).name in DISK_NAMES for i in range(m.nsite)]))
    need = build.LOADS * disks + 1
    if built.drag != "plugin" or m.nplugin != 1 or disks == 0 or m.plugin_statenum[0] != need:
        return None
    start = mujoco.mj_stateSize(m, STATE & (mujoco.mjtState.mjSTATE_PLUGIN - 1)) + int(m.plugin_stateadr[0])
    return slice(start, start + need)


def qpos_of(m: mujoco.MjModel, states: np.ndarray) -> np.ndarray:
    return states[..., 1 : 1 + m.nq]


def qvel_of(m: mujoco.MjModel, states: np.ndarray) -> np.ndarray:
    return states[..., 1 + m.nq : 1 + m.nq + m.nv]


def pose_and_shape(built: build.Built, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows of qpos (N, nq) as position (N, 3), unit quaternion (N, 4) and shape (N, 5): s the mean of the
    two body-link slides, then the four disk hinges."""
    joints = qpos[:, built.shape_qpos]
    shape = np.empty((qpos.shape[0], 5))
    shape[:, 0] = 0.5 * (joints[:, 0] + joints[:, 1])
    shape[:, 1:] = joints[:, 2:]
    quat = qpos[:, 3:7] / np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    return qpos[:, :3].copy(), quat, shape


def run_trajectory(run: Run, program: Program, t: np.ndarray, **options) -> Trajectory:
    """Step the prepared model through the sample times t and return the sampled trajectory (options:
    run_steps's: the start pose, progress, registered)."""
    return run_steps(run, program, t, **options).trajectory()


def run_steps(
    run: Run,
    program: Program,
    t: np.ndarray,
    *,
    position=(0, 0, 0),
    quaternion=(1, 0, 0, 0),
    progress: Callable[[float], None] | None = None,
    registered: bool = False,
) -> stepping:
    """run_trajectory's steps, all taken: its trajectory with or without the disks' loads, and the loads,
    are then the caller's to ask for (the accuracy control computes them for the one run it keeps)."""
    steps = stepping(run, program, t, position=position, quaternion=quaternion, registered=registered)
    for done in steps:
        if progress is not None:
            progress(done / (t.size - 1))
    return steps


class stepping:
    """The steps of a prepared run through the sample times t, as an iterator: each iteration runs one
    rollout call (consecutive sample intervals with the same step, at most _CHUNK_STEPS steps) and gives
    the index of the last sample it reached; ``qpos`` holds the samples so far, ``piece(lo, hi)`` the
    trajectory between two reached samples and ``trajectory()``, at the end, the whole one."""

    def __init__(
        self,
        run: Run,
        program: Program,
        t: np.ndarray,
        *,
        position=(0, 0, 0),
        quaternion=(1, 0, 0, 0),
        registered: bool = False,
    ):
        """registered: the caller holds the run's drag callback (drag.drag_callback) installed."""
        self.run, self.program, self.t, self.registered = run, program, t, registered
        m = run.built.model
        self.qpos = np.empty((t.size, m.nq))
        self.qvel = np.empty((t.size, m.nv))
        self.state = initial_state(run.built, program, t[0], position, quaternion)
        self.qpos[0] = qpos_of(m, self.state)
        self.qvel[0] = qvel_of(m, self.state)
        self.data = mujoco.MjData(m)
        self.contacts = ContactLog(m, t.size)
        self.dt = m.opt.timestep
        # the plugin's loads of the step that starts at each sample (its first step), where it keeps them
        self.slot = load_slot(run.built)
        self.recorded = None if self.slot is None else np.full((t.size, self.slot.stop - self.slot.start), np.nan)

    def __iter__(self):
        run, program, t = self.run, self.program, self.t
        m, data, qpos, qvel, contacts = run.built.model, self.data, self.qpos, self.qvel, self.contacts
        state = self.state
        callback = drag.drag_callback(run.built, run.fluid)
        subs = substeps(run, t)
        dts = np.diff(t) / subs
        python = run.built.drag == "callback" or run.thermal is not None
        nstate = state.size
        done = np.concatenate([[0], np.cumsum(subs)])  # steps before each sample
        n_samples = t.size
        try:
            with contextlib.nullcontext() if python or callback is None or self.registered else callback:
                i = 0
                while i < n_samples - 1:
                    # a block: consecutive intervals of at most _CHUNK_STEPS steps in all (at least one
                    # interval), their controls at once
                    b = max(i + 1, int(np.searchsorted(done, done[i] + _CHUNK_STEPS, side="right")) - 1)
                    ctrl = controls(run, program, t[i : b + 1], subs[i:b])
                    states = np.empty((1, ctrl.shape[0], nstate))
                    sensors = np.empty((1, ctrl.shape[0], m.nsensordata))
                    k = 0  # step offset in the block
                    first = i
                    while i < b:
                        # a run of the block: consecutive intervals with the same step, one rollout call
                        j = i + 1
                        while j < b and abs(dts[j] - dts[i]) <= 1e-12 * dts[i]:
                            j += 1
                        n = int(subs[i:j].sum())
                        build.set_timestep(run.built, dts[i])
                        if python:
                            states[0, k : k + n], sensors[0, k : k + n] = step_python(
                                m, data, state, ctrl[k : k + n], callback, rematch=run, forces=run.thermal
                            )
                        else:
                            rollout.rollout(
                                [m],
                                [data],
                                state[None],
                                ctrl[None, k : k + n],
                                nstep=n,
                                state=states[:, k : k + n],
                                sensordata=sensors[:, k : k + n],
                                skip_checks=True,
                            )
                        ends = k + np.cumsum(subs[i:j])
                        reached = states[0, ends - 1]
                        qpos[i + 1 : j + 1], qvel[i + 1 : j + 1] = qpos_of(m, reached), qvel_of(m, reached)
                        if self.recorded is not None and not python:  # each interval's first step's loads
                            self.recorded[i:j] = states[0, ends - subs[i:j], self.slot]
                        state = states[0, k + n - 1].copy()
                        k += n
                        i = j
                        build.set_timestep(run.built, self.dt)  # between rollout calls, as built
                        if i == b:  # the block's contacts, at once (before its last sample is handed on)
                            contacts.record(first, sensors[0, :k], subs[first:b])
                        yield i
        finally:
            build.set_timestep(run.built, self.dt)

    def piece(self, lo: int, hi: int, loads: bool = True) -> Trajectory:
        """The samples lo..hi (reached) as a trajectory: position, quaternion and shape, and (loads) the
        disks' loads (drag.sample_loads) where the run has a drag."""
        position, quat, shape = pose_and_shape(self.run.built, self.qpos[lo : hi + 1])
        extra = self.loads(lo, hi) if loads else {}
        return Trajectory(t=self.t[lo : hi + 1], position=position, quaternion=quat, shape=shape, extra=extra)

    def loads(self, lo: int = 0, hi: int | None = None) -> dict:
        """The disks' loads and the power at the samples lo..hi (default: all): those the plugin's steps
        kept (_kept), else drag.sample_loads, a fluid evaluation a sample; none without a drag."""
        hi = self.t.size - 1 if hi is None else hi
        built, forces = self.run.built, self.run.thermal
        rods = built.rods
        if built.drag == "none":
            if not getattr(forces, "drags", False):
                return {}
            rods = forces.rods  # the forces drag the disks and the rods themselves (mj.overdamped)
        kept = self._kept(lo, hi) if rods is None and forces is None else None
        if kept is not None:
            return kept
        return drag.sample_loads(built.model, self.run.fluid, self.qpos[lo : hi + 1], self.qvel[lo : hi + 1], rods)

    def _kept(self, lo: int, hi: int) -> dict | None:
        """The loads at the samples lo..hi from the recorded states (load_slot: those of the step that
        starts at each sample), the last sample's evaluated (it starts no step); None where the run kept
        none."""
        end = min(hi + 1, self.t.size - 1)
        if self.recorded is None or end <= lo or not np.isfinite(self.recorded[lo:end]).all():
            return None
        rows = self.recorded[lo:end]
        wrench = rows[:, :-1].reshape(end - lo, -1, build.LOADS)
        out = {"disk_force": wrench[..., :3], "disk_torque": wrench[..., 3:], "power": rows[:, -1]}
        if end <= hi:
            m, fluid = self.run.built.model, self.run.fluid
            last = drag.sample_loads(m, fluid, self.qpos[end : hi + 1], self.qvel[end : hi + 1])
            out = {key: np.concatenate([value, last[key]]) for key, value in out.items()}
        return out

    def trajectory(self, loads: bool = True) -> Trajectory:
        """The whole trajectory with its records (after the iteration has ended); loads: with the disks'
        loads (loads())."""
        run = self.run
        whole = self.piece(0, self.t.size - 1, loads)
        joints = self.qpos[:, run.built.shape_qpos]
        reference, _ = self.program.shape(self.t)
        extra = {
            "tracking_error": np.abs(joints - reference[:, SERVO_SHAPE]),
            "stokes_number": np.array(run.stokes),
            "timestep": np.array(self.dt),
        }
        extra.update(self.contacts.arrays())
        extra.update(whole.extra)  # the disks' loads
        extra["mujoco_warnings"] = warning_counts(self.data)
        return dataclasses.replace(whole, extra=extra)


def warning_counts(data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's warning counters after a run (one per mjtWarning); warns if any is set."""
    counts = np.array([w.number for w in data.warning], dtype=np.int64)
    if counts.any():
        what = ", ".join(f"{mujoco.mjtWarning(i).name} x{n}" for i, n in enumerate(counts) if n)
        message = f"MuJoCo warned during the run ({what}): the run is not to be trusted"
        warnings.warn(message, mjregime.RegimeWarning, stacklevel=3)
    return counts


class ContactLog:
    """Per sample, the wall contact sensors of models/walls.xml (if the scene has them), reduced over the
    steps since the previous sample: wall_gap, the smallest signed distance between the swimmer and a
    wall (negative: penetration; inf: no contact within the margin), and contact_force, the largest
    normal contact force. Sensors are evaluated at the start of each step; sample 0 holds the first
    step's values."""

    def __init__(self, m: mujoco.MjModel, n_samples: int):
        names = ("wall_gap", "wall_force")
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, n) for n in names]
        self.adr = None if min(ids) < 0 else [int(m.sensor_adr[i]) for i in ids]
        self.gap = np.full(n_samples, np.inf)
        self.force = np.zeros(n_samples)

    def record(self, first: int, sensors: np.ndarray, steps: np.ndarray) -> None:
        """Sensor rows of the steps of samples first+1.. (steps: how many steps each interval took)."""
        if self.adr is None:
            return
        g, f = self.adr
        gap = np.where(sensors[:, g] > 0, sensors[:, g + 1], np.inf)
        force = np.where(sensors[:, f] > 0, sensors[:, f + 1], 0.0)
        starts = np.concatenate([[0], np.cumsum(steps)[:-1]])
        n = steps.size
        self.gap[first + 1 : first + 1 + n] = np.minimum.reduceat(gap, starts)
        self.force[first + 1 : first + 1 + n] = np.maximum.reduceat(force, starts)
        if first == 0:
            self.gap[0], self.force[0] = gap[0], force[0]

    def arrays(self) -> dict:
        return {} if self.adr is None else {"wall_gap": self.gap, "contact_force": self.force}


def step_python(
    m, data, state, ctrl, callback, rematch: Run | None = None, forces=None
) -> tuple[np.ndarray, np.ndarray]:
    """mj_step from Python under the callback: (states, sensordata) per step, as rollout returns them;
    forces (mj.thermal.Langevin), if given, sets each step's applied forces before it.

    For a pose-dependent fluid with matched inertia the disk inertia follows the resistance: after each
    step, from that step's kinematics, for the next one (as the native callback does from inside the
    step)."""
    mujoco.mj_setState(m, data, state, STATE)
    out = np.empty((ctrl.shape[0], state.size))
    sensors = np.empty((ctrl.shape[0], m.nsensordata))
    follow = rematch is not None and rematch.fluid.pose_dependent and rematch.built.inertia == "matched"
    disks = drag.find_disks(m) if follow else None
    with callback if callback is not None else contextlib.nullcontext():
        for k in range(ctrl.shape[0]):
            data.ctrl[:] = ctrl[k]
            if forces is not None:
                forces.apply(m, data)
            mujoco.mj_step(m, data)
            mujoco.mj_getState(m, data, out[k], STATE)
            sensors[k] = data.sensordata
            if follow:
                mjregime.rematch_inertia(m, data, rematch.fluid, rematch.built.timestep, disks)
    return out, sensors
