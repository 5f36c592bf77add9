"""Fluid models in MuJoCo: the disks found by name; drag applied by the model's own engine plugin
(quadroar.lowre, plugin.py: the default), as a Python mjcb_passive callback (the readable reference, any
fluid model), as a native C callback (the same C code as the plugin's, process-wide), or as implicit
velocity-bias actuators (any inertia; what the stand-in viewer file uses).

Disks are the sites whose names match ``DISK_SITES`` (D1, D2, ...), at the disk centres with the site
frame along the disk's axes (z = normal) and the site size equal to the disk radius; any model that
follows this convention, with any number of disks, gets drag unchanged.
"""

from __future__ import annotations

import ctypes
import dataclasses
import re
import threading

import mujoco
import numpy as np

from ..fluids import FluidModel
from ..fluids.base import NativeResistance
from . import frame, native

DISK_SITES = r"^D\d+$"
#: Order of the per-disk drag actuators: forces along the site axes x, y, z, then torques about them.
DRAG_AXES = ("fx", "fy", "fz", "tx", "ty", "tz")
#: The native library's inertia re-match (qm_matched_fn; regime.matched_mass calls the same function).
MATCHED_ENTRY = "qm_matched_mass"


@dataclasses.dataclass(frozen=True)
class Disks:
    """The disks of a compiled model: site ids, their bodies and radii."""

    names: tuple[str, ...]
    site_ids: np.ndarray
    body_ids: np.ndarray
    radii: np.ndarray


def find_disks(model: mujoco.MjModel, pattern: str = DISK_SITES) -> Disks:
    """Disk-centre sites of ``model`` whose names match ``pattern``; raises if there are none."""
    regex = re.compile(pattern)
    ids = [i for i in range(model.nsite) if regex.match(model.site(i).name)]
    if not ids:
        raise ValueError(
            f"the model has no disk sites named like {pattern!r}; add a site at each disk "
            "centre, its frame along the disk axes (z normal) and its size the disk radius"
        )
    ids = np.array(ids)
    return Disks(
        tuple(model.site(i).name for i in ids), ids, model.site_bodyid[ids].copy(), model.site_size[ids, 0].copy()
    )


def disk_state(model: mujoco.MjModel, data: mujoco.MjData, disks: Disks):
    """(centres (N, 3), frames (N, 3, 3), twists (N, 6)) in world components; twists are (v, w)."""
    return frame.site_state(model, data, disks.site_ids)


def sample_loads(
    model: mujoco.MjModel, fluid: FluidModel, qpos: np.ndarray, qvel: np.ndarray, rods: frame.Rods | None = None
) -> dict:
    """disk_force and disk_torque (N, K, 3), world components, about each disk's centre: the fluid's
    wrenches (forces.wrenches) on the disks at the states (qpos, qvel) of N samples, what the drag
    callback applies in the step that starts there; and the power (N,) that drag dissipates,
    -sum of wrench . twist, with the frame's rods' (frame.powers) if given. In batches of forces.CHUNK
    samples."""
    from .. import forces

    disks = find_disks(model)
    data = mujoco.MjData(model)
    n, k = qpos.shape[0], disks.site_ids.size
    kr = 0 if rods is None else len(rods.names)
    force, torque, power = np.empty((n, k, 3)), np.empty((n, k, 3)), np.empty(n)
    for lo in range(0, n, forces.CHUNK):
        hi = min(n, lo + forces.CHUNK)
        centres, frames, twists = np.empty((hi - lo, k, 3)), np.empty((hi - lo, k, 3, 3)), np.empty((hi - lo, k, 6))
        rod_frames, rod_twists = np.empty((hi - lo, kr, 3, 3)), np.empty((hi - lo, kr, 6))
        for i in range(lo, hi):
            data.qpos[:], data.qvel[:] = qpos[i], qvel[i]
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_comVel(model, data)
            centres[i - lo], frames[i - lo], twists[i - lo] = disk_state(model, data, disks)
            if rods is not None:
                _, rod_frames[i - lo], rod_twists[i - lo] = frame.site_state(model, data, rods.site_ids)
        w = forces.wrenches(fluid, centres, frames, disks.radii, twists)
        force[lo:hi], torque[lo:hi] = w[..., :3], w[..., 3:]
        power[lo:hi] = -(w * twists).sum(axis=(1, 2))
        if rods is not None:
            power[lo:hi] += frame.powers(rods, rod_frames, rod_twists, qpos[lo:hi], qvel[lo:hi])
    return {"disk_force": force, "disk_torque": torque, "power": power}


def apply_wrenches(model, data, disks: Disks, centres, wrenches, target: np.ndarray) -> None:
    """Add world wrenches (N, 6), each acting at its disk centre, to the generalised force ``target``."""
    for n in range(disks.site_ids.size):
        mujoco.mj_applyFT(model, data, wrenches[n, :3], wrenches[n, 3:], centres[n], int(disks.body_ids[n]), target)


def attach_actuators(spec: mujoco.MjSpec, fluid: FluidModel, pattern: str = DISK_SITES) -> list[str]:
    """Add the fluid as velocity-bias actuators on every disk site of ``spec``; returns their names.

    For each disk, six `general` actuators with a site transmission along the disk's own axes, gain 0
    and bias -c * velocity, c from ``fluid.principal_resistance(radius)``: exactly -R (v, w) for a fluid
    that is diagonal in the disk axes, and differentiated by the implicitfast integrator, so it stays
    stable in the inertia-negligible regime at any step.
    """
    regex = re.compile(pattern)
    names = []
    sites = [s for s in spec.sites if regex.match(s.name)]
    if not sites:
        raise ValueError(f"the model has no disk sites named like {pattern!r}")
    for site in sites:
        coeffs = fluid.principal_resistance(site.size[0])
        if coeffs is None:
            raise ValueError(
                f"fluid model {fluid.name!r} is not diagonal in the disk axes; "
                "use the mjcb_passive callback (PassiveDrag) for it"
            )
        for k, axis in enumerate(DRAG_AXES):
            act = spec.add_actuator(name=f"{site.name}_drag_{axis}", trntype=mujoco.mjtTrn.mjTRN_SITE, target=site.name)
            gear = np.zeros(6)
            gear[k] = 1.0
            act.gear = gear
            act.gainprm[:] = 0.0
            act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
            act.biasprm[:3] = [0.0, 0.0, -float(coeffs[k])]
            act.group = 5
            names.append(act.name)
    return names


# MuJoCo callbacks are process-global: one manager decides what is installed, so that each model gets
# its own drag and models nobody registered still reach the callback that was installed before.
_lock = threading.Lock()
_python: dict[int, PassiveDrag] = {}
_native: dict[int, NativeDrag] = {}
_plugin: dict[int, PluginDrag] = {}  # registered for the engine plugin: no callback installed for them
_previous = None
_installed = False


def _call_previous(model, data):
    if isinstance(_previous, ctypes._CFuncPtr):
        _previous(ctypes.c_void_p(model._address), ctypes.c_void_p(data._address))
    elif _previous is not None:
        _previous(model, data)


def _dispatch(model, data):
    key = model._address
    entry = _python.get(key)
    if entry is not None:
        entry.apply(model, data)
    elif key in _native:
        native.library().qm_passive(key, data._address)
    else:
        _call_previous(model, data)


def _reinstall():
    """Install what the registrations need (called with _lock held)."""
    global _previous, _installed
    if not _python and not _native:
        if _installed:
            mujoco.set_mjcb_passive(_previous)
            _previous, _installed = None, False
        return
    if not _installed:
        _previous, _installed = mujoco.get_mjcb_passive(), True
    if not _python and (_previous is None or isinstance(_previous, ctypes._CFuncPtr)):
        lib = native.library()
        lib.qm_set_previous(ctypes.cast(_previous, ctypes.c_void_p) if _previous is not None else None)
        mujoco.set_mjcb_passive(lib.qm_passive)
    else:
        mujoco.set_mjcb_passive(_dispatch)


class _Registration:
    """Install on enter, remove on exit; subclasses say where they register."""

    _table: dict

    def __enter__(self):
        with _lock:
            key = self.model._address
            if key in _python or key in _native or key in _plugin:
                raise RuntimeError("this model already has a drag callback installed")
            self._register()
            self._table[key] = self
            _reinstall()
        return self

    def __exit__(self, *exc):
        with _lock:
            if self._table.pop(self.model._address, None) is not None:
                self._unregister()
            _reinstall()
        return False

    def _register(self):
        pass

    def _unregister(self):
        pass


class PassiveDrag(_Registration):
    """The fluid as a Python mjcb_passive callback: the readable reference, for any fluid model.

    Each step it reads every disk's centre, frame and twist, asks the fluid model for all wrenches at
    once, and adds them to qfrc_passive. Use it as a context manager; it drags only ``model`` (other
    models in the process are passed to whatever callback was installed before) and restores the
    previous callback when the last drag callback exits. The force is explicit: the model needs
    inertia matched to the drag (model.Regime(inertia="matched")) or a tiny step to be stable.
    Don't compile models inside the block: MuJoCo raises while a Python callback is installed.
    rods: the frame's rods (frame.find_rods), dragged too.
    """

    _table = _python

    def __init__(
        self, model: mujoco.MjModel, fluid: FluidModel, pattern: str = DISK_SITES, rods: frame.Rods | None = None
    ):
        self.model, self.fluid, self.rods = model, fluid, rods
        self.disks = find_disks(model, pattern)

    def apply(self, model, data):
        centres, frames, twists = disk_state(model, data, self.disks)
        wrenches = self.fluid.wrenches(centres, frames, self.disks.radii, twists)
        apply_wrenches(model, data, self.disks, centres, wrenches, data.qfrc_passive)
        if self.rods is not None:
            frame.apply(model, data, self.rods, data.qfrc_passive)


class NativeDrag(_Registration):
    """The fluid as the native (C) mjcb_passive callback of native/drag.c: the fast explicit path.

    For fluid models that are diagonal in each disk's axes (``principal_resistance``, free space), or
    that offer a compiled per-disk resistance (``native_kernel``, walls). rematch_dt: re-match the disk
    bodies' inertia to the resistance every step, for that step (pose-dependent fluids with matched
    inertia; the model is written into). Same contract as PassiveDrag: per model, restores what was
    there before; works inside mujoco.rollout, whose threads call it without the GIL. rods: the frame's
    rods (frame.find_rods), dragged by the same C code.
    """

    _table = _native

    def __init__(
        self,
        model: mujoco.MjModel,
        fluid: FluidModel,
        pattern: str = DISK_SITES,
        rematch_dt: float | None = None,
        rods: frame.Rods | None = None,
    ):
        self.model, self.fluid, self.rods = model, fluid, rods
        self.disks = find_disks(model, pattern)
        self.sites = np.ascontiguousarray(self.disks.site_ids, dtype=np.int32)
        self.rematch_dt = rematch_dt
        coefs = [fluid.principal_resistance(r) for r in self.disks.radii]
        self.coupled = fluid.native_coupled_kernel() if fluid.coupled else None
        if fluid.coupled and self.coupled is None:
            raise ValueError(
                f"fluid model {fluid.name!r} couples the disks and has no native kernel here; "
                "use the Python callback (PassiveDrag) for it"
            )
        self.kernel = None if self.coupled or all(c is not None for c in coefs) else fluid.native_kernel()
        if self.kernel is None and self.coupled is None and any(c is None for c in coefs):
            raise ValueError(
                f"fluid model {fluid.name!r} has neither principal resistances nor a native kernel; "
                "use the Python callback (PassiveDrag) for it"
            )
        self.coefs = np.ascontiguousarray(coefs if self.kernel is None else np.zeros((len(coefs), 6)), dtype=float)

    def _register(self):
        lib = native.library()
        if self.sites.size > lib.qm_max_disks():
            raise ValueError(f"the native drag handles at most {lib.qm_max_disks()} disks per model")
        sites = self.sites.ctypes.data_as(ctypes.POINTER(ctypes.c_int))
        self._radii = np.ascontiguousarray(self.disks.radii, dtype=float)
        if self.coupled is None and self.kernel is None:
            code = lib.qm_register(
                self.model._address, self.sites.size, sites, self.coefs.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
            )
        else:
            if self.coupled is not None and self.sites.size > lib.qm_max_coupled():
                raise ValueError(f"the native coupled drag handles at most {lib.qm_max_coupled()} disks per model")
            # the coupled path (all disks at once: R times their twists, R's diagonal blocks) and the general
            # one (each disk's resistance) register alike; the C side keeps a pointer to the params, which this
            # object keeps alive
            register = lib.qm_register_coupled if self.coupled is not None else lib.qm_register_general
            entry, params = self.coupled if self.coupled is not None else self.kernel
            address = native.address(entry)
            self._params = np.ascontiguousarray(params, dtype=float)
            code = register(
                self.model._address,
                self.sites.size,
                sites,
                self._radii.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                self.fluid.mu,
                address,
                self._params.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                self._params.size,
                native.address(MATCHED_ENTRY) if self.rematch_dt else None,
                self.rematch_dt or 0.0,
            )
        if code != 0:
            raise RuntimeError("the native drag registry is full, or the fluid's parameters do not fit")
        if self.rods is not None:
            frame.register(self.model, self.rods, lib)

    def _unregister(self):
        native.library().qm_unregister(self.model._address)


class PluginDrag(NativeDrag):
    """The fluid applied by the model's own engine plugin (quadroar.lowre with ``model: host``, which
    build.build declares for mujoco.drag: plugin): the native registry holds it as for NativeDrag, marked
    for the plugin, and no mjcb_passive callback is installed. Same contract otherwise (any fluid model the
    native callback takes, rollout threads, several models with different fluids in one process)."""

    _table = _plugin

    def _register(self):
        super()._register()
        native.library().qm_mark_plugin(self.model._address, 1)


_V = ctypes.c_void_p
_COUPLED = ctypes.CFUNCTYPE(None, ctypes.c_int, _V, ctypes.c_double, _V, _V, _V, _V, ctypes.c_int, _V, _V)


class CompiledFluid(FluidModel):
    """A coupled fluid model evaluated through its native entry point (native_coupled_kernel, what the
    plugin and the native callback apply), for the MuJoCo backend's own evaluations: the matched inertia,
    the Stokes number and the disks' loads. A MuJoCo run then compiles the fluid's kernels once, for the
    entry point, not a second time for its Python resistance (25 s of a first run near walls). R is
    assembled by the model's native resistance entry where it has one (FluidModel.native_resistance_entry:
    one call), else from R times unit twists (6N calls) and symmetrised; where they fail the inner model's
    refusal is raised (its resistance, at that pose). The wrenches are one call a sample (forces.wrenches
    loops over the samples), NaN where they fail. Everything else is the inner model's."""

    coupled = True

    def __init__(self, inner: FluidModel):
        entry, params = inner.native_coupled_kernel()
        address = native.address(entry)
        self.inner, self.name, self.mu, self.pose_dependent = inner, inner.name, inner.mu, inner.pose_dependent
        self._fn = _COUPLED(address)
        name = inner.native_resistance_entry()
        self._resistance = None if name is None else NativeResistance(native.library(), name, inner.mu, params)
        self._params = np.ascontiguousarray(params, dtype=float)
        self._local = threading.local()  # per thread and disk count: the call's arrays and their addresses

    def __getattr__(self, name):  # anything not evaluated here is the inner model's
        return getattr(self.inner, name)

    def native_coupled_kernel(self):
        return self.inner.native_coupled_kernel()

    def _apply(self, centres, frames, radii, twists):
        """R twist (N, 6) for N disks and their twists (N, 6) (the entry point's diagonal blocks are not
        read). The call's arrays are kept from call to call, one set a thread (their addresses found once:
        most of a call's cost otherwise), and the result copied out."""
        n = radii.size
        buffers = self._local.__dict__.setdefault("buffers", {})
        if n not in buffers:
            arrays = (np.empty(n), np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 6)), np.empty((n, 6)))
            diag = np.empty((n, 6, 6))
            buffers[n] = (*arrays, diag, [a.ctypes.data for a in (*arrays, diag)])
        r, f, c, w, out, diag, (pr, pf, pc, pw, po, pd) = buffers[n]
        r[:], f[:], c[:], w[:] = radii, frames, centres, twists
        self._fn(n, pr, self.mu, pf, pc, pw, self._params.ctypes.data, self._params.size, po, pd)
        return out.copy()

    def resistance(self, centres, frames, radii):
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        n = radii.size
        if self._resistance is not None:
            status, R = self._resistance(centres, frames, radii)
            if status != 0:  # the entry point failed: the inner model says why (it raises)
                self.inner.resistance(centres, frames, radii)
                R[:] = np.nan
            return R
        R = np.empty((6 * n, 6 * n))
        unit = np.zeros(6 * n)
        for j in range(6 * n):
            unit[:] = 0.0
            unit[j] = 1.0
            R[:, j] = self._apply(centres, frames, radii, unit.reshape(n, 6)).reshape(-1)
        if not np.isfinite(R).all():  # the entry point failed: the inner model says why (it raises)
            self.inner.resistance(centres, frames, radii)
        return 0.5 * (R + R.T)

    def wrenches(self, centres, frames, radii, twists):
        radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
        return -self._apply(centres, frames, radii, np.asarray(twists, dtype=float).reshape(-1, 6))

    def __repr__(self):
        return f"CompiledFluid({self.inner!r})"


def compiled(fluid: FluidModel, drag: str) -> FluidModel:
    """The fluid a MuJoCo run evaluates from Python: a coupled model on a native drag path through its
    entry point (CompiledFluid), any other as it is."""
    if drag in ("plugin", "native") and fluid.coupled and fluid.native_coupled_kernel() is not None:
        return CompiledFluid(fluid)
    return fluid


def drag_callback(built, fluid: FluidModel):
    """The context manager that applies the fluid for ``built``'s drag path (None if in the model).

    With matched inertia and a pose-dependent fluid, the native callback re-matches the inertia every
    step (the Python path does it in stepper.step_python). The frame's rods (built.rods) are dragged on
    every path.
    """
    if built.drag in ("native", "plugin"):
        follow = fluid.pose_dependent and built.inertia == "matched"
        kind = PluginDrag if built.drag == "plugin" else NativeDrag
        return kind(built.model, fluid, rematch_dt=built.timestep if follow else None, rods=built.rods)
    if built.drag == "callback":
        return PassiveDrag(built.model, fluid, rods=built.rods)
    return None
