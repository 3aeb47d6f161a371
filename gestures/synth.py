"""Semi-synthetic test clips with exact ground truth: a real hand photograph cut out along its
landmarks and composited, moving, onto frames of a real background clip.

Like make_clip.py in the shared media (whole photo warped), but the hand moves over a separate
real scene, and motion, frequency, amplitude, speed and hand size are free. Needs cv2 and the
tracker (to find the hand in the still once).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from gestures.types import HandObservation

# motion(t) -> (dx, dy, rotation_deg, scale): offsets in base palm widths, rotation about the
# wrist (positive = counter-clockwise on screen), scale relative to the base size.
Motion = Callable[[float], tuple[float, float, float, float]]


@dataclass
class HandPatch:
    image: np.ndarray  # BGR crop of the still around the hand
    alpha: np.ndarray  # float32 0..1, feathered hand mask
    palm: np.ndarray  # palm centre in crop pixels
    wrist: np.ndarray
    palm_width: float  # pixels in the crop


FINGERS = ((1, 2, 3, 4), (5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (17, 18, 19, 20))


def _outline_mask(shape: tuple[int, int], pts: np.ndarray, pw: float) -> np.ndarray:
    """The hand's own shape: the palm polygon and each finger as a thick stroke along its bones
    (round ends reach past the tip landmarks), so little of the photo's background comes along."""
    mask = np.zeros(shape, np.uint8)
    palm = pts[[0, 1, 2, 5, 9, 13, 17]].astype(np.int32)
    cv2.fillConvexPoly(mask, cv2.convexHull(palm), 255)
    for i, chain in enumerate(FINGERS):
        width = max(int(round((0.34 if i == 0 else 0.28) * pw)), 2)  # a finger is about 0.25 palm wide
        for a, b in zip(chain[:-1], chain[1:], strict=True):
            p, q = tuple(int(v) for v in pts[a]), tuple(int(v) for v in pts[b])
            cv2.line(mask, p, q, 255, width, cv2.LINE_AA)
    grow = max(int(0.03 * pw), 1)
    return cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1)))


def cut_hand(still: np.ndarray, hand: HandObservation, outline: bool = False) -> HandPatch:
    """Cuts the hand out of a photo: the convex hull of its landmarks grown to cover the fingers
    (the labelled set's clips), or with `outline` the hand's own shape (the generated sets: the
    hull brings a blob of the photo's background along, between and around the fingers, which
    the palm detector then has to see the hand on)."""
    px = hand.pixels
    pw = hand.palm_width
    pad = int(math.ceil(0.9 * pw))
    h, w = still.shape[:2]
    x0, y0 = max(int(px[:, 0].min()) - pad, 0), max(int(px[:, 1].min()) - pad, 0)
    x1, y1 = min(int(px[:, 0].max()) + pad, w), min(int(px[:, 1].max()) + pad, h)
    crop = still[y0:y1, x0:x1].copy()
    pts = px - [x0, y0]
    if outline:
        mask = _outline_mask(crop.shape[:2], pts, pw)
        blur = max(int(0.06 * pw) | 1, 3)
    else:
        mask = np.zeros(crop.shape[:2], np.uint8)
        cv2.fillConvexPoly(mask, cv2.convexHull(pts.astype(np.int32)), 255)
        grow = max(int(0.3 * pw), 1)
        mask = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * grow + 1, 2 * grow + 1)))
        blur = max(int(0.15 * pw) | 1, 3)
    alpha = cv2.GaussianBlur(mask, (blur, blur), 0).astype(np.float32) / 255.0
    return HandPatch(crop, alpha, hand.palm_center_px - [x0, y0], px[0] - [x0, y0], pw)


def _affine(patch: HandPatch, centre: tuple[float, float], base_pw: float, m: tuple) -> np.ndarray:
    dx, dy, rot, k = m
    s = base_pw * k / patch.palm_width
    a = math.radians(rot)
    # screen rotation counter-clockwise with y down: [[c, s], [-s, c]]
    R = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]]) * s
    wrist_rel = (patch.wrist - patch.palm) * s
    # rotate about the wrist: palm goes to wrist + R_rot(palm - wrist)
    pivot_shift = wrist_rel - (R / s) @ wrist_rel
    t = np.array(centre) + base_pw * np.array([dx, dy]) + pivot_shift - R @ patch.palm
    return np.c_[R, t]


def render(patch: HandPatch, backgrounds: list[np.ndarray], motion: Motion, seconds: float,
           fps: float = 30.0, centre: tuple[float, float] = (320, 240),
           base_pw: float = 80.0) -> list[np.ndarray]:
    """Frames of the hand moving by `motion` over the background frames (looped)."""
    frames = []
    n = int(round(seconds * fps))
    for i in range(n):
        bg = backgrounds[i % len(backgrounds)]
        H, W = bg.shape[:2]
        M = _affine(patch, centre, base_pw, motion(i / fps))
        img = cv2.warpAffine(patch.image, M, (W, H), flags=cv2.INTER_LINEAR)
        a = cv2.warpAffine(patch.alpha, M, (W, H), flags=cv2.INTER_LINEAR)[..., None]
        frames.append((bg.astype(np.float32) * (1 - a) + img.astype(np.float32) * a).astype(np.uint8))
    return frames


def read_frames(path: str | Path, limit: int | None = None,
                size: tuple[int, int] = (640, 480)) -> list[np.ndarray]:
    """Frames of a background clip, resized to size."""
    cap = cv2.VideoCapture(str(path))
    out = []
    while limit is None or len(out) < limit:
        ok, img = cap.read()
        if not ok:
            break
        if (img.shape[1], img.shape[0]) != size:
            img = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
        out.append(img)
    cap.release()
    if not out:
        raise OSError(f"no frames in {path}")
    return out


# ---- motions ------------------------------------------------------------------------------------

def _ramp(t: float, t0: float, t1: float) -> float:
    return 0.0 if t <= t0 else 1.0 if t >= t1 else (t - t0) / (t1 - t0)


def still(_: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, 0.0, 1.0)


def wave(hz: float, amp: float = 0.0, rot: float = 0.0, start: float = 0.3, stop: float = 1e9,
         vertical: bool = False) -> Motion:
    """Side-to-side oscillation from `start` to `stop` s: translation amp (palm widths) and/or
    rotation about the wrist rot (degrees)."""
    def m(t: float):
        ph = math.sin(2 * math.pi * hz * (t - start)) if start <= t <= stop else 0.0
        return (0.0, amp * ph, 0.0, 1.0) if vertical else (amp * ph, 0.0, rot * ph, 1.0)
    return m


def zoom(k0: float, k1: float, t0: float, t1: float) -> Motion:
    """Scale k0 -> k1 (toward the camera when k1 > k0) between t0 and t1."""
    return lambda t: (0.0, 0.0, 0.0, k0 + (k1 - k0) * _ramp(t, t0, t1))


def swipe(dx: float, t0: float, t1: float, back: tuple[float, float] | None = None) -> Motion:
    """Moves dx palm widths between t0 and t1 (and back again in the interval `back`)."""
    def m(t: float):
        x = dx * _ramp(t, t0, t1) - (dx * _ramp(t, *back) if back else 0.0)
        return (x - dx / 2, 0.0, 0.0, 1.0)
    return m


def visit(wave_hz: float = 1.5, wave_s: float = 2.0, drag: float = 2.0, push_at: float | None = None,
          push_s: float = 0.5, push_k: float = 1.8) -> Motion:
    """A whole visit: rest, wave, drag sideways (slowly, there and back), rest, push."""
    w0, w1 = 0.3, 0.3 + wave_s
    d0, d1 = w1 + 0.2, w1 + 2.6
    p0 = push_at if push_at is not None else d1 + 0.5

    def m(t: float):
        x, rot = 0.0, 0.0
        if w0 <= t <= w1:
            ph = math.sin(2 * math.pi * wave_hz * (t - w0))
            x, rot = 0.8 * ph, 10 * ph
        u = _ramp(t, d0, d1)
        x += drag * math.sin(math.pi * u)  # out and back in one smooth arc
        k = 1.0 + (push_k - 1.0) * _ramp(t, p0, p0 + push_s)
        return (x, -0.3 * math.sin(math.pi * u), rot, k)
    return m


@dataclass
class ClipSpec:
    name: str
    still: str  # file name in media/stills
    background: str  # file name in media/clips
    motion: Motion
    seconds: float
    truth: list[tuple[str, float]]  # expected (gesture, onset s)
    base_pw: float = 80.0
    centre: tuple[float, float] = (320, 260)
    notes: str = ""
    extra: dict = field(default_factory=dict)
