"""Surface tension from the curvature of the density field (paper section 3.2).

`physics.surface_tension_model = "paper"`, as the paper writes it:
    grad rho_i = sum_j m_j grad W_poly6(r_ij),   lap rho_i = sum_j m_j lap W_poly6(r_ij)  (self included)
    kappa_i    = - lap rho_i / |grad rho_i|      (only where |grad rho_i| > threshold rho0 / h)
    kappa_bar_i = sum_j m_j (kappa_i + kappa_j) / (2 rho_j) W_poly6(r_ij)
    a_i        = sigma kappa_bar_i grad rho_i / (rho_i rho0)
This kappa is not the mean curvature: it lacks n . grad|grad rho| / |grad rho|, of order 1/h at a
one-sided surface, so every surface carries a spurious pressure of order 2 sigma / h.
`"mean_curvature"` (the default) adds that term, kappa = -div(grad rho / |grad rho|), with
grad|grad rho|_i = sum_j V_j (|grad rho_j| - |grad rho_i|) grad W_ij, and removes the force's
total and torque in proportion to |grad rho| (the force is not pairwise; both are zero only for
an exact curvature), so linear and angular momentum are kept to round-off. Measured
(docs/validation): the Laplace pressure is still several times 2 sigma / R, less than the
paper's. The default model is "csf" (surface_tension_csf.py).
"""


import taichi as ti

from sim.config import PhysicsConfig
from sim.effects.rigid_correction import RigidCorrection
from sim.effects.surface_tension_csf import capillary_limit
from sim.kernels import Coefficients, poly6_grad, poly6_lap

vec3 = ti.math.vec3


@ti.data_oriented
class CurvatureSurfaceTension:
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
        self.corrected = cfg.surface_tension_model == "mean_curvature"
        self.volume = particles.mass / cfg.rest_density
        self.lap = ti.field(ti.f32, shape=cap)
        self.fix = RigidCorrection(particles, self)  # removes the force's total and torque
        self.limit = capillary_limit(cfg)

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
            self.lap[i] = lap
        if ti.static(self.corrected):
            self._mean_curvature(n)
        else:
            ti.loop_config(serialize=P.serial_light)
            for i in range(n):
                g = self.grad_rho[i]
                kap = 0.0
                if g.norm() > self.threshold:
                    kap = -self.lap[i] / g.norm()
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
        if ti.static(self.corrected):
            self.fix.compute(n)

    @ti.func
    def _raw(self, i):
        a = ti.math.vec3(0.0)
        g = self.grad_rho[i]
        if g.norm() > self.threshold:
            a = (self.sigma * self.kappa_bar[i] / (self.P.rho[i] * self.P.rho0)) * g
        return a

    @ti.func
    def _weight(self, i) -> ti.f32:
        gl = self.grad_rho[i].norm()
        w = 0.0
        if gl > self.threshold:
            w = gl
        return w

    @ti.func
    def _mean_curvature(self, n):
        """kappa = -div(grad rho / |grad rho|) = -lap rho / |grad rho| + n . grad|grad rho| / |grad rho|:
        the paper's term plus the one it leaves out (about 1/h at a one-sided surface)."""
        P = self.P
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            g = self.grad_rho[i]
            gl = g.norm()
            kap = 0.0
            if gl > self.threshold:
                xi = P.x[i]
                dg = ti.math.vec3(0.0)
                for k in range(P.grid.nnbr[i]):
                    j = P.grid.nbr[i, k]
                    dg += self.volume * (self.grad_rho[j].norm() - gl) * P.grad_w(xi - P.x[j])
                kap = (-self.lap[i] + g.dot(dg) / gl) / gl
            self.kappa[i] = kap

    @ti.func
    def particle(self, i):
        a = self._raw(i)
        if ti.static(self.corrected):
            a -= self.fix.of(i)
        return a
