"""The container's share of each particle's kernel, tabulated once per scene (numpy).

For a particle at p the solid (everything that is not the container's inside) takes the place of
missing neighbours: wall particles that continue the particle's own resting lattice (spacing s,
volume m / rho0 each) through the solid, each counted by the part of its lattice cell that lies
in the solid and placed at the centroid of that part. A particle nearer the wall than half a
spacing thus meets its wall particles nearer too, and is pushed back harder (with the particles at
the cell centres the gradient share stopped growing below half a spacing, and a first layer crept
onto the floor with no pressure to show for it; DFSPH keeps the cell centres, see sim/walls.py).
Three sums over them describe the wall:
    S(p)  = sum_b (m / rho0) W_poly6(p - x_b)                 density share
    G(p)  = sum_b (m / rho0) grad W_spiky(p - x_b)            colour and pressure gradient share
    M(p)  = sum_b (m / rho0) (x_b - p) (x) grad W_spiky(p - x_b)  first moment, for the wall
            pressure extrapolated from the particle (Adami, Hu & Adams 2012, "A generalized wall
            boundary condition for smoothed particle hydrodynamics", J. Comput. Phys. 231)
with the same lattice-corrected spiky gradient as the fluid (sim/kernels.py). A resting lattice
then has exactly the rest density and carries a linear pressure exactly in every layer, edge
and corner (a continuum integral, even scaled to the first layer, is 0.3-1.7 % off in the second
layer, at edges and in corners: at a hydrostatic column's stiffness, 1 % compression, that set
the column boiling); no lattice cell straddles a plane wall there, so the centroids change
nothing at rest (at the glass's curved side resting cells do straddle it: its first layer's share
moves by 0.4 % of the density in the glass scene). Cell fractions and centroids are exact for
planes, to first order for the glass's curved side.

Tables, in the container's frame (u, v, w in units of h, clamped to [0, 1]):
    box:   particle at (u, v, w) h from the corner of three walls (the inside is x, y, z > 0); a
           particle near the opposite walls is mirrored onto it; covers faces, edges and corners.
    glass: particle at (R - u h, v h, 0) (side wall at radius R, floor at y = 0); axes are
           (radial, up, tangential).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sim.kernels import Coefficients, lattice_density_sum, lattice_gradient_factor, poly6_np

VALUES = 13  # S, G (3), M (3 x 3, row-major: M[k, l] = sum (x_b - p)_k dW/dx_l)


def table_points(h: float, spacing: float) -> int:
    """Samples per axis over [0, h]: steps of an eighth of a spacing (at most), so that a resting
    lattice's layers, half a spacing apart, fall on samples and the interpolation is exact there."""
    return 1 + 8 * max(1, math.ceil(h / spacing - 1e-9))


def _lattice_sums(points: np.ndarray, solid_part, h: float, spacing: float) -> np.ndarray:
    """S, G, M for each point over the wall particles of its own lattice; solid_part(x (K, 3),
    cell) -> fraction (K,) in [0, 1] of each lattice cell (edge `cell`, centre x) inside the
    solid, and the centroid (K, 3) of that part, where its wall particle sits."""
    k = int(math.ceil(h / spacing)) + 1
    ax = np.arange(-k, k + 1) * spacing
    off = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), -1).reshape(-1, 3)  # cell centre - p
    off = off[np.linalg.norm(off, axis=1) < h + spacing]
    vol = 1.0 / lattice_density_sum(spacing, h)  # m / rho0 of the particle mass
    c = Coefficients(h).spiky_grad / lattice_gradient_factor(spacing, h)
    out = np.zeros((len(points), VALUES))
    for a in range(0, len(points), 256):
        pts = points[a:a + 256]
        frac, at = solid_part((pts[:, None, :] + off[None]).reshape(-1, 3), spacing)
        d = at.reshape(len(pts), len(off), 3) - pts[:, None, :]  # x_b - p
        f = frac.reshape(len(pts), len(off)) * vol
        r = np.linalg.norm(d, axis=2)
        gm = np.where((r > 0) & (r < h), c * np.clip(h - r, 0.0, None) ** 2 / np.where(r > 0, r, 1.0), 0.0)
        g = -gm[..., None] * d  # grad W(p - x_b)
        out[a:a + 256, 0] = (f * poly6_np(r, h)).sum(1)
        out[a:a + 256, 1:4] = (f[..., None] * g).sum(1)
        mom = d[..., :, None] * g[..., None, :]
        out[a:a + 256, 4:] = (f[..., None, None] * mom).sum(1).reshape(len(pts), 9)
    return out


def _fluid_interval(c: np.ndarray, d: float, wall: float = 0.0, inside: float = 1.0):
    """Length and midpoint of the fluid part of the cell interval [c - d/2, c + d/2] along one
    axis, the fluid lying on the `inside` side (+1 or -1) of `wall`."""
    lo = c - 0.5 * d
    hi = c + 0.5 * d
    if inside > 0:
        flo, fhi = np.maximum(lo, wall), hi
    else:
        flo, fhi = lo, np.minimum(hi, wall)
    length = np.clip(fhi - flo, 0.0, d)
    return length, np.where(length > 0, 0.5 * (flo + fhi), c)


def _solid_of_box(centre: np.ndarray, fluid_len: np.ndarray, fluid_mid: np.ndarray, d: float,
                  centroids: bool = True):
    """Fraction and centroid of the solid part of cubes (edge d) whose fluid part is the box with
    the given edge lengths and midpoint (K, 3): the cell minus its fluid box (with `centroids`
    False, the cell's centre)."""
    v_fluid = np.prod(fluid_len / d, axis=1)
    frac = 1.0 - v_fluid
    safe = np.where(frac > 1e-12, frac, 1.0)
    at = (centre - v_fluid[:, None] * fluid_mid) / safe[:, None]
    at = np.where((frac[:, None] > 1e-12) & centroids, at, centre)
    return np.where(frac > 1e-12, frac, 0.0), at


@functools.lru_cache(maxsize=8)
def box_table(h: float, spacing: float, centroids: bool = True) -> np.ndarray:
    """(n, n, n, VALUES) for the corner of three walls (planes x = 0, y = 0, z = 0); wall
    particles at the centroids of the cells' solid parts, or with `centroids` False at the cells'
    centres."""
    n = table_points(h, spacing)
    u = np.linspace(0.0, 1.0, n) * h
    pts = np.stack(np.meshgrid(u, u, u, indexing="ij"), -1).reshape(-1, 3)

    def solid(x, d):
        length, mid = _fluid_interval(x, d)
        return _solid_of_box(x, length, mid, d, centroids)

    return _lattice_sums(pts, solid, h, spacing).reshape(n, n, n, VALUES).astype(np.float32)


@functools.lru_cache(maxsize=8)
def glass_table(radius: float, h: float, spacing: float, centroids: bool = True) -> np.ndarray:
    """(n, n, 1, VALUES) for the glass's side wall (radius R) and floor, at (R - u h, v h, 0);
    `centroids` as for box_table."""
    n = table_points(h, spacing)
    u = np.linspace(0.0, 1.0, n) * h
    uu, vv = np.meshgrid(u, u, indexing="ij")
    pts = np.stack([radius - uu.ravel(), vv.ravel(), np.zeros(uu.size)], 1)

    def solid(x, d):
        # radial and vertical axes cut like planes through the cell centre (first order in the
        # curvature); the tangential axis is all fluid
        rxz = np.hypot(x[:, 0], x[:, 2])
        er = np.stack([x[:, 0], x[:, 2]], 1) / np.where(rxz > 0, rxz, 1.0)[:, None]
        lr, mr = _fluid_interval(rxz, d, radius, -1.0)
        ly, my = _fluid_interval(x[:, 1], d)
        length = np.stack([lr, ly, np.full_like(lr, d)], 1)
        local = np.stack([rxz, x[:, 1], np.zeros_like(rxz)], 1)
        mid = np.stack([mr, my, np.zeros_like(mr)], 1)
        frac, at = _solid_of_box(local, length, mid, d, centroids)
        return frac, np.stack([er[:, 0] * at[:, 0], at[:, 1], er[:, 1] * at[:, 0]], 1)

    return _lattice_sums(pts, solid, h, spacing).reshape(n, n, 1, VALUES).astype(np.float32)
