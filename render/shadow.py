"""The contact shadow on the studio's table, rebuilt each frame in numpy (a few hundred
microseconds for 10k particles): a small grid over the table of the light that reaches it.

Water near the table blocks light in proportion to how many particle layers stand above each
spot, weighted down with height (a drop high above casts only a faint shadow); the container's
base adds a dark contact line along its edge and a light tint over its floor. The result is
blurred, so the shadow is soft, and turned into the fraction of light kept (1 = unshadowed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

SIZE = 96  # cells per side
FADE = 0.05  # m: a particle this far above the table counts e^-1 as much as one on it
SOFT = 0.012  # m: blur sigma of the shadow's edge
OPACITY = 0.9  # optical depth of one layer of particles
CONTACT = 0.004  # m: width of the container's contact line


@dataclass
class ShadowMap:
    lit: np.ndarray  # (SIZE, SIZE) float32, rows follow z, columns x
    x0: float  # m: the map's corner (edge of cell 0)
    z0: float
    cell: float  # m

    def corners(self, table_y: float) -> np.ndarray:
        """The map's four corners on the table (world points, for the screen rectangle)."""
        e = self.cell * self.lit.shape[0]
        return np.array([[self.x0 + a, table_y, self.z0 + b] for a in (0.0, e) for b in (0.0, e)])


def _footprint(container: tuple | None) -> np.ndarray | None:
    """The container's base outline as (k, 2) xz points, or None."""
    if container is None:
        return None
    kind, pos, yaw, radius, size = container
    if kind == "glass":
        a = np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False)
        return np.stack([pos[0] + radius * np.cos(a), pos[2] + radius * np.sin(a)], axis=1)
    hx, hz = 0.5 * size[0], 0.5 * size[2]
    local = np.array([[-hx, -hz], [hx, -hz], [hx, hz], [-hx, hz]])
    cy, sy = math.cos(yaw), math.sin(yaw)
    # world = R(yaw) local with R = [[c, s], [-s, c]] on (x, z), as in the tracer
    return np.stack([pos[0] + cy * local[:, 0] + sy * local[:, 1],
                     pos[2] - sy * local[:, 0] + cy * local[:, 1]], axis=1)


def build(positions: np.ndarray, spacing: float, table_y: float, strength: float,
          container: tuple | None = None) -> ShadowMap | None:
    """The shadow map of particles (N, 3) and a container (kind, position, yaw, radius, size) that
    stands on the table; None when nothing is near enough to the table to cast a shadow."""
    if strength <= 0.0:
        return None
    # Per column (x, z): reductions over an (N, 3) array's first axis are ten times slower.
    weight = np.exp(-np.maximum(positions[:, 1] - table_y, 0.0) / FADE) if len(positions) else np.zeros(0)
    near = weight > 0.02
    xs, zs = positions[near, 0].astype(np.float64), positions[near, 2].astype(np.float64)
    weight = weight[near]
    outline = _footprint(container)
    if outline is not None:
        xs_all, zs_all = np.concatenate([xs, outline[:, 0]]), np.concatenate([zs, outline[:, 1]])
    else:
        xs_all, zs_all = xs, zs
    if len(xs_all) == 0:
        return None
    margin = 4.0 * SOFT + spacing
    lo = np.array([xs_all.min(), zs_all.min()]) - margin
    extent = float(max(xs_all.max() - lo[0], zs_all.max() - lo[1]) + margin)
    cell = extent / SIZE
    depth = np.zeros((SIZE, SIZE), np.float32)
    if len(xs):
        ix = np.clip(((xs - lo[0]) / cell).astype(np.int64), 0, SIZE - 1)
        iz = np.clip(((zs - lo[1]) / cell).astype(np.int64), 0, SIZE - 1)
        flat = np.bincount(iz * SIZE + ix, weights=weight, minlength=SIZE * SIZE)
        depth += (flat * (OPACITY * spacing * spacing / (cell * cell))).reshape(SIZE, SIZE).astype(np.float32)
    if outline is not None:
        poly = np.round((outline - lo) / cell * 16.0).astype(np.int32)  # 4 fractional bits
        base = np.zeros((SIZE, SIZE), np.float32)
        cv2.fillPoly(base, [poly], 0.15, cv2.LINE_AA, shift=4)
        line = max(1, int(round(CONTACT / cell)))
        cv2.polylines(base, [poly], True, 2.0, line, cv2.LINE_AA, shift=4)
        depth += base
    sigma = max(SOFT / cell, 0.5)
    depth = cv2.GaussianBlur(depth, (0, 0), sigma, borderType=cv2.BORDER_CONSTANT)
    lit = 1.0 - strength * (1.0 - np.exp(-depth))
    return ShadowMap(lit.astype(np.float32), float(lo[0]), float(lo[1]), cell)
