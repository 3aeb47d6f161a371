"""Surface tension as the paper writes it (section 3.2), `physics.surface_tension_model = "paper"`:
    grad rho_i = sum_j m_j grad W_poly6(r_ij),   lap rho_i = sum_j m_j lap W_poly6(r_ij)  (self included)
    kappa_i    = - lap rho_i / |grad rho_i|      (only where |grad rho_i| > threshold rho0 / h)
    kappa_bar_i = sum_j m_j (kappa_i + kappa_j) / (2 rho_j) W_poly6(r_ij)
    a_i        = sigma kappa_bar_i grad rho_i / (rho_i rho0)
Kept so that validation can compare it with the default stress model. Measured caveats: this
kappa is not the mean curvature (it lacks n . grad|grad rho| / |grad rho|, of order 1/h at a
one-sided surface, so a flat surface carries a spurious pressure of about 2 sigma / h), and the
force is not pairwise (momentum drifts).
"""

import math

import taichi as ti

from sim.config import PhysicsConfig
from sim.kernels import Coefficients, poly6_grad, poly6_lap


@ti.data_oriented
class PaperSurfaceTension:
    limit_name = "capillary"  # in stats()["dt_limit"]
    phase = "surface_tension"

    def __init__(self, cfg: PhysicsConfig, particles, walls):
        self.P = particles
        co = Coefficients(cfg.h)
        self.c_grad = co.poly6_grad
        self.c_lap = co.poly6_lap
        self.sigma = cfg.surface_tension
        self.threshold = cfg.surface_threshold * cfg.rest_density / cfg.h
        cap = particles.capacity
        self.grad_rho = ti.Vector.field(3, ti.f32, shape=cap)
        self.kappa = ti.field(ti.f32, shape=cap)
        self.kappa_bar = ti.field(ti.f32, shape=cap)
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
            lap = P.mass * poly6_lap(0.0, P.h2, self.c_lap)
            for k in range(P.grid.nnbr[i]):
                d = xi - P.x[P.grid.nbr[i, k]]
                r2 = d.dot(d)
                g += P.mass * poly6_grad(d, r2, P.h2, self.c_grad)
                lap += P.mass * poly6_lap(r2, P.h2, self.c_lap)
            self.grad_rho[i] = g
            kap = 0.0
            if g.norm() > self.threshold:
                kap = -lap / g.norm()
            self.kappa[i] = kap
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            xi = P.x[i]
            ki = self.kappa[i]
            kb = P.mass * ki / P.rho[i] * P.self_density / P.mass
            for k in range(P.grid.nnbr[i]):
                j = P.grid.nbr[i, k]
                kb += P.mass * (ki + self.kappa[j]) / (2.0 * P.rho[j]) * P.w(xi - P.x[j])
            self.kappa_bar[i] = kb

    @ti.func
    def particle(self, i):
        a = ti.math.vec3(0.0)
        g = self.grad_rho[i]
        if g.norm() > self.threshold:
            a = (self.sigma * self.kappa_bar[i] / (self.P.rho[i] * self.P.rho0)) * g
        return a
