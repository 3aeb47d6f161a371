"""The container's tabulated share of the kernel (sim/wall_tables.py): numpy only, no Taichi."""

import numpy as np
import pytest

from sim import wall_tables as wt

H = 0.04
S = 0.02


def test_box_table_face_matches_the_closed_form_share():
    t = wt.box_table(H, S)
    n = t.shape[0]
    for k in range(n):
        u = k / (n - 1)
        assert t[-1, k, -1, 0] == pytest.approx(wt.plane_share(u, H), abs=2e-3)


def test_box_table_edges_and_corners_add_up_by_inclusion_exclusion():
    t = wt.box_table(H, S)
    face = wt.plane_share(0.0, H)
    # on an edge the solid is three quarters of the sphere, in a corner seven eighths
    assert t[0, 0, -1, 0] == pytest.approx(2 * face - 0.25, abs=2e-3)
    assert t[0, 0, 0, 0] == pytest.approx(0.875, abs=2e-3)
    # the gradient points into the walls, the same on each axis by symmetry
    g = t[2, 2, 2, 1:4]
    assert (g < 0).all() and np.ptp(g) < 1e-3 * abs(g).max()


def test_glass_side_wall_tends_to_a_plane_for_a_wide_glass():
    wide = wt.glass_table(100 * H, H, S)
    narrow = wt.glass_table(2 * H, H, S)
    n = wide.shape[0]
    k = n // 2  # half a support from the side wall, above the floor's reach
    assert wide[k, -1, 0, 0] == pytest.approx(wt.plane_share(0.5, H), abs=2e-3)
    # a narrow glass's curved side takes more of the kernel than a plane would
    assert narrow[k, -1, 0, 0] > wide[k, -1, 0, 0] * 1.05


def test_wall_integrals_are_scaled_to_the_mirror_lattice():
    g, m_nn, m_tt = wt.lattice_scales(S, H)
    assert 0.9 < g < 1.2 and 0.9 < m_nn < 1.4 and 0.7 < m_tt < 1.1
    # the mirror lattice half a spacing below carries exactly half the full lattice's moment
    assert wt._mirror_lattice_sums(S, H)[1] == pytest.approx(0.5, rel=1e-9)


def test_free_surface_colour_integral_of_a_lattice_is_one_half():
    # sum over the layers of the one-sided colour gradient: half the full lattice's first moment
    assert wt.free_surface_colour_integral(S, H) == pytest.approx(0.5, rel=1e-6)
    assert wt.free_surface_colour_integral(0.01, 0.025) == pytest.approx(0.5, rel=1e-6)
