"""The Stokes model's tables: convergence of the interactions in the resolution, and how far the paper's
isolated-disk model (free_space) and the leading-order interactions (oseen) are from Stokes flow.

Run: python scripts/stokes_tables.py [--spacings 5 10 20]
Prints Markdown tables (the README's "Stokes flow" section is made from them).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from quadroar_mj import analytic, fluid, lie, resistance, scenario, stokes
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer


def swimmer_disks(sw: Swimmer, shape: np.ndarray):
    frames = np.empty((4, 3, 3))
    for n in range(4):
        resistance.disk_frame(shape[1 + n], frames[n])
    return sw.disk_positions(shape[0]), frames, np.full(4, sw.a)


def convergence(spacings=(3.0, 5.0, 10.0), degrees=(1, 2, 3, 4, 5, 6), shapes=4):
    """Largest error of R over random shapes, relative to the largest interaction entry, per degree."""
    rows = []
    fine = stokes.Solver(1.0, stokes.Resolution(8, 14, 28))
    for ba in spacings:
        sw = Swimmer(a=1.0, b=ba, l=ba)
        rng = np.random.default_rng(0)
        cases = []
        for k in range(shapes):
            s = sw.stroke_min if k == 0 else rng.uniform(sw.stroke_min, sw.stroke_max)
            disks = swimmer_disks(sw, np.array([s, *rng.uniform(-np.pi, np.pi, 4)]))
            ref = fine.resistance(*disks)
            off = ref.copy()
            for n in range(4):
                off[6 * n : 6 * n + 6, 6 * n : 6 * n + 6] = 0.0
            cases.append((disks, ref, np.abs(off).max()))
        errs = []
        for p in degrees:
            solver = stokes.Solver(1.0, stokes.Resolution(p))
            errs.append(max(np.abs(solver.resistance(*d) - ref).max() / scale for d, ref, scale in cases))
        rows.append((ba, errs))
    print("| b/a = l/a | " + " | ".join(f"degree {p}" for p in degrees) + " |")
    print("|---|" + "---|" * len(degrees))
    for ba, errs in rows:
        print(f"| {ba:g} | " + " | ".join(f"{e:.1e}" for e in errs) + " |")


def net_motion(sw: Swimmer, step: dict, model) -> float:
    """One cycle of a maneuver (or one pitch revolution), from rest at the origin: the distance travelled
    for strokes along x1/x3, the rotation angle for turns."""
    scn = scenario.from_dict(
        {
            "geometry": {"a": sw.a, "b": sw.b, "l": sw.l},
            "program": {"kind": "maneuvers", "nu_s": 1.0, "nu_disk": 1.0, "steps": [step]},
            "output": {"samples_per_period": 4},
        }
    )
    t = scn.sample_times()
    traj = analytic.integrate(sw, scn.program, t, fluid=model)
    if step["maneuver"] in ("direct", "transverse"):
        return float(np.linalg.norm(traj.position[-1]))
    return float(lie.rotation_angle(np.array([1.0, 0, 0, 0]), traj.quaternion[-1]))


def k2_step(sw: Swimmer, model) -> float:
    prog = Continuous(omega=1.0, s0=sw.l / 2, nu=(0.5, 0.5, -0.5, -0.5))
    traj = analytic.integrate(sw, prog, np.array([0.0, prog.period]), fluid=model)
    return float(traj.position[-1, 2])


def against_stokes(spacings):
    """Percent off Stokes flow of free_space / oseen: each maneuver with stroke 0 -> l/2, the pitch over a
    quarter turn, the k = 2 step per period at s0 = l/2."""
    print("| maneuver | " + " | ".join(f"b/a = l/a = {ba:g}" for ba in spacings) + " |")
    print("|---|" + "---|" * len(spacings))
    table = {}
    for ba in spacings:
        sw = Swimmer(a=1.0, b=ba, l=ba)
        steps = {
            name: {"maneuver": name, "cycles": 1, "stroke": sw.l / 2}
            for name in ("direct", "transverse", "yaw", "roll")
        }
        steps["pitch"] = {"maneuver": "pitch", "revolutions": 0.25}
        models = {name: fluid.make(name, mu=1.0) for name in ("stokes", "oseen")}
        for name, step in steps.items():
            ref = net_motion(sw, step, models["stokes"])
            table.setdefault(name, []).append(
                (net_motion(sw, step, None) / ref - 1, net_motion(sw, step, models["oseen"]) / ref - 1, ref)
            )
        ref = k2_step(sw, models["stokes"])
        table.setdefault("k = 2 step per period", []).append(
            (k2_step(sw, None) / ref - 1, k2_step(sw, models["oseen"]) / ref - 1, ref)
        )
    for name, cells in table.items():
        print(f"| {name} | " + " | ".join(f"{100 * p:+.1f} / {100 * o:+.2f}" for p, o, _ in cells) + " |")
    print("\nStokes-flow values (distance or angle per cycle; k = 2: X3 per period):")
    for name, cells in table.items():
        print(f"  {name}: " + ", ".join(f"{ref:.6g}" for _, _, ref in cells))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spacings", type=float, nargs="+", default=[5.0, 10.0, 20.0])
    args = ap.parse_args()
    start = time.perf_counter()
    print("Interaction part: largest error of R at degree p over the largest interaction entry\n")
    convergence()
    print("\nPercent off Stokes flow, free_space (the paper) / oseen\n")
    against_stokes(args.spacings)
    print(f"\n({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
