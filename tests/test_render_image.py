"""Rendered images: silhouette against the analytic projection, normals, goldens, every pixel
written, the environment alone, bad input."""

import math
import os
from pathlib import Path

import cv2
import numpy as np
import pytest
import render_scenes as S

from render import environment
from render.bench import psnr
from render.camera import CameraBasis
from render.renderer import Renderer
from sim import backend

SPACING = 0.006
GOLDENS = Path(__file__).parent / "goldens"
EMPTY = np.zeros((0, 3), np.float32)


@pytest.fixture(scope="module")
def plain():
    """160x120, no container drawn, camera 0.3 m in front of (0, 0.1, 0)."""
    return Renderer(S.config(160, 120, container=False), SPACING)


@pytest.fixture(scope="module")
def glass():
    return Renderer(S.config(160, 90, position=(0.0, 0.16, 0.36), target=(0.0, 0.06, 0.0), fov=40.0,
                             absorption=(3.0, 1.0, 0.5)), SPACING)


def test_ball_silhouette_matches_projection(plain):
    bg = plain.frame(EMPTY)
    cam = CameraBasis.from_config(plain.rc.camera)
    focal = 0.5 * plain.height / cam.tan_half
    for radius in (0.03, 0.045):
        p = S.ball(radius=radius, spacing=SPACING)
        img = plain.frame(p)
        mask = np.abs(img.astype(int) - bg).sum(-1) > 0
        measured = math.sqrt(mask.sum() / math.pi)
        # the fluid's volume as a sphere: each particle stands for spacing^3
        r_fluid = (3.0 * len(p) / (4.0 * math.pi)) ** (1.0 / 3.0) * SPACING
        expected = focal * math.tan(math.asin(r_fluid / 0.3))
        assert abs(measured - expected) <= 2.0, (radius, measured, expected)
        ys, xs = np.nonzero(mask)  # centred on the projection of the ball's centre
        cx, cy = cam.project((0.0, 0.1, 0.0), plain.width, plain.height)
        assert abs(xs.mean() + 0.5 - cx) < 0.5 and abs(ys.mean() + 0.5 - cy) < 0.5


def test_normal_at_centre_faces_camera(plain):
    plain.frame(S.ball(radius=0.036, spacing=SPACING))
    found, point, normal = plain.probe(plain.width // 2, plain.height // 2)
    assert found
    to_cam = np.asarray(plain.rc.camera.position) - point
    to_cam /= np.linalg.norm(to_cam)
    assert float(normal @ to_cam) > 0.995
    assert abs(np.linalg.norm(point - [0.0, 0.1, 0.0]) - 0.036) < SPACING  # on the ball's surface


def test_zero_particles_is_the_environment_only(plain):
    img = plain.frame(EMPTY, None)
    cam = CameraBasis.from_config(plain.rc.camera)
    w, h = plain.width, plain.height
    xs, ys = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    sx = (2.0 * xs / w - 1.0) * cam.tan_half * w / h
    sy = (1.0 - 2.0 * ys / h) * cam.tan_half
    d = cam.fwd + sx[..., None] * cam.right + sy[..., None] * cam.up
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    ref = environment.lookup(environment.load(plain.rc.environment), d)
    ref = np.clip(ref * 255.0 + 0.5, 0, 255).astype(np.float32)
    # the tracer samples a cube map bilinearly, the reference the map's nearest pixel: compare
    # the pictures slightly blurred
    soft = [cv2.GaussianBlur(a, (5, 5), 1.5) for a in (img.astype(np.float32), ref)]
    assert np.abs(soft[0] - soft[1]).mean() < 2.5
    assert img.std() > 5.0  # sky above, ground below: not a flat fill
    # a container without fluid changes only the pixels around the glass
    g = plain.frame(EMPTY, S.GLASS)
    assert np.array_equal(g, img)  # this renderer does not draw containers


def test_every_pixel_written(glass):
    p = S.two_drops(SPACING) + np.float32([0.0, -0.02, 0.0])
    first = np.zeros((glass.height, glass.width, 3), np.uint8)
    second = np.full_like(first, 255)
    glass.frame(p, S.GLASS, out=first)
    glass.frame(p, S.GLASS, out=second)
    assert np.array_equal(first, second)
    assert np.array_equal(first, glass.frame(p, S.GLASS))


def test_same_input_same_image_whatever_the_order(glass):
    p = S.two_drops(SPACING)
    a = glass.frame(p, S.GLASS)
    perm = np.random.RandomState(3).permutation(len(p))
    b = glass.frame(p[perm], S.GLASS)
    assert np.array_equal(a, b)


def test_tile_ranges_do_not_change_the_picture():
    rc = S.config(160, 90, position=(0.05, 0.2, 0.3), target=(0.0, 0.06, 0.0), fov=40.0)
    p = np.concatenate([S.slab(spacing=SPACING), S.two_drops(SPACING)])
    fast = Renderer(rc, SPACING).frame(p, S.BOX)
    full = Renderer(rc, SPACING, tiles=False).frame(p, S.BOX)
    assert psnr(fast, full) > 45.0


def test_container_is_drawn(glass):
    bare = Renderer(S.config(160, 90, position=(0.0, 0.16, 0.36), target=(0.0, 0.06, 0.0), fov=40.0,
                             absorption=(3.0, 1.0, 0.5), container=False), SPACING)
    with_glass = glass.frame(EMPTY, S.GLASS)
    without = bare.frame(EMPTY, S.GLASS)
    diff = np.abs(with_glass.astype(int) - without).sum(-1) > 6
    ys, xs = np.nonzero(diff)
    cam = CameraBasis.from_config(glass.rc.camera)
    left, _ = cam.project((-0.06, 0.0, 0.0), 160, 90)
    right, _ = cam.project((0.06, 0.0, 0.0), 160, 90)
    assert diff.sum() > 500
    assert xs.min() >= left - 3 and xs.max() <= right + 3  # only where the glass is


@pytest.mark.parametrize("bad", [
    np.array([[0.0, 0.1, np.nan]], np.float32),
    np.array([[0.0, np.inf, 0.0], [0.0, 0.1, 0.0]], np.float32),
])
def test_nan_positions_rejected(glass, bad):
    with pytest.raises(ValueError, match="NaN or infinite"):
        glass.frame(bad, S.GLASS)


def test_bad_shapes_and_containers_rejected(glass):
    with pytest.raises(ValueError, match="positions"):
        glass.frame(np.zeros((5, 2), np.float32))
    with pytest.raises(ValueError, match="container.kind"):
        glass.frame(EMPTY, {"kind": "bucket", "position": (0, 0, 0)})
    with pytest.raises(ValueError, match="glass needs radius"):
        glass.frame(EMPTY, {"kind": "glass", "position": (0, 0, 0), "radius": 0.0, "height": 0.1})
    with pytest.raises(ValueError, match="out"):
        glass.frame(EMPTY, None, out=np.zeros((10, 10, 3), np.uint8))


def _golden_scenes():
    """name -> (renderer config, positions, container): fixed particle sets on the studio set."""
    tint = (8.0, 2.5, 1.2)
    return {
        "glass": (S.config(160, 90, position=(0.0, 0.16, 0.36), target=(0.0, 0.06, 0.0), fov=40.0,
                           env="studio", absorption=tint),
                  np.concatenate([S.cylinder(0.055, 0.07, SPACING),
                                  S.ball((0.01, 0.11, 0.0), 0.012, SPACING)]), S.GLASS),
        "drops": (S.config(160, 90, position=(0.1, 0.2, 0.3), target=(0.0, 0.08, 0.0), fov=40.0,
                           env="studio", refraction="single", absorption=tint),
                  S.two_drops(SPACING) + np.float32([0.0, -0.05, 0.0]), S.BOX),
        "ball": (S.config(160, 90, position=(0.0, 0.12, 0.3), target=(0.0, 0.1, 0.0), fov=35.0,
                          env="studio", absorption=tint),
                 S.ball((0.0, 0.1, 0.0), 0.04, SPACING), None),
        "sky": (S.config(160, 90, position=(0.1, 0.2, 0.3), target=(0.0, 0.08, 0.0), fov=40.0,
                         refraction="single"),
                S.two_drops(SPACING), S.BOX),
    }


@pytest.mark.parametrize("name", ["glass", "drops", "ball", "sky"])
def test_golden_images(name):
    rc, pos, container = _golden_scenes()[name]
    img = Renderer(rc, SPACING).frame(pos, container)
    path = GOLDENS / f"render_{name}_{backend.init()}.png"
    if os.environ.get("WATERDROP_UPDATE_GOLDENS") == "1":
        cv2.imwrite(str(path), img[..., ::-1])
    if not path.exists():
        pytest.skip(f"no golden image for this backend: {path.name} (WATERDROP_UPDATE_GOLDENS=1 makes it)")
    want = cv2.imread(str(path))[..., ::-1].astype(int)
    diff = np.abs(img.astype(int) - want)
    assert diff.mean() < 1.0, diff.mean()
    assert (diff.max(-1) > 24).mean() < 0.005  # at most a few pixels along edges may flip


def test_camera_close_to_the_water_still_sees_it():
    # cells too close to the camera to project: every tile keeps the full depth range
    rc = S.config(96, 54, position=(0.0, 0.1, 0.05), target=(0.0, 0.1, 0.0), fov=60.0, container=False)
    p = S.ball(radius=0.045, spacing=SPACING)
    img = Renderer(rc, SPACING).frame(p)
    assert np.array_equal(img, Renderer(rc, SPACING, tiles=False).frame(p))
    assert not np.array_equal(img, Renderer(rc, SPACING).frame(EMPTY))


def test_grid_is_capped_when_the_fluid_spreads(plain):
    from render import volume

    lo, hi = np.array([-0.5, 0.0, -0.5]), np.array([0.5, 0.3, 0.5])
    plan = volume.plan_grid(lo, hi, SPACING, 1.0, 1.0, 48)
    assert max(plan.dims) <= 48 and plan.voxel > SPACING
    assert plan.weights.sum() == pytest.approx(1.0, abs=1e-6)
    # a far-flung drop still renders with the near one, on the coarser grid
    p = np.concatenate([S.ball((0.0, 0.1, 0.0), 0.03, SPACING), S.ball((0.9, 0.1, -0.9), 0.01, SPACING)])
    img = plain.frame(p)
    assert max(plain._plan.dims) <= plain.rc.max_grid
    assert not np.array_equal(img, plain.frame(EMPTY))


def test_absorption_tints_and_single_refraction_renders():
    p = S.ball(radius=0.04, spacing=SPACING)
    clear = Renderer(S.config(96, 54, refraction="single", container=False), SPACING).frame(p)
    tinted = Renderer(S.config(96, 54, refraction="single", container=False, absorption=(40.0, 8.0, 2.0)),
                      SPACING).frame(p)
    water = np.abs(clear.astype(int) - tinted).sum(-1) > 0
    assert water.sum() > 100
    # red is absorbed most: the tinted ball loses more red than blue
    loss = (clear.astype(int) - tinted)[water].mean(0)
    assert loss[0] > loss[2] > 0


def test_block_classes_from_cells_match_direct_classes(glass):
    from render import volume

    p = np.concatenate([S.cylinder(0.055, 0.07, SPACING), S.two_drops(SPACING)])
    plan = glass.build_volume(p)
    n = int(np.prod(plan.blocks))
    derived = glass.occ.to_numpy()[:n].copy()
    volume.classify_blocks(glass.dens, glass.occ, plan.dims, plan.blocks, glass.rc.iso, volume.BLOCK)
    direct = glass.occ.to_numpy()[:n]
    assert np.array_equal(derived, direct)
    assert set(np.unique(direct)) == {volume.EMPTY, volume.MIXED, volume.FULL}
