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
    if cfg.jitter > 0 and len(x):
        rng = np.random.default_rng(12345)
        x = x + rng.uniform(-cfg.jitter, cfg.jitter, x.shape) * s
    v = np.tile(np.array(cfg.velocity, np.float64), (len(x), 1))
    if any(cfg.angular_velocity) and len(x):
        w = np.array(cfg.angular_velocity)
        v = v + np.cross(w, x - x.mean(axis=0))
    return x.astype(np.float32), v.astype(np.float32)
