"""The container's share of each particle's kernel, tabulated once per scene (numpy).

For a particle at p the solid (everything that is not the container's inside) takes the place of
missing neighbours. Three integrals over the solid part of the support sphere, a continuum of
mirror "wall particles" at the rest density, describe it:
    S(p)  = int W_poly6(p - x') dV'                   density share (volume fraction)
    G(p)  = int grad W_spiky(p - x') dV'              colour and pressure gradient share
    M(p)  = int (x' - p) (x) grad W_spiky(p - x') dV' first moment, for the wall pressure
            extrapolated from the particle (Adami, Hu & Adams 2012, "A generalized wall boundary
            condition for smoothed particle hydrodynamics", J. Comput. Phys. 231)
The fluid side is a lattice sum, corrected to be exact on a resting lattice (sim/kernels.py,
lattice_gradient_factor); the continuum integral differs from the lattice's own mirror sum by a
few to 20 %. So G and M are scaled to the mirror lattice's sums at the first layer (half a spacing
from a plane wall), as the density share is: `lattice_scales` gives the factors for G, for M's
component along a wall's normal and for the components along the wall. Each voxel of the
integration grid counts by the fraction of it inside the solid: exact per axis for planes, to
first order for the glass's curved side.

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

from sim.kernels import Coefficients

VALUES = 13  # S, G (3), M (3 x 3, row-major: M[k, l] = int (x' - p)_k dW/dx_l)
VOXELS = 32  # per axis across the support sphere (S within 1 % of the closed form)


def _offsets(h: float, voxels: int) -> tuple[np.ndarray, float]:
    d = 2.0 * h / voxels
    ax = -h + (np.arange(voxels) + 0.5) * d
    o = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), -1).reshape(-1, 3)
    return o[np.linalg.norm(o, axis=1) < h + 0.5 * d], d


def _integrate(points: np.ndarray, solid_fraction, h: float, voxels: int = VOXELS) -> np.ndarray:
    """The three integrals for each point; solid_fraction(x (K, 3), voxel) -> (K,) in [0, 1]."""
    co = Coefficients(h)
    off, d = _offsets(h, voxels)
    r = np.linalg.norm(off, axis=1)
    inside = r < h
    w = np.where(inside, co.poly6 * np.clip(h * h - r * r, 0.0, None) ** 3, 0.0)
    # grad W(p - x') with p - x' = -off
    g = np.where((inside & (r > 1e-12))[:, None],
                 (co.spiky_grad * (h - r) ** 2 / np.where(r > 0, r, 1.0))[:, None] * -off, 0.0)
    mom = off[:, :, None] * g[:, None, :]  # (x' - p)_k grad_l W
    dv = d**3
    out = np.zeros((len(points), VALUES))
    for a in range(0, len(points), 64):
        pts = points[a:a + 64]
        f = solid_fraction((pts[:, None, :] + off[None]).reshape(-1, 3), d).reshape(len(pts), -1) * dv
        out[a:a + 64, 0] = f @ w
        out[a:a + 64, 1:4] = f @ g
        out[a:a + 64, 4:] = f @ mom.reshape(len(off), 9)
    return out


def _plane_fluid(s: np.ndarray, d: float) -> np.ndarray:
    """Fraction of a voxel (edge d) on the fluid side of a plane at signed distance s."""
    return np.clip(0.5 + s / d, 0.0, 1.0)


def _mirror_lattice_sums(spacing: float, h: float) -> tuple[float, float, float]:
    """G along the normal, M normal-normal and M along the wall, of the mirror lattice of a
    particle half a spacing above a plane wall (volumes m / rho0, corrected spiky gradient)."""
    from sim.kernels import lattice_density_sum, lattice_gradient_factor

    k = int(math.ceil(h / spacing))
    ax = np.arange(-k, k + 1) * spacing
    ay = -np.arange(1, k + 2) * spacing  # the layers below the particle's own: all wall
    off = np.stack(np.meshgrid(ax, ay, ax, indexing="ij"), -1).reshape(-1, 3)  # x_b - x_i
    r = np.linalg.norm(off, axis=1)
    c = Coefficients(h).spiky_grad / lattice_gradient_factor(spacing, h)
    g = np.where(r < h, c * (h - r) ** 2 / np.where(r > 0, r, 1.0), 0.0)[:, None] * -off
    vol = 1.0 / lattice_density_sum(spacing, h)
    return (float(vol * g[:, 1].sum()), float(vol * (off[:, 1] * g[:, 1]).sum()),
            float(vol * (off[:, 0] * g[:, 0]).sum()))


@functools.lru_cache(maxsize=8)
def lattice_scales(spacing: float, h: float) -> tuple[float, float, float]:
    """Factors that bring the plane wall's integrals to its mirror lattice's sums at the first
    layer: (G, M along the normal, M along the wall)."""
    g, m_nn, m_tt = _mirror_lattice_sums(spacing, h)
    t = _integrate(np.array([[0.0, 0.5 * spacing, 0.0]]), lambda x, d: 1.0 - _plane_fluid(x[:, 1], d), h)[0]
    return g / t[2], m_nn / t[8], m_tt / t[4]


def _rescale(t: np.ndarray, plane_nn: list, spacing: float, h: float) -> np.ndarray:
    """Apply lattice_scales to a table; plane_nn[a] is M's normal-normal part of the single wall
    along axis a (or None), the rest of M's diagonal counts as along-the-wall."""
    g, m_nn, m_tt = lattice_scales(spacing, h)
    out = t.copy()
    out[..., 1:4] *= g
    m = out[..., 4:].reshape(t.shape[:-1] + (3, 3))
    for a in range(3):
        nn = plane_nn[a] if plane_nn[a] is not None else 0.0
        m[..., a, a] = m_nn * nn + m_tt * (t[..., 4 + 4 * a] - nn)
    out[..., 4:] = m.reshape(t.shape[:-1] + (9,))
    return out


@functools.lru_cache(maxsize=8)
def box_table(h: float, spacing: float, n: int = 11) -> np.ndarray:
    """(n, n, n, VALUES) for the corner of three walls (planes x = 0, y = 0, z = 0)."""
    u = np.linspace(0.0, 1.0, n) * h
    pts = np.stack(np.meshgrid(u, u, u, indexing="ij"), -1).reshape(-1, 3)

    def solid(x, d):
        return 1.0 - _plane_fluid(x[:, 0], d) * _plane_fluid(x[:, 1], d) * _plane_fluid(x[:, 2], d)

    t = _integrate(pts, solid, h).reshape(n, n, n, VALUES)
    # the single wall's normal-normal moment along each axis: the table's value far from the others
    plane = t[:, -1, -1, 8]  # wall y = 0 seen at (1, u, 1) equals wall x = 0 at (u, 1, 1)
    idx = np.arange(n)
    nn = [plane[idx][:, None, None] * np.ones((1, n, n)), plane[idx][None, :, None] * np.ones((n, 1, n)),
          plane[idx][None, None, :] * np.ones((n, n, 1))]
    return _rescale(t, nn, spacing, h).astype(np.float32)


@functools.lru_cache(maxsize=8)
def glass_table(radius: float, h: float, spacing: float, n: int = 17) -> np.ndarray:
    """(n, n, 1, VALUES) for the glass's side wall (radius R) and floor, at (R - u h, v h, 0)."""
    u = np.linspace(0.0, 1.0, n) * h
    uu, vv = np.meshgrid(u, u, indexing="ij")
    pts = np.stack([radius - uu.ravel(), vv.ravel(), np.zeros(uu.size)], 1)

    def solid(x, d):
        side = radius - np.hypot(x[:, 0], x[:, 2])
        return 1.0 - _plane_fluid(x[:, 1], d) * _plane_fluid(side, d)

    t = _integrate(pts, solid, h).reshape(n, n, 1, VALUES)
    side_nn = t[:, -1:, :, 4]  # radial moment of the side wall alone (v = 1: floor out of reach)
    floor_nn = t[-1:, :, :, 8]  # vertical moment of the floor alone (u = 1)
    return _rescale(t, [np.broadcast_to(side_nn, t.shape[:3]), np.broadcast_to(floor_nn, t.shape[:3]), None],
                    spacing, h).astype(np.float32)


def plane_share(u: float, h: float) -> float:
    """S for a single plane wall at distance u h (closed form for poly6: 0.5 at u = 0)."""
    u = min(max(u, 0.0), 1.0)
    q = u - 4.0 / 3.0 * u**3 + 6.0 / 5.0 * u**5 - 4.0 / 7.0 * u**7 + u**9 / 9.0
    return 0.5 - 315.0 / 256.0 * q


def free_surface_colour_integral(spacing: float, h: float) -> float:
    """How much of the unit jump of the colour field c = sum_j (m / rho0) grad W_spiky the SPH sum
    recovers across a flat free surface of a resting lattice (the integral of |grad c| over the
    layers; 1 in the continuum). The truncated kernel at a free surface gives about 0.65."""
    from sim.kernels import lattice_density_sum, lattice_gradient_factor, spiky_grad_mag_np

    k = int(math.ceil(h / spacing))
    ax = np.arange(-k, k + 1) * spacing
    volume = 1.0 / lattice_density_sum(spacing, h)  # m / rho0 in units of the lattice
    total = 0.0
    for layer in range(k + 1):  # particle `layer` layers below the surface layer (y = 0 on top)
        ay = np.arange(-layer, k + 1) * spacing  # neighbours from the top layer down
        x, y, z = np.meshgrid(ax, ay, ax, indexing="ij")
        r = np.sqrt(x * x + y * y + z * z)
        g = spiky_grad_mag_np(r, h) / lattice_gradient_factor(spacing, h)
        # component of sum_j V grad W along the inward normal (down: -y, neighbours at y > 0 up)
        gy = np.where(r > 0, g * y / np.where(r > 0, r, 1.0), 0.0)
        total += volume * gy.sum() * spacing
    return float(abs(total))
