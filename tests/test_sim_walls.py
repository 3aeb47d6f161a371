"""The container's tabulated share of the kernel (sim/wall_tables.py): numpy only, no Taichi."""

import numpy as np
import pytest

from sim import wall_tables as wt
from sim.kernels import Coefficients, lattice_density_sum, lattice_gradient_factor, poly6_np

H = 0.04
S = 0.02


def _fluid_sum(p: np.ndarray, spacing: float, h: float) -> float:
    """sum_j W over the particle's own lattice on the fluid side (x, y, z > 0) of the corner."""
    k = int(np.ceil(h / spacing))
    ax = np.arange(-k, k + 1) * spacing
    sites = p + np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), -1).reshape(-1, 3)
    fluid = (sites > 0).all(axis=1)
    return float(poly6_np(np.linalg.norm(sites[fluid] - p, axis=1), h).sum())


def test_box_table_completes_a_resting_lattice_in_every_layer_edge_and_corner():
    t = wt.box_table(H, S)
    n = t.shape[0]
    full = lattice_density_sum(S, H)
    for layers in [(0, 9, 9), (1, 9, 9), (0, 0, 9), (0, 1, 9), (1, 1, 9), (0, 0, 0), (1, 0, 1)]:
        p = (np.array(layers) + 0.5) * S
        u = np.minimum(p / H, 1.0)
        node = tuple(np.round(u * (n - 1)).astype(int))
        assert np.allclose(u * (n - 1), node), "the lattice's layers fall on the table's samples"
        rho = _fluid_sum(p, S, H) / full + t[node][0]
        assert rho == pytest.approx(1.0, abs=1e-5), layers


def test_box_table_gradient_closes_the_lattice_sum():
    # the fluid's one-sided gradient sum plus the wall's is the full lattice's: zero
    t = wt.box_table(H, S)
    p = np.array([0.5, 1.5, 5.0]) * S
    k = int(np.ceil(H / S))
    ax = np.arange(-k, k + 1) * S
    off = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), -1).reshape(-1, 3)
    fluid = ((p + off) > 0).all(axis=1)
    r = np.linalg.norm(off, axis=1)
    inside = fluid & (r < H) & (r > 0)
    c = Coefficients(H).spiky_grad / lattice_gradient_factor(S, H)
    g = (c * (H - r[inside]) ** 2 / r[inside])[:, None] * -off[inside]
    n = t.shape[0]
    node = tuple(np.round(np.minimum(p / H, 1.0) * (n - 1)).astype(int))
    total = g.sum(0) / lattice_density_sum(S, H) + t[node][1:4]
    assert np.abs(total).max() < 1e-3 * np.abs(t[node][1:4]).max()


def test_box_table_edges_and_corners_take_more_than_a_face():
    t = wt.box_table(H, S)
    face, edge, corner = t[0, -1, -1, 0], t[0, 0, -1, 0], t[0, 0, 0, 0]
    assert 0.3 < face < edge < corner < 1.0
    g = t[2, 2, 2, 1:4]  # on the diagonal: the gradient points into the walls, alike on each axis
    assert (g < 0).all() and np.ptp(g) < 1e-3 * abs(g).max()


def test_glass_side_wall_tends_to_a_plane_for_a_wide_glass():
    wide = wt.glass_table(100 * H, H, S)
    narrow = wt.glass_table(2 * H, H, S)
    box = wt.box_table(H, S)
    n = wide.shape[0]
    k = n // 2  # half a support from the side wall, above the floor's reach
    assert wide[k, -1, 0, 0] == pytest.approx(box[k, -1, -1, 0], rel=0.02)
    # a narrow glass's curved side takes more of the kernel than a plane would
    assert narrow[k, -1, 0, 0] > wide[k, -1, 0, 0] * 1.05


def test_the_floor_pushes_harder_the_nearer_a_particle_comes():
    # wall particles at the centroids of the cells' solid parts: the floor's gradient share keeps
    # growing below half a spacing (with them at the cells' centres it stays flat there, and a
    # first layer could sit on the floor at its resting pressure); at the resting layers the two
    # agree
    n = wt.table_points(H, S)
    far = n - 1
    gy = [-wt.box_table(H, S)[far, k, far, 2] for k in range(n)]
    flat = [-wt.box_table(H, S, centroids=False)[far, k, far, 2] for k in range(n)]
    half = round(0.5 * S / H * (n - 1))  # the sample at half a spacing
    assert all(a > b for a, b in zip(gy[:half], gy[1:half + 1], strict=True))
    assert np.ptp(flat[:half + 1]) < 1e-6
    assert gy[half] == pytest.approx(flat[half], rel=1e-6)
    assert gy[0] > 1.5 * gy[half]
    for tab in (wt.box_table(H, S), wt.glass_table(0.2, H, S)):
        rest = tab[far, half] if tab.shape[2] == 1 else tab[far, half, far]
        ref = (wt.box_table(H, S, centroids=False)[far, half, far] if tab.shape[2] > 1
               else wt.glass_table(0.2, H, S, centroids=False)[far, half])
        np.testing.assert_allclose(rest, ref, atol=1e-6)
