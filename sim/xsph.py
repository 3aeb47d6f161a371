"""XSPH velocity correction (Monaghan 1989), as in the paper:
    dv_i = eps sum_j 2 m_j (v_j - v_i) / (rho_i + rho_j) W_poly6(r_ij),  eps in [0, 1]
It smooths the velocity field (and also damps real motion: check it against drop damping).
"""


import taichi as ti


@ti.func
def pair(m: ti.f32, vi, vj, rhoi: ti.f32, rhoj: ti.f32, w: ti.f32):
    return (2.0 * m * w / (rhoi + rhoj)) * (vj - vi)
