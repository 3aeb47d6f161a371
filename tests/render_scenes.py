"""Particle sets and views shared by the renderer tests (built directly, no simulation)."""

import math

import numpy as np

from render.config import CameraConfig, EnvironmentConfig, RenderConfig


def ball(center=(0.0, 0.1, 0.0), radius: float = 0.036, spacing: float = 0.006) -> np.ndarray:
    """Particles of a cubic lattice inside a sphere."""
    n = int(math.ceil(radius / spacing)) + 1
    g = np.arange(-n, n + 1) * spacing
    x, y, z = np.meshgrid(g, g, g, indexing="ij")
    p = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    p = p[(p * p).sum(1) <= radius * radius]
    return (p + np.asarray(center)).astype(np.float32)


def slab(lo=(-0.05, 0.0, -0.05), hi=(0.05, 0.04, 0.05), spacing: float = 0.006) -> np.ndarray:
    axes = [np.arange(a + 0.5 * spacing, b, spacing) for a, b in zip(lo, hi, strict=True)]
    x, y, z = np.meshgrid(*axes, indexing="ij")
    return np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1).astype(np.float32)


def cylinder(radius: float = 0.055, height: float = 0.07, spacing: float = 0.006) -> np.ndarray:
    """Water standing in a glass whose bottom centre is the origin."""
    p = slab((-radius, 0.0, -radius), (radius, height, radius), spacing)
    return p[p[:, 0] ** 2 + p[:, 2] ** 2 <= radius * radius]


def two_drops(spacing: float = 0.006) -> np.ndarray:
    return np.concatenate([ball((-0.03, 0.08, 0.0), 0.022, spacing),
                           ball((0.035, 0.12, 0.01), 0.016, spacing)])


def config(width: int = 160, height: int = 90, position=(0.0, 0.1, 0.3), target=(0.0, 0.1, 0.0),
           fov: float = 30.0, env: str = "procedural", follow: str = "none", **render) -> RenderConfig:
    """A small view; env "studio" puts the table top at y = 0."""
    rc = RenderConfig(width=width, height=height, camera=CameraConfig(position, target, fov, follow),
                      environment=EnvironmentConfig(kind=env, resolution=256))
    for k, v in render.items():
        setattr(rc, k, v)
    return rc


GLASS = {"kind": "glass", "position": (0.0, 0.0, 0.0), "yaw": 0.0, "radius": 0.06, "height": 0.15,
         "size": (0.12, 0.15, 0.12)}
BOX = {"kind": "box", "position": (0.0, 0.07, 0.0), "yaw": 0.4, "radius": 0.0, "height": 0.0,
       "size": (0.14, 0.14, 0.12)}
