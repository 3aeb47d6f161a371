"""HUD overlay: text, the hand inset and the hint are drawn in place, and never over the water."""

import numpy as np
import pytest

from render.camera import ScreenRect
from render.hud import HAND_BONES, STATE_COLOURS, draw_hud, fitted_rect

GREY = 120


def _hand(x0=0.3, x1=0.7, y=0.5) -> np.ndarray:
    hand = np.zeros((21, 2))
    hand[:, 0] = np.linspace(x0, x1, 21)
    hand[:, 1] = y
    return hand


def _changed(img: np.ndarray) -> np.ndarray:
    return (img != GREY).any(-1)


def test_lines_inset_and_hint_drawn_in_place():
    img = np.full((360, 640, 3), GREY, np.uint8)
    out = draw_hud(img, ["30 fps", "engaged"], skeleton=[_hand()], hint="Wave to start", state="engaged")
    assert out is img
    changed = _changed(img)
    assert changed[:60, :200].any()  # status text, top left
    assert changed[300:, 220:420].any()  # hint, bottom centre
    inset = changed[:120, 480:]  # the inset, top right, framed in the state's colour
    assert inset.mean() > 0.5
    assert (img[:120, 480:] == STATE_COLOURS["engaged"]).all(-1).any()
    assert not changed[150:280, :].any()  # nothing in the middle band
    assert len(HAND_BONES) == 21


def test_camera_inset_is_the_mirrored_camera_picture():
    img = np.full((360, 640, 3), GREY, np.uint8)
    cam = np.zeros((48, 64, 3), np.uint8)
    cam[:, :32] = (255, 0, 0)  # BGR: blue on the camera's left
    draw_hud(img, [], camera=cam)
    ys, xs = np.nonzero(_changed(img))
    box = img[ys.min() + 6:ys.max() - 6, xs.min() + 6:xs.max() - 6]
    left, right = box[:, : box.shape[1] // 3], box[:, -box.shape[1] // 3:]
    # mirrored like a selfie: the camera's left is on the right; RGB on screen
    assert (right[..., 2] > 200).mean() > 0.9 and (left[..., 2] < 50).mean() > 0.9
    assert abs((ys.max() - ys.min()) / (xs.max() - xs.min()) - 0.75) < 0.05  # the camera's aspect


@pytest.mark.parametrize("rect", [
    (200, 40, 440, 330),   # the glass in the middle, tall
    (0, 60, 200, 360),     # at the left edge
    (420, 0, 640, 300),    # top right, where the inset would go
    (100, 0, 560, 200),    # the top half
    (0, 150, 640, 360),    # the whole bottom: the hint must move up
])
def test_nothing_is_drawn_over_the_water(rect):
    img = np.full((360, 640, 3), GREY, np.uint8)
    clear = ScreenRect(*rect, 640, 360)
    draw_hud(img, ["30.0 fps   slow motion x1.00", "ENGAGED   last gesture: wave"], skeleton=[_hand()],
             hint="wave to start, push to stop", state="released", keep_clear=clear)
    x0, y0, x1, y1 = rect
    assert not _changed(img)[y0:y1, x0:x1].any()
    assert _changed(img).any()  # the overlay went somewhere else


def test_the_inset_shrinks_or_goes_rather_than_covering_the_water():
    img = np.full((360, 640, 3), GREY, np.uint8)
    everything = ScreenRect(20, 20, 620, 340, 640, 360)
    draw_hud(img, ["x"], skeleton=[_hand()], hint="hint", keep_clear=everything)
    assert not _changed(img)[20:340, 20:620].any()


def test_keep_clear_follows_the_scaled_and_letterboxed_picture():
    # a 320x180 render shown at 1280x800: scaled by 4, bars of 40 px above and below
    rect = ScreenRect(100, 20, 220, 170, 320, 180)
    assert fitted_rect(rect, (1280, 800)) == (400, 120, 880, 720)
    img = np.full((800, 1280, 3), GREY, np.uint8)
    draw_hud(img, ["30 fps"], skeleton=[_hand()], hint="wave to start, push to stop", keep_clear=rect)
    assert not _changed(img)[120:720, 400:880].any()


def test_bad_image_rejected_and_bad_hands_skipped():
    with pytest.raises(ValueError, match="uint8"):
        draw_hud(np.zeros((10, 10, 3), np.float32), ["x"])
    img = np.full((180, 320, 3), 50, np.uint8)
    draw_hud(img, [], skeleton=[np.zeros((5, 2)), np.full((21, 2), np.nan)], inset=False)
    assert (img == 50).all()
