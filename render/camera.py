"""Pinhole camera (y up): basis vectors and projection, in pure numpy."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from render.config import CameraConfig


@dataclass
class CameraBasis:
    eye: np.ndarray  # (3,) m
    fwd: np.ndarray  # unit, towards the target
    right: np.ndarray  # unit
    up: np.ndarray  # unit
    tan_half: float  # tan(vertical fov / 2)

    @staticmethod
    def from_config(cam: CameraConfig) -> CameraBasis:
        eye = np.asarray(cam.position, np.float64)
        fwd = np.asarray(cam.target, np.float64) - eye
        fwd /= np.linalg.norm(fwd)
        right = np.cross(fwd, [0.0, 1.0, 0.0])
        right /= np.linalg.norm(right)
        up = np.cross(right, fwd)
        return CameraBasis(eye, fwd, right, up, math.tan(math.radians(cam.fov) * 0.5))

    def project(self, p, width: int, height: int) -> tuple[float, float]:
        """Pixel coordinates (x right, y down; pixel centres at +0.5) of world point p."""
        v = np.asarray(p, np.float64) - self.eye
        z = float(v @ self.fwd)
        sx = float(v @ self.right) / (z * self.tan_half * width / height)
        sy = float(v @ self.up) / (z * self.tan_half)
        return (sx + 1.0) * 0.5 * width, (1.0 - sy) * 0.5 * height
