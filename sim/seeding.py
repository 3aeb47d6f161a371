"""Initial particles: cubic lattices filling the scene's fluid shapes (numpy)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from sim.config import FluidShape, PhysicsConfig


def _lattice(lo: np.ndarray, hi: np.ndarray, s: float) -> np.ndarray:
    """Lattice points half a spacing inside the box [lo, hi]."""
    axes = [np.arange(a + 0.5 * s, b - 0.5 * s + 1e-9 * s, s) for a, b in zip(lo, hi, strict=True)]
    g = np.meshgrid(*axes, indexing="ij")
    return np.stack([a.ravel() for a in g], axis=1)


def shape_points(shape: FluidShape, s: float) -> np.ndarray:
    if shape.kind == "box":
        return _lattice(np.array(shape.min), np.array(shape.max), s)
    c = np.array(shape.center)
    if shape.kind == "sphere":
        r = shape.radius
        pts = _lattice(c - r, c + r, s)
        return pts[np.linalg.norm(pts - c, axis=1) <= r - 0.5 * s + 1e-9 * s]
    r = shape.radius
    lo = c + np.array([-r, 0.0, -r])
    hi = c + np.array([r, shape.height, r])
    pts = _lattice(lo, hi, s)
    rxz = np.hypot(pts[:, 0] - c[0], pts[:, 2] - c[2])
    return pts[rxz <= r - 0.5 * s + 1e-9 * s]


class Seeded(NamedTuple):
    positions: np.ndarray  # (N, 3) float32, m
    velocities: np.ndarray  # (N, 3) float32, m/s
    excess: np.ndarray  # (N,) float32: rho - rho0 of water resting on the floor (WCSPH), else 0


def seed(cfg: PhysicsConfig) -> Seeded:
    """The scene's initial fluid, in a fixed order. Under WCSPH a column that rests on the floor
    is squeezed by its weight and carries its hydrostatic density excess (rest_state)."""
    s = cfg.spacing
    parts = [shape_points(sh, s) for sh in cfg.shapes]
    x = np.concatenate(parts) if parts else np.zeros((0, 3))
    if len(x):
        # shapes may overlap: keep one particle per lattice site
        key = np.round(x / (0.5 * s)).astype(np.int64)
        _, first = np.unique(key, axis=0, return_index=True)
        x = x[np.sort(first)]
    excess = np.zeros(len(x), np.float32)
    if cfg.solver == "wcsph" and len(x):
        x, excess = rest_state(cfg, x)
    if cfg.jitter > 0 and len(x):
        rng = np.random.default_rng(12345)
        x = x + rng.uniform(-cfg.jitter, cfg.jitter, x.shape) * s
    v = np.tile(np.array(cfg.velocity, np.float64), (len(x), 1))
    if any(cfg.angular_velocity) and len(x):
        w = np.array(cfg.angular_velocity)
        v = v + np.cross(w, x - x.mean(axis=0))
    return Seeded(x.astype(np.float32), v.astype(np.float32), excess)


def _floor(cfg: PhysicsConfig) -> float:
    """Height of what fluid rests on: the container's floor, else the world's."""
    c = cfg.container
    if c.kind == "glass":
        return c.position[1]
    if c.kind == "box":
        return c.position[1] - 0.5 * c.size[1]
    return cfg.world_min[1]


def _resting(cfg: PhysicsConfig, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each lattice site: whether it belongs to water standing on the floor, and the height
    above the floor of that water's top (half a spacing above its highest site). A lattice column
    (same x, z) is cut where its sites are more than 1.5 spacings apart; only its lowest run
    stands on the floor, and only if that run begins within 1.25 spacings above it (a block in
    the air above a pool, or one below the container's floor, carries no weight)."""
    on = np.zeros(len(x), bool)
    top = np.zeros(len(x))
    g = cfg.gravity
    if not len(x) or g[1] >= 0.0 or abs(g[0]) + abs(g[2]) > 0.0:
        return on, top
    s = cfg.spacing
    lateral = x[:, [0, 2]] - x[:, [0, 2]].min(axis=0)  # sites at whole spacings from the lowest
    col = np.unique(np.round(lateral / s).astype(np.int64), axis=0, return_inverse=True)[1].ravel()
    order = np.lexsort((x[:, 1], col))
    c, y = col[order], x[order, 1]
    new_col = np.r_[True, c[1:] != c[:-1]]
    run = np.cumsum(new_col | np.r_[True, np.diff(y) > 1.5 * s]) - 1
    first_run = np.maximum.accumulate(np.where(new_col, run, 0))  # each column's lowest run
    height = y - _floor(cfg)
    bottom = height[np.r_[True, run[1:] != run[:-1]]]  # per run
    run_top = np.full(run[-1] + 1, -np.inf)
    np.maximum.at(run_top, run, height)
    ok = (run == first_run) & (bottom[run] >= 0.0) & (bottom[run] < 1.25 * s)
    on[order] = ok
    top[order] = run_top[run] + 0.5 * s
    return on, top


def rest_state(cfg: PhysicsConfig, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The lattice sites x (float64, as seeded) of water at rest under gravity (-y): positions
    squeezed by the weight above and the density excess rho - rho0 that carries it.

    Water standing on the floor (`_resting`) has p = rho0 g d at the depth d below its top,
    rho through the equation of state. Each site moves down by the compression below it, to
    first order (g / c^2)(T u - u^2 / 2) at the height u of water of height T, so that the
    lattice's own density matches (on the unsqueezed lattice the pressure force's zero-order
    part misses 2 (rho - rho0) / rho of the weight, and the column first sinks and rings).
    Water in the air, or under a sideways or no gravity, is left as it is (a falling block
    carries no pressure)."""
    x = np.asarray(x, np.float64).reshape(-1, 3)
    on, top = _resting(cfg, x)
    u = x[:, 1] - _floor(cfg)
    g = -cfg.gravity[1]
    p = cfg.rest_density * g * (top - u)
    if cfg.eos == "tait":
        b = cfg.rest_density * cfg.stiffness / cfg.tait_gamma
        rho = cfg.rest_density * (1.0 + p / b) ** (1.0 / cfg.tait_gamma)
    else:
        rho = cfg.rest_density + p / cfg.stiffness
    squeezed = x.copy()
    squeezed[:, 1] -= np.where(on, g / cfg.stiffness * (top * u - 0.5 * u * u), 0.0)
    return squeezed, np.where(on, rho - cfg.rest_density, 0.0).astype(np.float32)
