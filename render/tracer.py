"""One-pass ray caster (paper section 4): march to the iso-surface, bisect, shade with Fresnel.

Per pixel: the camera ray enters the volume's box at I and leaves at O; that span is first cut
to the depth range its screen tile allows (from the cells that hold surface, see tile_ranges); it
marches, jumping over EMPTY blocks, until a sample lies inside; bisection between the last outside
and the first inside sample, then one secant step, converges to the surface point C. The
refracted ray leaves at the container's wall or the table when water fills the way there
(render.exits), else it marches inside the fluid (jumping over FULL blocks) to the back surface. The
thin container is composited on top analytically. Work is in voxel coordinates inside the volume;
distances convert back to metres for absorption and for depth ordering against the container.
Features a scene does not use (back surface, absorption, container) are compiled out through
template arguments.
"""


import taichi as ti

from render.exits import (
    EXIT_BASE,
    EXIT_NONE,
    KIND_BOX,
    KIND_GLASS,
    KIND_NONE,
    container_exit,
    inside_all_the_way,
)
from render.optics import ENTER_RATIO, LEAVE_RATIO, fresnel_exact, reflect, refract, schlick
from render.studio import FP_TABLE_END, FP_TABLE_ON, FP_TABLE_Y, env_lookup, shadow_at, world
from render.volume import B1, BLOCK, CELL, EMPTY, F1, FULL, MIXED, V1, sample
from sim import backend

INF = 1e30
GLASS_RATIO = 1.0 / 1.5  # air into glass
GLASS_WALL = 0.002  # m, wall thickness used for the glass's own absorption
GLASS_ABSORB = 25.0  # 1/m; makes grazing walls darker so the outline reads
GLASS_TINT = (0.97, 0.99, 0.98)
RIM = 0.003  # m: band at the glass's lip and the box's edges drawn as frosted
BASE = 2  # marks the glass's base in the rim flags: no grazing-angle mirror (it stands on the table)
V2 = ti.types.ndarray(dtype=ti.math.vec3, ndim=2)
V3 = ti.types.ndarray(dtype=ti.math.vec3, ndim=3)
U3 = ti.types.ndarray(dtype=ti.u8, ndim=3)
S2 = ti.types.ndarray(dtype=ti.f32, ndim=2)
INNER_STEP = 2.0  # the back surface is seen only through refraction: march it coarser
TILE = 8  # pixels per side of a screen tile holding a depth range of the fluid's surface


@ti.func
def camera_ray(x, y, w, h, fwd, right, up, tan_half):
    sx = (2.0 * (x + 0.5) / w - 1.0) * tan_half * w / h
    sy = (1.0 - 2.0 * (y + 0.5) / h) * tan_half
    return (fwd + sx * right + sy * up).normalized()


@ti.func
def box_span(o, d, hi):
    """Ray parameter range inside the box [0, hi]^3 (empty when t0 > t1)."""
    inv = 1.0 / d
    ta = (0.0 - o) * inv
    tb = (hi - o) * inv
    t0 = ti.max(ti.max(ti.min(ta[0], tb[0]), ti.min(ta[1], tb[1])), ti.min(ta[2], tb[2]))
    t1 = ti.min(ti.min(ti.max(ta[0], tb[0]), ti.max(ta[1], tb[1])), ti.max(ta[2], tb[2]))
    return ti.max(t0, 0.0), t1


@ti.func
def safe_dir(d):
    """Avoid exact zero components so 1/d stays finite."""
    e = 1e-7
    return ti.Vector([ti.select(ti.abs(d[a]) < e, e, d[a]) for a in ti.static(range(3))])


@ti.func
def block_of(p, blocks):
    b = ti.cast(ti.max(p, 0.0) * (1.0 / BLOCK), ti.i32)
    return ti.min(b, blocks - 1)


@ti.func
def block_exit(o, inv, b):
    """Ray parameter where the ray o + t d leaves block b (inv = 1/d)."""
    lo = ti.cast(b * BLOCK, ti.f32)
    hi = lo + BLOCK
    ta = (lo - o) * inv
    tb = (hi - o) * inv
    return ti.min(ti.min(ti.max(ta[0], tb[0]), ti.max(ta[1], tb[1])), ti.max(ta[2], tb[2]))


@ti.func
def march(dens: ti.template(), occ: ti.template(), o, d, t0, t1, dims, blocks,
          iso, step, nbisect, leaving: ti.template()):
    """First crossing of the iso level along o + t d, t in [t0, t1].

    leaving=False: from outside to inside (skips EMPTY blocks); leaving=True: from inside to
    outside (skips FULL blocks). Returns (found, t)."""
    inv = 1.0 / d
    skip = FULL if ti.static(leaving) else EMPTY
    t = t0
    before = t0  # last parameter known to be on the starting side
    v_before = -1.0  # its density; -1 = not sampled (reached by a block jump)
    v = 0.0
    found = 0
    while t <= t1:
        b = block_of(o + t * d, blocks)
        te = ti.min(block_exit(o, inv, b), t1)
        if occ[(b[0] * blocks[1] + b[1]) * blocks[2] + b[2]] == skip:
            before = ti.max(te, t)
            v_before = -1.0
            t = before + 1e-3
        else:
            # fine steps up to the block's exit, without looking the block up again
            if t > te:  # rounding put t on the block's far face: step over it
                t += 1e-3
            while t <= te:
                v = sample(dens, o + t * d, dims)
                crossed = v >= iso
                if ti.static(leaving):
                    crossed = v < iso
                if crossed:
                    found = 1
                    break
                before = t
                v_before = v
                t += step
            if found:
                break
    tc = t
    if found:
        v_lo = v_before
        if v_lo < 0.0:
            v_lo = sample(dens, o + before * d, dims)
        tc = refine(dens, o, d, before, t, v_lo, v, dims, iso, nbisect, leaving)
    return found, tc


@ti.func
def refine(dens: ti.template(), o, d, t_lo, t_hi, v_lo0, v_hi0, dims, iso, nbisect, leaving: ti.template()):
    """The crossing inside the bracket [t_lo, t_hi] (densities v_lo0, v_hi0): nbisect halvings,
    then one secant step."""
    lo, hi, v_lo, v_hi = t_lo, t_hi, v_lo0, v_hi0
    for _ in range(nbisect):
        m = 0.5 * (lo + hi)
        vm = sample(dens, o + m * d, dims)
        beyond = vm >= iso  # on the far side of the crossing
        if ti.static(leaving):
            beyond = vm < iso
        if beyond:
            hi = m
            v_hi = vm
        else:
            lo = m
            v_lo = vm
    f = 0.5
    if ti.abs(v_hi - v_lo) > 1e-9:
        f = ti.min(ti.max((iso - v_lo) / (v_hi - v_lo), 0.0), 1.0)
    return lo + f * (hi - lo)


@ti.func
def surface_normal(grad: ti.template(), p, dims, d):
    """Unit normal at p facing the ray direction d (n . d <= 0); density grows into the fluid."""
    g = sample(grad, p, dims)
    n = -d
    ln = g.norm()
    if ln > 1e-12:
        n = -g / ln
    if n.dot(d) > 0.0:
        n = -n
    return n


@ti.func
def back_surface(fp: ti.template(), dens: ti.template(), grad: ti.template(), occ: ti.template(), kind,
                 p1, p1m, d2, dims, blocks, iso, step, nbisect, voxel):
    """(t in voxels, normal facing the ray) where the refracted ray p1 + t d2 leaves the water:
    at the container's wall or the table when the water fills the way there (render.exits),
    else the marched iso-surface (or the grid's edge when none is found)."""
    t_m, n_out, side = container_exit(p1m, d2, kind, _vec3(fp, FP_CPOS), fp[FP_CYAW], fp[FP_CRAD],
                                      fp[FP_CHEIGHT], _vec3(fp, FP_CSIZE))
    if fp[FP_TABLE_ON] > 0.5 and d2.y < 0.0:
        t_tab = (fp[FP_TABLE_Y] - p1m.y) / d2.y
        if t_tab < t_m:
            t_m, n_out, side = t_tab, ti.Vector([0.0, -1.0, 0.0]), EXIT_BASE
    t2 = t_m / voxel
    n2 = -n_out  # facing the ray coming from inside
    if side == EXIT_NONE or inside_all_the_way(dens, p1, d2, t2, dims, iso) == 0:
        hi = ti.Vector([dims[0] - 1.0, dims[1] - 1.0, dims[2] - 1.0])
        _t0, t_out = box_span(p1, d2, hi)
        found, t2 = march(dens, occ, p1, d2, 0.05, t_out, dims, blocks, iso, step * INNER_STEP, nbisect, True)
        n2 = -d2
        if found:
            n2 = surface_normal(grad, p1 + t2 * d2, dims, d2)
        else:
            t2 = t_out
    return t2, n2


@ti.func
def shade_water(env: ti.template(), shadow: ti.template(), fp: ti.template(), n_shadow,
                dens: ti.template(), grad: ti.template(), occ: ti.template(),
                ov, d, t_hit, dims, blocks, iso, step, nbisect, origin,
                voxel, absorption, kind, two_surface: ti.template(), absorbs: ti.template()):
    """Colour at the front surface point (paper 4.2, Steps 2-7, plus Beer-Lambert absorption).
    Rays leaving the water see the studio (table and shadow) or the environment (studio.world)."""
    p1 = ov + t_hit * d
    p1m = origin + p1 * voxel
    n1 = surface_normal(grad, p1, dims, d)
    cos1 = -n1.dot(d)
    r_in = schlick(cos1, ENTER_RATIO)
    refl1 = world(env, shadow, fp, n_shadow, p1m, reflect(d, n1), t_hit * voxel)
    d2, _k = refract(d, n1, ENTER_RATIO)
    d2 = safe_dir(d2.normalized())
    inner = ti.Vector([0.0, 0.0, 0.0])
    path = 0.0  # voxels travelled inside the fluid
    if ti.static(two_surface):
        t2, n2 = back_surface(fp, dens, grad, occ, kind, p1, p1m, d2, dims, blocks, iso, step, nbisect, voxel)
        path = t2
        p2 = p1 + t2 * d2
        cos2 = -n2.dot(d2)
        r_out = fresnel_exact(cos2, LEAVE_RATIO)
        p2m = origin + p2 * voxel
        far = (t_hit + t2) * voxel
        if fp[FP_TABLE_ON] > 0.5 and p2m.y < fp[FP_TABLE_Y] + voxel and d2.y < 0.0:
            # the water's underside rests on the table (or the glass's base): no air gap there,
            # so no reflection off it, the ray goes on into the table
            inner = world(env, shadow, fp, n_shadow, p2m, d2, far)
        else:
            refl2 = world(env, shadow, fp, n_shadow, p2m, reflect(d2, n2), far)
            d3, k = refract(d2, n2, LEAVE_RATIO)
            refr2 = refl2
            if k > 0.0:
                refr2 = world(env, shadow, fp, n_shadow, p2m, d3.normalized(), far)
            inner = r_out * refl2 + (1.0 - r_out) * refr2
    else:
        inner = world(env, shadow, fp, n_shadow, p1m, d2, t_hit * voxel)
        if ti.static(absorbs):
            hi = ti.Vector([dims[0] - 1.0, dims[1] - 1.0, dims[2] - 1.0])
            _t0, t_out = box_span(p1, d2, hi)
            path = t_out * 0.5  # no back surface known: assume half the way across the volume
    if ti.static(absorbs):
        inner = inner * ti.exp(-absorption * (path * voxel))
    return r_in * refl1 + (1.0 - r_in) * inner


@ti.func
def glass_layer(env: ti.template(), d, p, n, rim, acc, trans):
    """Front-to-back compositing of one thin glass wall crossed at p with normal n."""
    if n.dot(d) > 0.0:
        n = -n
    c = ti.max(-n.dot(d), 1e-3)
    r = schlick(c, GLASS_RATIO)
    r = 2.0 * r / (1.0 + r)  # two interfaces of a thin pane
    if rim == 1:
        r = ti.max(r, 0.55)
    elif rim == BASE:  # the base lies on the table: one interface, seen through the wall
        r = schlick(1.0, GLASS_RATIO)
    acc += trans * r * env_lookup(env, reflect(d, n))
    keep = (1.0 - r) * ti.exp(-GLASS_ABSORB * GLASS_WALL / c)
    trans = trans * keep * ti.Vector(GLASS_TINT)
    return acc, trans


@ti.func
def container_hits(o, d, kind, cpos, cyaw, crad, cheight, csize):
    """Up to three wall crossings (t, local point, normal, rim) of the container, unsorted."""
    ts = ti.Vector([INF, INF, INF])
    ns = ti.Matrix.zero(ti.f32, 3, 3)  # rows: normals (world)
    rims = ti.Vector([0, 0, 0])
    if kind == KIND_GLASS:
        ts, ns, rims = _glass_hits(o, d, cpos, crad, cheight)
    elif kind == KIND_BOX:
        ts, ns, rims = _box_hits(o, d, cpos, cyaw, csize)
    return ts, ns, rims


@ti.func
def _glass_hits(o, d, cpos, crad, cheight):
    """The glass's side (two crossings) and base."""
    ts = ti.Vector([INF, INF, INF])
    ns = ti.Matrix.zero(ti.f32, 3, 3)  # rows: normals (world)
    rims = ti.Vector([0, 0, 0])
    ol = o - cpos
    a = d.x * d.x + d.z * d.z
    b = 2.0 * (ol.x * d.x + ol.z * d.z)
    c = ol.x * ol.x + ol.z * ol.z - crad * crad
    disc = b * b - 4.0 * a * c
    if a > 1e-12 and disc > 0.0:
        sq = ti.sqrt(disc)
        for s in ti.static(range(2)):
            t = (-b + (2 * s - 1) * sq) / (2.0 * a)
            y = ol.y + t * d.y
            if t > 0.0 and 0.0 <= y <= cheight:
                q = ol + t * d
                ts[s] = t
                nv = ti.Vector([q.x, 0.0, q.z]) / crad
                for k in ti.static(range(3)):
                    ns[s, k] = nv[k]
                rims[s] = ti.select(y > cheight - RIM, 1, 0)
    if ti.abs(d.y) > 1e-9:
        t = -ol.y / d.y
        q = ol + t * d
        if t > 0.0 and q.x * q.x + q.z * q.z <= crad * crad:
            ts[2] = t
            ns[2, 1] = -1.0
            rims[2] = BASE
    return ts, ns, rims


@ti.func
def _box_hits(o, d, cpos, cyaw, csize):
    """The open box's entry and exit faces, in its yawed frame."""
    ts = ti.Vector([INF, INF, INF])
    ns = ti.Matrix.zero(ti.f32, 3, 3)  # rows: normals (world)
    rims = ti.Vector([0, 0, 0])
    cy = ti.cos(cyaw)
    sy = ti.sin(cyaw)
    rel = o - cpos
    # world = R(yaw) local, R = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    ol = ti.Vector([cy * rel.x - sy * rel.z, rel.y, sy * rel.x + cy * rel.z])
    dl = safe_dir(ti.Vector([cy * d.x - sy * d.z, d.y, sy * d.x + cy * d.z]))
    half = 0.5 * csize
    inv = 1.0 / dl
    ta = (-half - ol) * inv
    tb = (half - ol) * inv
    tn = ti.min(ta, tb)
    tf = ti.max(ta, tb)
    t_in = ti.max(ti.max(tn[0], tn[1]), tn[2])
    t_out = ti.min(ti.min(tf[0], tf[1]), tf[2])
    if t_in < t_out and t_out > 0.0:
        for s in ti.static(range(2)):
            t = t_in
            if ti.static(s == 1):
                t = t_out
            if t > 0.0:
                q = ol + t * dl
                # which face: the axis where q touches the box
                rel_q = ti.abs(q) / half
                ax = 0
                if rel_q[1] >= rel_q[0] and rel_q[1] >= rel_q[2]:
                    ax = 1
                elif rel_q[2] >= rel_q[0] and rel_q[2] >= rel_q[1]:
                    ax = 2
                if not (ax == 1 and q.y > 0.0):  # the box is open at the top
                    nl = ti.Vector([0.0, 0.0, 0.0])
                    for k in ti.static(range(3)):
                        if k == ax:
                            nl[k] = ti.select(q[k] > 0.0, 1.0, -1.0)
                    ts[s] = t
                    ns[s, 0] = cy * nl.x + sy * nl.z
                    ns[s, 1] = nl.y
                    ns[s, 2] = -sy * nl.x + cy * nl.z
                    edge = 0
                    for k in ti.static(range(3)):
                        if k != ax and half[k] - ti.abs(q[k]) < RIM:
                            edge = 1
                    if ax == 1:  # the floor: on the table, like the glass's base
                        edge = BASE
                    rims[s] = edge
    return ts, ns, rims


@ti.func
def composite_container(env: ti.template(), o, d, behind, t_limit, kind, cpos,
                        cyaw, crad, cheight, csize):
    ts, ns, rims = container_hits(o, d, kind, cpos, cyaw, crad, cheight, csize)
    # three compare-and-swaps put the crossings front to back, then each is composited in turn
    order = ti.Vector([0, 1, 2])
    for a, b in ti.static(((0, 1), (1, 2), (0, 1))):
        if ts[order[b]] < ts[order[a]]:
            order[a], order[b] = order[b], order[a]
    acc = ti.Vector([0.0, 0.0, 0.0])
    trans = ti.Vector([1.0, 1.0, 1.0])
    for s in ti.static(range(3)):
        i = order[s]
        if ts[i] < t_limit:
            n = ti.Vector([ns[i, 0], ns[i, 1], ns[i, 2]])
            acc, trans = glass_layer(env, d, o + ts[i] * d, n, rims[i], acc, trans)
    return acc + trans * behind


@ti.kernel
def clear_tiles(tmin: B1, tmax: B1, n: ti.i32,
                everywhere: ti.i32):
    for i in range(n):
        # Tiles hold distances >= 0 as their float bit patterns: for such floats the integer
        # order is the numeric order, so integer atomics (portable, exact) give min and max.
        tmin[i] = ti.bit_cast(ti.select(everywhere, 0.0, INF), ti.i32)
        tmax[i] = ti.bit_cast(ti.select(everywhere, INF, 0.0), ti.i32)


@ti.kernel
def tile_ranges(cells: B1, tmin: B1, tmax: B1, ncells: ti.math.ivec3,
                origin: ti.math.vec3, voxel: ti.f32, w: ti.i32, h: ti.i32, eye: ti.math.vec3,
                fwd: ti.math.vec3, right: ti.math.vec3, up: ti.math.vec3, tan_half: ti.f32) -> ti.i32:
    """Per screen tile, the range of ray distances (m) where the front surface can be.

    The surface lies only in MIXED cells (an EMPTY and a FULL cell cannot touch: they would share
    voxels), so each MIXED cell's bounding sphere is projected onto the tiles it may cover.
    Returns 1 when some cell is too close to the camera to project (caller marks every tile)."""
    tw = (w + TILE - 1) // TILE
    th = (h + TILE - 1) // TILE
    focal = 0.5 * h / tan_half
    rad = 0.5 * ti.sqrt(3.0) * CELL * voxel * 1.001
    near = 0
    for bi, bj, bk in ti.ndrange(ncells[0], ncells[1], ncells[2]):
        if cells[(bi * ncells[1] + bj) * ncells[2] + bk] == MIXED:
            c = origin + (ti.Vector([bi, bj, bk], ti.f32) + 0.5) * (CELL * voxel)
            v = c - eye
            dist = v.norm()
            z = v.dot(fwd)
            if z <= 2.0 * rad:
                near += 1
            else:
                px = (v.dot(right) / (z * tan_half * w / h) + 1.0) * 0.5 * w
                py = (1.0 - v.dot(up) / (z * tan_half)) * 0.5 * h
                # angular radius -> pixels, stretched for off-axis projection, generously rounded
                stretch = (dist + rad) * (dist + rad) / ((z - rad) * (z - rad))
                r = focal * rad / ti.sqrt(dist * dist - rad * rad) * stretch * 1.05 + 1.5
                x0 = ti.max(ti.cast(ti.floor((px - r) / TILE), ti.i32), 0)
                x1 = ti.min(ti.cast(ti.floor((px + r) / TILE), ti.i32), tw - 1)
                y0 = ti.max(ti.cast(ti.floor((py - r) / TILE), ti.i32), 0)
                y1 = ti.min(ti.cast(ti.floor((py + r) / TILE), ti.i32), th - 1)
                for ty in range(y0, y1 + 1):
                    for tx in range(x0, x1 + 1):
                        ti.atomic_min(tmin[ty * tw + tx], ti.bit_cast(dist - rad, ti.i32))
                        ti.atomic_max(tmax[ty * tw + tx], ti.bit_cast(dist + rad, ti.i32))
    return near


@ti.kernel
def bake_background(bg: V2, bg8: U3, env: V3, shadow: S2, fp: F1, w: ti.i32, h: ti.i32):
    """What each pixel sees with no water and no container: the environment, and the table top
    in the studio without any shadow (the trace kernel darkens the shadowed pixels); bg8 holds
    it as the picture's bytes."""
    eye, fwd, right, up = _vec3(fp, FP_EYE), _vec3(fp, FP_FWD), _vec3(fp, FP_RIGHT), _vec3(fp, FP_UP)
    for y, x in ti.ndrange(h, w):
        col = world(env, shadow, fp, 0, eye, camera_ray(x, y, w, h, fwd, right, up, fp[FP_TAN]), 0.0)
        bg[y, x] = col
        for c in ti.static(range(3)):
            bg8[y, x, c] = _byte(col[c])


@ti.func
def _byte(v):
    return ti.cast(ti.min(ti.max(v, 0.0), 1.0) * 255.0 + 0.5, ti.u8)


# Layout of the parameter arrays `trace` reads (one array each instead of ~30 arguments: the
# per-argument cost of a launch from Python is a sizeable part of a 20 ms frame).
FP_EYE, FP_FWD, FP_RIGHT, FP_UP, FP_TAN = 0, 3, 6, 9, 12
FP_ORIGIN, FP_VOXEL, FP_ISO, FP_STEP, FP_ABSORB = 13, 16, 17, 18, 19
FP_CPOS, FP_CYAW, FP_CRAD, FP_CHEIGHT, FP_CSIZE = 22, 25, 26, 27, 28
FP_SIZE = FP_TABLE_END  # 31 .. FP_TABLE_END - 1: the studio's table and shadow map (render.studio)
IP_W, IP_H, IP_FLUID, IP_DIMS, IP_BLOCKS, IP_BISECT, IP_KIND, IP_RECT = 0, 1, 2, 3, 6, 9, 10, 11
IP_SHADOW_N, IP_SHADOW_RECT = 15, 16
IP_SIZE = 20
I1 = ti.types.ndarray(dtype=ti.i32, ndim=1)


@ti.func
def _vec3(fp: ti.template(), i: ti.template()):
    return ti.Vector([fp[i], fp[i + 1], fp[i + 2]])


@ti.func
def _ivec3(ip: ti.template(), i: ti.template()):
    return ti.Vector([ip[i], ip[i + 1], ip[i + 2]])


def _per_row() -> bool:
    """On the CPU the trace kernel runs rows in parallel and pixels in a row serially (no division
    per pixel); on a GPU every pixel is a thread."""
    return backend.backend() == "cpu"


@ti.kernel
def trace(out: U3, bg: V2, bg8: U3, env: V3, shadow: S2, dens: F1, grad: V1, occ: B1, tmin: B1, tmax: B1,
          fp: F1, ip: I1, two_surface: ti.template(), absorbs: ti.template(), container: ti.template()):
    """Every pixel of `out` is written here: on a GPU the kernel sees a device copy of `out`,
    not what the host put there."""
    if ti.static(_per_row()):
        for y in range(ip[IP_H]):
            for x in range(ip[IP_W]):
                _pixel(out, bg, bg8, env, shadow, dens, grad, occ, tmin, tmax, fp, ip, x, y, two_surface,
                       absorbs, container)
    else:
        for y, x in ti.ndrange(ip[IP_H], ip[IP_W]):
            _pixel(out, bg, bg8, env, shadow, dens, grad, occ, tmin, tmax, fp, ip, x, y, two_surface,
                   absorbs, container)


@ti.func
def _pixel(out: ti.template(), bg: ti.template(), bg8: ti.template(), env: ti.template(),
           shadow: ti.template(), dens: ti.template(), grad: ti.template(), occ: ti.template(),
           tmin: ti.template(), tmax: ti.template(), fp: ti.template(), ip: ti.template(), x, y,
           two_surface: ti.template(), absorbs: ti.template(), container: ti.template()):
    """Only pixels inside rect (x0, y0, x1, y1) can show fluid or container, only those inside
    srect the shadow; the others take the baked background's bytes."""
    rect = ti.Vector([ip[IP_RECT + k] for k in ti.static(range(4))])
    srect = ti.Vector([ip[IP_SHADOW_RECT + k] for k in ti.static(range(4))])
    n_shadow = ip[IP_SHADOW_N]
    traced = rect[0] <= x < rect[2] and rect[1] <= y < rect[3]
    shaded = n_shadow > 0 and srect[0] <= x < srect[2] and srect[1] <= y < srect[3]
    if traced or shaded:
        w, h, kind = ip[IP_W], ip[IP_H], ip[IP_KIND]
        eye, table_y = _vec3(fp, FP_EYE), fp[FP_TABLE_Y]
        col = bg[y, x]
        d = safe_dir(camera_ray(x, y, w, h, _vec3(fp, FP_FWD), _vec3(fp, FP_RIGHT), _vec3(fp, FP_UP),
                                fp[FP_TAN]))
        t_table = INF  # metres: the table top hides whatever lies below it
        if fp[FP_TABLE_ON] > 0.5 and d.y < 0.0 and eye.y > table_y:
            t_table = (table_y - eye.y) / d.y
            if shaded:  # the baked table, shadowed
                col = col * shadow_at(shadow, fp, n_shadow, eye + t_table * d)
        if traced:
            t_water = INF  # metres
            if ip[IP_FLUID]:
                tile = (y // TILE) * ((w + TILE - 1) // TILE) + x // TILE
                t_water, col = _water(env, shadow, fp, n_shadow, dens, grad, occ, tmin[tile], tmax[tile],
                                      eye, d, t_table, col, _ivec3(ip, IP_DIMS), _ivec3(ip, IP_BLOCKS),
                                      fp[FP_ISO], fp[FP_STEP], ip[IP_BISECT], _vec3(fp, FP_ORIGIN),
                                      fp[FP_VOXEL], _vec3(fp, FP_ABSORB), kind, two_surface, absorbs)
            if ti.static(container):
                if kind != KIND_NONE:
                    t_limit = ti.min(t_water, t_table * 1.0001)  # a base on the table still shows
                    col = composite_container(env, eye, d, col, t_limit, kind, _vec3(fp, FP_CPOS),
                                              fp[FP_CYAW], fp[FP_CRAD], fp[FP_CHEIGHT], _vec3(fp, FP_CSIZE))
        for c in ti.static(range(3)):
            out[y, x, c] = _byte(col[c])
    else:
        for c in ti.static(range(3)):
            out[y, x, c] = bg8[y, x, c]


@ti.func
def _water(env: ti.template(), shadow: ti.template(), fp: ti.template(), n_shadow, dens: ti.template(),
           grad: ti.template(), occ: ti.template(), tile_min, tile_max, eye, d, t_table, col, dims, blocks,
           iso, step, nbisect, origin, voxel, absorption, kind, two_surface: ti.template(),
           absorbs: ti.template()):
    """(distance to the water's front surface in m or INF, the colour there or `col`)."""
    t_water = INF
    ov = (eye - origin) / voxel
    hi = ti.Vector([dims[0] - 1.0, dims[1] - 1.0, dims[2] - 1.0])
    t0, t1 = box_span(ov, d, hi)
    t0 = ti.max(t0, ti.bit_cast(tile_min, ti.f32) / voxel)
    t1 = ti.min(t1, ti.min(ti.bit_cast(tile_max, ti.f32), t_table) / voxel)
    if t0 < t1:
        found, th = march(dens, occ, ov, d, t0, t1, dims, blocks, iso, step, nbisect, False)
        if found:
            t_water = th * voxel
            col = shade_water(env, shadow, fp, n_shadow, dens, grad, occ, ov, d, th, dims, blocks,
                              iso, step, nbisect, origin, voxel, absorption, kind, two_surface, absorbs)
    return t_water, col


@ti.kernel
def probe(res: F1, x: ti.i32, y: ti.i32, dens: F1, grad: V1, occ: B1, w: ti.i32, h: ti.i32,
          eye: ti.math.vec3, fwd: ti.math.vec3, right: ti.math.vec3, up: ti.math.vec3, tan_half: ti.f32,
          origin: ti.math.vec3, voxel: ti.f32, dims: ti.math.ivec3, blocks: ti.math.ivec3, iso: ti.f32,
          step: ti.f32, nbisect: ti.i32):
    """Front-surface hit of pixel (x, y): res = [found, point (m, 3), normal facing the camera (3)]."""
    for _ in range(1):
        d = safe_dir(camera_ray(x, y, w, h, fwd, right, up, tan_half))
        ov = (eye - origin) / voxel
        hi = ti.Vector([dims[0] - 1.0, dims[1] - 1.0, dims[2] - 1.0])
        t0, t1 = box_span(ov, d, hi)
        res[0] = 0.0
        if t0 < t1:
            found, th = march(dens, occ, ov, d, t0, t1, dims, blocks, iso, step, nbisect, False)
            if found:
                p = ov + th * d
                n = surface_normal(grad, p, dims, d)
                q = origin + p * voxel
                res[0] = 1.0
                for k in ti.static(range(3)):
                    res[1 + k] = q[k]
                    res[4 + k] = n[k]
