"""WebcamSource with a stand-in capture object: newest frame only, stale camera reconnects."""

import threading
import time

import numpy as np
import pytest

from gestures.sources import SourceError, WebcamSource


class FakeCapture:
    """Delivers numbered frames at ~200 fps; after `freeze_after` frames repeats the last one
    forever (what some drivers do after an unplug)."""

    opened = []

    def __init__(self, index, freeze_after=None):
        self.i, self.freeze_after = 0, freeze_after
        FakeCapture.opened.append(self)

    def isOpened(self):
        return True

    def set(self, *a):
        return True

    def get(self, prop):
        return 30.0

    def read(self):
        time.sleep(0.005)
        if self.freeze_after is None or self.i < self.freeze_after:
            self.i += 1
        img = np.zeros((48, 64, 3), np.uint8)
        img[0, 0, 0] = self.i % 256
        img[0, 1, 0] = self.i // 256
        return True, img

    def release(self):
        pass


def test_delivers_newest_frames_with_increasing_times():
    FakeCapture.opened = []
    src = WebcamSource(0, capture=lambda i: FakeCapture(i))
    try:
        got = []
        for fr in src:
            got.append((fr.t, int(fr.image[0, 0, 0]) + 256 * int(fr.image[0, 1, 0])))
            time.sleep(0.03)  # a slow consumer: frames in between are dropped, never queued
            if len(got) == 8:
                break
    finally:
        src.close()
    ts, ids = zip(*got, strict=True)
    assert all(b > a for a, b in zip(ts, ts[1:], strict=False))
    # stale frames are skipped, not queued: a queue would hand over every frame (gaps of 1); at
    # 200 frames/s against a 30 ms consumer the gap is about 6 (less on a loaded machine, when
    # the capture thread gets fewer turns)
    gaps = [b - a for a, b in zip(ids[1:], ids[2:], strict=False)]
    assert all(g >= 1 for g in gaps) and sum(gaps) / len(gaps) > 1.5
    assert src.size == (64, 48) and src.is_live


def test_frozen_camera_is_reopened():
    FakeCapture.opened = []
    factory = lambda i: FakeCapture(i, freeze_after=20 if not FakeCapture.opened else None)  # noqa: E731
    src = WebcamSource(0, stale_s=0.3, same_frames=10, capture=factory)
    try:
        deadline = time.monotonic() + 5.0
        while src.reconnects == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert src.reconnects >= 1 and len(FakeCapture.opened) >= 2
        fr = next(iter(src))  # frames flow again from the new capture
        assert fr.image is not None
    finally:
        src.close()
    assert not any(t.name == "webcam0" and t.is_alive() for t in threading.enumerate())


def test_camera_that_does_not_open():
    class Closed(FakeCapture):
        def isOpened(self):
            return False

    with pytest.raises(SourceError, match="cannot open camera 3"):
        WebcamSource(3, capture=lambda i: Closed(i))
