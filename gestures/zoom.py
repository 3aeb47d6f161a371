"""Small hands across the hall: MediaPipe's landmarker plus a zoomed second look.

A visitor 1.5-2.5 m from a 640x480 camera shows a palm of 20-40 px; the palm detector sees the
picture at 192x192, where that is 6-12 px, too small to find. So the camera captures at its
best useful size (e.g. 1280x720) and

- the main landmarker tracks on the picture scaled to 640 wide, as before;
- while it sees no hand, it takes turns with a scan (`scan_every` main frames, then one tile):
  one tile of the full-size picture (a grid of overlapping squares, the middle band first) is
  cut out, enlarged to `zoom_px` and given to a second landmarker, so each frame still runs one
  palm detection;
- once that finds a hand, it follows it in its own square (`follow_palms` palm widths, centred
  on the palm, at full resolution), so the hand stays large for the landmark model and the main
  landmarker rests until the hand is lost (a hand handed back to it mid-push came out small
  again, as a fresh detection does, and the push was missed); every `recheck_every`-th frame the
  main one looks for a larger hand and takes over if it finds one.

Landmarks come back in the full picture's normalised coordinates. `stats` counts frames per
mode for the cost report.
"""

from __future__ import annotations

import math

import numpy as np

from gestures.tracker import HandTracker, observe_frame
from gestures.types import Frame, HandObservation


def tiles(size: tuple[int, int], side: int, overlap: float = 0.2) -> list[tuple[int, int, int]]:
    """Squares (x0, y0, side) covering a picture of `size`, overlapping by about `overlap`."""
    W, H = size
    side = min(side, W, H)
    out = []
    ny = max(1, math.ceil((H - overlap * side) / ((1 - overlap) * side)))
    nx = max(1, math.ceil((W - overlap * side) / ((1 - overlap) * side)))
    for j in range(ny):
        y0 = 0 if ny == 1 else round(j * (H - side) / (ny - 1))
        for i in range(nx):
            x0 = 0 if nx == 1 else round(i * (W - side) / (nx - 1))
            out.append((x0, y0, side))
    # the middle band first: that is where a visitor's hand is
    return sorted(out, key=lambda r: abs(r[1] + r[2] / 2 - H / 2) + 0.25 * abs(r[0] + r[2] / 2 - W / 2))


def from_crop(h: HandObservation, x0: float, y0: float, side: float,
              size: tuple[int, int]) -> HandObservation:
    """A hand found in a square crop, in the full picture's normalised coordinates."""
    W, H = size
    lm = h.landmarks.copy()
    lm[:, 0] = (x0 + lm[:, 0] * side) / W
    lm[:, 1] = (y0 + lm[:, 1] * side) / H
    lm[:, 2] = lm[:, 2] * side / W
    return HandObservation(lm, h.world, size, h.handedness, h.score)


class ZoomTracker:
    """tracker.observe(frame) -> list[HandObservation], like HandTracker, for small far hands."""

    def __init__(self, num_hands: int = 2, main_width: int = 640, tile_px: int = 360, zoom_px: int = 256,
                 scan_every: int = 1, follow_palms: float = 5.0, recheck_every: int = 15,
                 keep_lost: int = 4) -> None:
        self.main = HandTracker(num_hands=num_hands)
        self.zoom = HandTracker(num_hands=1)
        self.api = f"{self.main.api}+zoom"
        self.main_width, self.tile_px, self.zoom_px = main_width, tile_px, zoom_px
        self.scan_every, self.follow_palms = scan_every, follow_palms
        self.recheck_every, self.keep_lost = recheck_every, keep_lost
        self._roi: tuple[float, float, float] | None = None  # followed square (x0, y0, side), full px
        self._lost = 0
        self._main_had_hand = False
        self._n = 0
        self._tile = 0
        self.stats = {"main": 0, "scan": 0, "follow": 0}

    def observe(self, frame: Frame) -> list[HandObservation]:
        return observe_frame(self, frame)

    def observe_image(self, bgr: np.ndarray, t: float) -> list[HandObservation]:
        self._n += 1
        size = (bgr.shape[1], bgr.shape[0])
        if self._roi is not None:
            if self.recheck_every and self._n % self.recheck_every == 0:
                near = self._main(bgr, t)
                if near and max(h.palm_width for h in near) >= self._roi[2] / self.follow_palms:
                    self._roi = None  # a nearer (larger) hand: the main landmarker takes over
                    self._main_had_hand = True
                    return near
            hands = self._follow(bgr, t, size)
            if hands or self._roi is not None:
                return hands
        # while nothing is tracked, the main landmarker and the scan take turns: one palm
        # detection a frame, the same cost as the main landmarker alone
        if self._main_had_hand or self._n % (self.scan_every + 1):
            hands = self._main(bgr, t)
            self._main_had_hand = bool(hands)
            return hands
        return self._scan(bgr, t, size)

    def _main(self, bgr: np.ndarray, t: float) -> list[HandObservation]:
        import cv2

        self.stats["main"] += 1
        h, w = bgr.shape[:2]
        small = bgr
        if w > self.main_width:
            small = cv2.resize(bgr, (self.main_width, round(h * self.main_width / w)),
                               interpolation=cv2.INTER_AREA)
        found = self.main.observe_image(small, t)
        return [HandObservation(o.landmarks, o.world, (w, h), o.handedness, o.score) for o in found]

    def _look(self, bgr: np.ndarray, t: float, roi: tuple[float, float, float]) -> list[HandObservation]:
        """The zoom landmarker on one square of the full picture (clamped inside it)."""
        import cv2

        H, W = bgr.shape[:2]
        x0, y0, side = roi
        side = min(side, W, H)
        x0, y0 = min(max(x0, 0.0), W - side), min(max(y0, 0.0), H - side)
        M = np.array([[self.zoom_px / side, 0, -x0 * self.zoom_px / side],
                      [0, self.zoom_px / side, -y0 * self.zoom_px / side]])
        crop = cv2.warpAffine(bgr, M, (self.zoom_px, self.zoom_px), flags=cv2.INTER_LINEAR)
        found = self.zoom.observe_image(crop, t)
        return [from_crop(o, x0, y0, side, (W, H)) for o in found]

    def _scan(self, bgr: np.ndarray, t: float, size: tuple[int, int]) -> list[HandObservation]:
        self.stats["scan"] += 1
        grid = tiles(size, round(self.tile_px * size[1] / 720))
        x0, y0, side = grid[self._tile % len(grid)]
        self._tile += 1
        found = self._look(bgr, t, (x0, y0, side))
        if found:
            self._roi = self._square(found[0], size)
            self._lost = 0
        return found

    def _follow(self, bgr: np.ndarray, t: float, size: tuple[int, int]) -> list[HandObservation]:
        self.stats["follow"] += 1
        found = self._look(bgr, t, self._roi)
        if not found:
            self._lost += 1
            if self._lost > self.keep_lost:
                self._roi = None  # gone: back to the main landmarker and the scan
            return []
        self._lost = 0
        hand = found[0]
        # followed until lost, however large it grows: handing a hand over to the main landmarker
        # means a fresh detection (first sizes small), which broke pushes in the middle
        self._roi = self._square(hand, size)
        return found

    def _square(self, hand: HandObservation, size: tuple[int, int]) -> tuple[float, float, float]:
        """The square to follow a hand in: centred between palm and fingertips, follow_palms wide."""
        px = hand.pixels
        c = 0.5 * (hand.palm_center_px + px[[8, 12, 16, 20]].mean(axis=0))
        side = max(self.follow_palms * hand.palm_width, 96.0 * size[1] / 720)
        return float(c[0] - side / 2), float(c[1] - side / 2), float(side)

    def close(self) -> None:
        self.main.close()
        self.zoom.close()

    def __enter__(self) -> ZoomTracker:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
