"""HUD overlay drawn on a finished frame (2D, OpenCV): status lines, the followed hand's skeleton
and a hint for the visitor. Kept apart from the ray tracer; no Taichi here."""

from __future__ import annotations

import cv2
import numpy as np

# Bones between MediaPipe's 21 hand landmarks (wrist 0; thumb 1-4; index 5-8; middle 9-12;
# ring 13-16; little finger 17-20) and across the palm.
HAND_BONES = (
    (0, 1), (1, 2), (2, 3), (3, 4),
    (0, 5), (5, 6), (6, 7), (7, 8),
    (9, 10), (10, 11), (11, 12),
    (13, 14), (14, 15), (15, 16),
    (0, 17), (17, 18), (18, 19), (19, 20),
    (5, 9), (9, 13), (13, 17),
)
FONT = cv2.FONT_HERSHEY_SIMPLEX


def _scale(img: np.ndarray) -> float:
    return max(0.35, img.shape[0] / 720.0)


def _panel(img: np.ndarray, x0: int, y0: int, x1: int, y1: int, alpha: float = 0.55) -> None:
    """Darken a rectangle in place so text on it stays readable over a bright sky."""
    x0, y0 = max(0, x0), max(0, y0)
    x1, y1 = min(img.shape[1], x1), min(img.shape[0], y1)
    if x0 < x1 and y0 < y1:
        region = img[y0:y1, x0:x1]
        region[:] = (region.astype(np.float32) * (1.0 - alpha)).astype(np.uint8)


def draw_hud(img: np.ndarray, lines: list[str], skeleton=None, hint: str | None = None) -> np.ndarray:
    """Draw on img (H, W, 3) uint8 RGB in place and return it.

    lines: status text, top left (frame rate, state, ...).
    skeleton: a list of (21, 2) landmark arrays in [0, 1] image coordinates (x right, y down).
    hint: one line centred at the bottom, for the visitor.
    """
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise ValueError(f"draw_hud: expected an (H, W, 3) uint8 image, got {img.shape} {img.dtype}")
    h, w = img.shape[:2]
    s = _scale(img)
    thick = max(1, int(round(s * 1.5)))
    if skeleton is not None:
        for hand in skeleton:
            pts = np.asarray(hand, np.float64)
            if pts.shape != (21, 2) or not np.isfinite(pts).all():
                continue
            px = np.round(pts * [w, h]).astype(np.int32)
            for a, b in HAND_BONES:
                pa, pb = tuple(map(int, px[a])), tuple(map(int, px[b]))
                cv2.line(img, pa, pb, (255, 255, 255), thick + 1, cv2.LINE_AA)  # outline
                cv2.line(img, pa, pb, (40, 160, 255), thick, cv2.LINE_AA)
            for p in px:
                cv2.circle(img, (int(p[0]), int(p[1])), thick + 2, (255, 80, 40), -1, cv2.LINE_AA)
    if lines:
        fs = 0.5 * s
        line_h = int(round(22 * s))
        widths = [cv2.getTextSize(t, FONT, fs, thick)[0][0] for t in lines]
        pad = int(round(8 * s))
        _panel(img, 0, 0, max(widths) + 2 * pad, pad + line_h * len(lines) + pad // 2)
        for i, t in enumerate(lines):
            y = pad + line_h * (i + 1) - int(6 * s)
            cv2.putText(img, t, (pad, y), FONT, fs, (255, 255, 255), thick, cv2.LINE_AA)
    if hint:
        fs = 0.8 * s
        (tw, th), base = cv2.getTextSize(hint, FONT, fs, thick + 1)
        x = max(0, (w - tw) // 2)
        y = h - int(round(24 * s))
        pad = int(round(10 * s))
        _panel(img, x - pad, y - th - pad, x + tw + pad, y + base + pad)
        cv2.putText(img, hint, (x, y), FONT, fs, (255, 255, 255), thick + 1, cv2.LINE_AA)
    return img
