"""Frame sources behind one interface: webcam, video file, landmark recording.

    src = open_source("webcam:0" | "clip.mp4" | "visit.jsonl")
    for frame in src: ...      # Frame(index, t, image BGR | None, hands | None)
    src.fps, src.size, src.is_live; src.close()

Video and recording times come from the frame index and the file's fps (or the recording), never
from the wall clock, so a replay is the same every time.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np

from gestures import camera
from gestures.camera import CameraSettings
from gestures.recording import iter_recording
from gestures.types import Frame

log = logging.getLogger(__name__)

VIDEO_EXTS = {".mp4", ".avi", ".mkv", ".mov", ".webm", ".gif", ".m4v", ".mpg", ".mpeg"}


class SourceError(ValueError):
    """A source that cannot be opened or read; the message says which and why."""


class Source:
    fps: float = 30.0
    size: tuple[int, int] = (0, 0)
    is_live: bool = False
    name: str = ""

    def __iter__(self) -> Iterator[Frame]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __enter__(self) -> Source:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class VideoSource(Source):
    def __init__(self, path: str) -> None:
        import cv2

        p = Path(path)
        if not p.is_file():
            raise SourceError(f"video {path} not found")
        self.name = str(p)
        self._cap = cv2.VideoCapture(str(p))
        if not self._cap.isOpened():
            raise SourceError(f"cannot open video {path} (not a video, or an unsupported codec)")
        ok, first = self._cap.read()
        if not ok or first is None:
            self._cap.release()
            raise SourceError(f"video {path} has no readable frames (corrupt or empty)")
        self._first = first
        fps = float(self._cap.get(cv2.CAP_PROP_FPS) or 0.0)
        if not (0.5 <= fps <= 240.0):
            log.warning("%s: implausible fps %.3g reported, using 30", p.name, fps)
            fps = 30.0
        self.fps = fps
        self.size = (int(first.shape[1]), int(first.shape[0]))

    def __iter__(self) -> Iterator[Frame]:
        if self._first is None:
            raise SourceError(f"video {self.name} can be read only once")
        img, self._first = self._first, None
        i = 0
        while img is not None:
            yield Frame(index=i, t=i / self.fps, image=img)
            i += 1
            ok, img = self._cap.read()
            if not ok:
                img = None

    def close(self) -> None:
        self._cap.release()


class RecordingSource(Source):
    def __init__(self, path: str) -> None:
        self.name = str(path)
        self.header, self._frames = iter_recording(path)
        self.fps = float(self.header["fps"])
        self.size = (int(self.header["image_size"][0]), int(self.header["image_size"][1]))

    def __iter__(self) -> Iterator[Frame]:
        yield from self._frames


class WebcamSource(Source):
    """A live camera. A reader thread keeps only the newest frame (capture buffer of one), so the
    consumer never gets old frames; a camera that stops delivering, or keeps delivering the very
    same image (some drivers repeat the last frame after an unplug), is reopened.
    Times are seconds on the monotonic clock since the source opened.
    """

    is_live = True

    def __init__(self, index: int, width: int | None = None, height: int | None = None, *,
                 stale_s: float = 2.0, same_frames: int = 60, capture=None,
                 settings: CameraSettings | None = None) -> None:
        """stale_s: no new frame for this long means reconnect; same_frames: that many identical
        frames in a row count as no new frame. capture: factory(index) -> a cv2.VideoCapture-like
        object (tests). settings: size, exposure and gain, applied at every (re)open (default:
        those given to configure_cameras, else 640x480 and the camera's own exposure)."""
        settings = settings or _camera_defaults
        if width or height:
            settings = replace(settings, size=(width or settings.size[0], height or settings.size[1]))
        self.index, self.settings = index, settings
        self.name = f"webcam:{index}"
        self.stale_s, self.same_frames = stale_s, same_frames
        self._capture = capture
        self.reconnects = 0
        self._cap = self._open()
        ok, img = self._cap.read()
        if not ok or img is None:
            self._cap.release()
            raise SourceError(f"camera {index} opened but gives no frames")
        self.size = (int(img.shape[1]), int(img.shape[0]))
        self._t0 = time.monotonic()
        self._lock = threading.Condition()
        self._latest: tuple[float, np.ndarray] | None = (0.0, img)
        self._seq = 1
        self._stop = False
        self._thread = threading.Thread(target=self._reader, name=f"webcam{index}", daemon=True)
        self._thread.start()

    def _open(self):
        import cv2

        cap = self._capture(self.index) if self._capture else cv2.VideoCapture(self.index)
        if not cap.isOpened():
            raise SourceError(f"cannot open camera {self.index} (none attached, or busy)")
        cap.set(cv2.CAP_PROP_BUFFERSIZE, 1)
        for line in camera.apply(cap, self.settings):
            log.info("camera %d: %s", self.index, line)
        fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.fps = fps if 1.0 <= fps <= 240.0 else 30.0
        return cap

    def _reader(self) -> None:
        last_new, same, prev = time.monotonic(), 0, None
        while not self._stop:
            ok, img = self._cap.read()
            now = time.monotonic()
            if ok and img is not None:
                same = same + 1 if prev is not None and np.array_equal(img, prev) else 0
                prev = img
                if same < self.same_frames:
                    last_new = now
                    with self._lock:
                        self._latest = (now - self._t0, img)
                        self._seq += 1
                        self._lock.notify_all()
            else:
                time.sleep(0.01)
            if now - last_new > self.stale_s:
                log.warning("camera %d stale for %.1f s: reconnecting", self.index, now - last_new)
                self.reconnects += 1
                self._cap.release()
                try:
                    self._cap = self._open()
                except SourceError as e:
                    log.warning("%s; retrying", e)
                    time.sleep(1.0)
                last_new, same, prev = time.monotonic(), 0, None

    def __iter__(self) -> Iterator[Frame]:
        seen, i, last_t = 0, 0, -1.0
        while not self._stop:
            with self._lock:
                while self._seq == seen and not self._stop:
                    self._lock.wait(timeout=0.5)
                if self._stop or self._latest is None:
                    return
                seen = self._seq
                t, img = self._latest
            if t <= last_t:
                continue
            last_t = t
            yield Frame(index=i, t=t, image=img)
            i += 1

    def close(self) -> None:
        self._stop = True
        with self._lock:
            self._lock.notify_all()
        self._thread.join(timeout=2.0)
        self._cap.release()


_camera_defaults = CameraSettings()


def camera_defaults() -> CameraSettings:
    """The settings cameras opened now get (configure_cameras)."""
    return _camera_defaults


def configure_cameras(settings: CameraSettings) -> None:
    """Size, exposure and gain for every camera opened from now on (a scene's [gestures] keys)."""
    global _camera_defaults
    _camera_defaults = settings


class ArraySource(Source):
    """Frames held in memory (generated clips, tests)."""

    def __init__(self, images: list[np.ndarray], fps: float, name: str = "frames") -> None:
        if not images:
            raise SourceError(f"{name}: no frames")
        self._images, self.fps, self.name = images, float(fps), name
        self.size = (int(images[0].shape[1]), int(images[0].shape[0]))

    def __iter__(self) -> Iterator[Frame]:
        for i, img in enumerate(self._images):
            yield Frame(index=i, t=i / self.fps, image=img)


def open_source(spec: str) -> Source:
    """Opens "webcam:N", a video file or a .jsonl landmark recording."""
    spec = str(spec)
    if spec.startswith("webcam:"):
        try:
            idx = int(spec.split(":", 1)[1])
        except ValueError:
            raise SourceError(f"bad camera spec {spec!r}: use webcam:N, e.g. webcam:0") from None
        return WebcamSource(idx)
    p = Path(spec)
    if p.suffix.lower() == ".jsonl":
        return RecordingSource(spec)
    if not p.exists():
        raise SourceError(f"source {spec} not found")
    if p.suffix.lower() not in VIDEO_EXTS:
        kinds = ", ".join(sorted(VIDEO_EXTS))
        raise SourceError(f"source {spec}: unknown kind (want webcam:N, a video ({kinds}) or .jsonl)")
    return VideoSource(spec)
