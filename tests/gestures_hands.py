"""Synthetic hand landmark trajectories for the pure gesture tests (numpy only, no MediaPipe)."""

from __future__ import annotations

import math

import numpy as np

from gestures.types import HandObservation

# An open right hand seen palm-on, in palm widths, wrist at the origin, fingers up (y down).
_OPEN = np.array([
    (0.0, 0.0),
    (-0.35, -0.25), (-0.6, -0.5), (-0.8, -0.75), (-0.95, -0.95),  # thumb
    (-0.4, -1.0), (-0.45, -1.45), (-0.47, -1.75), (-0.5, -2.0),  # index
    (-0.1, -1.05), (-0.1, -1.55), (-0.1, -1.85), (-0.1, -2.1),  # middle
    (0.2, -1.0), (0.22, -1.45), (0.23, -1.72), (0.24, -1.95),  # ring
    (0.45, -0.9), (0.5, -1.25), (0.53, -1.45), (0.55, -1.65),  # little
])
# The same hand as a fist: finger tips folded back next to the finger bases.
_FIST = _OPEN.copy()
for _mcp in (5, 9, 13, 17):
    _FIST[_mcp + 1] = _OPEN[_mcp] + (0.0, -0.3)
    _FIST[_mcp + 2] = _OPEN[_mcp] + (0.0, -0.1)
    _FIST[_mcp + 3] = _OPEN[_mcp] + (0.0, 0.15)

SIZE = (640, 480)


def hand(cx: float, cy: float, pw: float, angle_deg: float = 0.0, open_: bool = True,
         noise: float = 0.0, rng: np.random.Generator | None = None) -> HandObservation:
    """A hand whose palm centre is at (cx, cy) pixels with palm width about pw pixels."""
    shape = _OPEN if open_ else _FIST
    a = math.radians(angle_deg)
    R = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    pts = shape @ R.T
    palm = pts[[0, 5, 9, 13, 17]].mean(axis=0)
    px = (pts - palm) * pw / 0.98 + (cx, cy)
    if noise and rng is not None:
        px = px + rng.normal(0.0, noise * pw, px.shape)
    lm = np.c_[px / SIZE, np.zeros(21)]
    world = np.c_[shape * 0.085, np.zeros(21)]  # view-independent: the hand's own shape in metres
    return HandObservation(lm, world, SIZE, "Right", 0.98)


def trajectory(fn, seconds: float, fps: float = 30.0, gaps: tuple[tuple[float, float], ...] = ()):
    """[(t, [hand] or [])] with fn(t) -> HandObservation | None, and no hand inside `gaps`."""
    out = []
    for i in range(int(round(seconds * fps))):
        t = i / fps
        h = None if any(a <= t < b for a, b in gaps) else fn(t)
        out.append((t, [h] if h is not None else []))
    return out


def wave_fn(hz: float, amp_pw: float, pw: float = 80.0, start: float = 0.3, stop: float = 1e9,
            vertical: bool = False, open_: bool = True, cx: float = 320.0, cy: float = 240.0):
    def f(t: float) -> HandObservation:
        ph = math.sin(2 * math.pi * hz * (t - start)) if start <= t <= stop else 0.0
        d = amp_pw * pw * ph
        return hand(cx, cy + d, pw, open_=open_) if vertical else hand(cx + d, cy, pw, open_=open_)
    return f


def push_fn(k0: float, k1: float, t0: float, t1: float, pw: float = 60.0, drift_pw_s: float = 0.0,
            cx: float = 320.0, cy: float = 240.0):
    def f(t: float) -> HandObservation:
        u = 0.0 if t <= t0 else 1.0 if t >= t1 else (t - t0) / (t1 - t0)
        return hand(cx + drift_pw_s * pw * t, cy, pw * (k0 + (k1 - k0) * u))
    return f
