"""Plain data the simulation hands out: arrays for the renderer and tests."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class FluidState:
    """A snapshot of the fluid, in particle-id order (stable across steps).

    container: {"kind": "glass"|"box"|"none", "position": (x, y, z), "yaw": rad,
                "radius": r, "height": h, "size": (sx, sy, sz)} in scene units (m).
    """

    positions: np.ndarray  # (N, 3) float32, m
    velocities: np.ndarray  # (N, 3) float32, m/s
    densities: np.ndarray  # (N,) float32, kg/m^3
    pressures: np.ndarray  # (N,) float32, Pa
    time: float  # simulated seconds since the start
    spacing: float  # initial particle spacing (m)
    container: dict = field(default_factory=dict)
