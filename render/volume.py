"""The fluid's density volume (paper section 4.1), rebuilt every frame.

Each particle adds the same precomputed stamp around its position: its weight goes to the 8
voxels around it (fixed-point integers, so the sum is the same whatever order threads add in),
then a separable Gaussian spreads it. The grid covers only the fluid's bounds plus the stamp's
reach. A coarse grid of BLOCK^3-voxel blocks marks each block empty, mixed or full (its voxels all
below / both sides of / all above the iso level) for the ray caster to skip; a finer grid of
CELL^3-voxel cells, classified the same way, bounds where the surface can be on the screen.

All grids are flat arrays, x slowest: index = (i * ny + j) * nz + k.
"""


import math
from dataclasses import dataclass

import numpy as np
import taichi as ti

BLOCK = 4  # voxels per side of the blocks the ray march skips
CELL = 2  # voxels per side of the finer cells projected onto the screen tiles
EMPTY, MIXED, FULL = 0, 1, 2
FIXED_ONE = 32  # fixed-point unit of one particle's weight per axis (32^3 per particle in all)
MAX_RADIUS = 64  # largest blur radius, in voxels

# Array types of the kernels' arguments (ndarrays: the kernels compile once, whatever the sizes).
F1 = ti.types.ndarray(dtype=ti.f32, ndim=1)
I1 = ti.types.ndarray(dtype=ti.i32, ndim=1)
B1 = ti.types.ndarray(dtype=ti.i32, ndim=1)  # block classes
V1 = ti.types.ndarray(dtype=ti.math.vec3, ndim=1)


@dataclass
class GridPlan:
    """Where this frame's grid lies and how the stamp looks on it."""

    origin: np.ndarray  # (3,) float32, m: centre of voxel (0, 0, 0)
    voxel: float  # m
    dims: tuple[int, int, int]
    blocks: tuple[int, int, int]
    cells: tuple[int, int, int]
    radius: int  # blur radius, voxels
    weights: np.ndarray  # (2 * radius + 1,) float32, sums to 1
    scale: float  # turns blurred fixed-point counts into density (interior ~ 1)


def plan_grid(lo: np.ndarray, hi: np.ndarray, spacing: float, voxel_frac: float, sigma_frac: float,
              max_grid: int) -> GridPlan:
    """Grid for particles within [lo, hi]; voxels grow when the fluid would need more than max_grid."""
    sigma = sigma_frac * spacing
    voxel = voxel_frac * spacing
    extent = float(np.max(hi - lo))
    for _ in range(8):
        radius = min(MAX_RADIUS, max(1, math.ceil(3.0 * sigma / voxel)))
        margin = radius + 2  # stamp reach, the 8-voxel spread and one more for the gradient
        need = math.ceil(extent / voxel) + 1 + 2 * margin
        if need <= max_grid:
            break
        voxel = extent / max(1, max_grid - 1 - 2 * margin) * 1.02
    margin = radius + 2
    dims = tuple(int(min(max_grid, math.ceil(float(e) / voxel) + 1 + 2 * margin)) for e in (hi - lo))
    origin = (lo - margin * voxel).astype(np.float32)
    k = np.arange(-radius, radius + 1, dtype=np.float64)
    w = np.exp(-0.5 * (k * voxel / sigma) ** 2)
    w /= w.sum()
    per_voxel = FIXED_ONE ** 3 * (voxel / spacing) ** 3  # fixed-point weight of fluid at rest per voxel
    blocks = tuple(-(-d // BLOCK) for d in dims)
    cells = tuple(-(-d // CELL) for d in dims)
    return GridPlan(origin, float(voxel), dims, blocks, cells, radius, w.astype(np.float32), 1.0 / per_voxel)


@ti.func
def vidx(i, j, k, dims):
    return (i * dims[1] + j) * dims[2] + k


@ti.func
def sample(dens: ti.template(), p, dims):
    """Trilinear sample of a scalar or vector volume at voxel coordinates p."""
    hi = ti.Vector([dims[0] - 1.0001, dims[1] - 1.0001, dims[2] - 1.0001])
    q = ti.min(ti.max(p, 0.0), hi)
    i = ti.cast(q, ti.i32)
    f = q - i
    sz = dims[2]
    sy = dims[1] * dims[2]
    b = vidx(i[0], i[1], i[2], dims)
    c00 = dens[b] * (1.0 - f[2]) + dens[b + 1] * f[2]
    c01 = dens[b + sz] * (1.0 - f[2]) + dens[b + sz + 1] * f[2]
    c10 = dens[b + sy] * (1.0 - f[2]) + dens[b + sy + 1] * f[2]
    c11 = dens[b + sy + sz] * (1.0 - f[2]) + dens[b + sy + sz + 1] * f[2]
    c0 = c00 * (1.0 - f[1]) + c01 * f[1]
    c1 = c10 * (1.0 - f[1]) + c11 * f[1]
    return c0 * (1.0 - f[0]) + c1 * f[0]


@ti.kernel
def clear_counts(counts: I1, total: ti.i32):
    for i in range(total):
        counts[i] = 0


@ti.kernel
def splat(pos: ti.types.ndarray(dtype=ti.f32, ndim=2), n: ti.i32, counts: I1,
          origin: ti.math.vec3, inv_voxel: ti.f32, dims: ti.math.ivec3):
    for p in range(n):
        q = (ti.Vector([pos[p, 0], pos[p, 1], pos[p, 2]]) - origin) * inv_voxel
        base = ti.cast(ti.floor(q), ti.i32)
        f = q - base
        # Integer weights per axis that sum exactly to FIXED_ONE.
        w1 = ti.cast(f * FIXED_ONE + 0.5, ti.i32)
        w0 = FIXED_ONE - w1
        for c in range(8):
            o = ti.Vector([(c >> 2) & 1, (c >> 1) & 1, c & 1])
            wx = ti.select(o[0] == 0, w0[0], w1[0])
            wy = ti.select(o[1] == 0, w0[1], w1[1])
            wz = ti.select(o[2] == 0, w0[2], w1[2])
            v = base + o
            if 0 <= v[0] < dims[0] and 0 <= v[1] < dims[1] and 0 <= v[2] < dims[2]:
                ti.atomic_add(counts[vidx(v[0], v[1], v[2], dims)], wx * wy * wz)


@ti.kernel
def blur(src: ti.types.ndarray(ndim=1), dst: F1, weights: F1,
         radius: ti.i32,
         dims: ti.math.ivec3, axis: ti.template(), scale: ti.f32):
    """One pass of the separable stamp along `axis`; samples outside the grid count as 0.

    The parallel loop runs over (i, j) rows and the contiguous k axis is an inner serial loop,
    which keeps index arithmetic out of the inner loop and lets it vectorise."""
    stride = 1
    if ti.static(axis == 0):
        stride = dims[1] * dims[2]
    elif ti.static(axis == 1):
        stride = dims[2]
    for ij in range(dims[0] * dims[1]):
        i = ij // dims[1]
        j = ij - i * dims[1]
        row = ij * dims[2]
        for k in range(dims[2]):
            c = k
            if ti.static(axis == 0):
                c = i
            elif ti.static(axis == 1):
                c = j
            lo = ti.max(-radius, -c)
            hi = ti.min(radius, dims[axis] - 1 - c)
            acc = 0.0
            for r in range(lo, hi + 1):
                acc += weights[r + radius] * ti.cast(src[row + k + r * stride], ti.f32)
            dst[row + k] = acc * scale


@ti.kernel
def gradient(dens: F1, grad: V1,
             dims: ti.math.ivec3):
    """Central differences (one-sided at the border), per voxel."""
    sx = dims[1] * dims[2]
    sy = dims[2]
    for ij in range(dims[0] * dims[1]):
        i = ij // dims[1]
        j = ij - i * dims[1]
        row = ij * dims[2]
        xm = ti.select(i > 0, sx, 0)
        xp = ti.select(i < dims[0] - 1, sx, 0)
        ym = ti.select(j > 0, sy, 0)
        yp = ti.select(j < dims[1] - 1, sy, 0)
        gx = 1.0 / ti.cast(ti.max((xm + xp) // sx, 1), ti.f32)
        gy = 1.0 / ti.cast(ti.max((ym + yp) // sy, 1), ti.f32)
        for k in range(dims[2]):
            c = row + k
            zm = ti.select(k > 0, 1, 0)
            zp = ti.select(k < dims[2] - 1, 1, 0)
            gz = 1.0 / ti.cast(ti.max(zm + zp, 1), ti.f32)
            grad[c] = ti.Vector([(dens[c + xp] - dens[c - xm]) * gx, (dens[c + yp] - dens[c - ym]) * gy,
                                 (dens[c + zp] - dens[c - zm]) * gz])


@ti.kernel
def classify_blocks(dens: F1, occ: B1, dims: ti.math.ivec3, blocks: ti.math.ivec3, iso: ti.f32,
                    size: ti.template()):
    """A block spans voxels size*b .. size*b + size (inclusive), which bounds the trilinear
    field anywhere inside it, so skipping an EMPTY or FULL block never misses a surface."""
    for bi, bj, bk in ti.ndrange(blocks[0], blocks[1], blocks[2]):
        lo = 1e30
        hi = -1e30
        k0 = bk * size
        k1 = ti.min(k0 + size, dims[2] - 1)
        for a in range(size + 1):
            i = ti.min(bi * size + a, dims[0] - 1)
            for b in range(size + 1):
                j = ti.min(bj * size + b, dims[1] - 1)
                row = (i * dims[1] + j) * dims[2]
                for k in range(k0, k1 + 1):
                    v = dens[row + k]
                    lo = ti.min(lo, v)
                    hi = ti.max(hi, v)
        s = MIXED
        if hi < iso:
            s = EMPTY
        elif lo >= iso:
            s = FULL
        occ[(bi * blocks[1] + bj) * blocks[2] + bk] = s


@ti.kernel
def blocks_from_cells(cells: B1, occ: B1, ncells: ti.math.ivec3, blocks: ti.math.ivec3):
    """Block classes from the 2x2x2 cells each block is made of (BLOCK = 2 CELL): a block spans
    exactly its cells' voxels, so it is EMPTY (FULL) when all its cells are."""
    ti.static_assert(BLOCK == 2 * CELL)
    for bi, bj, bk in ti.ndrange(blocks[0], blocks[1], blocks[2]):
        n_empty = 0
        n_full = 0
        for a, b, c in ti.static(ti.ndrange(2, 2, 2)):
            i = ti.min(2 * bi + a, ncells[0] - 1)
            j = ti.min(2 * bj + b, ncells[1] - 1)
            k = ti.min(2 * bk + c, ncells[2] - 1)
            s = cells[(i * ncells[1] + j) * ncells[2] + k]
            n_empty += ti.select(s == EMPTY, 1, 0)
            n_full += ti.select(s == FULL, 1, 0)
        s = MIXED
        if n_empty == 8:
            s = EMPTY
        elif n_full == 8:
            s = FULL
        occ[(bi * blocks[1] + bj) * blocks[2] + bk] = s
