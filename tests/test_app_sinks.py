"""Sinks: the mp4 appears under its name only when complete; the window's letterbox fit."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from app.errors import UserError
from app.sinks import VideoSink, check_output_path, fit


def _frames(n: int, w: int = 64, h: int = 36):
    rng = np.random.default_rng(0)
    base = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
    return [np.roll(base, i, axis=1) for i in range(n)]


def test_video_is_written_under_a_temporary_name_and_renamed_on_close(tmp_path):
    out = tmp_path / "v.mp4"
    sink = VideoSink(out, 30.0)
    for img in _frames(12):
        sink.write(img)
    assert not out.exists() and sink.tmp.exists()  # half-written: not under the asked name
    sink.close()
    assert out.exists() and not sink.tmp.exists()
    cap = cv2.VideoCapture(str(out))
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == 12 and int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 64
    cap.release()


def test_aborted_video_leaves_nothing(tmp_path):
    out = tmp_path / "v.mp4"
    sink = VideoSink(out, 30.0)
    for img in _frames(3):
        sink.write(img)
    sink.abort()
    assert list(tmp_path.iterdir()) == []


def test_existing_output_is_kept_without_force(tmp_path):
    out = tmp_path / "v.mp4"
    out.write_bytes(b"mine")
    with pytest.raises(UserError, match="--force"):
        VideoSink(out, 30.0)
    assert out.read_bytes() == b"mine"
    assert check_output_path(out, force=True) == out


def test_frame_size_must_not_change(tmp_path):
    sink = VideoSink(tmp_path / "v.mp4", 30.0)
    sink.write(_frames(1)[0])
    with pytest.raises(ValueError):
        sink.write(np.zeros((10, 10, 3), np.uint8))
    sink.abort()


def test_fit_keeps_the_aspect_ratio_with_bars():
    img = np.full((90, 160, 3), 200, np.uint8)
    out = fit(img, (800, 600))  # 16:9 into 4:3: bars top and bottom
    assert out.shape == (600, 800, 3)
    assert out[0].max() == 0 and out[-1].max() == 0
    assert (out[300] == 200).all()
    rows = np.where(out[:, 400, 0] > 0)[0]
    assert rows[-1] - rows[0] + 1 == 450  # 800 * 9 / 16
    assert fit(img, (160, 90)) is img
