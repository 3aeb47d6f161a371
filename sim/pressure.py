"""Weakly compressible pressure: the equation of state and the two pair forms the paper compares
(section 3.1); keys physics.pressure, physics.eos, physics.stiffness, physics.tait_gamma,
physics.clamp_negative_pressure, container.damping.

    linear  p = K (rho - rho0)            tait  p = B ((rho / rho0)^gamma - 1),  B = rho0 K / gamma
accurate (the paper's, symmetric, conserves linear and angular momentum):
    a_i = - sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad W_spiky(r_ij)
general (Mueller et al. 2003, the paper's baseline):
    a_i = - (1 / rho_i) sum_j m_j (p_i + p_j) / (2 rho_j) grad W_spiky(r_ij)
In the bulk the general form gives half the pressure gradient of the accurate one (the p_i part of
its sum vanishes there), so at the same stiffness it compresses more. The walls mirror the
pressure (sim/walls.py); the general form takes half of that, as it takes half in the bulk.
Explicit: the sound speed c = sqrt(K) limits the step to cfl h_s / (c + v_max).
"""

import taichi as ti

from sim.config import PhysicsConfig


@ti.data_oriented
class StatePressure:
    phase = "density"

    def __init__(self, cfg: PhysicsConfig, particles, walls):
        self.P = particles
        self.W = walls
        self.k = cfg.stiffness
        self.tait = cfg.eos == "tait"
        self.gamma = cfg.tait_gamma
        self.tait_b = cfg.rest_density * cfg.stiffness / cfg.tait_gamma
        self.clamp = cfg.clamp_negative_pressure
        self.accurate = cfg.pressure == "accurate"
        self.p_wall = ti.field(ti.f32, shape=particles.capacity)
        self.wall_alpha_c_hs = cfg.container.damping * cfg.sound_speed * 0.5 * cfg.h
        self.hs2 = 0.25 * cfg.h * cfg.h

    @ti.func
    def eos(self, n, dt):
        P = self.P
        ti.loop_config(serialize=P.serial_light)
        for i in range(n):
            r = P.rho[i]
            p = 0.0
            if ti.static(self.tait):
                p = self.tait_b * (ti.pow(r / P.rho0, self.gamma) - 1.0)
            else:
                p = self.k * (r - P.rho0)
            if ti.static(self.clamp):
                p = ti.max(p, 0.0)
            P.p[i] = p

    @ti.func
    def wall_pressure(self, n, dt):
        """The pressure at each particle near a wall as the fluid around it says: the Shepard
        average of its neighbours' pressures, moved from their centroid to the particle along
        the hydrostatic gradient rho (g - a_wall) (as Adami et al. interpolate the wall's
        pressure from the fluid; from p_i alone the first layer's own noise feeds back)."""
        P = self.P
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            xi = P.x[i]
            pw = P.p[i]
            if self.W.near(xi):
                w0 = P.self_density / P.mass
                num = w0 * P.p[i]
                den = w0
                off = ti.math.vec3(0.0)
                for k in range(P.grid.nnbr[i]):
                    j = P.grid.nbr[i, k]
                    d = xi - P.x[j]
                    w = P.w(d)
                    num += w * P.p[j]
                    den += w
                    off += w * d
                pw = num / den + P.rho[i] * (P.gravity - self.W.c_acc[None]).dot(off / den)
            self.p_wall[i] = pw

    @ti.func
    def pair(self, i, j, d, gw):
        P = self.P
        a = ti.math.vec3(0.0)
        if ti.static(self.accurate):
            a = -P.mass * (P.p[i] / (P.rho[i] * P.rho[i]) + P.p[j] / (P.rho[j] * P.rho[j])) * gw
        else:
            a = -(P.mass * (P.p[i] + P.p[j]) / (2.0 * P.rho[j] * P.rho[i])) * gw
        return a

    @ti.func
    def particle(self, i):
        a = ti.math.vec3(0.0)
        if ti.static(self.W.active):
            P = self.P
            a = self.W.pressure_accel(P.x[i], P.p[i], self.p_wall[i], P.rho[i], P.gravity)
            a += self.W.viscous_accel(P.x[i], P.v[i], P.rho[i], self.wall_alpha_c_hs, self.hs2)
            if ti.static(not self.accurate):
                a *= 0.5
        return a
