"""Viscosity (paper section 3.1, after Mueller et al. 2003):
    a_i = (mu / rho_i) sum_j m_j (v_j - v_i) / rho_j lap W_visc(r_ij)
Pairwise antisymmetric in m_i a_i, so it conserves linear momentum.
"""


import taichi as ti


@ti.func
def pair(mu: ti.f32, m: ti.f32, vi, vj, rhoi: ti.f32, rhoj: ti.f32, lap: ti.f32):
    return (mu * m * lap / (rhoi * rhoj)) * (vj - vi)
