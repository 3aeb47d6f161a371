"""Initial particles and their hydrostatic start (sim/seeding.py): numpy only, no Taichi."""

from __future__ import annotations

import numpy as np
import pytest

from sim.config import PhysicsConfig
from sim.seeding import hydrostatic_excess, seed, shape_points


def _column(gravity=(0.0, -9.81, 0.0), box_min_y=0.0, eos="linear") -> PhysicsConfig:
    return PhysicsConfig.from_scene({
        "physics": {"stiffness": 400.0, "gravity": list(gravity), "eos": eos},
        "fluid": {"spacing": 0.02, "box": [{"min": [-0.05, box_min_y, -0.05],
                                            "max": [0.05, box_min_y + 0.2, 0.05]}]},
        "container": {"type": "box", "position": [0.0, 0.25, 0.0], "size": [0.2, 0.5, 0.2]},
        "world": {"min": [-0.2, -0.1, -0.2], "max": [0.2, 1.0, 0.2]},
    })


def _lattice(cfg: PhysicsConfig) -> np.ndarray:
    return shape_points(cfg.shapes[0], cfg.spacing)


def test_a_column_on_the_floor_starts_at_the_weight_above_each_particle():
    cfg = _column()
    x = _lattice(cfg)
    excess = hydrostatic_excess(cfg, x)
    depth = 0.2 - x[:, 1]  # the column's top is at 0.2 m
    np.testing.assert_allclose(excess, 1000.0 * 9.81 * depth / 400.0, rtol=1e-5)
    assert excess.min() > 0.0


def test_tait_inverts_its_own_equation_of_state():
    cfg = _column(eos="tait")
    x = _lattice(cfg)
    rho = 1000.0 + hydrostatic_excess(cfg, x).astype(np.float64)
    b = 1000.0 * 400.0 / 7.0
    p = b * ((rho / 1000.0) ** 7.0 - 1.0)
    np.testing.assert_allclose(p, 1000.0 * 9.81 * (0.2 - x[:, 1]), rtol=1e-3)


@pytest.mark.parametrize("gravity, box_min_y", [((0.0, -9.81, 0.0), 0.1),  # a block in the air
                                                ((0.0, 0.0, 0.0), 0.0),
                                                ((9.81, 0.0, 0.0), 0.0)])
def test_no_support_or_no_downward_gravity_starts_at_rest_density(gravity, box_min_y):
    cfg = _column(gravity, box_min_y)
    assert not hydrostatic_excess(cfg, _lattice(cfg)).any()
    np.testing.assert_array_equal(seed(cfg)[0], _lattice(cfg).astype(np.float32))  # not squeezed


def test_a_resting_column_is_seeded_squeezed_by_its_weight():
    cfg = _column()
    y = np.unique(seed(cfg)[0][:, 1].astype(np.float64))
    gaps = np.diff(y)
    depth = 0.2 - 0.5 * (y[1:] + y[:-1])
    # each layer gap shrinks by the local compression g d / c^2 (to first order)
    np.testing.assert_allclose(gaps, 0.02 * (1.0 - 9.81 * depth / 400.0), rtol=2e-4)
    assert y[0] < 0.01  # the bottom layer too, by the weight of the whole column


def test_dfsph_seeds_the_plain_lattice():
    cfg = _column()
    cfg.solver = "dfsph"
    np.testing.assert_array_equal(seed(cfg)[0], _lattice(cfg).astype(np.float32))
