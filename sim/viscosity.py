"""Viscosity.

physical (paper section 3.1, after Mueller et al. 2003):
    a_i = (mu / rho_i) sum_j m_j (v_j - v_i) / rho_j lap W_visc(r_ij)
artificial (Monaghan 1992), which damps the sound waves of a weakly compressible fluid
(the ringing of a column at rest, the start-up shock of a dam break):
    a_i = - sum_j m_j Pi_ij grad W_spiky(r_ij),
    Pi_ij = - alpha c h_s (v_ij . r_ij) / (rho_ij (r^2 + 0.01 h_s^2))
    for approaching pairs (v_ij . r_ij < 0), rho_ij the mean density, h_s = h / 2.
Both are pairwise antisymmetric in m_i a_i, so they conserve linear momentum; the artificial
term acts along r_ij and conserves angular momentum too.
"""


import taichi as ti


@ti.func
def pair(mu: ti.f32, m: ti.f32, vi, vj, rhoi: ti.f32, rhoj: ti.f32, lap: ti.f32):
    return (mu * m * lap / (rhoi * rhoj)) * (vj - vi)


@ti.func
def artificial_pair(alpha_c_hs: ti.f32, hs2: ti.f32, m: ti.f32, vi, vj, rhoi: ti.f32, rhoj: ti.f32,
                    r, r2: ti.f32, grad):
    a = ti.math.vec3(0.0)
    vr = (vi - vj).dot(r)
    if vr < 0.0:
        pi_ij = -alpha_c_hs * vr / (0.5 * (rhoi + rhoj) * (r2 + 0.01 * hs2))
        a = -m * pi_ij * grad
    return a
