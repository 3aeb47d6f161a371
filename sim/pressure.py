"""Pressure: equation of state and the two pair forms the paper compares (section 3.1).

accurate (the paper's, symmetric, conserves linear and angular momentum):
    a_i = - sum_j m_j (p_i / rho_i^2 + p_j / rho_j^2) grad W_spiky(r_ij)
general (Mueller et al. 2003, the paper's baseline):
    a_i = - (1 / rho_i) sum_j m_j (p_i + p_j) / (2 rho_j) grad W_spiky(r_ij)
In the bulk the general form gives half the pressure gradient of the accurate one (the p_i part of
its sum vanishes there), so at the same stiffness it compresses more.
"""


import taichi as ti


@ti.func
def eos_linear(rho: ti.f32, rho0: ti.f32, k: ti.f32) -> ti.f32:
    return k * (rho - rho0)


@ti.func
def eos_tait(rho: ti.f32, rho0: ti.f32, b: ti.f32, gamma: ti.f32) -> ti.f32:
    return b * (ti.pow(rho / rho0, gamma) - 1.0)


@ti.func
def accurate_pair(m: ti.f32, pi: ti.f32, rhoi: ti.f32, pj: ti.f32, rhoj: ti.f32, grad):
    return -m * (pi / (rhoi * rhoi) + pj / (rhoj * rhoj)) * grad


@ti.func
def general_pair(m: ti.f32, pi: ti.f32, rhoi: ti.f32, pj: ti.f32, rhoj: ti.f32, grad):
    return -(m * (pi + pj) / (2.0 * rhoj * rhoi)) * grad


@ti.func
def accurate_wall(pi: ti.f32, rhoi: ti.f32, rho0: ti.f32, gmag: ti.f32, nrm):
    """The wall's share rho0 S(d) of the density stores internal energy; its force is minus that
    energy's gradient, (p_i / rho_i^2) rho0 |grad S| along the inward normal. Mirror particles
    (p_j = p_i) would give twice this; measured, that keeps a column at rest boiling at ~0.2 m/s
    (c = 20 m/s), while this settles it to mm/s with a linear p(y) of slope rho0 g within 1 %.
    The price: the first layer sits closer to the wall (~0.2 spacing) at a higher pressure."""
    return pi * rho0 / (rhoi * rhoi) * gmag * nrm


@ti.func
def general_wall(pi: ti.f32, rhoi: ti.f32, rho0: ti.f32, gmag: ti.f32, nrm):
    """Half the accurate wall force, as the general form has half the bulk pressure gradient."""
    return 0.5 * pi * rho0 / (rhoi * rhoi) * gmag * nrm
