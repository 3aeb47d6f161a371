"""XSPH velocity correction (Monaghan 1989), as in the paper; key `physics.xsph` (eps in [0, 1]):
    v_i += eps sum_j 2 m_j (v_j - v_i) / (rho_i + rho_j) W_poly6(r_ij)
applied to the velocities after the step's forces. It smooths the velocity field (and damps real
motion too: check it against drop damping). Pairwise antisymmetric: momentum is conserved.
"""

import taichi as ti

from sim.config import PhysicsConfig


@ti.data_oriented
class XSPH:
    phase = "xsph"

    def __init__(self, cfg: PhysicsConfig, particles, walls):
        self.P = particles
        self.eps = cfg.xsph
        self.v_new = ti.Vector.field(3, ti.f32, shape=particles.capacity)

    def dt_limit(self) -> None:
        return None

    @ti.func
    def correct(self, n, dt):
        P = self.P
        ti.loop_config(serialize=P.serial_heavy)
        for i in range(n):
            xi = P.x[i]
            vi = P.v[i]
            dv = ti.math.vec3(0.0)
            for k in range(P.grid.nnbr[i]):
                j = P.grid.nbr[i, k]
                dv += (2.0 * P.mass * P.w(xi - P.x[j]) / (P.rho[i] + P.rho[j])) * (P.v[j] - vi)
            self.v_new[i] = vi + self.eps * dv
        ti.loop_config(serialize=P.serial_light)
        for i in range(n):
            P.v[i] = self.v_new[i]
