"""Divergence-free SPH (Bender & Koschier 2015, "Divergence-free smoothed particle hydrodynamics";
2017, "Divergence-free SPH for incompressible and viscous fluids", IEEE TVCG), `physics.solver =
"dfsph"`. Per substep:
    grid, density (the walls' share included), DFSPH factor
    divergence solve: the velocities made divergence-free        (host loop, sim/dfsph_kernels.py)
    the units' preparations, non-pressure forces, velocities, corrections (XSPH)
    density solve: the velocities that bring every particle to rho0 at the step's end
    positions and collision
Incompressible, so the step is held by the velocity CFL, velocity_cfl spacing / (v_max + wall
speed) within [dt_min, dt_max], not by a sound speed. The solves hold the density to first order
in dt; where particles close in fast (water thrown against a moving glass's wall) the second order
is left over, and the density summed after the step overshoots the solve's own peak by several
per cent (8 % on the kiosk's glass swept at its speed cap). So the step is also shortened while
the last one left the density more than peak_density_error above rho0: scaled by
sqrt(target / peak), the overshoot's dt^2, and let grow back by at most STEP_GROWTH a step.
Keys: physics.density_tolerance, divergence_tolerance, max_iterations, velocity_cfl, dt_min,
dt_max, peak_density_error.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from sim.config import PhysicsConfig
from sim.dfsph_kernels import Projection
from sim.errors import SimError
from sim.forces import ForcePass
from sim.schemes import Passes

log = logging.getLogger("waterdrop.sim")
# a solve whose mean error passes this (kg/m^3 per rho0) has left the incompressible regime
DIVERGED = 0.5
# the peak error may be this many times the mean's tolerance
PEAK = 10.0
# the density-peak guard's step scale: how fast it may grow back, and its floor
STEP_GROWTH = 1.25
STEP_SCALE_MIN = 0.25


class _SolveStage:
    """A host-driven stage: warm start, then Jacobi steps until the mean error is within the
    tolerance or the iteration cap is reached. One launch and one 4-byte read per iteration."""

    def __init__(self, scheme: DFSPH, phase: str, density: bool, tolerance: float):
        self.scheme = scheme
        self.phase = phase
        self.density = density
        self.tolerance = tolerance
        proj = scheme.projection
        self.solve = proj.density if density else proj.divergence
        self.compiled = False

    def run(self, n: int, dt: float) -> None:
        proj, cap = self.scheme.projection, self.scheme.cfg.max_iterations
        tol, peak = self.tolerance, PEAK * self.tolerance
        if not self.compiled:  # compile the iteration now, not in the first frame that needs it
            proj.iterate(self.solve, 0, dt, self.density, tol, peak)
            self.compiled = True
        err = proj.start(self.solve, n, dt, self.density, tol, peak)
        it = 0
        while err > 1.0 and it < cap:
            err = proj.iterate(self.solve, n, dt, self.density, tol, peak)
            it += 1
            if not math.isfinite(err) or err * tol > DIVERGED:
                break
        mean, top = (float(e) for e in proj.err[None])
        self.scheme.record(self.phase, it, mean, top, err <= 1.0)


class DFSPH:
    def __init__(self, cfg: PhysicsConfig, particles, walls, effects: list, motion):
        self.cfg = cfg
        self.projection = Projection(particles, walls, motion)
        # gravity and the non-pressure units (the budget leaves the pressure solve out)
        self.forces = ForcePass(particles, effects, cfg.energy_budget)
        prepare = [(u.phase, u.prepare) for u in effects if hasattr(u, "prepare")]
        correct = [(u.phase, u.correct) for u in effects if hasattr(u, "correct")]
        density = [("density", self.projection.factor)]  # density and factor in one pass
        self.refresh = Passes([*density, ("density", self.projection.reset)], sort=True)
        self.stages = [
            Passes(density, sort=True),
            _SolveStage(self, "divergence", False, cfg.divergence_tolerance),
            Passes([*prepare, ("forces", self.forces.run), ("integrate", motion.kick), *correct]),
            _SolveStage(self, "pressure", True, cfg.density_tolerance),
            Passes([("pressure", self.projection.publish), ("integrate", motion.drift),
                    ("integrate", motion.reduce)]),
        ]
        self._tolerance = {"pressure": cfg.density_tolerance, "divergence": cfg.divergence_tolerance}
        self.step_scale = 1.0  # the density-peak guard's share of the velocity CFL's step
        self.begin_frame()

    def load_densities(self, densities: np.ndarray | None, excess: np.ndarray | None) -> None:
        """Nothing to carry: DFSPH sums the density every step. Fresh particles: the step's
        density-peak guard starts afresh (a reset scene runs as it did the first time)."""
        self.step_scale = 1.0

    def dt_limit(self, v_max: float, wall_speed: float) -> tuple[float, str]:
        cfg = self.cfg
        v = v_max + wall_speed
        dt = cfg.velocity_cfl * cfg.spacing / v if v > 0 else cfg.dt_max
        dt = min(max(dt, cfg.dt_min), cfg.dt_max)
        if self.step_scale < 1.0:
            return max(self.step_scale * dt, cfg.dt_min), "density peak"
        return dt, "velocity CFL"

    def observe(self, density_peak: float) -> None:
        """After each substep: the largest density error (fraction of rho0) its step left."""
        target = self.cfg.peak_density_error
        if target <= 0.0 or self.cfg.dt is not None:  # a fixed step is the scene's own choice
            return
        f = math.sqrt(target / max(density_peak, 1e-6))
        self.step_scale = min(1.0, max(STEP_SCALE_MIN, self.step_scale * min(f, STEP_GROWTH)))

    # --- bookkeeping -----------------------------------------------------------------------------

    def begin_frame(self) -> None:
        self._frame = {"pressure": [], "divergence": []}
        self._error = {"pressure": 0.0, "divergence": 0.0}
        self._peak = {"pressure": 0.0, "divergence": 0.0}
        self._warnings: list[str] = []

    def record(self, phase: str, iterations: int, mean: float, peak: float, converged: bool) -> None:
        self._frame[phase].append(iterations)
        self._error[phase] = mean
        self._peak[phase] = max(self._peak[phase], peak)
        what = "density" if phase == "pressure" else "divergence"
        if not (math.isfinite(mean) and math.isfinite(peak)) or mean > DIVERGED:
            raise SimError(f"DFSPH {what} solve diverged: mean error {mean:.3g} (peak {peak:.3g}) after "
                           f"{iterations} iterations; the time step is too large for the forces on the fluid")
        if not converged:
            msg = (f"DFSPH {what} solve stopped at the cap of {self.cfg.max_iterations} iterations: "
                   f"mean error {100 * mean:.3g} %, peak {100 * peak:.3g} % (tolerances "
                   f"{100 * self._tolerance[phase]:.3g} %, {100 * PEAK * self._tolerance[phase]:.3g} %)")
            if not any(w.startswith(f"DFSPH {what}") for w in self._warnings):
                self._warnings.append(msg)
                log.warning(msg)

    def stats(self) -> dict:
        dens, div = self._frame["pressure"], self._frame["divergence"]
        return {
            "solver": "dfsph",
            "density_iterations": sum(dens),  # over the last frame's substeps
            "divergence_iterations": sum(div),
            "density_iterations_max": max(dens, default=0),  # the most in one substep
            "divergence_iterations_max": max(div, default=0),
            "density_solve_error": self._error["pressure"],  # mean, last substep, fraction of rho0
            "divergence_solve_error": self._error["divergence"],
            "density_solve_peak": self._peak["pressure"],  # the frame's largest, after the solves
            "divergence_solve_peak": self._peak["divergence"],
            "solver_warnings": list(self._warnings),
            "step_scale": self.step_scale,  # the density-peak guard's share of the step, now
        }
