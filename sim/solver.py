"""One substep: the scheme's stages over the shared particles, each Passes stage fused into one
kernel launch (what the app runs) or one kernel a pass with a timer each (`timed=True`, the
bench's phase breakdown). Both paths run the same list, so they cannot drift apart."""


import time

import numpy as np
import taichi as ti

from sim import effects, schemes
from sim.config import PhysicsConfig
from sim.motion import Motion
from sim.particles import Particles
from sim.schemes import Passes
from sim.walls import Walls


@ti.data_oriented
class Solver:
    def __init__(self, cfg: PhysicsConfig, capacity: int):
        self.cfg = cfg
        self.walls = Walls(cfg)
        self.P = Particles(cfg, capacity, self.walls)
        self.effects = effects.build(cfg, self.P, self.walls)
        self.motion = Motion(self.P, self.walls)
        self.scheme = schemes.build(cfg, self.P, self.walls, self.effects, self.motion)
        self.stages = [self.scheme.refresh, *self.scheme.stages]  # stage 0: refresh

    @property
    def grid(self):
        return self.P.grid

    def phases(self) -> list[str]:
        names = ["grid"]
        for st in self.stages:
            for ph in ([ph for ph, _fn in st.passes] if isinstance(st, Passes) else [st.phase]):
                if ph not in names:
                    names.append(ph)
        return names

    # --- kernels ----------------------------------------------------------------------------------

    @ti.kernel
    def _stage(self, k: ti.template(), n: ti.i32, dt: ti.f32, serial: ti.template(),
               cell_sort: ti.template()):
        # Each pass's loops stay top-level (parallel, with a barrier between them); one launch
        # saves the per-kernel start-up that dominates small scenes.
        if ti.static(self.stages[k].sort):
            self.P.sort(n, serial, cell_sort)
        for q in ti.static(range(len(self.stages[k].passes))):
            self.stages[k].passes[q][1](n, dt)

    @ti.kernel
    def _one(self, k: ti.template(), q: ti.template(), n: ti.i32, dt: ti.f32):
        self.stages[k].passes[q][1](n, dt)

    @ti.kernel
    def _sort(self, n: ti.i32, serial: ti.template(), cell_sort: ti.template()):
        self.P.sort(n, serial, cell_sort)

    @ti.kernel
    def _pose(self, p0: ti.math.vec3, yaw0: ti.f32, p1: ti.math.vec3, yaw1: ti.f32, dt: ti.f32,
              acc: ti.math.vec3):
        self.walls.set_pose(p0, yaw0, p1, yaw1, dt, acc)

    # --- host side --------------------------------------------------------------------------------

    def _run(self, k: int, n: int, dt: float, timers) -> None:
        st = self.stages[k]
        if not isinstance(st, Passes):
            t0 = time.perf_counter()
            st.run(n, dt)
            if timers is not None:
                timers[st.phase] += time.perf_counter() - t0
            return
        if timers is None:
            self._stage(k, n, dt, *self.P.grid.mode())
            return
        t0 = time.perf_counter()
        if st.sort:
            self._sort(n, *self.P.grid.mode())
            ti.sync()
            timers["grid"] += time.perf_counter() - t0
        for q, (phase, _fn) in enumerate(st.passes):
            t0 = time.perf_counter()
            self._one(k, q, n, dt)
            ti.sync()
            timers[phase] += time.perf_counter() - t0

    def substep(self, n: int, dt: float, timers=None) -> None:
        for k in range(1, len(self.stages)):
            self._run(k, n, dt, timers)

    def refresh(self, n: int) -> None:
        """Density and pressure of freshly loaded particles."""
        self._run(0, n, 0.0, None)

    def set_container(self, pos0, yaw0: float, pos1, yaw1: float, dt: float, acc=(0.0, 0.0, 0.0)) -> None:
        self._pose(ti.math.vec3(*pos0), yaw0, ti.math.vec3(*pos1), yaw1, dt, ti.math.vec3(*acc))

    def control(self, c) -> None:
        for u in self.effects:
            if hasattr(u, "control"):
                u.control(c)

    def load(self, positions: np.ndarray, velocities: np.ndarray,
             densities: np.ndarray | None = None, excess: np.ndarray | None = None) -> None:
        P, cap, n = self.P, self.P.capacity, len(positions)
        x = np.zeros((cap, 3), np.float32)
        v = np.zeros((cap, 3), np.float32)
        x[:n] = positions
        v[:n] = velocities
        P.x.from_numpy(x)
        P.v.from_numpy(v)
        P.ids.from_numpy(np.arange(cap, dtype=np.int32))
        P.acc.from_numpy(np.zeros((cap, 3), np.float32))
        self.scheme.load_densities(densities, excess)
