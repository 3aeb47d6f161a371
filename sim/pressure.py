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
    """Mirror particles behind the wall (p_j = p_i, rest density): pushes along the inward normal."""
    return 2.0 * pi * rho0 / (rhoi * rhoi) * gmag * nrm


@ti.func
def general_wall(pi: ti.f32, rhoi: ti.f32, rho0: ti.f32, gmag: ti.f32, nrm):
    return pi / rhoi * gmag * nrm
