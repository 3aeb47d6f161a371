"""HUD overlay drawn on a finished frame (2D, OpenCV): status lines, hand feedback and a hint for
the visitor. Kept apart from the ray tracer; no Taichi here.

Nothing of the overlay covers the water: the renderer reports the screen rectangle of the water
and the container (`Renderer.keep_clear`), and each panel goes to the first corner or edge slot
that stays clear of it and of the panels already placed, shrinking when no slot fits, and left out
when even the smallest size does not. The hand feedback is an inset: the mirrored camera picture
(or a dark panel when the hands come from a recording) with the followed hand's skeleton, framed
in the colour of the interaction's state.
"""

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
STATE_COLOURS = {"idle": (170, 170, 170), "engaged": (60, 205, 95), "released": (255, 150, 40)}
INSET_WIDTH = 0.2  # of the picture's width
SHRINK = (1.0, 0.75, 0.55)  # sizes tried in turn when no slot fits
SLOTS = {  # preferred places, first that fits wins
    "hint": ("bottom", "top", "bottom-left", "bottom-right", "top-left", "top-right"),
    "inset": ("top-right", "top-left", "bottom-right", "bottom-left", "right", "left"),
    "status": ("top-left", "top-right", "bottom-left", "bottom-right", "left", "right"),
}

Box = tuple[int, int, int, int]  # x0, y0, x1, y1 (end exclusive)


def _scale(img: np.ndarray) -> float:
    return max(0.35, img.shape[0] / 720.0)


def fitted_rect(rect, size: tuple[int, int]) -> Box:
    """A rectangle of a picture (x0, y0, x1, y1, width, height) in an image of `size` (w, h) that
    shows the picture scaled to fit, centred with bars (as app.sinks.fit does)."""
    x0, y0, x1, y1, pw, ph = rect
    w, h = size
    s = min(w / pw, h / ph)
    nw, nh = max(1, round(pw * s)), max(1, round(ph * s))
    ox, oy = (w - nw) // 2, (h - nh) // 2
    sx, sy = nw / pw, nh / ph
    return (ox + int(np.floor(x0 * sx)), oy + int(np.floor(y0 * sy)),
            ox + int(np.ceil(x1 * sx)), oy + int(np.ceil(y1 * sy)))


def _overlaps(a: Box, b: Box) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _slot(name: str, w: int, h: int, bw: int, bh: int, m: int) -> Box:
    x = {"left": m, "right": w - m - bw}.get(name.split("-")[-1], (w - bw) // 2)
    if name in ("left", "right"):
        y = (h - bh) // 2
    else:
        y = m if name.startswith("top") else h - m - bh
    return x, y, x + bw, y + bh


def place(kind: str, size_at, shape: tuple[int, int], taken: list[Box],
          margin: int) -> tuple[Box, float] | None:
    """The first slot for a panel of `kind` that is inside the picture and clear of `taken`:
    (box, scale), trying the SHRINK scales in turn; size_at(scale) -> (width, height)."""
    h, w = shape
    for s in SHRINK:
        bw, bh = size_at(s)
        for name in SLOTS[kind]:
            box = _slot(name, w, h, bw, bh, margin)
            inside = box[0] >= 0 and box[1] >= 0 and box[2] <= w and box[3] <= h
            if inside and not any(_overlaps(box, t) for t in taken):
                return box, s
    return None


def _panel(img: np.ndarray, box: Box, alpha: float = 0.55) -> None:
    """Darken a rectangle in place so text on it stays readable over a bright backdrop."""
    x0, y0, x1, y1 = box
    region = img[y0:y1, x0:x1]
    region[:] = (region.astype(np.float32) * (1.0 - alpha)).astype(np.uint8)


def _text_size(lines: list[str], fs: float, thick: int, s: float) -> tuple[int, int]:
    pad = int(round(8 * s))
    width = max(cv2.getTextSize(t, FONT, fs, thick)[0][0] for t in lines)
    return width + 2 * pad, pad + int(round(22 * s)) * len(lines) + pad // 2


def _draw_text(img: np.ndarray, box: Box, lines: list[str], fs: float, thick: int, s: float) -> None:
    _panel(img, box)
    pad = int(round(8 * s))
    line_h = int(round(22 * s))
    for i, t in enumerate(lines):
        y = box[1] + pad + line_h * (i + 1) - int(6 * s)
        cv2.putText(img, t, (box[0] + pad, y), FONT, fs, (255, 255, 255), thick, cv2.LINE_AA)


def _valid_hands(skeleton) -> list[np.ndarray]:
    hands = []
    for hand in skeleton or ():
        pts = np.asarray(hand, np.float64)
        if pts.shape == (21, 2) and np.isfinite(pts).all():
            hands.append(pts)
    return hands


def _draw_skeleton(img: np.ndarray, hand: np.ndarray, box: Box, thick: int) -> None:
    x0, y0, x1, y1 = box
    px = np.round(hand * [x1 - x0, y1 - y0] + [x0, y0]).astype(np.int32)
    for a, b in HAND_BONES:
        pa, pb = tuple(map(int, px[a])), tuple(map(int, px[b]))
        cv2.line(img, pa, pb, (255, 255, 255), thick + 1, cv2.LINE_AA)  # outline
        cv2.line(img, pa, pb, (40, 160, 255), thick, cv2.LINE_AA)
    for p in px:
        cv2.circle(img, (int(p[0]), int(p[1])), thick + 1, (255, 80, 40), -1, cv2.LINE_AA)


def _draw_inset(img: np.ndarray, box: Box, camera, hands: list[np.ndarray], state: str, s: float) -> None:
    """The mirrored camera picture (BGR, as the camera gives it) or a dark panel, the hands'
    skeletons on it (landmarks already mirrored), a frame and a label in the state's colour."""
    x0, y0, x1, y1 = box
    b = max(2, int(round(3 * s)))  # frame width
    inner = (x0 + b, y0 + b, x1 - b, y1 - b)
    colour = STATE_COLOURS.get(state, STATE_COLOURS["idle"])
    img[y0:y1, x0:x1] = colour
    iw, ih = inner[2] - inner[0], inner[3] - inner[1]
    if camera is not None:
        view = cv2.resize(cv2.flip(np.asarray(camera), 1), (iw, ih), interpolation=cv2.INTER_AREA)
        img[inner[1]:inner[3], inner[0]:inner[2]] = view[..., ::-1]
    else:
        img[inner[1]:inner[3], inner[0]:inner[2]] = (28, 32, 40)
    thick = max(1, int(round(s * 1.5)))
    for hand in hands:
        _draw_skeleton(img, hand, inner, thick)
    fs = 0.45 * s
    label = state.upper()
    (tw, th), base = cv2.getTextSize(label, FONT, fs, thick)
    lx, ly = inner[0] + b, inner[3] - b - base
    cv2.rectangle(img, (lx - b, ly - th - b), (lx + tw + b, ly + base), colour, -1)
    cv2.putText(img, label, (lx, ly), FONT, fs, (20, 20, 20), thick, cv2.LINE_AA)


def draw_hud(img: np.ndarray, lines: list[str], skeleton=None, hint: str | None = None, *,
             camera=None, state: str = "idle", keep_clear=None, inset: bool = True) -> np.ndarray:
    """Draw on img (H, W, 3) uint8 RGB in place and return it.

    lines: status text (frame rate, state, ...). skeleton: a list of (21, 2) landmark arrays in
    [0, 1] camera-image coordinates, mirrored (x right, y down). hint: one line for the visitor.
    camera: the camera's BGR frame for the inset, or None. state: idle | engaged | released.
    keep_clear: (x0, y0, x1, y1, width, height), the water's pixels in a width x height render of
    which img shows a scaled, centred copy (render.camera.ScreenRect); nothing is drawn there.
    inset: False draws no hand inset.
    """
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise ValueError(f"draw_hud: expected an (H, W, 3) uint8 image, got {img.shape} {img.dtype}")
    h, w = img.shape[:2]
    s = _scale(img)
    thick = max(1, int(round(s * 1.5)))
    margin = max(2, int(round(10 * s)))
    taken: list[Box] = []
    if keep_clear is not None:
        k = fitted_rect(keep_clear, (w, h))
        taken.append((k[0] - margin, k[1] - margin, k[2] + margin, k[3] + margin))
    if hint:
        def hint_size(sc: float) -> tuple[int, int]:
            return _text_size([hint], 0.8 * s * sc, thick + 1, s * sc)
        spot = place("hint", hint_size, (h, w), taken, margin)
        if spot is not None:
            taken.append(spot[0])
            _draw_text(img, spot[0], [hint], 0.8 * s * spot[1], thick + 1, s * spot[1])
    hands = _valid_hands(skeleton)
    if inset:
        aspect = 0.75 if camera is None else np.asarray(camera).shape[0] / max(1, np.asarray(camera).shape[1])
        iw = int(round(INSET_WIDTH * w))
        spot = place("inset", lambda sc: (int(iw * sc), int(iw * sc * aspect)), (h, w), taken, margin)
        if spot is not None:
            taken.append(spot[0])
            _draw_inset(img, spot[0], camera, hands, state, s * spot[1])
    if lines:
        def status_size(sc: float) -> tuple[int, int]:
            return _text_size(lines, 0.5 * s * sc, thick, s * sc)
        spot = place("status", status_size, (h, w), taken, margin)
        if spot is not None:
            _draw_text(img, spot[0], lines, 0.5 * s * spot[1], thick, s * spot[1])
    return img
