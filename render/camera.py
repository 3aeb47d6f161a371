"""Pinhole camera (y up): basis vectors and projection, in pure numpy."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from render.config import CameraConfig


class ScreenRect(NamedTuple):
    """Pixels x0 <= x < x1, y0 <= y < y1 of a picture width x height (the water's and the
    container's part of a frame, which the overlay keeps clear of)."""

    x0: int
    y0: int
    x1: int
    y1: int
    width: int
    height: int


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


class Follow:
    """A camera that keeps its direction and distance and glides after the water's centre, so
    water that nothing holds in place (a drop in zero gravity) never leaves the picture. The
    offset from the configured view moves a fraction `ease` of the way each frame, and stops
    once the water is within `dead` (m) of the centre, so a drop at rest leaves the camera (and
    the baked background) alone."""

    def __init__(self, cam: CameraConfig, ease: float = 0.25, dead: float = 0.01) -> None:
        self.cam = cam
        self.ease = ease
        self.dead = dead
        self.offset: np.ndarray | None = None

    def update(self, centre) -> CameraConfig | None:
        """The moved camera for this frame, or None when it stays where it was."""
        want = np.asarray(centre, np.float64) - np.asarray(self.cam.target, np.float64)
        if self.offset is None:
            self.offset = want
        else:
            gap = want - self.offset
            if float(np.linalg.norm(gap)) < self.dead:
                return None
            self.offset = self.offset + self.ease * gap
        return self.shifted(self.offset)

    def shifted(self, offset) -> CameraConfig:
        o = np.asarray(offset, np.float64)
        return CameraConfig(position=tuple(float(v) for v in np.asarray(self.cam.position) + o),
                            target=tuple(float(v) for v in np.asarray(self.cam.target) + o),
                            fov=self.cam.fov, follow=self.cam.follow)
