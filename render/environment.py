"""Environment maps, all baked into one equirectangular RGB image (float32, display values 0..1).

Direction convention (y up): column u = atan2(x, -z) / 2pi + 1/2, row v = acos(y) / pi, so row 0
looks straight up and the map's centre column looks down -z. The ray tracer samples only this
one format; a cube map (six images) or an equirectangular photograph is resampled into it once.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from render.config import CUBE_FACES, EnvironmentConfig, RenderConfigError


def directions(width: int) -> np.ndarray:
    """Unit direction of every pixel centre of a width x width/2 map, shape (H, W, 3)."""
    h = width // 2
    phi = ((np.arange(width, dtype=np.float64) + 0.5) / width - 0.5) * 2.0 * math.pi
    theta = (np.arange(h, dtype=np.float64) + 0.5) / h * math.pi
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    d = np.empty((h, width, 3), np.float64)
    d[..., 0] = st * np.sin(phi)[None, :]
    d[..., 1] = ct
    d[..., 2] = -st * np.cos(phi)[None, :]
    return d


def lookup(env: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Nearest-pixel colour of env in unit directions d (..., 3); a slow reference for tests."""
    h, w = env.shape[:2]
    u = np.arctan2(d[..., 0], -d[..., 2]) / (2.0 * math.pi) + 0.5
    v = np.arccos(np.clip(d[..., 1], -1.0, 1.0)) / math.pi
    c = np.clip((u * w).astype(int), 0, w - 1)
    r = np.clip((v * h).astype(int), 0, h - 1)
    return env[r, c]


def _smooth_noise(shape: tuple[int, int], cells: tuple[int, int], rng: np.random.RandomState) -> np.ndarray:
    """Value noise in [0, 1]: a random lattice upsampled with cubic interpolation, wrapping in x."""
    lattice = rng.rand(cells[0] + 3, cells[1] + 3).astype(np.float32)
    lattice[:, -3:] = lattice[:, :3]  # wrap horizontally so the map has no seam
    big = cv2.resize(lattice, ((cells[1] + 3) * shape[1] // cells[1], (cells[0] + 3) * shape[0] // cells[0]),
                     interpolation=cv2.INTER_CUBIC)
    oy, ox = shape[0] // cells[0], shape[1] // cells[1]
    return np.clip(big[oy:oy + shape[0], ox:ox + shape[1]], 0.0, 1.0)


def procedural(cfg: EnvironmentConfig) -> np.ndarray:
    """Sky gradient with soft clouds and a sun above a grass ground (fixed seed: same map every run)."""
    w = cfg.resolution
    h = w // 2
    d = directions(w)
    y = d[..., 1]
    rng = np.random.RandomState(7)
    sun = np.asarray(cfg.sun_direction, np.float64)

    horizon = np.array([0.80, 0.87, 0.95])
    zenith = np.array([0.22, 0.45, 0.84])
    up = np.clip(y, 0.0, 1.0)[..., None]
    sky = horizon + (zenith - horizon) * np.sqrt(up)
    clouds = np.zeros((h, w), np.float32)
    for cells, amp in (((6, 24), 0.6), ((12, 48), 0.3), ((24, 96), 0.1)):
        clouds += amp * _smooth_noise((h, w), cells, rng)
    cover = np.clip((clouds - 0.55) * 3.0, 0.0, 1.0) * np.clip(y * 6.0, 0.0, 1.0)
    sky = sky + (np.array([0.97, 0.97, 0.98]) - sky) * (0.85 * cover)[..., None]
    cos_sun = np.clip((d * sun).sum(-1), -1.0, 1.0)
    ang = np.arccos(cos_sun)
    size = max(math.radians(1.3), 1.5 * math.pi / h)  # never smaller than the map's pixels
    disk = np.clip((size - ang) / (0.25 * size), 0.0, 1.0)
    glow = 0.35 * np.exp(-ang / 0.12) + 0.12 * np.exp(-ang / 0.6)
    sky = sky + np.array([1.0, 0.9, 0.7]) * glow[..., None]
    sky = sky + (np.array([1.0, 0.98, 0.92]) - sky) * disk[..., None]

    # Grass: a texture laid on the ground plane, seen in perspective, fading into haze at the horizon.
    down = np.maximum(-y, 1e-3)
    gx, gz = d[..., 0] / down, d[..., 2] / down
    tex_n = 256
    tex = np.zeros((tex_n, tex_n), np.float32)
    for cells, amp in (((8, 8), 0.5), ((32, 32), 0.3), ((128, 128), 0.2)):
        n = _smooth_noise((tex_n, tex_n), cells, rng)
        tex += amp * n
    scale = 0.35  # texture repeats every 1/scale units of ground per unit of height below the eye
    mx = ((gx * scale) % 1.0 * tex_n).astype(np.float32)
    mz = ((gz * scale) % 1.0 * tex_n).astype(np.float32)
    t = cv2.remap(tex, mx, mz, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)
    grass = (np.array([0.18, 0.36, 0.10]) + np.array([0.16, 0.20, 0.06]) * (t[..., None] - 0.5) * 2.0)
    lit = 0.75 + 0.25 * max(sun[1], 0.0)
    grass = grass * lit
    haze_col = np.array([0.62, 0.70, 0.64])
    haze = np.exp(-down * 12.0)[..., None]
    ground = grass + (haze_col - grass) * haze

    img = np.where((y >= 0.0)[..., None], sky, ground)
    return np.clip(img, 0.0, 1.0).astype(np.float32)


# The studio set's light (display values; the softbox is far brighter than white so that even a
# few per cent of it reflected by the water reads as a highlight).
BACKDROP_LOW = np.array([0.86, 0.85, 0.83])  # at the horizon, where the backdrop meets the table
BACKDROP_HIGH = np.array([0.30, 0.33, 0.40])  # overhead
FLOOR = np.array([0.55, 0.53, 0.50])  # below the horizon (only reflections reach past the table)
SOFTBOX = np.array([7.0, 6.8, 6.4])
SOFTBOX_HALF = (math.radians(24.0), math.radians(13.0))  # half width and half height (angles)


def studio(cfg: EnvironmentConfig) -> np.ndarray:
    """A photo studio at infinity: a backdrop that darkens upwards and towards the sides, and one
    large rectangular softbox in cfg.sun_direction. The table top is not in this map: the ray
    tracer intersects it as a plane (it needs parallax and the contact shadow)."""
    w = cfg.resolution
    d = directions(w)
    y = d[..., 1]
    up = np.clip(y, 0.0, 1.0)[..., None]
    rise = np.clip(up / 0.6, 0.0, 1.0)
    back = BACKDROP_LOW + (BACKDROP_HIGH - BACKDROP_LOW) * (rise * rise * (3.0 - 2.0 * rise))
    # Lighter behind the set (-z), a little darker behind the camera: a sweep lit from the front.
    facing = 0.5 * (1.0 - d[..., 2])[..., None]
    back = back * (0.72 + 0.28 * facing)
    fall = np.clip(-y / 0.3, 0.0, 1.0)[..., None]  # below the horizon: no seam where it meets the backdrop
    low = BACKDROP_LOW * (0.72 + 0.28 * facing)
    floor = low + (FLOOR * (0.8 + 0.2 * facing) - low) * fall
    img = np.where((y >= 0.0)[..., None], back, floor)
    img = img + SOFTBOX * _softbox_mask(d, np.asarray(cfg.sun_direction, np.float64))[..., None]
    return img.astype(np.float32)


def _softbox_mask(d: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """1 inside a rectangle of SOFTBOX_HALF angles around `centre` (its long side horizontal),
    fading out over a few degrees so reflections of it have soft edges."""
    right = np.cross(centre, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, centre)
    fwd = d @ centre
    a = np.arctan2(d @ right, fwd)
    b = np.arctan2(d @ up, fwd)
    soft = math.radians(3.0)
    ma = np.clip((SOFTBOX_HALF[0] - np.abs(a)) / soft + 0.5, 0.0, 1.0)
    mb = np.clip((SOFTBOX_HALF[1] - np.abs(b)) / soft + 0.5, 0.0, 1.0)
    return np.where(fwd > 0.0, ma * mb, 0.0)


def _read_rgb(path: str, key: str) -> np.ndarray:
    img = cv2.imread(path, cv2.IMREAD_COLOR)
    if img is None or img.size == 0:
        raise RenderConfigError(f"{key}: cannot read an image from {path}")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB).astype(np.float32) / 255.0


def from_equirect(path: str, width: int) -> np.ndarray:
    img = _read_rgb(path, "environment.file")
    h, w = img.shape[:2]
    if abs(w - 2 * h) > max(2, w // 50):
        raise RenderConfigError(
            f"environment.file: an equirectangular image is twice as wide as high, got {w}x{h}")
    interp = cv2.INTER_AREA if w > width else cv2.INTER_LINEAR
    return cv2.resize(img, (width, width // 2), interpolation=interp)


def from_cubemap(paths: tuple[str, ...], width: int) -> np.ndarray:
    """Resample six cube faces (+x, -x, +y, -y, +z, -z; OpenGL cube-map orientation)."""
    faces = []
    for i, p in enumerate(paths):
        f = _read_rgb(p, f"environment.files[{i}]")
        if f.shape[0] != f.shape[1] or (faces and f.shape != faces[0].shape):
            raise RenderConfigError(
                f"environment.files[{i}]: cube faces must be square and all the same size, "
                f"got {f.shape[1]}x{f.shape[0]} for {CUBE_FACES[i]}")
        faces.append(f)
    d = directions(width)
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    ax, ay, az = np.abs(x), np.abs(y), np.abs(z)
    out = np.zeros(d.shape, np.float32)
    n = faces[0].shape[0]
    # (mask, sc, tc, major) per face, as in the OpenGL specification's cube-map table
    table = [
        ((ax >= ay) & (ax >= az) & (x > 0), -z, -y, ax),
        ((ax >= ay) & (ax >= az) & (x <= 0), z, -y, ax),
        ((ay > ax) & (ay >= az) & (y > 0), x, z, ay),
        ((ay > ax) & (ay >= az) & (y <= 0), x, -z, ay),
        ((az > ax) & (az > ay) & (z > 0), x, -y, az),
        ((az > ax) & (az > ay) & (z <= 0), -x, -y, az),
    ]
    for face, (mask, sc, tc, ma) in zip(faces, table, strict=True):
        s = ((sc / ma + 1.0) * 0.5 * n - 0.5).astype(np.float32)
        t = ((tc / ma + 1.0) * 0.5 * n - 0.5).astype(np.float32)
        sampled = cv2.remap(face, s, t, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        out[mask] = sampled[mask]
    return out


def load(cfg: EnvironmentConfig) -> np.ndarray:
    """The scene's environment as an equirectangular float32 map (H = W/2, W, 3)."""
    if cfg.kind == "studio":
        return studio(cfg)
    if cfg.kind == "procedural":
        return procedural(cfg)
    if cfg.kind == "equirect":
        return from_equirect(cfg.files[0], cfg.resolution)
    return from_cubemap(cfg.files, cfg.resolution)


def face_directions(face: int, n: int) -> np.ndarray:
    """Unit directions of the n x n pixel centres of cube face `face` (OpenGL orientation)."""
    c = (np.arange(n, dtype=np.float64) + 0.5) / n * 2.0 - 1.0
    tc, sc = np.meshgrid(c, c, indexing="ij")  # rows follow t, columns follow s
    one = np.ones_like(sc)
    d = [
        (one, -tc, -sc), (-one, -tc, sc), (sc, one, tc), (sc, -one, -tc), (sc, -tc, one), (-sc, -tc, -one),
    ][face]
    v = np.stack(d, axis=-1)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def equirect_to_cube(env: np.ndarray, n: int) -> np.ndarray:
    """Resample an equirectangular map into six n x n faces, shape (6, n, n, 3)."""
    h, w = env.shape[:2]
    # one column of wrap-around on each side so bilinear sampling has no seam at u = 0 / 1
    padded = np.concatenate([env[:, -1:], env, env[:, :1]], axis=1)
    faces = np.empty((6, n, n, 3), np.float32)
    for f in range(6):
        d = face_directions(f, n)
        u = np.arctan2(d[..., 0], -d[..., 2]) / (2.0 * math.pi) + 0.5
        v = np.arccos(np.clip(d[..., 1], -1.0, 1.0)) / math.pi
        mx = (u * w - 0.5 + 1.0).astype(np.float32)
        my = (v * h - 0.5).astype(np.float32)
        faces[f] = cv2.remap(padded, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return faces


def load_cube(cfg: EnvironmentConfig) -> np.ndarray:
    """The scene's environment as six cube faces (6, n, n, 3) float32, n = resolution / 4: what
    the ray tracer samples (no trigonometry per lookup)."""
    n = max(16, cfg.resolution // 4)
    if cfg.kind == "cubemap":
        faces = [_read_rgb(p, f"environment.files[{i}]") for i, p in enumerate(cfg.files)]
        for i, f in enumerate(faces):
            if f.shape[0] != f.shape[1] or f.shape != faces[0].shape:
                raise RenderConfigError(
                    f"environment.files[{i}]: cube faces must be square and all the same size, "
                    f"got {f.shape[1]}x{f.shape[0]} for {CUBE_FACES[i]}")
        interp = cv2.INTER_AREA if faces[0].shape[0] > n else cv2.INTER_LINEAR
        return np.stack([cv2.resize(f, (n, n), interpolation=interp) for f in faces]).astype(np.float32)
    return equirect_to_cube(load(cfg), n)
