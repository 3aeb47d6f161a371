"""The studio set: table top, contact shadow, framing (keep-clear rectangle, follow camera)."""

import numpy as np
import pytest
import render_scenes as S

from render import environment, shadow
from render.camera import CameraBasis
from render.config import EnvironmentConfig
from render.renderer import Renderer

SPACING = 0.006
EMPTY = np.zeros((0, 3), np.float32)
VIEW = dict(position=(0.0, 0.16, 0.36), target=(0.0, 0.05, 0.0), fov=40.0)


@pytest.fixture(scope="module")
def studio():
    return Renderer(S.config(160, 90, env="studio", absorption=(8.0, 2.5, 1.2), **VIEW), SPACING)


def test_table_is_a_checker_below_and_the_backdrop_above(studio):
    img = studio.frame(EMPTY).astype(int)
    cam = CameraBasis.from_config(studio.rc.camera)
    _, y_table = cam.project((0.0, 0.0, 0.0), 160, 90)
    rows = img[int(y_table) - 4:int(y_table) + 4].sum(-1)  # across the table near the set's centre
    light, dark = np.percentile(rows, 90), np.percentile(rows, 10)
    assert light - dark > 150  # light and dark squares
    top = img[:6].sum(-1)
    assert top.std() < 12  # a smooth backdrop, no pattern
    env = environment.studio(EnvironmentConfig(resolution=256))
    assert env.max() > 3.0  # the softbox: far brighter than white, for highlights


def test_contact_shadow_darkens_the_table_next_to_the_water(studio):
    bare = studio.frame(EMPTY).astype(int)
    puddle = S.slab((-0.03, 0.0, -0.03), (0.03, 0.012, 0.03), SPACING)
    wet = studio.frame(puddle).astype(int)
    cam = CameraBasis.from_config(studio.rc.camera)
    # just beside the puddle's right edge, on the table: darker, but the same squares
    x, y = cam.project((0.042, 0.0, 0.0), 160, 90)
    patch = (slice(int(y) - 1, int(y) + 2), slice(int(x) - 1, int(x) + 2))
    ratio = wet[patch].sum() / bare[patch].sum()
    assert 0.4 < ratio < 0.97
    far_x, far_y = cam.project((0.12, 0.0, 0.05), 160, 90)  # away from it: untouched
    assert np.array_equal(wet[int(far_y), int(far_x)], bare[int(far_y), int(far_x)])


def test_shadow_map_fades_with_height_and_draws_the_glass_base():
    low = S.ball((0.0, 0.02, 0.0), 0.015, SPACING)
    high = low + np.float32([0.0, 0.25, 0.0])
    near = shadow.build(low, SPACING, 0.0, 0.6)
    assert near is not None and near.lit.min() < 0.6  # dark right under a drop on the table
    assert shadow.build(high, SPACING, 0.0, 0.6) is None  # too high to cast one
    assert shadow.build(low, SPACING, 0.0, 0.0) is None  # shadows off
    glass = shadow.build(EMPTY, SPACING, 0.0, 0.6, ("glass", (0.0, 0.0, 0.0), 0.0, 0.06, (0, 0, 0)))
    i = np.arange(shadow.SIZE) + 0.5
    xs = glass.x0 + i * glass.cell
    row = glass.lit[shadow.SIZE // 2]  # through the centre, along x
    at_edge = row[np.argmin(np.abs(xs - 0.06))]
    assert at_edge < row[np.argmin(np.abs(xs))] < 1.0  # a darker contact line at the rim


def test_table_hides_water_below_it():
    rc = S.config(96, 54, env="studio", container=False, **VIEW)
    rc.environment.shadow = 0.0
    r = Renderer(rc, SPACING)
    bare = r.frame(EMPTY)
    sunk = S.ball((0.0, -0.06, 0.0), 0.03, SPACING)  # wholly under the table top
    assert np.array_equal(r.frame(sunk), bare)
    half = S.ball((0.0, 0.0, 0.0), 0.03, SPACING)  # half sunk: only the upper half shows
    img = r.frame(half)
    changed = np.abs(img.astype(int) - bare).sum(-1) > 0
    cam = CameraBasis.from_config(rc.camera)
    _, y_front = cam.project((0.0, 0.0, 0.03), 96, 54)  # where the front of its rim meets the table
    _, y_top = cam.project((0.0, 0.03, 0.0), 96, 54)
    ys = np.nonzero(changed)[0]
    assert ys.min() <= y_top + 1 and ys.max() <= y_front + 1.5


def test_keep_clear_holds_every_pixel_of_the_water_and_container(studio):
    p = np.concatenate([S.cylinder(0.05, 0.05, SPACING), S.ball((0.02, 0.1, 0.0), 0.01, SPACING)])
    bare = Renderer(S.config(160, 90, env="procedural", **VIEW), SPACING)
    img = bare.frame(p, S.GLASS)
    changed = np.abs(img.astype(int) - bare.frame(EMPTY)).sum(-1) > 0
    bare.frame(p, S.GLASS)
    k = bare.keep_clear
    assert (k.width, k.height) == (160, 90)
    ys, xs = np.nonzero(changed)
    assert xs.min() >= k.x0 and xs.max() < k.x1 and ys.min() >= k.y0 and ys.max() < k.y1
    assert (k.x1 - k.x0) * (k.y1 - k.y0) < 0.6 * 160 * 90  # tight, not the whole frame
    bare.frame(EMPTY)
    assert bare.keep_clear is None


def test_follow_camera_keeps_a_drifting_drop_in_the_picture():
    rc = S.config(96, 54, env="studio", container=False, follow="water", position=(0.0, 0.25, 0.4),
                  target=(0.0, 0.25, 0.0), fov=40.0)
    r = Renderer(rc, SPACING)
    drop = S.ball((0.0, 0.25, 0.0), 0.03, SPACING)
    for k in range(30):  # the drop drifts 0.6 m to the right: far out of the first view
        r.frame(drop + np.float32([0.02 * k, 0.0, 0.0]))
    last = drop + np.float32([0.58, 0.0, 0.0])
    r.frame(last)
    k = r.keep_clear
    cx, cy = 0.5 * (k.x0 + k.x1), 0.5 * (k.y0 + k.y1)
    assert 0.2 * 96 < cx < 0.8 * 96 and 0.2 * 54 < cy < 0.8 * 54
    fixed = Renderer(S.config(96, 54, env="studio", container=False, position=(0.0, 0.25, 0.4),
                              target=(0.0, 0.25, 0.0), fov=40.0), SPACING)
    fixed.frame(last)
    assert fixed.keep_clear is None or fixed.keep_clear.x0 >= 96 - 2  # without following it is gone
