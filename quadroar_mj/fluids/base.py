"""The contract of a fluid model: what the fluid does to all the disks at once, independent of any backend.

A fluid model maps the disks' configuration (centres, orientations, radii, in world components) to a
resistance R; the fluid's wrench on the disks is -R times their twists (Stokes flow is linear in the
velocities). A model sees every disk together, so models that couple the disks to each other
(hydrodynamic interactions) or to walls fit the same slot:

- ``coupled = False``: R is block diagonal and ``resistance`` returns the blocks (N, 6, 6);
  ``coupled = True``: ``resistance`` returns the full (6N, 6N) matrix, disk n in rows 6n..6n+5.
- ``pose_dependent = True`` when R depends on where the swimmer is (walls), not only on its shape: MuJoCo
  then re-matches the disks' inertia every step. The analytic solver takes any model other than the
  paper's free space by solving the 6x6 system at the current pose in every stage of a Runge-Kutta step
  (analytic.integrate(fluid=...)).
- ``applies`` (Bounds): in free space and near walls, near walls only, or in unbounded fluid only;
  ``from_settings(mu, walls, resolution, swimmer)`` makes it from a scenario's fluid section (and the
  swimmer, whose frame a model that couples the disks may couple in too), ``takes_resolution``
  and ``check_resolution`` say what fluid.resolution means for it. The registry (``fluids.MODELS``) and
  its checks and messages are built from these.
- ``clearance`` (models with boundaries): each disk's distance to them, where solvers without contact
  (the analytic one) stop.
- ``principal_resistance(radius)`` is offered by models that are, per disk, constant and diagonal in the
  disk's own axes (free space): MuJoCo then applies them as implicit velocity-bias actuators (fast path).

Twists are (v, w) about each disk centre, wrenches (F, tau), translation first.
"""

from __future__ import annotations

import abc
import concurrent.futures
import ctypes
import enum
import threading

import numpy as np

from ..swimmer import disk_frames


class Bounds(enum.Enum):
    """Where a fluid model applies."""

    ANY = "in free space and near walls"
    WALLS = "near walls only"
    FREE = "in unbounded fluid only (so far)"


class FluidModel(abc.ABC):
    """The interface every drag model implements (see the module docstring)."""

    name: str = "fluid"
    coupled: bool = False
    pose_dependent: bool = False
    #: Where the model applies (a scenario's scene is checked against it).
    applies: Bounds = Bounds.ANY
    #: Whether it takes fluid.resolution (its own check_resolution says which values).
    takes_resolution: bool = False
    #: What one step of the analytic solver costs with this model, in steps of the paper's model in free
    #: space (the Magnus path): (in free space, near walls), measured (scripts/bench_analytic.py's
    #: machine: 5.7 us a paper step). The size guard counts a run's steps at these costs.
    analytic_cost: tuple[float, float] = (1.0, 17.0)
    #: Whether the model couples the swimmer's frame with the disks (stokes in free space with a frame):
    #: its resistance is then the disks' with the coupling, less the rods' resistive part, which is not
    #: positive definite on its own for thick frames (only with that part added back).
    couples_frame: bool = False
    #: Kernels (names in quadroar_mj.warm.KERNELS) that the model's first twists compile and that a
    #: helper process can compile beside them on a first run (their argument types do not depend on the
    #: run's): the Stokes model's Cholesky solve.
    warm_kernels: tuple[str, ...] = ()

    @classmethod
    def from_settings(cls, mu: float, walls=None, resolution: int | None = None, swimmer=None) -> FluidModel:
        """The model a scenario's fluid section makes: viscosity mu, the scene's walls (rows n1, n2, n3,
        offset; None in free space), fluid.resolution (None: the model's default) and the swimmer it will
        move (only stokes couples its frame's rods, geometry.frame_radius > 0, with the disks; the others
        leave the rods to resistance.accumulate_frame). The default takes the viscosity alone: a model
        that needs more overrides it."""
        return cls(mu)

    @classmethod  # noqa: B027 (a hook: only the models that take a resolution check one)
    def check_resolution(cls, resolution: int) -> None:
        """The rule of fluid.resolution for a model that takes one (ParameterError naming it)."""

    @classmethod  # noqa: B027 (a hook: only a model whose accuracy depends on the disks' spacing checks it)
    def check_spacing(cls, pairs, resolution: int | None, bounded: bool) -> None:
        """Whether the model is accurate for disks this close: pairs, ((key, centre distance in radii), ...)
        for the swimmer's closest pairs over its run (key: the geometry key that sets each); ParameterError
        naming the key (or fluid.resolution, if a finer one reaches it) otherwise."""

    @abc.abstractmethod
    def resistance(self, centres: np.ndarray, frames: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """R for N disks: centres (N, 3), frames (N, 3, 3) with columns (i1, i2, i3) (i3 the disk
        normal), radii (N,). Returns (N, 6, 6) blocks, or (6N, 6N) when ``coupled``."""

    def wrenches(self, centres, frames, radii, twists: np.ndarray) -> np.ndarray:
        """The fluid's wrenches (N, 6) on disks moving with twists (N, 6): -R twist."""
        R = self.resistance(centres, frames, radii)
        twists = np.asarray(twists, dtype=float)
        if self.coupled:
            return -(R @ twists.reshape(-1)).reshape(-1, 6)
        return -np.einsum("nij,nj->ni", R, twists)

    def clearance(self, centres, frames, radii) -> np.ndarray | None:
        """(N,) distance from each disk's rim to the nearest boundary, negative if it crosses one;
        None for a fluid without boundaries. Solvers without contact stop where it reaches zero."""
        return None

    def principal_resistance(self, radius: float) -> np.ndarray | None:
        """(6,) resistances along the disk's own axes, if the model is that simple; else None."""
        return None

    def native_kernel(self):
        """(cfunc address, params (float64 array)) of a compiled per-disk resistance, for the native
        callback's general path (mj/native/drag.c: qm_resistance_fn), or None."""
        return None

    @classmethod
    def runs_natively(cls, bounded: bool) -> bool:
        """Whether MuJoCo's native callback applies this model (with walls if bounded), known before it is
        built: every per-disk model, and the coupled ones that offer native_coupled_kernel there."""
        return not cls.coupled

    def native_coupled_kernel(self):
        """For a coupled model: (entry, params) of the compiled entry point of the native callback's
        coupled path (mj/native/drag.c: qm_coupled_fn, resistance.COUPLED_SIG: given the disks' poses and
        twists, R times the twists and R's diagonal blocks, R the full resistance), entry a cfunc's address
        or the name of a function of the native library (mj.native.address), or None (then only the
        Python callback applies it)."""
        return None

    def use_native(self, library) -> bool:
        """Hand the model the native library (a ctypes CDLL: mj.native.library(), which lies in a layer
        above the fluids): a model that has its resistance in C (native_resistance_entry) then computes
        resistance() there, with the same refusals, instead of in its compiled Python kernels, and needs
        none of them compiled. Returns whether the model took it. The analytic backend hands it over, so
        that its first run compiles no kernel for the resistance (stokes and disk_walls near walls; oseen
        and frameless stokes in free space, by batches of shapes: swimmer_resistances); a model made by
        hand keeps its kernels unless it is handed the library too. Both give R to round-off (1e-12 of R)."""
        return False

    def native_resistance_entry(self):
        """For a model with a native coupled entry point: the name of a function of the native library that
        gives R itself from the same params, ``int f(n, radii, mu, xmat, xpos, params, nparams, R)`` (R
        (6n, 6n) row major; 0 where it did, anything else where it did not), or that function itself as a
        ctypes function (a compiled entry point of jit.FULL_RESISTANCE_SIG), or None. The MuJoCo backend's
        own evaluations of R (the energetics, the matched inertia) then take one call, not 6n calls of
        the coupled entry point (mj.drag.CompiledFluid)."""
        return None


def split_work(count: int, part, workers: int = 2) -> list:
    """part(lo, hi) over [0, count) in up to `workers` pieces of 16 or more on threads (the compiled
    parts release the GIL); their results in order."""
    cuts = np.linspace(0, count, max(1, min(workers, count // 16)) + 1).astype(int)
    if cuts.size == 2:
        return [part(0, count)]
    with concurrent.futures.ThreadPoolExecutor(len(cuts) - 1) as pool:
        return list(pool.map(part, cuts[:-1], cuts[1:]))


#: The most disks the native library's entry points take (mj/native/qm.h, QM_MAX_COUPLED: their buffers are
#: fixed); a model with more computes in its compiled Python kernels.
NATIVE_MAX_DISKS = 16


class NativeResistance:
    """A model's C resistance entry point (FluidModel.native_resistance_entry) in the native library,
    ``f(n, radii, mu, xmat, xpos, params, nparams, R) -> status``, with the model's mu and params. A call
    takes arrays kept from call to call, one set a thread and disk count, their addresses found once: an
    address costs about a microsecond to look up (ndarray.ctypes), several times a cheap model's own
    work (disk_walls: 4 us). __call__ returns (status, R), R a new array; shapes the same at a batch of a
    swimmer's shapes."""

    def __init__(self, library, name, mu: float, params: np.ndarray):
        """name: the entry point's name in library, or the ctypes function itself (native_resistance_entry)."""
        self.library, self.mu = library, float(mu)
        self.fn = getattr(library, name) if isinstance(name, str) else name
        self.params = np.ascontiguousarray(params, dtype=float)
        self._address = self.params.ctypes.data
        self._local = threading.local()

    @staticmethod
    def takes(n: int) -> bool:
        """Whether the C takes n disks (NATIVE_MAX_DISKS)."""
        return n <= NATIVE_MAX_DISKS

    def __call__(self, centres, frames, radii) -> tuple[int, np.ndarray]:
        n = len(radii)
        buffers = self._local.__dict__.setdefault("buffers", {})
        if n not in buffers:
            arrays = (np.empty(n), np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((6 * n, 6 * n)))
            buffers[n] = (arrays, [a.ctypes.data for a in arrays])
        (r, f, c, R), (pr, pf, pc, pR) = buffers[n]
        r[:], f[:], c[:] = radii, frames, centres
        status = self.fn(n, pr, self.mu, pf, pc, self._address, self.params.size, pR)
        return status, R.copy()

    def shapes(self, swimmer, shapes, refusal: str) -> np.ndarray:
        """Rs (M, 24, 24): R of the swimmer's disks at their body-frame poses for shape states (M, 5) (a
        model's swimmer_resistances), through the library's batch (qm_resistances), on two threads (ctypes
        releases the GIL); ValueError(refusal) where one is not computed."""
        shapes = np.ascontiguousarray(shapes, dtype=float).reshape(-1, 5)
        centres = np.ascontiguousarray(swimmer.disk_positions(shapes[:, 0]))  # (M, 4, 3)
        frames = np.ascontiguousarray(disk_frames(shapes[:, 1:]))  # (M, 4, 3, 3)
        radii = np.full(4, swimmer.a)
        Rs = np.empty((shapes.shape[0], 24, 24))
        entry, batch = ctypes.cast(self.fn, ctypes.c_void_p).value, self.library.qm_resistances

        def part(lo, hi):
            return batch(
                entry, hi - lo, 4, radii.ctypes.data, self.mu, frames[lo:hi].ctypes.data,
                centres[lo:hi].ctypes.data, self._address, self.params.size, Rs[lo:hi].ctypes.data,
            )  # fmt: skip

        if not all(status == 0 for status in split_work(shapes.shape[0], part)):
            raise ValueError(refusal)
        return Rs
