"""How far each fluid model is from Stokes flow: the swimmer's net motions per cycle in any fluid model,
and the Stokes model's convergence in its resolution (the tables and figure of docs/stokes.md)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from .. import analytic, catalog, fluids, lie, resistance
from ..programs import Continuous
from ..swimmer import Swimmer
from .stokes import discretization
from .stokes import solver as stokes_solver

#: The quantities compared: each maneuver's cycle (stroke 0 -> l/2), a quarter pitch revolution, the k = 2
#: step per period (s0 = l/2).
QUANTITIES = (*catalog.MANEUVERS, "k = 2 step")


def swimmer_disks(sw: Swimmer, shape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body-frame centres (4, 3), frames (4, 3, 3) and radii (4,) of the disks at a shape state."""
    frames = np.empty((4, 3, 3))
    for n in range(4):
        resistance.disk_frame(float(shape[1 + n]), frames[n])
    return sw.disk_positions(float(shape[0])), frames, np.full(4, sw.a)


def net_motion(sw: Swimmer, quantity: str, model: fluids.FluidModel | None) -> float:
    """One of QUANTITIES in a fluid model (None: the paper's): the distance travelled over one cycle of a
    stroke maneuver, the angle turned over one cycle of yaw or roll or a quarter pitch revolution, from rest
    at the origin; for "k = 2 step", X3 after one period of the continuous k = 2 mode."""
    from ..scenario import from_dict

    if quantity == "k = 2 step":
        prog = Continuous(omega=1.0, s0=sw.l / 2, nu=(0.5, 0.5, -0.5, -0.5))
        traj = analytic.integrate(sw, prog, np.array([0.0, prog.period]), fluid=model)
        return float(traj.position[-1, 2])
    if quantity == "pitch":
        step = {"maneuver": "pitch", "revolutions": 0.25}
    else:
        step = {"maneuver": quantity, "cycles": 1, "stroke": sw.l / 2}
    scn = from_dict(
        {
            "geometry": {"a": sw.a, "b": sw.b, "l": sw.l},
            "program": {"kind": "maneuvers", "nu_s": 1.0, "nu_disk": 1.0, "steps": [step]},
            "output": {"samples_per_period": 1},
        }
    )
    traj = analytic.integrate(sw, scn.program, scn.sample_times(), fluid=model)
    if catalog.MANEUVERS[quantity].axis < 3:  # a translation
        return float(np.linalg.norm(traj.position[-1]))
    return float(lie.rotation_angle(np.array([1.0, 0.0, 0.0, 0.0]), traj.quaternion[-1]))


def model_table(
    spacings: Sequence[float],
    models: Sequence[str] = ("free_space", "oseen", "stokes"),
    *,
    progress: Callable[[int], None] | None = None,
) -> dict[str, np.ndarray]:
    """QUANTITIES in each fluid model at b/a = l/a = each spacing (a = mu = 1): name -> (spacings, models)."""
    out = {q: np.empty((len(spacings), len(models))) for q in QUANTITIES}
    done = 0
    for i, ba in enumerate(spacings):
        sw = Swimmer(a=1.0, b=float(ba), l=float(ba))
        for j, name in enumerate(models):
            model = None if name == "free_space" else fluids.make(name, mu=1.0)
            for q in QUANTITIES:
                out[q][i, j] = net_motion(sw, q, model)
            done += 1
            if progress is not None:
                progress(done)
    return out


def convergence_table(
    spacings: Sequence[float] = (3.0, 5.0, 10.0), degrees: Sequence[int] = (1, 2, 3, 4, 5, 6), shapes: int = 4
) -> np.ndarray:
    """(spacings, degrees): the largest error of the Stokes R at each degree over `shapes` random shapes
    (the first at the shortest stroke), relative to the largest interaction entry, against degree 8."""
    fine = stokes_solver.Solver(1.0, discretization.Resolution(8, 10, 24))
    out = np.empty((len(spacings), len(degrees)))
    for i, ba in enumerate(spacings):
        sw = Swimmer(a=1.0, b=float(ba), l=float(ba))
        rng = np.random.default_rng(0)
        cases = []
        for k in range(shapes):
            s = sw.stroke_min if k == 0 else rng.uniform(sw.stroke_min, sw.stroke_max)
            disks = swimmer_disks(sw, np.array([s, *rng.uniform(-math.pi, math.pi, 4)]))
            ref = fine.resistance(*disks)
            interaction = ref.copy()
            for n in range(4):
                interaction[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] = 0.0
            cases.append((disks, ref, np.abs(interaction).max()))
        for j, p in enumerate(degrees):
            solver = stokes_solver.Solver(1.0, discretization.Resolution(p))
            out[i, j] = max(np.abs(solver.resistance(*d) - ref).max() / scale for d, ref, scale in cases)
    return out


#: The near-wall models compared by `parallel_to_a_wall`.
WALL_MODELS = ("free_space", "walls", "disk_walls", "stokes")


def parallel_to_a_wall(
    heights: Sequence[float], models: Sequence[str] = WALL_MODELS, *, progress: Callable[[int], None] | None = None
) -> np.ndarray:
    """The swimmer lying parallel to a wall (b = l = 5 a, the I-frame's plane at each height above the
    wall z = 0) in the direct stroke's configuration at s = 0, per unit stroke rate: (heights, models, 2)
    its forward speed V1 and its speed V3 away from the wall (negative: toward it)."""
    from ..analytic import PoseTwist

    sw = Swimmer()
    shape, rates = np.array([0.0, 0.0, 0.0, math.pi / 2, -math.pi / 2]), np.eye(5)[0]
    out = np.empty((len(heights), len(models), 2))
    for i, h in enumerate(heights):
        walls = [[0.0, 0.0, 1.0, -float(h)]]  # the wall z = -h below the swimmer at the origin
        for j, name in enumerate(models):
            model = fluids.make(name, mu=1.0, walls=walls)
            dx, _ = PoseTwist(sw, model)(np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), shape, rates)
            out[i, j] = dx[0], dx[2]
        if progress is not None:
            progress(i + 1)
    return out
