"""The MuJoCo backend: the swimmer as MJCF, shape servos following the program, the fluid every step.

Drag paths (build.build, the drag argument): "native" (default, the fast path: the C mjcb_passive callback with matched
inertia, stepped by mujoco.rollout in chunks), "actuators" (implicit velocity-bias actuators, light
inertia, also rollout), and "callback" (the Python reference drag.PassiveDrag, stepped by mj_step
from Python; it takes any fluid model, coupled ones included).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import importlib
import math
import threading
import warnings
from collections.abc import Callable

import mujoco
import numpy as np
from mujoco import rollout

from .. import extrapolation
from .. import fluid as fluids
from .. import regime as settings
from ..programs import PiecewiseLinear, Program
from ..regime import DRAGS, MAX_STEPS, WALL_STEPS_PER_PERIOD  # noqa: F401 (part of this module's API)
from ..scene import Scene
from ..swimmer import Swimmer
from ..trajectory import Trajectory
from . import build, drag, names
from . import regime as mjregime

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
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
    drag: str = "native",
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
    fluid = fluid or fluids.FreeSpace(sw.mu)
    gap = float(np.median(np.diff(t))) if t.size > 1 else program.period
    coarse = gap / max(1, math.ceil(gap / (program.period / regime.steps_per_period) - 1e-9))
    dt = coarse / refine
    shape0, _ = program.shape(t[:1])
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
    stokes = mjregime.stokes_number(built.model, fluid, program.period)
    _, rates = program.shape(0.5 * (t[1:] + t[:-1]) if t.size > 1 else t)
    turn = float(np.abs(rates[..., 1:]).max()) * dt
    # the farthest a rim point moves in one step relative to the frame centre: flange plus rim speed
    travel = float(np.max(np.abs(rates[..., 0]) + sw.a * np.abs(rates[..., 1:]).max(axis=-1))) * dt
    notes = mjregime.check_regime(
        stokes,
        steps_per_period=round(program.period / dt),
        max_disk_turn=turn,
        inertia=built.inertia,
        contact=(travel, regime.contact_margin * sw.a) if _walled(scene) else None,
    )
    return Run(built, fluid, regime, program.period, coarse, refine, stokes, tuple(notes))


def _walled(scene) -> bool:
    if scene is None:
        return False
    return (Scene(scene) if isinstance(scene, str) else scene).has_walls


def substeps(run: Run, t: np.ndarray) -> np.ndarray:
    """MuJoCo steps in each sample interval: refine x those of the coarse step, so that the two runs of a
    Richardson pair always have exactly halved steps."""
    return run.refine * np.maximum(1, np.ceil(np.diff(t) / run.coarse_dt - 1e-9).astype(np.int64))


def _controls(run: Run, program: Program, t: np.ndarray, steps: np.ndarray) -> np.ndarray:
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


def _initial_state(built: build.Built, program: Program, t0: float, position, quaternion) -> np.ndarray:
    m = built.model
    d = mujoco.MjData(m)
    shape, _ = program.shape(np.array([t0]))
    names.set_pose(m, d, position, quaternion, shape[0])
    d.time = t0
    state = np.empty(mujoco.mj_stateSize(m, _STATE))
    mujoco.mj_getState(m, d, state, _STATE)
    return state


def _qpos(m: mujoco.MjModel, states: np.ndarray) -> np.ndarray:
    return states[..., 1 : 1 + m.nq]


def _pose_and_shape(built: build.Built, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows of qpos (N, nq) as position (N, 3), unit quaternion (N, 4) and shape (N, 5): s the mean of the
    two body-link slides, then the four disk hinges."""
    joints = qpos[:, built.shape_qpos]
    shape = np.empty((qpos.shape[0], 5))
    shape[:, 0] = 0.5 * (joints[:, 0] + joints[:, 1])
    shape[:, 1:] = joints[:, 2:]
    quat = qpos[:, 3:7] / np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    return qpos[:, :3].copy(), quat, shape


def run_trajectory(
    run: Run,
    program: Program,
    t: np.ndarray,
    *,
    position=(0, 0, 0),
    quaternion=(1, 0, 0, 0),
    progress: Callable[[float], None] | None = None,
    registered: bool = False,
) -> Trajectory:
    """Step the prepared model through the sample times t and return the sampled trajectory (registered:
    as stepping's)."""
    steps = stepping(run, program, t, position=position, quaternion=quaternion, registered=registered)
    for done in steps:
        if progress is not None:
            progress(done / (t.size - 1))
    return steps.trajectory()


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
        self.state = _initial_state(run.built, program, t[0], position, quaternion)
        self.qpos[0] = _qpos(m, self.state)
        self.data = mujoco.MjData(m)
        self.contacts = _ContactLog(m, t.size)
        self.dt = m.opt.timestep

    def __iter__(self):
        run, program, t = self.run, self.program, self.t
        m, data, qpos, contacts = run.built.model, self.data, self.qpos, self.contacts
        state = self.state
        callback = drag.drag_callback(run.built, run.fluid)
        subs = substeps(run, t)
        dts = np.diff(t) / subs
        python = run.built.drag == "callback"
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
                    ctrl = _controls(run, program, t[i : b + 1], subs[i:b])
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
                            states[0, k : k + n], sensors[0, k : k + n] = _step_python(
                                m, data, state, ctrl[k : k + n], callback, rematch=run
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
                        qpos[i + 1 : j + 1] = _qpos(m, states[0, k + np.cumsum(subs[i:j]) - 1])
                        state = states[0, k + n - 1].copy()
                        k += n
                        i = j
                        build.set_timestep(run.built, self.dt)  # between rollout calls, as built
                        if i == b:  # the block's contacts, at once (before its last sample is handed on)
                            contacts.record(first, sensors[0, :k], subs[first:b])
                        yield i
        finally:
            build.set_timestep(run.built, self.dt)

    def piece(self, lo: int, hi: int) -> Trajectory:
        """The samples lo..hi (reached) as a trajectory: position, quaternion and shape."""
        position, quat, shape = _pose_and_shape(self.run.built, self.qpos[lo : hi + 1])
        return Trajectory(t=self.t[lo : hi + 1], position=position, quaternion=quat, shape=shape)

    def trajectory(self) -> Trajectory:
        """The whole trajectory with its records (after the iteration has ended)."""
        run = self.run
        whole = self.piece(0, self.t.size - 1)
        joints = self.qpos[:, run.built.shape_qpos]
        reference, _ = self.program.shape(self.t)
        extra = {
            "tracking_error": np.abs(joints - reference[:, SERVO_SHAPE]),
            "stokes_number": np.array(run.stokes),
            "timestep": np.array(self.dt),
        }
        extra.update(self.contacts.arrays())
        extra["mujoco_warnings"] = _warnings(self.data)
        return dataclasses.replace(whole, extra=extra)


def integrate(
    sw: Swimmer,
    program: Program,
    t: np.ndarray,
    *,
    regime: settings.Regime = settings.Regime(),
    fluid: fluids.FluidModel | None = None,
    drag: str = "native",
    position=(0, 0, 0),
    quaternion=(1, 0, 0, 0),
    progress: Callable[[float], None] | None = None,
    log: Callable[[str], None] | None = None,
    scene: Scene | str | None = None,
    max_steps: float = settings.MAX_STEPS,
    workers: int | None = None,
) -> Trajectory:
    """Simulate in MuJoCo over the sample times t, to the regime's accuracy: runs at the step h of
    regime.steps_per_period, then h/2, h/4, ..., combined by Romberg extrapolation (extrapolation.py)
    until the error estimate meets regime.tolerance (regime.min_runs at least: the three an extrapolated
    result needs, whose estimate is the column below; then one at a time, none beyond
    regime.max_steps_per_period or max_steps in all: then a RegimeWarning says what was reached).

    workers: threads for the first regime.min_runs runs, which are needed whatever the estimate says
    (default: the machine's cores); they run side by side on the compiled drag paths (MuJoCo's rollout
    and the native callback release the GIL), one at a time on the Python callback. The result is the
    same, bit for bit, whatever the number of workers.

    scene: None (the swimmer alone, in free space) or a Scene (or a scene's name) to run in. The result's
    extra arrays add steps_per_period (of each run) and, with an estimate, step_error (the estimated
    position error per sample), attitude_step_error (rad) and error_estimate (the number compared with the
    tolerance).
    """
    fluid = fluid or fluids.FreeSpace(sw.mu)
    table = extrapolation.Romberg(
        column=regime.column, moves=not (_walled(scene) or fluid.pose_dependent), floor=max(sw.l, sw.b)
    )
    periods = (t[-1] - t[0]) / program.period
    levels: list[int] = []  # steps per period of the runs so far
    # progress as a share of the runs planned (a run at h / 2^k costs 2^k coarse runs), never backwards
    cost = {"done": 0.0, "planned": 2.0**regime.min_runs - 1, "shown": 0.0}

    def advance(fraction, refine):
        cost["shown"] = max(cost["shown"], min(1.0, (cost["done"] + refine * fraction) / cost["planned"]))
        progress(cost["shown"])

    def make(refine):
        return prepare(
            sw,
            program,
            t,
            regime=regime,
            fluid=fluid,
            drag=drag,
            refine=refine,
            position=position,
            quaternion=quaternion,
            scene=scene,
        )

    def add(message):
        """One more run, at half the last one's step."""
        refine = 2 ** len(levels)
        run = make(refine)
        if log is not None:
            log(message(run))
        part = None if progress is None else (lambda f, r=refine: advance(f, r))
        table.add(run_trajectory(run, program, t, position=position, quaternion=quaternion, progress=part))
        levels.append(round(run.period_steps))
        cost["done"] += refine

    workers = settings.threads(drag, workers)
    if workers > 1 and regime.min_runs > 1:
        runs = [make(2**k) for k in range(regime.min_runs)]  # compiled before any callback is installed
        if log is not None:
            steps = ", ".join(str(round(r.period_steps)) for r in runs)
            log(f"{runs[0].summary()}; runs at {steps} steps/period, {min(workers, len(runs))} at a time")
        for run, traj in zip(
            runs, _side_by_side(runs, program, t, position, quaternion, workers, progress), strict=True
        ):
            table.add(traj)
            levels.append(round(run.period_steps))
        cost["done"], cost["shown"] = cost["planned"], 1.0

    estimate = None
    while True:
        if table.levels < regime.min_runs:
            add(
                lambda run: (
                    run.summary()
                    if not levels
                    else f"mujoco: run {len(levels) + 1} at {round(run.period_steps)} steps/period"
                )
            )
            continue
        if regime.tolerance == 0:
            break
        estimate = table.estimate()
        if estimate.relative <= regime.tolerance:
            break
        finer = 2 * levels[-1]
        if finer > regime.max_steps_per_period or periods * (sum(levels) + finer) > max_steps:
            limit = (
                f"mujoco.max_steps_per_period {regime.max_steps_per_period}"
                if finer > regime.max_steps_per_period
                else f"the most solver steps a run may take, {max_steps:.0e},"
            )
            warnings.warn(
                f"mujoco: the error estimate {estimate.relative:.2g} is above mujoco.tolerance "
                f"{regime.tolerance:g} after runs at up to {levels[-1]} steps/period ({limit} stops the next): "
                "raise mujoco.max_steps_per_period or mujoco.tolerance",
                mjregime.RegimeWarning,
                stacklevel=2,
            )
            break
        cost["planned"] = cost["done"] + 2 ** len(levels)
        add(
            lambda run, estimate=estimate: (
                f"mujoco: error estimate {estimate.relative:.2g} > mujoco.tolerance {regime.tolerance:g}: "
                f"one more run, at {round(run.period_steps)} steps/period"
            )
        )
    result = table.result()
    extra = dict(result.extra, steps_per_period=np.array(levels))
    if table.estimated:  # the loop's last estimate is the result's (with tolerance 0, the three runs')
        if estimate is None:
            estimate = table.estimate()
        extra.update(
            step_error=estimate.position,
            attitude_step_error=estimate.attitude,
            error_estimate=np.array(estimate.relative),
        )
    return dataclasses.replace(result, extra=extra)


class _Cancelled(Exception):
    """Another run of a side-by-side set failed or was interrupted: this one stops at its next chunk."""


def _side_by_side(runs, program, t, position, quaternion, workers, progress) -> list[Trajectory]:
    """The runs' trajectories, `workers` at a time, the finest first. Every run's drag callback is
    installed here before any run starts and removed after all have ended, so that the native registry
    does not change while a run steps; progress gets the share of the steps done, never backwards. The
    first error (an interrupt raised from progress, a failed run, a signal here) stops the other runs at
    their next chunk and is raised."""
    lock = threading.Lock()
    cancel = threading.Event()
    planned = sum(run.refine for run in runs)
    done = dict.fromkeys((run.refine for run in runs), 0.0)
    shown = [0.0]

    def part(refine):
        def report(fraction):
            if cancel.is_set():
                raise _Cancelled
            if progress is None:
                return
            with lock:
                done[refine] = fraction
                value = sum(k * f for k, f in done.items()) / planned
                if value > shown[0]:
                    shown[0] = value
                    progress(value)

        return report

    with contextlib.ExitStack() as stack:
        for run in runs:
            callback = drag.drag_callback(run.built, run.fluid)
            if callback is not None:
                stack.enter_context(callback)
        with concurrent.futures.ThreadPoolExecutor(min(workers, len(runs))) as pool:
            futures = {
                run.refine: pool.submit(
                    run_trajectory,
                    run,
                    program,
                    t,
                    position=position,
                    quaternion=quaternion,
                    progress=part(run.refine),
                    registered=True,
                )
                for run in sorted(runs, key=lambda run: -run.refine)
            }
            try:
                concurrent.futures.wait(futures.values(), return_when=concurrent.futures.FIRST_EXCEPTION)
                failed = [f for f in futures.values() if f.done() and f.exception() is not None]
                if failed:
                    raise failed[0].exception()
                return [futures[run.refine].result() for run in runs]
            except BaseException:
                cancel.set()  # the others stop at their next chunk; the pool waits for them
                raise


def _warnings(data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's warning counters after a run (one per mjtWarning); warns if any is set."""
    counts = np.array([w.number for w in data.warning], dtype=np.int64)
    if counts.any():
        what = ", ".join(f"{mujoco.mjtWarning(i).name} x{n}" for i, n in enumerate(counts) if n)
        message = f"MuJoCo warned during the run ({what}): the run is not to be trusted"
        warnings.warn(message, mjregime.RegimeWarning, stacklevel=3)
    return counts


class _ContactLog:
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


def _step_python(m, data, state, ctrl, callback, rematch: Run | None = None) -> tuple[np.ndarray, np.ndarray]:
    """mj_step from Python under the callback: (states, sensordata) per step, as rollout returns them.

    For a pose-dependent fluid with matched inertia the disk inertia follows the resistance: after each
    step, from that step's kinematics, for the next one (as the native callback does from inside the
    step)."""
    mujoco.mj_setState(m, data, state, _STATE)
    out = np.empty((ctrl.shape[0], state.size))
    sensors = np.empty((ctrl.shape[0], m.nsensordata))
    follow = rematch is not None and rematch.fluid.pose_dependent and rematch.built.inertia == "matched"
    disks = drag.find_disks(m) if follow else None
    with callback:
        for k in range(ctrl.shape[0]):
            data.ctrl[:] = ctrl[k]
            mujoco.mj_step(m, data)
            mujoco.mj_getState(m, data, out[k], _STATE)
            sensors[k] = data.sensordata
            if follow:
                mjregime.rematch_inertia(m, data, rematch.fluid, rematch.built.timestep, disks)
    return out, sensors


def report(traj: Trajectory, swimmer: Swimmer, regime: settings.Regime, log: Callable[[str], None]) -> None:
    """Log what a run's extra arrays say: shape tracking, wall contacts, the runs and their error estimate."""
    worst = traj.extra["tracking_error"].max(axis=0)
    log(
        f"mujoco: shape tracking error max |s - s_ref| = {worst[:2].max():.2e}, "
        f"max |th - th_ref| = {worst[2:].max():.2e} rad"
    )
    if "wall_gap" in traj.extra:
        gap = float(traj.extra["wall_gap"].min())
        log(
            "mujoco: walls: no contact"
            if math.isinf(gap)
            else f"mujoco: walls: closest approach {gap / swimmer.a:.3g} a "
            f"({'PENETRATION' if gap < 0 else 'clear'}; contact skin {regime.contact_margin:g} a), "
            f"largest contact force {traj.extra['contact_force'].max():.3g}"
        )
    runs = ", ".join(str(n) for n in traj.extra["steps_per_period"])
    how = "extrapolated from runs" if regime.extrapolate and traj.extra["steps_per_period"].size > 1 else "runs"
    if "error_estimate" in traj.extra:
        estimate = float(traj.extra["error_estimate"])
        log(
            f"mujoco: {how} at {runs} steps/period; error estimate {estimate:.2g} (position at most "
            f"{traj.extra['step_error'].max():.3g}, attitude {traj.extra['attitude_step_error'].max():.2g} rad), "
            f"mujoco.tolerance {regime.tolerance:g}: {'met' if estimate <= regime.tolerance else 'NOT MET'}"
        )
    else:
        log(f"mujoco: {how} at {runs} steps/period; no error estimate (mujoco.tolerance 0)")


def __getattr__(name: str):
    """Old names kept for one release: ``simulate`` (a Scenario in MuJoCo) is the MuJoCo backend's now
    (``quadroar_mj.backends.mujoco.simulate``): the engine takes swimmers, programs and fluids."""
    if name == "simulate":
        warnings.warn(
            "quadroar_mj.mj.run.simulate moved to quadroar_mj.backends.mujoco.simulate", DeprecationWarning, 2
        )
        return importlib.import_module("quadroar_mj.backends.mujoco").simulate
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class Session:
    """One MuJoCo run advanced piece by piece from its own state (velocities, servos and contacts carried
    from piece to piece), for callers that decide the program as it goes (the environments): built once,
    for pieces of `piece` time units of `steps` MuJoCo steps each (one run, no accuracy control)."""

    def __init__(self, sw: Swimmer, fluid: fluids.FluidModel, *, piece: float, steps: int, scene: Scene | None = None):
        probe = PiecewiseLinear((0.0, piece), ((0.0,) * 5, (0.0,) * 5), unit=2 * math.pi)
        regime = settings.Regime(steps_per_period=round(steps * probe.period / piece), extrapolate=False, tolerance=0.0)
        bounded = scene is not None and scene.has_walls
        path = "native" if type(fluid).runs_natively(bounded) else "callback"
        self.prepared = prepare(
            sw, probe, np.array([0.0, piece]), regime=regime, fluid=fluid, drag=path, scene=scene if bounded else None
        )
        self.callback = drag.drag_callback(self.prepared.built, fluid)
        self.python = self.prepared.built.drag == "callback"
        if self.callback is not None and not self.python:
            self.callback.__enter__()
        m = self.prepared.built.model
        # a pose-dependent fluid re-matches the disks' inertia in the model every step: each reset
        # starts from the inertia it was built with, and from a fresh MjData (no solver warm start)
        self.inertia = (m.body_mass.copy(), m.body_inertia.copy())

    def reset(self, position, quaternion, shape) -> None:
        """Start again at rest at a pose and a shape."""
        m = self.prepared.built.model
        m.body_mass[:], m.body_inertia[:] = self.inertia
        self.data = mujoco.MjData(m)
        hold = PiecewiseLinear((0.0, 1.0), (tuple(shape), tuple(shape)), unit=2 * math.pi)
        self.state = _initial_state(self.prepared.built, hold, 0.0, position, quaternion)

    def advance(self, program: Program, t0: float, t1: float):
        """Run the program over [t0, t1] from the state; returns (position, quaternion, shape, contact:
        whether the swimmer was within a wall's contact skin, where the wall pushes back)."""
        m = self.prepared.built.model
        t = np.array([t0, t1])
        subs = substeps(self.prepared, t)
        ctrl = _controls(self.prepared, program, t, subs)
        n = int(subs.sum())
        build.set_timestep(self.prepared.built, (t1 - t0) / n)
        if self.python:
            states, sensors = _step_python(m, self.data, self.state, ctrl, self.callback, rematch=self.prepared)
        else:
            states = np.empty((1, n, self.state.size))
            sensors = np.empty((1, n, m.nsensordata))
            rollout.rollout([m], [self.data], self.state[None], ctrl[None], nstep=n, state=states, sensordata=sensors)
            states, sensors = states[0], sensors[0]
        self.state = states[-1].copy()
        position, quat, shape = (v[0] for v in _pose_and_shape(self.prepared.built, _qpos(m, self.state)[None]))
        contacts = _ContactLog(m, 2)
        contact = False
        if contacts.adr is not None:
            contacts.record(0, sensors, np.array([n]))
            contact = bool(np.isfinite(contacts.gap[1]))
        return position, quat, shape, contact

    def close(self) -> None:
        if self.callback is not None and not self.python:
            self.callback.__exit__(None, None, None)
            self.callback = None
