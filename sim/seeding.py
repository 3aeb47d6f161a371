"""Initial particles: cubic lattices filling the scene's fluid shapes (numpy)."""

from __future__ import annotations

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


def seed(cfg: PhysicsConfig) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities (float32) of the scene's initial fluid, in a fixed order."""
    s = cfg.spacing
    parts = [shape_points(sh, s) for sh in cfg.shapes]
    x = np.concatenate(parts) if parts else np.zeros((0, 3))
    if len(x):
        # shapes may overlap: keep one particle per lattice site
        key = np.round(x / (0.5 * s)).astype(np.int64)
        _, first = np.unique(key, axis=0, return_index=True)
        x = x[np.sort(first)]
    if cfg.solver == "wcsph" and len(x):
        x = _compressed(cfg, x)
    if cfg.jitter > 0 and len(x):
        rng = np.random.default_rng(12345)
        x = x + rng.uniform(-cfg.jitter, cfg.jitter, x.shape) * s
    v = np.tile(np.array(cfg.velocity, np.float64), (len(x), 1))
    if any(cfg.angular_velocity) and len(x):
        w = np.array(cfg.angular_velocity)
        v = v + np.cross(w, x - x.mean(axis=0))
    return x.astype(np.float32), v.astype(np.float32)


def _floor(cfg: PhysicsConfig) -> float:
    """Height of what fluid rests on: the container's floor, else the world's."""
    c = cfg.container
    if c.kind == "glass":
        return c.position[1]
    if c.kind == "box":
        return c.position[1] - 0.5 * c.size[1]
    return cfg.world_min[1]


def _resting_columns(cfg: PhysicsConfig, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each particle: whether its lattice column (same x, z) stands on the floor (its lowest
    particle within 1.5 spacings of it) under a downward gravity, and the height of the column's
    top above the floor (half a spacing above its highest particle)."""
    on_floor = np.zeros(len(x), bool)
    top = np.zeros(len(x))
    g = cfg.gravity
    if not len(x) or g[1] >= 0.0 or abs(g[0]) + abs(g[2]) > 0.0:
        return on_floor, top
    s = cfg.spacing
    _, col = np.unique(np.round(x[:, [0, 2]] / s).astype(np.int64), axis=0, return_inverse=True)
    col = col.ravel()
    hi = np.full(col.max() + 1, -np.inf)
    lo = np.full(col.max() + 1, np.inf)
    np.maximum.at(hi, col, x[:, 1])
    np.minimum.at(lo, col, x[:, 1])
    floor = _floor(cfg)
    return lo[col] < floor + 1.5 * s, hi[col] + 0.5 * s - floor


def hydrostatic_excess(cfg: PhysicsConfig, x: np.ndarray) -> np.ndarray:
    """Density above rest, rho - rho0, of fluid at rest under gravity (-y): a lattice column that
    stands on the floor carries the weight above, p = rho0 g d at the depth d below its top,
    through the equation of state. Water in the air, or under a sideways or no gravity, gets none
    (a falling block carries no pressure)."""
    x = np.asarray(x, np.float64).reshape(-1, 3)
    on_floor, top = _resting_columns(cfg, x)
    p = cfg.rest_density * -cfg.gravity[1] * (top - (x[:, 1] - _floor(cfg)))
    if cfg.eos == "tait":
        b = cfg.rest_density * cfg.stiffness / cfg.tait_gamma
        rho = cfg.rest_density * (1.0 + p / b) ** (1.0 / cfg.tait_gamma)
    else:
        rho = cfg.rest_density + p / cfg.stiffness
    return np.where(on_floor, rho - cfg.rest_density, 0.0).astype(np.float32)


def _compressed(cfg: PhysicsConfig, x: np.ndarray) -> np.ndarray:
    """A weakly compressible column at rest is squeezed by its weight: each layer of a resting
    column moves down by the compression below it, to first order dy = (g / c^2)(T u - u^2 / 2)
    at the height u of a column of height T. Its summed density is then its hydrostatic one, and
    a column started so is at rest from the first step (on the uncompressed lattice the pressure
    force's zero-order part misses 2 (rho - rho0) / rho of the weight)."""
    on_floor, top = _resting_columns(cfg, x)
    u = x[:, 1] - _floor(cfg)
    drop = -cfg.gravity[1] / cfg.stiffness * (top * u - 0.5 * u * u)
    out = x.copy()
    out[:, 1] -= np.where(on_floor, drop, 0.0)
    return out
