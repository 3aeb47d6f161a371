"""The hand's force on the water (scenes with `physics.external_force = true`, e.g. drops): a
uniform acceleration plus a radial one from a centre, falling linearly to zero at its radius
(sim.Control's force and radial_* fields)."""

import taichi as ti

from sim.config import PhysicsConfig


@ti.data_oriented
class ExternalForce:
    phase = "forces"

    def __init__(self, cfg: PhysicsConfig, particles, walls):
        self.P = particles
        self.force = ti.Vector.field(3, ti.f32, shape=())
        self.radial = ti.Vector.field(3, ti.f32, shape=())
        self.radial_ks = ti.field(ti.f32, shape=2)  # strength, radius

    def dt_limit(self) -> None:
        return None

    def control(self, c) -> None:
        on = c.radial_center is not None
        self.force[None] = list(c.force)
        self.radial[None] = list(c.radial_center) if on else [0.0, 0.0, 0.0]
        self.radial_ks[0] = float(c.radial_strength) if on else 0.0
        self.radial_ks[1] = float(c.radial_radius) if on else 0.0

    @ti.func
    def particle(self, i):
        a = self.force[None]
        rr = self.P.x[i] - self.radial[None]
        rl = rr.norm()
        rad = self.radial_ks[1]
        if rad > 0.0 and rl < rad and rl > 1e-9:
            a += self.radial_ks[0] * (1.0 - rl / rad) / rl * rr
        return a
