"""Surface tension from the mean curvature of the density field (paper section 3.2).

    grad rho_i = sum_j m_j grad W_poly6(r_ij),   lap rho_i = sum_j m_j lap W_poly6(r_ij)  (self included)
    kappa_i    = - lap rho_i / |grad rho_i|      (only where |grad rho_i| marks a surface)
    kappa_bar_i = sum_j m_j (kappa_i + kappa_j) / (2 rho_j) W_poly6(r_ij)
    a_i        = sigma kappa_bar_i grad rho_i / (rho_i rho0)

curvature = "normal_divergence" replaces the paper's kappa by the divergence of the unit normal
n = grad rho / |grad rho|, taken over the surface particles only and normalised for a sheet:
    kappa_i = -2 sum_j V_j (n_j - n_i) . grad W(r_ij) / sum_j V_j |grad W(r_ij)| r_ij   (j on the surface)
The paper's -lap rho / |grad rho| mixes the kernel's own fall-off into kappa: on a flat surface it
is about 2/h, not 0, which acts as an extra surface pressure and under-weights the shape.

The paper writes the force as sigma kappa_bar grad rho; dividing by rho_i turns the force density
into an acceleration and grad rho / rho0 is the colour-field gradient of the continuum surface
force (Brackbill et al. 1992), so sigma keeps its unit (N/m). grad rho points into the fluid, so a
positive curvature pulls the surface inward.
"""


import taichi as ti


@ti.func
def curvature(lap_rho: ti.f32, grad_rho, threshold: ti.f32) -> ti.f32:
    g = grad_rho.norm()
    k = 0.0
    if g > threshold:
        k = -lap_rho / g
    return k


@ti.func
def smooth_pair(m: ti.f32, ki: ti.f32, kj: ti.f32, rhoj: ti.f32, w: ti.f32) -> ti.f32:
    return m * (ki + kj) / (2.0 * rhoj) * w


@ti.func
def acceleration(sigma: ti.f32, kappa_bar: ti.f32, grad_rho, rhoi: ti.f32, rho0: ti.f32,
                 threshold: ti.f32):
    a = ti.math.vec3(0.0)
    if grad_rho.norm() > threshold:
        a = (sigma * kappa_bar / (rhoi * rho0)) * grad_rho
    return a


@ti.func
def unit_normal(grad_rho, threshold: ti.f32):
    n = ti.math.vec3(0.0)
    g = grad_rho.norm()
    if g > threshold:
        n = grad_rho / g
    return n


@ti.func
def sheet_divergence_curvature(num: ti.f32, den: ti.f32) -> ti.f32:
    k = 0.0
    if den > 1e-12:
        k = -2.0 * num / den
    return k
