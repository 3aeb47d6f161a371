"""Container walls: signed distances, collision, and the wall's share of density and pressure.

Walls are analytic surfaces (a glass: open-topped cylinder with a flat bottom; a box: six planes),
moving rigidly (position + yaw about the vertical axis). Within the support radius of a wall a
particle misses the neighbours the wall takes the place of; the missing part is the kernel's
integral over the half-space behind the wall, in closed form for poly6; the wall's pressure
force is the gradient of that share. Both are scaled once so that the first lattice layer at
rest sits at the rest density.
The glass's side wall reaches up to the world's ceiling (it is drawn at its own height); the world
box is a last, hard clamp.
"""


import taichi as ti

GLASS_SURFACES = 2
BOX_SURFACES = 6


def wall_density_fraction_np(u: float) -> float:
    """Share of the poly6 integral behind a plane at distance u*h (0.5 at u = 0, 0 at u >= 1)."""
    u = min(max(u, 0.0), 1.0)
    q = u - 4.0 / 3.0 * u**3 + 6.0 / 5.0 * u**5 - 4.0 / 7.0 * u**7 + u**9 / 9.0
    return 0.5 - 315.0 / 256.0 * q


@ti.func
def wall_density_fraction(u: ti.f32) -> ti.f32:
    u = ti.math.clamp(u, 0.0, 1.0)
    u2 = u * u
    q = u * (1.0 + u2 * (-4.0 / 3.0 + u2 * (6.0 / 5.0 + u2 * (-4.0 / 7.0 + u2 / 9.0))))
    return 0.5 - 315.0 / 256.0 * q


@ti.func
def wall_gradient(u: ti.f32, h: ti.f32) -> ti.f32:
    """|d/dd of the wall's density share| at distance d = u*h: (315/256) (1 - u^2)^4 / h.

    The wall pushes with the gradient of the same share it adds to the density, so moving a
    particle against the wall's pressure does exactly the work the density change stores. (The
    spiky kernel's integral, consistent with the fluid pairs, pumped energy into a column at rest.)
    """
    u = ti.math.clamp(u, 0.0, 1.0)
    a = 1.0 - u * u
    a2 = a * a
    return 315.0 / 256.0 * a2 * a2 / h


@ti.func
def rotate_y(v, c: ti.f32, s: ti.f32):
    """Rotate v about +y by the angle with cosine c and sine s."""
    return ti.math.vec3(c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2])


@ti.func
def glass_surface(k: ti.i32, p, radius: ti.f32):
    """Surface k of a glass in its own frame (bottom centre at 0): (distance inside, inward normal)."""
    d = 0.0
    nrm = ti.math.vec3(0.0, 1.0, 0.0)
    if k == 0:
        d = p[1]
    else:
        rxz = ti.sqrt(p[0] * p[0] + p[2] * p[2])
        d = radius - rxz
        if rxz > 1e-9:
            nrm = ti.math.vec3(-p[0] / rxz, 0.0, -p[2] / rxz)
        else:
            nrm = ti.math.vec3(1.0, 0.0, 0.0)
    return d, nrm


@ti.func
def box_surface(k: ti.i32, p, half):
    """Surface k of a box centred at 0: (distance inside, inward normal)."""
    axis = k // 2
    side = 1.0 - 2.0 * (k % 2)  # +1: the wall at -half, -1: the wall at +half
    d = half[axis] + side * p[axis]
    nrm = ti.math.vec3(0.0)
    nrm[axis] = side
    return d, nrm
