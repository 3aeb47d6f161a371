"""Initial particles and the state of water at rest (sim/seeding.py): numpy only, no Taichi."""

from __future__ import annotations

import numpy as np
import pytest

from sim.config import PhysicsConfig
from sim.seeding import rest_state, seed, shape_points

K = 400.0
G = 9.81


def _scene(boxes, gravity=(0.0, -G, 0.0), eos="linear", solver="wcsph") -> PhysicsConfig:
    return PhysicsConfig.from_scene({
        "physics": {"stiffness": K, "gravity": list(gravity), "eos": eos, "solver": solver},
        "fluid": {"spacing": 0.02, "box": [{"min": [x0, y0, -0.05], "max": [x1, y1, 0.05]}
                                           for x0, y0, x1, y1 in boxes]},
        "container": {"type": "box", "position": [0.0, 0.5, 0.0], "size": [0.4, 1.0, 0.2]},
        "world": {"min": [-0.3, -0.1, -0.2], "max": [0.3, 1.2, 0.2]},
    })


COLUMN = [(-0.05, 0.0, 0.05, 0.2)]


def _lattice(cfg: PhysicsConfig) -> np.ndarray:
    return np.concatenate([shape_points(sh, cfg.spacing) for sh in cfg.shapes])


def test_a_column_on_the_floor_carries_the_weight_above_each_particle():
    cfg = _scene(COLUMN)
    x = _lattice(cfg)
    _, excess = rest_state(cfg, x)
    np.testing.assert_allclose(excess, 1000.0 * G * (0.2 - x[:, 1]) / K, rtol=1e-5)


def test_tait_inverts_its_own_equation_of_state():
    cfg = _scene(COLUMN, eos="tait")
    x = _lattice(cfg)
    rho = 1000.0 + rest_state(cfg, x)[1].astype(np.float64)
    p = 1000.0 * K / 7.0 * ((rho / 1000.0) ** 7.0 - 1.0)
    np.testing.assert_allclose(p, 1000.0 * G * (0.2 - x[:, 1]), rtol=1e-3)


def test_a_resting_column_is_seeded_squeezed_by_its_weight():
    seeded = seed(_scene(COLUMN))
    y = np.unique(seeded.positions[:, 1].astype(np.float64))
    depth = 0.2 - 0.5 * (y[1:] + y[:-1])
    # each layer gap shrinks by the local compression g d / c^2 (to first order)
    np.testing.assert_allclose(np.diff(y), 0.02 * (1.0 - G * depth / K), rtol=2e-4)
    assert y[0] < 0.01  # the bottom layer too, by the weight of the whole column
    assert seeded.excess.min() > 0.0


def test_a_block_in_the_air_over_a_pool_carries_nothing_and_adds_nothing():
    cfg = _scene([(-0.05, 0.0, 0.05, 0.1), (-0.05, 0.4, 0.05, 0.48)])
    x = _lattice(cfg)
    squeezed, excess = rest_state(cfg, x)
    block = x[:, 1] > 0.3
    assert not excess[block].any()
    np.testing.assert_array_equal(squeezed[block], x[block])
    np.testing.assert_allclose(excess[~block], 1000.0 * G * (0.1 - x[~block, 1]) / K, rtol=1e-5)


def test_side_by_side_columns_each_carry_their_own_height():
    # lattice columns at half-integer multiples of the spacing: each keeps its own top
    cfg = _scene([(-0.08, 0.0, 0.0, 0.2), (0.0, 0.0, 0.08, 0.06)])
    x = _lattice(cfg)
    _, excess = rest_state(cfg, x)
    top = np.where(x[:, 0] < 0.0, 0.2, 0.06)
    np.testing.assert_allclose(excess, 1000.0 * G * (top - x[:, 1]) / K, rtol=1e-5)


@pytest.mark.parametrize("gravity, boxes", [((0.0, -G, 0.0), [(-0.05, 0.1, 0.05, 0.3)]),  # in the air
                                            ((0.0, 0.0, 0.0), COLUMN),
                                            ((G, 0.0, 0.0), COLUMN),
                                            ((0.0, -G, 0.0), [(-0.05, -0.2, 0.05, 0.0)])])  # below the floor
def test_no_support_or_no_downward_gravity_leaves_the_lattice_at_rest_density(gravity, boxes):
    cfg = _scene(boxes, gravity)
    seeded = seed(cfg)
    assert not seeded.excess.any()
    np.testing.assert_array_equal(seeded.positions, _lattice(cfg).astype(np.float32))


def test_dfsph_seeds_the_plain_lattice():
    cfg = _scene(COLUMN, solver="dfsph")
    seeded = seed(cfg)
    assert not seeded.excess.any()
    np.testing.assert_array_equal(seeded.positions, _lattice(cfg).astype(np.float32))
