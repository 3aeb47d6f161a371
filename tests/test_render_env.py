"""Environment maps: procedural sky box, cube maps from six images, equirectangular images."""

import cv2
import numpy as np
import pytest

from render import environment
from render.config import EnvironmentConfig, RenderConfig, RenderConfigError

FACE_COLOURS = [(255, 0, 0), (0, 255, 0), (0, 0, 255), (255, 255, 0), (0, 255, 255), (255, 0, 255)]
AXES = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]


def test_procedural_sky_sun_and_grass():
    cfg = EnvironmentConfig(resolution=256)
    env = environment.procedural(cfg)
    assert env.shape == (128, 256, 3) and env.dtype == np.float32
    sky = environment.lookup(env, np.array([0.3, 0.8, -0.5]) / np.linalg.norm([0.3, 0.8, -0.5]))
    ground = environment.lookup(env, np.array([0.0, -0.8, 0.6]))
    sun = environment.lookup(env, np.asarray(cfg.sun_direction))
    assert sky[2] > sky[0]  # blue above
    assert ground[1] > ground[0] and ground[1] > ground[2]  # green below
    assert sun.sum() > 2.8 and sun.sum() > np.percentile(env.sum(-1), 99.5)  # among the brightest
    assert np.array_equal(env, environment.procedural(cfg))  # same map every run


def _write_faces(tmp_path, n=16):
    paths = []
    for i, c in enumerate(FACE_COLOURS):
        img = np.zeros((n, n, 3), np.uint8)
        img[:] = c[::-1]  # BGR on disk
        img[0, :] = 255 - img[0, :]  # a marker on the top row, to check orientation
        p = tmp_path / f"face{i}.png"
        cv2.imwrite(str(p), img)
        paths.append(str(p))
    return paths


def test_cube_map_from_six_images(tmp_path):
    paths = _write_faces(tmp_path)
    rc = RenderConfig.from_scene({"environment": {"kind": "cubemap", "files": paths, "resolution": 128}})
    eq = environment.load(rc.environment)
    cube = environment.load_cube(rc.environment)
    assert cube.shape == (6, 32, 32, 3)
    for colour, axis in zip(FACE_COLOURS, AXES, strict=True):
        got = environment.lookup(eq, np.asarray(axis, float))
        assert np.allclose(got, np.asarray(colour) / 255.0, atol=0.02), (axis, got)
    # +z face: its top row (the marker) is seen when looking at +z and slightly up
    d = np.array([0.0, 0.97, 1.0])
    d /= np.linalg.norm(d)
    assert np.allclose(environment.lookup(eq, d), 1.0 - np.asarray(FACE_COLOURS[4]) / 255.0, atol=0.05)


def test_equirect_image_round_trip(tmp_path):
    src = environment.procedural(EnvironmentConfig(resolution=256))
    p = tmp_path / "sky.png"
    cv2.imwrite(str(p), (src[..., ::-1] * 255.0 + 0.5).astype(np.uint8))
    rc = RenderConfig.from_scene({"environment": {"kind": "equirect", "file": str(p), "resolution": 256}})
    got = environment.load(rc.environment)
    assert np.abs(got - src).mean() < 1.0 / 255.0 + 1e-3
    cube = environment.load_cube(rc.environment)
    assert cube.shape == (6, 64, 64, 3)
    for f in range(6):  # the cube map the tracer samples agrees with the map it came from
        ref = environment.lookup(src, environment.face_directions(f, 64))
        assert np.abs(cube[f] - ref).mean() < 0.03, f


def test_unreadable_images_raise_config_errors(tmp_path):
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    rc = RenderConfig.from_scene({"environment": {"kind": "equirect", "file": str(bad)}})
    with pytest.raises(RenderConfigError, match="environment.file: cannot read"):
        environment.load(rc.environment)
    paths = _write_faces(tmp_path)
    odd = tmp_path / "odd.png"
    cv2.imwrite(str(odd), np.zeros((16, 20, 3), np.uint8))
    paths[3] = str(odd)
    rc = RenderConfig.from_scene({"environment": {"kind": "cubemap", "files": paths}})
    with pytest.raises(RenderConfigError, match=r"environment.files\[3\]"):
        environment.load_cube(rc.environment)
