"""What a camera makes of a composited scene: motion blur over the exposure, light and gain,
sensor noise, JPEG and focus blur; and a background scene moved farther away. Needs cv2.

Used by the generated tuning sets (tuning.py). The hand is warped only inside its own bounding
box, so a frame costs about the same at 1280x720 as at 640x480.
"""

from __future__ import annotations

import cv2
import numpy as np

from gestures import synth

SUBFRAMES = 6  # samples of the hand's motion within one long exposure


def fit_background(img: np.ndarray, size: tuple[int, int], scene_scale: float = 1.0) -> np.ndarray:
    """The background frame cropped to the capture's aspect and resized; scene_scale < 1 shrinks
    the scene (people farther away) onto a blurred, enlarged copy of itself."""
    W, H = size
    h, w = img.shape[:2]
    if w * H > h * W:  # too wide: crop the sides
        cw = int(round(h * W / H))
        img = img[:, (w - cw) // 2:(w - cw) // 2 + cw]
    else:
        ch = int(round(w * H / W))
        img = img[(h - ch) // 2:(h - ch) // 2 + ch]
    out = cv2.resize(img, size, interpolation=cv2.INTER_LINEAR)
    if scene_scale < 1.0:
        small = cv2.resize(out, (int(W * scene_scale), int(H * scene_scale)), interpolation=cv2.INTER_AREA)
        # blurred at a quarter of the size: the same look at a fraction of the cost
        out = cv2.resize(cv2.GaussianBlur(cv2.resize(out, (W // 4, H // 4)), (0, 0), 1.5), size)
        y0, x0 = (H - small.shape[0]) // 2, (W - small.shape[1]) // 2
        out[y0:y0 + small.shape[0], x0:x0 + small.shape[1]] = small
    return out


def _paste(dst: np.ndarray, acc_a: np.ndarray, patch: synth.HandPatch, M: np.ndarray,
           w: float) -> tuple[int, int, int, int] | None:
    """Adds w x (the warped hand, premultiplied) into dst and w x alpha into acc_a, in its box
    only; returns the box (x0, y0, x1, y1)."""
    ph, pw = patch.image.shape[:2]
    corners = np.array([[0, 0, 1], [pw, 0, 1], [0, ph, 1], [pw, ph, 1]], np.float64) @ M.T
    H, W = dst.shape[:2]
    lo, hi = np.floor(corners[:, :2].min(axis=0)) - 1, np.ceil(corners[:, :2].max(axis=0)) + 1
    x0, y0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
    x1, y1 = min(int(hi[0]), W), min(int(hi[1]), H)
    if x1 <= x0 or y1 <= y0:
        return None
    Ms = M.copy()
    Ms[:, 2] -= (x0, y0)
    box = (x1 - x0, y1 - y0)
    img = cv2.warpAffine(patch.image, Ms, box, flags=cv2.INTER_AREA if M[0, 0] ** 2 + M[0, 1] ** 2 < 1
                         else cv2.INTER_LINEAR).astype(np.float32)
    a = cv2.warpAffine(patch.alpha, Ms, box, flags=cv2.INTER_LINEAR)[..., None]
    dst[y0:y1, x0:x1] += w * img * a
    acc_a[y0:y1, x0:x1] += w * a
    return x0, y0, x1, y1


def compose(patch: synth.HandPatch, bg: np.ndarray, motion: synth.Motion, t: float, exposure: float,
            centre: tuple[float, float], base_pw: float, visible_from: float = 0.0) -> np.ndarray:
    """One frame (float32 BGR): the hand's motion averaged over [t - exposure, t]."""
    H, W = bg.shape[:2]
    n = SUBFRAMES if exposure > 1 / 100 else 1
    hand = np.zeros((H, W, 3), np.float32)
    alpha = np.zeros((H, W, 1), np.float32)
    boxes = []
    for k in range(n):
        tk = t - exposure * (n - 1 - k) / max(n - 1, 1)
        if tk < visible_from:
            continue
        dx, dy, rot, s = motion(tk)
        rise = 3.0 * max(0.0, 1.0 - (tk - visible_from) / 0.25) if visible_from > 0 else 0.0
        M = synth._affine(patch, (centre[0] * W, centre[1] * H), base_pw, (dx, dy + rise, rot, s))
        boxes.append(_paste(hand, alpha, patch, M, 1.0 / n))
    out = bg.astype(np.float32)
    boxes = [b for b in boxes if b is not None]
    if boxes:  # blend only where the hand went
        x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
        x1, y1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
        out[y0:y1, x0:x1] = out[y0:y1, x0:x1] * (1.0 - alpha[y0:y1, x0:x1]) + hand[y0:y1, x0:x1]
    return out


def develop(img: np.ndarray, look: dict, rng: np.random.Generator) -> np.ndarray:
    """Light, focus, noise and JPEG of a float32 frame -> uint8 BGR."""
    scale = img.shape[0] / 480.0
    if look.get("defocus", 0.0) > 0:
        img = cv2.GaussianBlur(img, (0, 0), look["defocus"] * scale)
    img = img * float(look.get("light", 1.0))  # a new array: the steps below work in place
    sigma = float(look.get("noise", 0.0))
    if sigma > 0:
        # OpenCV's generator (seeded from rng): ten times faster than numpy's for a whole frame
        cv2.setRNGSeed(int(rng.integers(2**31)))
        noise = np.empty((img.shape[0], img.size // img.shape[0]), np.float32)  # one channel: every value
        cv2.randn(noise, 0.0, sigma)
        np.add(img, noise.reshape(img.shape), out=img)
    # round and clip in place: the same values as np.clip(img + 0.5, 0, 255), which took half
    # of a 1280x720 frame's rendering
    np.add(img, 0.5, out=img)
    np.minimum(img, 255, out=img)
    np.maximum(img, 0, out=img)
    out = img.astype(np.uint8)
    q = int(look.get("jpeg", 0))
    if q > 0:
        ok, buf = cv2.imencode(".jpg", out, [cv2.IMWRITE_JPEG_QUALITY, q])
        out = cv2.imdecode(buf, cv2.IMREAD_COLOR) if ok else out
    return out


def degrade_clip(frames: list[np.ndarray], size: tuple[int, int], look: dict, scene_scale: float,
                 seed: int) -> list[np.ndarray]:
    """A real clip as the set's camera would see it (for the signer negatives)."""
    rng = np.random.default_rng(seed)
    return [develop(fit_background(f, size, scene_scale).astype(np.float32), look, rng) for f in frames]
