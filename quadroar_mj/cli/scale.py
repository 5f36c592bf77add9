"""quadroar scale: a Quadroar's thermal numbers at a physical size, viscosity, temperature and stroke
frequency (brownian.scales), with the kT to put in a scenario's thermal section."""

from __future__ import annotations

import re

from .common import UsageError

#: Units each option takes, as factors to SI.
UNITS = {
    "--a": {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "nm": 1e-9},
    "--mu": {"Pa.s": 1.0, "Pas": 1.0, "mPa.s": 1e-3, "mPas": 1e-3, "cP": 1e-3, "P": 0.1},
    "--T": {"K": 1.0},
    "--f": {"Hz": 1.0, "kHz": 1e3, "mHz": 1e-3},
}
_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\d\s].*)?$")


def quantity(option: str, text: str) -> float:
    """A positive number with one of the option's units (SI if none), in SI: '1um', '1 mPa.s', '300K'."""
    units = UNITS[option]
    match = _QUANTITY.match(text)
    unit = (match.group(2) or "").strip() if match else None
    if match is None or (unit and unit not in units):
        raise UsageError(
            f"{option} {text}: expected a number and a unit, one of {', '.join(units)} (e.g. 1{next(iter(units))})"
        )
    value = float(match.group(1)) * (units[unit] if unit else 1.0)
    if not value > 0 or value == float("inf"):
        raise UsageError(f"{option} {text}: expected a positive finite quantity")
    return value


def add(sub) -> None:
    cmd = sub.add_parser(
        "scale",
        help="a Quadroar's thermal numbers (diffusion, Peclet numbers, the scenario's kT) at a physical size",
        description="The swimmer's rotational and translational diffusion at a physical size, viscosity, "
        "temperature and stroke frequency, the Peclet numbers of its maneuvers, and thermal.kT in the "
        "scenario's units (length a, viscosity mu, time 1/f: geometry.a 1, fluid.mu 1, program.omega 2 pi).",
    )
    cmd.add_argument("--a", default="1um", help="disk radius (m, mm, um, nm; default 1um)")
    cmd.add_argument("--mu", default="1mPa.s", help="viscosity (Pa.s, mPa.s, cP; default 1mPa.s, water)")
    cmd.add_argument("--T", default="300K", help="temperature (K; default 300K)")
    cmd.add_argument("--f", default="10Hz", help="stroke frequency (Hz, kHz; default 10Hz)")
    cmd.add_argument("--ratio", type=float, default=5.0, help="b / a = l / a (default 5, the paper's)")
    cmd.set_defaults(func=main)


def main(args) -> int:
    from .. import brownian

    values = {opt: quantity(opt, getattr(args, opt[2:])) for opt in UNITS}
    if not args.ratio >= 2.0 or args.ratio == float("inf"):
        raise UsageError(f"--ratio {args.ratio}: expected b / a of at least 2 (disks must not overlap)")
    out = brownian.scales(values["--a"], values["--mu"], values["--T"], values["--f"], ratio=args.ratio)
    a, f = values["--a"], values["--f"]
    print(
        f"Quadroar of disk radius {a:.3g} m, b = l = {args.ratio:g} a, in mu = {values['--mu']:.3g} Pa s at "
        f"{values['--T']:.4g} K, stroked at {f:.3g} Hz:"
    )
    print(
        f"  thermal.kT = {out['kT']:.6g}   (kT = {out['kT_J']:.4g} J; the scenario's units: length a, "
        "viscosity mu, time 1/f, so geometry.a: 1, fluid.mu: 1, program.omega: 6.283185307179586)"
    )
    print(f"  one disk's rotational diffusion 3 kT / (32 mu a^3) = {out['disk_rotational_diffusion']:.3g} rad^2/s")
    rates = ", ".join(f"{r:.3g}" for r in out["rotational_diffusion"])
    times = ", ".join(f"{t:.3g}" for t in out["decorrelation_times"])
    print(f"  the swimmer's rotational diffusion rates {rates} 1/s; its axes decorrelate in {times} s")
    print(f"  its translational diffusion {out['translational_diffusion']:.3g} m^2/s (centre of mobility)")
    print(f"  direct maneuver at s0 = l/2: {out['speed']:.3g} m/s; Pe_t = U a / D_t = {out['peclet_translation']:.3g}")
    print(
        f"  yaw maneuver: {out['turn_rate']:.3g} rad/s, a quarter turn in {out['quarter_turn_time']:.3g} s; "
        f"Pe_r = Omega / D_r = {out['peclet_rotation']:.3g}"
    )
    return 0
