"""The surface-tension force's stiffness against a drop's l = 2 mode, split into the mode's normal
and tangential parts: a static measure of whether the force is the gradient of an energy.

    .venv/bin/python scripts/csf_stiffness.py [--level 8] [--delta 0.005] [--no-pressure]
                                              [--set physics.key=value ...] [--json]

The drop is `drop_oscillation`'s, settled as that case settles it. Its l = 2 displacement
e = (-x, 2 y, -z) is split at each particle into a normal part e_n = (e . r^)r^ and a
tangential part e_t = e - e_n. The particles are displaced by a e_n + b e_t and held at rest
(viscosity 0, each keeping its settled density, so the pressure is frozen and conservative); one
substep of 1e-7 s gives the accelerations, and the generalised forces F_n = sum m a . e_n and
F_t = sum m a . e_t follow. K = -dF/d(a, b), by central differences.

- K_ee = the sum of K's entries: the whole mode's stiffness; sqrt(K_ee / sum m |e|^2) is its
  frequency, printed against Rayleigh's.
- K_nt - K_tn: the curl of the force in the (e_n, e_t) plane. A force that is the gradient of
  an energy has none. With one, the force does net work over any cycle in which the tangential
  motion lags the normal one: (K_nt - K_tn) pi A^2 sin(phi) for a lag phi at amplitude A, that
  is 2 pi sin(phi) (K_nt - K_tn) / K_ee of the mode's energy a period.
`--no-pressure` sets every density to rho0 (pressure 0): the surface force alone.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.validation import common  # noqa: E402
from app.validation import drop_oscillation as drop  # noqa: E402

DT = 1e-7  # s: one substep from rest; the accelerations are v / DT


def patterns(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The l = 2 displacement's normal and tangential parts at positions x about their centre."""
    e = x * np.array([-1.0, 2.0, -1.0])
    rh = x / np.linalg.norm(x, axis=1, keepdims=True)
    en = (e * rh).sum(1, keepdims=True) * rh
    return en, e - en


def stiffness(level: int, delta: float, pressure: bool) -> dict:
    import sim

    x0, rho_settled, _ = drop.settled(level, "accurate")
    x0 = x0.astype(np.float64)
    centre = x0.mean(0)
    x = x0 - centre
    fluid = sim.build(common.with_overrides(drop.scene(level, "accurate", mu=0.0)))
    rho = rho_settled.astype(np.float32) if pressure else np.full(len(x), drop.RHO, np.float32)
    en, et = patterns(x)
    m = fluid.mass

    def forces(a: float, b: float) -> np.ndarray:
        xs = (x + a * en + b * et + centre).astype(np.float32)
        fluid.set_particles(xs, np.zeros_like(xs), rho)
        fluid.advance(DT, None)
        acc = fluid.state().velocities.astype(np.float64) / DT
        return np.array([(m * acc * en).sum(), (m * acc * et).sum()])

    k = np.zeros((2, 2))
    for col, step in enumerate(((delta, 0.0), (0.0, delta))):
        k[:, col] = -(forces(*step) - forces(-step[0], -step[1])) / (2 * delta)
    k_ee = float(k.sum())
    modal_mass = float(m * ((en + et) ** 2).sum())
    radius = drop.equivalent_radius(len(x), drop.R / level)
    omega = math.sqrt(k_ee / modal_mass) if k_ee > 0 else float("nan")
    return {"level": level, "delta": delta, "pressure": pressure, "K": k.tolist(), "K_ee": k_ee,
            "curl": float(k[0, 1] - k[1, 0]), "curl_over_K_ee": float((k[0, 1] - k[1, 0]) / k_ee),
            "omega_over_rayleigh": omega / drop.rayleigh_omega(drop.SIGMA, drop.RHO, radius)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--level", type=int, default=8, help="R / spacing (default 8)")
    p.add_argument("--delta", type=float, default=0.005, help="displacement step in e's units (0.005)")
    p.add_argument("--no-pressure", action="store_true", help="every density rho0: the surface force alone")
    p.add_argument("--set", action="append", default=[], metavar="physics.KEY=VALUE",
                   help="a physics override, e.g. physics.surface_normal=plain (repeatable)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    args = p.parse_args(argv)
    if args.level < 3:
        p.error(f"--level must be at least 3 spacings, got {args.level}")
    if not 0.0 < args.delta < 0.05:
        p.error(f"--delta must be in (0, 0.05), got {args.delta}")
    for item in args.set:
        key, eq, value = item.partition("=")
        if not eq or not key:
            p.error(f"--set takes physics.KEY=VALUE, got {item!r}")
        try:
            common.PHYSICS_OVERRIDES[key.removeprefix("physics.")] = json.loads(value)
        except json.JSONDecodeError:
            common.PHYSICS_OVERRIDES[key.removeprefix("physics.")] = value
    r = stiffness(args.level, args.delta, not args.no_pressure)
    if args.json:
        print(json.dumps(r))
        return 0
    (nn, nt), (tn, tt) = r["K"]
    print(f"R = {args.level} spacings, {'frozen pressure' if r['pressure'] else 'surface force alone'}")
    print(f"K (rows F_n, F_t; columns a, b): [[{nn:.3e}, {nt:.3e}], [{tn:.3e}, {tt:.3e}]]")
    print(f"whole mode K_ee {r['K_ee']:.3e}  omega / Rayleigh {r['omega_over_rayleigh']:.3f}")
    print(f"curl K_nt - K_tn {r['curl']:.3e}  ({r['curl_over_K_ee']:.2f} K_ee)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
