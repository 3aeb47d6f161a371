"""The kernel moment's eigenvalue test (sim.kernels.all_eigenvalues_above) and the csf normal that
uses it: M is inverted only where every eigenvalue clears the threshold, whatever its determinant."""

import numpy as np
import pytest
import taichi as ti

from sim import backend
from sim.effects.surface_tension_csf import _renormalised

backend.init()


@ti.kernel
def _normal(m: ti.types.ndarray(dtype=ti.f32, ndim=2), g: ti.math.vec3,
            out: ti.types.ndarray(dtype=ti.f32, ndim=1)):
    mm = ti.Matrix.zero(ti.f32, 3, 3)
    for a in ti.static(range(3)):
        for b in ti.static(range(3)):
            mm[a, b] = m[a, b]
    r = _renormalised(g, mm)
    for a in ti.static(range(3)):
        out[a] = r[a]


def normal(m, g) -> np.ndarray:
    out = np.zeros(3, np.float32)
    _normal(np.asarray(m, np.float32), ti.Vector(g), out)
    return out


G = (0.3, -0.2, 1.0)


@pytest.mark.parametrize("m", [np.eye(3) * 1.055, np.diag([0.84, 0.84, 0.53]), np.diag([0.66, 0.53, 0.31])],
                         ids=["bulk", "face", "edge"])
def test_a_well_filled_neighbourhood_is_renormalised(m):
    assert np.allclose(normal(m, G), np.linalg.solve(m, G), rtol=1e-5)


@pytest.mark.parametrize("m", [np.diag([1.5, 1.5, 0.03]), np.diag([0.51, 0.236, 0.236]), np.zeros((3, 3))],
                         ids=["one-eigenvalue-near-0", "corner", "empty"])
def test_a_neighbourhood_missing_a_direction_keeps_the_plain_sum(m):
    # the first has det 0.068: the determinant test it replaces (det > 0.05) inverted it, 33x along
    # the missing direction, and with that test the spinning drop of momentum_surface_tension blew
    # up at R = 8 and 10
    assert np.allclose(normal(m, G), G)
