"""What a ray sees once it has left the water and the glass: the environment map, and in the
studio set a checkered table top with the contact shadow of the water and the container.

The table is a plane intersected per ray (not painted into the map at infinity) so that it has
parallax and the refracted rays through the water land on the right squares. The checker is box
filtered over the pixel's footprint so it does not shimmer in the distance, and it fades into
the backdrop's colour towards the horizon, like a studio sweep.

Parameters come from the tracer's float array `fp` (indices below) and the shadow map, a small
(n, n) grid over the table of the fraction of light that reaches it.
"""

import taichi as ti

INF = 1e30
# Indices into the tracer's float parameter array (the tracer's own ones come first).
FP_TABLE_ON, FP_TABLE_Y, FP_TILE, FP_PIX, FP_SHADOW_X, FP_SHADOW_Z, FP_SHADOW_INV = 31, 32, 33, 34, 35, 36, 37
FP_TABLE_END = 38
TABLE_LIGHT = (0.86, 0.84, 0.80)
TABLE_DARK = (0.44, 0.47, 0.52)
POOL = 0.45  # m: radius of the pool of light on the table around the set's centre
FOG_NEAR, FOG_FAR = 0.5, 1.9  # m from the centre: the table fades into the backdrop


@ti.func
def env_lookup(env: ti.template(), d):
    """Bilinear sample of the cube map env (6, n, n) in direction d (OpenGL face orientation)."""
    n = env.shape[1]
    ax, ay, az = ti.abs(d.x), ti.abs(d.y), ti.abs(d.z)
    face = 0
    sc, tc, ma = 0.0, 0.0, 1.0
    if ax >= ay and ax >= az:
        ma = ax
        tc = -d.y
        if d.x > 0.0:
            face, sc = 0, -d.z
        else:
            face, sc = 1, d.z
    elif ay >= az:
        ma = ay
        sc = d.x
        if d.y > 0.0:
            face, tc = 2, d.z
        else:
            face, tc = 3, -d.z
    else:
        ma = az
        tc = -d.y
        if d.z > 0.0:
            face, sc = 4, d.x
        else:
            face, sc = 5, -d.x
    inv = 0.5 / ti.max(ma, 1e-12)
    x = ti.min(ti.max((sc * inv + 0.5) * n - 0.5, 0.0), n - 1.0001)
    y = ti.min(ti.max((tc * inv + 0.5) * n - 0.5, 0.0), n - 1.0001)
    ix = ti.cast(x, ti.i32)
    iy = ti.cast(y, ti.i32)
    fx = x - ix
    fy = y - iy
    top = env[face, iy, ix] * (1.0 - fx) + env[face, iy, ix + 1] * fx
    bot = env[face, iy + 1, ix] * (1.0 - fx) + env[face, iy + 1, ix + 1] * fx
    return top * (1.0 - fy) + bot * fy


@ti.func
def _square_wave_mean(x, w):
    """Mean over [x - w/2, x + w/2] of a square wave of period 2 that is +1 on [0, 1), -1 on [1, 2)."""
    a = x - 0.5 * w
    b = x + 0.5 * w
    # integral of the square wave from 0: a triangle wave
    ia = 1.0 - ti.abs(a - 2.0 * ti.floor(0.5 * a) - 1.0)
    ib = 1.0 - ti.abs(b - 2.0 * ti.floor(0.5 * b) - 1.0)
    return (ib - ia) / w


@ti.func
def checker(u, v, w):
    """Box-filtered checker in [0, 1] at (u, v) tile units, filter width w tile units."""
    w = ti.max(w, 1e-3)
    return 0.5 + 0.5 * _square_wave_mean(u, w) * _square_wave_mean(v, w)


@ti.func
def shadow_at(shadow: ti.template(), fp: ti.template(), n, q):
    """Light reaching the table at point q (1 = unshadowed); bilinear in the shadow map."""
    lit = 1.0
    if n > 0:
        inv = fp[FP_SHADOW_INV]
        x = (q.x - fp[FP_SHADOW_X]) * inv - 0.5
        z = (q.z - fp[FP_SHADOW_Z]) * inv - 0.5
        if -0.5 < x < n - 0.5 and -0.5 < z < n - 0.5:
            x = ti.min(ti.max(x, 0.0), n - 1.0001)
            z = ti.min(ti.max(z, 0.0), n - 1.0001)
            ix = ti.cast(x, ti.i32)
            iz = ti.cast(z, ti.i32)
            fx = x - ix
            fz = z - iz
            a = shadow[iz, ix] * (1.0 - fx) + shadow[iz, ix + 1] * fx
            b = shadow[iz + 1, ix] * (1.0 - fx) + shadow[iz + 1, ix + 1] * fx
            lit = a * (1.0 - fz) + b * fz
    return lit


@ti.func
def table_colour(env: ti.template(), fp: ti.template(), q, d, dist):
    """The table top at q seen along d from `dist` metres away (for the checker's filter)."""
    tile = fp[FP_TILE]
    w = dist * fp[FP_PIX] / (tile * ti.max(-d.y, 0.12))
    c = checker(q.x / tile, q.z / tile, w)
    col = ti.Vector(TABLE_DARK) + (ti.Vector(TABLE_LIGHT) - ti.Vector(TABLE_DARK)) * c
    r2 = q.x * q.x + q.z * q.z
    col = col * (0.72 + 0.36 * ti.exp(-r2 / (POOL * POOL)))
    r = ti.sqrt(r2)
    fog = ti.min(ti.max((r - FOG_NEAR) / (FOG_FAR - FOG_NEAR), 0.0), 1.0)
    if fog > 0.0:
        flat = ti.Vector([d.x, 0.02, d.z]).normalized()  # just above the horizon in this direction
        col = col + (env_lookup(env, flat) - col) * (fog * fog * (3.0 - 2.0 * fog))
    return col


@ti.func
def world(env: ti.template(), shadow: ti.template(), fp: ti.template(), n_shadow, p, d, travelled):
    """Colour seen from point p (m) along unit direction d; `travelled` is the path length (m)
    from the eye to p, which sets the checker's filter width. A point below the table top that
    looks down (the water's underside where it rests on the table) sees the table right there."""
    col = ti.Vector([0.0, 0.0, 0.0])
    hit = 0
    if fp[FP_TABLE_ON] > 0.5 and d.y < -1e-6:
        hit = 1
    if hit:
        t = ti.max((fp[FP_TABLE_Y] - p.y) / d.y, 0.0)
        q = p + t * d
        q.y = fp[FP_TABLE_Y]
        col = table_colour(env, fp, q, d, travelled + t) * shadow_at(shadow, fp, n_shadow, q)
    else:
        col = env_lookup(env, d)
    return col
