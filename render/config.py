"""A scene's rendering description: parsed and checked in pure Python (no Taichi).

`RenderConfig.from_scene(scene)` reads the `render`, `camera` and `environment` tables of a scene
dict. Each bad value raises RenderConfigError naming the key, e.g.
"render.width: expected an integer in [16, 7680], got 'big'".

[render]      width, height (pixels; independent of the window, which scales the picture);
              iso (0..0.95, surface level of the density, 1 = fluid interior); voxel (grid voxel,
              in particle spacings); smoothing (stamp sigma, in spacings); max_grid (voxels per
              axis at most; voxels grow when the fluid spreads further); step (march step, voxels);
              bisection (steps towards the surface, then one secant step);
              refraction = "two_surface" (the paper: back surface marched, or met at the container's
              wall or the table where water fills the way, exact Fresnel with total internal
              reflection on the way out) | "single" (one refraction, no back surface);
              absorption = [r, g, b] Beer-Lambert coefficients in 1/m ([0, 0, 0] compiles it out);
              container = true | false (draw the glass/box; false compiles it out).
[camera]      position, target (m, y up), fov (vertical, degrees); follow = "none" | "water" (the
              camera keeps its direction and distance and glides after the water's centre, for
              scenes where nothing holds the water in place).
[environment] kind = "studio" (a checkered table top, a soft gradient backdrop, one bright softbox)
              | "procedural" (sky gradient, clouds, sun, grass) | "cubemap" (files: six images
              +x, -x, +y, -y, +z, -z) | "equirect" (file: one 2:1 image); sun_direction (towards
              the sun or the softbox); resolution (width of the baked map; the tracer samples a
              cube map of resolution / 4). Studio only: table_height (m, the table top's y),
              tile (m, edge of one checker square), shadow (0..1, darkness of the contact shadow
              under the water and the container).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace

from confcheck import Table, is_number

REFRACTION_MODES = ("two_surface", "single")
ENVIRONMENT_KINDS = ("studio", "procedural", "cubemap", "equirect")
FOLLOW_MODES = ("none", "water")
# Cube faces in the order the `environment.files` list gives them.
CUBE_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")


class RenderConfigError(ValueError):
    """A scene's render/camera/environment description is invalid; the message names the key."""


@dataclass
class CameraConfig:
    position: tuple[float, float, float] = (0.0, 0.12, 0.4)
    target: tuple[float, float, float] = (0.0, 0.06, 0.0)
    fov: float = 40.0  # vertical field of view, degrees
    follow: str = "none"  # "water": glide after the water's centre


@dataclass
class EnvironmentConfig:
    kind: str = "studio"
    sun_direction: tuple[float, float, float] = (-0.5, 0.55, -0.65)  # towards the light; normalised
    files: tuple[str, ...] = ()  # cubemap: six images (+x, -x, +y, -y, +z, -z); equirect: one
    resolution: int = 1024  # width of the equirectangular map the environment is baked into
    table_height: float = 0.0  # studio: y of the table top, m
    tile: float = 0.03  # studio: edge of one checker square, m
    shadow: float = 0.55  # studio: how dark the contact shadow gets (0 = none)

    @property
    def has_table(self) -> bool:
        return self.kind == "studio"

    def __post_init__(self) -> None:
        n = math.sqrt(sum(x * x for x in self.sun_direction)) or 1.0
        self.sun_direction = tuple(x / n for x in self.sun_direction)


@dataclass
class RenderConfig:
    width: int = 640
    height: int = 360
    iso: float = 0.5  # iso level of the normalised density (1 = fluid interior)
    voxel: float = 1.0  # voxel edge, in particle spacings
    smoothing: float = 1.0  # Gaussian stamp sigma, in particle spacings
    max_grid: int = 96  # cap on the density grid's size per axis (voxels grow beyond it)
    step: float = 1.0  # ray-march step, in voxels
    bisection: int = 2  # bisection steps towards the iso-surface
    refraction: str = "two_surface"  # "two_surface" (paper: back surface marched) | "single"
    absorption: tuple[float, float, float] = (0.0, 0.0, 0.0)  # Beer-Lambert, 1/m per RGB; 0 = off
    container: bool = True  # draw the container (glass/box)
    camera: CameraConfig = field(default_factory=CameraConfig)
    environment: EnvironmentConfig = field(default_factory=EnvironmentConfig)

    @property
    def absorbs(self) -> bool:
        return any(a > 0.0 for a in self.absorption)

    def with_size(self, width: int, height: int) -> RenderConfig:
        return replace(self, width=int(width), height=int(height))

    @staticmethod
    def from_scene(scene: dict, base_dir: str | None = None) -> RenderConfig:
        """Read the render, camera and environment tables; relative image paths resolve
        against base_dir (the scene file's folder) when given."""
        if not isinstance(scene, dict):
            raise RenderConfigError("scene: expected a table")
        rc = RenderConfig()
        _read_render(rc, _section(scene, "render"))
        rc.camera = _read_camera(_section(scene, "camera"))
        rc.environment = _read_environment(_section(scene, "environment"), base_dir)
        return rc


# --- readers -------------------------------------------------------------------------------------


# Thin adapters over the shared table checks (confcheck), raising RenderConfigError.


def _section(scene: dict, name: str) -> dict:
    return Table.of(scene, name, RenderConfigError).data


def _check_known(sec: dict, prefix: str, known: set[str]) -> None:
    Table(sec, prefix, RenderConfigError).known(known)


_is_number = is_number


def _float(sec: dict, key: str, prefix: str, default: float, lo: float, hi: float,
           lo_open: bool = False) -> float:
    return Table(sec, prefix, RenderConfigError).number(key, default, lo, hi, lo_open=lo_open)


def _int(sec: dict, key: str, prefix: str, default: int, lo: int, hi: int) -> int:
    return Table(sec, prefix, RenderConfigError).integer(key, default, lo, hi)


def _vec3(sec: dict, key: str, prefix: str, default) -> tuple[float, float, float]:
    return Table(sec, prefix, RenderConfigError).vector(key, default, 3)


def _choice(sec: dict, key: str, prefix: str, default: str, options: tuple[str, ...]) -> str:
    return Table(sec, prefix, RenderConfigError).choice(key, default, options)


def _bool(sec: dict, key: str, prefix: str, default: bool) -> bool:
    return Table(sec, prefix, RenderConfigError).flag(key, default)


def _read_render(rc: RenderConfig, s: dict) -> None:
    p = "render"
    _check_known(s, p, {"width", "height", "iso", "voxel", "smoothing", "max_grid", "step",
                        "bisection", "refraction", "absorption", "container"})
    rc.width = _int(s, "width", p, rc.width, 16, 7680)
    rc.height = _int(s, "height", p, rc.height, 16, 4320)
    rc.iso = _float(s, "iso", p, rc.iso, 0.0, 0.95, lo_open=True)
    rc.voxel = _float(s, "voxel", p, rc.voxel, 0.2, 2.0)
    rc.smoothing = _float(s, "smoothing", p, rc.smoothing, 0.3, 3.0)
    rc.max_grid = _int(s, "max_grid", p, rc.max_grid, 16, 256)
    rc.step = _float(s, "step", p, rc.step, 0.02, 4.0)
    rc.bisection = _int(s, "bisection", p, rc.bisection, 0, 40)
    rc.refraction = _choice(s, "refraction", p, rc.refraction, REFRACTION_MODES)
    rc.absorption = _vec3(s, "absorption", p, rc.absorption)
    if any(a < 0.0 for a in rc.absorption):
        raise RenderConfigError(f"render.absorption: expected numbers >= 0, got {list(rc.absorption)!r}")
    rc.container = _bool(s, "container", p, rc.container)


def _read_camera(s: dict) -> CameraConfig:
    p = "camera"
    _check_known(s, p, {"position", "target", "fov", "follow"})
    cam = CameraConfig()
    cam.follow = _choice(s, "follow", p, cam.follow, FOLLOW_MODES)
    cam.position = _vec3(s, "position", p, cam.position)
    cam.target = _vec3(s, "target", p, cam.target)
    cam.fov = _float(s, "fov", p, cam.fov, 1.0, 150.0)
    d = [t - q for t, q in zip(cam.target, cam.position, strict=True)]
    n = math.sqrt(sum(x * x for x in d))
    if n < 1e-9:
        raise RenderConfigError("camera.target: must differ from camera.position")
    if math.sqrt(d[0] ** 2 + d[2] ** 2) < 1e-6 * n:
        raise RenderConfigError("camera.target: the camera must not look straight up or down (y is up)")
    return cam


def _read_environment(s: dict, base_dir: str | None) -> EnvironmentConfig:
    p = "environment"
    _check_known(s, p, {"kind", "sun_direction", "files", "file", "resolution", "table_height", "tile",
                        "shadow"})
    env = EnvironmentConfig()
    env.kind = _choice(s, "kind", p, env.kind, ENVIRONMENT_KINDS)
    sun = _vec3(s, "sun_direction", p, env.sun_direction)
    n = math.sqrt(sum(x * x for x in sun))
    if n < 1e-9:
        raise RenderConfigError("environment.sun_direction: expected a non-zero vector")
    env.sun_direction = (sun[0] / n, sun[1] / n, sun[2] / n)
    env.resolution = _int(s, "resolution", p, env.resolution, 64, 8192)
    env.table_height = _float(s, "table_height", p, env.table_height, -10.0, 10.0)
    env.tile = _float(s, "tile", p, env.tile, 0.001, 10.0)
    env.shadow = _float(s, "shadow", p, env.shadow, 0.0, 1.0)
    if env.kind != "studio" and any(k in s for k in ("table_height", "tile", "shadow")):
        raise RenderConfigError(f"environment.kind: table_height, tile and shadow need kind \"studio\", "
                                f"got {env.kind!r}")
    if env.kind == "cubemap":
        files = s.get("files")
        if not isinstance(files, list) or len(files) != 6 or not all(isinstance(f, str) for f in files):
            raise RenderConfigError(
                f"environment.files: expected a list of 6 image paths ({', '.join(CUBE_FACES)}), "
                f"got {files!r}")
        env.files = tuple(_existing(f, f"environment.files[{i}]", base_dir) for i, f in enumerate(files))
    elif env.kind == "equirect":
        f = s.get("file")
        if not isinstance(f, str):
            raise RenderConfigError(f"environment.file: expected an image path, got {f!r}")
        env.files = (_existing(f, "environment.file", base_dir),)
    elif "files" in s or "file" in s:
        raise RenderConfigError("environment.kind: image files given but kind is \"procedural\"")
    return env


def _existing(path: str, key: str, base_dir: str | None) -> str:
    full = path if os.path.isabs(path) or base_dir is None else os.path.join(base_dir, path)
    if not os.path.isfile(full):
        raise RenderConfigError(f"{key}: file not found: {full}")
    return full
