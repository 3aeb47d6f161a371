"""The fluid: owns the solver's allocation, splits frames into stable substeps, reports.

Time step (reference/validation.md, section 3), with h_s = h / 2 for Mueller's kernels: the
scheme's own limit (WCSPH: the acoustic CFL cfl h_s / (c + v_max), v_max with the container's wall
speed), the force limit 0.25 sqrt(h_s / a_max), and each unit's (viscous 0.125 h_s^2 rho0 / mu,
capillary 0.25 sqrt(rho0 h_s^3 / (2 pi sigma))).
"""

from __future__ import annotations

import math

import numpy as np

from sim.config import PhysicsConfig
from sim.control import Control
from sim.errors import ConfigError, SimError
from sim.seeding import seed
from sim.solver import Solver
from sim.state import FluidState

# Past this the weakly compressible model no longer describes water: a failure, not a result.
# (A glass teleported by its width in one frame peaks near 2x at the wall it sweeps.)
MAX_COMPRESSION = 3.0


class Fluid:
    def __init__(self, cfg: PhysicsConfig):
        self.cfg = cfg
        # True: one kernel per pass with a timer each (see `timers`); False: one launch a substep
        self.profile = False
        self._x0, self._v0, self._excess0 = seed(cfg)
        self.capacity = len(self._x0)
        self.solver = Solver(cfg, self.capacity)
        self.h = cfg.h
        self.spacing = cfg.spacing
        self.mass = self.solver.P.mass
        self.reset()
        limit, name = self.dt_limit()
        if cfg.dt is not None and cfg.dt > limit:
            raise ConfigError(f"physics.dt: {cfg.dt:.3g} s is above the stable limit {limit:.3g} s "
                              f"({name}); use dt = \"auto\" or a step of at most {limit:.3g} s")

    # --- set-up ---------------------------------------------------------------------------------

    def reset(self) -> None:
        """Back to the scene's initial particles and container pose."""
        self.timers = dict.fromkeys(self.solver.phases(), 0.0)
        self._pos = tuple(self.cfg.container.position)
        self._yaw = 0.0
        self._wall_v = (0.0, 0.0, 0.0)
        self.set_particles(self._x0, self._v0, excess=self._excess0)
        self.time = 0.0
        self.steps = 0
        self._last = {"substeps": 0, "dt": 0.0, "dt_limit": "none"}

    def set_particles(self, positions: np.ndarray, velocities: np.ndarray | None = None,
                      densities: np.ndarray | None = None, *, excess: np.ndarray | None = None) -> None:
        """Replace the particles (at most the scene's count), e.g. for tests and validation.

        densities (a state's own) carry on a continuity density (physics.density); without them
        it starts from the summed density, at least the rest density, or rho0 + excess where
        excess > 0 (water at rest on the floor: the scene's own, sim/seeding.py)."""
        x = np.asarray(positions, np.float32).reshape(-1, 3)
        v = np.zeros_like(x) if velocities is None else np.asarray(velocities, np.float32).reshape(-1, 3)
        rho = None if densities is None else np.asarray(densities, np.float32).reshape(-1)
        if rho is not None and (len(rho) != len(x) or not (np.isfinite(rho).all() and (rho > 0).all())):
            raise ValueError("set_particles: densities must be one finite, positive value per particle")
        if len(x) > self.capacity:
            raise ValueError(f"set_particles: {len(x)} particles, the scene holds at most {self.capacity}")
        if len(v) != len(x):
            raise ValueError("set_particles: positions and velocities differ in length")
        if not (np.isfinite(x).all() and np.isfinite(v).all()):
            raise ValueError("set_particles: positions and velocities must be finite")
        if len(x) > 1 and len(np.unique(x, axis=0)) < len(x):
            raise ValueError("set_particles: two or more particles share one position; SPH needs them apart")
        self.n = len(x)
        self.solver.load(x, v, rho, excess)
        self.solver.set_container(self._pos, self._yaw, self._pos, self._yaw, 0.0)
        self._vmax = float(np.sqrt((v.astype(np.float64) ** 2).sum(1).max())) if len(v) else 0.0
        self._amax = float(np.linalg.norm(self.cfg.gravity))
        self._rho_max = self.cfg.rest_density
        if self.n:
            self.solver.refresh(self.n)

    # --- time step ------------------------------------------------------------------------------

    def dt_limit(self, wall_speed: float = 0.0) -> tuple[float, str]:
        own, own_name = self.solver.scheme.dt_limit(self._vmax, wall_speed)
        limits = {own_name: own}
        if self._amax > 0:
            limits["force"] = 0.25 * math.sqrt(0.5 * self.cfg.h / self._amax)
        for u in self.solver.effects:
            lim = u.dt_limit()
            if lim is not None:
                limits[u.limit_name] = lim
        name = min(limits, key=limits.get)
        return limits[name], name

    def _target_pose(self, control: Control | None) -> tuple[tuple[float, float, float], float]:
        if control is None or self.cfg.container.kind == "none":
            return self._pos, self._yaw
        pos = self._pos
        if control.container_position is not None:
            pos = tuple(map(float, control.container_position))
        if not all(math.isfinite(c) for c in pos):
            raise ValueError("control.container_position must be finite")
        yaw = self._yaw if control.container_yaw is None else float(control.container_yaw)
        return self._clamp_to_world(pos), yaw

    def _clamp_to_world(self, pos):
        c = self.cfg.container
        lo, hi = np.array(self.cfg.world_min), np.array(self.cfg.world_max)
        m = 0.5 * self.spacing
        if c.kind == "glass":
            ext_lo = np.array([c.radius, 0.0, c.radius]) + m
            ext_hi = np.array([c.radius, c.height, c.radius]) + m
        else:
            ext_lo = ext_hi = np.array(c.size) * 0.5 + m
        lo_ok, hi_ok = lo + ext_lo, hi - ext_hi
        p = np.array(pos)
        p = np.where(lo_ok <= hi_ok, np.clip(p, lo_ok, np.maximum(lo_ok, hi_ok)), 0.5 * (lo_ok + hi_ok))
        return tuple(float(a) for a in p)

    def advance(self, frame_interval: float, control: Control | None = None) -> None:
        """Advance by frame_interval seconds in substeps the time-step limits allow.

        The container moves on a straight line to control.container_position over the frame.
        Raises SimError (naming the step and the quantity) on non-finite values, escaped
        particles, an explosion, or a fixed dt above the stable limit.
        """
        if not (frame_interval >= 0 and math.isfinite(frame_interval)):
            raise ValueError(f"advance: frame_interval must be a finite time >= 0, got {frame_interval}")
        s = self.solver
        if hasattr(s.scheme, "begin_frame"):
            s.scheme.begin_frame()
        if control is not None:
            s.control(control)
        pos0, yaw0 = self._pos, self._yaw
        pos1, yaw1 = self._target_pose(control)
        acc = self._wall_acceleration(pos0, pos1, frame_interval)
        dist = math.dist(pos0, pos1)
        reach = dist + abs(yaw1 - yaw0) * self._container_reach()
        wall_speed = reach / frame_interval if frame_interval > 0 else 0.0
        left = frame_interval
        done = 0.0
        substeps = 0
        name = "none"
        while left > 0.0 and self.n > 0:
            limit, name = self.dt_limit(wall_speed)
            if self.cfg.dt is not None:
                if self.cfg.dt > limit * 1.0001:
                    raise SimError(f"step {self.steps}: fixed dt {self.cfg.dt:.3g} s is above the stable "
                                   f"limit {limit:.3g} s ({name}, max speed {self._vmax:.3g} m/s)")
                limit = self.cfg.dt
            k = max(1, math.ceil(left / limit - 1e-6))
            dt = left / k
            f0 = done / frame_interval
            f1 = (done + dt) / frame_interval
            pose = (_lerp(pos0, pos1, f0), yaw0 + (yaw1 - yaw0) * f0,
                    _lerp(pos0, pos1, f1), yaw0 + (yaw1 - yaw0) * f1)
            s.set_container(*pose, dt, acc)
            s.substep(self.n, dt, self.timers if self.profile else None)
            self._check(dt)
            done += dt
            left = frame_interval - done if k > 1 else 0.0
            substeps += 1
            self.steps += 1
            if substeps >= self.cfg.max_substeps and left > 0:
                raise SimError(f"step {self.steps}: a frame of {frame_interval:.3g} s needs more than "
                               f"{self.cfg.max_substeps} substeps (dt {dt:.3g} s, limited by {name})")
        self.time += frame_interval
        self._pos, self._yaw = pos1, yaw1
        self._last = {"substeps": substeps, "dt": frame_interval / substeps if substeps else 0.0,
                      "dt_limit": name}

    def _container_reach(self) -> float:
        c = self.cfg.container
        return c.radius if c.kind == "glass" else 0.5 * float(np.linalg.norm(c.size))

    def _wall_acceleration(self, pos0, pos1, frame_interval: float) -> tuple[float, float, float]:
        """The container's acceleration over the frame (for the walls' pressure): the change of
        its velocity since the last frame, spread over this one."""
        if frame_interval <= 0:
            return (0.0, 0.0, 0.0)
        v = tuple((b - a) / frame_interval for a, b in zip(pos0, pos1, strict=True))
        acc = tuple((b - a) / frame_interval for a, b in zip(self._wall_v, v, strict=True))
        self._wall_v = v
        return acc

    def _check(self, dt: float) -> None:
        f = self.solver.motion.red.to_numpy()
        bad, out = int(f[3]), int(f[4])
        if bad:
            raise SimError(f"step {self.steps}: {bad} particles have a non-finite position, velocity or "
                           f"acceleration (dt {dt:.3g} s)")
        if out:
            raise SimError(f"step {self.steps}: {out} particles escaped the container or the world")
        self._vmax = float(math.sqrt(f[0]))
        self._amax = float(math.sqrt(f[1]))
        self._rho_max = float(f[2])  # summed at this substep's start: what the last one left
        ratio = self._rho_max / self.cfg.rest_density
        self.solver.scheme.observe(ratio - 1.0)
        if ratio > MAX_COMPRESSION:
            raise SimError(f"step {self.steps}: the fluid is compressed to {ratio:.2f} x its rest density "
                           f"(more than {MAX_COMPRESSION}); the stiffness is too low for the forces on it")
        limit_speed = 20.0 * (self.cfg.sound_speed + math.sqrt(2 * 9.81 * self._world_height()))
        if self._vmax > limit_speed:
            raise SimError(f"step {self.steps}: the fluid exploded (max speed {self._vmax:.3g} m/s, "
                           f"more than {limit_speed:.3g} m/s)")

    def _world_height(self) -> float:
        return max(b - a for a, b in zip(self.cfg.world_min, self.cfg.world_max, strict=True))

    # --- output ---------------------------------------------------------------------------------

    def state(self) -> FluidState:
        s, n = self.solver.P, self.n
        ids = s.ids.to_numpy()[:n]
        order = np.argsort(ids, kind="stable")

        def take(field):
            return np.ascontiguousarray(field.to_numpy()[:n][order])

        c = self.cfg.container
        return FluidState(
            positions=take(s.x), velocities=take(s.v), densities=take(s.rho), pressures=take(s.p),
            time=self.time, spacing=self.spacing,
            container={"kind": c.kind, "position": self._pos, "yaw": self._yaw, "radius": c.radius,
                       "height": c.height, "size": c.size},
        )

    def stats(self) -> dict:
        """Last frame's substeps and dt (and what limited it), max speed, density error, neighbour
        overflow, time, steps; timers_ms per phase accumulate while `profile` is True."""
        rho = self.solver.P.rho.to_numpy()[: self.n] / self.cfg.rest_density
        return {
            **self._last,
            "max_speed": self._vmax,
            "density_error_max": float(rho.max() - 1.0) if self.n else 0.0,
            "density_error_mean": float(np.clip(rho - 1.0, 0.0, None).mean()) if self.n else 0.0,
            "neighbour_overflow": int(self.solver.grid.overflow[None]),
            "time": self.time,
            "steps": self.steps,
            "particles": self.n,
            "timers_ms": {k: 1000.0 * v for k, v in self.timers.items()},
            **self.solver.scheme.stats(),
        }

    def work(self) -> dict[str, float]:
        """With physics.energy_budget: the joules each force term (gravity, each unit's pair and
        particle terms) has done since the build, sim/forces.py; otherwise {}."""
        return self.solver.scheme.forces.work()


def _lerp(a, b, f: float):
    return tuple(x + (y - x) * f for x, y in zip(a, b, strict=True))
