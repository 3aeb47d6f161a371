"""Where a refracted ray inside the water leaves it when the water fills the container up to a wall.

Water standing in the glass touches the glass's wall and its base, and the glass is smooth: a ray
that reaches the wall through water only leaves there, through the glass's own surface (a thin
parallel pane bends it as a bare water-air surface with the wall's normal would). So the back
surface of such rays is found analytically (one ray-cylinder or ray-box intersection from inside,
and the table plane) and checked with a few density samples that the way there lies in water; only
rays that reach a free surface (the open top, a wave, a drop) are marched. The iso-surface next to
a wall lies within about a voxel of it, so the path length differs from a march's by that much.
"""

import taichi as ti

from render.volume import sample

INF = 1e30
KIND_NONE, KIND_GLASS, KIND_BOX = 0, 1, 2
EXIT_NONE, EXIT_WALL, EXIT_BASE = 0, 1, 2  # the ray leaves through: nothing known, a wall, the floor
INSET = 1.5  # voxels: the last check sample lies this far inside the wall (the field fades at it)
CHECKS = 3  # density samples along the way that must all lie inside the water


@ti.func
def glass_exit(ol, d, crad, cheight):
    """(t, outward normal, side) where o + t d, inside a glass (ol relative to the base's centre),
    leaves it: through the wall, the base, or (EXIT_NONE) the open top."""
    t = INF
    n = ti.Vector([0.0, -1.0, 0.0])
    side = EXIT_NONE
    a = d.x * d.x + d.z * d.z
    t_wall = INF
    if a > 1e-12:
        b = ol.x * d.x + ol.z * d.z
        c = ol.x * ol.x + ol.z * ol.z - crad * crad
        t_wall = (-b + ti.sqrt(ti.max(b * b - a * c, 0.0))) / a
    t_base = INF
    if d.y < 0.0:
        t_base = -ol.y / d.y
    if t_base < t_wall:
        t = t_base
        side = EXIT_BASE
    elif t_wall < INF and ol.y + t_wall * d.y <= cheight:
        t = t_wall
        q = ol + t * d
        n = ti.Vector([q.x, 0.0, q.z]) / crad
        side = EXIT_WALL
    return t, n, side


@ti.func
def box_exit(o, d, cpos, cyaw, csize):
    """(t, outward normal, side) where o + t d, inside the box, leaves it (EXIT_NONE: the open top)."""
    cy = ti.cos(cyaw)
    sy = ti.sin(cyaw)
    rel = o - cpos
    # world = R(yaw) local, R = [[c, 0, s], [0, 1, 0], [-s, 0, c]], as in the tracer
    ol = ti.Vector([cy * rel.x - sy * rel.z, rel.y, sy * rel.x + cy * rel.z])
    dl = ti.Vector([cy * d.x - sy * d.z, d.y, sy * d.x + cy * d.z])
    half = 0.5 * csize
    t = INF
    ax = 0
    for k in ti.static(range(3)):
        if ti.abs(dl[k]) > 1e-12:
            tk = (ti.select(dl[k] > 0.0, half[k], -half[k]) - ol[k]) / dl[k]
            if tk < t:
                t = tk
                ax = k
    nl = ti.Vector([0.0, 0.0, 0.0])
    for k in ti.static(range(3)):
        if k == ax:
            nl[k] = ti.select(dl[k] > 0.0, 1.0, -1.0)
    side = EXIT_WALL
    if ax == 1:
        side = ti.select(dl.y > 0.0, EXIT_NONE, EXIT_BASE)
    n = ti.Vector([cy * nl.x + sy * nl.z, nl.y, -sy * nl.x + cy * nl.z])
    return t, n, side


@ti.func
def container_exit(p, d, kind, cpos, cyaw, crad, cheight, csize):
    """(t m, outward normal, side) where the ray p + t d (p in m, inside the container) leaves it."""
    t = INF
    n = ti.Vector([0.0, -1.0, 0.0])
    side = EXIT_NONE
    if kind == KIND_GLASS:
        t, n, side = glass_exit(p - cpos, d, crad, cheight)
    elif kind == KIND_BOX:
        t, n, side = box_exit(p, d, cpos, cyaw, csize)
    return t, n, side


@ti.func
def inside_all_the_way(dens: ti.template(), p, d, t_end, dims, iso):
    """1 when CHECKS samples of the density along p + t d (voxels) up to INSET before t_end all
    reach the iso level: the water fills the way to the wall (no air gap seen at that spacing)."""
    end = ti.max(t_end - INSET, 0.5 * t_end)
    ok = 1
    hi = ti.Vector([dims[0] - 1.0, dims[1] - 1.0, dims[2] - 1.0])
    q = p + end * d
    if (q < 0.0).any() or (q > hi).any():  # the wall lies beyond the grid: no water there
        ok = 0
    for j in ti.static(range(1, CHECKS + 1)):
        if ok == 1 and sample(dens, p + (end * j / CHECKS) * d, dims) < iso:
            ok = 0
    return ok

