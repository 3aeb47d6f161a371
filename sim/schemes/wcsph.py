"""Weakly compressible SPH (the paper's scheme, section 3.3): per substep rebuild the grid ->
density -> pressure from the equation of state -> the units' preparations (e.g. the colour
gradient) -> all forces -> velocities -> the units' corrections (XSPH) -> positions and collision.
Explicit: the time step is held to the acoustic CFL, cfl h_s / (c + v_max). The density is summed
each substep, or carried by the continuity equation (physics.density, sim/continuity.py)."""

from __future__ import annotations

import numpy as np

from sim.config import PhysicsConfig
from sim.continuity import ContinuityDensity
from sim.forces import ForcePass
from sim.pressure import StatePressure
from sim.schemes import Passes


class WCSPH:
    def __init__(self, cfg: PhysicsConfig, particles, walls, effects: list, motion):
        self.cfg = cfg
        self.pressure = StatePressure(cfg, particles, walls)
        self.forces = ForcePass(particles, [self.pressure, *effects], cfg.energy_budget)
        prepare = [(u.phase, u.prepare) for u in effects if hasattr(u, "prepare")]
        correct = [(u.phase, u.correct) for u in effects if hasattr(u, "correct")]
        pressure = [("density", self.pressure.eos)]
        if walls.active:
            pressure.append(("density", self.pressure.wall_pressure))
        self.continuity = ContinuityDensity(cfg, particles, walls) if cfg.density == "continuity" else None
        # the refresh sums the density (the continuity density starts from it); a substep sums it
        # again or carries it on
        summed = [("density", particles.density)]
        start, density = summed, summed
        if self.continuity is not None:
            start = [*summed, ("density", self.continuity.start)]
            density = [("density", self.continuity.update)]
        self.refresh = Passes([*start, *pressure], sort=True)
        self.stages = [Passes([*density, *pressure, *prepare, ("forces", self.forces.run),
                               ("integrate", motion.kick), *correct, ("integrate", motion.drift),
                               ("integrate", motion.reduce)], sort=True)]

    def load_densities(self, densities: np.ndarray | None, excess: np.ndarray | None) -> None:
        """Densities of the particles being loaded, or None: start from the summed density, or
        from rho0 + excess where excess > 0 (water resting on the floor, sim/seeding.py)."""
        if self.continuity is not None:
            self.continuity.give(densities, excess)

    def dt_limit(self, v_max: float, wall_speed: float) -> tuple[float, str]:
        cfg = self.cfg
        return cfg.cfl * 0.5 * cfg.h / (cfg.sound_speed + v_max + wall_speed), "acoustic CFL"

    def observe(self, density_peak: float) -> None:
        """Nothing to adapt: the acoustic CFL holds the compression."""

    def stats(self) -> dict:
        return {}
