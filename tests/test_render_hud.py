"""HUD overlay: text, hand skeleton and hint are drawn on the frame, in place."""

import numpy as np
import pytest

from render.hud import HAND_BONES, draw_hud


def test_lines_hint_and_skeleton_drawn_in_place():
    img = np.full((180, 320, 3), 120, np.uint8)
    out = draw_hud(img, ["30 fps", "engaged"], hint="Wave to start")
    assert out is img
    assert (img[:40, :120] != 120).any()  # status text, top left
    assert (img[140:, 100:220] != 120).any()  # hint, bottom centre
    assert (img[60:120, 240:] == 120).all()  # nothing elsewhere

    hand = np.zeros((21, 2))
    hand[:, 0] = np.linspace(0.6, 0.9, 21)
    hand[:, 1] = 0.5
    blank = np.full((180, 320, 3), 120, np.uint8)
    draw_hud(blank, [], skeleton=[hand])
    changed = (blank != 120).any(-1)
    assert changed[80:100, 192:288].mean() > 0.1
    assert not changed[:, :180].any()
    assert len(HAND_BONES) == 21


def test_bad_image_rejected_and_bad_hands_skipped():
    with pytest.raises(ValueError, match="uint8"):
        draw_hud(np.zeros((10, 10, 3), np.float32), ["x"])
    img = np.full((90, 160, 3), 50, np.uint8)
    draw_hud(img, [], skeleton=[np.zeros((5, 2)), np.full((21, 2), np.nan)])
    assert (img == 50).all()
