"""Time-step schemes (`physics.solver`): how one substep orders the units' passes.

A scheme is built as `Scheme(cfg, particles, walls, effects, motion)` and gives
    stages    list of Passes (fused into one kernel launch, or one kernel a pass when timed) and
              host-driven stages with `phase` and `run(n, dt)` (an iterative solve)
    refresh   Passes that bring density and pressure up to date after particles are loaded
    dt_limit(v_max, wall_speed) -> (seconds, name)   its own limit (e.g. the acoustic CFL)
    stats()   what it reports (e.g. solver iterations)
and may give
    begin_frame()  called at the start of each Fluid.advance (per-frame counts in stats())
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class Passes:
    """Passes run in order; each is (phase name, ti.func taking (n, dt)). `sort` rebuilds the
    neighbour grid and reorders the particles first."""

    passes: list = field(default_factory=list)
    sort: bool = False


def build(cfg, particles, walls, effects: list, motion):
    from sim.schemes.dfsph import DFSPH
    from sim.schemes.wcsph import WCSPH

    schemes = {"wcsph": WCSPH, "dfsph": DFSPH}
    return schemes[cfg.solver](cfg, particles, walls, effects, motion)
