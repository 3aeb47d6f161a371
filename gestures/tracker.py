"""MediaPipe hand tracker, offline.

Uses the Tasks HandLandmarker in VIDEO mode, fed a model bundle built in memory from the two
.tflite files that ship inside the mediapipe 0.10.21 wheel (palm detector + full landmark model);
nothing is downloaded. If the Tasks API cannot be built, the legacy mp.solutions.hands graph with
the same weights is used instead. Build one tracker per process and close it.
"""

from __future__ import annotations

import io
import logging
import zipfile
from pathlib import Path

import numpy as np

from gestures.types import Frame, HandObservation

log = logging.getLogger(__name__)


class TrackerError(RuntimeError):
    pass


def model_files() -> tuple[Path, Path]:
    """The palm detector and landmark model inside the installed mediapipe wheel."""
    try:
        import mediapipe as mp
    except ImportError as e:
        raise TrackerError(f"mediapipe is not installed ({e}); run scripts/setup.sh") from None
    root = Path(mp.__file__).parent / "modules"
    det = root / "palm_detection" / "palm_detection_full.tflite"
    lmk = root / "hand_landmark" / "hand_landmark_full.tflite"
    for p in (det, lmk):
        if not p.is_file():
            raise TrackerError(f"model file {p} missing: install mediapipe==0.10.21 (it ships the models)")
    return det, lmk


def model_bundle() -> bytes:
    """A HandLandmarker .task bundle (a zip of the two models under the names Tasks expects)."""
    det, lmk = model_files()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
        z.write(det, "hand_detector.tflite")
        z.write(lmk, "hand_landmarks_detector.tflite")
    return buf.getvalue()


def _dedupe(hands: list[HandObservation]) -> list[HandObservation]:
    """Drops a hand reported twice (same palm, overlapping), keeping the higher score."""
    out: list[HandObservation] = []
    for h in sorted(hands, key=lambda h: -h.score):
        if all(np.linalg.norm(h.palm_center_px - o.palm_center_px) > 0.5 * max(h.palm_width, o.palm_width)
               for o in out):
            out.append(h)
    return out


def observe_frame(tracker, frame: Frame) -> list[HandObservation]:
    """A frame's hands: the recorded ones, none without a picture, else what the tracker sees."""
    if frame.hands is not None:
        return frame.hands
    if frame.image is None:
        return []
    return tracker.observe_image(frame.image, frame.t)


class HandTracker:
    """tracker.observe(frame) -> list[HandObservation] (up to num_hands, duplicates removed).

    Frames that already carry hands (landmark recordings) are passed through untouched.
    Timestamps given to MediaPipe come from frame.t and are forced strictly increasing.
    """

    def __init__(self, num_hands: int = 2, min_detection: float = 0.5, min_presence: float = 0.5,
                 min_tracking: float = 0.5, prefer: str = "tasks") -> None:
        self.num_hands = num_hands
        self._last_ms = -1
        self._tasks = self._legacy = None
        self.api = ""
        if prefer == "tasks":
            try:
                self._tasks = self._build_tasks(num_hands, min_detection, min_presence, min_tracking)
                self.api = "tasks"
            except TrackerError:
                raise
            except Exception as e:  # any failure of the Tasks runtime: fall back to the legacy graph
                log.warning("Tasks HandLandmarker unavailable (%s); using legacy mp.solutions.hands", e)
        if self._tasks is None:
            self._legacy = self._build_legacy(num_hands, min_detection, min_tracking)
            self.api = "legacy"
        log.debug("hand tracker: %s API", self.api)

    @staticmethod
    def _build_tasks(num_hands, min_detection, min_presence, min_tracking):
        from mediapipe.tasks.python import vision
        from mediapipe.tasks.python.core.base_options import BaseOptions

        opts = vision.HandLandmarkerOptions(
            base_options=BaseOptions(model_asset_buffer=model_bundle()),
            running_mode=vision.RunningMode.VIDEO,
            num_hands=num_hands,
            min_hand_detection_confidence=min_detection,
            min_hand_presence_confidence=min_presence,
            min_tracking_confidence=min_tracking,
        )
        return vision.HandLandmarker.create_from_options(opts)

    @staticmethod
    def _build_legacy(num_hands, min_detection, min_tracking):
        model_files()
        import mediapipe as mp

        return mp.solutions.hands.Hands(static_image_mode=False, max_num_hands=num_hands, model_complexity=1,
                                        min_detection_confidence=min_detection,
                                        min_tracking_confidence=min_tracking)

    def observe(self, frame: Frame) -> list[HandObservation]:
        return observe_frame(self, frame)

    def observe_image(self, bgr: np.ndarray, t: float) -> list[HandObservation]:
        """Tracks hands in one BGR image taken at time t (seconds)."""
        import cv2
        import mediapipe as mp

        if self._tasks is None and self._legacy is None:
            raise TrackerError("tracker is closed")
        rgb = np.ascontiguousarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
        size = (rgb.shape[1], rgb.shape[0])
        ms = max(int(round(t * 1000.0)), self._last_ms + 1)  # VIDEO mode needs strictly increasing times
        self._last_ms = ms
        hands = []
        if self._tasks is not None:
            r = self._tasks.detect_for_video(mp.Image(image_format=mp.ImageFormat.SRGB, data=rgb), ms)
            for lm, wl, hd in zip(r.hand_landmarks, r.hand_world_landmarks, r.handedness, strict=False):
                hands.append(HandObservation(
                    np.array([(p.x, p.y, p.z) for p in lm]), np.array([(p.x, p.y, p.z) for p in wl]),
                    size, hd[0].category_name, float(hd[0].score)))
        else:
            r = self._legacy.process(rgb)
            for lm, wl, hd in zip(r.multi_hand_landmarks or [], r.multi_hand_world_landmarks or [],
                                  r.multi_handedness or [], strict=False):
                c = hd.classification[0]
                # the legacy graph assumes a mirrored image: swap to match the Tasks labels
                label = {"Left": "Right", "Right": "Left"}.get(c.label, c.label)
                hands.append(HandObservation(
                    np.array([(p.x, p.y, p.z) for p in lm.landmark]),
                    np.array([(p.x, p.y, p.z) for p in wl.landmark]), size, label, float(c.score)))
        return _dedupe(hands)

    def close(self) -> None:
        if self._tasks is not None:
            self._tasks.close()
            self._tasks = None
        if self._legacy is not None:
            self._legacy.close()
            self._legacy = None

    def __enter__(self) -> HandTracker:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
