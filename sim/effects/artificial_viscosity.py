"""Artificial viscosity (Monaghan 1992), key `physics.artificial_viscosity` (alpha, about 0.02-0.25).
It damps the sound waves of a weakly compressible fluid (a column's ringing, a dam break's start-up
shock) without shifting the pressure:
    a_i = - sum_j m_j Pi_ij grad W(r_ij),
    Pi_ij = - alpha c h_s (v_ij . r_ij) / (rho_ij (r^2 + 0.01 h_s^2))   for approaching pairs,
rho_ij the mean density, h_s = h / 2, c the sound speed. Central and antisymmetric: it conserves
linear and angular momentum.
"""

import taichi as ti

from sim.config import PhysicsConfig


@ti.data_oriented
class ArtificialViscosity:
    phase = "forces"

    def __init__(self, cfg: PhysicsConfig, particles, walls):
        self.P = particles
        self.alpha_c_hs = cfg.artificial_viscosity * cfg.sound_speed * 0.5 * cfg.h
        self.hs2 = 0.25 * cfg.h * cfg.h

    def dt_limit(self) -> None:
        return None

    @ti.func
    def pair(self, i, j, d, gw):
        P = self.P
        a = ti.math.vec3(0.0)
        vr = (P.v[i] - P.v[j]).dot(d)
        if vr < 0.0:
            pi_ij = -self.alpha_c_hs * vr / (0.5 * (P.rho[i] + P.rho[j]) * (d.dot(d) + 0.01 * self.hs2))
            a = -P.mass * pi_ij * gw
        return a
