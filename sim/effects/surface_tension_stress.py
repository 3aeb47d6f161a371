"""Surface tension as a stress (the default, `physics.surface_tension_model = "stress"`).

Continuum surface stress (Lafaurie, Nardone, Scardovelli, Zaleski & Zanetti 1994, "Modelling
merging and fragmentation in multiphase flows with SURFER", J. Comput. Phys. 113), in the SPH form
of Hu & Adams 2006 ("A multi-phase SPH method for macroscopic and mesoscopic flows", J. Comput.
Phys. 213): the surface is a tension sigma along itself, carried by the colour gradient,
    T_i = (sigma / I) (|g_i| 1 - g_i g_i^T / |g_i|),   g_i = sum_j (m_j / rho0) grad W_ij + G_wall(x_i)
    a_i = sum_j m_j (T_i / rho_i^2 + T_j / rho_j^2) . grad W_ij
I is the free-surface colour integral of a resting lattice (sim/wall_tables.py), so the stress
integrates to sigma across a surface. No curvature is estimated: the Laplace pressure 2 sigma / R
follows from the tension around a drop, and the force is pairwise, so linear momentum is
conserved to round-off. The walls' share enters g, so a wall wetted by the bulk carries no stress.
Keys: physics.surface_tension (sigma, N/m), physics.surface_threshold (|g| h below it is bulk
noise, no stress).
"""

import math

import taichi as ti

from sim.config import PhysicsConfig
from sim.wall_tables import free_surface_colour_integral


@ti.data_oriented
class StressSurfaceTension:
    limit_name = "capillary"  # in stats()["dt_limit"]
    phase = "surface_tension"

    def __init__(self, cfg: PhysicsConfig, particles, walls):
        self.P = particles
        self.W = walls
        self.sigma = cfg.surface_tension / free_surface_colour_integral(cfg.spacing, cfg.h)
        self.threshold = cfg.surface_threshold / cfg.h
        self.volume = particles.mass / cfg.rest_density
        self.g = ti.Vector.field(3, ti.f32, shape=particles.capacity)
        hs = 0.5 * cfg.h
        self.limit = 0.25 * math.sqrt(cfg.rest_density * hs**3 / (2 * math.pi * cfg.surface_tension))

    def dt_limit(self) -> float:
        return self.limit

    @ti.func
    def prepare(self, n, dt):
        P = self.P
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            xi = P.x[i]
            g = ti.math.vec3(0.0)
            for k in range(P.grid.nnbr[i]):
                g += self.volume * P.grad_w(xi - P.x[P.grid.nbr[i, k]])
            if ti.static(self.W.active):
                g += self.W.gradient(xi)
            if g.norm() < self.threshold:
                g = ti.math.vec3(0.0)
            self.g[i] = g

    @ti.func
    def _stress_dot(self, g, w):
        out = ti.math.vec3(0.0)
        gl = g.norm()
        if gl > 0.0:
            out = gl * w - g * (g.dot(w) / gl)
        return out

    @ti.func
    def pair(self, i, j, d, gw):
        P = self.P
        ri = P.rho[i]
        rj = P.rho[j]
        t = self._stress_dot(self.g[i], gw) / (ri * ri) + self._stress_dot(self.g[j], gw) / (rj * rj)
        return (self.sigma * P.mass) * t
